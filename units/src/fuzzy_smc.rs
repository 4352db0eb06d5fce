//! The FuzzySmc unit: the fuzzy sliding-mode controller of [`robotarm::control::fuzzy`]
//! (docs/MODEL.md section 2b) as an FMI 2.0 co-simulation unit.
//!
//! Inputs, reference, `Kv` and `Lambda` as every controller unit ([`crate::controller`]);
//! outputs `tau[i]`, `e[i]`, `r[i]`, computed in `calculate`. The state is `r` of the previous
//! communication point and the length of the step since then (for `rdot = (r_k - r_{k-1}) / h`,
//! `rdot_0 = 0`); since `r_{k-1}` is state, `tau[i]` depends directly on the inputs of joint i
//! that enter `r_i` only: `q[i]`, `dq[i]`, `qd[i]`, `dqd[i]` (not `ddqd[i]`).

use crate::controller::{
    ControllerUnit, DQ, Q, controller_model_items, declare_io, declare_reference,
    impl_controller_unit,
};
use fmi_runtime::{CoSimModel, Declaration, StepOutcome, Variable};
use robotarm::control::{ControlInputs, ControlOutput, FuzzyParams, FuzzySmc as Controller};
use serde::{Deserialize, Serialize};

/// The fuzzy SMC unit: the controller (parameters + previous r), its inputs and its outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FuzzySmc {
    ctrl: Controller,
    io: ControlInputs,
    /// The outputs at the current state, inputs and time (set by `calculate`).
    out: ControlOutput,
}

impl_controller_unit!(FuzzySmc, 3);

impl FuzzySmc {
    /// The controller (parameters and previous sample), for in-process users and tests.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }
}

impl CoSimModel for FuzzySmc {
    const MODEL_IDENTIFIER: &'static str = "FuzzySmc";
    const DESCRIPTION: &'static str =
        "Fuzzy sliding-mode controller (model-free, 7x7 rule table) for a 3-joint arm";

    fn variables() -> Vec<Variable<Self>> {
        let mut d = Declaration::<Self>::new();
        let tau_on = ["q[i]", "dq[i]", "qd[i]", "dqd[i]"];
        declare_io(&mut d, false, &tau_on, &["Kf[i]", "Phi_s"]);
        d.tunable(
            "Kf[3]",
            "Fuzzy output gain Kf of joint {i}, tau = Kv r + Kf u_f",
        )
        .of("Torque")
        .min(0.0)
        .slice(|s| &s.ctrl.params.kf, |s| &mut s.ctrl.params.kf);
        d.tunable("Phi_s", "Scale of r: sigma = clip(r / Phi_s, -1, 1)")
            .of("AngularVelocity")
            .above(0.0)
            .scalar(|s| &s.ctrl.params.phi_s, |s| &mut s.ctrl.params.phi_s);
        d.tunable(
            "Phi_d[3]",
            "Scale of rdot of joint {i}: delta = clip(rdot / Phi_d, -1, 1)",
        )
        .of("AngularAcceleration")
        .above(0.0)
        .slice(|s| &s.ctrl.params.phi_d, |s| &mut s.ctrl.params.phi_d);
        declare_reference(&mut d);
        d.rows()
    }

    fn documentation_html() -> String {
        include_str!("../doc/FuzzySmc.html").into()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let ctrl =
            Controller::new(FuzzyParams::default()).expect("the default parameters are valid");
        let io = ControlInputs::default();
        let out = ctrl.output(
            &io.inputs[Q].into(),
            &io.inputs[DQ].into(),
            &io.ref_point_at(0.0),
        );
        Self { ctrl, io, out }
    }

    fn calculate(&mut self, t: f64) {
        let io = &self.io;
        self.out = self.ctrl.output(
            &io.inputs[Q].into(),
            &io.inputs[DQ].into(),
            &io.ref_point_at(t),
        );
    }

    /// A restored state: valid parameters and inputs, a finite previous sample.
    fn check_restored(&self) -> Result<(), String> {
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        if let Some((r, h)) = self.ctrl.previous
            && (r.iter().any(|x| !x.is_finite()) || !(h.is_finite() && h > 0.0))
        {
            return Err("the previous sample is not finite".into());
        }
        Ok(())
    }

    /// The runtime calculates before every step, so `out` is the sample of the communication
    /// point `t`: its `r` is stored for the next `rdot`, with no evaluation.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if let Some(discard) = self.unusable_sample(t) {
            return Ok(discard);
        }
        self.ctrl
            .advance_from_r(h, &self.out.r)
            .map_err(|e| e.to_string())?;
        Ok(StepOutcome::Ok)
    }

    controller_model_items!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::Drive;
    use fmi_runtime::{Value, Variability};
    type Row = Variable<FuzzySmc>;
    use crate::controller::N_INPUT_ROWS;
    use crate::test_support::{
        check_declared_types, check_declared_types_exist, check_rows_are_described, elem, get,
        names, per_joint_names, real, refused_after_initialization, set_and_calculate as set,
        set_inputs, set_inputs_at,
    };
    use robotarm::control::SineReference;

    fn table() -> Vec<Row> {
        FuzzySmc::variables()
    }

    fn vr(name: &str) -> usize {
        crate::test_support::vr::<FuzzySmc>(name)
    }

    #[test]
    fn table_layout_names_and_dependencies() {
        let t = table();
        let mut want = per_joint_names(&[
            "q", "dq", "qd", "dqd", "ddqd", "tau", "e", "r", "Kv", "Lambda", "Kf",
        ]);
        want.push("Phi_s".into());
        want.extend(per_joint_names(&["Phi_d"]));
        want.extend(["A[1]", "A[2]", "A[3]", "omega", "reference"].map(String::from));
        assert_eq!(names(&t), want);
        for (name, deps) in [
            ("tau[1]", vec!["q[1]", "dq[1]", "qd[1]", "dqd[1]", "time"]),
            ("e[3]", vec!["q[3]", "qd[3]", "time"]),
            ("r[2]", vec!["q[2]", "dq[2]", "qd[2]", "dqd[2]", "time"]),
        ] {
            assert_eq!(t[vr(name)].depends_on, deps, "{name}");
        }
        check_rows_are_described(&t);
        check_declared_types(&t, &[("tau[2]", "Torque")]);
        for name in ["Kv[1]", "Kf[2]", "Phi_s", "Phi_d[3]", "A[1]", "omega"] {
            assert_eq!(t[vr(name)].variability, Variability::Tunable, "{name}");
        }
        assert_eq!(t[vr("reference")].variability, Variability::Fixed);
        check_declared_types_exist::<FuzzySmc>();
    }

    #[test]
    fn start_values_are_the_library_defaults() {
        let m = FuzzySmc::new(None);
        let d = FuzzyParams::default();
        for i in 0..3 {
            assert_eq!(real(&m, &elem("Kv", i)), d.kv[i]);
            assert_eq!(real(&m, &elem("Lambda", i)), d.lambda[i]);
            assert_eq!(real(&m, &elem("Kf", i)), d.kf[i]);
            assert_eq!(real(&m, &elem("Phi_d", i)), d.phi_d[i]);
            assert_eq!(real(&m, &elem("A", i)), 0.2);
        }
        assert_eq!(real(&m, "Phi_s"), d.phi_s);
        assert_eq!(real(&m, "omega"), 1.0);
        assert_eq!(get(&m, "reference"), Value::Integer(1));
        assert_eq!(m.controller().params, d);
        // t = 0: r = 0.2 -> sigma = 1, delta = 0 -> u_f = 1: tau = 50 * 0.2 + Kf
        let mut m = m;
        m.exit(0.0).unwrap();
        for i in 0..3 {
            assert!((real(&m, &elem("tau", i)) - (10.0 + d.kf[i])).abs() < 1e-12);
        }
    }

    #[test]
    fn rule_values_through_the_table() {
        // Hand values of docs/MODEL.md section 2b with an external reference at rest (q_d = 0).
        let mut m = FuzzySmc::new(None);
        set(&mut m, "reference", Value::Integer(2)).unwrap();
        m.exit(0.0).unwrap();
        // r_0 = 0.01 on joint 1: sigma = 0.1 (mu_0 = 0.7, mu_1 = 0.3), rdot_0 = 0 (delta = 0):
        // u_f = 0.3 / 3 = 0.1, tau = 50 * 0.01 + 150 * 0.1 = 15.5
        set_inputs(&mut m, [0.0; 3], [-0.01, 0.0, 0.0]);
        assert!((real(&m, "r[1]") - 0.01).abs() < 1e-15);
        assert!((real(&m, "tau[1]") - 15.5).abs() < 1e-12);
        assert_eq!(real(&m, "tau[2]"), 0.0);
        m.step(0.0, 1e-3).unwrap();
        // r_1 = 0.04: rdot = 30, delta = 30 / 150 = 0.2 (mu_0 = 0.4, mu_1 = 0.6), sigma = 0.4
        // (mu_1 = 0.8, mu_2 = 0.2): u_f = 0.6, tau = 50 * 0.04 + 150 * 0.6 = 92
        set(&mut m, "dq[1]", Value::Real(-0.04)).unwrap();
        assert!(
            (real(&m, "tau[1]") - 92.0).abs() < 1e-9,
            "{}",
            real(&m, "tau[1]")
        );
        // sigma and delta saturate: r = -1, a large negative rdot -> u_f = -1, tau = -50 - Kf
        set(&mut m, "dq[2]", Value::Real(1.0)).unwrap();
        assert!((real(&m, "tau[2]") - (-50.0 - 250.0)).abs() < 1e-9);
        // a changed Phi_d is taken at once: delta = 30 / 300 = 0.1 (mu_0 = 0.7, mu_1 = 0.3),
        // sigma = 0.4: u_f = 0.8 (1/3 * 0.7 + 2/3 * 0.3) + 0.2 (2/3 * 0.7 + 1 * 0.3) = 0.5
        set(&mut m, "Phi_d[1]", Value::Real(300.0)).unwrap();
        assert!((real(&m, "tau[1]") - (2.0 + 150.0 * 0.5)).abs() < 1e-9);
    }

    #[test]
    fn steps_equal_library_output_plus_advance() {
        let mut m = FuzzySmc::new(None);
        m.exit(0.0).unwrap();
        let mut c = Controller::new(FuzzyParams::default()).unwrap();
        let sr = SineReference::default();
        let h = 1e-3;
        let mut t = 0.0;
        for k in 0..30 {
            let q = [0.001 * k as f64, 0.0, -0.0005 * k as f64];
            let dq = [0.0, 0.01 * (k % 3) as f64, 0.0];
            set_inputs_at(&mut m, t, q, dq);
            let want = c.output(&q.into(), &dq.into(), &sr.at(t));
            for i in 0..3 {
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i]);
                assert_eq!(real(&m, &elem("e", i)), want.e[i]);
                assert_eq!(real(&m, &elem("r", i)), want.r[i]);
            }
            // repeatable at one time point
            set_inputs_at(&mut m, t, [0.3, 0.2, 0.1], [0.0; 3]);
            set_inputs_at(&mut m, t, q, dq);
            assert_eq!(real(&m, "tau[2]"), want.tau[1]);
            assert_eq!(m.step(t, h), Ok(StepOutcome::Ok));
            c.advance(h, &q.into(), &dq.into(), &sr.at(t)).unwrap();
            assert_eq!(m.controller(), &c);
            t += h;
        }
        assert!(m.controller().previous.is_some());
    }

    #[test]
    fn bad_values_are_refused_with_name_and_range() {
        let mut m = FuzzySmc::new(None);
        let before = m.controller().clone();
        for (name, x, needle) in [
            ("Phi_s", Value::Real(0.0), "> 0"),
            ("Phi_s", Value::Real(f64::NAN), "finite"),
            ("Kf[3]", Value::Real(-1.0), ">= 0"),
            ("Kv[1]", Value::Real(f64::NAN), "finite"),
            ("Lambda[2]", Value::Real(-5.0), ">= 0"),
            ("Phi_d[1]", Value::Real(f64::NAN), "finite"),
            ("Phi_d[2]", Value::Real(-1.0), "> 0"),
            ("dq[2]", Value::Real(f64::INFINITY), "finite"),
            ("reference", Value::Integer(0), "1 (internal)"),
            ("omega", Value::Real(f64::NAN), "finite"),
        ] {
            let err = set(&mut m, name, x).unwrap_err();
            assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        }
        assert_eq!(m.controller(), &before);
        m.exit(0.0).unwrap();
        let err = refused_after_initialization::<FuzzySmc>("reference", Value::Integer(2));
        assert!(err.contains("Fixed parameter"), "{err}");
        assert!(m.step(0.0, -1.0).is_err());
        assert_eq!(m.controller().previous, None);
        // the whole set is validated at exitInitializationMode
        let mut n = FuzzySmc::new(None);
        n.ctrl.params.phi_d[2] = 0.0;
        assert!(n.exit(0.0).unwrap_err().contains("Phi_d[3]"));
    }

    #[test]
    fn directional_derivative_equals_finite_differences() {
        let t = table();
        let outs: Vec<usize> = (N_INPUT_ROWS..N_INPUT_ROWS + 9).collect();
        for reference in [2, 1] {
            let mut m = FuzzySmc::new(None);
            set(&mut m, "reference", Value::Integer(reference)).unwrap();
            m.exit(0.0).unwrap();
            let mut inputs = [
                0.1, 0.2, -0.1, 0.02, -0.13, 0.21, 0.1, 0.2, -0.1, 0.05, -0.1, 0.2, -0.1, -0.2, 0.1,
            ];
            if reference == 1 {
                // near the internal reference at t = 0 (q_d = 0, dq_d = 0.2)
                inputs[..6].copy_from_slice(&[0.0, 0.0, 0.0, 0.2, 0.2, 0.2]);
            }
            for (k, &x) in inputs.iter().enumerate() {
                set(&mut m, &t[k].name, Value::Real(x)).unwrap();
            }
            m.step(0.0, 1e-3).unwrap();
            // small moves: sigma and delta interior and off the cell edges
            let moved = [1.3e-3, -0.7e-3, 0.4e-3, 0.004, -0.011, 0.017];
            for (k, dx) in moved.iter().enumerate() {
                inputs[k] += dx;
                set(&mut m, &t[k].name, Value::Real(inputs[k])).unwrap();
            }
            crate::test_support::directional_matches_central_difference(
                &m,
                0.0,
                &outs,
                &inputs,
                (1e-8, 1e-4),
                |known| known >= 12 || (reference == 1 && known >= 6),
                &format!("reference {reference}"),
            );
            // the rdot path makes tau much steeper in dq than Kv alone, and the library agrees
            let (jq, jdq) = robotarm::control::tau_jacobians(&m.controller().sensitivities(
                &m.io.inputs[Q].into(),
                &m.io.inputs[DQ].into(),
                &m.io.ref_point_at(0.0),
            ));
            for i in 0..3 {
                let mut dv = [0.0; 2];
                let tau = vr(&elem("tau", i));
                m.directional_derivative(0.0, &[tau, tau], &[i, 3 + i], &[1.0, 0.0], &mut dv)
                    .expect("an exact derivative")
                    .unwrap();
                assert_eq!(dv[0], jq[(i, i)]);
                m.directional_derivative(0.0, &[tau], &[3 + i], &[1.0], &mut dv[1..])
                    .expect("an exact derivative")
                    .unwrap();
                assert_eq!(dv[1], jdq[(i, i)]);
                assert!(jdq[(i, i)].abs() > 100.0, "joint {i}: {}", jdq[(i, i)]);
            }
        }
    }

    #[test]
    fn documentation_has_the_equations() {
        let html = FuzzySmc::documentation_html();
        for needle in [
            "tau_i   = Kv_i r_i + Kf_i u_f",
            "rdot_0 = 0",
            "clamp(a + b, -3, 3)",
        ] {
            assert!(html.contains(needle), "{needle}");
        }
    }
}
