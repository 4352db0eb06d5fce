//! Fuzzy sliding-mode control (docs/MODEL.md section 2b), model-free.
//!
//! ```text
//! rdot_k = (r_k - r_{k-1}) / h,   rdot_0 = 0
//! sigma  = clip(r_i / Phi_s, -1, 1),   delta = clip(rdot_i / Phi_d,i, -1, 1)
//! mu_a(z) = max(0, 1 - 3 |z - a/3|),  a in {-3..3}
//! u_f    = sum_ab mu_a(sigma) mu_b(delta) clamp(a + b, -3, 3) / 3  /  sum_ab mu_a(sigma) mu_b(delta)
//! tau_i  = Kv_i r_i + Kf_i u_f
//! ```
//!
//! `h` in `rdot_k` is the length of the step that led from sample k-1 to sample k; the state keeps
//! `r_{k-1}` and that length, so `output` stays a pure function of state and inputs.

// Index loops over joints, nodes and inputs read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::{
    ControlOutput, Controller, InputError, JointSensitivity, ParamError, RefPoint, check, check_h,
    sens,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters of [`FuzzySmc`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyParams {
    /// Kv per joint, >= 0.
    pub kv: [f64; 3],
    /// Lam per joint, >= 0.
    pub lambda: [f64; 3],
    /// Kf per joint, >= 0.
    pub kf: [f64; 3],
    /// Phi_s > 0 [rad/s].
    pub phi_s: f64,
    /// Phi_d per joint, > 0 [rad/s^2].
    pub phi_d: [f64; 3],
}

impl Default for FuzzyParams {
    /// Kv = 50, Lam = 5, Kf = (150, 250, 180), Phi_s = 0.1, Phi_d = Kf.
    fn default() -> Self {
        let kf = [150.0, 250.0, 180.0];
        Self {
            kv: [50.0; 3],
            lambda: [5.0; 3],
            kf,
            phi_s: 0.1,
            phi_d: kf,
        }
    }
}

impl FuzzyParams {
    /// Checks every parameter; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for i in 0..3 {
            let n = i + 1;
            check(
                || format!("Kv[{n}]"),
                self.kv[i],
                self.kv[i] >= 0.0,
                "finite and >= 0",
            )?;
            check(
                || format!("Lambda[{n}]"),
                self.lambda[i],
                self.lambda[i] >= 0.0,
                "finite and >= 0",
            )?;
            check(
                || format!("Kf[{n}]"),
                self.kf[i],
                self.kf[i] >= 0.0,
                "finite and >= 0",
            )?;
            check(
                || format!("Phi_d[{n}]"),
                self.phi_d[i],
                self.phi_d[i] > 0.0,
                "finite and > 0",
            )?;
        }
        check(
            || "Phi_s".into(),
            self.phi_s,
            self.phi_s > 0.0,
            "finite and > 0",
        )?;
        Ok(())
    }
}

/// Membership `mu_a(z)` of the 7 uniform triangles and its derivative in `z`.
#[inline]
fn membership(a: i32, z: f64) -> (f64, f64) {
    let dz = z - a as f64 / 3.0;
    let m = 1.0 - 3.0 * dz.abs();
    if m > 0.0 {
        // at the apex (dz = 0) the derivative is taken from the right
        (m, if dz < 0.0 { 3.0 } else { -3.0 })
    } else {
        (0.0, 0.0)
    }
}

/// The rule table's output `u_f(sigma, delta)` and its partial derivatives, for sigma, delta
/// already clipped to [-1, 1].
pub fn rule_output(sigma: f64, delta: f64) -> (f64, f64, f64) {
    let (mut num, mut den) = (0.0, 0.0);
    let (mut dnum_s, mut dden_s, mut dnum_d, mut dden_d) = (0.0, 0.0, 0.0, 0.0);
    for a in -3..=3 {
        let (ma, dma) = membership(a, sigma);
        if ma == 0.0 && dma == 0.0 {
            continue;
        }
        for b in -3..=3 {
            let (mb, dmb) = membership(b, delta);
            if mb == 0.0 && dmb == 0.0 {
                continue;
            }
            let v = (a + b).clamp(-3, 3) as f64 / 3.0;
            let w = ma * mb;
            num += w * v;
            den += w;
            dnum_s += dma * mb * v;
            dden_s += dma * mb;
            dnum_d += ma * dmb * v;
            dden_d += ma * dmb;
        }
    }
    // den > 0 always: the triangles cover [-1, 1] with memberships summing to 1.
    let u = num / den;
    let du_s = (dnum_s * den - num * dden_s) / (den * den);
    let du_d = (dnum_d * den - num * dden_d) / (den * den);
    (u, du_s, du_d)
}

/// `clip(x, -1, 1)` and its derivative.
#[inline]
fn clip1(x: f64) -> (f64, f64) {
    if x.abs() < 1.0 {
        (x, 1.0)
    } else {
        (x.clamp(-1.0, 1.0), 0.0)
    }
}

/// The fuzzy sliding-mode controller: parameters and the state `(r_{k-1}, h_{k-1})`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzySmc {
    pub params: FuzzyParams,
    /// `r` at the previous sample and the length of the step since then; `None` before the first
    /// step (so `rdot_0 = 0`).
    pub previous: Option<([f64; 3], f64)>,
}

impl FuzzySmc {
    pub fn new(params: FuzzyParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            previous: None,
        })
    }

    /// Forgets the previous sample.
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// `(e, r, rdot)` of joint `i`, and `d rdot / d r`.
    #[inline]
    fn sliding(
        &self,
        i: usize,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> (f64, f64, f64, f64) {
        let e = rf.qd[i] - q[i];
        let r = rf.dqd[i] - dq[i] + self.params.lambda[i] * e;
        match self.previous {
            Some((rp, h)) => (e, r, (r - rp[i]) / h, 1.0 / h),
            None => (e, r, 0.0, 0.0),
        }
    }

    /// The outputs at the current state; pure. `fhat` is 0 (the controller has no model).
    pub fn output(&self, q: &Vector3<f64>, dq: &Vector3<f64>, rf: &RefPoint) -> ControlOutput {
        let p = &self.params;
        let mut out = ControlOutput {
            tau: Vector3::zeros(),
            e: Vector3::zeros(),
            r: Vector3::zeros(),
            fhat: Vector3::zeros(),
        };
        for i in 0..3 {
            let (e, r, rdot, _) = self.sliding(i, q, dq, rf);
            let (sigma, _) = clip1(r / p.phi_s);
            let (delta, _) = clip1(rdot / p.phi_d[i]);
            let (u, _, _) = rule_output(sigma, delta);
            out.e[i] = e;
            out.r[i] = r;
            out.tau[i] = p.kv[i] * r + p.kf[i] * u;
        }
        out
    }

    /// Stores this sample's `r` and the step length `h` for the next sample's `rdot`.
    pub fn advance(
        &mut self,
        h: f64,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> Result<(), InputError> {
        check_h(h)?;
        super::check_inputs(q, dq, rf)?;
        let out = self.output(q, dq, rf);
        self.advance_from_r(h, &out.r)
    }

    /// What [`Self::advance`] stores, from the sliding variable `r` of an output already formed
    /// at the sample (`output(q, dq, rf).r`), without evaluating it again.
    pub fn advance_from_r(&mut self, h: f64, r: &Vector3<f64>) -> Result<(), InputError> {
        check_h(h)?;
        self.previous = Some(((*r).into(), h));
        Ok(())
    }

    /// Per-joint sensitivities of `[tau, e, r, fhat]` to `[q, dq, q_d, dq_d, ddq_d]`.
    ///
    /// `u_f` is piecewise smooth (bilinear inside each rule cell, with kinks on the cell edges and
    /// where a clip engages); this is the exact derivative inside a piece, one-sided on a kink.
    pub fn sensitivities(
        &self,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> [JointSensitivity; 3] {
        let p = &self.params;
        let mut out = [[[0.0; 5]; 4]; 3];
        for (i, s) in out.iter_mut().enumerate() {
            let (_, r, rdot, drdot_dr) = self.sliding(i, q, dq, rf);
            let (sigma, ds) = clip1(r / p.phi_s);
            let (delta, dd) = clip1(rdot / p.phi_d[i]);
            let (_, du_s, du_d) = rule_output(sigma, delta);
            let du_dr = du_s * ds / p.phi_s + du_d * dd * drdot_dr / p.phi_d[i];
            let k = p.kv[i] + p.kf[i] * du_dr;
            let lam = p.lambda[i];
            let rr = [-lam, -1.0, lam, 1.0, 0.0];
            let e = [-1.0, 0.0, 1.0, 0.0, 0.0];
            for c in 0..5 {
                s[sens::TAU][c] = k * rr[c];
                s[sens::E][c] = e[c];
                s[sens::R][c] = rr[c];
            }
        }
        out
    }
}

impl Controller for FuzzySmc {
    fn lambda(&self) -> [f64; 3] {
        self.params.lambda
    }

    fn output(&self, q: &Vector3<f64>, dq: &Vector3<f64>, rf: &RefPoint) -> ControlOutput {
        FuzzySmc::output(self, q, dq, rf)
    }

    fn step(
        &mut self,
        h: f64,
        q: &Vector3<f64>,
        dq: &Vector3<f64>,
        rf: &RefPoint,
    ) -> ControlOutput {
        let out = FuzzySmc::output(self, q, dq, rf);
        self.previous = Some((out.r.into(), h));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_table_by_hand() {
        // On the grid points (a/3, b/3) one rule fires fully: u = clamp(a + b, -3, 3) / 3.
        let (u, _, _) = rule_output(0.0, 0.0);
        assert_eq!(u, 0.0);
        let (u, _, _) = rule_output(1.0 / 3.0, 1.0 / 3.0);
        assert!((u - 2.0 / 3.0).abs() < 1e-12);
        let (u, _, _) = rule_output(1.0, 1.0); // a + b = 6 clamped to 3
        assert!((u - 1.0).abs() < 1e-12);
        let (u, _, _) = rule_output(-2.0 / 3.0, 1.0 / 3.0); // a=-2, b=1 -> -1/3
        assert!((u + 1.0 / 3.0).abs() < 1e-12);
        // sigma = 0.5: mu_1 = mu_2 = 0.5 (1 - 3 |0.5 - 1/3| = 0.5, 1 - 3 |0.5 - 2/3| = 0.5);
        // delta = 0: mu_0 = 1. u = 0.5 * 1/3 + 0.5 * 2/3 = 0.5.
        let (u, _, _) = rule_output(0.5, 0.0);
        assert!((u - 0.5).abs() < 1e-12);
        // sigma = 0.1: mu_0 = 0.7, mu_1 = 0.3; delta = -0.2: mu_0 = 0.4, mu_-1 = 0.6.
        // rules (a, b, weight, value): (0,0,.28,0) (0,-1,.42,-1/3) (1,0,.12,1/3) (1,-1,.18,0)
        // u = (-0.42 + 0.12) / 3 = -0.1
        let (u, _, _) = rule_output(0.1, -0.2);
        assert!((u + 0.1).abs() < 1e-12, "{u}");
        // sigma = 0.9: mu_2 = 0.3, mu_3 = 0.7; delta = 0.8: mu_2 = 0.6, mu_3 = 0.4.
        // all four rules have a + b >= 4, clamped to 3 -> u = 1
        let (u, _, _) = rule_output(0.9, 0.8);
        assert!((u - 1.0).abs() < 1e-12);
        // sigma = 0.9, delta = -0.8: mu_-3 = 0.4, mu_-2 = 0.6 for delta.
        // (2,-3,.12,-1/3) (2,-2,.18,0) (3,-3,.28,0) (3,-2,.42,1/3): u = (0.42 - 0.12) / 3 = 0.1
        let (u, _, _) = rule_output(0.9, -0.8);
        assert!((u - 0.1).abs() < 1e-12, "{u}");
    }

    #[test]
    fn rule_derivatives_match_finite_differences() {
        let d = 1e-7;
        for &(s, dl) in &[
            (0.1, -0.2),
            (0.5, 0.05),
            (-0.7, 0.45),
            (0.9, -0.8),
            (-0.05, 0.95),
        ] {
            let (_, us, ud) = rule_output(s, dl);
            let fs = (rule_output(s + d, dl).0 - rule_output(s - d, dl).0) / (2.0 * d);
            let fdl = (rule_output(s, dl + d).0 - rule_output(s, dl - d).0) / (2.0 * d);
            assert!((us - fs).abs() < 1e-6, "({s},{dl}) d/ds {us} vs {fs}");
            assert!((ud - fdl).abs() < 1e-6, "({s},{dl}) d/dd {ud} vs {fdl}");
        }
    }

    #[test]
    fn first_sample_has_zero_rdot_then_difference_quotient() {
        let mut c = FuzzySmc::new(FuzzyParams::default()).unwrap();
        let rf = RefPoint::default();
        let q = Vector3::zeros();
        // r_0 = 0.01 on joint 1 (dq = -0.01): sigma = 0.1, delta = 0 -> u = 0.1 (mu_0 = .7, mu_1 = .3)
        let dq0 = Vector3::new(-0.01, 0.0, 0.0);
        let out = c.output(&q, &dq0, &rf);
        assert!((out.r[0] - 0.01).abs() < 1e-15);
        assert!(
            (out.tau[0] - (50.0 * 0.01 + 150.0 * 0.1)).abs() < 1e-12,
            "{}",
            out.tau[0]
        );
        assert_eq!(out.tau[1], 0.0);
        assert_eq!(out.fhat, Vector3::zeros());
        c.advance(1e-3, &q, &dq0, &rf).unwrap();
        // r_1 = 0.04, so rdot = (0.04 - 0.01) / 1e-3 = 30, delta = 30 / 150 = 0.2
        // (mu_0 = 0.4, mu_1 = 0.6); sigma = 0.4 (mu_1 = 0.8, mu_2 = 0.2).
        // rules (a, b, weight, value): (1,0,.32,1/3) (1,1,.48,2/3) (2,0,.08,2/3) (2,1,.12,1)
        // u = 0.32/3 + 0.96/3 + 0.16/3 + 0.12 = 0.6; tau = 50 * 0.04 + 150 * 0.6 = 92
        let dq1 = Vector3::new(-0.04, 0.0, 0.0);
        let out = c.output(&q, &dq1, &rf);
        assert!((out.tau[0] - 92.0).abs() < 1e-9, "{}", out.tau[0]);
        // output is pure
        assert_eq!(c.output(&q, &dq1, &rf), out);
    }

    #[test]
    fn saturates_at_plus_minus_kf() {
        let c = FuzzySmc::new(FuzzyParams {
            kv: [0.0; 3],
            ..FuzzyParams::default()
        })
        .unwrap();
        let rf = RefPoint::default();
        let out = c.output(&Vector3::new(-1.0, 1.0, 0.0), &Vector3::zeros(), &rf);
        assert!((out.tau[0] - 150.0).abs() < 1e-12);
        assert!((out.tau[1] + 250.0).abs() < 1e-12);
        assert_eq!(out.tau[2], 0.0);
    }

    #[test]
    fn validate_rejects_bad_parameters() {
        let ok = FuzzyParams::default();
        for (p, name) in [
            (FuzzyParams { phi_s: 0.0, ..ok }, "Phi_s"),
            (
                FuzzyParams {
                    phi_d: [1.0, f64::NAN, 1.0],
                    ..ok
                },
                "Phi_d[2]",
            ),
            (
                FuzzyParams {
                    kf: [-1.0, 1.0, 1.0],
                    ..ok
                },
                "Kf[1]",
            ),
            (
                FuzzyParams {
                    kv: [1.0, 1.0, -1.0],
                    ..ok
                },
                "Kv[3]",
            ),
            (
                FuzzyParams {
                    lambda: [f64::INFINITY, 1.0, 1.0],
                    ..ok
                },
                "Lambda[1]",
            ),
        ] {
            let err = FuzzySmc::new(p).unwrap_err().to_string();
            assert!(err.contains(name), "{err}");
        }
        let mut c = FuzzySmc::new(ok).unwrap();
        assert!(
            c.advance(
                -1.0,
                &Vector3::zeros(),
                &Vector3::zeros(),
                &RefPoint::default()
            )
            .is_err()
        );
        assert_eq!(c.previous, None);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let mut c = FuzzySmc::new(FuzzyParams::default()).unwrap();
        let rf = RefPoint {
            qd: Vector3::new(0.1, 0.2, -0.1),
            dqd: Vector3::new(0.05, -0.1, 0.2),
            ddqd: Vector3::new(-0.1, -0.2, 0.1),
        };
        let q0 = Vector3::new(0.1, 0.2, -0.1);
        let dq0 = Vector3::new(0.02, -0.13, 0.21);
        c.advance(1e-3, &q0, &dq0, &rf).unwrap();
        // small moves so that sigma and delta are interior and off the kinks
        let q = q0 + Vector3::new(1.3e-3, -0.7e-3, 0.4e-3);
        let dq = dq0 + Vector3::new(0.004, -0.011, 0.017);
        let exact = c.sensitivities(&q, &dq, &rf);
        let d = 1e-8;
        for i in 0..3 {
            for col in 0..5 {
                let shift = |sg: f64| {
                    let (mut q, mut dq, mut rf) = (q, dq, rf);
                    match col {
                        0 => q[i] += sg * d,
                        1 => dq[i] += sg * d,
                        2 => rf.qd[i] += sg * d,
                        3 => rf.dqd[i] += sg * d,
                        _ => rf.ddqd[i] += sg * d,
                    }
                    c.output(&q, &dq, &rf)
                };
                let (p, m) = (shift(1.0), shift(-1.0));
                let fd = (p.tau[i] - m.tau[i]) / (2.0 * d);
                let a = exact[i][sens::TAU][col];
                assert!(
                    (a - fd).abs() < 1e-4 * (1.0 + a.abs()),
                    "joint {i} col {col}: {a} vs {fd}"
                );
            }
            // the rdot path matters: much steeper than Kv alone
            assert!(exact[i][sens::TAU][sens::DQ].abs() > 100.0);
        }
    }
}
