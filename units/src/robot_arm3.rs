//! The RobotArm3 unit: the 3-joint arm plant of [`robotarm::plant`] (docs/MODEL.md section 1) as
//! an FMI 2.0 co-simulation unit.
//!
//! Inputs `tau[i]`, `tau_ext[i]` [N.m] are held over each communication step; outputs `q[i]`
//! [rad], `dq[i]` [rad/s] are the state at the communication point (no direct feedthrough).
//!
//! Variability: `model`, `substeps`, `disturbance`, `m`, `l`, `J`, `q0`, `dq0` are fixed (set
//! before exitInitializationMode); `g`, `fv`, `fc`, `alpha`, `beta` are tunable and may change
//! between steps (they take effect at the next doStep). `disturbance` is applied once, at
//! exitInitializationMode: 0 (custom) keeps `alpha`/`beta` as set, 1-3 overwrite them with the
//! preset none/general/large. The start of `alpha`/`beta` is the general preset.

use fmi_runtime::{
    Causality, CoSimModel, EnumItem, EnumType, RealType, StepOutcome, Value, VarType, Variability,
    Variable,
};
use robotarm::plant::{
    Arm, ArmModel, ArmParams, DisturbancePreset, MAX_SUBSTEPS, PlantError, STATE_LIMIT,
};
use serde::{Deserialize, Serialize};

use crate::table::{
    NON_NEGATIVE, POSITIVE, bounded, check_derivative_lengths, elem, finite_real, integer,
    per_joint, real_in, real_type, row,
};

/// The plant unit: parameters as set through the table, the plant, and the held inputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotArm3 {
    /// The parameters as set (alpha/beta replaced by the preset at exit_initialization).
    params: ArmParams,
    /// The `disturbance` enumeration value: 0 custom, 1 none, 2 general, 3 large.
    disturbance: i32,
    arm: Arm,
    tau: [f64; 3],
    tau_ext: [f64; 3],
    /// True after exit_initialization: fixed parameters are frozen, outputs come from `arm`.
    initialized: bool,
}

const MODEL_ITEMS: &[EnumItem] = &[
    EnumItem {
        value: 1,
        name: "paper",
        description: "the paper's equations as printed (docs/MODEL.md 1a)",
    },
    EnumItem {
        value: 2,
        name: "planar",
        description: "consistent vertical-plane 3R arm with point masses (docs/MODEL.md 1b)",
    },
    EnumItem {
        value: 3,
        name: "elbow",
        description: "consistent spatial elbow arm: base yaw, shoulder and elbow pitch (docs/MODEL.md 1c)",
    },
];

const DISTURBANCE_ITEMS: &[EnumItem] = &[
    EnumItem {
        value: 0,
        name: "custom",
        description: "use alpha and beta as set",
    },
    EnumItem {
        value: 1,
        name: "none",
        description: "alpha = 0",
    },
    EnumItem {
        value: 2,
        name: "general",
        description: "alpha = (0.8, 4.5, 4.5) N.m, beta = 1",
    },
    EnumItem {
        value: 3,
        name: "large",
        description: "alpha = (37, 118, 118) N.m, beta = 1",
    },
];

fn model_value(m: ArmModel) -> i32 {
    match m {
        ArmModel::Paper => 1,
        ArmModel::Planar => 2,
        ArmModel::Elbow => 3,
    }
}

fn model_from_value(v: i32) -> Option<ArmModel> {
    match v {
        1 => Some(ArmModel::Paper),
        2 => Some(ArmModel::Planar),
        3 => Some(ArmModel::Elbow),
        _ => None,
    }
}

fn preset_from_value(v: i32) -> Option<Option<DisturbancePreset>> {
    match v {
        0 => Some(None),
        1 => Some(Some(DisturbancePreset::None)),
        2 => Some(Some(DisturbancePreset::General)),
        3 => Some(Some(DisturbancePreset::Large)),
        _ => None,
    }
}

impl RobotArm3 {
    /// Applies a tunable parameter change: before initialization it is only recorded; after,
    /// the plant takes it at once (validated; nothing changes on error).
    fn tune(&mut self, edit: impl FnOnce(&mut ArmParams)) -> Result<(), String> {
        let mut p = self.params.clone();
        edit(&mut p);
        if self.initialized {
            self.arm.set_params(p.clone()).map_err(|e| e.to_string())?;
        }
        self.params = p;
        Ok(())
    }

    /// q[i] [rad] as seen now: q0 before the run is prepared, the plant state after.
    #[inline]
    fn q_out(&self, i: usize) -> f64 {
        if self.initialized {
            self.arm.state_component(i)
        } else {
            self.params.q0[i]
        }
    }

    #[inline]
    fn dq_out(&self, i: usize) -> f64 {
        if self.initialized {
            self.arm.state_component(3 + i)
        } else {
            self.params.dq0[i]
        }
    }

    /// The plant, for in-process users and tests.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
}

type Row = Variable<RobotArm3>;

const STATE_RANGE: &str = "must be finite with |value| <= 1000";

impl CoSimModel for RobotArm3 {
    const MODEL_IDENTIFIER: &'static str = "RobotArm3";
    const DESCRIPTION: &'static str = "3-joint robot arm plant (paper, planar or elbow model) with viscous and Coulomb friction and a sinusoidal disturbance, integrated by RK4 with the torque held over each step";

    fn variables() -> Vec<Variable<Self>> {
        use Causality::{Input, Output, Parameter};
        use Variability::{Continuous, Fixed, Tunable};
        let mut v: Vec<Row> = Vec::new();
        per_joint(
            &mut v,
            "tau",
            "Control torque (held over the step)",
            "N.m",
            Input,
            Continuous,
            real_type(Some("Torque"), None),
            |s, i| Value::Real(s.tau[i]),
            Some(|s, i, x| {
                s.tau[i] = finite_real(elem("tau", i), x)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "tau_ext",
            "External torque added to tau (load or injected disturbance)",
            "N.m",
            Input,
            Continuous,
            real_type(Some("Torque"), None),
            |s, i| Value::Real(s.tau_ext[i]),
            Some(|s, i, x| {
                s.tau_ext[i] = finite_real(elem("tau_ext", i), x)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "q",
            "Angle",
            "rad",
            Output,
            Continuous,
            real_type(Some("Angle"), None),
            |s, i| Value::Real(s.q_out(i)),
            None,
        );
        per_joint(
            &mut v,
            "dq",
            "Angular velocity",
            "rad/s",
            Output,
            Continuous,
            real_type(Some("AngularVelocity"), None),
            |s, i| Value::Real(s.dq_out(i)),
            None,
        );
        // At initialization the state is its start parameters: q[i] = q0[i], dq[i] = dq0[i].
        for out in v.iter_mut().filter(|r| r.causality == Output) {
            let start = format!("{}0", out.name.split('[').next().unwrap_or_default());
            out.initial_depends_on = Some(vec![elem(&start, out.index).to_string()]);
        }
        v.push(row(
            "model".into(),
            "Arm model: 1 paper (default), 2 planar, 3 elbow [-]".into(),
            Parameter,
            Fixed,
            VarType::Enumeration {
                declared_type: "ArmModel",
            },
            0,
            |s, _| Value::Integer(model_value(s.params.model)),
            Some(|s, _, x| {
                let n = integer("model", x)?;
                s.params.model = model_from_value(n).ok_or_else(|| {
                    format!(
                        "model = {n} is out of range: must be 1 (paper), 2 (planar) or 3 (elbow)"
                    )
                })?;
                Ok(())
            }),
        ));
        v.push(row(
            "disturbance".into(),
            "Disturbance preset applied at initialization: 0 custom (alpha, beta as set), 1 none, 2 general, 3 large [-]".into(),
            Parameter,
            Fixed,
            VarType::Enumeration {
                declared_type: "DisturbancePreset",
            },
            0,
            |s, _| Value::Integer(s.disturbance),
            Some(|s, _, x| {
                let n = integer("disturbance", x)?;
                if preset_from_value(n).is_none() {
                    return Err(format!(
                        "disturbance = {n} is out of range: must be 0 (custom), 1 (none), 2 (general) or 3 (large)"
                    ));
                }
                s.disturbance = n;
                Ok(())
            }),
        ));
        v.push(row(
            "substeps".into(),
            format!("RK4 substeps per communication step, 1..{MAX_SUBSTEPS} [-]"),
            Parameter,
            Fixed,
            VarType::Integer {
                min: Some(1),
                max: Some(MAX_SUBSTEPS as i32),
            },
            0,
            |s, _| Value::Integer(s.params.substeps as i32),
            Some(|s, _, x| {
                let n = integer("substeps", x)?;
                match u32::try_from(n) {
                    Ok(u) if (1..=MAX_SUBSTEPS).contains(&u) => {
                        s.params.substeps = u;
                        Ok(())
                    }
                    _ => Err(format!(
                        "substeps = {n} is out of range: must be an integer in 1..={MAX_SUBSTEPS}"
                    )),
                }
            }),
        ));
        per_joint(
            &mut v,
            "m",
            "Mass of link",
            "kg, > 0",
            Parameter,
            Fixed,
            bounded(Some("Mass"), None, Some(0.0), None),
            |s, i| Value::Real(s.params.m[i]),
            Some(|s, i, x| {
                let name = elem("m", i);
                s.params.m[i] = real_in(name, x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "l",
            "Length of link",
            "m, > 0",
            Parameter,
            Fixed,
            bounded(Some("Length"), None, Some(0.0), None),
            |s, i| Value::Real(s.params.l[i]),
            Some(|s, i, x| {
                let name = elem("l", i);
                s.params.l[i] = real_in(name, x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "J",
            "Inertia added to M_ii",
            "kg.m2, > 0",
            Parameter,
            Fixed,
            bounded(Some("MomentOfInertia"), None, Some(0.0), None),
            |s, i| Value::Real(s.params.j[i]),
            Some(|s, i, x| {
                let name = elem("J", i);
                s.params.j[i] = real_in(name, x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        );
        v.push(row(
            "g".into(),
            "Gravitational acceleration, tunable [m/s2, >= 0]".into(),
            Parameter,
            Tunable,
            bounded(None, Some("m/s2"), Some(0.0), None),
            0,
            |s, _| Value::Real(s.params.g),
            Some(|s, _, x| {
                let g = real_in("g", x, |x| x >= 0.0, NON_NEGATIVE)?;
                s.tune(|p| p.g = g)
            }),
        ));
        per_joint(
            &mut v,
            "fv",
            "Viscous friction coefficient (tunable)",
            "N.m.s/rad, >= 0",
            Parameter,
            Tunable,
            bounded(None, Some("N.m.s/rad"), Some(0.0), None),
            |s, i| Value::Real(s.params.fv[i]),
            Some(|s, i, x| {
                let f = real_in(elem("fv", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
                s.tune(|p| p.fv[i] = f)
            }),
        );
        per_joint(
            &mut v,
            "fc",
            "Coulomb friction torque (tunable)",
            "N.m, >= 0",
            Parameter,
            Tunable,
            bounded(None, Some("N.m"), Some(0.0), None),
            |s, i| Value::Real(s.params.fc[i]),
            Some(|s, i, x| {
                let f = real_in(elem("fc", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
                s.tune(|p| p.fc[i] = f)
            }),
        );
        per_joint(
            &mut v,
            "alpha",
            "Disturbance amplitude, tau_d = alpha sin(beta pi t) (tunable; overwritten at initialization unless disturbance = 0)",
            "N.m",
            Parameter,
            Tunable,
            real_type(None, Some("N.m")),
            |s, i| Value::Real(s.params.alpha[i]),
            Some(|s, i, x| {
                let a = finite_real(elem("alpha", i), x)?;
                s.tune(|p| p.alpha[i] = a)
            }),
        );
        per_joint(
            &mut v,
            "beta",
            "Disturbance frequency factor, tau_d = alpha sin(beta pi t) (tunable; overwritten at initialization unless disturbance = 0)",
            "1",
            Parameter,
            Tunable,
            real_type(None, Some("1")),
            |s, i| Value::Real(s.params.beta[i]),
            Some(|s, i, x| {
                let b = finite_real(elem("beta", i), x)?;
                s.tune(|p| p.beta[i] = b)
            }),
        );
        per_joint(
            &mut v,
            "q0",
            "Initial angle",
            "rad, |q0| <= 1000",
            Parameter,
            Fixed,
            bounded(Some("Angle"), None, Some(-STATE_LIMIT), Some(STATE_LIMIT)),
            |s, i| Value::Real(s.params.q0[i]),
            Some(|s, i, x| {
                let name = elem("q0", i);
                s.params.q0[i] = real_in(name, x, |x| x.abs() <= STATE_LIMIT, STATE_RANGE)?;
                Ok(())
            }),
        );
        per_joint(
            &mut v,
            "dq0",
            "Initial angular velocity",
            "rad/s, |dq0| <= 1000",
            Parameter,
            Fixed,
            bounded(
                Some("AngularVelocity"),
                None,
                Some(-STATE_LIMIT),
                Some(STATE_LIMIT),
            ),
            |s, i| Value::Real(s.params.dq0[i]),
            Some(|s, i, x| {
                let name = elem("dq0", i);
                s.params.dq0[i] = real_in(name, x, |x| x.abs() <= STATE_LIMIT, STATE_RANGE)?;
                Ok(())
            }),
        );
        v
    }

    fn real_types() -> Vec<RealType> {
        crate::common::real_types()
    }

    fn enum_types() -> Vec<EnumType> {
        vec![
            EnumType {
                name: "ArmModel",
                description: "Which equations of the arm the plant uses",
                items: MODEL_ITEMS,
            },
            EnumType {
                name: "DisturbancePreset",
                description: "Disturbance preset applied to alpha and beta at initialization",
                items: DISTURBANCE_ITEMS,
            },
        ]
    }

    fn documentation_html() -> String {
        concat!(
            "<h2>RobotArm3: a 3-joint robot arm</h2>\n",
            "<p>The plant integrates</p>\n",
            "<pre>M(q) q'' + C(q, q') q' + G(q) + F(q') + tau_d(t) = tau + tau_ext</pre>\n",
            "<p>with friction <code>F_i = fv_i q'_i + fc_i sgn(q'_i)</code> (sgn(0) = 0) and ",
            "disturbance <code>tau_d,i = alpha_i sin(beta_i &pi; t)</code>. ",
            "The state is <code>x = [q1 q2 q3 q'1 q'2 q'3]</code>, starting at <code>(q0, dq0)</code>.</p>\n",
            "<p><code>model</code> selects M, C and G: 1 <em>paper</em> (the published equations, ",
            "M tridiagonal, passive but G not a gradient), 2 <em>planar</em> (vertical-plane 3R arm ",
            "with point masses m_i at the link ends and J_i added to M_ii), 3 <em>elbow</em> ",
            "(base yaw, shoulder and elbow pitch). In every model C is the Christoffel form, so ",
            "dM/dt - 2C is skew-symmetric; planar and elbow conserve energy without friction, ",
            "disturbance and torque.</p>\n",
            "<p>Paper model, with b2 = m2 l1 l2, b3 = m3 l2 l3:</p>\n",
            "<pre>M11 = (m1+m2) l1^2 + m2 l2^2 + 2 b2 cos q2 + J1   M12 = m2 l2^2 + b2 cos q2   M13 = 0\n",
            "M22 = (m2+m3) l2^2 + m3 l3^2 + 2 b3 cos q3 + J2   M23 = m3 l3^2 + b3 cos q3\n",
            "M33 = m3 l3^2 + J3\n",
            "G1 = (m1+m2) g l1 cos q1 + m2 g l2 cos(q1+q2)\n",
            "G2 = (m2+m3) g l2 cos q2 + m3 g l3 cos(q2+q3)    G3 = m3 g l3 cos(q2+q3)</pre>\n",
            "<p>Within one communication step the inputs are held (zero-order hold) and the state ",
            "advances by <code>substeps</code> classic RK4 substeps; friction and tau_d are ",
            "evaluated at every stage. M q'' = rhs is solved by a Cholesky factorisation. ",
            "A step whose result would be non-finite or leave |x_i| &le; 1000 is discarded ",
            "(fmi2Discard) and the state is kept.</p>\n",
            "<p><code>disturbance</code> (applied at exitInitializationMode): 0 custom keeps ",
            "alpha and beta as set; 1 none, 2 general (alpha = 0.8, 4.5, 4.5 N.m), 3 large ",
            "(alpha = 37, 118, 118 N.m) overwrite them, with beta = 1. Tunable parameters ",
            "(g, fv, fc, alpha, beta) may change between steps; the others are fixed.</p>\n",
            "<p>Defaults: paper model, m = (2, 3, 4) kg, l = (1.22, 0.78, 0.64) m, J = 4 kg.m2, ",
            "g = 9.8 m/s2, fv = 10 N.m.s/rad, fc = 3 N.m, general disturbance, at rest.</p>\n",
        )
        .to_string()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let params = ArmParams::default();
        let arm = Arm::new(params.clone()).expect("the default parameters are valid");
        RobotArm3 {
            params,
            disturbance: 0,
            arm,
            tau: [0.0; 3],
            tau_ext: [0.0; 3],
            initialized: false,
        }
    }

    fn exit_initialization(&mut self, _start_time: f64) -> Result<(), String> {
        let preset = preset_from_value(self.disturbance)
            .ok_or_else(|| format!("disturbance = {} is out of range 0..=3", self.disturbance))?;
        let mut params = self.params.clone();
        if let Some(p) = preset {
            params = params.with_disturbance(p);
        }
        let arm = Arm::new(params.clone()).map_err(|e| e.to_string())?;
        self.params = params;
        self.arm = arm;
        self.initialized = true;
        Ok(())
    }

    fn check_restored(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        // Arm::new checks the plant's own parameters; the state must be finite and in bounds.
        Arm::new(self.arm.params().clone()).map_err(|e| e.to_string())?;
        // After exitInitializationMode the plant runs on the table's parameters (`tune` keeps
        // them equal); before it, the plant is rebuilt from the table then.
        if self.initialized && self.arm.params() != &self.params {
            return Err("the parameters and the plant's parameters differ".into());
        }
        if preset_from_value(self.disturbance).is_none() {
            return Err(format!(
                "disturbance = {} is out of range",
                self.disturbance
            ));
        }
        let x = self.arm.state();
        if x.iter()
            .chain(&self.tau)
            .chain(&self.tau_ext)
            .any(|v| !v.is_finite())
            || x.iter().any(|v| v.abs() > STATE_LIMIT)
            || !self.arm.time().is_finite()
        {
            return Err("the plant state or an input is not finite or out of bounds".into());
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if !self.initialized {
            return Err("doStep before exitInitializationMode".into());
        }
        let tau = self.tau.into();
        let tau_ext = self.tau_ext.into();
        match self.arm.step(t, h, &tau, &tau_ext) {
            Ok(()) => Ok(StepOutcome::Ok),
            // A caller error (bad h, non-finite input): fmi2Error.
            Err(e @ PlantError::InvalidInput { .. }) => Err(e.to_string()),
            // The plant could not take the step; it kept its state: fmi2Discard.
            Err(e) => Ok(StepOutcome::Discard(e.to_string())),
        }
    }

    /// tau, tau_ext, q, dq (value references 0..12, the first four families of the table)
    /// without the `Value` round trip; the rest through the table.
    #[inline]
    fn get_real_fast(&self, vr: usize) -> Option<f64> {
        // Ranges rather than `vr / 3` and `vr % 3`: no division per value.
        Some(match vr {
            0..3 => self.tau[vr],
            3..6 => self.tau_ext[vr - 3],
            6..9 => self.q_out(vr - 6),
            9..12 => self.dq_out(vr - 9),
            _ => return None,
        })
    }

    /// The inputs tau, tau_ext (value references 0..6). The setters' only check (finite) the
    /// runtime has made before calling.
    #[inline]
    fn set_real_fast(&mut self, vr: usize, x: f64) -> Option<Result<(), String>> {
        match vr {
            0..3 => self.tau[vr] = x,
            3..6 => self.tau_ext[vr - 3] = x,
            _ => return None,
        }
        Some(Ok(()))
    }

    /// The block fmi2GetReal: a run within tau, within tau_ext, or (once initialized, when they
    /// are the arm's state) within q, dq.
    #[inline]
    fn real_block(&self, first: usize, len: usize) -> Option<&[f64]> {
        let end = first.checked_add(len)?;
        match (first, end) {
            (0..3, ..=3) => Some(&self.tau[first..end]),
            (3..6, ..=6) => Some(&self.tau_ext[first - 3..end - 3]),
            (6..12, ..=12) if self.initialized => Some(&self.arm.state_ref()[first - 6..end - 6]),
            _ => None,
        }
    }

    /// The block fmi2SetReal: a run within tau or within tau_ext (their setters only store).
    #[inline]
    fn real_block_mut(&mut self, first: usize, len: usize) -> Option<&mut [f64]> {
        let end = first.checked_add(len)?;
        match (first, end) {
            (0..3, ..=3) => Some(&mut self.tau[first..end]),
            (3..6, ..=6) => Some(&mut self.tau_ext[first - 3..end - 3]),
            _ => None,
        }
    }

    /// The outputs q, dq are states: they do not depend on any input directly, so every
    /// directional derivative of an output with respect to an input is exactly 0.
    fn directional_derivative(
        &self,
        unknowns: &[usize],
        knowns: &[usize],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Option<Result<(), String>> {
        Some(
            check_derivative_lengths(unknowns, knowns, dv_known, dv_unknown).map(|()| {
                dv_unknown.fill(0.0);
            }),
        )
    }

    fn model_exchange() -> Option<fmi_runtime::ModelExchangeHooks<Self>> {
        Some(fmi_runtime::model_exchange::hooks::<Self>())
    }
}

/// Model Exchange (docs/FMI.md section 4a): the states are `q`, `dq`; their derivatives are
/// [`Arm::derivatives`], the function each RK4 stage of the co-simulation step evaluates, at
/// the time and state the importer set, with `tau + tau_ext` as set (held).
impl fmi_runtime::ModelExchange for RobotArm3 {
    const STATES: &'static [&'static str] = &["q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]"];

    fn state_derivatives() -> Vec<fmi_runtime::StateDerivative> {
        let joints = |family: &'static str| (0..3).map(move |i| elem(family, i).to_string());
        let all: Vec<String> = ["q", "dq", "tau", "tau_ext"]
            .iter()
            .flat_map(|f| joints(f))
            .collect();
        // At initialization ddq is computed from the start state and every parameter of the
        // equations (the presets set alpha and beta, `substeps` plays no part).
        let mut initial: Vec<String> = ["q0", "dq0", "tau", "tau_ext", "m", "l", "J"]
            .iter()
            .chain(&["fv", "fc", "alpha", "beta"])
            .flat_map(|f| joints(f))
            .collect();
        initial.extend(["g", "model", "disturbance"].map(String::from));
        let velocity = (0..3).map(|i| fmi_runtime::StateDerivative {
            description: format!(
                "Derivative of q[{}]: the angular velocity dq[{}]",
                i + 1,
                i + 1
            ),
            var_type: real_type(Some("AngularVelocity"), None),
            depends_on: vec![elem("dq", i).to_string()],
            initial_depends_on: vec![elem("dq0", i).to_string()],
        });
        let acceleration = (0..3).map(|i| fmi_runtime::StateDerivative {
            description: format!(
                "Derivative of dq[{}]: the angular acceleration from M ddq = tau + tau_ext - C dq - G - F - tau_d(t)",
                i + 1
            ),
            var_type: real_type(Some("AngularAcceleration"), None),
            depends_on: all.clone(),
            initial_depends_on: initial.clone(),
        });
        velocity.chain(acceleration).collect()
    }

    fn set_time(&mut self, t: f64) {
        self.arm.set_time(t);
    }

    fn continuous_states(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate().take(3) {
            *v = self.q_out(i);
        }
        for (i, v) in x.iter_mut().skip(3).enumerate() {
            *v = self.dq_out(i);
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        let x: [f64; 6] = x
            .try_into()
            .map_err(|_| format!("{} states given, the arm has 6", x.len()))?;
        let t = self.arm.time();
        self.arm.set_state(x, t).map_err(|e| e.to_string())
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), String> {
        let (tau, tau_ext) = (self.tau.into(), self.tau_ext.into());
        let d = if self.initialized {
            self.arm.derivatives(&tau, &tau_ext)
        } else {
            // Initialization Mode: the start state and the parameters as the run will take
            // them (the disturbance preset applied), at the start time.
            let mut params = self.params.clone();
            if let Some(Some(p)) = preset_from_value(self.disturbance) {
                params = params.with_disturbance(p);
            }
            let mut arm = Arm::new(params).map_err(|e| e.to_string())?;
            arm.set_time(self.arm.time());
            arm.derivatives(&tau, &tau_ext)
        };
        let d = d.map_err(|e| e.to_string())?;
        for (o, v) in dx.iter_mut().zip(d) {
            *o = v;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        check_declared_types, check_declared_types_exist, check_rows_are_described,
        check_variabilities, find, int, names, per_joint_names, real, refused_after_initialization,
        set,
    };

    fn table() -> Vec<Row> {
        RobotArm3::variables()
    }

    #[test]
    fn a_restored_state_whose_parameters_and_plant_differ_is_refused() {
        let mut m = RobotArm3::new(None);
        m.exit_initialization(0.0).unwrap();
        assert_eq!(m.check_restored(), Ok(()));
        // What a crafted state could hold: the table says g = 1, the plant runs on 9.81.
        m.params.g = 1.0;
        assert_eq!(
            m.check_restored(),
            Err("the parameters and the plant's parameters differ".to_string())
        );
        // Before initialization the plant is rebuilt from the parameters, so they may differ.
        let mut fresh = RobotArm3::new(None);
        fresh.params.g = 1.0;
        assert_eq!(fresh.check_restored(), Ok(()));
    }

    #[test]
    fn table_has_the_public_names_once_each_with_unit_descriptions() {
        let t = table();
        let mut want = per_joint_names(&["tau", "tau_ext", "q", "dq"]);
        want.extend(["model", "disturbance", "substeps"].map(String::from));
        want.extend(per_joint_names(&["m", "l", "J"]));
        want.push("g".into());
        want.extend(per_joint_names(&["fv", "fc", "alpha", "beta", "q0", "dq0"]));
        assert_eq!(names(&t), want);
        check_rows_are_described(&t);
        for v in &t {
            assert!(v.depends_on.is_empty(), "{} depends on inputs", v.name);
        }
        for name in ["tau[1]", "tau_ext[3]"] {
            assert_eq!(find(&t, name).causality, Causality::Input);
        }
        check_declared_types(
            &t,
            &[
                ("tau[1]", "Torque"),
                ("tau_ext[3]", "Torque"),
                ("q[2]", "Angle"),
                ("dq[3]", "AngularVelocity"),
            ],
        );
        check_variabilities(
            &t,
            &[
                ("model", Variability::Fixed),
                ("substeps", Variability::Fixed),
                ("m[1]", Variability::Fixed),
                ("q0[2]", Variability::Fixed),
                ("fv[1]", Variability::Tunable),
                ("alpha[3]", Variability::Tunable),
                ("g", Variability::Tunable),
            ],
        );
        check_declared_types_exist::<RobotArm3>();
    }

    #[test]
    fn start_values_equal_plant_defaults() {
        let m = RobotArm3::new(None);
        let d = ArmParams::default();
        for i in 0..3 {
            let n = |b: &str| format!("{b}[{}]", i + 1);
            assert_eq!(real(&m, &n("m")), d.m[i]);
            assert_eq!(real(&m, &n("l")), d.l[i]);
            assert_eq!(real(&m, &n("J")), d.j[i]);
            assert_eq!(real(&m, &n("fv")), d.fv[i]);
            assert_eq!(real(&m, &n("fc")), d.fc[i]);
            assert_eq!(real(&m, &n("alpha")), DisturbancePreset::General.alpha()[i]);
            assert_eq!(real(&m, &n("beta")), 1.0);
            assert_eq!(real(&m, &n("q0")), 0.0);
            assert_eq!(real(&m, &n("dq0")), 0.0);
            assert_eq!(real(&m, &n("tau")), 0.0);
            assert_eq!(real(&m, &n("tau_ext")), 0.0);
            assert_eq!(real(&m, &n("q")), 0.0);
            assert_eq!(real(&m, &n("dq")), 0.0);
        }
        assert_eq!(real(&m, "g"), 9.8);
        assert_eq!(int(&m, "model"), 1);
        assert_eq!(int(&m, "disturbance"), 0);
        assert_eq!(int(&m, "substeps"), 1);
    }

    #[test]
    fn bad_values_are_refused_with_name_and_range() {
        let mut m = RobotArm3::new(None);
        let before = m.params.clone();
        for (name, x, needle) in [
            ("tau[1]", Value::Real(f64::NAN), "finite"),
            ("tau_ext[2]", Value::Real(f64::INFINITY), "finite"),
            ("m[1]", Value::Real(0.0), "> 0"),
            ("l[2]", Value::Real(-1.0), "> 0"),
            ("J[3]", Value::Real(f64::NAN), "finite"),
            ("g", Value::Real(-1.0), ">= 0"),
            ("fv[2]", Value::Real(-0.5), ">= 0"),
            ("fc[3]", Value::Real(f64::NEG_INFINITY), "finite"),
            ("alpha[1]", Value::Real(f64::NAN), "finite"),
            ("beta[2]", Value::Real(f64::INFINITY), "finite"),
            ("q0[1]", Value::Real(1e4), "1000"),
            ("dq0[3]", Value::Real(-2e3), "1000"),
            ("substeps", Value::Integer(0), "1..=1000"),
            ("substeps", Value::Integer(1001), "1..=1000"),
            ("model", Value::Integer(0), "1 (paper)"),
            ("model", Value::Integer(4), "3 (elbow)"),
            ("disturbance", Value::Integer(-1), "0 (custom)"),
            ("disturbance", Value::Integer(4), "3 (large)"),
            ("m[2]", Value::Integer(3), "Real"),
            ("model", Value::Real(1.0), "Integer"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        }
        assert_eq!(m.params, before);
        assert_eq!((m.tau, m.tau_ext, m.disturbance), ([0.0; 3], [0.0; 3], 0));
    }

    #[test]
    fn set_then_get_by_name_and_exit_initialization_builds_the_plant() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "model", Value::Integer(3)).unwrap();
        set(&mut m, "substeps", Value::Integer(4)).unwrap();
        set(&mut m, "m[2]", Value::Real(2.5)).unwrap();
        set(&mut m, "J[1]", Value::Real(1.5)).unwrap();
        set(&mut m, "q0[2]", Value::Real(0.3)).unwrap();
        set(&mut m, "dq0[3]", Value::Real(-0.2)).unwrap();
        set(&mut m, "alpha[2]", Value::Real(2.0)).unwrap();
        assert_eq!(int(&m, "model"), 3);
        assert_eq!(real(&m, "m[2]"), 2.5);
        // Before initialization the outputs show the initial state.
        assert_eq!(real(&m, "q[2]"), 0.3);
        assert_eq!(real(&m, "dq[3]"), -0.2);
        m.exit_initialization(0.0).unwrap();
        let p = m.arm().params();
        assert_eq!(p.model, ArmModel::Elbow);
        assert_eq!((p.substeps, p.m[1], p.j[0]), (4, 2.5, 1.5));
        // disturbance = 0 (custom) keeps alpha as set.
        assert_eq!(p.alpha, [0.8, 2.0, 4.5]);
        assert_eq!(m.arm().state(), [0.0, 0.3, 0.0, 0.0, 0.0, -0.2]);
        assert_eq!(real(&m, "q[2]"), 0.3);
    }

    #[test]
    fn disturbance_preset_overwrites_alpha_beta_at_initialization() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "alpha[1]", Value::Real(9.0)).unwrap();
        set(&mut m, "beta[1]", Value::Real(2.0)).unwrap();
        set(&mut m, "disturbance", Value::Integer(3)).unwrap();
        m.exit_initialization(0.0).unwrap();
        assert_eq!(m.arm().params().alpha, [37.0, 118.0, 118.0]);
        assert_eq!(m.arm().params().beta, [1.0; 3]);
        assert_eq!(real(&m, "alpha[2]"), 118.0);
        let mut n = RobotArm3::new(None);
        set(&mut n, "disturbance", Value::Integer(1)).unwrap();
        n.exit_initialization(0.0).unwrap();
        assert_eq!(n.arm().params().alpha, [0.0; 3]);
    }

    #[test]
    fn steps_equal_arm_step_exactly() {
        let mut m = RobotArm3::new(None);
        set(&mut m, "substeps", Value::Integer(2)).unwrap();
        set(&mut m, "dq0[1]", Value::Real(0.4)).unwrap();
        m.exit_initialization(0.0).unwrap();
        let mut arm = Arm::new(ArmParams {
            substeps: 2,
            dq0: [0.4, 0.0, 0.0],
            ..ArmParams::default()
        })
        .unwrap();
        let h = 1e-3;
        for k in 0..5 {
            let t = k as f64 * h;
            let tau = [10.0 + k as f64, -3.0, 2.0];
            let ext = [0.0, 0.5 * k as f64, -1.0];
            for i in 0..3 {
                set(&mut m, &format!("tau[{}]", i + 1), Value::Real(tau[i])).unwrap();
                set(&mut m, &format!("tau_ext[{}]", i + 1), Value::Real(ext[i])).unwrap();
            }
            assert_eq!(m.do_step(t, h), Ok(StepOutcome::Ok));
            arm.step(t, h, &tau.into(), &ext.into()).unwrap();
            let x = arm.state();
            for i in 0..3 {
                assert_eq!(real(&m, &format!("q[{}]", i + 1)), x[i]);
                assert_eq!(real(&m, &format!("dq[{}]", i + 1)), x[3 + i]);
            }
        }
        assert_ne!(arm.state()[3], 0.4);
    }

    #[test]
    fn fixed_parameters_refused_and_tunables_take_effect_after_initialization() {
        let mut m = RobotArm3::new(None);
        m.exit_initialization(0.0).unwrap();
        for (name, x) in [
            ("m[1]", Value::Real(3.0)),
            ("model", Value::Integer(2)),
            ("substeps", Value::Integer(2)),
            ("q0[1]", Value::Real(0.1)),
            ("disturbance", Value::Integer(2)),
        ] {
            let err = refused_after_initialization::<RobotArm3>(name, x);
            assert!(
                err.contains(name) && err.contains("Fixed parameter"),
                "{err}"
            );
        }
        let mut a = m.clone();
        set(&mut a, "fv[1]", Value::Real(0.0)).unwrap();
        set(&mut a, "alpha[1]", Value::Real(50.0)).unwrap();
        assert_eq!(a.arm().params().fv[0], 0.0);
        assert_eq!(a.arm().params().alpha[0], 50.0);
        set(&mut a, "tau[1]", Value::Real(5.0)).unwrap();
        set(&mut m, "tau[1]", Value::Real(5.0)).unwrap();
        a.do_step(0.0, 1e-3).unwrap();
        m.do_step(0.0, 1e-3).unwrap();
        assert_ne!(a.arm().state(), m.arm().state());
    }

    #[test]
    fn diverging_step_is_discarded_and_state_kept() {
        let mut m = RobotArm3::new(None);
        m.exit_initialization(0.0).unwrap();
        m.do_step(0.0, 1e-3).unwrap();
        let before = m.arm().clone();
        set(&mut m, "tau[2]", Value::Real(1e12)).unwrap();
        match m.do_step(1e-3, 1e-3) {
            Ok(StepOutcome::Discard(msg)) => assert!(msg.contains("state kept"), "{msg}"),
            other => panic!("expected Discard, got {other:?}"),
        }
        assert_eq!(m.arm(), &before);
        // A bad step size is a caller error.
        assert!(m.do_step(1e-3, 0.0).is_err());
        assert_eq!(m.arm(), &before);
    }

    #[test]
    fn directional_derivatives_of_outputs_are_zero() {
        let m = RobotArm3::new(None);
        let mut out = [7.0; 6];
        m.directional_derivative(&[6, 7, 8, 9, 10, 11], &[0, 3], &[1.0, 1.0], &mut out)
            .expect("an exact derivative")
            .unwrap();
        assert_eq!(out, [0.0; 6]);
        assert!(
            m.directional_derivative(&[6], &[0], &[1.0, 2.0], &mut [0.0])
                .expect("an exact derivative")
                .is_err()
        );
    }

    #[test]
    fn enum_types_list_every_value_the_setters_accept() {
        let types = RobotArm3::enum_types();
        let model = types.iter().find(|e| e.name == "ArmModel").unwrap();
        let values: Vec<i32> = model.items.iter().map(|i| i.value).collect();
        assert_eq!(values, [1, 2, 3]);
        for item in model.items {
            assert_eq!(model_from_value(item.value).unwrap().to_string(), item.name);
        }
        let dist = types
            .iter()
            .find(|e| e.name == "DisturbancePreset")
            .unwrap();
        let names: Vec<&str> = dist.items.iter().map(|i| i.name).collect();
        assert_eq!(names, ["custom", "none", "general", "large"]);
        assert!(RobotArm3::documentation_html().contains("RK4"));
    }
    /// The fast fmi2GetReal/SetReal paths answer as the table's getters and setters.
    #[test]
    fn fast_real_paths_agree_with_the_table() {
        crate::test_support::fast_real_paths_agree_with_the_table::<RobotArm3>();
    }

    /// The runs a master moves in the paper's loop are blocks: tau in, q and dq out (the
    /// latter once initialized, when they are the arm's state).
    #[test]
    fn the_loops_runs_are_blocks() {
        let mut m = RobotArm3::new(None);
        assert!(
            m.real_block(6, 6).is_none(),
            "q0, dq0 are parameters before initialization"
        );
        m.exit_initialization(0.0).unwrap();
        assert_eq!(m.real_block(6, 6).map(|b| b.len()), Some(6));
        assert_eq!(m.real_block_mut(0, 3).map(|b| b.len()), Some(3));
        assert!(m.real_block_mut(2, 2).is_none() && m.real_block_mut(6, 1).is_none());
        assert!(m.real_block(11, 2).is_none());
    }
}
