//! Where the built units are (FMI 3.0: `FMU3_DIR`, else `<workspace>/target/fmu3`; FMI 2.0:
//! testkit's folder) and the Reference FMUs: the one place the tests ask, to be switched to
//! testkit's token for the built units; included by the master's tests and by fmu-build's.

#![allow(dead_code)]

use std::path::PathBuf;

/// The folder of the built FMI 3.0 units.
pub fn fmu3_dir() -> PathBuf {
    std::env::var_os("FMU3_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| testkit::workspace().join("target/fmu3"))
}

/// The built FMI 3.0 unit `id`, or `None` after reporting the skip (a failure under the test
/// command).
pub fn fmu3(id: &str) -> Option<PathBuf> {
    let path = fmu3_dir().join(format!("{id}.fmu"));
    if path.is_file() {
        Some(path)
    } else {
        testkit::skip(&format!(
            "the built FMI 3.0 unit {} (`cargo run --release -p fmu-build -- build` writes it)",
            path.display()
        ));
        None
    }
}

/// The built FMI 3.0 units `ids`, all of them or none.
pub fn fmu3s<const N: usize>(ids: [&str; N]) -> Option<[PathBuf; N]> {
    let paths: Vec<PathBuf> = ids.iter().map(|id| fmu3(id)).collect::<Option<_>>()?;
    paths.try_into().ok()
}

/// The built FMI 2.0 unit `id` (testkit's folder of the built units), or `None` after
/// reporting the skip.
pub fn fmu2(id: &str) -> Option<PathBuf> {
    if testkit::skip_without_fmus(&[id]) {
        return None;
    }
    Some(testkit::fmu_dir().join(format!("{id}.fmu")))
}

/// A Reference FMU for FMI 3.0 (`reference-fmus-fmi3/<name>.fmu` of the third-party tools), or
/// `None` after reporting the skip.
pub fn reference3(name: &str) -> Option<PathBuf> {
    reference("reference-fmus-fmi3", "3.0", name)
}

/// A Reference FMU for FMI 2.0, or `None` after reporting the skip.
pub fn reference2(name: &str) -> Option<PathBuf> {
    reference("reference-fmus", "2.0", name)
}

fn reference(folder: &str, version: &str, name: &str) -> Option<PathBuf> {
    let path = testkit::checkers_dir().join(format!("{folder}/{name}.fmu"));
    if path.is_file() {
        Some(path)
    } else {
        testkit::skip_tool(&format!("the FMI {version} Reference FMU {name}.fmu"));
        None
    }
}
