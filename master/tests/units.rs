//! The C binding and the system run, exercised on the two tiny C units of `fixtures/units.c`.

mod common;

use common::build_fmu;
use fmi_master::{
    Error, Experiment, Fmu, InstanceOptions, Phase, Recording, RunOptions, Status, System, Value,
};

const QUIET: InstanceOptions = InstanceOptions {
    debug_logging: false,
    echo_log: false,
};

fn units(dir: &std::path::Path) -> (Fmu, Fmu) {
    (
        Fmu::load(build_fmu(dir, "Gain", &[])).unwrap(),
        Fmu::load(build_fmu(dir, "Integrator", &[])).unwrap(),
    )
}

#[test]
fn instance_sets_and_gets_by_name_and_reference_through_the_c_abi() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, _) = units(dir.path());
    assert_eq!(gain.types_platform(), "default");
    let mut instance = gain.instantiate("g", &QUIET).unwrap();
    // The logger shim formatted the printf-style message and the resources URI arrived.
    let first = &instance.messages()[0];
    assert_eq!(first.instance, "g");
    assert!(
        first
            .text
            .starts_with("instantiated g with resources file:///"),
        "{}",
        first.text
    );
    assert!(first.text.ends_with("/resources"), "{}", first.text);

    instance.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    instance.set_from_str("k", "3.5").unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.set_real(&[2], &[2.0]).unwrap();
    instance.exit_initialization_mode().unwrap();
    assert_eq!(instance.get_value("y").unwrap(), Value::Real(7.0));
    instance.set_from_str("mode", "negated").unwrap();
    assert_eq!(instance.get_integer(&[0]).unwrap(), [2]);
    assert_eq!(instance.get_real(&[3]).unwrap(), [-7.0]);
    instance.set_from_str("mode", "1").unwrap();
    assert_eq!(instance.get_real(&[3]).unwrap(), [7.0]);
    instance.do_step(0.0, 0.5).unwrap();
    assert_eq!(instance.last_successful_time().unwrap(), 0.5);
    instance.terminate().unwrap();
    assert_eq!(instance.phase(), Phase::Terminated);
}

#[test]
fn values_are_parsed_per_type_and_bad_ones_refused_before_any_call() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, _) = units(dir.path());
    let mut instance = gain.instantiate("g", &QUIET).unwrap();
    let error = instance.set_from_str("mode", "sideways").unwrap_err();
    assert!(
        matches!(&error, Error::BadValue { name, .. } if name == "mode"),
        "{error}"
    );
    assert!(
        error.to_string().contains("plain (1), negated (2)"),
        "{error}"
    );
    assert!(instance.set_from_str("mode", "3").is_err());
    assert!(instance.set_from_str("k", "two").is_err());
    let error = instance.set_from_str("nope", "1").unwrap_err();
    assert!(matches!(error, Error::UnknownVariable { .. }), "{error}");
    let error = instance.set_value("k", &Value::Integer(1)).unwrap_err();
    assert!(matches!(error, Error::WrongType { .. }), "{error}");
}

#[test]
fn non_ok_status_is_an_error_with_function_status_and_the_units_message() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, _) = units(dir.path());
    let mut instance = gain.instantiate("g", &QUIET).unwrap();
    let error = instance.set_from_str("k", "NaN").unwrap_err();
    match &error {
        Error::Call {
            function,
            status,
            messages,
            instance,
            unit,
        } => {
            assert_eq!(*function, "fmi2SetReal");
            assert_eq!(*status, Status::Error);
            assert_eq!((unit.as_str(), instance.as_str()), ("Gain", "g"));
            assert_eq!(messages.len(), 1);
            assert!(
                messages[0].text.contains("must be finite, got nan"),
                "{messages:?}"
            );
        }
        other => panic!("expected a call error, got {other}"),
    }
    assert!(error.to_string().contains("fmi2SetReal returned fmi2Error"));
    assert_eq!(instance.phase(), Phase::Error);
}

#[test]
fn wrong_guid_makes_instantiate_fail_with_the_units_message() {
    let dir = tempfile::tempdir().unwrap();
    let gain_fmu = build_fmu(dir.path(), "Gain", &[]);
    // Same binary, description with another GUID.
    let unpacked = dir.path().join("unpacked");
    let source = fmi_master::Unpacked::open(&gain_fmu).unwrap();
    copy_dir(source.root(), &unpacked);
    let xml_path = unpacked.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&xml_path).unwrap();
    std::fs::write(&xml_path, xml.replace("00000000ga1n", "000000000bad")).unwrap();
    let fmu = Fmu::load(&unpacked).unwrap();
    let error = fmu.instantiate("g", &QUIET).unwrap_err();
    match &error {
        Error::Instantiate { messages, .. } => {
            assert!(messages[0].text.contains("wrong GUID"), "{messages:?}");
            // '%%' in the unit's format string came through vsnprintf as one '%'.
            assert!(messages[0].text.ends_with("(100% sure)"), "{messages:?}");
        }
        other => panic!("expected an instantiate error, got {other}"),
    }
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// An instance of `fmu` set up from t = 0 (no stop time) and in initialization mode.
fn in_initialization(fmu: &Fmu, name: &str) -> fmi_master::Instance {
    let mut instance = fmu.instantiate(name, &QUIET).unwrap();
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance
}

/// fmi2Warning is success: a state whose size query answers it is still serialized, whole.
#[test]
fn a_state_serialized_with_a_warning_keeps_its_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, _) = units(dir.path());
    let mut g = in_initialization(&gain, "g");
    g.set_real(&[0], &[1.5]).unwrap();
    g.exit_initialization_mode().unwrap();
    let state = g.get_state().unwrap();
    let bytes = g.serialize_state(&state).unwrap();
    assert!(!bytes.is_empty());
    assert!(
        g.messages()
            .iter()
            .any(|m| m.status == Status::Warning && m.text.contains("saved gain k=1.5")),
        "{:?}",
        g.messages()
    );
    g.set_real(&[0], &[0.5]).unwrap();
    let restored = g.deserialize_state(&bytes).unwrap();
    g.set_state(&restored).unwrap();
    assert_eq!(g.get_real(&[0]).unwrap(), [1.5]);
}

#[test]
fn fmu_state_round_trips_through_get_set_and_serialization() {
    let dir = tempfile::tempdir().unwrap();
    let (_, integrator) = units(dir.path());
    let mut a = in_initialization(&integrator, "a");
    a.exit_initialization_mode().unwrap();
    a.set_real(&[2], &[1.0]).unwrap();
    a.do_step(0.0, 0.5).unwrap();
    let state = a.get_state().unwrap();
    let bytes = a.serialize_state(&state).unwrap();
    a.do_step(0.5, 0.5).unwrap();
    assert_eq!(a.get_real(&[3]).unwrap(), [2.0]);
    a.set_state(&state).unwrap();
    assert_eq!(a.get_real(&[3]).unwrap(), [1.5]);
    a.free_state(state).unwrap();

    let restored = a.deserialize_state(&bytes).unwrap();
    a.do_step(0.5, 0.5).unwrap();
    a.set_state(&restored).unwrap();
    assert_eq!(a.get_real(&[3]).unwrap(), [1.5]);

    // Foreign bytes are the unit's to refuse; a state of another instance is ours to refuse.
    let error = a.deserialize_state(&bytes[..bytes.len() - 1]).unwrap_err();
    assert!(
        matches!(
            error,
            Error::Call {
                function: "fmi2DeSerializeFMUstate",
                ..
            }
        ),
        "{error}"
    );
    let mut b = integrator.instantiate("b", &QUIET).unwrap();
    let error = b.set_state(&restored).unwrap_err();
    assert!(matches!(error, Error::ForeignState { .. }), "{error}");
}

/// 0 to 1 s by 0.1 s.
fn tenths() -> Experiment {
    Experiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 0.1,
        tolerance: None,
    }
}

fn closed_loop(gain: &Fmu, integrator: &Fmu) -> System {
    let mut system = System::new("loop");
    system.add_instance("ctrl", gain.clone()).unwrap();
    system.add_instance("plant", integrator.clone()).unwrap();
    system.connect("plant.x", "ctrl.u").unwrap();
    system.connect("ctrl.y", "plant.u").unwrap();
    system.set_parameter("ctrl.k", "1").unwrap();
    system.set_parameter("ctrl.mode", "negated").unwrap();
    system.set_parameter("plant.x0", "1").unwrap();
    system
}

#[test]
fn closed_loop_uses_the_current_output_with_no_one_step_delay() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let system = closed_loop(&gain, &integrator);
    assert_eq!(system.evaluation_order().unwrap(), ["plant", "ctrl"]);
    let h = 0.1;
    let csv = dir.path().join("loop.csv");
    let recording = system
        .run(
            &Experiment {
                start_time: 0.0,
                stop_time: 1.0,
                step_size: h,
                tolerance: None,
            },
            &RunOptions {
                record: None,
                csv: Some(csv.clone()),
                record_every: None,
                instance: QUIET,
            },
        )
        .unwrap();
    assert!(!recording.partial);
    assert_eq!(recording.columns, ["ctrl.y", "plant.x"]);
    assert_eq!(recording.len(), 11);
    // Gauss–Seidel: x_{k+1} = x_k + h * (-x_k), i.e. (1 - h)^k. A one-step delay would give
    // x_{k+1} = x_k - h * x_{k-1} instead.
    let x = recording.column("plant.x").unwrap();
    let y = recording.column("ctrl.y").unwrap();
    for (k, (x, y)) in x.iter().zip(&y).enumerate() {
        let expected = (1.0 - h).powi(k as i32);
        assert!(
            (x - expected).abs() < 1e-12,
            "x[{k}] = {x}, expected {expected}"
        );
        assert!((y + expected).abs() < 1e-12, "y[{k}] = {y}");
    }
    assert_eq!(recording.time.last(), Some(&1.0));
    let back = Recording::read_csv(&csv).unwrap();
    assert_eq!(back, recording);
}

#[test]
fn record_every_keeps_the_start_every_kth_point_and_the_stop_with_the_same_values() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let system = closed_loop(&gain, &integrator);
    let experiment = tenths();
    let run = |every: Option<usize>| {
        system
            .run(
                &experiment,
                &RunOptions {
                    record: None,
                    csv: None,
                    record_every: every.map(|k| std::num::NonZeroUsize::new(k).unwrap()),
                    instance: QUIET,
                },
            )
            .unwrap()
    };
    let all = run(None);
    assert_eq!(all, run(Some(1)));
    for (every, points) in [
        (3, vec![0, 3, 6, 9, 10]),
        (5, vec![0, 5, 10]),
        (10, vec![0, 10]),
        (50, vec![0, 10]),
    ] {
        let some = run(Some(every));
        assert!(!some.partial);
        assert_eq!(some.columns, all.columns);
        let times: Vec<f64> = points.iter().map(|&k| all.time[k]).collect();
        assert_eq!(some.time, times, "every {every}");
        for (row, &k) in points.iter().enumerate() {
            assert_eq!(some.row(row), all.row(k), "every {every}, point {k}");
        }
    }
}

#[test]
fn a_warning_is_logged_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let mut system = closed_loop(&gain, &integrator);
    // The gain answers every doStep with fmi2Warning when k > 1.
    system.set_parameter("ctrl.k", "1.5").unwrap();
    let recording = system
        .run(
            &tenths(),
            &RunOptions {
                record: None,
                csv: None,
                record_every: None,
                instance: QUIET,
            },
        )
        .unwrap();
    assert!(!recording.partial);
    assert_eq!(recording.len(), 11);
    let x = recording.column("plant.x").unwrap();
    assert!(
        (x[10] - (1.0f64 - 0.15).powi(10)).abs() < 1e-12,
        "x = {x:?}"
    );
}

#[test]
fn failing_unit_stops_the_run_keeping_partial_results_and_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let mut system = closed_loop(&gain, &integrator);
    system.set_parameter("plant.fail_at", "0.3").unwrap();
    let csv = dir.path().join("partial.csv");
    let error = system
        .run(
            &tenths(),
            &RunOptions {
                record: Some(vec!["plant.x".parse().unwrap()]),
                csv: Some(csv.clone()),
                record_every: None,
                instance: QUIET,
            },
        )
        .unwrap_err();
    match &error {
        Error::RunStopped {
            time,
            cause,
            partial,
        } => {
            assert!((time - 0.3).abs() < 1e-12, "stopped at {time}");
            assert!(partial.partial);
            assert_eq!(partial.len(), 4, "rows at 0, 0.1, 0.2, 0.3");
            assert!(
                matches!(&**cause, Error::Call { function: "fmi2DoStep", messages, .. }
                    if messages.iter().any(|m| m.text.contains("failing on purpose"))),
                "{cause}"
            );
        }
        other => panic!("expected RunStopped, got {other}"),
    }
    assert!(
        error.to_string().contains("failing on purpose at t=0.3"),
        "{error}"
    );
    assert_eq!(Recording::read_csv(&csv).unwrap().len(), 4);
}

#[test]
fn a_run_recording_some_points_ends_its_rows_at_the_last_recorded_one() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let mut system = closed_loop(&gain, &integrator);
    system.set_parameter("plant.fail_at", "0.3").unwrap();
    for (every, times) in [
        (2, vec![0.0, 0.2]),
        (3, vec![0.0, 0.3]),
        (usize::MAX, vec![0.0]),
    ] {
        let error = system
            .run(
                &tenths(),
                &RunOptions {
                    record: Some(vec!["plant.x".parse().unwrap(), "plant.u".parse().unwrap()]),
                    csv: None,
                    record_every: std::num::NonZeroUsize::new(every),
                    instance: QUIET,
                },
            )
            .unwrap_err();
        let Error::RunStopped { time, partial, .. } = &error else {
            panic!("expected RunStopped, got {error}");
        };
        assert!((time - 0.3).abs() < 1e-12, "stopped at {time}");
        assert!(partial.partial);
        assert_eq!(
            partial.time.len(),
            times.len(),
            "every {every}: {:?}",
            partial.time
        );
        for (got, want) in partial.time.iter().zip(&times) {
            assert!(
                (got - want).abs() < 1e-12,
                "every {every}: {:?}",
                partial.time
            );
        }
    }
}

#[test]
fn wiring_errors_name_the_endpoint() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, integrator) = units(dir.path());
    let mut system = System::new("s");
    system.add_instance("ctrl", gain.clone()).unwrap();
    system.add_instance("plant", integrator).unwrap();
    assert!(matches!(
        system.add_instance("ctrl", gain),
        Err(Error::DuplicateInstance(_))
    ));
    assert!(matches!(
        system.connect("ctrl.u", "plant.u"),
        Err(Error::BadConnection { .. })
    ));
    assert!(matches!(
        system.connect("nobody.y", "plant.u"),
        Err(Error::UnknownInstance(_))
    ));
    system.connect("ctrl.y", "plant.u").unwrap();
    assert!(matches!(
        system.connect("plant.x", "plant.u"),
        Err(Error::InputConnectedTwice(_))
    ));
    assert!(system.set_parameter("plant.x", "1").is_err());
}

#[test]
fn feedthrough_loop_between_real_units_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (gain, _) = units(dir.path());
    let mut system = System::new("s");
    system.add_instance("a", gain.clone()).unwrap();
    system.add_instance("b", gain).unwrap();
    system.connect("a.y", "b.u").unwrap();
    system.connect("b.y", "a.u").unwrap();
    let error = system.run(&tenths(), &RunOptions::default()).unwrap_err();
    assert!(matches!(error, Error::AlgebraicLoop(_)), "{error}");
    assert!(error.to_string().contains("a.y") && error.to_string().contains("b.y"));
}
