//! Instances share nothing: eight threads, each running its own closed loop of the built units
//! with its own parameters, reproduce their single-threaded results exactly.

use fmi_master::{Experiment, Fmu, Recording, RunOptions, System};
use std::path::PathBuf;

fn load(id: &str) -> Fmu {
    let dir = std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu"));
    let path = dir.join(format!("{id}.fmu"));
    assert!(
        path.exists(),
        "{} is missing: build the units first",
        path.display()
    );
    Fmu::load(&path).unwrap()
}

/// Run `k`: RobotArm3 + RbfSmc or FuzzySmc (alternating), with gains and disturbance that differ
/// from one run to the next.
fn run(k: usize) -> Recording {
    let unit = if k.is_multiple_of(2) {
        "RbfSmc"
    } else {
        "FuzzySmc"
    };
    let mut system = System::new("thread");
    system.add_instance("RobotArm3", load("RobotArm3")).unwrap();
    system.add_instance(unit, load(unit)).unwrap();
    for i in 1..=3 {
        system
            .connect(&format!("RobotArm3.q[{i}]"), &format!("{unit}.q[{i}]"))
            .unwrap();
        system
            .connect(&format!("RobotArm3.dq[{i}]"), &format!("{unit}.dq[{i}]"))
            .unwrap();
        system
            .connect(&format!("{unit}.tau[{i}]"), &format!("RobotArm3.tau[{i}]"))
            .unwrap();
    }
    system
        .set_parameter(
            &format!("{unit}.Kv[1]"),
            &(30.0 + 5.0 * k as f64).to_string(),
        )
        .unwrap();
    system
        .set_parameter("RobotArm3.alpha[2]", &(1.0 + k as f64).to_string())
        .unwrap();
    system
        .set_parameter("RobotArm3.m[3]", &(3.5 + 0.1 * k as f64).to_string())
        .unwrap();
    let experiment = Experiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 1e-3,
        tolerance: None,
    };
    let mut options = RunOptions::default();
    options.instance.echo_log = false;
    system.run(&experiment, &options).unwrap()
}

#[test]
fn eight_threads_with_their_own_instances_reproduce_their_single_threaded_results() {
    let alone: Vec<Recording> = (0..8).map(run).collect();
    for (k, a) in alone.iter().enumerate().skip(1) {
        assert_ne!(
            a.values,
            alone[k - 1].values,
            "runs {k} and {} should differ",
            k - 1
        );
    }
    let together: Vec<Recording> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8).map(|k| s.spawn(move || run(k))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, (a, b)) in alone.iter().zip(&together).enumerate() {
        assert_eq!(a.columns, b.columns);
        assert_eq!(
            a.values, b.values,
            "run {k} differs when run beside seven others"
        );
    }
}
