//! The paper's closed loop through the built FMUs with the project's master equals the same loop
//! in-process (plant + controller from `robotarm`) to 1e-12, and the generated SSP file runs to
//! the same result as the explicit FMU list; the plant run through its Model Exchange interface
//! (integrated by the master) gives the co-simulation q, dq to 1e-12.
//!
//! Needs the built units (`testkit::built_units`): the README's test command builds them before
//! running the tests; without them a test skips (fails under the test command).

mod common;

use common::closed_loop;
use fmi_master::{Experiment, Recording, RunOptions, ssp};
use nalgebra::Vector3;
use robotarm::closed_loop::{LoopConfig, Trace, simulate};
use robotarm::control::{AnyController, CentreSet, FuzzyParams, FuzzySmc, RbfParams, RbfSmc};
use robotarm::plant::{Arm, ArmParams, DisturbancePreset};

const DURATION: f64 = 2.0;
const H: f64 = 1e-3;

fn quiet() -> RunOptions {
    let mut options = RunOptions::default();
    options.instance.echo_log = false;
    options
}

fn experiment() -> Experiment {
    Experiment {
        start_time: 0.0,
        stop_time: DURATION,
        step_size: H,
        tolerance: None,
    }
}

fn in_process(params: ArmParams, controller: AnyController) -> Trace {
    let mut arm = Arm::new(params).unwrap();
    let mut controller = controller;
    let cfg = LoopConfig {
        h: H,
        duration: DURATION,
        ..LoopConfig::default()
    };
    let mut trace = Trace::with_capacity(H, cfg.steps() + 1);
    let summary = simulate(&mut arm, &mut controller, &cfg, &mut trace).unwrap();
    assert!(
        summary.diverged.is_none(),
        "the in-process reference diverged: {summary:?}"
    );
    trace
}

fn column3(rec: &Recording, instance: &str, name: &str) -> Vec<Vector3<f64>> {
    let cols: Vec<Vec<f64>> = (1..=3)
        .map(|i| {
            rec.column(&format!("{instance}.{name}[{i}]"))
                .expect("recorded column")
        })
        .collect();
    (0..rec.len())
        .map(|k| Vector3::new(cols[0][k], cols[1][k], cols[2][k]))
        .collect()
}

/// The largest difference of q, dq and tau between the master's recording and the trace, over
/// the communication points both have.
fn max_difference(rec: &Recording, unit: &str, trace: &Trace) -> f64 {
    let (q, dq, tau) = (
        column3(rec, "RobotArm3", "q"),
        column3(rec, "RobotArm3", "dq"),
        column3(rec, unit, "tau"),
    );
    let n = trace.samples.len().min(rec.len());
    assert!(n as f64 >= DURATION / H, "too few points compared: {n}");
    (0..n)
        .map(|k| {
            let s = &trace.samples[k];
            assert!(
                (rec.time[k] - s.t).abs() < 1e-12,
                "time grids differ at row {k}"
            );
            [
                (q[k] - s.q).amax(),
                (dq[k] - s.dq).amax(),
                (tau[k] - s.tau).amax(),
            ]
            .into_iter()
            .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn improved_rbf_loop_through_fmus_equals_in_process_to_1e_12() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let rec = closed_loop(&built, "RbfSmc", &[])
        .run(&experiment(), &quiet())
        .unwrap();
    assert!(!rec.partial);
    let controller = AnyController::Rbf(RbfSmc::new(RbfParams::default()).unwrap());
    let d = max_difference(
        &rec,
        "RbfSmc",
        &in_process(ArmParams::default(), controller),
    );
    assert!(
        d <= 1e-12,
        "FMU and in-process closed loops differ by {d:e}"
    );
}

#[test]
fn plain_baseline_set_through_fmu_variables_equals_in_process_baseline() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let set = CentreSet::plain_baseline();
    let mut bindings = vec![
        ("RbfSmc.nodes".to_string(), set.nodes.to_string()),
        ("RbfSmc.Gamma".to_string(), "15".to_string()),
        ("RobotArm3.disturbance".to_string(), "large".to_string()),
    ];
    for j in 0..set.nodes {
        for d in 0..5 {
            bindings.push((
                format!("RbfSmc.c[{},{}]", d + 1, j + 1),
                set.centres[d][j].to_string(),
            ));
        }
        bindings.push((format!("RbfSmc.b[{}]", j + 1), set.widths[j].to_string()));
    }
    let rec = closed_loop(&built, "RbfSmc", &bindings)
        .run(&experiment(), &quiet())
        .unwrap();
    let controller = AnyController::Rbf(RbfSmc::new(RbfParams::plain_baseline()).unwrap());
    let params = ArmParams::default().with_disturbance(DisturbancePreset::Large);
    let d = max_difference(&rec, "RbfSmc", &in_process(params, controller));
    assert!(
        d <= 1e-12,
        "baseline through FMU variables differs by {d:e}"
    );
}

#[test]
fn fuzzy_loop_through_fmus_equals_in_process_to_1e_12() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let rec = closed_loop(&built, "FuzzySmc", &[])
        .run(&experiment(), &quiet())
        .unwrap();
    let controller = AnyController::Fuzzy(FuzzySmc::new(FuzzyParams::default()).unwrap());
    let d = max_difference(
        &rec,
        "FuzzySmc",
        &in_process(ArmParams::default(), controller),
    );
    assert!(d <= 1e-12, "FMU and in-process fuzzy loops differ by {d:e}");
}

#[test]
fn generated_ssp_runs_to_the_same_result_as_the_fmu_list() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let path = built.system("RobotArm3_RbfSmc.ssp");
    let from_ssp = ssp::read(&path).unwrap();
    let bindings = [("RobotArm3.disturbance".to_string(), "general".to_string())];
    let listed = closed_loop(&built, "RbfSmc", &bindings)
        .run(&experiment(), &quiet())
        .unwrap();
    let via_ssp = from_ssp.system.run(&experiment(), &quiet()).unwrap();
    assert_eq!(via_ssp.columns, listed.columns);
    assert_eq!(
        via_ssp.values, listed.values,
        "the SSP run differs from the FMU-list run"
    );
}

/// The largest difference of q and dq between two recordings of one grid.
fn max_state_difference(a: &Recording, b: &Recording) -> f64 {
    assert_eq!(a.time, b.time, "the time grids differ");
    ["q", "dq"]
        .iter()
        .flat_map(|name| {
            column3(a, "RobotArm3", name)
                .into_iter()
                .zip(column3(b, "RobotArm3", name))
                .map(|(x, y)| (x - y).amax())
        })
        .fold(0.0, f64::max)
}

/// The plant through its Model Exchange interface with `friction_events = false` (sgn(dq) at
/// every evaluation, no events), integrated by our master with the same fixed-step RK4 (inputs
/// held), gives the co-simulation loop's q and dq: the 20 s paper loop, and a 2 s loop with the
/// large disturbance and 4 substeps per step.
#[test]
fn plant_through_model_exchange_equals_the_co_simulation_loop_to_1e_12() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let cases: [(f64, &[(&str, &str)]); 2] = [
        (
            20.0,
            &[
                ("RobotArm3.disturbance", "general"),
                ("RobotArm3.friction_events", "false"),
            ],
        ),
        (
            DURATION,
            &[
                ("RobotArm3.disturbance", "large"),
                ("RobotArm3.substeps", "4"),
                ("RobotArm3.friction_events", "false"),
            ],
        ),
    ];
    for (duration, bindings) in cases {
        let bindings: Vec<(String, String)> = bindings
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let substeps = bindings
            .iter()
            .find(|(k, _)| k == "RobotArm3.substeps")
            .map_or(1, |(_, v)| v.parse().unwrap());
        let experiment = Experiment {
            stop_time: duration,
            ..experiment()
        };
        let cs = closed_loop(&built, "RbfSmc", &bindings)
            .run(&experiment, &quiet())
            .unwrap();
        let mut system = closed_loop(&built, "RbfSmc", &bindings);
        system.use_model_exchange("RobotArm3", substeps).unwrap();
        let me = system.run(&experiment, &quiet()).unwrap();
        assert!(!me.partial && me.len() == cs.len());
        let d = max_state_difference(&cs, &me);
        println!("{bindings:?}: ME vs CS q, dq {d:e}");
        assert!(
            d <= 1e-12,
            "{bindings:?}: ME and CS plants differ by {d:e} rad"
        );
    }
}

/// The default `friction_events = true` (friction sign held between events, stick-slip): our
/// master's fixed-step RK4 with the event iteration completes the 20 s paper loop and stays
/// near the co-simulation run (which takes sgn(dq) in every stage). Measured: 9.5e-5 rad in q,
/// 6.5e-4 rad/s in dq; the bounds are about 2x that.
#[test]
fn plant_through_model_exchange_with_friction_events_stays_near_the_co_simulation_loop() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let bindings = vec![("RobotArm3.disturbance".to_string(), "general".to_string())];
    let experiment = Experiment {
        stop_time: 20.0,
        ..experiment()
    };
    let cs = closed_loop(&built, "RbfSmc", &bindings)
        .run(&experiment, &quiet())
        .unwrap();
    let mut system = closed_loop(&built, "RbfSmc", &bindings);
    system.use_model_exchange("RobotArm3", 1).unwrap();
    let me = system.run(&experiment, &quiet()).unwrap();
    assert!(!me.partial && me.len() == cs.len());
    let dq = column_difference(&cs, &me, "q");
    let ddq = column_difference(&cs, &me, "dq");
    println!("friction events: ME vs CS q {dq:e} rad, dq {ddq:e} rad/s");
    assert!(
        dq > 0.0 && dq <= 2e-4,
        "ME (events) and CS differ by {dq:e} rad in q"
    );
    assert!(
        ddq <= 1.3e-3,
        "ME (events) and CS differ by {ddq:e} rad/s in dq"
    );
}

/// The largest difference of the plant's `name[1..3]` between two runs.
fn column_difference(a: &Recording, b: &Recording, name: &str) -> f64 {
    column3(a, "RobotArm3", name)
        .into_iter()
        .zip(column3(b, "RobotArm3", name))
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}
