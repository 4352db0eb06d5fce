//! Instances share nothing: eight threads, each running its own closed loop of the built units
//! with its own parameters, reproduce their single-threaded results exactly.

mod common;

use common::closed_loop;
use fmi_master::{Experiment, Recording, RunOptions};
use testkit::Built;

/// Run `k`: RobotArm3 + RbfSmc or FuzzySmc (alternating), with gains and disturbance that differ
/// from one run to the next.
fn run(built: &Built, k: usize) -> Recording {
    let unit = if k.is_multiple_of(2) {
        "RbfSmc"
    } else {
        "FuzzySmc"
    };
    let system = closed_loop(
        built,
        unit,
        &[
            (format!("{unit}.Kv[1]"), (30.0 + 5.0 * k as f64).to_string()),
            ("RobotArm3.alpha[2]".into(), (1.0 + k as f64).to_string()),
            ("RobotArm3.m[3]".into(), (3.5 + 0.1 * k as f64).to_string()),
        ],
    );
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
    let Some(built) = testkit::built_units() else {
        return;
    };
    let alone: Vec<Recording> = (0..8).map(|k| run(&built, k)).collect();
    for (k, a) in alone.iter().enumerate().skip(1) {
        assert_ne!(
            a.values,
            alone[k - 1].values,
            "runs {k} and {} should differ",
            k - 1
        );
    }
    let built = &built;
    let together: Vec<Recording> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8).map(|k| s.spawn(move || run(built, k))).collect();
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
