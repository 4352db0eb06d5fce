//! Faults mid-run and hostile FMU files for the master, with the real built units (issue 5).
//!
//! - A unit that answers fmi2Discard halfway (RobotArm3 with a featherweight arm under the large
//!   disturbance leaves |x| <= 1000): the run stops with `RunStopped` at the time of the last
//!   good step, keeps the rows so far flagged partial, and names the unit's message.
//! - A real `.fmu` with its modelDescription.xml GUID changed: instantiation is refused with the
//!   unit's message; a hostile entry added to a real `.fmu` (`..`, absolute, symlink) refuses the
//!   whole archive and writes nothing outside the master's temporary folder; an oversized
//!   modelDescription.xml is refused; the temporary folders are removed.

mod reliability_common;

use fmi_master::{Error, Experiment, Fmu, InstanceOptions, RunOptions, System};
use reliability_common::Built;

/// The tests of this file run one at a time: one of them counts the master's temporary folders
/// in the system's temp dir, which the others create and remove while they run.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}
use std::io::{Read, Write};

const QUIET: InstanceOptions = InstanceOptions {
    debug_logging: false,
    echo_log: false,
};

#[test]
fn a_discarding_plant_stops_the_run_keeping_partial_rows() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let _serial = serial();
    let mut system = System::new("diverging");
    system
        .add_instance("plant", Fmu::load(built.fmu("RobotArm3")).unwrap())
        .unwrap();
    for p in ["m[1]", "m[2]", "m[3]", "J[1]", "J[2]", "J[3]"] {
        system.set_parameter(&format!("plant.{p}"), "1e-3").unwrap();
    }
    system.set_parameter("plant.fv[1]", "0").unwrap();
    system.set_parameter("plant.fv[2]", "0").unwrap();
    system.set_parameter("plant.fv[3]", "0").unwrap();
    system.set_parameter("plant.disturbance", "3").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("partial.csv");
    let error = system
        .run(
            &Experiment {
                start_time: 0.0,
                stop_time: 5.0,
                step_size: 1e-3,
                tolerance: None,
            },
            &RunOptions {
                record: Some(vec!["plant.q[1]".parse().unwrap()]),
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
            assert!(partial.partial, "rows must be flagged partial");
            assert!(*time < 5.0, "stopped at {time}");
            assert!(!partial.is_empty());
            assert!(
                cause.to_string().contains("fmi2DoStep"),
                "the cause names the call: {cause}"
            );
            eprintln!(
                "discard at t = {time}: {} rows kept; {error}",
                partial.len()
            );
        }
        other => panic!("expected RunStopped, got {other}"),
    }
    // The unit's reason travels with the error even with debug logging off.
    assert!(error.to_string().contains("discarded"), "{error}");
}

/// Rewrites a real `.fmu` into `out` with `edit` applied to (name, bytes) of each entry and
/// `extra` entries added.
fn rewrite(
    built: &Built,
    model: &str,
    out: &std::path::Path,
    edit: impl Fn(&str, Vec<u8>) -> Vec<u8>,
    extra: &[(&str, &[u8], bool)],
) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(built.fmu(model)).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        if e.is_dir() {
            continue;
        }
        let name = e.name().to_string();
        let mut bytes = Vec::new();
        e.read_to_end(&mut bytes).unwrap();
        zout.start_file(&name, options).unwrap();
        zout.write_all(&edit(&name, bytes)).unwrap();
    }
    for (name, bytes, symlink) in extra {
        if *symlink {
            zout.add_symlink(*name, std::str::from_utf8(bytes).unwrap(), options)
                .unwrap();
        } else {
            zout.start_file(*name, options).unwrap();
            zout.write_all(bytes).unwrap();
        }
    }
    zout.finish().unwrap();
}

#[test]
fn a_guid_mismatch_in_a_real_fmu_is_refused_at_instantiation() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("RbfSmc.fmu");
    rewrite(
        &built,
        "RbfSmc",
        &path,
        |name, bytes| {
            if name != "modelDescription.xml" {
                return bytes;
            }
            let xml = String::from_utf8(bytes).unwrap();
            let at = xml.find("guid=\"").unwrap() + 6;
            let mut xml = xml.into_bytes();
            xml[at + 1] = if xml[at + 1] == b'0' { b'1' } else { b'0' };
            xml
        },
        &[],
    );
    let fmu = Fmu::load(&path).unwrap();
    let error = fmu.instantiate("x", &QUIET).unwrap_err();
    assert!(error.to_string().contains("does not match"), "{error}");
}

#[test]
fn hostile_entries_in_a_real_fmu_refuse_it_and_write_nothing_outside() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let canary = dir.path().join("escaped.txt");
    let cases: Vec<(String, Vec<u8>, bool)> = vec![
        ("../escaped.txt".into(), b"x".to_vec(), false),
        ("resources/../../escaped.txt".into(), b"x".to_vec(), false),
        (canary.display().to_string(), b"x".to_vec(), false),
        (
            "resources/link".into(),
            dir.path().display().to_string().into_bytes(),
            true,
        ),
        (
            "resources/x/../../../escaped.txt".into(),
            b"x".to_vec(),
            false,
        ),
    ];
    let tmp_before = temp_entries();
    for (k, (name, bytes, symlink)) in cases.iter().enumerate() {
        // The hostile archive sits in a subfolder, so `..` would land in `dir`.
        let sub = dir.path().join(format!("case{k}"));
        std::fs::create_dir(&sub).unwrap();
        let path = sub.join("RobotArm3.fmu");
        rewrite(
            &built,
            "RobotArm3",
            &path,
            |_, b| b,
            &[(name, bytes, *symlink)],
        );
        let error = Fmu::load(&path).unwrap_err();
        assert!(
            matches!(error, Error::UnsafeEntry { .. }),
            "{name}: {error}"
        );
        assert!(!canary.exists(), "{name} escaped");
        assert_eq!(std::fs::read_dir(&sub).unwrap().count(), 1, "{name}");
    }
    // An oversized modelDescription.xml (64 MiB of padding in a comment, deflated to little).
    let path = dir.path().join("big.fmu");
    rewrite(
        &built,
        "RobotArm3",
        &path,
        |name, b| {
            if name == "modelDescription.xml" {
                let mut big = b"<!--".to_vec();
                big.resize(64 << 20, b' ');
                big.extend_from_slice(b"-->");
                big.extend_from_slice(&b);
                big
            } else {
                b
            }
        },
        &[],
    );
    // Padding deflates about 1000:1, so the default limits refuse it as a zip bomb first; with
    // the ratio bound lifted, the description's own size limit refuses it.
    let error = Fmu::load(&path).unwrap_err();
    assert!(
        matches!(error, Error::CompressionRatio { .. }),
        "oversized description, default limits: unexpected {error}"
    );
    let no_ratio = fmi_master::Limits {
        max_ratio: u64::MAX,
        ..fmi_master::Limits::default()
    };
    match Fmu::load_with(&path, no_ratio) {
        Err(e @ Error::ModelDescription { .. }) => {
            assert!(e.to_string().contains("more than the limit"), "{e}")
        }
        Err(e) => panic!("oversized description: unexpected {e}"),
        Ok(_) => panic!("a 64 MiB modelDescription.xml was accepted"),
    }
    assert_eq!(temp_entries(), tmp_before, "temporary folders left behind");
}

fn temp_entries() -> usize {
    std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("fmi"))
        .count()
}

/// Instantiates, initialises, steps and frees each unit `REPEAT` times (default 1000) through
/// the master: the run `valgrind --tool=memcheck --leak-check=full --error-exitcode=1` checks
/// (see the report of issue 5 for the command). In the normal suite with 50 rounds.
fn many_instances(built: &Built, rounds: usize) {
    for &model in built.units() {
        let fmu = Fmu::load(built.fmu(model)).unwrap();
        for k in 0..rounds {
            let mut inst = fmu.instantiate(&format!("i{k}"), &QUIET).unwrap();
            inst.setup_experiment(None, 0.0, None).unwrap();
            inst.enter_initialization_mode().unwrap();
            inst.exit_initialization_mode().unwrap();
            for s in 0..10 {
                inst.do_step(s as f64 * 1e-3, 1e-3).unwrap();
            }
            inst.terminate().unwrap();
            drop(inst);
        }
    }
}

#[test]
fn instantiate_step_free_many_times() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let _serial = serial();
    many_instances(&built, 50);
}

#[test]
#[ignore = "for valgrind: 1000 rounds per unit (REPEAT overrides)"]
fn instantiate_step_free_1000_times() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let _serial = serial();
    let rounds = std::env::var("REPEAT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    many_instances(&built, rounds);
}
