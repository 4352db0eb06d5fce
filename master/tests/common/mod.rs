//! Test scaffolding: builds the two tiny C units of `fixtures/units.c` into `.fmu` files.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

pub mod built3;
pub mod fixture3;

pub const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

/// Compiles `units.c` for `unit` ("Gain" or "Integrator") with extra `defines`, into `out`.
pub fn compile(unit: &str, defines: &[&str], out: &Path) {
    let mut command = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()));
    command.args(["-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-o"]);
    command.arg(out);
    command.arg(format!("{FIXTURES}/units.c"));
    command.arg(format!("-DUNIT_{}", unit.to_uppercase()));
    for define in defines {
        command.arg(format!("-D{define}"));
    }
    command.arg("-lm");
    let status = command
        .status()
        .expect("a C compiler (cc) is needed for the fixture units");
    assert!(status.success(), "compiling the {unit} fixture failed");
}

/// One zip entry of a hand-made archive.
pub enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
}

/// Writes a zip at `path` with `entries`, names taken verbatim.
pub fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for entry in entries {
        match entry {
            Entry::File(name, bytes) => {
                zip.start_file(*name, options).unwrap();
                zip.write_all(bytes).unwrap();
            }
            Entry::Symlink(name, target) => {
                zip.add_symlink(*name, *target, options).unwrap();
            }
        }
    }
    zip.finish().unwrap();
}

/// Builds `<unit>.fmu` in `dir` from the fixture description and a freshly compiled binary.
pub fn build_fmu(dir: &Path, unit: &str, defines: &[&str]) -> PathBuf {
    let so = dir.join(format!("{unit}-{}.so", defines.join("-")));
    compile(unit, defines, &so);
    let binary = std::fs::read(&so).unwrap();
    let xml = std::fs::read(format!("{FIXTURES}/{unit}.xml")).unwrap();
    let fmu = dir.join(format!("{unit}{}.fmu", defines.join("-")));
    let binary_name = format!("binaries/linux64/{unit}.so");
    write_zip(
        &fmu,
        &[
            Entry::File("modelDescription.xml", &xml),
            Entry::File(&binary_name, &binary),
            Entry::File("resources/note.txt", b"resource"),
        ],
    );
    fmu
}

/// A name no other test or process uses, for an entry whose leftovers are looked for.
pub fn unique_name(what: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    format!("resources/{what}-{}-{nanos}.bin", std::process::id())
}

/// The master's unpack folders in the temp dir that hold `entry` (there should be none once
/// the archive was refused or its owner dropped).
pub fn unpack_folders_holding(entry: &str) -> Vec<std::path::PathBuf> {
    std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with("fmi-master-"))
        .map(|e| e.path())
        .filter(|folder| folder.join(entry).exists())
        .collect()
}

/// Run options that keep the units' messages without echoing them to stderr.
pub fn quiet() -> fmi_master::RunOptions {
    fmi_master::RunOptions {
        instance: fmi_master::InstanceOptions {
            debug_logging: false,
            echo_log: false,
        },
        ..fmi_master::RunOptions::default()
    }
}
