//! The built units and SSPs under third-party FMI tools no one here wrote: fmusim (validate,
//! and the cross-check input against `<Id>_ref.csv`), the FMI Compliance Checker (`-k cs`: 0
//! errors, 0 warnings, read from its log, since its exit code hides them) and OMSimulator (each
//! unit alone and each SSP: nothing logged, no algebraic loop, the SSPs' trajectories equal to
//! our master's run of the same file). The units with Model Exchange also run that way:
//! `fmuCheck -k me` (0 errors, 0 warnings), `fmusim --interface-type me` and
//! `OMSimulator --mode=me` (nothing logged).
//!
//! The tools come from `../shared/tools/fmi-checkers` or the paths in `FMUSIM`, `FMU_CHECK`,
//! `OMSIMULATOR`; a machine without them skips these tests and says so.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use fmi_master::ssp;
use fmi_master::{Experiment, RunOptions};
use testkit::{Built, Table, max_difference};

/// A file the build writes beside the units (the cross-check files).
fn beside(built: &Built, name: &str) -> PathBuf {
    built.dir().join(name)
}

/// The cross-check run's stop time and step, from `<Id>_ref.opt`.
fn options(built: &Built, model: &str) -> (f64, f64) {
    let text = std::fs::read_to_string(beside(built, &format!("{model}_ref.opt"))).unwrap();
    let value = |key: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|rest| rest.trim_start_matches(',').trim().parse().ok())
            .unwrap_or_else(|| panic!("{model}_ref.opt has no {key}"))
    };
    (value("StopTime"), value("StepSize"))
}

/// `<Id>_in.csv`, written for every unit with inputs.
fn input_file(built: &Built, model: &str) -> Option<String> {
    let path = beside(built, &format!("{model}_in.csv"));
    path.is_file().then(|| path.to_str().unwrap().to_owned())
}

/// The output columns of `<Id>_ref.csv`.
fn reference(built: &Built, model: &str) -> Table {
    Table::read(&beside(built, &format!("{model}_ref.csv")))
}

fn run(tool: &Path, args: &[&str]) -> String {
    testkit::run(Command::new(tool).args(args))
}

/// Our master's run of `system` from 0 to `stop` by `step`, as a table (via its CSV in `dir`).
fn ours(system: &fmi_master::System, stop: f64, step: f64, dir: &Path, name: &str) -> Table {
    let csv = dir.join(format!("{name}.ours.csv"));
    let experiment = Experiment {
        start_time: 0.0,
        stop_time: stop,
        step_size: step,
        tolerance: None,
    };
    let options = RunOptions {
        csv: Some(csv.clone()),
        ..RunOptions::default()
    };
    system.run(&experiment, &options).unwrap();
    Table::read(&csv)
}

/// fmusim's `simulate` of `model` through `interface` (`cs`, `me`) from 0 to `stop`, output
/// every `step`, with the cross-check input where the unit has inputs: its output, and what it
/// printed and logged (the log file holds the unit's messages: no call log is asked for).
fn fmusim_simulate(
    built: &Built,
    fmusim: &Path,
    model: &str,
    interface: &str,
    stop: f64,
    step: f64,
) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let fmu = built.fmu(model);
    let out = dir.path().join(format!("{model}.csv"));
    let log = dir.path().join(format!("{model}.log"));
    let (stop, step) = (stop.to_string(), step.to_string());
    let mut args = vec![
        "simulate",
        "--interface-type",
        interface,
        "--stop-time",
        &stop,
        "--output-interval",
        &step,
    ];
    // A unit with no inputs has no input file.
    let input = input_file(built, model);
    if let Some(input) = &input {
        args.extend(["--input-file", input.as_str()]);
    }
    args.extend([
        "--output-file",
        out.to_str().unwrap(),
        "--log-file",
        log.to_str().unwrap(),
        fmu.to_str().unwrap(),
    ]);
    let printed = run(fmusim, &args);
    Run {
        table: Table::read(&out),
        printed,
        logged: std::fs::read_to_string(&log).unwrap_or_default(),
    }
}

/// What a tool's run gave.
struct Run {
    table: Table,
    printed: String,
    logged: String,
}

#[test]
fn fmusim_validates_each_unit_and_reproduces_the_cross_check_reference() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(fmusim) = testkit::fmusim() else {
        testkit::skip_tool("fmusim");
        return;
    };
    for &model in built.units() {
        let fmu = built.fmu(model);
        run(&fmusim, &["validate", fmu.to_str().unwrap()]);
        let (stop, step) = options(&built, model);
        let out = fmusim_simulate(&built, &fmusim, model, "cs", stop, step).table;
        let reference = reference(&built, model);
        let outputs = reference.names[1..].to_vec();
        let d = max_difference(&out, &reference, &outputs);
        assert!(d.value <= 1e-12, "{model} under fmusim differs by {d}");
    }
}

/// The FMI Compliance Checker on `model` with `-k kind` from 0 to `stop` by `step` (every step
/// in the output, the cross-check input where the unit has inputs): its log must count 0
/// errors and 0 warnings and hold no fatal error. Returns its output.
fn compliance_check(
    built: &Built,
    checker: &Path,
    model: &str,
    kind: &str,
    stop: f64,
    step: f64,
) -> Table {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join(format!("{model}.log"));
    let out = dir.path().join(format!("{model}.csv"));
    let fmu = built.fmu(model);
    let (stop, step) = (stop.to_string(), step.to_string());
    // Every step in the output (its default keeps 500 points), unpacked in our temporary
    // folder.
    let mut args = vec![
        "-k",
        kind,
        "-l",
        "3",
        "-n",
        "0",
        "-t",
        dir.path().to_str().unwrap(),
        "-s",
        &stop,
        "-h",
        &step,
    ];
    let input = input_file(built, model);
    if let Some(input) = &input {
        args.extend(["-i", input.as_str()]);
    }
    args.extend([
        "-o",
        out.to_str().unwrap(),
        "-e",
        log.to_str().unwrap(),
        fmu.to_str().unwrap(),
    ]);
    let printed = run(checker, &args);
    let log = std::fs::read_to_string(&log).unwrap();
    for counted in ["0 Warning(s)", "0 Error(s)"] {
        assert!(
            log.lines().any(|l| l.trim() == counted),
            "{model} -k {kind}: no `{counted}` in the checker's log:\n{log}\n{printed}"
        );
    }
    assert!(!log.contains("Fatal"), "{model} -k {kind}:\n{log}");
    Table::read(&out)
}

#[test]
fn the_compliance_checker_reports_no_error_and_no_warning_for_each_unit() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(checker) = testkit::fmu_check() else {
        testkit::skip_tool("the FMI Compliance Checker");
        return;
    };
    for &model in built.units() {
        let (stop, step) = options(&built, model);
        let out = compliance_check(&built, &checker, model, "cs", stop, step);
        // Its own simulation with the cross-check input follows our reference.
        let reference = reference(&built, model);
        let d = max_difference(&out, &reference, &reference.names[1..]);
        assert!(d.value <= 1e-9, "{model} under the checker differs by {d}");
    }
}

/// The units whose description has `<ModelExchange>` (RobotArm3, VanDerPol).
fn model_exchange_units(built: &Built) -> Vec<&'static str> {
    let units: Vec<&'static str> = built
        .units()
        .iter()
        .copied()
        .filter(|m| {
            common::load(built, m)
                .model_description()
                .model_exchange
                .is_some()
        })
        .collect();
    assert_eq!(units, ["RobotArm3", "VanDerPol"], "the units with ME");
    units
}

#[test]
fn the_compliance_checker_reports_no_error_and_no_warning_for_model_exchange() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(checker) = testkit::fmu_check() else {
        testkit::skip_tool("the FMI Compliance Checker");
        return;
    };
    for model in model_exchange_units(&built) {
        // Its own forward Euler at 1 ms, 2 s (with the cross-check input for the arm).
        let out = compliance_check(&built, &checker, model, "me", 2.0, 1e-3);
        // Every step (it may write the last point twice), all finite.
        assert!(out.rows.len() >= 2001, "{model}: {} rows", out.rows.len());
        assert!(out.rows.iter().flatten().all(|v| v.is_finite()), "{model}");
    }
}

#[test]
fn fmusim_runs_each_model_exchange_unit_with_nothing_logged() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(fmusim) = testkit::fmusim() else {
        testkit::skip_tool("fmusim");
        return;
    };
    for model in model_exchange_units(&built) {
        let run = fmusim_simulate(&built, &fmusim, model, "me", 2.0, 1e-3);
        let noisy = |l: &str| {
            let l = l.to_ascii_lowercase();
            l.contains("error") || l.contains("warning") || l.contains("discard")
        };
        assert!(!run.printed.lines().any(noisy), "{model}:\n{}", run.printed);
        assert!(
            run.logged.trim().is_empty(),
            "{model} logged:\n{}",
            run.logged
        );
        // Every output point; a unit with event indicators (the arm's friction switch) also
        // has a row on each side of each event fmusim's CVODE locates.
        let on_grid = |t: f64| ((t * 1e3).round() - t * 1e3).abs() < 1e-6;
        let grid = run.table.rows.iter().filter(|r| on_grid(r[0])).count();
        assert!(
            grid >= 2001,
            "{model}: its ME run to 2 s ({grid} output points)"
        );
        assert!(
            run.table.rows.iter().flatten().all(|v| v.is_finite()),
            "{model}"
        );
    }
}

#[test]
fn omsimulator_runs_each_unit_alone_with_nothing_logged_like_our_master() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(oms) = testkit::omsimulator() else {
        testkit::skip_tool("OMSimulator");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for &model in built.units() {
        let fmu = built.fmu(model);
        let result = format!("--resultFile={model}.csv");
        // 2 s at the unit's own step (OMSimulator writes its results at it).
        let step = common::load(&built, model)
            .info()
            .default_experiment
            .step_size
            .unwrap();
        testkit::omsimulator_clean(
            &oms,
            &[
                "--mode=cs",
                "--stopTime=2",
                &format!("--stepSize={step}"),
                &result,
                fmu.to_str().unwrap(),
            ],
            dir.path(),
        );
        let theirs = Table::read(&dir.path().join(format!("{model}.csv"))).first_per_time();
        assert_eq!(
            theirs.rows.len(),
            (2.0 / step).round() as usize + 1,
            "{model}"
        );
        // Our master runs the unit alone the same way (inputs at their start values).
        let mut system = fmi_master::System::new(model);
        system
            .add_instance(model, common::load(&built, model))
            .unwrap();
        let ours = ours(&system, 2.0, step, dir.path(), model).strip_prefix(&format!("{model}."));
        let outputs = ours.names[1..].to_vec();
        let d = max_difference(&ours, &theirs, &outputs);
        assert!(
            d.value <= 1e-9,
            "{model} alone: OMSimulator and our master differ by {d}"
        );
    }
}

#[test]
fn omsimulator_runs_each_model_exchange_unit_cleanly_close_to_our_co_simulation() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(oms) = testkit::omsimulator() else {
        testkit::skip_tool("OMSimulator");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for model in model_exchange_units(&built) {
        let fmu = built.fmu(model);
        let step = common::load(&built, model)
            .info()
            .default_experiment
            .step_size
            .unwrap();
        let result = format!("--resultFile={model}.me.csv");
        testkit::omsimulator_clean(
            &oms,
            &[
                "--mode=me",
                "--stopTime=2",
                &format!("--stepSize={step}"),
                &result,
                fmu.to_str().unwrap(),
            ],
            dir.path(),
        );
        let theirs = Table::read(&dir.path().join(format!("{model}.me.csv"))).first_per_time();
        // Our master's co-simulation of the unit alone (inputs at their start values).
        let mut system = fmi_master::System::new(model);
        system
            .add_instance(model, common::load(&built, model))
            .unwrap();
        let ours = ours(&system, 2.0, step, dir.path(), model).strip_prefix(&format!("{model}."));
        let d = max_difference(&ours, &theirs, &ours.names[1..]);
        // OMSimulator's CVODE at its default tolerance against the unit's own solver: RK4 at
        // 1 ms for the arm (it falls from rest; each dq crossing 0 switches the Coulomb term,
        // which neither solver locates; measured 9.4e-4), forward Euler at 10 ms for VanDerPol
        // (the Reference FMU's method, first order; measured 1.1e-2).
        let bound = if model == "VanDerPol" { 5e-2 } else { 2e-3 };
        assert!(
            d.value <= bound,
            "{model}: OMSimulator ME and our CS differ by {d}"
        );
    }
}

#[test]
fn omsimulator_runs_each_ssp_cleanly_and_equals_our_master() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(oms) = testkit::omsimulator() else {
        testkit::skip_tool("OMSimulator");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for &name in built.systems() {
        let path = built.system(name);
        let read = ssp::read(&path).unwrap();
        let (stop, step) = (
            read.experiment.stop_time.unwrap(),
            read.experiment.step_size.unwrap(),
        );
        // OMSimulator's command line stops at its own --stopTime (1 s unless given), whatever
        // the SSP's default experiment says; the step it takes from the file's annotation.
        let result = format!("--resultFile={name}.csv");
        testkit::omsimulator_clean(
            &oms,
            &[
                &format!("--stopTime={stop}"),
                &result,
                path.to_str().unwrap(),
            ],
            dir.path(),
        );
        let system = &read.system.name;
        let theirs = Table::read(&dir.path().join(format!("{name}.csv")))
            .last_per_time()
            .strip_prefix(&format!("{system}.{system}."));
        let ours = ours(&read.system, stop, step, dir.path(), name);
        let d = max_difference(&ours, &theirs, &testkit::arm_states());
        // OMSimulator prints 12 significant digits.
        assert!(
            d.value <= 1e-9,
            "{name}: OMSimulator and our master differ by {d}"
        );
    }
}

#[test]
fn the_omsimulator_lua_example_wires_the_paper_loop_like_our_master() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let Some(oms) = testkit::omsimulator() else {
        testkit::skip_tool("OMSimulator");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let script = testkit::workspace().join("examples/omsimulator/closed_loop.lua");
    testkit::omsimulator_clean_run(
        Command::new(&oms)
            .arg(&script)
            .env("FMU_DIR", built.dir())
            .env("RESULT_FILE", "lua.csv")
            .env("OMS_TEMP", "oms-temp")
            .current_dir(dir.path()),
    );
    let theirs = Table::read(&dir.path().join("lua.csv"))
        .last_per_time()
        .strip_prefix("paper.loop.");
    let system = common::closed_loop(
        &built,
        "RbfSmc",
        &[("RobotArm3.disturbance".into(), "general".into())],
    );
    let ours = ours(&system, 20.0, 1e-3, dir.path(), "lua");
    let d = max_difference(&ours, &theirs, &testkit::arm_states());
    assert!(
        d.value <= 1e-9,
        "the Lua example and our master differ by {d}"
    );
}
