//! Opening `.fmu` files: hostile archives are refused, the temporary folder goes with its owner.

mod common;

use common::{Entry, build_fmu, write_zip};
use fmi_master::{Error, Fmu, Limits, Unpacked};

fn refused(entries: &[Entry<'_>]) -> Error {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hostile.fmu");
    write_zip(&path, entries);
    Unpacked::open(&path).expect_err("a hostile archive must be refused")
}

#[test]
fn entry_with_parent_component_is_refused() {
    let error = refused(&[Entry::File("../escaped.txt", b"x")]);
    assert!(
        matches!(&error, Error::UnsafeEntry { entry, .. } if entry == "../escaped.txt"),
        "{error}"
    );
    let error = refused(&[Entry::File("resources/../../escaped.txt", b"x")]);
    assert!(matches!(error, Error::UnsafeEntry { .. }), "{error}");
}

#[test]
fn entry_with_absolute_path_is_refused() {
    let error = refused(&[Entry::File("/tmp/fmi-master-absolute.txt", b"x")]);
    assert!(
        matches!(&error, Error::UnsafeEntry { reason, .. } if reason.contains("absolute")),
        "{error}"
    );
    assert!(!std::path::Path::new("/tmp/fmi-master-absolute.txt").exists());
}

#[test]
fn symlink_entry_is_refused() {
    let error = refused(&[
        Entry::File("modelDescription.xml", b"<x/>"),
        Entry::Symlink("resources/link", "/etc/passwd"),
    ]);
    assert!(
        matches!(&error, Error::UnsafeEntry { entry, reason, .. }
            if entry == "resources/link" && reason.contains("symbolic")),
        "{error}"
    );
}

#[test]
fn oversized_entry_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.fmu");
    let big = vec![0u8; 10_000];
    write_zip(&path, &[Entry::File("resources/big.bin", &big)]);
    let limits = Limits {
        max_entry_bytes: 4_096,
        ..Limits::default()
    };
    let error = Unpacked::open_with(&path, limits).unwrap_err();
    assert!(
        matches!(&error, Error::OversizedEntry { entry, limit: 4_096, .. } if entry == "resources/big.bin"),
        "{error}"
    );
    let limits = Limits {
        max_total_bytes: 15_000,
        ..Limits::default()
    };
    write_zip(
        &path,
        &[Entry::File("a.bin", &big), Entry::File("b.bin", &big)],
    );
    let error = Unpacked::open_with(&path, limits).unwrap_err();
    assert!(matches!(error, Error::OversizedArchive { .. }), "{error}");
}

#[test]
fn not_a_zip_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("garbage.fmu");
    std::fs::write(&path, b"this is not a zip").unwrap();
    let error = Fmu::load(&path).unwrap_err();
    assert!(matches!(error, Error::Zip { .. }), "{error}");
    assert!(error.to_string().contains("garbage.fmu"));
}

#[test]
fn missing_model_description_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.fmu");
    write_zip(&path, &[Entry::File("resources/a.txt", b"a")]);
    let error = Fmu::load(&path).unwrap_err();
    assert!(
        matches!(error, Error::MissingModelDescription { .. }),
        "{error}"
    );
}

#[test]
fn malformed_model_description_is_reported_with_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.fmu");
    write_zip(
        &path,
        &[Entry::File(
            "modelDescription.xml",
            b"<fmiModelDescription fmiVersion=\"2.0\"",
        )],
    );
    let error = Fmu::load(&path).unwrap_err();
    assert!(
        matches!(&error, Error::ModelDescription { path: p, .. } if p == &path),
        "{error}"
    );
}

#[test]
fn missing_binary_is_reported_with_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nobinary.fmu");
    let xml = std::fs::read(format!("{}/Gain.xml", common::FIXTURES)).unwrap();
    write_zip(&path, &[Entry::File("modelDescription.xml", &xml)]);
    let error = Fmu::load(&path).unwrap_err();
    assert!(
        matches!(&error, Error::MissingBinary { unit, path } if unit == "Gain" && path.ends_with("binaries/linux64/Gain.so")),
        "{error}"
    );
}

#[test]
fn binary_missing_an_fmi2_function_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fmu(dir.path(), "Gain", &["OMIT_LAST_SYMBOL"]);
    let error = Fmu::load(&fmu).unwrap_err();
    assert!(
        matches!(
            &error,
            Error::MissingSymbol {
                symbol: "fmi2GetStringStatus",
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn temporary_folder_is_removed_on_drop_and_a_folder_is_used_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let fmu_path = build_fmu(dir.path(), "Gain", &[]);
    let unpacked = Unpacked::open(&fmu_path).unwrap();
    let root = unpacked.root().to_owned();
    assert!(root.join("modelDescription.xml").is_file());
    assert!(root.join("binaries/linux64/Gain.so").is_file());
    drop(unpacked);
    assert!(!root.exists(), "{} should be gone", root.display());

    // A loaded Fmu keeps its files for as long as it (or an instance) lives.
    let fmu = Fmu::load(&fmu_path).unwrap();
    let root = fmu.root().to_owned();
    assert!(root.is_dir());
    drop(fmu);
    assert!(!root.exists());

    // An unpacked folder is used as it is, and left alone.
    let folder = dir.path().join("unpacked");
    std::fs::create_dir(&folder).unwrap();
    let unpacked = Unpacked::open(&folder).unwrap();
    assert_eq!(unpacked.root(), std::fs::canonicalize(&folder).unwrap());
    drop(unpacked);
    assert!(folder.is_dir());
}
