//! What the tests need from the test command's setup (`bash tools/test.sh`): the built FMUs,
//! the fmpy venv, the FMI and SSP schemas, the third-party FMI tools.
//!
//! A plain `cargo test` on a fresh clone has none of them: a test that needs one says that it
//! skipped and what to run, and passes. Under the test command, which sets everything up and
//! exports `ROBOTARM_TEST_COMMAND=1`, a missing piece fails the test instead. The third-party
//! tools are the exception: they come from beside the repository (`../shared/tools`, or the
//! paths in `FMUSIM`, `FMU_CHECK`, `OMSIMULATOR`), and where a machine has none of them the
//! test command itself says so and the tests that use them skip.

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Whether the test command runs us: then no prerequisite of its setup may be missing.
pub fn required() -> bool {
    std::env::var_os("ROBOTARM_TEST_COMMAND").is_some_and(|v| v == "1")
}

/// Reports that the calling test skipped for want of `what`; fails instead under the test
/// command. Returns `true`, for `if testkit::skip(...) { return; }`.
pub fn skip(what: &str) -> bool {
    assert!(!required(), "missing under the test command: {what}");
    say(&format!(
        "skipped: {what} missing; `bash tools/test.sh` sets it up and runs this test"
    ));
    true
}

/// Writes a line to the real stderr: libtest captures `eprintln!` of passing tests, and a skip
/// must be seen.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// Reports a skip for want of a third-party tool. Unlike [`skip`] this passes under the test
/// command too, which announces the absent tools itself.
pub fn skip_tool(what: &str) -> bool {
    say(&format!(
        "skipped: {what} not found (see tools/test.sh: third-party FMI tools)"
    ));
    true
}

/// The folder of the built FMUs: `FMU_DIR`, else `<workspace>/target/fmu`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/fmu"))
}

/// `true` (after reporting the skip) when one of the built `models` is not in [`fmu_dir`].
pub fn skip_without_fmus(models: &[&str]) -> bool {
    let dir = fmu_dir();
    let missing: Vec<String> = models
        .iter()
        .map(|m| dir.join(format!("{m}.fmu")))
        .filter(|p| !p.is_file())
        .map(|p| p.display().to_string())
        .collect();
    !missing.is_empty()
        && skip(&format!(
            "the built units ({}; `cargo run --release -p fmu-build -- build` writes them)",
            missing.join(", ")
        ))
}

/// The Python with fmpy: `FMPY_PYTHON`, else `<workspace>/target/venv/bin/python`, if it
/// imports fmpy.
pub fn fmpy_python() -> Option<PathBuf> {
    let python = std::env::var_os("FMPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target/venv/bin/python"));
    let ok = std::process::Command::new(&python)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(python)
}

/// The third-party tools folder: `FMI_CHECKERS`, else `<workspace>/../shared/tools/fmi-checkers`.
pub fn checkers_dir() -> PathBuf {
    std::env::var_os("FMI_CHECKERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("../shared/tools/fmi-checkers"))
}

/// A third-party tool: the path in `env`, else `relative` inside [`checkers_dir`]; `None` when
/// neither is a file.
pub fn tool(env: &str, relative: &str) -> Option<PathBuf> {
    std::env::var_os(env)
        .map(PathBuf::from)
        .or_else(|| Some(checkers_dir().join(relative)))
        .filter(|p| p.is_file())
}

/// `true` (after reporting the skip) when `xmllint` (Debian libxml2-utils) cannot be run.
pub fn skip_without_xmllint() -> bool {
    let runs = std::process::Command::new("xmllint")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    !runs && skip("xmllint (Debian libxml2-utils)")
}
