//! A `Session` drives a unit in process through the same rules the C ABI enforces: the state
//! machine, permissions, fixed after initialization, enumeration items, finiteness, the unit's
//! own checks, and fmi2Error's aftermath.

mod common;

use common::Toy;
use fmi_runtime::state::State;
use fmi_runtime::{Session, Value};

fn initialized() -> Session<Toy> {
    let mut s = Session::<Toy>::new("toy", None);
    s.setup_experiment(0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    s
}

#[test]
fn a_session_steps_the_model_and_reads_its_outputs_by_name() {
    let mut s = Session::<Toy>::new("toy", None);
    s.setup_experiment(0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.set("x0", Value::Real(1.0)).unwrap();
    s.set("gain", Value::Real(2.0)).unwrap();
    s.exit_initialization_mode().unwrap();
    s.set("u", Value::Real(0.5)).unwrap();
    s.do_step(0.0, 0.1).unwrap();
    assert_eq!(s.get("steps").unwrap(), Value::Integer(1));
    assert_eq!(s.model().gain, 2.0);
    assert_eq!(s.state(), State::StepComplete);
}

/// The runtime keeps the time and passes it to `calculate`: the start time until the first
/// step, then each communication point the steps reach.
#[test]
fn outputs_are_calculated_at_the_instance_time() {
    let mut s = Session::<Toy>::new("toy", None);
    s.setup_experiment(2.5, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.set("u", Value::Real(1.0)).unwrap();
    s.get("y").unwrap();
    assert_eq!(s.model().calculated_at, 2.5);
    s.exit_initialization_mode().unwrap();
    for k in 0..3 {
        let t = 2.5 + 0.25 * f64::from(k);
        s.do_step(t, 0.25).unwrap();
        s.set("u", Value::Real(2.0)).unwrap();
        s.get("y").unwrap();
        assert_eq!(s.model().calculated_at, t + 0.25);
    }
}

#[test]
fn every_rule_of_the_c_abi_holds_in_a_session() {
    let refused: [(&str, Value, &str); 6] = [
        (
            "y",
            Value::Real(1.0),
            "has causality Output and cannot be set",
        ),
        (
            "x0",
            Value::Real(2.0),
            "Fixed parameter and cannot be set after initialization",
        ),
        ("u", Value::Real(f64::NAN), "not finite"),
        ("gain", Value::Real(11.0), "gain 11 is outside [-10, 10]"),
        ("gain", Value::Integer(1), "not Integer"),
        ("nosuch", Value::Real(1.0), "Toy has no variable nosuch"),
    ];
    for (name, value, says) in refused {
        let mut s = initialized();
        let err = s.set(name, value.clone()).unwrap_err();
        assert!(err.contains(says), "{name} = {value:?}: {err}");
        if name != "nosuch" {
            // fmi2Error's aftermath: the instance is in the Error state, as after the C call.
            assert_eq!(s.state(), State::Error, "{name}");
            assert!(s.do_step(0.0, 0.1).is_err());
        }
    }
    // A tunable set the model's `tuned` refuses is undone: the old value is back.
    let mut s = initialized();
    let gain = s.model().gain;
    assert!(
        s.set("gain", Value::Real(11.0))
            .unwrap_err()
            .contains("nothing changed")
    );
    assert_eq!(s.model().gain, gain);
    let mut s = Session::<Toy>::new("toy", None);
    assert!(s.do_step(0.0, 0.1).unwrap_err().contains("fmi2DoStep"));
    // An enumeration value that is no item, while the fixed parameter may still be set.
    let mut s = Session::<Toy>::new("toy", None);
    s.setup_experiment(0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    let err = s.set("mode", Value::Integer(7)).unwrap_err();
    assert!(err.contains("mode") && err.contains('7'), "{err}");
}
