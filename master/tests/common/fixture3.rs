//! The FMI 3.0 fixture unit of `master/tests/fixtures` built into an `.fmu`, for the master's
//! tests and fmu-build's (which include this file by its path).

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// The fixtures folder (the same path from either crate's manifest).
const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../master/tests/fixtures");

/// The function lists of the master's FMI 3.0 binding, which the stubs complete.
use fmi_master::binding::{FMI3_COMMON_FUNCTIONS, FMI3_CS_FUNCTIONS};

/// One zip entry.
enum Entry<'a> {
    File(&'a str, &'a [u8]),
}

fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    for Entry::File(name, bytes) in entries {
        zip.start_file(*name, options).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

/// The fixture unit `Structural3` (`fixtures/structural3.c`): `n` sizes the output `y`.
pub fn structural3(dir: &Path) -> PathBuf {
    const DEFINED: &[&str] = &[
        "fmi3GetVersion",
        "fmi3InstantiateCoSimulation",
        "fmi3FreeInstance",
        "fmi3EnterConfigurationMode",
        "fmi3ExitConfigurationMode",
        "fmi3SetUInt64",
        "fmi3GetUInt64",
        "fmi3SetFloat64",
        "fmi3GetFloat64",
        "fmi3EnterInitializationMode",
        "fmi3ExitInitializationMode",
        "fmi3Terminate",
        "fmi3DoStep",
    ];
    let stubs: Vec<&str> = [FMI3_COMMON_FUNCTIONS, FMI3_CS_FUNCTIONS]
        .concat()
        .into_iter()
        .filter(|s| !DEFINED.contains(s))
        .collect();
    let stub_source: String = stubs
        .iter()
        .map(|s| format!("int {s}(void) {{ return 0; }}\n"))
        .collect();
    let stub_c = dir.join("stubs.c");
    std::fs::write(&stub_c, stub_source).unwrap();
    let so = dir.join("Structural3.so");
    let status = std::process::Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .args(["-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-o"])
        .arg(&so)
        .arg(format!("{}/structural3.c", FIXTURES))
        .arg(&stub_c)
        .status()
        .expect("a C compiler (cc) is needed for the fixture unit");
    assert!(status.success(), "compiling the Structural3 fixture failed");
    let fmu = dir.join("Structural3.fmu");
    write_zip(
        &fmu,
        &[
            Entry::File(
                "modelDescription.xml",
                &std::fs::read(format!("{}/Structural3.xml", FIXTURES)).unwrap(),
            ),
            Entry::File(
                "binaries/x86_64-linux/Structural3.so",
                &std::fs::read(so).unwrap(),
            ),
        ],
    );
    fmu
}
