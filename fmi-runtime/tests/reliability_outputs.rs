//! No non-finite Real ever leaves fmi2GetReal with fmi2OK (issue 5): an output that finite
//! inputs and parameters overflow is an fmi2Error naming the variable.
#![cfg(all(
    unix,
    any(target_arch = "x86_64", target_arch = "aarch64"),
    not(target_vendor = "apple")
))]

mod common;

use common::*;
use fmi_runtime::c_types::*;
use std::ptr::null;

fmi_runtime::export_fmu!(common::Toy);

#[test]
fn an_overflowing_output_is_an_error_not_ok_with_inf() {
    let env = Env::new();
    let name = cstring("overflow");
    let guid = guid();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &*env.callbacks,
            fmi2False,
            fmi2False,
        )
    };
    assert!(!c.is_null());
    // SAFETY (all calls): a live instance; one value reference and one value each.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        // y = x + gain * u with gain 2 and a finite u near the top of the range: inf.
        let u = 1e308;
        assert_eq!(fmi2SetReal(c, &U, 1, &u), fmi2OK);
        let mut y = 0.0;
        assert_eq!(fmi2GetReal(c, &Y, 1, &mut y), fmi2Error);
        let last = env.last().unwrap();
        assert_eq!(last.status, fmi2Error);
        assert!(
            last.message
                .contains("fmi2GetReal: variable y (vr 3) evaluates to inf"),
            "{}",
            last.message
        );
        // The refusal leaves the instance in Error, from which fmi2Reset still recovers it.
        assert_eq!(fmi2Reset(c), fmi2OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn an_overflowing_directional_derivative_is_an_error() {
    let env = Env::new();
    let name = cstring("overflow");
    let guid = guid();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            &*env.callbacks,
            fmi2False,
            fmi2False,
        )
    };
    assert!(!c.is_null());
    // SAFETY (all calls): a live instance; arrays of the announced lengths.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        // dy/du = gain = 2; a seed of 1e308 overflows.
        let (unknown, known, seed) = (Y, U, 1e308);
        let mut d = 0.0;
        assert_eq!(
            fmi2GetDirectionalDerivative(c, &unknown, 1, &known, 1, &seed, &mut d),
            fmi2Error
        );
        let last = env.last().unwrap();
        // The toy's finite-difference derivative refuses it itself; exact derivatives (the
        // controllers') are caught by the runtime (tests/reliability_faults.rs).
        assert_eq!(last.status, fmi2Error);
        assert!(last.message.contains("not finite"), "{}", last.message);
        fmi2FreeInstance(c);
    }
}
