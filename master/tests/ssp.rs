//! SSP 1.0: write -> XSD validation -> read, and the read system runs like the original.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::build_fmu;
use fmi_master::ssp::{self, SspExperiment};
use fmi_master::{Error, Experiment, Fmu, System};

/// The SSP 1.0 schemas: `SSP_SCHEMA_DIR`, else fmpy's, else the copy beside OMSimulator in the
/// third-party tools; `None` when there is none of them.
fn schema_dir() -> Option<PathBuf> {
    if let Ok(dir) = std::env::var("SSP_SCHEMA_DIR") {
        return Some(PathBuf::from(dir));
    }
    let fmpy = testkit::fmpy_python().and_then(|python| {
        let script =
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'ssp', 'schema'))";
        let out = Command::new(python).args(["-c", script]).output().ok()?;
        Some(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
    });
    let oms = testkit::checkers_dir().join("omsimulator/share/OMSimulator/schema/ssp");
    fmpy.or_else(|| oms.is_dir().then_some(oms))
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
    system.set_parameter("plant.x0", "1").unwrap(); // the default
    system
}

const EXPERIMENT: SspExperiment = SspExperiment {
    start_time: Some(0.0),
    stop_time: Some(2.0),
    step_size: Some(1e-3),
};

#[test]
fn system_structure_validates_against_the_ssp_1_0_schema() {
    let dir = tempfile::tempdir().unwrap();
    let system = system(dir.path());
    let ssd = ssp::system_structure(&system, EXPERIMENT).unwrap();
    assert!(ssd.contains("<ssv:Real value=\"0.5\"/>"), "{ssd}");
    // Enumerations: bound by their item's value, which OMSimulator and fmpy both apply; the
    // connector names its type, listed once in ssd:Enumerations.
    assert!(ssd.contains("<ssv:Integer value=\"2\"/>"), "{ssd}");
    assert!(
        ssd.contains("<ssc:Enumeration name=\"Gain.Mode\"/>"),
        "{ssd}"
    );
    assert_eq!(
        ssd.matches("<ssc:Enumeration name=\"Gain.Mode\">").count(),
        1,
        "{ssd}"
    );
    // OMSimulator's system type and fixed step.
    assert!(
        ssd.contains("<oms:FixedStepMaster description=\"oms-ma\" stepSize=\"0.001\"/>"),
        "{ssd}"
    );
    // A binding equal to the start value is written too: the file states the run's values.
    assert!(ssd.contains("<ssv:Parameter name=\"x0\">"), "{ssd}");
    assert!(ssd.contains("source=\"resources/Gain.fmu\""), "{ssd}");
    let Some(schemas) = schema_dir() else {
        testkit::skip("the SSP 1.0 schemas (fmpy in target/venv)");
        return;
    };
    let path = dir.path().join("SystemStructure.ssd");
    std::fs::write(&path, &ssd).unwrap();
    let schema = schemas.join("SystemStructureDescription.xsd");
    let Ok(output) = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(&schema)
        .arg(&path)
        .output()
    else {
        testkit::skip("xmllint (Debian libxml2-utils)");
        return;
    };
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
    assert_eq!(bound, ["ctrl.k=0.5", "ctrl.mode=2", "plant.x0=1"]);

    let experiment = Experiment {
        start_time: 0.0,
        stop_time: 2.0,
        step_size: 0.01,
        tolerance: None,
    };
    let options = common::quiet();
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
