//! The built FMI 3.0 units through the `fmi` crate's FMI 3.0 importer (its strict schema, its
//! bindgen loader, its typed CS and ME instances): arrays by whole variable, the same values
//! as the FMI 2.0 units give through the crate's FMI 2.0 importer.
//!
//! Needs the built units (`testkit::built_units3`, `testkit::built_units`): without them it
//! skips, under the test command it fails.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet, ModelExchange};
use fmi::traits::FmiImport;

fn import3(path: &std::path::Path) -> Result<Fmi3Import, String> {
    fmi::import::from_path(path).map_err(|e| e.to_string())
}

fn vr3(imp: &Fmi3Import, name: &str) -> u32 {
    imp.model_description()
        .model_variables
        .find_by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference()
}

#[test]
fn the_strict_schema_reads_every_fmi3_description() {
    let Some(built) = testkit::built_units3() else {
        return;
    };
    for &model in built.units() {
        if let Err(e) = import3(&built.fmu(model)) {
            panic!("the fmi crate cannot import {model} (FMI 3.0): {e}");
        }
    }
}

#[test]
fn van_der_pol_co_simulation_by_the_fmi_crate_equals_fmi2() {
    let (Some(built3), Some(built2)) = (
        testkit::built_fmus3(&["VanDerPol"]),
        testkit::built_fmus(&["VanDerPol"]),
    ) else {
        return;
    };
    let imp = import3(&built3.fmu("VanDerPol")).unwrap();
    let mut inst = imp
        .instantiate_cs("vdp3", false, true, false, false, &[])
        .expect("instantiate");
    inst.enter_initialization_mode(None, 0.0, Some(10.0))
        .unwrap();
    inst.exit_initialization_mode().unwrap();
    let x = [vr3(&imp, "x0"), vr3(&imp, "x1")];
    let imp2: Fmi2Import = fmi::import::from_path(built2.fmu("VanDerPol")).unwrap();
    let mut two = imp2.instantiate_cs("vdp2", false, true).unwrap();
    two.setup_experiment(None, 0.0, Some(10.0)).ok().unwrap();
    two.enter_initialization_mode().ok().unwrap();
    two.exit_initialization_mode().ok().unwrap();
    let x2: Vec<u32> = ["x0", "x1"]
        .iter()
        .map(|n| {
            imp2.model_description()
                .model_variable_by_name(n)
                .unwrap()
                .value_reference
        })
        .collect();
    for k in 0..500 {
        let t = k as f64 * 0.01;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        inst.do_step(
            t,
            0.01,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
        .unwrap();
        assert!(!terminate && !early && (last - (t + 0.01)).abs() < 1e-12);
        two.do_step(t, 0.01, true).ok().unwrap();
    }
    let mut a = [0.0; 2];
    let mut b = [0.0; 2];
    inst.get_float64(&x, &mut a).unwrap();
    two.get_real(&x2, &mut b).ok().unwrap();
    assert_eq!(a, b);
    assert!(a.iter().all(|v| v.is_finite()) && a != [2.0, 0.0]);
}

#[test]
fn robot_arm_model_exchange_by_the_fmi_crate_reads_arrays() {
    let Some(built) = testkit::built_fmus3(&["RobotArm3"]) else {
        return;
    };
    let imp = match import3(&built.fmu("RobotArm3")) {
        Ok(imp) => imp,
        Err(e) => panic!("the fmi crate cannot import RobotArm3 (FMI 3.0): {e}"),
    };
    let mut me = imp
        .instantiate_me("arm", false, true)
        .expect("instantiate ME");
    me.enter_initialization_mode(None, 0.0, None).unwrap();
    me.exit_initialization_mode().unwrap();
    assert_eq!(me.get_number_of_continuous_states().unwrap(), 6);
    assert_eq!(me.get_number_of_event_indicators().unwrap(), 3);
    me.enter_continuous_time_mode().unwrap();
    let tau = vr3(&imp, "tau");
    me.set_float64(&[tau], &[5.0, 1.0, -1.0]).unwrap();
    let mut dx = [0.0; 6];
    me.get_continuous_state_derivatives(&mut dx).unwrap();
    assert!(dx.iter().all(|v| v.is_finite()) && dx[3..].iter().any(|v| *v != 0.0));
    let mut q = [f64::NAN; 6];
    me.get_float64(&[vr3(&imp, "q"), vr3(&imp, "dq")], &mut q)
        .unwrap();
    assert_eq!(q, [0.0; 6]);
}
