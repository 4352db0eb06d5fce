//! Helpers shared by the tests of the built units (the third-party importer tests `fmi_rs_import`,
//! `fmi_crate_import`, and the tests through our master): loading a unit, the paper loop, the
//! in-process plant reference they are compared with, and the comparison.
//!
//! The built units come only from `testkit::built_units()` (or `built_fmus`), which skips and
//! says so without them (a plain `cargo test` on a fresh clone) and fails instead under the test
//! command, which builds them: each helper here takes the `Built` it handed out.

// Each test crate uses a different subset of these helpers.
#![allow(dead_code)]

use nalgebra::Vector3;
use robotarm::plant::{Arm, ArmParams};
use testkit::Built;

/// Communication step of the comparisons [s].
pub const H: f64 = 1e-3;

/// Steps of the comparisons: 1 s at 1 ms.
pub const STEPS: usize = 1000;

/// The agreement required between an imported FMU and the in-process model.
pub const TOL: f64 = 1e-12;

/// `<id>.fmu` of `built`, loaded by the project's master.
pub fn load(built: &Built, id: &str) -> fmi_master::Fmu {
    let path = built.fmu(id);
    fmi_master::Fmu::load(&path).unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()))
}

/// RobotArm3 and the controller `unit` of `built`, wired as in the paper (q, dq to the
/// controller, tau back), with `bindings` (`Instance.variable`, value) set.
pub fn closed_loop(built: &Built, unit: &str, bindings: &[(String, String)]) -> fmi_master::System {
    let mut system = fmi_master::System::new("closed_loop");
    system
        .add_instance("RobotArm3", load(built, "RobotArm3"))
        .unwrap();
    system.add_instance(unit, load(built, unit)).unwrap();
    for i in 1..=3 {
        for (from, to) in [
            (format!("RobotArm3.q[{i}]"), format!("{unit}.q[{i}]")),
            (format!("RobotArm3.dq[{i}]"), format!("{unit}.dq[{i}]")),
            (format!("{unit}.tau[{i}]"), format!("RobotArm3.tau[{i}]")),
        ] {
            system.connect(&from, &to).unwrap();
        }
    }
    for (target, value) in bindings {
        system.set_parameter(target, value).unwrap();
    }
    system
}

/// One constant-torque plant experiment, run both through an importer and in-process.
#[derive(Clone, Debug)]
pub struct PlantCase {
    /// FMI parameters to set before initialisation (Real), e.g. `("m[2]", 3.5)`.
    pub reals: Vec<(&'static str, f64)>,
    /// FMI parameters to set before initialisation (Integer / Enumeration).
    pub integers: Vec<(&'static str, i32)>,
    /// The same configuration for the in-process plant.
    pub params: ArmParams,
    /// Constant inputs `tau[1..3]`, `tau_ext[1..3]` [N m].
    pub tau: [f64; 3],
    pub tau_ext: [f64; 3],
}

impl PlantCase {
    /// The paper model under the default (general) disturbance with one mass changed.
    pub fn paper() -> Self {
        let mut params = ArmParams::default();
        params.m[1] = 3.5;
        PlantCase {
            reals: vec![("m[2]", 3.5)],
            integers: vec![],
            params,
            tau: [5.0, -3.0, 2.0],
            tau_ext: [0.5, 0.0, -0.25],
        }
    }

    /// The planar model (enumeration value 2) with 3 RK4 substeps and another gravity.
    pub fn planar() -> Self {
        let mut params = ArmParams {
            model: robotarm::plant::ArmModel::Planar,
            substeps: 3,
            ..ArmParams::default()
        };
        params.g = 9.81;
        PlantCase {
            reals: vec![("g", 9.81)],
            integers: vec![("model", 2), ("substeps", 3)],
            params,
            tau: [20.0, 10.0, 1.0],
            tau_ext: [0.0, -1.0, 0.0],
        }
    }

    /// The in-process states `[q, dq]` after each of `steps` steps of `h` from t = 0, with the
    /// communication points `t_k = k h` a master computes.
    pub fn reference(&self, steps: usize, h: f64) -> Vec<[f64; 6]> {
        let mut arm = Arm::new(self.params.clone()).expect("reference parameters are valid");
        let tau = Vector3::from(self.tau);
        let tau_ext = Vector3::from(self.tau_ext);
        (0..steps)
            .map(|k| {
                let t = k as f64 * h;
                let next = (k + 1) as f64 * h;
                arm.step(t, next - t, &tau, &tau_ext)
                    .expect("reference step succeeds");
                arm.state()
            })
            .collect()
    }
}

/// Asserts `|got - want| <= tol (1 + |want|)` for every component, naming the first mismatch.
pub fn assert_close(label: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{label}: lengths differ");
    for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{label}[{i}]: importer {g:e}, in-process {w:e}, difference {:e} > {tol:e}",
            (g - w).abs()
        );
    }
}

/// Names `base[1]`, `base[2]`, `base[3]`.
pub fn names3(base: &str) -> [String; 3] {
    [1, 2, 3].map(|i| format!("{base}[{i}]"))
}
