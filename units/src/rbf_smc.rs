//! The RbfSmc unit: the RBF neural-network adaptive sliding-mode controller of
//! [`robotarm::control::rbf`] (docs/MODEL.md section 2a) as an FMI 2.0 co-simulation unit.
//!
//! Inputs `q[i]`, `dq[i]` and, with `reference = 2` (external), `qd[i]`, `dqd[i]`, `ddqd[i]`;
//! outputs `tau[i]`, `e[i]`, `r[i]`, `fhat[i]`, a pure function of the weights W and the current
//! inputs (direct feedthrough), computed in `calculate`. W changes only in doStep:
//! `W <- W + h Gamma phi r` with phi and r of the communication point the step starts from.
//! With `reference = 1` (internal) the reference is `q_d,i = A_i sin(omega t)` at the instance
//! time the runtime passes and the reference inputs are ignored.
//!
//! The inputs, reference, output and gain rows, the fast paths and the directional derivatives
//! are those every controller unit shares, in [`crate::controller`]; this file adds the
//! network's parameters and its doStep.

use crate::controller::{
    ALL_INPUTS, ControllerUnit, DQ, Q, controller_model_items, declare_io, declare_reference,
    impl_controller_unit,
};
use fmi_runtime::{CoSimModel, Declaration, Enumeration, StepOutcome, Variable};
use robotarm::control::rbf::{WIDTH_MAX, WIDTH_MIN};
use robotarm::control::{
    Basis, CAPACITY, ControlInputs, ControlOutput, RbfParams, RbfSmc as Controller, RobustTerm,
    WeightBounds,
};
use serde::{Deserialize, Serialize};

/// The RBF-NN SMC unit: the controller (parameters + weights), its inputs and its outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RbfSmc {
    ctrl: Controller,
    io: ControlInputs,
    /// The outputs at the current state, inputs and time (set by `calculate`).
    out: ControlOutput,
    /// The basis `out` was formed from, so that doStep adapts W without evaluating the network
    /// again (the runtime calculates before every step; not part of the serialized state,
    /// which is recalculated when restored).
    #[serde(skip)]
    basis: Basis,
    /// The bounds on `sum_j |W_ij|` doStep keeps ([`WeightBounds`]): only doStep changes W,
    /// and `nodes` is fixed once the run exists. Not part of the serialized state.
    #[serde(skip)]
    w_bounds: WeightBounds,
}

static ROBUST: Enumeration<RobustTerm, 3> = Enumeration::new(
    "RobustTerm",
    "The robust (switching) term of the control law",
    [
        (
            1,
            "sign",
            "(epsN + bd) sgn(r): the paper's choice",
            RobustTerm::Sign,
        ),
        (
            2,
            "sat",
            "(epsN + bd) sat(r / phi): boundary layer of half-width phi",
            RobustTerm::Saturation,
        ),
        (3, "none", "no robust term", RobustTerm::None),
    ],
);

/// The network inputs d = 1..5 as the descriptions of the centres name them, with their type.
const NETWORK_INPUTS: [(&str, &str); 5] = [
    ("e", "Angle"),
    ("de", "AngularVelocity"),
    ("q_d", "Angle"),
    ("dq_d", "AngularVelocity"),
    ("ddq_d", "AngularAcceleration"),
];

impl_controller_unit!(RbfSmc, 4);

impl RbfSmc {
    /// The controller (parameters and weights), for in-process users and tests.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }
}

impl CoSimModel for RbfSmc {
    const MODEL_IDENTIFIER: &'static str = "RbfSmc";
    const DESCRIPTION: &'static str = "RBF neural-network adaptive sliding-mode controller for a 3-joint arm (the improved method: PSO-tuned centres and widths by default)";

    fn variables() -> Vec<Variable<Self>> {
        let mut d = Declaration::<Self>::new();
        declare_io(&mut d, true, &ALL_INPUTS, &["epsN", "bd", "robust", "phi"]);
        d.tunable("Gamma", "Adaptation gain Gamma of W <- W + h Gamma phi r")
            .unit("N.m/rad")
            .min(0.0)
            .scalar(|s| &s.ctrl.params.gamma, |s| &mut s.ctrl.params.gamma);
        d.tunable(
            "epsN",
            "Robust gain epsN, the robust torque is (epsN + bd) s(r)",
        )
        .unit("N.m")
        .min(0.0)
        .scalar(|s| &s.ctrl.params.eps_n, |s| &mut s.ctrl.params.eps_n);
        d.tunable(
            "bd",
            "Disturbance bound bd, the robust torque is (epsN + bd) s(r)",
        )
        .unit("N.m")
        .min(0.0)
        .scalar(|s| &s.ctrl.params.bd, |s| &mut s.ctrl.params.bd);
        d.tunable(
            "robust",
            "Robust term s(r): 1 sign, 2 sat (boundary layer phi), 3 none",
        )
        .enumerated(
            &ROBUST,
            |s| &s.ctrl.params.robust,
            |s| &mut s.ctrl.params.robust,
        );
        d.tunable(
            "phi",
            "Boundary-layer half-width of robust = 2 (sat): s(r) = sat(r / phi)",
        )
        .of("AngularVelocity")
        .above(0.0)
        .scalar(|s| &s.ctrl.params.phi, |s| &mut s.ctrl.params.phi);
        d.fixed(
            "nodes",
            "Hidden nodes in use: the first `nodes` slots of c and b",
        )
        .integer(1, CAPACITY as i32)
        .ints(
            |s, _| s.ctrl.params.nodes as i32,
            |s, _, v| s.ctrl.params.nodes = v as usize,
        );
        // One row of c per network input, each with the input's type: one slice of 5 x 16.
        let centre = |input| {
            format!(
                "Centre of node {{j}} on network input {{i}} ({input}); used when nodes >= {{j}}"
            )
        };
        let [first, rest @ ..] = NETWORK_INPUTS;
        let mut c = d.fixed("c[1,16]", &centre(first.0)).of(first.1);
        for (input, declared) in rest {
            c = c.and("c[1,16]", &centre(input)).of(declared);
        }
        c.slice(
            |s| s.ctrl.params.centers.as_flattened(),
            |s| s.ctrl.params.centers.as_flattened_mut(),
        );
        d.fixed(
            "b[16]",
            "Width of node {i} in phi = exp(-||x - c||^2 / b^2); used when nodes >= {i}",
        )
        .within(WIDTH_MIN, WIDTH_MAX)
        .slice(|s| &s.ctrl.params.widths, |s| &mut s.ctrl.params.widths);
        declare_reference(&mut d);
        d.rows()
    }

    fn documentation_html() -> String {
        include_str!("../doc/RbfSmc.html").into()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let ctrl = Controller::new(RbfParams::default()).expect("the default parameters are valid");
        let io = ControlInputs::default();
        let (out, basis) = ctrl.output_with_basis(
            &io.inputs[Q].into(),
            &io.inputs[DQ].into(),
            &io.ref_point_at(0.0),
        );
        Self {
            ctrl,
            io,
            out,
            basis,
            w_bounds: None,
        }
    }

    fn calculate(&mut self, t: f64) {
        self.out = self.ctrl.output_into(
            &self.io.inputs[Q].into(),
            &self.io.inputs[DQ].into(),
            &self.io.ref_point_at(t),
            &mut self.basis,
        );
    }

    fn check_restored(&self) -> Result<(), String> {
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        if self.ctrl.weights.iter().flatten().any(|w| !w.is_finite()) {
            return Err("the network weights are not finite".into());
        }
        Ok(())
    }

    /// The sample is the outputs the runtime calculated at the communication point `t` (it
    /// calculates before every step), so the torque formed here is the `tau` the master read,
    /// and W is adapted from their `r` and basis without evaluating the network again
    /// ([`Controller::adapt_bounded`]): a step after which W or the outputs at `t + h`, with
    /// the inputs held, would not be finite is discarded with the state kept. The parameters
    /// are not validated here: each is checked when set, the fixed ones (nodes, c, b) are
    /// frozen after exitInitializationMode validated the whole set, and a restored state is
    /// checked by `check_restored`. The outputs at `t + h` are calculated when next read.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if let Some(discard) = self.unusable_sample(t) {
            return Ok(discard);
        }
        let (r, bounds) = (&self.out.r, &mut self.w_bounds);
        match self
            .ctrl
            .adapt_bounded(h, r, &self.basis, bounds, &self.io, t + h)
            .map_err(|e| e.to_string())?
        {
            Ok(()) => Ok(StepOutcome::Ok),
            Err(divergence) => Ok(StepOutcome::Discard(format!(
                "{divergence} in the step from t = {t} by {h}; state kept"
            ))),
        }
    }

    controller_model_items!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::N_INPUT_ROWS;
    use crate::test_support::Drive;
    use fmi_runtime::{Causality, Value, Variability};
    type Row = Variable<RbfSmc>;
    use crate::test_support::{
        check_declared_types, check_declared_types_exist, check_rows_are_described,
        check_variabilities, elem, get, int, names, per_joint_names, real,
        refused_after_initialization, set_and_calculate as set, set_and_calculate_at, set_inputs,
        set_inputs_at,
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
                vec!["q[2]", "dq[2]", "qd[2]", "dqd[2]", "ddqd[2]", "time"],
            ),
            (
                "fhat[3]",
                vec!["q[3]", "dq[3]", "qd[3]", "dqd[3]", "ddqd[3]", "time"],
            ),
            ("e[1]", vec!["q[1]", "qd[1]", "time"]),
            ("r[1]", vec!["q[1]", "dq[1]", "qd[1]", "dqd[1]", "time"]),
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
        let robust = &fmi_runtime::table::table::<RbfSmc>().enum_types[0];
        let mut m = RbfSmc::new(None);
        let terms = [RobustTerm::Sign, RobustTerm::Saturation, RobustTerm::None];
        for (item, term) in robust.items.iter().zip(terms) {
            set(&mut m, "robust", Value::Integer(item.value)).unwrap();
            assert_eq!(
                (m.ctrl.params.robust, int(&m, "robust")),
                (term, item.value)
            );
        }
        assert_eq!(robust.items.len(), terms.len());
    }

    #[test]
    fn start_values_are_the_library_defaults() {
        let m = RbfSmc::new(None);
        let d = RbfParams::default();
        let set = robotarm::control::improved_centre_set();
        assert_eq!(d.centre_set(), set);
        assert_eq!(get(&m, "nodes"), Value::Integer(set.nodes as i32));
        for dd in 0..robotarm::control::INPUTS {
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
        assert_eq!(d.robust, RobustTerm::Sign);
        assert_eq!(get(&m, "robust"), Value::Integer(1));
        assert_eq!(get(&m, "reference"), Value::Integer(1));
        assert_eq!(m.controller().params, d);
        assert_eq!(m.controller().weights, [[0.0; CAPACITY]; 3]);
    }

    #[test]
    fn check_value_through_the_table() {
        // docs/MODEL.md section 2a: t = 0, q = dq = 0, W = 0 -> r_i = 0.2,
        // tau_i = 50 * 0.2 + 0.4 = 10.4.
        let mut m = RbfSmc::new(None);
        m.exit(0.0).unwrap();
        for i in 0..3 {
            assert!((real(&m, &elem("tau", i)) - 10.4).abs() < 1e-12);
            assert!((real(&m, &elem("r", i)) - 0.2).abs() < 1e-15);
            assert_eq!(real(&m, &elem("e", i)), 0.0);
            assert_eq!(real(&m, &elem("fhat", i)), 0.0);
        }
        // the start time is the model's time: at t = pi/2 the reference is at its peak
        let mut m = RbfSmc::new(None);
        m.exit(std::f64::consts::FRAC_PI_2).unwrap();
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
            for d in 1..=robotarm::control::INPUTS {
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
            for d in 1..=robotarm::control::INPUTS {
                set(&mut n, &format!("c[{d},{j}]"), Value::Real(c)).unwrap();
            }
            set(&mut n, &format!("b[{j}]"), Value::Real(10.0)).unwrap();
        }
        m.exit(0.0).unwrap();
        n.exit(0.0).unwrap();
        for k in 0..10 {
            let t = 1e-2 * k as f64;
            set_inputs_at(&mut m, t, [0.01 * k as f64, 0.0, -0.02], [0.0, 0.1, 0.0]);
            set_inputs_at(&mut n, t, [0.01 * k as f64, 0.0, -0.02], [0.0, 0.1, 0.0]);
            m.step(t, 1e-2).unwrap();
            n.step(t, 1e-2).unwrap();
        }
        assert_eq!(m.controller().weights, n.controller().weights);
        assert!(m.controller().weights[0][0] != 0.0);
    }

    #[test]
    fn steps_equal_library_output_plus_advance() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "robust", Value::Integer(2)).unwrap();
        m.exit(0.0).unwrap();
        let mut c = Controller::new(RbfParams {
            robust: RobustTerm::Saturation,
            ..RbfParams::default()
        })
        .unwrap();
        let sr = SineReference::default();
        let h = 1e-3;
        let mut t = 0.0;
        for k in 0..40 {
            let q = [0.01 * k as f64, -0.002 * k as f64, 0.0];
            let dq = [0.1, 0.0, -0.05 * (k % 4) as f64];
            set_inputs_at(&mut m, t, q, dq);
            let rf = sr.at(t);
            let want = c.output(&q.into(), &dq.into(), &rf);
            for i in 0..3 {
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i]);
                assert_eq!(real(&m, &elem("e", i)), want.e[i]);
                assert_eq!(real(&m, &elem("r", i)), want.r[i]);
                assert_eq!(real(&m, &elem("fhat", i)), want.fhat[i]);
            }
            assert_eq!(m.step(t, h), Ok(StepOutcome::Ok));
            c.advance(h, &q.into(), &dq.into(), &rf).unwrap();
            assert_eq!(m.controller(), &c);
            t += h;
        }
        assert!(real(&m, "fhat[1]").abs() > 0.0, "the network has learnt");
        // the outputs after the step, calculated as the runtime does before the next read, are
        // those of the new time and weights
        m.calculate(t);
        let want = c.output(&m.io.inputs[Q].into(), &m.io.inputs[DQ].into(), &sr.at(t));
        assert_eq!(real(&m, "tau[2]"), want.tau[1]);
    }

    #[test]
    fn outputs_are_repeatable_between_sets_at_one_time_point() {
        let mut m = RbfSmc::new(None);
        m.exit(0.0).unwrap();
        let t = 5e-2;
        for k in 0..5 {
            set_inputs_at(
                &mut m,
                1e-2 * k as f64,
                [0.02 * k as f64, 0.0, 0.1],
                [0.0, -0.1, 0.05],
            );
            m.step(1e-2 * k as f64, 1e-2).unwrap();
        }
        let read = |m: &RbfSmc| -> Vec<f64> {
            table()
                .iter()
                .filter(|v| v.causality == Causality::Output)
                .map(|v| match v.get(m) {
                    Value::Real(x) => x,
                    other => panic!("{other:?}"),
                })
                .collect()
        };
        let (a, b) = ([0.05, -0.01, 0.2], [0.3, 0.2, -0.1]);
        set_inputs_at(&mut m, t, a, b);
        let first = read(&m);
        let weights = m.controller().weights;
        set_inputs_at(&mut m, t, b, a);
        let other = read(&m);
        assert_ne!(first, other);
        set_inputs_at(&mut m, t, a, b);
        assert_eq!(read(&m), first);
        m.calculate(t);
        m.calculate(t);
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
        m.exit(3.0).unwrap();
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
        n.exit(0.0).unwrap();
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
            ("b[4]", Value::Real(0.0), "1.5717277847026288e-162"),
            ("b[16]", Value::Real(-0.5), "1.3407807929942596e154]"),
            ("b[1]", Value::Real(f64::NAN), "finite"),
            ("b[2]", Value::Real(1e-200), "1.5717277847026288e-162"),
            ("b[3]", Value::Real(1e200), "1.3407807929942596e154"),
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
            ("reference", Value::Integer(3), "1 (internal), 2 (external)"),
            ("q[1]", Value::Real(f64::NAN), "finite"),
            ("ddqd[3]", Value::Real(f64::INFINITY), "finite"),
            ("A[2]", Value::Real(f64::NAN), "finite"),
            ("omega", Value::Integer(1), "Real"),
            ("nodes", Value::Real(9.0), "Integer"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        }
        assert_eq!(m.controller(), &before, "nothing changed");
        assert_eq!(m.io, ControlInputs::default());
    }

    #[test]
    fn fixed_parameters_are_frozen_and_tunables_take_effect() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "nodes", Value::Integer(16)).unwrap();
        m.exit(0.0).unwrap();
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
        let err = m.exit(0.0).unwrap_err();
        assert!(err.contains("b[3]"), "{err}");
        m.ctrl.params.widths[2] = 1.0;
        m.exit(0.0).unwrap();
    }

    #[test]
    fn diverging_step_is_discarded_and_state_kept() {
        let mut m = RbfSmc::new(None);
        set(&mut m, "Gamma", Value::Real(1e308)).unwrap();
        for j in 1..=CAPACITY {
            // wide nodes: phi is about 1 wherever the inputs are
            set(&mut m, &format!("b[{j}]"), Value::Real(1e3)).unwrap();
        }
        m.exit(0.0).unwrap();
        // r = 0.2: W = 1e308 * 1e-3 * phi * 0.2, large but finite
        assert_eq!(m.step(0.0, 1e-3), Ok(StepOutcome::Ok));
        assert!(m.controller().weights[0][0] > 1e304);
        // r = 10.2 over a step of 1 s: W would overflow
        set_and_calculate_at(&mut m, 1e-3, "dq[1]", Value::Real(-10.0)).unwrap();
        let before = m.clone();
        match m.step(1e-3, 1.0) {
            Ok(StepOutcome::Discard(msg)) => assert!(msg.contains("state kept"), "{msg}"),
            other => panic!("expected a discard, got {other:?}"),
        }
        assert_eq!(m.controller(), before.controller(), "weights kept");
        assert_eq!(m.out, before.out, "outputs kept");
        // finite weights whose sum overflows: the outputs after the step would be infinite
        let mut n = RbfSmc::new(None);
        set(&mut n, "Gamma", Value::Real(1e308)).unwrap();
        for j in 1..=CAPACITY {
            set(&mut n, &format!("b[{j}]"), Value::Real(1e3)).unwrap();
        }
        n.exit(0.0).unwrap();
        set(&mut n, "dq[1]", Value::Real(-0.8)).unwrap();
        // r = 1: W_1j = 1e308 * phi_j each; 9 of them sum past f64::MAX
        let before = n.clone();
        match n.step(0.0, 1.0) {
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
        assert!(m.step(1e-3, 0.0).is_err());
        assert!(m.step(1e-3, f64::NAN).is_err());
        assert_eq!(m.controller(), &kept);
    }

    /// The steps the kept bounds on `sum_j |W_ij|` let skip the exact pass (all but the first)
    /// leave W, bit for bit, as the exact path does; a parameter write keeps them.
    #[test]
    fn kept_weight_bounds_hold_and_change_nothing() {
        let mut quick = RbfSmc::new(None);
        set(&mut quick, "Gamma", Value::Real(1e4)).unwrap();
        quick.exit(0.0).unwrap();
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
            let t = 1e-3 * k as f64;
            assert_eq!(quick.step(t, 1e-3), Ok(StepOutcome::Ok));
            assert_eq!(exact.step(t, 1e-3), Ok(StepOutcome::Ok));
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
            m.exit(0.0).unwrap();
            let inputs = [
                0.05, -0.02, 0.01, 0.3, 0.1, -0.2, 0.1, 0.15, -0.1, 0.2, 0.1, 0.05, -0.1, 0.2, 0.0,
            ];
            for (k, &x) in inputs.iter().enumerate() {
                set(&mut m, &t[k].name, Value::Real(x)).unwrap();
            }
            for k in 0..50 {
                m.step(1e-2 * k as f64, 1e-2).unwrap();
            }
            let now = 0.5;
            assert!(real(&m, "fhat[1]").abs() > 1e-3, "the weights matter");
            // exactly zero off the joint, and for an unused reference input
            crate::test_support::directional_matches_central_difference(
                &m,
                now,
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
                &m.io.ref_point_at(now),
            ));
            for i in 0..3 {
                let mut dv = [0.0; 2];
                let tau = vr(&elem("tau", i));
                m.directional_derivative(now, &[tau], &[i], &[1.0], &mut dv[..1])
                    .expect("an exact derivative")
                    .unwrap();
                m.directional_derivative(now, &[tau], &[3 + i], &[1.0], &mut dv[1..])
                    .expect("an exact derivative")
                    .unwrap();
                assert_eq!(dv, [jq[(i, i)], jdq[(i, i)]]);
            }
            // a combined seed is the weighted sum
            let mut both = [0.0; 1];
            m.directional_derivative(now, &[15], &[0, 3], &[2.0, -1.0], &mut both)
                .expect("an exact derivative")
                .unwrap();
            assert!((both[0] - (2.0 * jq[(0, 0)] - jdq[(0, 0)])).abs() < 1e-12);
            assert!(jq[(0, 0)] < -200.0, "d tau / d q is about -Kv Lambda");
        }
    }

    #[test]
    fn directional_derivative_is_exact_for_the_surface() {
        let mut m = RbfSmc::new(None);
        m.exit(0.0).unwrap();
        let mut dv = [9.0; 2];
        // d r[1] / d q[1] = -Lambda[1] = -5, exactly; d e[1] / d q[1] = -1.
        m.directional_derivative(0.0, &[vr("r[1]"), vr("e[1]")], &[0], &[1.0], &mut dv)
            .expect("an exact derivative")
            .unwrap();
        assert_eq!(dv, [-5.0, -1.0]);
    }

    #[test]
    fn documentation_has_the_equations() {
        let html = RbfSmc::documentation_html();
        for needle in ["fhat_i = sum_j W_ij phi_ij", "h Gamma phi_ij r_i", "10.4"] {
            assert!(html.contains(needle), "{needle}");
        }
    }
    /// The runs a master moves in the paper's loop are one slice each: the inputs q .. ddqd
    /// as one, tau (and every output family) as one.
    #[test]
    fn the_loops_runs_are_blocks() {
        let f = crate::test_support::families::<RbfSmc>();
        assert_eq!(f[0], ("q[1]".to_owned(), 0..15));
        let outputs: Vec<_> = f[1..5]
            .iter()
            .map(|(n, r)| (n.as_str(), r.clone()))
            .collect();
        assert_eq!(
            outputs,
            [
                ("tau[1]", 15..18),
                ("e[1]", 18..21),
                ("r[1]", 21..24),
                ("fhat[1]", 24..27)
            ]
        );
    }
}
