//! The RbfSmc unit: the RBF neural-network adaptive sliding-mode controller of
//! [`robotarm::control::rbf`] (docs/MODEL.md section 2a) as an FMI 2.0 co-simulation unit.
//!
//! Inputs `q[i]`, `dq[i]` and, with `reference = 2` (external), `qd[i]`, `dqd[i]`, `ddqd[i]`;
//! outputs `tau[i]`, `e[i]`, `r[i]`, `fhat[i]`, a pure function of the weights W and the current
//! inputs (direct feedthrough), computed in `calculate`. W changes only in doStep:
//! `W <- W + h Gamma phi r` with phi and r of the communication point the step starts from.
//! With `reference = 1` (internal) the reference is `q_d,i = A_i sin(omega t)` at the model's
//! current communication point and the reference inputs are ignored.
//!
//! The inputs, reference, output and gain rows, the fast paths and the directional derivatives
//! are those every controller unit shares, in [`crate::controller`]; this file adds the
//! network's parameters and its doStep.

use crate::controller::{
    ControllerUnit, DQ, DQD, INPUT_FAMILIES, Io, Q, QD, TauTerms, controller_model_items,
    finite_output, gain_rows, impl_controller_unit, io_rows, reference_enum, reference_rows,
};
use crate::table::{
    NON_NEGATIVE, POSITIVE, bounded, elem, finite_real, integer, real_in, real_type, row,
};
use fmi_runtime::{
    Causality, CoSimModel, EnumItem, EnumType, StepOutcome, Value, VarType, Variability, Variable,
};
use robotarm::control::rbf::{WIDTH_RULE, usable_width};
use robotarm::control::{
    Basis, CAPACITY, ControlOutput, INPUTS, RbfParams, RbfSmc as Controller, RobustTerm,
};
use serde::{Deserialize, Serialize};

/// The RBF-NN SMC unit: the controller (parameters + weights), its inputs and its outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RbfSmc {
    ctrl: Controller,
    io: Io,
    /// The outputs at the current state, inputs and time (set by `calculate`).
    out: ControlOutput,
    /// The basis `out` was formed from, so that doStep adapts W without evaluating the network
    /// again (valid while `fresh`; not part of the serialized state, rebuilt when needed).
    #[serde(skip)]
    basis: Basis,
    /// `out` and `basis` belong to the current W, parameters, inputs and communication point:
    /// set by `calculate`, cleared by every write through the table ([`RbfSmc::params`],
    /// [`ControllerUnit::io_mut`]) and by doStep.
    #[serde(skip)]
    fresh: bool,
    /// Upper bounds on `sum_j |W_ij|` over the used nodes, per joint, for the current W: doStep
    /// grows them by the most a step can add and so bounds the outputs without a pass over W
    /// or a copy of it ([`RbfSmc::grown_bounds`]). Only doStep changes W, and `nodes` is fixed
    /// once the run (and so the bounds) exists, so no parameter write invalidates them; each
    /// step grows them with the Gamma of that step. `None` when not known (before the first
    /// step, a restored state, a step whose sums overflowed): the next step sums W exactly.
    /// Not part of the serialized state.
    #[serde(skip)]
    w_bounds: Option<[f64; 3]>,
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
        description: "(epsN + bd) sat(r / phi): boundary layer of half-width phi",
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

fn robust_from_value(v: i32) -> Option<RobustTerm> {
    match v {
        1 => Some(RobustTerm::Sign),
        2 => Some(RobustTerm::Saturation),
        3 => Some(RobustTerm::None),
        _ => None,
    }
}

/// Network inputs d = 1..5: name and declared type (which carries the unit).
const NETWORK_INPUTS: [(&str, &str); INPUTS] = [
    ("e", "Angle"),
    ("de", "AngularVelocity"),
    ("q_d", "Angle"),
    ("dq_d", "AngularVelocity"),
    ("ddq_d", "AngularAcceleration"),
];
const NETWORK_UNITS: [&str; INPUTS] = ["rad", "rad/s", "rad", "rad/s", "rad/s2"];

impl_controller_unit!(RbfSmc, 4);

impl RbfSmc {
    /// The controller (parameters and weights), for in-process users and tests.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    /// The current communication point [s].
    pub fn time(&self) -> f64 {
        self.io.t
    }

    /// True when the outputs with weights whose row sums `sum_j |W_ij|` are `w_sums`, the
    /// current inputs and any reference point the step can lead to are certainly finite, from
    /// the controller's torque bounds ([`Controller::torque_bounds`], which need every width
    /// usable: [`usable_width`], checked when set and when a state is restored) with
    /// `|q_d| <= |A|`, `|dq_d| <= |A omega|` (internal reference; external: the inputs). False
    /// means "evaluate to know".
    fn outputs_surely_finite(&self, w_sums: &[f64; 3]) -> bool {
        const LIMIT: f64 = 1e300;
        let io = &self.io;
        let lambda = &self.ctrl.params.lambda;
        let r_max: [f64; 3] = std::array::from_fn(|i| {
            let (qd, dqd) = if io.external() {
                (io.inputs[QD][i].abs(), io.inputs[DQD][i].abs())
            } else {
                let a = io.amplitude[i].abs();
                (a, a * io.omega.abs())
            };
            (dqd + io.inputs[DQ][i].abs()) + lambda[i] * (qd + io.inputs[Q][i].abs())
        });
        self.ctrl
            .torque_bounds(w_sums, &r_max)
            .iter()
            .all(|b| *b < LIMIT)
    }

    fn params(&mut self) -> &mut RbfParams {
        self.fresh = false;
        &mut self.ctrl.params
    }
}

type Row = Variable<RbfSmc>;

/// Name, description, unit, getter and setter of a scalar Real parameter (all >= 0).
type ScalarRow = (
    &'static str,
    &'static str,
    &'static str,
    fmi_runtime::Getter<RbfSmc>,
    fmi_runtime::Setter<RbfSmc>,
);

impl CoSimModel for RbfSmc {
    const MODEL_IDENTIFIER: &'static str = "RbfSmc";
    const DESCRIPTION: &'static str = "RBF neural-network adaptive sliding-mode controller for a 3-joint arm (the improved method: PSO-tuned centres and widths by default)";

    fn variables() -> Vec<Variable<Self>> {
        use Causality::Parameter;
        use Variability::{Fixed, Tunable};
        let mut v: Vec<Row> = io_rows(
            true,
            &INPUT_FAMILIES,
            TauTerms {
                per_joint: &[],
                shared: &["epsN", "bd", "robust", "phi"],
            },
        );
        v.extend(gain_rows());
        let scalars: [ScalarRow; 3] = [
            (
                "Gamma",
                "Adaptation gain Gamma of W <- W + h Gamma phi r (tunable) [N.m/rad, >= 0]",
                "N.m/rad",
                |s, _| Value::Real(s.ctrl.params.gamma),
                |s, _, x| {
                    s.params().gamma = real_in("Gamma", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
            (
                "epsN",
                "Robust gain epsN, the robust torque is (epsN + bd) s(r) (tunable) [N.m, >= 0]",
                "N.m",
                |s, _| Value::Real(s.ctrl.params.eps_n),
                |s, _, x| {
                    s.params().eps_n = real_in("epsN", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
            (
                "bd",
                "Disturbance bound bd, the robust torque is (epsN + bd) s(r) (tunable) [N.m, >= 0]",
                "N.m",
                |s, _| Value::Real(s.ctrl.params.bd),
                |s, _, x| {
                    s.params().bd = real_in("bd", x, |x| x >= 0.0, NON_NEGATIVE)?;
                    Ok(())
                },
            ),
        ];
        for (name, desc, unit, get, set) in scalars {
            v.push(row(
                name.into(),
                desc.into(),
                Parameter,
                Tunable,
                bounded(None, Some(unit), Some(0.0), None),
                0,
                get,
                Some(set),
            ));
        }
        v.push(row(
            "robust".into(),
            "Robust term s(r): 1 sign (default), 2 sat (boundary layer phi), 3 none (tunable) [-]"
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
                s.params().robust = robust_from_value(n).ok_or_else(|| {
                    format!("robust = {n} is out of range: must be 1 (sign), 2 (sat) or 3 (none)")
                })?;
                Ok(())
            }),
        ));
        v.push(row(
            "phi".into(),
            "Boundary-layer half-width of robust = 2 (sat): s(r) = sat(r / phi) (tunable) [rad/s, > 0]"
                .into(),
            Parameter,
            Tunable,
            bounded(Some("AngularVelocity"), None, Some(0.0), None),
            0,
            |s, _| Value::Real(s.ctrl.params.phi),
            Some(|s, _, x| {
                s.params().phi = real_in("phi", x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        ));
        v.push(row(
            "nodes".into(),
            format!(
                "Hidden nodes in use, 1..{CAPACITY}: the first `nodes` slots of c and b (fixed) [-]"
            ),
            Parameter,
            Fixed,
            VarType::Integer {
                min: Some(1),
                max: Some(CAPACITY as i32),
            },
            0,
            |s, _| Value::Integer(s.ctrl.params.nodes as i32),
            Some(|s, _, x| {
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
        for (d, (input, declared)) in NETWORK_INPUTS.iter().enumerate() {
            for j in 0..CAPACITY {
                v.push(row(
                    format!("c[{},{}]", d + 1, j + 1),
                    format!(
                        "Centre of node {} on network input {} ({input}); used when nodes >= {} (fixed) [{}]",
                        j + 1,
                        d + 1,
                        j + 1,
                        NETWORK_UNITS[d]
                    ),
                    Parameter,
                    Fixed,
                    real_type(Some(declared), None),
                    d * CAPACITY + j,
                    |s, k| Value::Real(s.ctrl.params.centers[k / CAPACITY][k % CAPACITY]),
                    Some(|s, k, x| {
                        let name = format!("c[{},{}]", k / CAPACITY + 1, k % CAPACITY + 1);
                        s.params().centers[k / CAPACITY][k % CAPACITY] = finite_real(&name, x)?;
                        Ok(())
                    }),
                ));
            }
        }
        for j in 0..CAPACITY {
            v.push(row(
                elem("b", j).to_string(),
                format!(
                    "Width of node {} in phi = exp(-||x - c||^2 / b^2); used when nodes >= {} (fixed) [units of the network inputs x, {WIDTH_RULE}]",
                    j + 1,
                    j + 1
                ),
                Parameter,
                Fixed,
                bounded(None, None, Some(0.0), None),
                j,
                |s, j| Value::Real(s.ctrl.params.widths[j]),
                Some(|s, j, x| {
                    let name = elem("b", j);
                    s.params().widths[j] = real_in(name, x, usable_width, WIDTH_RULE)?;
                    Ok(())
                }),
            ));
        }
        v.extend(reference_rows());
        v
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
            "<p>Per joint i, at each communication point t<sub>k</sub> (docs/MODEL.md 2a):</p>\n",
            "<pre>e_i    = q_d,i - q_i,   de_i = dq_d,i - dq_i,   r_i = de_i + Lambda_i e_i\n",
            "x_i    = [e_i, de_i, q_d,i, dq_d,i, ddq_d,i]\n",
            "phi_ij = exp(-||x_i - c_j||^2 / b_j^2),   j = 1..nodes\n",
            "fhat_i = sum_j W_ij phi_ij\n",
            "tau_i  = fhat_i + Kv_i r_i + (epsN + bd) s(r_i),   s = sgn | sat(r / phi) | 0  (robust = 1 | 2 | 3)\n",
            "doStep(t, h):  W_ij &lt;- W_ij + h Gamma phi_ij r_i   (after tau is formed),   W(0) = 0</pre>\n",
            "<p>The reference is internal, <code>q_d,i = A_i sin(omega t)</code>, ",
            "<code>dq_d,i = A_i omega cos(omega t)</code>, <code>ddq_d,i = -A_i omega<sup>2</sup> sin(omega t)</code> ",
            "at the current communication point, or with <code>reference</code> = 2 the inputs ",
            "<code>qd</code>, <code>dqd</code>, <code>ddqd</code>.</p>\n",
            "<p>The outputs are a pure function of W and the current inputs (direct feedthrough from ",
            "q and dq): setting inputs and reading outputs several times at one communication point ",
            "always gives the same answer. W changes only in doStep; a step after which W or the ",
            "outputs would not be finite is discarded and the state kept. The directional derivatives ",
            "of the outputs with respect to the inputs are exact (the sgn term contributes 0).</p>\n",
            "<p>Defaults (the paper's improved method): 9 nodes with centres and widths tuned by ",
            "particle swarm optimisation, Gamma = 100, Kv = 50, Lambda = 5, epsN = 0.3, bd = 0.1, ",
            "sgn, phi = 0.05, A = 0.2 rad, omega = 1 rad/s. The plain baseline is nodes = 7, ",
            "c[d,j] = 0.1 (-1.5 + 0.5 (j-1)), b = 10, Gamma = 15.</p>\n",
            "<p>Example check value: at t = 0 with q = dq = 0 and W = 0, r_i = 0.2 and ",
            "tau_i = 50 * 0.2 + 0.4 = 10.4 N.m.</p>\n",
        )
        .to_string()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let ctrl = Controller::new(RbfParams::default()).expect("the default parameters are valid");
        let io = Io::default();
        let (out, basis) =
            ctrl.output_with_basis(&io.inputs[Q].into(), &io.inputs[DQ].into(), &io.ref_point());
        Self {
            ctrl,
            io,
            out,
            basis,
            fresh: true,
            w_bounds: None,
        }
    }

    fn calculate(&mut self) {
        self.out = self.ctrl.output_into(
            &self.io.inputs[Q].into(),
            &self.io.inputs[DQ].into(),
            &self.io.ref_point(),
            &mut self.basis,
        );
        self.fresh = true;
    }

    fn check_restored(&self) -> Result<(), String> {
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        crate::controller::check_io(&self.io)?;
        if self.ctrl.weights.iter().flatten().any(|w| !w.is_finite()) {
            return Err("the network weights are not finite".into());
        }
        Ok(())
    }

    /// The sample is taken at the model's communication point (which the runtime has checked
    /// `t` against), so the torque formed here is the `tau` the master read.
    ///
    /// One network evaluation per step at most: the outputs and basis of the last `calculate`
    /// are the sample when nothing changed since (the runtime calculates before every step), and
    /// W is adapted from them in place. Usually the kept bounds on `sum_j |W_ij|`, grown by this
    /// step, already show that W and the outputs stay finite; otherwise W is adapted in the pass
    /// that also sums |W| exactly, and a copy taken first is put back when the step is
    /// discarded, so the state is kept. The
    /// parameters are not validated here: each is checked when set, the fixed ones (nodes, c,
    /// b) are frozen after exitInitializationMode validated the whole set, and a restored state
    /// is checked by `check_restored`. The outputs at `t + h` are calculated when next read,
    /// with the inputs of that point; here they are only bounded (and evaluated if the bound is
    /// not conclusive), so that a step after which they would not be finite is still discarded.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if let Some(discard) = self.step_sample()? {
            return Ok(discard);
        }
        // The usual case: the bounds kept from earlier steps, grown by this step, show that W
        // and the outputs stay finite, so W is adapted in place with no copy and no sums.
        if let Some(bounds) = self.w_bounds {
            let grown = self.ctrl.grown_weight_bounds(bounds, h, &self.out.r);
            if self.outputs_surely_finite(&grown) {
                self.ctrl
                    .adapt_in_place(h, &self.out.r, &self.basis)
                    .map_err(|e| e.to_string())?;
                self.w_bounds = Some(grown);
                self.io.t = t + h;
                self.fresh = false;
                return Ok(StepOutcome::Ok);
            }
        }
        // Otherwise: adapt with the exact sums, keeping a copy of W to put back on a discard.
        let before = self.ctrl.weights;
        let w_sums = self
            .ctrl
            .adapt_from(h, &self.out.r, &self.basis)
            .map_err(|e| e.to_string())?;
        if !(w_sums.iter().all(|s| s.is_finite()) || self.ctrl.weights_finite()) {
            self.ctrl.weights = before;
            return Ok(StepOutcome::Discard(format!(
                "the network weights would become non-finite in the step from t = {t} by {h}; state kept"
            )));
        }
        if !self.outputs_surely_finite(&w_sums) {
            // Rare (huge weights or gains): evaluate the outputs at t + h exactly, as a step
            // after which they would not be finite is discarded.
            let out = self.ctrl.output(
                &self.io.inputs[Q].into(),
                &self.io.inputs[DQ].into(),
                &self.io.ref_point_at(t + h),
            );
            if !finite_output(&out) {
                self.ctrl.weights = before;
                return Ok(StepOutcome::Discard(format!(
                    "the outputs would become non-finite in the step from t = {t} by {h}; state kept"
                )));
            }
        }
        // The exact sums are the next steps' bounds (when they did not overflow).
        self.w_bounds = w_sums.iter().all(|s| s.is_finite()).then_some(w_sums);
        self.io.t = t + h;
        self.fresh = false;
        Ok(StepOutcome::Ok)
    }

    controller_model_items!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::N_INPUT_ROWS;
    use crate::test_support::{
        check_declared_types, check_declared_types_exist, check_rows_are_described,
        check_variabilities, elem, get, names, per_joint_names, real, refused_after_initialization,
        set_and_calculate as set, set_inputs,
    };
    use robotarm::control::SineReference;

    fn table() -> Vec<Row> {
        RbfSmc::variables()
    }

    fn vr(name: &str) -> usize {
        crate::test_support::vr::<RbfSmc>(name)
    }

    #[test]
    fn table_layout_names_types_and_dependencies() {
        let t = table();
        let mut want = per_joint_names(&[
            "q", "dq", "qd", "dqd", "ddqd", "tau", "e", "r", "fhat", "Kv", "Lambda",
        ]);
        want.extend(["Gamma", "epsN", "bd", "robust", "phi", "nodes"].map(String::from));
        for d in 1..=5 {
            want.extend((1..=16).map(|j| format!("c[{d},{j}]")));
        }
        want.extend((1..=16).map(|j| format!("b[{j}]")));
        want.extend(["A[1]", "A[2]", "A[3]", "omega", "reference"].map(String::from));
        assert_eq!(names(&t), want);
        check_rows_are_described(&t);
        for (name, deps) in [
            (
                "tau[2]",
                vec!["q[2]", "dq[2]", "qd[2]", "dqd[2]", "ddqd[2]"],
            ),
            (
                "fhat[3]",
                vec!["q[3]", "dq[3]", "qd[3]", "dqd[3]", "ddqd[3]"],
            ),
            ("e[1]", vec!["q[1]", "qd[1]"]),
            ("r[1]", vec!["q[1]", "dq[1]", "qd[1]", "dqd[1]"]),
        ] {
            assert_eq!(t[vr(name)].depends_on, deps, "{name}");
        }
        check_declared_types(
            &t,
            &[
                ("q[1]", "Angle"),
                ("dq[1]", "AngularVelocity"),
                ("qd[2]", "Angle"),
                ("dqd[3]", "AngularVelocity"),
                ("ddqd[1]", "AngularAcceleration"),
                ("tau[3]", "Torque"),
                ("fhat[1]", "Torque"),
                ("e[2]", "Angle"),
                ("r[2]", "AngularVelocity"),
                ("c[2,5]", "AngularVelocity"),
                ("c[5,1]", "AngularAcceleration"),
            ],
        );
        check_variabilities(
            &t,
            &[
                ("Kv[1]", Variability::Tunable),
                ("Lambda[2]", Variability::Tunable),
                ("Gamma", Variability::Tunable),
                ("epsN", Variability::Tunable),
                ("bd", Variability::Tunable),
                ("robust", Variability::Tunable),
                ("phi", Variability::Tunable),
                ("nodes", Variability::Fixed),
                ("c[1,1]", Variability::Fixed),
                ("b[16]", Variability::Fixed),
                ("reference", Variability::Fixed),
            ],
        );
        check_declared_types_exist::<RbfSmc>();
        let robust = &RbfSmc::enum_types()[0];
        for item in robust.items {
            assert_eq!(
                robust_value(robust_from_value(item.value).unwrap()),
                item.value
            );
        }
        assert!(robust_from_value(0).is_none() && robust_from_value(4).is_none());
    }

    #[test]
    fn start_values_are_the_library_defaults() {
        let m = RbfSmc::new(None);
        let d = RbfParams::default();
        let set = robotarm::control::improved_centre_set();
        assert_eq!(d.centre_set(), set);
        assert_eq!(get(&m, "nodes"), Value::Integer(set.nodes as i32));
        for dd in 0..INPUTS {
            for j in 0..CAPACITY {
                // every slot, also those past `nodes`, carries the default's value
                assert_eq!(
                    real(&m, &format!("c[{},{}]", dd + 1, j + 1)),
                    set.centres[dd][j]
                );
            }
        }
        for j in 0..CAPACITY {
            assert_eq!(real(&m, &elem("b", j)), set.widths[j]);
        }
        for i in 0..3 {
            assert_eq!(real(&m, &elem("Kv", i)), d.kv[i]);
            assert_eq!(real(&m, &elem("Lambda", i)), d.lambda[i]);
            assert_eq!(
                real(&m, &elem("A", i)),
                SineReference::default().amplitude[i]
            );
        }
        assert_eq!(real(&m, "Gamma"), d.gamma);
        assert_eq!(real(&m, "epsN"), d.eps_n);
        assert_eq!(real(&m, "bd"), d.bd);
        assert_eq!(real(&m, "phi"), d.phi);
        assert_eq!(real(&m, "omega"), SineReference::default().omega);
        assert_eq!(get(&m, "robust"), Value::Integer(robust_value(d.robust)));
        assert_eq!(get(&m, "reference"), Value::Integer(1));
        assert_eq!(m.controller().params, d);
        assert_eq!(m.controller().weights, [[0.0; CAPACITY]; 3]);
    }

    #[test]
    fn check_value_through_the_table() {
        // docs/MODEL.md section 2a: t = 0, q = dq = 0, W = 0 -> r_i = 0.2,
        // tau_i = 50 * 0.2 + 0.4 = 10.4.
        let mut m = RbfSmc::new(None);
        m.exit_initialization(0.0).unwrap();
        for i in 0..3 {
            assert!((real(&m, &elem("tau", i)) - 10.4).abs() < 1e-12);
            assert!((real(&m, &elem("r", i)) - 0.2).abs() < 1e-15);
            assert_eq!(real(&m, &elem("e", i)), 0.0);
            assert_eq!(real(&m, &elem("fhat", i)), 0.0);
        }
        // the start time is the model's time: at t = pi/2 the reference is at its peak
        let mut m = RbfSmc::new(None);
        m.exit_initialization(std::f64::consts::FRAC_PI_2).unwrap();
        assert!((real(&m, "e[1]") - 0.2).abs() < 1e-15);
    }

    #[test]
    fn plain_baseline_through_the_table_is_the_library_baseline() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "nodes", Value::Integer(7)).unwrap();
        set(&mut m, "Gamma", Value::Real(15.0)).unwrap();
        for j in 1..=CAPACITY {
            // docs/MODEL.md section 2a: c_{d,j} = 0.1 (-1.5 + 0.5 (j-1)) for j = 1..7; the
            // library's unused slots repeat node 7, and so do these.
            let c = 0.1 * (-1.5 + 0.5 * (j.min(7) - 1) as f64);
            for d in 1..=INPUTS {
                set(&mut m, &format!("c[{d},{j}]"), Value::Real(c)).unwrap();
            }
            set(&mut m, &format!("b[{j}]"), Value::Real(10.0)).unwrap();
        }
        assert_eq!(m.controller().params, RbfParams::plain_baseline());
        // Setting only the 7 nodes in use gives the same controller behaviour.
        let mut n = RbfSmc::new(None);
        set(&mut n, "nodes", Value::Integer(7)).unwrap();
        set(&mut n, "Gamma", Value::Real(15.0)).unwrap();
        for j in 1..=7 {
            let c = 0.1 * (-1.5 + 0.5 * (j - 1) as f64);
            for d in 1..=INPUTS {
                set(&mut n, &format!("c[{d},{j}]"), Value::Real(c)).unwrap();
            }
            set(&mut n, &format!("b[{j}]"), Value::Real(10.0)).unwrap();
        }
        m.exit_initialization(0.0).unwrap();
        n.exit_initialization(0.0).unwrap();
        for k in 0..10 {
            let t = m.time();
            set_inputs(&mut m, [0.01 * k as f64, 0.0, -0.02], [0.0, 0.1, 0.0]);
            set_inputs(&mut n, [0.01 * k as f64, 0.0, -0.02], [0.0, 0.1, 0.0]);
            m.do_step(t, 1e-2).unwrap();
            n.do_step(t, 1e-2).unwrap();
        }
        assert_eq!(m.controller().weights, n.controller().weights);
        assert!(m.controller().weights[0][0] != 0.0);
    }

    #[test]
    fn steps_equal_library_output_plus_advance() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "robust", Value::Integer(2)).unwrap();
        m.exit_initialization(0.0).unwrap();
        let mut c = Controller::new(RbfParams {
            robust: RobustTerm::Saturation,
            ..RbfParams::default()
        })
        .unwrap();
        let sr = SineReference::default();
        let h = 1e-3;
        for k in 0..40 {
            let t = m.time();
            assert!(
                (t - k as f64 * h).abs() < 1e-12,
                "time is kept by the model"
            );
            let q = [0.01 * k as f64, -0.002 * k as f64, 0.0];
            let dq = [0.1, 0.0, -0.05 * (k % 4) as f64];
            set_inputs(&mut m, q, dq);
            let rf = sr.at(t);
            let want = c.output(&q.into(), &dq.into(), &rf);
            for i in 0..3 {
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i]);
                assert_eq!(real(&m, &elem("e", i)), want.e[i]);
                assert_eq!(real(&m, &elem("r", i)), want.r[i]);
                assert_eq!(real(&m, &elem("fhat", i)), want.fhat[i]);
            }
            assert_eq!(m.do_step(t, h), Ok(StepOutcome::Ok));
            c.advance(h, &q.into(), &dq.into(), &rf).unwrap();
            assert_eq!(m.controller(), &c);
        }
        assert!(real(&m, "fhat[1]").abs() > 0.0, "the network has learnt");
        // the outputs after the step, calculated as the runtime does before the next read, are
        // those of the new time and weights
        m.calculate();
        let want = c.output(
            &m.io.inputs[Q].into(),
            &m.io.inputs[DQ].into(),
            &sr.at(m.time()),
        );
        assert_eq!(real(&m, "tau[2]"), want.tau[1]);
    }

    #[test]
    fn outputs_are_repeatable_between_sets_at_one_time_point() {
        let mut m = RbfSmc::new(None);
        m.exit_initialization(0.0).unwrap();
        for k in 0..5 {
            set_inputs(&mut m, [0.02 * k as f64, 0.0, 0.1], [0.0, -0.1, 0.05]);
            m.do_step(m.time(), 1e-2).unwrap();
        }
        let read = |m: &RbfSmc| -> Vec<f64> {
            table()
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .map(|v| match (v.get)(m, v.index) {
                    Value::Real(x) => x,
                    other => panic!("{other:?}"),
                })
                .collect()
        };
        let (a, b) = ([0.05, -0.01, 0.2], [0.3, 0.2, -0.1]);
        set_inputs(&mut m, a, b);
        let first = read(&m);
        let weights = m.controller().weights;
        set_inputs(&mut m, b, a);
        let other = read(&m);
        assert_ne!(first, other);
        set_inputs(&mut m, a, b);
        assert_eq!(read(&m), first);
        m.calculate();
        m.calculate();
        assert_eq!(read(&m), first);
        assert_eq!(
            m.controller().weights,
            weights,
            "reads and sets never adapt"
        );
    }

    #[test]
    fn external_reference_uses_the_inputs() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "reference", Value::Integer(2)).unwrap();
        m.exit_initialization(3.0).unwrap();
        set(&mut m, "qd[1]", Value::Real(0.1)).unwrap();
        set(&mut m, "dqd[1]", Value::Real(0.05)).unwrap();
        // r = 0.05 + 5 * 0.1 = 0.55, tau = 50 * 0.55 + 0.4 (W = 0)
        assert!((real(&m, "r[1]") - 0.55).abs() < 1e-15);
        assert!((real(&m, "tau[1]") - 27.9).abs() < 1e-12);
        assert_eq!(real(&m, "tau[2]"), 0.0);
        let err = refused_after_initialization::<RbfSmc>("reference", Value::Integer(1));
        assert!(
            err.contains("reference") && err.contains("Fixed parameter"),
            "{err}"
        );
        // the internal reference ignores these inputs
        let mut n = RbfSmc::new(None);
        n.exit_initialization(0.0).unwrap();
        let before = real(&n, "tau[1]");
        set(&mut n, "qd[1]", Value::Real(0.1)).unwrap();
        assert_eq!(real(&n, "tau[1]"), before);
    }

    #[test]
    fn bad_values_are_refused_with_name_and_range() {
        let mut m = RbfSmc::new(None);
        let before = m.controller().clone();
        for (name, x, needle) in [
            ("nodes", Value::Integer(0), "1..=16"),
            ("nodes", Value::Integer(17), "1..=16"),
            ("nodes", Value::Integer(-3), "1..=16"),
            ("b[4]", Value::Real(0.0), "> 0"),
            ("b[16]", Value::Real(-0.5), "> 0"),
            ("b[1]", Value::Real(f64::NAN), "finite"),
            ("b[2]", Value::Real(1e-200), "b^2 neither 0 nor infinite"),
            ("b[3]", Value::Real(1e200), "b^2 neither 0 nor infinite"),
            ("Kv[2]", Value::Real(f64::NAN), "finite"),
            ("Kv[3]", Value::Real(-1.0), ">= 0"),
            ("Lambda[1]", Value::Real(f64::INFINITY), "finite"),
            ("Gamma", Value::Real(f64::NAN), "finite"),
            ("Gamma", Value::Real(-1.0), ">= 0"),
            ("epsN", Value::Real(-0.1), ">= 0"),
            ("bd", Value::Real(f64::NEG_INFINITY), "finite"),
            ("phi", Value::Real(0.0), "> 0"),
            ("c[1,1]", Value::Real(f64::INFINITY), "finite"),
            ("c[5,16]", Value::Real(f64::NAN), "finite"),
            ("robust", Value::Integer(0), "1 (sign)"),
            ("robust", Value::Integer(4), "3 (none)"),
            (
                "reference",
                Value::Integer(3),
                "1 (internal) or 2 (external)",
            ),
            ("q[1]", Value::Real(f64::NAN), "finite"),
            ("ddqd[3]", Value::Real(f64::INFINITY), "finite"),
            ("A[2]", Value::Real(f64::NAN), "finite"),
            ("omega", Value::Integer(1), "Real"),
            ("nodes", Value::Real(9.0), "Integer"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(
                err.starts_with(name) && err.contains(needle),
                "{name}: {err}"
            );
        }
        assert_eq!(m.controller(), &before, "nothing changed");
        assert_eq!(m.io, Io::default());
    }

    #[test]
    fn fixed_parameters_are_frozen_and_tunables_take_effect() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "nodes", Value::Integer(16)).unwrap();
        m.exit_initialization(0.0).unwrap();
        assert_eq!(m.controller().params.nodes, 16);
        for (name, x) in [
            ("nodes", Value::Integer(4)),
            ("b[1]", Value::Real(2.0)),
            ("c[3,2]", Value::Real(0.0)),
            ("reference", Value::Integer(2)),
        ] {
            let err = refused_after_initialization::<RbfSmc>(name, x);
            assert!(
                err.contains(name) && err.contains("Fixed parameter"),
                "{err}"
            );
        }
        let tau = real(&m, "tau[1]");
        set(&mut m, "Gamma", Value::Real(20.0)).unwrap();
        set(&mut m, "Kv[1]", Value::Real(60.0)).unwrap();
        assert_eq!(m.controller().params.gamma, 20.0);
        // r = 0.2: tau rises by 10 * 0.2
        assert!((real(&m, "tau[1]") - (tau + 2.0)).abs() < 1e-12);
        set(&mut m, "robust", Value::Integer(3)).unwrap();
        assert!((real(&m, "tau[1]") - (tau + 2.0 - 0.4)).abs() < 1e-12);
    }

    #[test]
    fn exit_initialization_validates_the_whole_set() {
        // nodes and widths are checked together: a width past `nodes` may be anything the
        // setter accepts, but the setters accept no b <= 0, so force one in directly.
        let mut m = RbfSmc::new(None);
        m.ctrl.params.widths[2] = 0.0;
        let err = m.exit_initialization(0.0).unwrap_err();
        assert!(err.contains("b[3]"), "{err}");
        assert!(!m.io.initialized);
        m.ctrl.params.widths[2] = 1.0;
        m.exit_initialization(0.0).unwrap();
        assert!(m.io.initialized);
        assert!(
            RbfSmc::new(None).do_step(0.0, 1e-3).is_err(),
            "doStep first"
        );
    }

    #[test]
    fn diverging_step_is_discarded_and_state_kept() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "Gamma", Value::Real(1e308)).unwrap();
        for j in 1..=CAPACITY {
            // wide nodes: phi is about 1 wherever the inputs are
            set(&mut m, &format!("b[{j}]"), Value::Real(1e3)).unwrap();
        }
        m.exit_initialization(0.0).unwrap();
        // r = 0.2: W = 1e308 * 1e-3 * phi * 0.2, large but finite
        assert_eq!(m.do_step(0.0, 1e-3), Ok(StepOutcome::Ok));
        assert!(m.controller().weights[0][0] > 1e304);
        // r = 10.2 over a step of 1 s: W would overflow
        set(&mut m, "dq[1]", Value::Real(-10.0)).unwrap();
        let before = m.clone();
        match m.do_step(m.time(), 1.0) {
            Ok(StepOutcome::Discard(msg)) => assert!(msg.contains("state kept"), "{msg}"),
            other => panic!("expected a discard, got {other:?}"),
        }
        assert_eq!(m.controller(), before.controller(), "weights kept");
        assert_eq!(m.time(), before.time(), "time kept");
        assert_eq!(m.out, before.out, "outputs kept");
        // finite weights whose sum overflows: the outputs after the step would be infinite
        let mut n = RbfSmc::new(None);
        set(&mut n, "Gamma", Value::Real(1e308)).unwrap();
        for j in 1..=CAPACITY {
            set(&mut n, &format!("b[{j}]"), Value::Real(1e3)).unwrap();
        }
        n.exit_initialization(0.0).unwrap();
        set(&mut n, "dq[1]", Value::Real(-0.8)).unwrap();
        // r = 1: W_1j = 1e308 * phi_j each; 9 of them sum past f64::MAX
        let before = n.clone();
        match n.do_step(0.0, 1.0) {
            Ok(StepOutcome::Discard(msg)) => {
                assert!(
                    msg.contains("outputs") && msg.contains("state kept"),
                    "{msg}"
                )
            }
            other => panic!("expected a discard, got {other:?}"),
        }
        assert_eq!(n.controller(), before.controller());
        // caller errors: a bad step size
        let kept = m.controller().clone();
        assert!(m.do_step(m.time(), 0.0).is_err());
        assert!(m.do_step(m.time(), f64::NAN).is_err());
        assert_eq!(m.controller(), &kept);
    }

    /// The steps the kept bounds on `sum_j |W_ij|` let skip the exact pass (all but the first)
    /// leave W, bit for bit, as the exact path does; a parameter write keeps them.
    #[test]
    fn kept_weight_bounds_hold_and_change_nothing() {
        let mut quick = RbfSmc::new(None);
        set(&mut quick, "Gamma", Value::Real(1e4)).unwrap();
        quick.exit_initialization(0.0).unwrap();
        let mut exact = quick.clone();
        let bits = |m: &RbfSmc| -> Vec<u64> {
            m.ctrl
                .weights
                .iter()
                .flatten()
                .map(|w| w.to_bits())
                .collect()
        };
        let mut quick_steps = 0;
        for k in 0..2000 {
            let x = 0.3 * (k as f64 * 0.01).sin();
            let v = 0.5 * (k as f64 * 0.013).cos();
            for m in [&mut quick, &mut exact] {
                set_inputs(m, [x, -x, 0.5 * x], [v, -0.2 * v, x]);
            }
            exact.w_bounds = None;
            quick_steps += usize::from(quick.w_bounds.is_some());
            assert_eq!(quick.do_step(quick.time(), 1e-3), Ok(StepOutcome::Ok));
            assert_eq!(exact.do_step(exact.time(), 1e-3), Ok(StepOutcome::Ok));
            assert_eq!(bits(&quick), bits(&exact), "step {k}");
            let bounds = quick.w_bounds.expect("kept");
            let n = quick.ctrl.params.nodes;
            for (i, row) in quick.ctrl.weights.iter().enumerate() {
                let sum: f64 = row[..n].iter().map(|w| w.abs()).sum();
                assert!(
                    bounds[i] >= sum,
                    "step {k} joint {i}: {} < {sum}",
                    bounds[i]
                );
            }
        }
        assert_eq!(quick_steps, 1999);
        assert!(quick.ctrl.weights[0][0] != 0.0);
        // A parameter write (here a tunable gain) keeps them: it does not change W.
        let kept = quick.w_bounds;
        set(&mut quick, "Gamma", Value::Real(10.0)).unwrap();
        assert_eq!(quick.w_bounds, kept);
    }

    /// Every output w.r.t. every input, analytic against a central difference through the
    /// table, for both reference sources and all robust terms.
    #[test]
    fn directional_derivative_equals_finite_differences() {
        let t = table();
        let outs: Vec<usize> = (N_INPUT_ROWS..N_INPUT_ROWS + 12).collect();
        for (reference, robust) in [(1, 2), (2, 2), (2, 1), (1, 3)] {
            let mut m = RbfSmc::new(None);
            set(&mut m, "robust", Value::Integer(robust)).unwrap();
            set(&mut m, "phi", Value::Real(1.0)).unwrap();
            set(&mut m, "reference", Value::Integer(reference)).unwrap();
            m.exit_initialization(0.0).unwrap();
            let inputs = [
                0.05, -0.02, 0.01, 0.3, 0.1, -0.2, 0.1, 0.15, -0.1, 0.2, 0.1, 0.05, -0.1, 0.2, 0.0,
            ];
            for (k, &x) in inputs.iter().enumerate() {
                set(&mut m, &t[k].name, Value::Real(x)).unwrap();
            }
            for _ in 0..50 {
                m.do_step(m.time(), 1e-2).unwrap();
            }
            assert!(real(&m, "fhat[1]").abs() > 1e-3, "the weights matter");
            // exactly zero off the joint, and for an unused reference input
            crate::test_support::directional_matches_central_difference(
                &m,
                &outs,
                &inputs,
                (1e-6, 1e-5),
                |known| reference == 1 && known >= 6,
                &format!("reference {reference} robust {robust}"),
            );
            // d tau / d q, d tau / d dq are the library's Jacobians
            let (jq, jdq) = robotarm::control::tau_jacobians(&m.controller().sensitivities(
                &m.io.inputs[Q].into(),
                &m.io.inputs[DQ].into(),
                &m.io.ref_point(),
            ));
            for i in 0..3 {
                let mut dv = [0.0; 2];
                let tau = vr(&elem("tau", i));
                m.directional_derivative(&[tau], &[i], &[1.0], &mut dv[..1])
                    .expect("an exact derivative")
                    .unwrap();
                m.directional_derivative(&[tau], &[3 + i], &[1.0], &mut dv[1..])
                    .expect("an exact derivative")
                    .unwrap();
                assert_eq!(dv, [jq[(i, i)], jdq[(i, i)]]);
            }
            // a combined seed is the weighted sum
            let mut both = [0.0; 1];
            m.directional_derivative(&[15], &[0, 3], &[2.0, -1.0], &mut both)
                .expect("an exact derivative")
                .unwrap();
            assert!((both[0] - (2.0 * jq[(0, 0)] - jdq[(0, 0)])).abs() < 1e-12);
            assert!(jq[(0, 0)] < -200.0, "d tau / d q is about -Kv Lambda");
        }
    }

    #[test]
    fn directional_derivative_refuses_what_is_not_output_by_input() {
        let mut m = RbfSmc::new(None);
        m.exit_initialization(0.0).unwrap();
        let mut dv = [9.0; 2];
        // d r[1] / d q[1] = -Lambda[1] = -5, exactly; d e[1] / d q[1] = -1.
        m.directional_derivative(&[vr("r[1]"), vr("e[1]")], &[0], &[1.0], &mut dv)
            .expect("an exact derivative")
            .unwrap();
        assert_eq!(dv, [-5.0, -1.0]);
        for (unknowns, knowns) in [(vec![vr("Gamma")], vec![0]), (vec![15], vec![vr("Kv[1]")])] {
            let err = m
                .directional_derivative(&unknowns, &knowns, &[1.0], &mut [0.0])
                .expect("an exact derivative")
                .unwrap_err();
            assert!(err.contains("is not an"), "{err}");
        }
        assert!(
            m.directional_derivative(&[15], &[0], &[1.0, 2.0], &mut [0.0])
                .expect("an exact derivative")
                .is_err()
        );
    }

    #[test]
    fn documentation_has_the_equations() {
        let html = RbfSmc::documentation_html();
        for needle in ["fhat_i = sum_j W_ij phi_ij", "h Gamma phi_ij r_i", "10.4"] {
            assert!(html.contains(needle), "{needle}");
        }
    }
    /// The fast fmi2GetReal/SetReal paths answer as the table's getters and setters.
    #[test]
    fn fast_real_paths_agree_with_the_table() {
        crate::test_support::fast_real_paths_agree_with_the_table::<RbfSmc>();
    }

    /// The runs a master moves in the paper's loop are blocks: the inputs q, dq as one, tau
    /// (and every output family) as one; the outputs across families are not.
    #[test]
    fn the_loops_runs_are_blocks() {
        let mut m = RbfSmc::new(None);
        assert_eq!(m.real_block_mut(0, 15).map(|b| b.len()), Some(15));
        m.exit_initialization(0.0).unwrap();
        m.calculate();
        assert_eq!(m.real_block_mut(0, 6).map(|b| b.len()), Some(6));
        for family in 0..4 {
            assert_eq!(m.real_block(15 + 3 * family, 3).map(|b| b.len()), Some(3));
        }
        assert!(m.real_block(15, 4).is_none() && m.real_block(26, 2).is_none());
        assert!(m.real_block_mut(14, 2).is_none() && m.real_block_mut(15, 1).is_none());
    }
}
