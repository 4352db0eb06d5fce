//! The built FMUs through the `fmi` crate (jondo2010/rust-fmi): its strict model-description
//! schema (hard-xml, unknown attributes and elements refused), its bindgen loader and its typed
//! CS instance, with the FMU's log messages captured through the `log` crate it forwards them to.
//!
//! Needs the built units (`testkit::built_units`): without them it skips, under the test
//! command it fails.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::sync::{Mutex, OnceLock};

use common::{H, PlantCase, STEPS, TOL, assert_close, names3};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiStatus};
use testkit::Built;

/// Every record the FMUs log, as (level, instance name, message). fmi-sys forwards the FMU's
/// logger callback to `log` with the instance name as the target.
struct Capture;

static RECORDS: Mutex<Vec<(log::Level, String, String)>> = Mutex::new(Vec::new());

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if record.module_path() == Some("logger") {
            RECORDS.lock().unwrap().push((
                record.level(),
                record.target().to_owned(),
                record.args().to_string(),
            ));
        }
    }
    fn flush(&self) {}
}

fn capture_logs() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        log::set_logger(&Capture).expect("no other logger in this test binary");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Everything logged by the instance `name`.
fn records_of(name: &str) -> Vec<(log::Level, String)> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(_, target, _)| target == name)
        .map(|(l, _, m)| (*l, m.clone()))
        .collect()
}

/// Warnings and errors logged by the instance `name`.
fn problems_of(name: &str) -> Vec<String> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(l, target, _)| target == name && *l <= log::Level::Warn)
        .map(|(l, _, m)| format!("{l} {m}"))
        .collect()
}

/// The built unit `model`, imported by the `fmi` crate.
fn import(built: &Built, model: &str) -> Fmi2Import {
    capture_logs();
    let path = built.fmu(model);
    fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("the fmi crate cannot import {}: {e}", path.display()))
}

fn instantiate(imp: &Fmi2Import, name: &str) -> InstanceCS {
    imp.instantiate_cs(name, false, true)
        .unwrap_or_else(|e| panic!("the fmi crate cannot instantiate {name}: {e}"))
}

fn vr(imp: &Fmi2Import, name: &str) -> u32 {
    let md = imp.model_description();
    md.model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("{}: {e}", md.model_name))
        .value_reference
}

fn vr3(imp: &Fmi2Import, base: &str) -> [u32; 3] {
    names3(base).map(|n| vr(imp, &n))
}

fn init(inst: &mut InstanceCS, set: impl FnOnce(&mut InstanceCS)) {
    inst.setup_experiment(None, 0.0, Some(1.0))
        .expect("setupExperiment");
    inst.enter_initialization_mode()
        .expect("enterInitializationMode");
    set(inst);
    inst.exit_initialization_mode()
        .expect("exitInitializationMode");
}

#[test]
fn strict_schema_reads_every_model_description() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let imp = import(&built, model);
        let md = imp.model_description();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(md.model_name, model);
        assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
        let cs = md.co_simulation.as_ref().expect("CoSimulation");
        assert_eq!(cs.model_identifier, model);
        // The arm and VanDerPol are Model Exchange FMUs too, from the same binary.
        let me = md.model_exchange.as_ref();
        assert_eq!(
            me.is_some(),
            matches!(model, "RobotArm3" | "VanDerPol"),
            "{model}: Model Exchange"
        );
        if let Some(me) = me {
            assert_eq!(me.model_identifier, model);
        }
        assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
        assert_eq!(cs.can_serialize_fmu_state, Some(true));
        assert_eq!(cs.provides_directional_derivative, Some(true));
        assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
        assert_ne!(cs.can_be_instantiated_only_once_per_process, Some(true));
        let de = md.default_experiment.as_ref().expect("DefaultExperiment");
        assert_eq!((de.start_time, de.stop_time), (Some(0.0), Some(20.0)));
        assert!(
            de.step_size.is_some_and(|h| h > 0.0),
            "{model}: no step size"
        );
        assert!(md.log_categories.is_some(), "{model}: no LogCategories");
    }
}

#[test]
fn every_unit_instantiates_steps_and_logs_no_warning() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let imp = import(&built, model);
        let name = format!("{model}-steps");
        let mut inst = instantiate(&imp, &name);
        assert_eq!(Common::get_version(&inst), "2.0");
        assert_eq!(Common::get_types_platform(&inst), "default");
        let categories: Vec<String> = imp
            .model_description()
            .log_categories
            .iter()
            .flat_map(|c| c.categories.iter().map(|c| c.name.clone()))
            .collect();
        let categories: Vec<&str> = categories.iter().map(String::as_str).collect();
        Common::set_debug_logging(&mut inst, true, &categories).expect("setDebugLogging");
        init(&mut inst, |_| {});
        for k in 0..100 {
            let t = k as f64 * H;
            inst.do_step(t, (k + 1) as f64 * H - t, true)
                .unwrap_or_else(|e| panic!("{model} doStep at t = {t}: {e}"));
        }
        Common::terminate(&mut inst).expect("terminate");
        assert!(problems_of(&name).is_empty(), "{:#?}", problems_of(&name));
        // With every category on, the calls are logged: the capture really sees the FMU.
        assert!(!records_of(&name).is_empty(), "{model} logged nothing");
    }
}

#[test]
fn an_illegal_call_is_refused_and_logged_as_an_error() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for &model in built.units() {
        let imp = import(&built, model);
        let name = format!("{model}-illegal");
        // Logging off: errors must be logged all the same.
        let inst = imp
            .instantiate_cs(&name, false, false)
            .unwrap_or_else(|e| panic!("instantiate {model}: {e}"));
        let r = inst.do_step(0.0, H, true);
        assert!(
            r.is_err(),
            "{model}: doStep before initialisation answered {r:?}"
        );
        let errors: Vec<String> = records_of(&name)
            .into_iter()
            .filter(|(l, _)| *l == log::Level::Error)
            .map(|(_, m)| m)
            .collect();
        assert!(
            errors.iter().any(|m| m.contains("illegal call sequence")),
            "{model}: logged errors {errors:?}"
        );
    }
}

fn plant_through_fmi_crate(built: &Built, case: &PlantCase, name: &str) -> Vec<[f64; 6]> {
    let imp = import(built, "RobotArm3");
    let mut inst = instantiate(&imp, name);
    for &(n, v) in &case.reals {
        inst.set_real(&[vr(&imp, n)], &[v])
            .unwrap_or_else(|e| panic!("set {n}: {e}"));
    }
    for &(n, v) in &case.integers {
        inst.set_integer(&[vr(&imp, n)], &[v])
            .unwrap_or_else(|e| panic!("set {n}: {e}"));
    }
    let (tau, tau_ext) = (vr3(&imp, "tau"), vr3(&imp, "tau_ext"));
    init(&mut inst, |inst| {
        inst.set_real(&tau, &case.tau).expect("set tau");
        inst.set_real(&tau_ext, &case.tau_ext).expect("set tau_ext");
    });
    let outs: Vec<u32> = vr3(&imp, "q").into_iter().chain(vr3(&imp, "dq")).collect();
    let mut states = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        let t = k as f64 * H;
        inst.do_step(t, (k + 1) as f64 * H - t, true)
            .unwrap_or_else(|e| panic!("doStep at t = {t}: {e}"));
        let mut x = [0.0; 6];
        inst.get_real(&outs, &mut x).expect("getReal");
        states.push(x);
    }
    Common::terminate(&mut inst).expect("terminate");
    assert!(problems_of(name).is_empty(), "{:#?}", problems_of(name));
    states
}

#[test]
fn plant_matches_the_in_process_arm_to_1e_12() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    for (case, name) in [
        (PlantCase::paper(), "arm-paper"),
        (PlantCase::planar(), "arm-planar"),
    ] {
        let got = plant_through_fmi_crate(&built, &case, name);
        let want = case.reference(STEPS, H);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_close(&format!("{name} step {k} [q, dq]"), g, w, TOL);
        }
        assert!(want[STEPS - 1][..3].iter().any(|q| q.abs() > 1e-3));
    }
}

#[test]
fn rbf_smc_check_value_and_fmu_state_round_trip() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let imp = import(&built, "RbfSmc");
    let mut inst = instantiate(&imp, "rbf-state");
    let (q, dq, tau) = (vr3(&imp, "q"), vr3(&imp, "dq"), vr3(&imp, "tau"));
    init(&mut inst, |inst| {
        inst.set_real(&q, &[0.0; 3]).expect("set q");
        inst.set_real(&dq, &[0.0; 3]).expect("set dq");
    });
    let mut y = [0.0; 3];
    inst.get_real(&tau, &mut y).expect("get tau");
    assert_close("RbfSmc tau at t = 0", &y, &[10.4; 3], TOL);

    // Drive it a little, save, go on, restore and repeat: the same torques, bit for bit.
    let drive = |inst: &mut InstanceCS, k0: usize, n: usize| -> Vec<[f64; 3]> {
        (k0..k0 + n)
            .map(|k| {
                let t = k as f64 * H;
                let x = [0.01 * t.sin(), -0.02 * t, 0.005];
                inst.set_real(&q, &x).expect("set q");
                let mut y = [0.0; 3];
                inst.get_real(&tau, &mut y).expect("get tau");
                inst.do_step(t, (k + 1) as f64 * H - t, true)
                    .expect("doStep");
                y
            })
            .collect()
    };
    drive(&mut inst, 0, 20);
    let saved = inst.get_fmu_state().expect("getFMUstate");
    let first = drive(&mut inst, 20, 30);
    inst.set_fmu_state(&saved).ok().expect("setFMUstate");
    assert_eq!(drive(&mut inst, 20, 30), first);
    let bytes = inst.serialize_fmu_state(&saved).expect("serializeFMUstate");
    let back = inst
        .deserialize_fmu_state(&bytes)
        .expect("deSerializeFMUstate");
    inst.set_fmu_state(&back).ok().expect("setFMUstate");
    assert_eq!(drive(&mut inst, 20, 30), first);
    Common::terminate(&mut inst).expect("terminate");
    assert!(
        problems_of("rbf-state").is_empty(),
        "{:#?}",
        problems_of("rbf-state")
    );
}
