//! Bad parameter values set through the built FMUs' C ABI are refused with fmi2Error and a logged
//! message naming the variable; good values are taken and read back.

mod common;

use common::load;
use fmi_master::{Error, Fmu, InstanceOptions, Status};

/// Sets `name = value` on a fresh instance (state Instantiated) and returns the refusal.
fn refusal(fmu: &Fmu, name: &str, value: &str) -> (Status, String) {
    let options = InstanceOptions {
        echo_log: false,
        ..InstanceOptions::default()
    };
    let mut inst = fmu.instantiate("validation", &options).unwrap();
    match inst.set_from_str(name, value) {
        Ok(()) => panic!("{} accepted {name} = {value}", fmu.model_identifier()),
        Err(Error::Call {
            status, messages, ..
        }) => (
            status,
            messages
                .iter()
                .map(|m| m.text.clone())
                .collect::<Vec<_>>()
                .join(" | "),
        ),
        Err(other) => panic!("{name} = {value}: expected an fmi2 refusal, got {other}"),
    }
}

#[test]
fn bad_values_are_refused_with_fmi2error_and_a_message_naming_the_variable() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let cases: &[(&str, &[(&str, &str)])] = &[
        (
            "RobotArm3",
            &[
                ("m[1]", "0"),
                ("l[2]", "-1"),
                ("J[3]", "NaN"),
                ("g", "INF"),
                ("substeps", "0"),
                ("fv[1]", "-2"),
            ],
        ),
        (
            "RbfSmc",
            &[
                ("nodes", "0"),
                ("nodes", "17"),
                ("b[3]", "0"),
                ("b[3]", "-1"),
                ("Gamma", "NaN"),
                ("Kv[1]", "NaN"),
                ("phi", "0"),
            ],
        ),
        (
            "FuzzySmc",
            &[
                ("Kf[1]", "NaN"),
                ("Phi_s", "0"),
                ("Phi_d[2]", "-1"),
                ("Lambda[3]", "NaN"),
            ],
        ),
    ];
    for (unit, bad) in cases {
        let fmu = load(&built, unit);
        for (name, value) in *bad {
            let (status, text) = refusal(&fmu, name, value);
            assert_eq!(status, Status::Error, "{unit}.{name} = {value}: {text}");
            assert!(
                text.contains(&format!("variable {name} ")),
                "{unit}.{name} = {value}: the message does not name it: {text}"
            );
        }
    }
}

#[test]
fn a_good_value_is_accepted_and_read_back() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let fmu = load(&built, "RbfSmc");
    let options = InstanceOptions {
        echo_log: false,
        ..InstanceOptions::default()
    };
    let mut inst = fmu.instantiate("ok", &options).unwrap();
    inst.set_from_str("nodes", "16").unwrap();
    inst.set_from_str("b[16]", "0.5").unwrap();
    inst.set_from_str("robust", "sat").unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(
        inst.get_value("nodes").unwrap(),
        fmi_master::Value::Integer(16)
    );
    assert_eq!(
        inst.get_value("b[16]").unwrap(),
        fmi_master::Value::Real(0.5)
    );
}
