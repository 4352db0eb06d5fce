//! The FuzzySmc unit: the fuzzy sliding-mode controller of [`robotarm::control::fuzzy`]
//! (MODEL.md section 2b) as an FMI 2.0 co-simulation unit.
//!
//! Inputs and reference as [`crate::rbf_smc`]; outputs `tau[i]`, `e[i]`, `r[i]`. The state is
//! `r` of the previous communication point and the length of the step since then (for
//! `rdot = (r_k - r_{k-1}) / h`, `rdot_0 = 0`); it changes only in doStep.

use crate::rbf_smc::{
    ControllerUnit, Io, NON_NEGATIVE, POSITIVE, directional, elem, io_rows, per_joint, real,
    real_in, reference_enum, reference_rows, row,
};
use fmi_runtime::{
    Causality, CoSimModel, EnumType, RealType, StepOutcome, Value, Variability, Variable,
};
use robotarm::control::{ControlOutput, FuzzyParams, FuzzySmc as Controller, JointSensitivity};
use serde::{Deserialize, Serialize};

/// The fuzzy SMC unit: the controller (parameters + previous r) and its inputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FuzzySmc {
    ctrl: Controller,
    io: Io,
}

impl ControllerUnit for FuzzySmc {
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

impl FuzzySmc {
    /// The controller, for in-process users and tests.
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    fn params(&mut self) -> &mut FuzzyParams {
        &mut self.ctrl.params
    }
}

type Row = Variable<FuzzySmc>;

impl CoSimModel for FuzzySmc {
    const MODEL_IDENTIFIER: &'static str = "FuzzySmc";
    const DESCRIPTION: &'static str =
        "Fuzzy sliding-mode controller (model-free, 7x7 rule table) for a 3-joint arm";

    fn variables() -> Vec<Variable<Self>> {
        use Causality::Parameter;
        use Variability::Tunable;
        let mut v: Vec<Row> = io_rows(false);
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
        per_joint(
            &mut v,
            "Kf",
            "Fuzzy output gain Kf (tunable)",
            "N.m, >= 0",
            Parameter,
            Tunable,
            real(Some("Torque"), None, Some(0.0)),
            |s, i| Value::Real(s.ctrl.params.kf[i]),
            Some(|s, i, x| {
                s.params().kf[i] = real_in(&elem("Kf", i), x, |x| x >= 0.0, NON_NEGATIVE)?;
                Ok(())
            }),
        );
        v.push(row(
            "Phi_s".into(),
            "Scale of r: sigma = clip(r / Phi_s, -1, 1) (tunable) [rad/s, > 0]".into(),
            Parameter,
            Tunable,
            real(Some("AngularVelocity"), None, Some(0.0)),
            0,
            |s, _| Value::Real(s.ctrl.params.phi_s),
            Some(|s, _, x| {
                s.params().phi_s = real_in("Phi_s", x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        ));
        per_joint(
            &mut v,
            "Phi_d",
            "Scale of rdot: delta = clip(rdot / Phi_d, -1, 1) (tunable)",
            "rad/s2, > 0",
            Parameter,
            Tunable,
            real(Some("AngularAcceleration"), None, Some(0.0)),
            |s, i| Value::Real(s.ctrl.params.phi_d[i]),
            Some(|s, i, x| {
                s.params().phi_d[i] = real_in(&elem("Phi_d", i), x, |x| x > 0.0, POSITIVE)?;
                Ok(())
            }),
        );
        v.extend(reference_rows());
        v
    }

    fn real_types() -> Vec<RealType> {
        crate::common::real_types()
    }

    fn enum_types() -> Vec<EnumType> {
        vec![reference_enum()]
    }

    fn documentation_html() -> String {
        concat!(
            "<h2>FuzzySmc: fuzzy sliding-mode control</h2>\n",
            "<pre>e = q_d - q,  r = de + Lambda e,  rdot_k = (r_k - r_{k-1}) / h,  rdot_0 = 0\n",
            "sigma = clip(r / Phi_s, -1, 1),  delta = clip(rdot / Phi_d, -1, 1)\n",
            "mu_a(z) = max(0, 1 - 3 |z - a/3|),  a = -3..3\n",
            "u_f = sum mu_a(sigma) mu_b(delta) clamp(a+b, -3, 3)/3 / sum mu_a(sigma) mu_b(delta)\n",
            "tau = Kv r + Kf u_f</pre>\n",
            "<p>Defaults: Kv = 50, Lambda = 5, Kf = (150, 250, 180), Phi_s = 0.1, Phi_d = Kf. ",
            "Phi_d = 50 reproduces the paper's chattering at a 1 ms step.</p>\n",
        )
        .to_string()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        let ctrl =
            Controller::new(FuzzyParams::default()).expect("the default parameters are valid");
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
        self.ctrl.params.validate().map_err(|e| e.to_string())?;
        self.io.t = t;
        self.ctrl
            .advance(
                h,
                &self.io.q.into(),
                &self.io.dq.into(),
                &self.io.ref_point(),
            )
            .map_err(|e| e.to_string())?;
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
        directional(self, 3, unknowns, knowns, dv_known, dv_unknown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robotarm::control::SineReference;

    fn table() -> Vec<Row> {
        FuzzySmc::variables()
    }

    fn vr(name: &str) -> usize {
        table()
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    }

    fn set(m: &mut FuzzySmc, name: &str, x: Value) -> Result<(), String> {
        let t = table();
        let v = &t[vr(name)];
        (v.set.unwrap_or_else(|| panic!("{name} has no setter")))(m, v.index, x)
    }

    fn real(m: &FuzzySmc, name: &str) -> f64 {
        let t = table();
        let v = &t[vr(name)];
        match (v.get)(m, v.index) {
            Value::Real(x) => x,
            other => panic!("{name}: {other:?}"),
        }
    }

    #[test]
    fn table_layout() {
        let t = table();
        let names: Vec<&str> = t.iter().map(|v| v.name.as_str()).collect();
        for (k, base) in ["q", "dq", "qd", "dqd", "ddqd", "tau", "e", "r"]
            .iter()
            .enumerate()
        {
            for i in 0..3 {
                assert_eq!(names[3 * k + i], format!("{base}[{}]", i + 1));
            }
        }
        assert!(!names.iter().any(|n| n.starts_with("fhat")));
        for n in [
            "Kv[1]",
            "Lambda[3]",
            "Kf[2]",
            "Phi_s",
            "Phi_d[3]",
            "A[1]",
            "omega",
            "reference",
        ] {
            assert!(names.contains(&n), "{n}");
        }
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        assert_eq!(
            t[vr("tau[1]")].depends_on,
            ["q[1]", "dq[1]", "qd[1]", "dqd[1]", "ddqd[1]"]
        );
        assert_eq!(real(&FuzzySmc::new(None), "Phi_d[2]"), 250.0);
    }

    #[test]
    fn steps_match_the_controller_and_bad_values_are_refused() {
        let mut m = FuzzySmc::new(None);
        assert!(
            set(&mut m, "Phi_s", Value::Real(0.0))
                .unwrap_err()
                .contains("Phi_s")
        );
        assert!(
            set(&mut m, "Kf[3]", Value::Real(-1.0))
                .unwrap_err()
                .contains("Kf[3]")
        );
        assert!(
            set(&mut m, "Phi_d[1]", Value::Real(f64::NAN))
                .unwrap_err()
                .contains("Phi_d[1]")
        );
        m.exit_initialization(0.0).unwrap();
        let mut c = Controller::new(FuzzyParams::default()).unwrap();
        let sr = SineReference::default();
        let h = 1e-3;
        for k in 0..30 {
            let t = m.io.t;
            let q = [0.001 * k as f64, 0.0, -0.0005 * k as f64];
            let dq = [0.0, 0.01 * (k % 3) as f64, 0.0];
            for i in 0..3 {
                set(&mut m, &elem("q", i), Value::Real(q[i])).unwrap();
                set(&mut m, &elem("dq", i), Value::Real(dq[i])).unwrap();
            }
            let want = c.output(&q.into(), &dq.into(), &sr.at(t));
            for i in 0..3 {
                assert_eq!(real(&m, &elem("tau", i)), want.tau[i]);
                assert_eq!(real(&m, &elem("r", i)), want.r[i]);
            }
            assert_eq!(m.do_step(t, h).unwrap(), StepOutcome::Ok);
            c.advance(h, &q.into(), &dq.into(), &sr.at(t)).unwrap();
        }
        assert_eq!(m.controller(), &c);
        // t = 0 check: r = 0.2 -> sigma = 1 and delta = 0 -> u = 1: tau = 50 * 0.2 + Kf
        let mut fresh = FuzzySmc::new(None);
        fresh.exit_initialization(0.0).unwrap();
        assert!((real(&fresh, "tau[2]") - (10.0 + 250.0)).abs() < 1e-12);
    }

    #[test]
    fn directional_derivative_matches_finite_differences() {
        let mut m = FuzzySmc::new(None);
        set(&mut m, "reference", Value::Integer(2)).unwrap();
        m.exit_initialization(0.0).unwrap();
        let inputs = [
            0.1, 0.2, -0.1, 0.02, -0.13, 0.21, 0.1, 0.2, -0.1, 0.05, -0.1, 0.2, -0.1, -0.2, 0.1,
        ];
        let t = table();
        for (k, &x) in inputs.iter().enumerate() {
            (t[k].set.unwrap())(&mut m, t[k].index, Value::Real(x)).unwrap();
        }
        m.do_step(0.0, 1e-3).unwrap();
        let moved = [0.1013, 0.1993, -0.0996, 0.024, -0.141, 0.227];
        for (k, &x) in moved.iter().enumerate() {
            (t[k].set.unwrap())(&mut m, t[k].index, Value::Real(x)).unwrap();
        }
        let mut inputs = inputs;
        inputs[..6].copy_from_slice(&moved);
        let outs: Vec<usize> = (15..24).collect();
        for known in 0..15 {
            let mut dv = vec![0.0; outs.len()];
            m.directional_derivative(&outs, &[known], &[1.0], &mut dv)
                .unwrap();
            let d = 1e-8;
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
                    (dv[n] - fd).abs() < 1e-4 * (1.0 + fd.abs()),
                    "d {} / d {} = {} vs {fd}",
                    t[o].name,
                    t[known].name,
                    dv[n]
                );
            }
        }
    }
}
