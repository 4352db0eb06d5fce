//! The built units (testkit's tokens, FMI 2.0 and FMI 3.0) and the Reference FMUs: the one
//! place the master's tests and fmu-build's ask for them.

#![allow(dead_code)]

use std::path::PathBuf;

/// The built FMI 3.0 unit `id` (testkit's token: `FMU3_DIR`, else `<target>/fmu3`), or
/// `None` after reporting the skip (a failure under the test command).
pub fn fmu3(id: &str) -> Option<PathBuf> {
    testkit::built_units3().map(|built| built.fmu(id))
}

/// The built FMI 3.0 units `ids`, all of them or none.
pub fn fmu3s<const N: usize>(ids: [&str; N]) -> Option<[PathBuf; N]> {
    let built = testkit::built_units3()?;
    Some(ids.map(|id| built.fmu(id)))
}

/// The built FMI 2.0 unit `id` (testkit's token), or `None` after reporting the skip.
pub fn fmu2(id: &str) -> Option<PathBuf> {
    testkit::built_units().map(|built| built.fmu(id))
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
