//! Opening `.fmu` files: hostile archives are refused, the temporary folder goes with its owner.

mod common;

use common::{Entry, build_fmu, unique_name, unpack_folders_holding, write_zip};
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

/// A folder holding `bomb.fmu`, whose entry (named uniquely after `what`, returned) is 64 MiB of
/// zeros: they deflate to about 64 KiB, a ratio near 1000 as in a 1 GiB zip bomb.
fn bomb(what: &str) -> (tempfile::TempDir, std::path::PathBuf, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bomb.fmu");
    let entry = unique_name(what);
    let zeros = vec![0u8; 64 << 20];
    write_zip(
        &path,
        &[
            Entry::File("modelDescription.xml", b"<fmiModelDescription/>"),
            Entry::File(&entry, &zeros),
        ],
    );
    (dir, path, entry)
}

#[test]
fn zip_bomb_is_refused_early_naming_the_entry_and_the_bound_leaving_nothing() {
    let (_dir, path, entry) = bomb("bomb");
    let started = std::time::Instant::now();
    let error = Unpacked::open(&path).unwrap_err();
    let seconds = started.elapsed().as_secs_f64();
    let Error::CompressionRatio {
        entry: refused,
        whole_archive: false,
        max_ratio: 100,
        unpacked,
        ..
    } = &error
    else {
        panic!("not refused for its ratio: {error}");
    };
    assert_eq!(refused, &entry);
    // Stopped within a few MiB of the free first MiB, not after inflating the 64.
    assert!(*unpacked < 8 << 20, "{error}");
    assert!(seconds < 5.0, "took {seconds} s");
    let text = error.to_string();
    for named in ["bomb.fmu", entry.as_str(), "100 times", "Limits::max_ratio"] {
        assert!(text.contains(named), "`{text}` does not name {named}");
    }
    assert_eq!(
        unpack_folders_holding(&entry),
        Vec::<std::path::PathBuf>::new()
    );
    // Through Fmu::load too (the unit's loader uses the same limits).
    assert!(matches!(
        Fmu::load(&path),
        Err(Error::CompressionRatio { .. })
    ));
    assert_eq!(
        unpack_folders_holding(&entry),
        Vec::<std::path::PathBuf>::new()
    );
}

#[test]
fn many_small_entries_that_inflate_like_a_bomb_are_refused_together() {
    // Each entry stays within its free first MiB; together they inflate about 1000 times, and
    // pass the 16 MiB the archive may unpack free of the ratio.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("many.fmu");
    let zeros = vec![0u8; 1 << 20];
    let names: Vec<String> = (0..40).map(|i| format!("resources/zeros{i}.bin")).collect();
    let entries: Vec<Entry<'_>> = names.iter().map(|n| Entry::File(n, &zeros)).collect();
    write_zip(&path, &entries);
    let error = Unpacked::open(&path).unwrap_err();
    assert!(
        matches!(&error, Error::CompressionRatio { whole_archive: true, unpacked, .. }
            if *unpacked < 20 << 20),
        "{error}"
    );
    assert!(
        error.to_string().contains("the archive up to it"),
        "{error}"
    );
}

#[test]
fn ordinary_archives_open_with_the_default_ratio() {
    let dir = tempfile::tempdir().unwrap();
    // A fixture unit, as real FMUs are built.
    let fmu = build_fmu(dir.path(), "Gain", &[]);
    assert!(Fmu::load(&fmu).is_ok());
    // A small entry of zeros (within the free first MiB, ratio ~500) and 8 MiB of table text
    // (compressing like real resources do, a few times).
    let zeros = vec![0u8; 512 << 10];
    let mut table = String::new();
    let mut x: u64 = 1;
    while table.len() < 8 << 20 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        table.push_str(&format!(
            "{:.6},{:.6}\n",
            (x >> 40) as f64 / 1e5,
            (x >> 20 & 0xfffff) as f64 / 1e3
        ));
    }
    let path = dir.path().join("resources.fmu");
    write_zip(
        &path,
        &[
            Entry::File("resources/zeros.bin", &zeros),
            Entry::File("resources/table.csv", table.as_bytes()),
        ],
    );
    let unpacked = Unpacked::open(&path).unwrap();
    let written = std::fs::read(unpacked.root().join("resources/table.csv")).unwrap();
    assert_eq!(written, table.as_bytes());
}

#[test]
fn a_raised_ratio_accepts_the_bomb() {
    let (_dir, path, entry) = bomb("accepted-bomb");
    let limits = Limits {
        max_ratio: 2_000,
        ..Limits::default()
    };
    let unpacked = Unpacked::open_with(&path, limits).unwrap();
    let size = std::fs::metadata(unpacked.root().join(&entry))
        .unwrap()
        .len();
    assert_eq!(size, 64 << 20);
    drop(unpacked);
    assert_eq!(
        unpack_folders_holding(&entry),
        Vec::<std::path::PathBuf>::new()
    );
}
