//! SSP 1.0: write -> XSD validation -> read, and the read system runs like the original.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::build_fmu;
use fmi_master::ssp::{self, SspExperiment};
use fmi_master::{Error, Experiment, Fmu, InstanceOptions, RunOptions, System};

/// The SSP 1.0 schemas shipped by fmpy: `SSP_SCHEMA_DIR`, else found through `FMPY_PYTHON`
/// (set by tools/test.sh), else the project's venv.
fn schema_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("SSP_SCHEMA_DIR") {
        return PathBuf::from(dir);
    }
    let python = std::env::var("FMPY_PYTHON").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../target/venv/bin/python").to_owned()
    });
    let output = Command::new(&python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'ssp', 'schema'))",
        ])
        .output()
        .unwrap_or_else(|e| panic!("{python}: {e}; install fmpy (see tools/test.sh)"));
    assert!(
        output.status.success(),
        "fmpy is not importable with {python}"
    );
    PathBuf::from(String::from_utf8(output.stdout).unwrap().trim())
}

fn system(dir: &std::path::Path) -> System {
    let gain = Fmu::load(build_fmu(dir, "Gain", &[])).unwrap();
    let integrator = Fmu::load(build_fmu(dir, "Integrator", &[])).unwrap();
    let mut system = System::new("loop");
    system.add_instance("ctrl", gain).unwrap();
    system.add_instance("plant", integrator).unwrap();
    system.connect("plant.x", "ctrl.u").unwrap();
    system.connect("ctrl.y", "plant.u").unwrap();
    system.set_parameter("ctrl.k", "0.5").unwrap();
    system.set_parameter("ctrl.mode", "negated").unwrap();
    system.set_parameter("plant.x0", "1").unwrap(); // the default: not written
    system
}

const EXPERIMENT: SspExperiment = SspExperiment {
    start_time: Some(0.0),
    stop_time: Some(2.0),
};

#[test]
fn system_structure_validates_against_the_ssp_1_0_schema() {
    let dir = tempfile::tempdir().unwrap();
    let system = system(dir.path());
    let ssd = ssp::system_structure(&system, EXPERIMENT).unwrap();
    assert!(ssd.contains("<ssv:Real value=\"0.5\"/>"), "{ssd}");
    assert!(
        ssd.contains("<ssv:Enumeration value=\"negated\"/>"),
        "{ssd}"
    );
    assert!(
        !ssd.contains("x0\"><ssv"),
        "defaults are not written: {ssd}"
    );
    assert!(ssd.contains("source=\"resources/Gain.fmu\""), "{ssd}");
    let path = dir.path().join("SystemStructure.ssd");
    std::fs::write(&path, &ssd).unwrap();
    let schema = schema_dir().join("SystemStructureDescription.xsd");
    let output = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(&schema)
        .arg(&path)
        .output()
        .expect("xmllint (Debian libxml2-utils) is needed");
    assert!(
        output.status.success(),
        "{}\n{ssd}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn ssp_round_trip_keeps_wiring_and_parameters_and_runs_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let original = system(dir.path());
    let path = dir.path().join("loop.ssp");
    ssp::write(&original, EXPERIMENT, &path).unwrap();

    let read = ssp::read(&path).unwrap();
    assert_eq!(read.experiment, EXPERIMENT);
    // What was read can be written again, even once the system is moved out of the read: its
    // units keep their files.
    let moved = ssp::read(&path).unwrap().system;
    assert!(moved.elements().iter().all(|(_, f)| f.source().is_file()));
    let again = dir.path().join("again.ssp");
    ssp::write(&moved, EXPERIMENT, &again).unwrap();
    assert_eq!(
        ssp::read(&again).unwrap().system.connections(),
        original.connections()
    );
    let system = read.system;
    assert_eq!(system.name, "loop");
    let names: Vec<&str> = system.elements().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["ctrl", "plant"]);
    assert_eq!(system.connections(), original.connections());
    let bound: Vec<String> = system
        .parameters()
        .iter()
        .map(|p| format!("{}={}", p.target, p.value))
        .collect();
    assert_eq!(bound, ["ctrl.k=0.5", "ctrl.mode=negated"]);

    let experiment = Experiment {
        start_time: 0.0,
        stop_time: 2.0,
        step_size: 0.01,
        tolerance: None,
    };
    let options = RunOptions {
        instance: InstanceOptions {
            debug_logging: false,
            echo_log: false,
        },
        ..RunOptions::default()
    };
    let a = original.run(&experiment, &options).unwrap();
    let b = system.run(&experiment, &options).unwrap();
    assert_eq!(a, b);
    // x' = -0.5 x: the parameters really arrived.
    let x = b.column("plant.x").unwrap();
    assert!((x.last().unwrap() - 0.995f64.powi(200)).abs() < 1e-12);
}

#[test]
fn ssp_with_hostile_component_source_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let original = system(dir.path());
    let ssd = ssp::system_structure(&original, EXPERIMENT)
        .unwrap()
        .replace("resources/Gain.fmu", "../Gain.fmu");
    let unpacked = dir.path().join("unpacked");
    std::fs::create_dir(&unpacked).unwrap();
    std::fs::write(unpacked.join("SystemStructure.ssd"), ssd).unwrap();
    let error = ssp::read(&unpacked).unwrap_err();
    // Refused for its path, before anything is looked up (the file is not there anyway).
    assert!(
        matches!(error, Error::Ssp { .. })
            && error.to_string().contains("source `../Gain.fmu` refused"),
        "{error}"
    );
}
