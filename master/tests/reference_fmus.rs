//! The master on a third-party unit that ends the simulation itself: the Modelica Reference
//! FMU `Stair` counts the seconds and asks to terminate when its counter reaches 10, at
//! t = 9 s. In co-simulation it discards the step to 9 s and answers fmi2Terminated; in Model
//! Exchange its event at 9 s sets terminateSimulation. Either way the run ends there, without
//! an error, and the recording says who ended it.

mod common;

use fmi_master::{Experiment, Fmu, System};
use std::path::PathBuf;

fn stair() -> Option<PathBuf> {
    let path = testkit::checkers_dir().join("reference-fmus/Stair.fmu");
    if path.is_file() {
        Some(path)
    } else {
        testkit::skip_tool("the Reference FMU Stair.fmu");
        None
    }
}

/// Runs Stair from 0 to `stop` s at 0.2 s steps, through Model Exchange if `me`.
fn run(path: &PathBuf, me: bool, stop: f64) -> fmi_master::Recording {
    let mut system = System::new("stair");
    system
        .add_instance("stair", Fmu::load(path).unwrap())
        .unwrap();
    if me {
        system.use_model_exchange("stair", 1).unwrap();
    }
    let experiment = Experiment {
        start_time: 0.0,
        stop_time: stop,
        step_size: 0.2,
        tolerance: None,
    };
    system.run(&experiment, &common::quiet()).unwrap()
}

#[test]
fn a_unit_that_ends_the_simulation_ends_the_run_without_an_error() {
    let Some(path) = stair() else {
        return;
    };
    for me in [false, true] {
        let what = if me {
            "Model Exchange"
        } else {
            "co-simulation"
        };
        // Before its end nothing changes: a run to 8 s goes to 8 s.
        let short = run(&path, me, 8.0);
        assert_eq!(short.ended_by, None, "{what}");
        assert_eq!(short.time.last(), Some(&8.0), "{what}");
        for stop in [10.0, 20.0] {
            let r = run(&path, me, stop);
            let end = r
                .ended_by
                .clone()
                .unwrap_or_else(|| panic!("{what}: no end"));
            assert_eq!(
                (end.unit.as_str(), end.instance.as_str()),
                ("Stair", "stair")
            );
            assert!(
                (end.time - 9.0).abs() < 1e-9,
                "{what}: ended at {}",
                end.time
            );
            assert!(!r.partial, "{what}");
            // The counter is floor(t) + 1 at every recorded point. Model Exchange completed the
            // step to 9 s and records its event's result; co-simulation discarded that step,
            // so its rows end at 8.8 s.
            let last = *r.time.last().unwrap();
            let expected_last = if me { 9.0 } else { 8.8 };
            assert!(
                (last - expected_last).abs() < 1e-9,
                "{what}: last row at {last}"
            );
            assert_eq!(end.step_completed, me, "{what}");
            // One row per communication point reached, none repeated: 0, 0.2, ... to the end.
            assert_eq!(r.len(), if me { 46 } else { 45 }, "{what}");
            assert!(
                r.time.windows(2).all(|w| w[1] > w[0]),
                "{what}: {:?}",
                r.time
            );
            for (t, c) in r.time.iter().zip(r.column("stair.counter").unwrap()) {
                assert_eq!(c, (t + 1e-9).floor() + 1.0, "{what}: counter at t = {t}");
            }
        }
    }
}
