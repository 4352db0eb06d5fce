//! A user error makes the command print its chain of causes and exit with 1, with no backtrace
//! even when `RUST_BACKTRACE` asks for one.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output};

/// Runs the built command with backtraces requested.
fn fmu_build(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fmu-build"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .env("RUST_LIB_BACKTRACE", "1")
        .output()
        .expect("the fmu-build binary runs")
}

/// Exit code 1, and a stderr of `error:` then `  caused by:` lines, none empty, no backtrace.
fn assert_user_error(output: &Output) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(!stderr.to_lowercase().contains("backtrace"), "{stderr}");
    for line in stderr.lines() {
        let text = line
            .strip_prefix("error:")
            .or_else(|| line.strip_prefix("  caused by:"))
            .unwrap_or(line);
        assert!(
            !text.trim().is_empty(),
            "an empty line or cause in\n{stderr}"
        );
    }
    stderr
}

/// Writes a zip at `path` holding the one entry `name` with `bytes`.
fn write_zip(path: &Path, name: &str, bytes: &[u8]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    zip.start_file(name, zip::write::SimpleFileOptions::default())
        .unwrap();
    zip.write_all(bytes).unwrap();
    zip.finish().unwrap();
}

/// Writes an `.fmu` holding only a modelDescription.xml of `description`.
fn write_fmu(path: &Path, description: &[u8]) {
    write_zip(path, "modelDescription.xml", description);
}

#[test]
fn a_hostile_fmu_is_reported_as_a_chain_of_causes() {
    // FmuSet::load takes RobotArm3 first: the controllers' files need not exist.
    let dir = std::env::temp_dir().join(format!("fmu-build-user-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_fmu(&dir.join("RobotArm3.fmu"), b"\xff\xfe<fmiModelDescription");
    let output = fmu_build(&["run", "--fmu-dir", dir.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).unwrap();
    let stderr = assert_user_error(&output);
    let mut lines = stderr.lines();
    assert!(lines.next().unwrap().contains("RobotArm3.fmu"), "{stderr}");
    let cause = lines.next().unwrap_or_default();
    assert!(
        cause.starts_with("  caused by: ")
            && cause.contains("RobotArm3.fmu")
            && cause.contains("not UTF-8"),
        "{stderr}"
    );
}

#[test]
fn a_hostile_ssp_is_refused_naming_the_file_and_the_component() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("hostile.ssp");
    let ssd = br#"<ssd:SystemStructureDescription version="1.0" name="s"><ssd:System name="s">
        <ssd:Elements><ssd:Component name="arm" source="../RobotArm3.fmu"/></ssd:Elements>
        </ssd:System></ssd:SystemStructureDescription>"#;
    write_zip(&ssp, "SystemStructure.ssd", ssd);
    let output = fmu_build(&["run", "--ssp", ssp.to_str().unwrap()]);
    let stderr = assert_user_error(&output);
    let cause = stderr.lines().nth(1).unwrap_or_default();
    assert!(
        cause.contains("hostile.ssp")
            && cause.contains("component `arm`")
            && cause.contains("source `../RobotArm3.fmu` refused"),
        "{stderr}"
    );
}

#[test]
fn a_bad_argument_is_one_line() {
    let output = fmu_build(&["run", "--set", "RbfSmc.Gamma"]);
    let stderr = assert_user_error(&output);
    assert_eq!(
        stderr,
        "error: --set RbfSmc.Gamma: expected INSTANCE.VAR=VALUE\n"
    );
}
