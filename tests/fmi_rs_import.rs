//! The built FMUs through `fmi-rs` (CATIA-Systems), the importer under the Modelica Association's
//! Rust fmusim: its model-description parser and validator, its loader (which requires every
//! fmi2 symbol), its CS instance API, and its fmusim-like `simulate`.
//!
//! Needs the built units (`testkit::built_units`): without them it skips, under the test command
//! it fails.

mod common;

use std::io::Cursor;
use std::sync::{Arc, Mutex};

use common::{H, PlantCase, STEPS, TOL, assert_close, names3};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::log::Logger;
use fmi_rs::fmi2::types::{fmi2Status, fmi2True};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::{Causality, ModelDescription};
use fmi_rs::sim::fmi2::cs::simulate;
use fmi_rs::sim::fmi2::csv::read_csv;
use fmi_rs::sim::fmi2::input::StaticInput;
use fmi_rs::sim::fmi2::recorder::Recorder;
use fmi_rs::sim::fmi2::{SimulationSettings, Trajectories};
use testkit::Built;

/// Keeps every message an FMU sends to the logger callback.
#[derive(Default)]
struct Collect(Mutex<Vec<(fmi2Status, String, String)>>);

impl Logger for Collect {
    fn log_call(&self, _status: fmi2Status, _message: &str) {}
    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        self.0
            .lock()
            .unwrap()
            .push((status, category.to_owned(), message.to_owned()));
    }
}

impl Collect {
    /// Messages at warning level or worse.
    fn problems(&self) -> Vec<String> {
        self.0
            .lock()
            .unwrap()
            .iter()
            .filter(|(s, _, _)| *s != fmi2Status::Ok)
            .map(|(s, c, m)| format!("{s:?} [{c}] {m}"))
            .collect()
    }
}

/// The built unit `model`, unpacked, with its parsed description.
fn load(built: &Built, model: &str) -> FMU2Builder {
    let path = built.fmu(model);
    FMU2Builder::new(&path).unwrap_or_else(|e| panic!("fmi-rs cannot load {}: {e}", path.display()))
}

/// A CS instance with debug logging on and every message collected.
fn instantiate(b: &FMU2Builder, name: &str) -> (Arc<FMU2<CS>>, Arc<Collect>) {
    let md = &b.model_description;
    let cs = md.coSimulation.as_ref().expect("a CoSimulation element");
    let log = Arc::new(Collect::default());
    let fmu = FMU2::<CS>::new(
        b.unzipdir.path(),
        &cs.modelIdentifier,
        name,
        &md.guid,
        false,
        true,
        false,
        log.clone(),
        !cs.canNotUseMemoryManagementFunctions,
    )
    .unwrap_or_else(|e| panic!("fmi-rs cannot instantiate {}: {e}", md.modelName));
    (fmu, log)
}

fn vr(md: &ModelDescription, name: &str) -> u32 {
    md.variable_by_name(name)
        .unwrap_or_else(|_| panic!("{} has no variable {name}", md.modelName))
        .valueReference
}

fn vr3(md: &ModelDescription, base: &str) -> [u32; 3] {
    names3(base).map(|n| vr(md, &n))
}

fn ok(status: fmi2Status, what: &str) {
    assert_eq!(status, fmi2Status::Ok, "{what}");
}

#[test]
fn model_descriptions_pass_fmi_rs_validation() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let md = load(&built, model).model_description;
        let problems: Vec<String> = md.validate().into_iter().map(|p| p.message).collect();
        assert!(problems.is_empty(), "{model}: {problems:#?}");
        assert_eq!(md.modelName, model);
        let cs = md.coSimulation.as_ref().expect("CoSimulation");
        assert_eq!(cs.modelIdentifier, model);
        // The arm and VanDerPol are Model Exchange FMUs too, from the same binary.
        let me = md.modelExchange.as_ref();
        assert_eq!(
            me.is_some(),
            matches!(model, "RobotArm3" | "VanDerPol"),
            "{model}: Model Exchange"
        );
        if let Some(me) = me {
            assert_eq!(me.modelIdentifier, model);
        }
        assert!(cs.canHandleVariableCommunicationStepSize && cs.canGetAndSetFMUstate);
        assert!(cs.canSerializeFMUstate && cs.providesDirectionalDerivative);
        assert!(cs.canNotUseMemoryManagementFunctions);
        assert!(!cs.canBeInstantiatedOnlyOncePerProcess);
    }
}

#[test]
fn every_unit_loads_every_symbol_and_steps_without_a_warning() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let b = load(&built, model);
        let (fmu, log) = instantiate(&b, model);
        assert_eq!(fmu.getVersion(), "2.0");
        assert_eq!(fmu.getTypesPlatform(), "default");
        ok(fmu.setupExperiment(None, 0.0, Some(1.0)), "setupExperiment");
        ok(fmu.enterInitializationMode(), "enterInitializationMode");
        ok(fmu.exitInitializationMode(), "exitInitializationMode");
        for k in 0..100 {
            let t = k as f64 * H;
            ok(fmu.doStep(t, (k + 1) as f64 * H - t, fmi2True), "doStep");
        }
        ok(fmu.terminate(), "terminate");
        assert!(log.problems().is_empty(), "{model}: {:#?}", log.problems());
    }
}

#[test]
fn an_illegal_call_is_refused_and_logged_as_an_error() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let b = load(&built, model);
        let (fmu, log) = instantiate(&b, model);
        ok(fmu.setupExperiment(None, 0.0, None), "setupExperiment");
        let status = fmu.exitInitializationMode();
        assert_eq!(
            status,
            fmi2Status::Error,
            "{model}: exitInitializationMode too early"
        );
        let problems = log.problems();
        assert!(
            problems
                .iter()
                .any(|m| m.contains("Error") && m.contains("illegal call sequence")),
            "{model}: {problems:#?}"
        );
    }
}

/// Runs `case` through fmi-rs's instance API; returns `[q, dq]` after each step.
fn plant_through_fmi_rs(built: &Built, case: &PlantCase) -> Vec<[f64; 6]> {
    let b = load(built, "RobotArm3");
    let md = &b.model_description;
    let (fmu, log) = instantiate(&b, "arm");
    for &(name, value) in &case.reals {
        ok(fmu.setReal(&[vr(md, name)], &[value]), name);
    }
    for &(name, value) in &case.integers {
        ok(fmu.setInteger(&[vr(md, name)], &[value]), name);
    }
    ok(fmu.setupExperiment(None, 0.0, Some(1.0)), "setupExperiment");
    ok(fmu.enterInitializationMode(), "enterInitializationMode");
    ok(fmu.setReal(&vr3(md, "tau"), &case.tau), "set tau");
    ok(
        fmu.setReal(&vr3(md, "tau_ext"), &case.tau_ext),
        "set tau_ext",
    );
    ok(fmu.exitInitializationMode(), "exitInitializationMode");
    let outs: Vec<u32> = vr3(md, "q").into_iter().chain(vr3(md, "dq")).collect();
    let mut x = [0.0; 6];
    ok(fmu.getReal(&outs, &mut x), "getReal");
    assert_eq!(x, [0.0; 6], "the arm starts at rest at q0 = dq0 = 0");
    let mut states = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        ok(fmu.doStep(t, (k + 1) as f64 * H - t, fmi2True), "doStep");
        ok(fmu.getReal(&outs, &mut x), "getReal");
        states.push(x);
    }
    ok(fmu.terminate(), "terminate");
    assert!(log.problems().is_empty(), "{:#?}", log.problems());
    states
}

#[test]
fn plant_matches_the_in_process_arm_to_1e_12() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for case in [PlantCase::paper(), PlantCase::planar()] {
        let got = plant_through_fmi_rs(&built, &case);
        let want = case.reference(STEPS, H);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_close(
                &format!("{:?} step {k} [q, dq]", case.params.model),
                g,
                w,
                TOL,
            );
        }
        // Not a trivial agreement: the arm really moved.
        assert!(
            want[STEPS - 1][..3].iter().any(|q| q.abs() > 1e-3),
            "{want:?}"
        );
    }
}

#[test]
fn rbf_smc_check_value_through_fmi_rs() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let b = load(&built, "RbfSmc");
    let md = &b.model_description;
    let (fmu, log) = instantiate(&b, "rbf");
    ok(fmu.setupExperiment(None, 0.0, None), "setupExperiment");
    ok(fmu.enterInitializationMode(), "enterInitializationMode");
    ok(fmu.setReal(&vr3(md, "q"), &[0.0; 3]), "set q");
    ok(fmu.setReal(&vr3(md, "dq"), &[0.0; 3]), "set dq");
    ok(fmu.exitInitializationMode(), "exitInitializationMode");
    let mut tau = [0.0; 3];
    ok(fmu.getReal(&vr3(md, "tau"), &mut tau), "get tau");
    assert_close("RbfSmc tau at t = 0", &tau, &[10.4; 3], TOL);
    ok(fmu.doStep(0.0, H, fmi2True), "doStep");
    ok(fmu.getReal(&vr3(md, "tau"), &mut tau), "get tau");
    assert!(tau.iter().all(|v| v.is_finite()), "{tau:?}");
    assert!(log.problems().is_empty(), "{:#?}", log.problems());
}

/// fmi-rs's fmusim-like `simulate` with a CSV input; returns the recorded trajectories.
// `simulate` takes its (single-threaded, RefCell-based) recorder as an Arc.
#[allow(clippy::arc_with_non_send_sync)]
fn fmusim(
    built: &Built,
    model: &str,
    input_csv: &str,
    start: &[(&str, &str)],
    stop: f64,
) -> Trajectories {
    let b = load(built, model);
    let md = Arc::new(b.model_description);
    let settings = SimulationSettings {
        unzipdir: b.unzipdir.path().to_path_buf(),
        model_description: md.clone(),
        start_time: 0.0,
        stop_time: stop,
        logging_on: false,
        set_stop_time: true,
        output_interval: H,
        log_time_scale: false,
        tolerance: 1e-9,
        set_tolerance: false,
        start_values: start
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
        log_fmi_calls: false,
        input_file: None,
        early_return_allowed: false,
        event_mode_used: false,
        log_file: None,
        initial_fmu_state_file: None,
        final_fmu_state_file: None,
    };
    let input = read_csv(Cursor::new(input_csv.as_bytes()), md.clone())
        .unwrap_or_else(|e| panic!("fmi-rs cannot read the input for {model}: {e}"));
    let outputs = md
        .modelVariables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i)
        .collect();
    let recorder = Arc::new(Recorder::new(Trajectories::new(md.clone(), outputs)));
    simulate(
        &settings,
        Some(Arc::new(StaticInput::new(input, 1e-9))),
        recorder.clone(),
    )
    .unwrap_or_else(|e| panic!("fmi-rs simulate {model}: {e}"));
    let traj = Arc::try_unwrap(recorder)
        .unwrap_or_else(|_| panic!("recorder still shared"))
        .into_trajectories();
    traj.validate().expect("consistent trajectories");
    traj
}

fn column(traj: &Trajectories, name: &str) -> Vec<f64> {
    let j = traj
        .variables()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name} not recorded"));
    traj.rows
        .iter()
        .map(|row| row[j].to_f64().expect("a number"))
        .collect()
}

#[test]
fn fmi_rs_simulate_reproduces_the_in_process_plant() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let case = PlantCase::paper();
    let [a, b, c] = case.tau;
    let [d, e, f] = case.tau_ext;
    let csv = format!(
        "time,tau[1],tau[2],tau[3],tau_ext[1],tau_ext[2],tau_ext[3]\n\
         0,{a},{b},{c},{d},{e},{f}\n1,{a},{b},{c},{d},{e},{f}\n"
    );
    let traj = fmusim(&built, "RobotArm3", &csv, &[("m[2]", "3.5")], 1.0);
    assert_eq!(traj.time.len(), STEPS + 1);
    let want = case.reference(STEPS, H);
    for (i, name) in names3("q").iter().chain(&names3("dq")).enumerate() {
        let got = column(&traj, name);
        assert_eq!(got[0], 0.0);
        let w: Vec<f64> = want.iter().map(|x| x[i]).collect();
        assert_close(name, &got[1..], &w, TOL);
    }
}

#[test]
fn fmi_rs_simulate_runs_each_controller_alone() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let csv = "time,q[1],q[2],q[3],dq[1],dq[2],dq[3]\n0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n";
    for model in ["RbfSmc", "FuzzySmc"] {
        let traj = fmusim(&built, model, csv, &[], 0.5);
        assert_eq!(traj.time.len(), 501, "{model}");
        for name in names3("tau").iter().chain(&names3("e")).chain(&names3("r")) {
            let y = column(&traj, name);
            assert!(y.iter().all(|v| v.is_finite()), "{model} {name}");
        }
        if model == "RbfSmc" {
            let tau0: Vec<f64> = names3("tau").iter().map(|n| column(&traj, n)[0]).collect();
            assert_close("RbfSmc tau at t = 0", &tau0, &[10.4; 3], TOL);
        }
    }
}
