//! The guarded rows of `fmu-build bench --calls` (`GUARDED` in fmu-build/src/bench/calls.rs):
//! a call sequence whose instruction count has come down to the Modelica Reference FMU's may
//! not rise above it again. Counted under callgrind, so the test is not timed: the counts are
//! the same from run to run (docs/PERFORMANCE.md, "Instructions per call").

use std::process::Command;

fn runs(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn guarded_call_sequences_cost_at_most_the_reference_fmus() {
    let Some(built) = testkit::built_fmus(&["VanDerPol"]) else {
        return;
    };
    let checkers = testkit::checkers_dir();
    let reference = checkers.join("reference-fmus/VanDerPol.fmu");
    if !reference.is_file() {
        testkit::skip_tool(&format!("the Reference FMUs ({})", reference.display()));
        return;
    }
    for (tool, package) in [("valgrind", "valgrind"), ("cc", "gcc")] {
        if !runs(tool) && testkit::skip(&format!("{tool} (Debian {package})")) {
            return;
        }
    }
    let out_dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fmu-build"))
        .args(["bench", "--calls", "--check", "--fmu-dir"])
        .arg(built.dir())
        .arg("--checkers")
        .arg(&checkers)
        .arg("--calls-out")
        .arg(out_dir.path())
        .output()
        .expect("fmu-build runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "fmu-build bench --calls --check:\n{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
