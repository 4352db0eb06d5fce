//! `run --write-ssp` carries a configured run to an SSP file and `run --ssp` runs it again: the
//! same CSV and metrics byte for byte, and OMSimulator's run of the file equals ours.

use std::path::Path;
use std::process::Command;

use testkit::{Built, Table, max_difference};

const CONFIGURED: [&str; 7] = [
    "--controller",
    "rbf",
    "--disturbance",
    "large",
    "--set",
    "RbfSmc.Gamma=50",
    "--duration=3",
];

/// `fmu-build run ARGS`, the units from `built` unless the run is from an SSP file.
fn fmu_build(built: &Built, args: &[&str]) -> String {
    let mut command = Command::new(env!("CARGO_BIN_EXE_fmu-build"));
    command.arg("run").args(args);
    // A run from an SSP takes its units from the file; the others from the built folder.
    if !args.contains(&"--ssp") {
        command.arg("--fmu-dir").arg(built.dir());
    }
    let out = command.output().expect("fmu-build runs");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "fmu-build run {args:?}:\n{text}");
    text
}

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_owned()
}

#[test]
fn a_written_ssp_runs_again_to_the_same_bytes_and_states_every_binding() {
    let Some(built) = testkit::built_fmus(&["RobotArm3", "RbfSmc"]) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (ssp, a, b) = (
        path(dir.path(), "x.ssp"),
        path(dir.path(), "a"),
        path(dir.path(), "b"),
    );
    let mut first: Vec<&str> = CONFIGURED.to_vec();
    let (a_csv, a_json) = (format!("{a}.csv"), format!("{a}.json"));
    first.extend(["--write-ssp", &ssp, "--out", &a_csv, "--metrics", &a_json]);
    fmu_build(&built, &first);
    let (b_csv, b_json) = (format!("{b}.csv"), format!("{b}.json"));
    fmu_build(
        &built,
        &["--ssp", &ssp, "--out", &b_csv, "--metrics", &b_json],
    );
    for (x, y) in [(&a_csv, &b_csv), (&a_json, &b_json)] {
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{x} and {y} differ"
        );
    }
    let ssd = fmi_master_ssd(&ssp);
    assert!(ssd.contains("<ssv:Parameter name=\"Gamma\">\n"), "{ssd}");
    assert!(ssd.contains("<ssv:Real value=\"50\"/>"), "{ssd}");
    // disturbance = large, bound by its item's value.
    assert!(ssd.contains("<ssv:Integer value=\"3\"/>"), "{ssd}");
    assert!(ssd.contains("stopTime=\"3\""), "{ssd}");
    assert!(ssd.contains("stepSize=\"0.001\""), "{ssd}");
    // --set overrides the file; --duration its stop time.
    let c_csv = path(dir.path(), "c.csv");
    fmu_build(
        &built,
        &[
            "--ssp",
            &ssp,
            "--set",
            "RbfSmc.Gamma=100",
            "--duration=1",
            "--out",
            &c_csv,
        ],
    );
    let c = Table::read(Path::new(&c_csv));
    assert_eq!(c.rows.len(), 1001);
    let a = Table::read(Path::new(&a_csv));
    let late = |t: &Table| t.rows[1000][7];
    assert_ne!(
        late(&a),
        late(&c),
        "--set did not override the SSP's binding"
    );
}

/// The SystemStructure.ssd of an .ssp file.
fn fmi_master_ssd(ssp: &str) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(ssp).unwrap()).unwrap();
    let mut entry = zip.by_name("SystemStructure.ssd").unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(&mut entry, &mut text).unwrap();
    text
}

#[test]
fn omsimulator_runs_a_written_ssp_like_our_master_and_unlike_the_default() {
    let Some(built) = testkit::built_fmus(&["RobotArm3", "RbfSmc"]) else {
        return;
    };
    let Some(oms) = testkit::omsimulator() else {
        testkit::skip_tool("OMSimulator");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (ssp, ours, default) = (
        path(dir.path(), "x.ssp"),
        path(dir.path(), "ours.csv"),
        path(dir.path(), "default.csv"),
    );
    let mut args: Vec<&str> = CONFIGURED.to_vec();
    args.extend(["--write-ssp", &ssp, "--out", &ours]);
    fmu_build(&built, &args);
    fmu_build(&built, &["--duration=3", "--out", &default]);
    testkit::omsimulator_clean(
        &oms,
        &["--stopTime=3", "--resultFile=theirs.csv", &ssp],
        dir.path(),
    );
    let theirs = Table::read(&dir.path().join("theirs.csv"))
        .last_per_time()
        .strip_prefix("RobotArm3_RbfSmc.RobotArm3_RbfSmc.");
    let ours = Table::read(Path::new(&ours));
    let d = max_difference(&ours, &theirs, &testkit::arm_states());
    assert!(d.value <= 1e-9, "OMSimulator and our master differ by {d}");
    let from_default = max_difference(
        &Table::read(Path::new(&default)),
        &theirs,
        &testkit::arm_states(),
    );
    assert!(
        from_default.value > 1e-3,
        "the bindings did not take effect in OMSimulator ({from_default} from the default run)"
    );
}
