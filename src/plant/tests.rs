//! Tests of the plant: each name states the property checked.

use super::*;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

fn v3(a: f64, b: f64, c: f64) -> Vector3<f64> {
    Vector3::new(a, b, c)
}

fn params(model: ArmModel) -> ArmParams {
    ArmParams {
        model,
        ..ArmParams::default()
    }
}

/// Friction and disturbance off: the conservative system.
fn frictionless(model: ArmModel) -> ArmParams {
    ArmParams {
        model,
        fv: [0.0; 3],
        fc: [0.0; 3],
        ..ArmParams::default()
    }
    .with_disturbance(DisturbancePreset::None)
}

fn assert_mat_close(name: &str, got: &Matrix3<f64>, want: [[f64; 3]; 3], tol: f64) {
    for i in 0..3 {
        for j in 0..3 {
            let (g, w) = (got[(i, j)], want[i][j]);
            assert!(
                (g - w).abs() <= tol * (1.0 + w.abs()),
                "{name}[{i},{j}] = {g}, expected {w}"
            );
        }
    }
}

fn assert_vec_close(name: &str, got: &Vector3<f64>, want: [f64; 3], tol: f64) {
    for i in 0..3 {
        assert!(
            (got[i] - want[i]).abs() <= tol * (1.0 + want[i].abs()),
            "{name}[{i}] = {}, expected {}",
            got[i],
            want[i]
        );
    }
}

// Point of the hand checks: q = (0.3, -0.7, 1.1), dq = (0.5, -1.2, 0.8), default parameters.
// The expected numbers were evaluated separately (a short Python script typing in the formulas of
// docs/MODEL.md section 1 term by term), not with this code.
const HQ: [f64; 3] = [0.3, -0.7, 1.1];
const HDQ: [f64; 3] = [0.5, -1.2, 0.8];

#[test]
fn paper_m_c_g_match_hand_computed_values() {
    let p = params(ArmModel::Paper);
    let (q, dq) = (Vector3::from(HQ), Vector3::from(HDQ));
    assert_mat_close(
        "M",
        &p.mass_matrix(&q),
        [
            [17.634142952519518, 4.008671476259758, 0.0],
            [4.008671476259758, 11.708681470525185, 2.5441407352625927],
            [0.0, 2.5441407352625927, 5.6384],
        ],
        1e-12,
    );
    assert_mat_close(
        "C",
        &p.coriolis(&q, &dq),
        [
            [-2.2069351842313925, -1.2873788574683123, 0.0],
            [-0.9195563267630802, -1.4236502852565396, 0.7118251426282696],
            [0.0, -2.135475427884809, 0.0],
        ],
        1e-12,
    );
    assert_vec_close(
        "G",
        &p.gravity(&q),
        [78.23178603440289, 64.0327539747628, 23.10757821754438],
        1e-12,
    );
}

#[test]
fn m_c_g_together_equal_each_alone_bitwise() {
    let (q, dq) = (Vector3::from(HQ), Vector3::from(HDQ));
    for model in [ArmModel::Paper, ArmModel::Planar, ArmModel::Elbow] {
        let p = params(model);
        let (m, c, g) = p.mass_coriolis_gravity(&q, &dq);
        assert_eq!(m, p.mass_matrix(&q), "{model:?}");
        assert_eq!(c, p.coriolis(&q, &dq), "{model:?}");
        assert_eq!(g, p.gravity(&q), "{model:?}");
    }
}

#[test]
fn planar_m_c_g_match_hand_computed_values() {
    let p = params(ArmModel::Planar);
    let (q, dq) = (Vector3::from(HQ), Vector3::from(HDQ));
    assert_mat_close(
        "M",
        &p.mass_matrix(&q),
        [
            [41.047130419343674, 15.68010594493443, 5.420798431732403],
            [15.68010594493443, 11.708681470525187, 2.5441407352625927],
            [5.420798431732403, 2.5441407352625927, 5.6384],
        ],
        1e-12,
    );
    assert_mat_close(
        "C",
        &p.coriolis(&q, &dq),
        [
            [-6.086673168450437, -4.549157422685772, -0.2995794223269055],
            [
                -2.9611660310212042,
                -1.4236502852565396,
                -0.1779562856570676,
            ],
            [-0.6375783162502828, -1.2456939995994718, 0.0],
        ],
        1e-12,
    );
    assert_vec_close(
        "G",
        &p.gravity(&q),
        [171.27052003757134, 68.47249246169963, 19.188360794593244],
        1e-12,
    );
}

#[test]
fn elbow_m_c_g_match_hand_computed_values() {
    let p = params(ArmModel::Elbow);
    let (q, dq) = (Vector3::from(HQ), Vector3::from(HDQ));
    assert_mat_close(
        "M",
        &p.mass_matrix(&q),
        [
            [10.694626807137576, 0.0, 0.0],
            [0.0, 11.708681470525185, 2.5441407352625927],
            [0.0, 2.5441407352625927, 5.6384],
        ],
        1e-12,
    );
    assert_mat_close(
        "C",
        &p.coriolis(&q, &dq),
        [
            [-3.4669376837363166, 1.0504266470169503, -0.5911960818097726],
            [-1.0504266470169503, -1.4236502852565396, 0.7118251426282696],
            [0.5911960818097726, -2.135475427884809, 0.0],
        ],
        1e-12,
    );
    assert_vec_close(
        "G",
        &p.gravity(&q),
        [0.0, 64.0327539747628, 23.10757821754438],
        1e-12,
    );
}

/// Positions of the point masses (planar: in the vertical x-y plane; elbow: in 3-D with z up),
/// written from the geometry, independently of the model code. `None` for masses that do not
/// move (m1 of the elbow arm sits on the yaw axis).
fn mass_positions(model: ArmModel, l: [f64; 3], q: &Vector3<f64>) -> [Option<[f64; 3]>; 3] {
    let [l1, l2, l3] = l;
    match model {
        ArmModel::Planar => {
            let a1 = q[0];
            let a2 = q[0] + q[1];
            let a3 = a2 + q[2];
            let p1 = [l1 * a1.cos(), l1 * a1.sin(), 0.0];
            let p2 = [p1[0] + l2 * a2.cos(), p1[1] + l2 * a2.sin(), 0.0];
            let p3 = [p2[0] + l3 * a3.cos(), p2[1] + l3 * a3.sin(), 0.0];
            [Some(p1), Some(p2), Some(p3)]
        }
        ArmModel::Elbow => {
            let r2 = l2 * q[1].cos();
            let z2 = l2 * q[1].sin();
            let r3 = r2 + l3 * (q[1] + q[2]).cos();
            let z3 = z2 + l3 * (q[1] + q[2]).sin();
            let (s1, c1) = q[0].sin_cos();
            [
                None,
                Some([r2 * c1, r2 * s1, z2]),
                Some([r3 * c1, r3 * s1, z3]),
            ]
        }
        ArmModel::Paper => unreachable!("the paper model has no geometry"),
    }
}

/// M = sum_i m_i J_i^T J_i + diag(J) with the Jacobians J_i taken by central differences of the
/// positions; V = g sum_i m_i height_i.
fn physical_m_and_v(p: &ArmParams, q: &Vector3<f64>) -> (Matrix3<f64>, f64) {
    let eps = 1e-6;
    let mut m = Matrix3::from_diagonal(&Vector3::from(p.j));
    let base = mass_positions(p.model, p.l, q);
    let mut v = 0.0;
    for (i, pos) in base.iter().enumerate() {
        let Some(pos) = pos else { continue };
        let height = if p.model == ArmModel::Planar {
            pos[1]
        } else {
            pos[2]
        };
        v += p.g * p.m[i] * height;
        let mut jac = nalgebra::Matrix3::<f64>::zeros();
        for k in 0..3 {
            let mut qp = *q;
            let mut qm = *q;
            qp[k] += eps;
            qm[k] -= eps;
            let pp = mass_positions(p.model, p.l, &qp)[i].unwrap();
            let pm = mass_positions(p.model, p.l, &qm)[i].unwrap();
            for r in 0..3 {
                jac[(r, k)] = (pp[r] - pm[r]) / (2.0 * eps);
            }
        }
        m += p.m[i] * jac.transpose() * jac;
    }
    (m, v)
}

#[test]
fn planar_and_elbow_mass_matrix_equal_point_mass_jacobian_construction() {
    for model in [ArmModel::Planar, ArmModel::Elbow] {
        let p = ArmParams {
            m: [1.7, 2.9, 3.3],
            l: [1.1, 0.9, 0.55],
            j: [0.5, 0.7, 0.3],
            ..params(model)
        };
        for q in [v3(0.3, -0.7, 1.1), v3(-2.0, 2.5, -0.4), v3(0.0, 0.0, 0.0)] {
            let (want, _) = physical_m_and_v(&p, &q);
            let got = p.mass_matrix(&q);
            assert!(
                (got - want).abs().max() < 1e-7,
                "{model}: M = {got} but the point-mass construction gives {want}"
            );
        }
    }
}

#[test]
fn planar_and_elbow_gravity_is_gradient_of_independent_potential() {
    let eps = 1e-6;
    for model in [ArmModel::Planar, ArmModel::Elbow] {
        let p = params(model);
        for q in [v3(0.3, -0.7, 1.1), v3(-2.0, 2.5, -0.4)] {
            let (_, v) = physical_m_and_v(&p, &q);
            let pe = potential_energy(&p, &q).unwrap();
            assert!((pe - v).abs() < 1e-9, "{model}: V = {pe}, expected {v}");
            let g = p.gravity(&q);
            for k in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp[k] += eps;
                qm[k] -= eps;
                let dv = (physical_m_and_v(&p, &qp).1 - physical_m_and_v(&p, &qm).1) / (2.0 * eps);
                assert!(
                    (g[k] - dv).abs() < 1e-6,
                    "{model}: G[{k}] = {}, dV = {dv}",
                    g[k]
                );
            }
        }
    }
}

#[test]
fn paper_gravity_is_not_a_gradient_and_has_no_potential() {
    let p = params(ArmModel::Paper);
    let q = v3(0.3, -0.7, 1.1);
    let eps = 1e-6;
    let d = |i: usize, k: usize| {
        let (mut qp, mut qm) = (q, q);
        qp[k] += eps;
        qm[k] -= eps;
        (p.gravity(&qp)[i] - p.gravity(&qm)[i]) / (2.0 * eps)
    };
    assert!((d(0, 1) - d(1, 0)).abs() > 1.0, "dG1/dq2 == dG2/dq1");
    assert_eq!(potential_energy(&p, &q), None);
    assert_eq!(total_energy(&p, &q, &q), None);
}

fn grid() -> impl Iterator<Item = Vector3<f64>> {
    let n = 9;
    let a =
        move |k: usize| -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
    (0..n).flat_map(move |i| {
        (0..n).flat_map(move |j| (0..n).map(move |k| v3(a(i), a(j) + 0.1, a(k) - 0.2)))
    })
}

#[test]
fn mass_matrix_symmetric_positive_definite_over_q_grid_all_models() {
    for model in ArmModel::ALL {
        let p = params(model);
        for q in grid() {
            let m = p.mass_matrix(&q);
            assert!(
                (m - m.transpose()).abs().max() == 0.0,
                "{model}: M not symmetric at {q}"
            );
            let min = SymmetricEigen::new(m).eigenvalues.min();
            // Every model adds J_i = 4 to a positive semidefinite matrix.
            assert!(min > 0.0, "{model}: smallest eigenvalue {min} at {q}");
        }
    }
}

#[test]
fn paper_smallest_eigenvalue_is_4_06_at_q_zero_and_minimal_there() {
    let p = ArmParams::default();
    let at_zero = SymmetricEigen::new(p.mass_matrix(&Vector3::zeros()))
        .eigenvalues
        .min();
    // 4.058483... (a bisection of the characteristic polynomial done separately).
    assert!((at_zero - 4.058483284574335).abs() < 1e-9, "{at_zero}");
    for q in grid() {
        let min = SymmetricEigen::new(p.mass_matrix(&q)).eigenvalues.min();
        assert!(min >= at_zero - 1e-12, "smaller eigenvalue {min} at {q}");
    }
}

/// dM_ab / dq_k by central differences of the mass matrix.
fn dm(p: &ArmParams, q: &Vector3<f64>, k: usize) -> Matrix3<f64> {
    let eps = 1e-6;
    let (mut qp, mut qm) = (*q, *q);
    qp[k] += eps;
    qm[k] -= eps;
    (p.mass_matrix(&qp) - p.mass_matrix(&qm)) / (2.0 * eps)
}

#[test]
fn coriolis_equals_christoffel_symbols_of_mass_matrix_all_models() {
    for model in ArmModel::ALL {
        let p = params(model);
        for (q, dq) in [
            (v3(0.3, -0.7, 1.1), v3(0.5, -1.2, 0.8)),
            (v3(-2.0, 2.5, -0.4), v3(-1.5, 0.3, 2.2)),
        ] {
            let d = [dm(&p, &q, 0), dm(&p, &q, 1), dm(&p, &q, 2)];
            let c = p.coriolis(&q, &dq);
            for k in 0..3 {
                for j in 0..3 {
                    let want: f64 = (0..3)
                        .map(|i| 0.5 * (d[i][(k, j)] + d[j][(k, i)] - d[k][(i, j)]) * dq[i])
                        .sum();
                    assert!(
                        (c[(k, j)] - want).abs() < 1e-7,
                        "{model}: C[{k},{j}] = {}, Christoffel gives {want}",
                        c[(k, j)]
                    );
                }
            }
        }
    }
}

/// A trajectory of `n` steps of `h` from (q0, dq0) under a constant torque.
fn trajectory(p: &ArmParams, h: f64, n: usize, tau: Vector3<f64>) -> Vec<[f64; 6]> {
    let mut arm = Arm::new(p.clone()).unwrap();
    let mut out = vec![arm.state()];
    for k in 0..n {
        arm.step(k as f64 * h, h, &tau, &Vector3::zeros()).unwrap();
        out.push(arm.state());
    }
    out
}

fn split(x: &[f64; 6]) -> (Vector3<f64>, Vector3<f64>) {
    (v3(x[0], x[1], x[2]), v3(x[3], x[4], x[5]))
}

#[test]
fn mdot_minus_2c_skew_symmetric_along_trajectory_all_models() {
    let h = 1e-4;
    for model in ArmModel::ALL {
        let p = ArmParams {
            q0: [0.2, -0.4, 0.9],
            dq0: [1.0, -2.0, 1.5],
            ..params(model)
        };
        let traj = trajectory(&p, h, 2000, v3(20.0, -10.0, 5.0));
        for k in (1..traj.len() - 1).step_by(97) {
            let (qm, _) = split(&traj[k - 1]);
            let (qp, _) = split(&traj[k + 1]);
            let (q, dq) = split(&traj[k]);
            let mdot = (p.mass_matrix(&qp) - p.mass_matrix(&qm)) / (2.0 * h);
            let s = mdot - 2.0 * p.coriolis(&q, &dq);
            let asym = (s + s.transpose()).abs().max();
            let scale = 1.0 + mdot.abs().max();
            assert!(
                asym < 1e-5 * scale,
                "{model}: (dM/dt - 2C) + its transpose = {asym} at step {k}"
            );
        }
    }
}

/// Largest |E(t) - E(0)| over 2 s from a moving start, planar and elbow, tau = 0.
fn energy_drift(model: ArmModel, h: f64) -> (f64, f64) {
    let p = ArmParams {
        q0: [0.3, -0.5, 0.8],
        dq0: [1.0, -0.5, 0.7],
        ..frictionless(model)
    };
    let n = (2.0 / h).round() as usize;
    let traj = trajectory(&p, h, n, Vector3::zeros());
    let energy = |x: &[f64; 6]| {
        let (q, dq) = split(x);
        total_energy(&p, &q, &dq).unwrap()
    };
    let e0 = energy(&traj[0]);
    let ke0 = kinetic_energy(&p, &Vector3::from(p.q0), &Vector3::from(p.dq0));
    let drift = traj
        .iter()
        .map(|x| (energy(x) - e0).abs())
        .fold(0.0, f64::max);
    (drift, ke0)
}

#[test]
fn planar_and_elbow_conserve_energy_rk4_drift_tiny_and_shrinks_fourth_order() {
    for model in [ArmModel::Planar, ArmModel::Elbow] {
        let (d1, ke) = energy_drift(model, 4e-3);
        let (d2, _) = energy_drift(model, 2e-3);
        assert!(ke > 1.0, "the test start should move: KE = {ke}");
        // Euler at these steps drifts by O(1e-2) J; RK4 by far less.
        assert!(d2 < 1e-7 * ke, "{model}: energy drift {d2} J with h = 2e-3");
        let ratio = d1 / d2;
        assert!(
            ratio > 10.0,
            "{model}: drift {d1} -> {d2} when h halves (ratio {ratio}, expected ~16)"
        );
    }
}

#[test]
fn paper_work_energy_identity_along_trajectory() {
    // d/dt (1/2 dq^T M dq) = dq^T (tau - G - F - tau_d), friction and disturbance on; the
    // start and torque keep every dq_i away from 0 so sgn does not switch.
    let h = 1e-4;
    let tau = v3(60.0, 40.0, 30.0);
    let p = ArmParams {
        q0: [0.1, -0.3, 0.4],
        dq0: [1.5, 1.0, 2.0],
        ..ArmParams::default().with_disturbance(DisturbancePreset::Large)
    };
    let traj = trajectory(&p, h, 2000, tau);
    let ke = |x: &[f64; 6]| {
        let (q, dq) = split(x);
        kinetic_energy(&p, &q, &dq)
    };
    let mut checked = 0;
    for k in 1..traj.len() - 1 {
        let (q, dq) = split(&traj[k]);
        assert!(dq.iter().all(|v| *v > 0.05), "dq approached 0: {dq}");
        let lhs = (ke(&traj[k + 1]) - ke(&traj[k - 1])) / (2.0 * h);
        let t = k as f64 * h;
        let power = dq.dot(&(tau - p.gravity(&q) - p.friction(&dq) - p.disturbance(t)));
        assert!(
            (lhs - power).abs() < 1e-5 * (1.0 + power.abs()),
            "step {k}: dKE/dt = {lhs}, power = {power}"
        );
        checked += 1;
    }
    assert_eq!(checked, 1999);
}

/// Final-state error after 1 s of steps h = 0.01 with `n` substeps against 512 substeps.
fn convergence_errors(p: &ArmParams, subs: &[u32]) -> Vec<f64> {
    let run = |n: u32| {
        let pn = ArmParams {
            substeps: n,
            ..p.clone()
        };
        *trajectory(&pn, 0.01, 100, v3(30.0, 15.0, 5.0))
            .last()
            .unwrap()
    };
    let reference = run(512);
    subs.iter()
        .map(|&n| {
            let x = run(n);
            (0..6)
                .map(|i| (x[i] - reference[i]).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn rk4_error_drops_16x_when_substeps_double_without_friction() {
    for model in ArmModel::ALL {
        // Disturbance kept on: it is evaluated at every stage time, so still 4th order.
        let p = ArmParams {
            q0: [0.2, -0.4, 0.9],
            dq0: [1.0, -2.0, 1.5],
            ..frictionless(model).with_disturbance(DisturbancePreset::Large)
        };
        let e = convergence_errors(&p, &[1, 2, 4]);
        for w in e.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (12.0..20.0).contains(&ratio),
                "{model}: errors {e:?}, ratio {ratio} (expected ~16)"
            );
        }
    }
}

#[test]
fn rk4_still_converges_with_coulomb_friction() {
    let p = ArmParams {
        dq0: [0.3, -0.2, 0.1],
        ..ArmParams::default()
    };
    let e = convergence_errors(&p, &[1, 2, 4, 8, 16, 32, 64]);
    // The sgn term makes the error irregular (it depends on where the sign switches fall
    // within a step) and only first order, but it still converges: every refinement beats one
    // substep, quadrupling the substeps always helps, and 32-64 substeps gain 20x.
    for k in 1..e.len() {
        assert!(e[k] < e[0], "errors {e:?}");
    }
    for k in 0..e.len() - 2 {
        assert!(e[k + 2] < e[k], "errors {e:?}");
    }
    assert!(e[5].max(e[6]) < e[0] / 20.0, "errors {e:?}");
}

#[test]
fn substeps_equal_repeated_single_steps() {
    let p = ArmParams {
        substeps: 4,
        dq0: [0.3, -0.2, 0.1],
        ..ArmParams::default()
    };
    let mut a = Arm::new(p.clone()).unwrap();
    let mut b = Arm::new(ArmParams { substeps: 1, ..p }).unwrap();
    let tau = v3(3.0, -2.0, 1.0);
    let ext = v3(0.5, 0.0, -0.5);
    a.step(0.7, 0.004, &tau, &ext).unwrap();
    for k in 0..4 {
        b.step(0.7 + k as f64 * 0.001, 0.001, &tau, &ext).unwrap();
    }
    for i in 0..6 {
        assert!((a.state()[i] - b.state()[i]).abs() < 1e-14);
    }
    assert!((a.time() - 0.704).abs() < 1e-15);
}

#[test]
fn tau_ext_adds_to_tau() {
    let p = ArmParams::default();
    let mut a = Arm::new(p.clone()).unwrap();
    let mut b = Arm::new(p).unwrap();
    a.step(0.0, 1e-3, &v3(5.0, 1.0, -2.0), &v3(1.0, 2.0, 3.0))
        .unwrap();
    b.step(0.0, 1e-3, &v3(6.0, 3.0, 1.0), &Vector3::zeros())
        .unwrap();
    assert_eq!(a.state(), b.state());
    assert_ne!(a.state(), Arm::new(ArmParams::default()).unwrap().state());
}

#[test]
fn friction_uses_sgn_with_zero_at_zero() {
    let p = ArmParams::default();
    let f = p.friction(&v3(0.0, 2.0, -0.5));
    assert_eq!(f, v3(0.0, 10.0 * 2.0 + 3.0, -5.0 - 3.0));
    assert_eq!(p.friction(&v3(-0.0, 0.0, 0.0)), Vector3::zeros());
}

#[test]
fn disturbance_is_alpha_sin_beta_pi_t() {
    let p = ArmParams {
        beta: [1.0, 0.5, 2.0],
        ..ArmParams::default()
    };
    let d = p.disturbance(0.5);
    let want = [
        0.8,
        4.5 * (0.25 * std::f64::consts::PI).sin(),
        4.5 * std::f64::consts::PI.sin(),
    ];
    assert_vec_close("tau_d", &d, want, 1e-15);
}

#[test]
fn defaults_are_paper_model_with_general_disturbance_at_rest() {
    let p = ArmParams::default();
    assert_eq!(p.model, ArmModel::Paper);
    assert_eq!(p.m, [2.0, 3.0, 4.0]);
    assert_eq!(p.l, [1.22, 0.78, 0.64]);
    assert_eq!(p.j, [4.0; 3]);
    assert_eq!(p.g, 9.8);
    assert_eq!((p.fv, p.fc), ([10.0; 3], [3.0; 3]));
    assert_eq!((p.alpha, p.beta), ([0.8, 4.5, 4.5], [1.0; 3]));
    assert_eq!((p.q0, p.dq0, p.substeps), ([0.0; 3], [0.0; 3], 1));
    let large = p.clone().with_disturbance(DisturbancePreset::Large);
    assert_eq!(large.alpha, [37.0, 118.0, 118.0]);
    let none = p.with_disturbance(DisturbancePreset::None);
    assert_eq!(none.alpha, [0.0; 3]);
    let arm = Arm::new(ArmParams::default()).unwrap();
    assert_eq!((arm.state(), arm.time()), ([0.0; 6], 0.0));
}

#[test]
fn names_parse_display_and_serde_round_trip() {
    for m in ArmModel::ALL {
        assert_eq!(m.to_string().parse::<ArmModel>().unwrap(), m);
        assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{m}\""));
    }
    for d in DisturbancePreset::ALL {
        assert_eq!(d.to_string().parse::<DisturbancePreset>().unwrap(), d);
    }
    assert_eq!("Planar".parse::<ArmModel>().unwrap(), ArmModel::Planar);
    let err = "scara".parse::<ArmModel>().unwrap_err();
    assert!(err.to_string().contains("scara") && err.to_string().contains("elbow"));
    assert!("huge".parse::<DisturbancePreset>().is_err());

    let mut arm = Arm::new(params(ArmModel::Elbow)).unwrap();
    arm.step(0.0, 1e-3, &v3(1.0, 2.0, 3.0), &Vector3::zeros())
        .unwrap();
    let json = serde_json::to_string(&arm).unwrap();
    let back: Arm = serde_json::from_str(&json).unwrap();
    // serde_json (without its float_roundtrip feature) may change the last bit of a float.
    assert_eq!(back.params(), arm.params());
    assert_eq!(back.time(), arm.time());
    for i in 0..6 {
        let (a, b) = (back.state()[i], arm.state()[i]);
        assert!((a - b).abs() <= 1e-15 * b.abs(), "x[{i}]: {a} vs {b}");
    }
}

fn invalid_name(p: ArmParams) -> (String, String) {
    match p.validate() {
        Err(e @ PlantError::InvalidParameter { .. }) => {
            let PlantError::InvalidParameter { ref name, .. } = e else {
                unreachable!()
            };
            (name.clone(), e.to_string())
        }
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn validation_names_parameter_and_range() {
    let d = ArmParams::default;
    let cases: Vec<(ArmParams, &str, &str)> = vec![
        (
            ArmParams {
                m: [2.0, 0.0, 4.0],
                ..d()
            },
            "m[2]",
            "> 0",
        ),
        (
            ArmParams {
                m: [-1.0, 3.0, 4.0],
                ..d()
            },
            "m[1]",
            "> 0",
        ),
        (
            ArmParams {
                l: [1.0, 1.0, f64::NAN],
                ..d()
            },
            "l[3]",
            "> 0",
        ),
        (
            ArmParams {
                j: [4.0, 0.0, 4.0],
                ..d()
            },
            "J[2]",
            "> 0",
        ),
        (ArmParams { g: f64::NAN, ..d() }, "g", ">= 0"),
        (
            ArmParams {
                g: f64::INFINITY,
                ..d()
            },
            "g",
            ">= 0",
        ),
        (ArmParams { g: -9.8, ..d() }, "g", ">= 0"),
        (
            ArmParams {
                fv: [10.0, -0.1, 10.0],
                ..d()
            },
            "fv[2]",
            ">= 0",
        ),
        (
            ArmParams {
                fc: [3.0, 3.0, -3.0],
                ..d()
            },
            "fc[3]",
            ">= 0",
        ),
        (
            ArmParams {
                alpha: [f64::NAN, 0.0, 0.0],
                ..d()
            },
            "alpha[1]",
            "finite",
        ),
        (
            ArmParams {
                beta: [1.0, f64::NEG_INFINITY, 1.0],
                ..d()
            },
            "beta[2]",
            "finite",
        ),
        (
            ArmParams {
                q0: [0.0, 0.0, f64::NAN],
                ..d()
            },
            "q0[3]",
            "1e3",
        ),
        (
            ArmParams {
                dq0: [2e3, 0.0, 0.0],
                ..d()
            },
            "dq0[1]",
            "1e3",
        ),
        (ArmParams { substeps: 0, ..d() }, "substeps", "1..=1000"),
        (
            ArmParams {
                substeps: 1001,
                ..d()
            },
            "substeps",
            "1..=1000",
        ),
    ];
    for (p, name, range) in cases {
        let (got, msg) = invalid_name(p.clone());
        assert_eq!(got, name, "{msg}");
        assert!(msg.contains(name) && msg.contains(range), "{msg}");
        assert!(Arm::new(p).is_err());
    }
    assert!(
        ArmParams {
            substeps: 1000,
            ..d()
        }
        .validate()
        .is_ok()
    );
    for m in ArmModel::ALL {
        assert!(params(m).validate().is_ok());
    }
}

#[test]
fn validation_rejects_mass_matrix_that_is_not_positive_definite() {
    // Finite but overflowing parameters: M(q0) is not finite, so it has no Cholesky factor.
    let p = ArmParams {
        m: [1e300, 1e300, 1e300],
        l: [1e10, 1e10, 1e10],
        ..ArmParams::default()
    };
    let err = p.validate().unwrap_err();
    assert!(
        matches!(err, PlantError::NotPositiveDefinite { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("positive definite"));
}

#[test]
fn step_rejects_bad_inputs_and_keeps_state() {
    let mut arm = Arm::new(ArmParams {
        dq0: [0.1, 0.2, 0.3],
        ..ArmParams::default()
    })
    .unwrap();
    let before = arm.clone();
    let z = Vector3::zeros();
    for (t, h, tau, ext, name) in [
        (0.0, 0.0, z, z, "h"),
        (0.0, -1e-3, z, z, "h"),
        (0.0, f64::NAN, z, z, "h"),
        (f64::INFINITY, 1e-3, z, z, "t"),
        (0.0, 1e-3, v3(0.0, f64::NAN, 0.0), z, "tau[2]"),
        (0.0, 1e-3, z, v3(0.0, 0.0, f64::INFINITY), "tau_ext[3]"),
    ] {
        let err = arm.step(t, h, &tau, &ext).unwrap_err();
        assert!(
            matches!(&err, PlantError::InvalidInput { name: n, .. } if n == name),
            "{err}"
        );
        assert_eq!(arm, before);
    }
    // A torque that throws the state past the bound within one step.
    let err = arm.step(0.0, 1e-3, &v3(1e9, 0.0, 0.0), &z).unwrap_err();
    assert!(matches!(err, PlantError::Diverged { .. }), "{err}");
    assert_eq!(arm, before);
    // Overflow to inf inside the stages is reported as divergence too.
    let err = arm.step(0.0, 1e-3, &v3(1e300, 1e300, 0.0), &z).unwrap_err();
    assert!(matches!(err, PlantError::Diverged { .. }), "{err}");
    assert_eq!(arm, before);
    assert!(arm.step(0.0, 1e-3, &z, &z).is_ok());
}

#[test]
fn set_state_and_set_params_validate_and_keep_old_values_on_error() {
    let mut arm = Arm::new(ArmParams::default()).unwrap();
    let x = [0.1, 0.2, 0.3, -0.1, -0.2, -0.3];
    arm.set_state(x, 2.0).unwrap();
    assert_eq!((arm.state(), arm.time()), (x, 2.0));
    assert_eq!(arm.q(), v3(0.1, 0.2, 0.3));
    assert_eq!(arm.dq(), v3(-0.1, -0.2, -0.3));
    let err = arm
        .set_state([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], 0.0)
        .unwrap_err();
    assert!(
        matches!(err, PlantError::InvalidState { index: 1, value } if value.is_nan()),
        "{err}"
    );
    assert_eq!(arm.state(), x);
    assert!(arm.set_state([0.0, 0.0, 0.0, 0.0, 0.0, 1e4], 0.0).is_err());
    assert!(
        arm.set_params(ArmParams {
            fv: [-1.0; 3],
            ..ArmParams::default()
        })
        .is_err()
    );
    assert_eq!(arm.params(), &ArmParams::default());
    arm.set_params(ArmParams {
        fc: [0.0; 3],
        ..ArmParams::default()
    })
    .unwrap();
    assert_eq!(arm.params().fc, [0.0; 3]);
    assert_eq!(arm.state(), x);
}

#[test]
fn acceleration_solves_equation_of_motion_all_models() {
    for model in ArmModel::ALL {
        let p = params(model);
        let (q, dq) = (Vector3::from(HQ), Vector3::from(HDQ));
        let (t, tau) = (0.37, v3(12.0, -7.0, 3.0));
        let ddq = p.acceleration(t, &q, &dq, &tau).unwrap();
        let lhs = p.mass_matrix(&q) * ddq
            + p.coriolis(&q, &dq) * dq
            + p.gravity(&q)
            + p.friction(&dq)
            + p.disturbance(t);
        assert!(
            (lhs - tau).abs().max() < 1e-12 * (1.0 + tau.abs().max()),
            "{model}: M ddq + C dq + G + F + tau_d = {lhs}, tau = {tau}"
        );
    }
}

/// Friction modes (the Model Exchange event treatment, docs/MODEL.md section 1): every joint
/// sliding in the direction of its velocity gives the plain derivatives.
#[test]
fn derivatives_in_modes_equal_the_plain_derivatives_when_every_joint_slides_with_its_velocity() {
    for model in ArmModel::ALL {
        let mut arm = Arm::new(params(model)).unwrap();
        arm.set_state([HQ[0], HQ[1], HQ[2], HDQ[0], HDQ[1], HDQ[2]], 0.37)
            .unwrap();
        let (tau, tau_ext) = (v3(12.0, -7.0, 3.0), v3(0.5, 0.0, -1.0));
        let modes: FrictionModes = [1, -1, 1];
        let plain = arm.derivatives(&tau, &tau_ext).unwrap();
        let held = arm.derivatives_in_modes(&tau, &tau_ext, &modes).unwrap();
        for k in 0..6 {
            assert!(
                (plain[k] - held[k]).abs() <= 1e-12 * (1.0 + plain[k].abs()),
                "{model}: component {k}: {} held, {} plain",
                held[k],
                plain[k]
            );
        }
        // Sliding on: each indicator is the velocity in the direction of its mode, positive.
        let z = arm
            .mode_switching_functions(&tau, &tau_ext, &modes)
            .unwrap();
        assert_eq!(z, [HDQ[0], -HDQ[1], HDQ[2]]);
        let mut m = Some(modes);
        assert!(!arm.update_modes(&tau, &tau_ext, &mut m).unwrap());
        assert_eq!(m, Some(modes), "{model}: a sliding joint keeps its mode");
    }
}

/// At rest without gravity or disturbance, the holding torque of a stuck joint is the torque
/// applied to it: a stuck joint stays (dq_i' = q_i' = 0) while that is within fc_i, and its
/// friction balances the equation of motion.
#[test]
fn a_stuck_joint_does_not_move_and_its_friction_holds_it() {
    let p = ArmParams {
        g: 0.0,
        ..ArmParams::default()
    }
    .with_disturbance(DisturbancePreset::None);
    let mut arm = Arm::new(p.clone()).unwrap();
    arm.set_state([HQ[0], HQ[1], HQ[2], 0.0, 0.0, 0.0], 0.0)
        .unwrap();
    let tau = v3(0.0, 1.0, 2.0);
    let zero = Vector3::zeros();
    let stuck: FrictionModes = [0, 0, 0];
    let d = arm.derivatives_in_modes(&tau, &zero, &stuck).unwrap();
    assert_eq!(d, [0.0; 6]);
    let z = arm.mode_switching_functions(&tau, &zero, &stuck).unwrap();
    assert_eq!(z, [3.0, 2.0, 1.0], "fc - |holding torque|");
    // Joint 1 sliding, 2 and 3 stuck: joint 1 accelerates against its friction, the others
    // hold, and M ddq + C dq + G + F + hold = tau.
    let modes: FrictionModes = [-1, 0, 0];
    let (q, dq) = (arm.q(), arm.dq());
    let (ddq, hold) = p.acceleration_in_modes(0.0, &q, &dq, &tau, &modes).unwrap();
    assert!(ddq[0] > 0.0 && ddq[1] == 0.0 && ddq[2] == 0.0, "{ddq}");
    assert_eq!(hold[0], 0.0);
    let f = v3(-p.fc[0], 0.0, 0.0) + hold;
    let residual = p.mass_matrix(&q) * ddq + f - tau;
    assert!(residual.abs().max() < 1e-12, "{residual}");
}

/// The event update: a joint that stopped sticks where its friction can hold it (its velocity
/// set to exactly 0) and breaks away in the direction of the torque where it cannot.
#[test]
fn update_modes_sticks_a_stopped_joint_and_breaks_away_past_fc() {
    let p = ArmParams {
        g: 0.0,
        ..ArmParams::default()
    }
    .with_disturbance(DisturbancePreset::None);
    let mut arm = Arm::new(p).unwrap();
    let zero = Vector3::zeros();
    // The first update at rest with a small torque: every joint sticks.
    let mut modes = None;
    assert!(
        !arm.update_modes(&v3(1.0, -2.0, 0.5), &zero, &mut modes)
            .unwrap()
    );
    assert_eq!(modes, Some([0, 0, 0]));
    // Joint 3 sliding forward has just crossed dq = 0 (its indicator crossed 0): with 1 N m
    // on it, it sticks and its velocity is set to 0.
    arm.set_state([0.0, 0.0, 0.0, 0.0, 0.0, -1e-9], 0.0)
        .unwrap();
    let mut modes = Some([0, 0, 1]);
    assert!(
        arm.update_modes(&v3(0.0, 0.0, 1.0), &zero, &mut modes)
            .unwrap()
    );
    assert_eq!((modes, arm.dq()[2]), (Some([0, 0, 0]), 0.0));
    // Stuck, the torque on joint 3 rises past fc = 3: the indicator fc - |hold| is negative
    // and the update lets it slide backwards, the way the torque drives it.
    let tau = v3(0.0, 0.0, -3.5);
    let stuck = modes.unwrap();
    let z = arm.mode_switching_functions(&tau, &zero, &stuck).unwrap();
    assert!(z[2] < 0.0 && z[0] > 0.0 && z[1] > 0.0, "{z:?}");
    assert!(!arm.update_modes(&tau, &zero, &mut modes).unwrap());
    assert_eq!(modes, Some([0, 0, -1]));
    let d = arm
        .derivatives_in_modes(&tau, &zero, &modes.unwrap())
        .unwrap();
    assert!(d[5] < 0.0 && d[2] == 0.0, "{d:?}");
    let z = arm
        .mode_switching_functions(&tau, &zero, &modes.unwrap())
        .unwrap();
    assert_eq!(z[2], 0.0, "the new mode starts at its boundary, dq = 0");
}

#[test]
fn check_refuses_a_state_or_time_that_set_state_would_refuse() {
    let mut arm = Arm::new(ArmParams::default()).unwrap();
    assert_eq!(arm.check(), Ok(()));
    arm.x[4] = f64::NAN;
    assert!(matches!(
        arm.check(),
        Err(PlantError::InvalidState { index: 4, .. })
    ));
    arm.x[4] = 2e3;
    assert!(matches!(
        arm.check(),
        Err(PlantError::InvalidState { index: 4, .. })
    ));
    arm.x[4] = 0.0;
    arm.t = f64::INFINITY;
    assert!(matches!(arm.check(), Err(PlantError::InvalidInput { .. })));
    arm.t = 0.0;
    arm.params.m[0] = -1.0;
    assert!(matches!(
        arm.check(),
        Err(PlantError::InvalidParameter { .. })
    ));
}

#[test]
fn check_modes_wants_known_modes_and_stuck_joints_at_rest() {
    let mut arm = Arm::new(ArmParams::default()).unwrap();
    assert_eq!(arm.check_modes(&[1, 0, -1]), Ok(()));
    assert_eq!(
        arm.check_modes(&[2, 0, 0]),
        Err(PlantError::InvalidModes([2, 0, 0]))
    );
    arm.set_state([0.0, 0.0, 0.0, 0.0, 0.3, 0.0], 0.0).unwrap();
    let e = arm.check_modes(&[1, 0, 1]).unwrap_err();
    assert_eq!(e, PlantError::StuckButMoving { joint: 2, dq: 0.3 });
    assert_eq!(e.to_string(), "joint 2 is stuck but dq[2] = 0.3");
}

#[test]
fn derivatives_and_event_functions_with_modes_or_without() {
    let mut arm = Arm::new(ArmParams::default()).unwrap();
    arm.set_state([0.1, -0.2, 0.3, 0.5, -0.2, 1e-3], 0.4)
        .unwrap();
    let (tau, zero) = (v3(1.0, -2.0, 0.5), Vector3::zeros());
    let modes = [1, -1, 1];
    assert_eq!(
        arm.derivatives_with(&tau, &zero, None),
        arm.derivatives(&tau, &zero)
    );
    assert_eq!(
        arm.derivatives_with(&tau, &zero, Some(&modes)),
        arm.derivatives_in_modes(&tau, &zero, &modes)
    );
    assert_eq!(
        arm.event_functions(&tau, &zero, None),
        Ok(arm.switching_functions())
    );
    assert_eq!(
        arm.event_functions(&tau, &zero, Some(&modes)),
        arm.mode_switching_functions(&tau, &zero, &modes)
    );
}
