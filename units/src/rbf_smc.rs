//! The RbfSmc unit: the RBF neural-network adaptive sliding-mode controller of
//! [`robotarm::control::rbf`] (MODEL.md section 2a) as an FMI 2.0 co-simulation unit.
//!
//! Inputs `q[i]`, `dq[i]` and, with `reference = 2` (external), `qd[i]`, `dqd[i]`, `ddqd[i]`;
//! outputs `tau[i]`, `e[i]`, `r[i]`, `fhat[i]`, a pure function of the weights W and the current
//! inputs (direct feedthrough). W changes only in doStep: `W <- W + h Gamma phi r` with phi and r
//! of the communication point the step starts from. With `reference = 1` (internal) the
//! reference is `q_d,i = A_i sin(omega t)` at the current communication point and the reference
//! inputs are ignored.
//!
//! This file also holds what the two controller units share (inputs, reference, table rows,
//! directional derivatives); [`crate::fuzzy_smc`] uses it.

use fmi_runtime::{
    Causality, CoSimModel, EnumItem, EnumType, RealType, StepOutcome, Value, VarType, Variability,
    Variable,
};
use robotarm::control::{
    CAPACITY, ControlOutput, INPUTS, JointSensitivity, RbfParams, RbfSmc as Controller, RefPoint,
    RobustTerm, SineReference,
};
use serde::{Deserialize, Serialize};

// ---------------------------------------------------------------------------------------------
// Shared by the controller units

/// Inputs, reference settings and the current communication point of a controller unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Io {
    pub q: [f64; 3],
    pub dq: [f64; 3],
    pub qd: [f64; 3],
    pub dqd: [f64; 3],
    pub ddqd: [f64; 3],
    /// A[i] of the internal reference [rad].
    pub amplitude: [f64; 3],
    /// omega of the internal reference [rad/s].
    pub omega: f64,
    /// 1 internal, 2 external.
    pub reference: i32,
    /// The current communication point [s].
    pub t: f64,
    pub initialized: bool,
}

impl Default for Io {
    fn default() -> Self {
        let s = SineReference::default();
        Self {
            q: [0.0; 3],
            dq: [0.0; 3],
            qd: [0.0; 3],
            dqd: [0.0; 3],
            ddqd: [0.0; 3],
            amplitude: s.amplitude,
            omega: s.omega,
            reference: 1,
            t: 0.0,
            initialized: false,
        }
    }
}

impl Io {
    pub fn external(&self) -> bool {
        self.reference == 2
    }

    /// The reference point at the current communication point.
    pub fn ref_point(&self) -> RefPoint {
        if self.external() {
            RefPoint {
                qd: self.qd.into(),
                dqd: self.dqd.into(),
                ddqd: self.ddqd.into(),
            }
        } else {
            SineReference {
                amplitude: self.amplitude,
                omega: self.omega,
            }
            .at(self.t)
        }
    }

    /// Refuses a change of a fixed parameter once the run is prepared.
    pub fn fixed(&self, name: &str) -> Result<(), String> {
        if self.initialized {
            Err(format!(
                "{name} has variability fixed: it can only be set before exitInitializationMode"
            ))
        } else {
            Ok(())
        }
    }
}

/// What the shared rows and the directional derivative need from a controller unit.
pub trait ControllerUnit: Sized + 'static {
    fn io(&self) -> &Io;
    fn io_mut(&mut self) -> &mut Io;
    /// The outputs at the current state and inputs.
    fn outputs(&self) -> ControlOutput;
    /// Per-joint sensitivities of `[tau, e, r, fhat]` to `[q, dq, qd, dqd, ddqd]`.
    fn sensitivities(&self) -> [JointSensitivity; 3];
}

/// Value references of the shared rows: the inputs come first (5 families of 3), then the
/// outputs (3 per family), in the order of [`io_rows`].
pub const N_INPUT_ROWS: usize = 15;

pub const REFERENCE_ITEMS: &[EnumItem] = &[
    EnumItem {
        value: 1,
        name: "internal",
        description: "q_d,i = A_i sin(omega t)",
    },
    EnumItem {
        value: 2,
        name: "external",
        description: "q_d, dq_d, ddq_d from the inputs qd, dqd, ddqd",
    },
];

pub fn reference_enum() -> EnumType {
    EnumType {
        name: "ReferenceSource",
        description: "Where the controller takes its reference trajectory from",
        items: REFERENCE_ITEMS,
    }
}

/// `base[i]`, 1-based.
pub fn elem(base: &str, i: usize) -> String {
    format!("{base}[{}]", i + 1)
}

/// A finite Real, or an error naming the variable.
pub fn finite_real(name: &str, v: Value) -> Result<f64, String> {
    match v {
        Value::Real(x) if x.is_finite() => Ok(x),
        Value::Real(x) => Err(format!("{name} = {x} is not allowed: must be finite")),
        other => Err(format!("{name} is a Real variable, got {other:?}")),
    }
}

/// A finite Real satisfying `ok`, or an error naming the variable and `range`.
pub fn real_in(name: &str, v: Value, ok: fn(f64) -> bool, range: &str) -> Result<f64, String> {
    let x = finite_real(name, v)?;
    if ok(x) {
        Ok(x)
    } else {
        Err(format!("{name} = {x} is out of range: {range}"))
    }
}

pub fn integer(name: &str, v: Value) -> Result<i32, String> {
    match v {
        Value::Integer(x) => Ok(x),
        other => Err(format!(
            "{name} is an Integer/Enumeration variable, got {other:?}"
        )),
    }
}

pub const POSITIVE: &str = "must be > 0 and finite";
pub const NON_NEGATIVE: &str = "must be >= 0 and finite";

pub fn real(
    declared: Option<&'static str>,
    unit: Option<&'static str>,
    min: Option<f64>,
) -> VarType {
    VarType::Real {
        declared_type: declared,
        unit,
        min,
        max: None,
    }
}

#[allow(clippy::too_many_arguments)]
pub fn row<M>(
    name: String,
    description: String,
    causality: Causality,
    variability: Variability,
    var_type: VarType,
    index: usize,
    get: fmi_runtime::Getter<M>,
    set: Option<fmi_runtime::Setter<M>>,
) -> Variable<M> {
    Variable {
        name,
        description,
        causality,
        variability,
        var_type,
        index,
        get,
        set,
        depends_on: Vec::new(),
    }
}

/// Rows of one family per joint.
#[allow(clippy::too_many_arguments)]
pub fn per_joint<M>(
    rows: &mut Vec<Variable<M>>,
    base: &str,
    what: &str,
    unit_text: &str,
    causality: Causality,
    variability: Variability,
    var_type: VarType,
    get: fmi_runtime::Getter<M>,
    set: Option<fmi_runtime::Setter<M>>,
) {
    for i in 0..3 {
        rows.push(row(
            elem(base, i),
            format!("{what} of joint {} [{unit_text}]", i + 1),
            causality,
            variability,
            var_type.clone(),
            i,
            get,
            set,
        ));
    }
}

/// The inputs (q, dq, qd, dqd, ddqd) and outputs (tau, e, r and, if `with_fhat`, fhat), with
/// their per-joint dependencies.
pub fn io_rows<M: ControllerUnit>(with_fhat: bool) -> Vec<Variable<M>> {
    use Causality::{Input, Output};
    use Variability::Continuous;
    let mut v: Vec<Variable<M>> = Vec::new();
    let angle = || real(Some("Angle"), None, None);
    let vel = || real(Some("AngularVelocity"), None, None);
    let acc = || real(Some("AngularAcceleration"), None, None);
    per_joint(
        &mut v,
        "q",
        "Measured angle",
        "rad",
        Input,
        Continuous,
        angle(),
        |s, i| Value::Real(s.io().q[i]),
        Some(|s, i, x| {
            s.io_mut().q[i] = finite_real(&elem("q", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "dq",
        "Measured angular velocity",
        "rad/s",
        Input,
        Continuous,
        vel(),
        |s, i| Value::Real(s.io().dq[i]),
        Some(|s, i, x| {
            s.io_mut().dq[i] = finite_real(&elem("dq", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "qd",
        "Desired angle (used when reference = 2, external)",
        "rad",
        Input,
        Continuous,
        angle(),
        |s, i| Value::Real(s.io().qd[i]),
        Some(|s, i, x| {
            s.io_mut().qd[i] = finite_real(&elem("qd", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "dqd",
        "Desired angular velocity (used when reference = 2, external)",
        "rad/s",
        Input,
        Continuous,
        vel(),
        |s, i| Value::Real(s.io().dqd[i]),
        Some(|s, i, x| {
            s.io_mut().dqd[i] = finite_real(&elem("dqd", i), x)?;
            Ok(())
        }),
    );
    per_joint(
        &mut v,
        "ddqd",
        "Desired angular acceleration (used when reference = 2, external)",
        "rad/s2",
        Input,
        Continuous,
        acc(),
        |s, i| Value::Real(s.io().ddqd[i]),
        Some(|s, i, x| {
            s.io_mut().ddqd[i] = finite_real(&elem("ddqd", i), x)?;
            Ok(())
        }),
    );
    debug_assert_eq!(v.len(), N_INPUT_ROWS);
    let torque = || real(Some("Torque"), None, None);
    per_joint(
        &mut v,
        "tau",
        "Control torque",
        "N.m",
        Output,
        Continuous,
        torque(),
        |s, i| Value::Real(s.outputs().tau[i]),
        None,
    );
    per_joint(
        &mut v,
        "e",
        "Tracking error e = q_d - q",
        "rad",
        Output,
        Continuous,
        angle(),
        |s, i| Value::Real(s.outputs().e[i]),
        None,
    );
    per_joint(
        &mut v,
        "r",
        "Sliding variable r = de + Lambda e",
        "rad/s",
        Output,
        Continuous,
        vel(),
        |s, i| Value::Real(s.outputs().r[i]),
        None,
    );
    if with_fhat {
        per_joint(
            &mut v,
            "fhat",
            "Network estimate of the unknown dynamics f",
            "N.m",
            Output,
            Continuous,
            torque(),
            |s, i| Value::Real(s.outputs().fhat[i]),
            None,
        );
    }
    // true per-joint dependencies
    for row in v.iter_mut().skip(N_INPUT_ROWS) {
        let i = row.index;
        let base = row.name.split('[').next().unwrap_or_default().to_string();
        let on: &[&str] = match base.as_str() {
            "e" => &["q", "qd"],
            "r" => &["q", "dq", "qd", "dqd"],
            _ => &["q", "dq", "qd", "dqd", "ddqd"],
        };
        row.depends_on = on.iter().map(|b| elem(b, i)).collect();
    }
    v
}

/// A[i], omega, reference.
pub fn reference_rows<M: ControllerUnit>() -> Vec<Variable<M>> {
    use Causality::Parameter;
    use Variability::{Fixed, Tunable};
    let mut v: Vec<Variable<M>> = Vec::new();
    per_joint(
        &mut v,
        "A",
        "Amplitude of the internal reference q_d = A sin(omega t) (tunable)",
        "rad",
        Parameter,
        Tunable,
        real(Some("Angle"), None, None),
        |s, i| Value::Real(s.io().amplitude[i]),
        Some(|s, i, x| {
            s.io_mut().amplitude[i] = finite_real(&elem("A", i), x)?;
            Ok(())
        }),
    );
    v.push(row(
        "omega".into(),
        "Angular frequency of the internal reference (tunable) [rad/s]".into(),
        Parameter,
        Tunable,
        real(None, Some("rad/s"), None),
        0,
        |s, _| Value::Real(s.io().omega),
        Some(|s, _, x| {
            s.io_mut().omega = finite_real("omega", x)?;
            Ok(())
        }),
    ));
    v.push(row(
        "reference".into(),
        "Reference source: 1 internal (A sin(omega t)), 2 external (inputs qd, dqd, ddqd) [-]"
            .into(),
        Parameter,
        Fixed,
        VarType::Enumeration {
            declared_type: "ReferenceSource",
        },
        0,
        |s, _| Value::Integer(s.io().reference),
        Some(|s, _, x| {
            s.io().fixed("reference")?;
            let n = integer("reference", x)?;
            if !(1..=2).contains(&n) {
                return Err(format!(
                    "reference = {n} is out of range: must be 1 (internal) or 2 (external)"
                ));
            }
            s.io_mut().reference = n;
            Ok(())
        }),
    ));
    v
}

/// Exact directional derivative of the outputs with respect to the inputs. Value references:
/// inputs `0..15` (q, dq, qd, dqd, ddqd, 3 each), outputs `15..15 + 3 n_outputs` (tau, e, r[,
/// fhat]). With the internal reference the reference inputs have no effect (derivative 0).
pub fn directional<M: ControllerUnit>(
    m: &M,
    n_outputs: usize,
    unknowns: &[usize],
    knowns: &[usize],
    dv_known: &[f64],
    dv_unknown: &mut [f64],
) -> Result<(), String> {
    if knowns.len() != dv_known.len() || unknowns.len() != dv_unknown.len() {
        return Err(format!(
            "directional derivative: {} knowns with {} values, {} unknowns with {} slots",
            knowns.len(),
            dv_known.len(),
            unknowns.len(),
            dv_unknown.len()
        ));
    }
    let out_end = N_INPUT_ROWS + 3 * n_outputs;
    if let Some(&k) = knowns.iter().find(|&&k| k >= N_INPUT_ROWS) {
        return Err(format!(
            "directional derivative: value reference {k} is not an input (inputs are 0..{N_INPUT_ROWS})"
        ));
    }
    if let Some(&u) = unknowns
        .iter()
        .find(|&&u| !(N_INPUT_ROWS..out_end).contains(&u))
    {
        return Err(format!(
            "directional derivative: value reference {u} is not an output (outputs are {N_INPUT_ROWS}..{out_end})"
        ));
    }
    let s = m.sensitivities();
    let external = m.io().external();
    for (slot, &u) in dv_unknown.iter_mut().zip(unknowns) {
        let (row, i) = ((u - N_INPUT_ROWS) / 3, (u - N_INPUT_ROWS) % 3);
        *slot = knowns
            .iter()
            .zip(dv_known)
            .filter(|&(&k, _)| k % 3 == i && (external || k / 3 < 2))
            .map(|(&k, &dv)| s[i][row][k / 3] * dv)
            .sum();
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The RbfSmc unit

/// The RBF-NN SMC unit: the controller (parameters + weights) and its inputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RbfSmc {
    ctrl: Controller,
    io: Io,
}

const ROBUST_ITEMS: &[EnumItem] = &[
    EnumItem {
        value: 1,
        name: "sign",
        description: "(epsN + bd) sgn(r): the paper's choice",
    },
    EnumItem {
        value: 2,
        name: "sat",
        description: "(epsN + bd) sat(r / phi): boundary layer",
    },
    EnumItem {
        value: 3,
        name: "none",
        description: "no robust term",
    },
];

fn robust_value(r: RobustTerm) -> i32 {
    match r {
        RobustTerm::Sign => 1,
        RobustTerm::Saturation => 2,
        RobustTerm::None => 3,
    }
}

impl ControllerUnit for RbfSmc {
    fn io(&self) -> &Io {
        &self.io
    }
    fn io_mut(&mut self) -> &mut Io {
        &mut self.io
    }
    fn outputs(&self) -> ControlOutput {
        self.ctrl
            .output(&self.io.q.into(), &self.io.dq.into(), &self.io.ref_point())
    }
    fn sensitivities(&self) -> [JointSensitivity; 3] {
        self.ctrl
            .sensitivities(&self.io.q.into(), &self.io.dq.into(), &self.io.ref_point())
    }
}

impl RbfSmc {
    /// The controller, for in-process users and tests.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    fn params(&mut self) -> &mut RbfParams {
        &mut self.ctrl.params
    }
}

type Row = Variable<RbfSmc>;

/// Name, description, unit, getter and setter of a scalar Real parameter.
type ScalarRow = (
    &'static str,
    &'static str,
    Option<&'static str>,
    fmi_runtime::Getter<RbfSmc>,
    fmi_runtime::Setter<RbfSmc>,
);

impl CoSimModel for RbfSmc {
    const MODEL_IDENTIFIER: &'static str = "RbfSmc";
    const DESCRIPTION: &'static str = "RBF neural-network adaptive sliding-mode controller for a 3-joint arm (PSO-tuned centres and widths by default)";

    fn variables() -> Vec<Variable<Self>> {
        use Causality::Parameter;
        use Variability::{Fixed, Tunable};
        let mut v: Vec<Row> = io_rows(true);
        per_joint(
            &mut v,
            "Kv",
            "Gain Kv on r (tunable)",
            "N.m.s/rad, >= 0",
            Parameter,
            Tunable,
            real(None, Some("N.m.s/rad"), Some(0.0)),
            |s, i| Value::Real(s.ctrl.params.kv[i]),
            Some(|s, i, x| {
                s.params().kv[i] = real_in(&elem("Kv", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "Lambda",
            "Sliding-surface gain Lambda (tunable)",
            "1/s, >= 0",
            Parameter,
            Tunable,
            real(None, Some("1/s"), Some(0.0)),
            |s, i| Value::Real(s.ctrl.params.lambda[i]),
            Some(|s, i, x| {
                s.params().lambda[i] = real_in(&elem("Lambda", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
                Ok(())
            }),
        );
        let scalar: [ScalarRow; 4] = [
            (
                "Gamma",
                "Adaptation gain Gamma (tunable) [>= 0]",
                None,
                |s, _| Value::Real(s.ctrl.params.gamma),
                |s, _, x| {
                    s.params().gamma = real_in("Gamma", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
            (
                "epsN",
                "Robust gain epsN (tunable) [N.m, >= 0]",
                Some("N.m"),
                |s, _| Value::Real(s.ctrl.params.eps_n),
                |s, _, x| {
                    s.params().eps_n = real_in("epsN", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
            (
                "bd",
                "Disturbance bound bd (tunable) [N.m, >= 0]",
                Some("N.m"),
                |s, _| Value::Real(s.ctrl.params.bd),
                |s, _, x| {
                    s.params().bd = real_in("bd", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
            (
                "phi",
                "Boundary-layer half-width of robust = 2 (sat) (tunable) [rad/s, > 0]",
                Some("rad/s"),
                |s, _| Value::Real(s.ctrl.params.phi),
                |s, _, x| {
                    s.params().phi = real_in("phi", x, |x| x > 0.0, POSITIVE)?;
                    Ok(())
                },
            ),
        ];
        for (name, desc, unit, get, set) in scalar {
            let min = Some(0.0);
            v.push(row(
                name.into(),
                desc.into(),
                Parameter,
                Tunable,
                real(None, unit, min),
                0,
                get,
                Some(set),
            ));
        }
        v.push(row(
            "robust".into(),
            "Robust term: 1 sign (default), 2 sat (boundary layer phi), 3 none (tunable) [-]"
                .into(),
            Parameter,
            Tunable,
            VarType::Enumeration {
                declared_type: "RobustTerm",
            },
            0,
            |s, _| Value::Integer(robust_value(s.ctrl.params.robust)),
            Some(|s, _, x| {
                let n = integer("robust", x)?;
                s.params().robust = match n {
                    1 => RobustTerm::Sign,
                    2 => RobustTerm::Saturation,
                    3 => RobustTerm::None,
                    _ => {
                        return Err(format!(
                            "robust = {n} is out of range: must be 1 (sign), 2 (sat) or 3 (none)"
                        ));
                    }
                };
                Ok(())
            }),
        ));
        v.push(row(
            "nodes".into(),
            format!("Hidden nodes in use, 1..{CAPACITY} (the first `nodes` slots of c and b) [-]"),
            Parameter,
            Fixed,
            VarType::Integer {
                min: Some(1),
                max: Some(CAPACITY as i32),
            },
            0,
            |s, _| Value::Integer(s.ctrl.params.nodes as i32),
            Some(|s, _, x| {
                s.io.fixed("nodes")?;
                let n = integer("nodes", x)?;
                match usize::try_from(n) {
                    Ok(u) if (1..=CAPACITY).contains(&u) => {
                        s.params().nodes = u;
                        Ok(())
                    }
                    _ => Err(format!(
                        "nodes = {n} is out of range: must be an integer in 1..={CAPACITY}"
                    )),
                }
            }),
        ));
        const INPUT_NAMES: [&str; INPUTS] = ["e", "de", "q_d", "dq_d", "ddq_d"];
        for (d, input_name) in INPUT_NAMES.iter().enumerate() {
            for j in 0..CAPACITY {
                v.push(row(
                    format!("c[{},{}]", d + 1, j + 1),
                    format!(
                        "Centre of node {} on network input {} ({}) [-]",
                        j + 1,
                        d + 1,
                        input_name
                    ),
                    Parameter,
                    Fixed,
                    real(None, None, None),
                    d * CAPACITY + j,
                    |s, k| Value::Real(s.ctrl.params.centers[k / CAPACITY][k % CAPACITY]),
                    Some(|s, k, x| {
                        let name = format!("c[{},{}]", k / CAPACITY + 1, k % CAPACITY + 1);
                        s.io.fixed(&name)?;
                        s.params().centers[k / CAPACITY][k % CAPACITY] = finite_real(&name, x)?;
                        Ok(())
                    }),
                ));
            }
        }
        for j in 0..CAPACITY {
            v.push(row(
                elem("b", j),
                format!("Width of node {} (> 0) [-]", j + 1),
                Parameter,
                Fixed,
                real(None, None, Some(0.0)),
                j,
                |s, j| Value::Real(s.ctrl.params.widths[j]),
                Some(|s, j, x| {
                    let name = elem("b", j);
                    s.io.fixed(&name)?;
                    s.params().widths[j] = real_in(&name, x, |x| x > 0.0, POSITIVE)?;
                    Ok(())
                }),
            ));
        }
        v.extend(reference_rows());
        v
    }

    fn real_types() -> Vec<RealType> {
        crate::common::real_types()
    }

    fn enum_types() -> Vec<EnumType> {
        vec![
            EnumType {
                name: "RobustTerm",
                description: "The robust (switching) term of the control law",
                items: ROBUST_ITEMS,
            },
            reference_enum(),
        ]
    }

    fn documentation_html() -> String {
        concat!(
            "<h2>RbfSmc: RBF neural-network adaptive sliding-mode control</h2>\n",
            "<pre>e = q_d - q,  de = dq_d - dq,  r = de + Lambda e\n",
            "x_i = [e_i, de_i, q_d,i, dq_d,i, ddq_d,i]\n",
            "phi_ij = exp(-||x_i - c_j||^2 / b_j^2),  fhat_i = sum_j W_ij phi_ij\n",
            "tau_i = fhat_i + Kv_i r_i + (epsN + bd) s(r_i)   s = sgn | sat(r/phi) | 0\n",
            "doStep: W_ij &lt;- W_ij + h Gamma phi_ij r_i,  W(0) = 0</pre>\n",
            "<p>Outputs are a pure function of W and the current inputs; W changes only in doStep. ",
            "The defaults are the paper's improved method: 9 nodes with centres and widths tuned by ",
            "particle swarm optimisation, Gamma = 100, Kv = 50, Lambda = 5, epsN = 0.3, bd = 0.1, sgn. ",
            "The reference is internal (0.2 sin t) unless <code>reference</code> = 2.</p>\n",
        )
        .to_string()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let ctrl = Controller::new(RbfParams::default()).expect("the default parameters are valid");
        Self {
            ctrl,
            io: Io::default(),
        }
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        self.ctrl.reset();
        self.io.t = start_time;
        self.io.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if !self.io.initialized {
            return Err("doStep before exitInitializationMode".into());
        }
        // tunable parameters may have been set to a consistent-looking but invalid whole
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        self.io.t = t;
        let mut next = self.ctrl.clone();
        next.advance(
            h,
            &self.io.q.into(),
            &self.io.dq.into(),
            &self.io.ref_point(),
        )
        .map_err(|e| e.to_string())?;
        if next.weights.iter().flatten().any(|w| !w.is_finite()) {
            return Ok(StepOutcome::Discard(format!(
                "the network weights would become non-finite at t = {t}; state kept"
            )));
        }
        self.ctrl = next;
        self.io.t = t + h;
        Ok(StepOutcome::Ok)
    }

    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        directional(self, 4, unknowns, knowns, dv_known, dv_unknown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Vec<Row> {
        RbfSmc::variables()
    }

    fn vr(name: &str) -> usize {
        table()
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    }

    fn get(m: &RbfSmc, name: &str) -> Value {
        let t = table();
        let v = &t[vr(name)];
        (v.get)(m, v.index)
    }

    fn set(m: &mut RbfSmc, name: &str, x: Value) -> Result<(), String> {
        let t = table();
        let v = &t[vr(name)];
        (v.set.unwrap_or_else(|| panic!("{name} has no setter")))(m, v.index, x)
    }

    fn real(m: &RbfSmc, name: &str) -> f64 {
        match get(m, name) {
            Value::Real(x) => x,
            other => panic!("{name}: {other:?}"),
        }
    }

    #[test]
    fn table_layout_names_and_dependencies() {
        let t = table();
        let names: Vec<&str> = t.iter().map(|v| v.name.as_str()).collect();
        for (k, base) in ["q", "dq", "qd", "dqd", "ddqd", "tau", "e", "r", "fhat"]
            .iter()
            .enumerate()
        {
            for i in 0..3 {
                assert_eq!(names[3 * k + i], format!("{base}[{}]", i + 1));
            }
        }
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "names are unique");
        assert_eq!(t.len(), 27 + 6 + 4 + 2 + 5 * 16 + 16 + 5);
        for n in [
            "Gamma",
            "epsN",
            "bd",
            "robust",
            "phi",
            "nodes",
            "c[5,16]",
            "b[16]",
            "A[3]",
            "omega",
            "reference",
        ] {
            assert!(names.contains(&n), "{n}");
        }
        assert_eq!(
            t[vr("tau[2]")].depends_on,
            ["q[2]", "dq[2]", "qd[2]", "dqd[2]", "ddqd[2]"]
        );
        assert_eq!(t[vr("e[1]")].depends_on, ["q[1]", "qd[1]"]);
        assert!(t.iter().all(|v| !v.description.is_empty()));
        assert!(matches!(
            t[vr("q[1]")].var_type,
            VarType::Real {
                declared_type: Some("Angle"),
                ..
            }
        ));
        assert!(matches!(
            t[vr("dq[1]")].var_type,
            VarType::Real {
                declared_type: Some("AngularVelocity"),
                ..
            }
        ));
        assert!(matches!(
            t[vr("tau[3]")].var_type,
            VarType::Real {
                declared_type: Some("Torque"),
                ..
            }
        ));
        // every declared type exists
        let types: Vec<_> = RbfSmc::real_types().iter().map(|t| t.name).collect();
        let enums: Vec<_> = RbfSmc::enum_types().iter().map(|t| t.name).collect();
        for v in &t {
            match &v.var_type {
                VarType::Real {
                    declared_type: Some(d),
                    ..
                } => assert!(types.contains(d), "{d}"),
                VarType::Enumeration { declared_type } => assert!(enums.contains(declared_type)),
                _ => {}
            }
        }
    }

    #[test]
    fn start_values_and_check_value_through_the_table() {
        let mut m = RbfSmc::new(None);
        assert_eq!(real(&m, "Kv[1]"), 50.0);
        assert_eq!(real(&m, "Gamma"), 100.0);
        assert_eq!(get(&m, "nodes"), Value::Integer(9));
        assert_eq!(get(&m, "robust"), Value::Integer(1));
        assert_eq!(get(&m, "reference"), Value::Integer(1));
        let d = RbfParams::default();
        assert_eq!(real(&m, "c[2,3]"), d.centers[1][2]);
        assert_eq!(real(&m, "b[9]"), d.widths[8]);
        m.exit_initialization(0.0).unwrap();
        for i in 1..=3 {
            assert!((real(&m, &format!("tau[{i}]")) - 10.4).abs() < 1e-12);
            assert!((real(&m, &format!("r[{i}]")) - 0.2).abs() < 1e-15);
        }
    }

    #[test]
    fn outputs_are_pure_and_steps_match_the_controller() {
        let mut m = RbfSmc::new(None);
        m.exit_initialization(0.0).unwrap();
        let mut c = Controller::new(RbfParams::default()).unwrap();
        let sr = SineReference::default();
        let h = 1e-3;
        for k in 0..20 {
            // the unit's own communication point (t + h accumulated, as a master does)
            let t = m.io.t;
            let q = [0.01 * k as f64, -0.002 * k as f64, 0.0];
            let dq = [0.1, 0.0, -0.05];
            for i in 0..3 {
                set(&mut m, &elem("q", i), Value::Real(q[i])).unwrap();
                set(&mut m, &elem("dq", i), Value::Real(dq[i])).unwrap();
            }
            let want = c.output(&q.into(), &dq.into(), &sr.at(t));
            for i in 0..3 {
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i]);
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i], "repeated get");
                assert_eq!(real(&m, &elem("fhat", i)), want.fhat[i]);
            }
            assert_eq!(m.do_step(t, h).unwrap(), StepOutcome::Ok);
            c.advance(h, &q.into(), &dq.into(), &sr.at(t)).unwrap();
            assert_eq!(m.controller().weights, c.weights);
        }
        assert!(real(&m, "fhat[1]").abs() > 0.0);
    }

    #[test]
    fn external_reference_uses_the_inputs() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "reference", Value::Integer(2)).unwrap();
        m.exit_initialization(3.0).unwrap();
        set(&mut m, "qd[1]", Value::Real(0.1)).unwrap();
        set(&mut m, "dqd[1]", Value::Real(0.05)).unwrap();
        // r = 0.05 + 5 * 0.1 = 0.55, tau = 50 * 0.55 + 0.4
        assert!((real(&m, "r[1]") - 0.55).abs() < 1e-15);
        assert!((real(&m, "tau[1]") - 27.9).abs() < 1e-12);
        assert_eq!(real(&m, "tau[2]"), 0.0);
        assert!(
            set(&mut m, "reference", Value::Integer(1))
                .unwrap_err()
                .contains("fixed")
        );
    }

    #[test]
    fn bad_values_are_refused_with_name_and_range() {
        let mut m = RbfSmc::new(None);
        for (name, x, want) in [
            ("Kv[2]", Value::Real(-1.0), "Kv[2]"),
            ("Gamma", Value::Real(f64::NAN), "Gamma"),
            ("phi", Value::Real(0.0), "> 0"),
            ("b[4]", Value::Real(-0.5), "b[4]"),
            ("c[1,1]", Value::Real(f64::INFINITY), "c[1,1]"),
            ("nodes", Value::Integer(17), "1..=16"),
            ("nodes", Value::Integer(0), "1..=16"),
            ("robust", Value::Integer(4), "1 (sign)"),
            ("reference", Value::Integer(0), "1 (internal)"),
            ("q[1]", Value::Real(f64::NAN), "q[1]"),
            ("omega", Value::Integer(1), "Real"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(err.contains(want), "{name}: {err}");
        }
        assert_eq!(real(&m, "Kv[2]"), 50.0, "nothing changed");
        set(&mut m, "nodes", Value::Integer(16)).unwrap();
        m.exit_initialization(0.0).unwrap();
        assert!(
            set(&mut m, "nodes", Value::Integer(4))
                .unwrap_err()
                .contains("fixed")
        );
        assert!(
            set(&mut m, "b[1]", Value::Real(2.0))
                .unwrap_err()
                .contains("fixed")
        );
        set(&mut m, "Gamma", Value::Real(20.0)).unwrap();
        assert_eq!(m.controller().params.gamma, 20.0);
    }

    #[test]
    fn directional_derivative_matches_finite_differences_through_the_table() {
        for reference in [1, 2] {
            let mut m = RbfSmc::new(None);
            set(&mut m, "robust", Value::Integer(2)).unwrap();
            set(&mut m, "reference", Value::Integer(reference)).unwrap();
            m.exit_initialization(0.0).unwrap();
            let inputs = [
                0.05, -0.02, 0.01, 0.3, 0.1, -0.2, 0.1, 0.15, -0.1, 0.2, 0.1, 0.05, -0.1, 0.2, 0.0,
            ];
            for (k, &x) in inputs.iter().enumerate() {
                (table()[k].set.unwrap())(&mut m, table()[k].index, Value::Real(x)).unwrap();
            }
            for k in 0..50 {
                m.do_step(k as f64 * 1e-2, 1e-2).unwrap();
            }
            let t = table();
            let outs: Vec<usize> = (15..27).collect();
            for known in 0..15 {
                let mut dv = vec![0.0; outs.len()];
                m.directional_derivative(&outs, &[known], &[1.0], &mut dv)
                    .unwrap();
                let d = 1e-6;
                let shifted = |sg: f64| {
                    let mut mm = m.clone();
                    (t[known].set.unwrap())(
                        &mut mm,
                        t[known].index,
                        Value::Real(inputs[known] + sg * d),
                    )
                    .unwrap();
                    outs.iter()
                        .map(|&o| match (t[o].get)(&mm, t[o].index) {
                            Value::Real(x) => x,
                            _ => unreachable!(),
                        })
                        .collect::<Vec<_>>()
                };
                let (p, q) = (shifted(1.0), shifted(-1.0));
                for (n, &o) in outs.iter().enumerate() {
                    let fd = (p[n] - q[n]) / (2.0 * d);
                    assert!(
                        (dv[n] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                        "ref {reference}: d {} / d {} = {} vs {fd}",
                        t[o].name,
                        t[known].name,
                        dv[n]
                    );
                }
            }
            // a combined seed is the sum
            let mut dv = [0.0; 1];
            m.directional_derivative(&[15], &[0, 3], &[2.0, -1.0], &mut dv)
                .unwrap();
            let mut a = [0.0; 1];
            let mut b = [0.0; 1];
            m.directional_derivative(&[15], &[0], &[1.0], &mut a)
                .unwrap();
            m.directional_derivative(&[15], &[3], &[1.0], &mut b)
                .unwrap();
            assert!((dv[0] - (2.0 * a[0] - b[0])).abs() < 1e-12);
            assert!(a[0] < -50.0, "d tau / d q is about -Kv Lambda");
        }
        let m = RbfSmc::new(None);
        assert!(
            m.directional_derivative(&[15], &[20], &[1.0], &mut [0.0])
                .is_err()
        );
        assert!(
            m.directional_derivative(&[3], &[0], &[1.0], &mut [0.0])
                .is_err()
        );
        assert!(
            m.directional_derivative(&[15], &[0], &[1.0, 2.0], &mut [0.0])
                .is_err()
        );
    }
}
