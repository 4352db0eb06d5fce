//! `run --plant-interface me`: the plant through its Model Exchange interface, integrated by our
//! master's fixed-step RK4 with the co-simulation's stage formula (the run binds
//! `friction_events = false`), gives the co-simulation run's q and dq; a `--set` of
//! `RobotArm3.friction_events=true` takes the unit's friction by events instead.

use std::path::Path;
use std::process::Command;

use testkit::{Built, Table, max_difference};

/// The CSV of `fmu-build run ARGS` over 2 s with the large disturbance, the units of `built`.
fn run(built: &Built, dir: &Path, name: &str, args: &[&str]) -> Table {
    let csv = dir.join(format!("{name}.csv"));
    let out = Command::new(env!("CARGO_BIN_EXE_fmu-build"))
        .args(["run", "--disturbance", "large", "--duration=2", "--fmu-dir"])
        .arg(built.dir())
        .args(args)
        .arg("--out")
        .arg(&csv)
        .output()
        .expect("fmu-build runs");
    assert!(
        out.status.success(),
        "fmu-build run {args:?}:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Table::read(&csv)
}

#[test]
fn the_model_exchange_plant_interface_gives_the_co_simulation_states() {
    let Some(built) = testkit::built_fmus(&["RobotArm3", "RbfSmc"]) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cs = run(&built, dir.path(), "cs", &[]);
    let me = run(&built, dir.path(), "me", &["--plant-interface", "me"]);
    let d = max_difference(&me, &cs, &testkit::arm_states());
    println!("run --plant-interface me vs cs: {d}");
    assert!(d.value <= 1e-12, "ME and CS runs differ by {d}");
    // Friction by events through our fixed-step master: a different (event) model, so the run
    // differs, by about the co-simulation RK4's own friction error.
    let events = run(
        &built,
        dir.path(),
        "events",
        &[
            "--plant-interface",
            "me",
            "--set",
            "RobotArm3.friction_events=true",
        ],
    );
    let d = max_difference(&events, &cs, &testkit::arm_states());
    println!("run --plant-interface me, friction events, vs cs: {d}");
    // Measured: 6.0e-4 (dq[3] at t = 0.01 s).
    assert!(d.value > 1e-9 && d.value <= 2e-3, "{d}");
}
