//! The master's FMI 3.0 reader is as hardened as its FMI 2.0 one: a seeded loop of mutations
//! of real FMI 3.0 descriptions (ours and the Reference FMUs') through the master's own reader
//! (`read::from_bytes`: the data model, then the view with its arrays expanded) never panics;
//! arrays too large to expand are refused before anything is allocated for them; and a hostile
//! FMI 3.0 archive (entries that leave the folder, symbolic links, a huge description, a
//! binary elsewhere than `binaries/x86_64-linux/`) is refused naming what is wrong, leaving
//! nothing behind.

mod common;

use common::built3::{fmu3, reference3};
use common::{Entry, unique_name, unpack_folders_holding, write_zip};
use fmi_master::{Error, Fmu};
use std::io::Read;
use std::path::Path;
use testkit::mutate::{Rng, mutate_xml};

/// Beside the XML snippets every reader gets: what strains the master's view of an FMI 3.0
/// description.
const SNIPPETS: &[&str] = &[
    "<Float64 name=\"x\" valueReference=\"0\"/>",
    "</Float64>",
    "<Dimension start=\"18446744073709551615\"/>",
    "<Dimension start=\"4194305\"/>",
    "<Dimension start=\"0\"/>",
    "<Dimension valueReference=\"1\"/>",
    "<Dimension/>",
    "<Start value=\"0g\"/>",
    "<Alias name=\"q\"/>",
    "valueReference=\"4294967295\"",
    "start=\"99999999999\"",
    "start=\"NaN INF -INF\"",
    "causality=\"structuralParameter\"",
    "<Output valueReference=\"999\"/>",
    "<ContinuousStateDerivative valueReference=\"6\"/>",
    "<EventIndicator valueReference=\"0\"/>",
    "dependencies=\"0 0 0\"",
    "declaredType=\"Nope\"",
    "modelIdentifier=\"../evil\"",
    "fmiVersion=\"2.0\"",
];

/// The description of an FMU.
fn description(path: &Path) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    let mut xml = Vec::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_end(&mut xml)
        .unwrap();
    xml
}

/// The FMI 3.0 descriptions to mutate: ours and the Reference FMUs' that are here.
fn descriptions() -> Vec<(String, Vec<u8>)> {
    let ours = ["RobotArm3", "RbfSmc", "FuzzySmc", "VanDerPol"]
        .into_iter()
        .filter_map(|id| Some((id.to_owned(), description(&fmu3(id)?))));
    let theirs = ["Feedthrough", "StateSpace", "BouncingBall", "Stair"]
        .into_iter()
        .filter_map(|name| Some((name.to_owned(), description(&reference3(name)?))));
    ours.chain(theirs).collect()
}

/// Reads `bytes` with the master's reader inside `catch_unwind`; `true` when it was accepted.
fn read(bytes: &[u8]) -> bool {
    let path = Path::new("/hostile/Mutated.fmu");
    std::panic::catch_unwind(|| fmi_master::read::from_bytes(bytes, path).is_ok()).unwrap_or_else(
        |_| {
            let text = String::from_utf8_lossy(bytes);
            panic!("the reader panicked on:\n{}", &text[..text.len().min(2000)])
        },
    )
}

fn mutation_loop(iterations: usize, seed: u64) -> (usize, usize) {
    let mut tried = 0;
    let mut accepted = 0;
    for (k, (name, xml)) in descriptions().iter().enumerate() {
        assert!(read(xml), "{name}: the real description must be read");
        let mut rng = Rng(seed ^ (k as u64) << 32);
        for _ in 0..iterations {
            tried += 1;
            accepted += read(&mutate_xml(&mut rng, xml, SNIPPETS)) as usize;
        }
    }
    (tried, accepted)
}

#[test]
fn mutated_fmi3_descriptions_never_panic_the_masters_reader() {
    let (tried, accepted) = mutation_loop(300, 0x5eed_0003);
    eprintln!("FMI 3.0 descriptions through the master: {tried} mutations, {accepted} accepted");
}

#[test]
#[ignore = "long: cargo test --release -- --ignored"]
fn mutated_fmi3_descriptions_long() {
    let (tried, accepted) = mutation_loop(20_000, 0x5eed_0004);
    eprintln!("FMI 3.0 descriptions through the master: {tried} mutations, {accepted} accepted");
}

/// A minimal FMI 3.0 description whose one variable `x` has `dimensions` (XML text).
fn with_dimensions(dimensions: &str, extra: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Big" instantiationToken="{{t}}">
  <CoSimulation modelIdentifier="Big"/>
  <ModelVariables>
    {extra}
    <Float64 name="x" valueReference="1" causality="output">{dimensions}</Float64>
  </ModelVariables>
  <ModelStructure><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>"#
    )
}

#[test]
fn arrays_too_large_to_expand_are_refused_before_they_are_allocated() {
    let path = Path::new("/hostile/Big.fmu");
    let refused = |xml: String| match fmi_master::read::from_bytes(xml.as_bytes(), path) {
        Err(e @ Error::ModelDescription { .. }) => e.to_string(),
        other => panic!("accepted or refused otherwise: {other:?}"),
    };
    // 2^64 - 1 elements, 2^32 x 2^32 (overflowing u64), and one more than the bound.
    for dimensions in [
        r#"<Dimension start="18446744073709551615"/>"#.to_owned(),
        r#"<Dimension start="4294967296"/><Dimension start="4294967296"/>"#.to_owned(),
        format!(
            r#"<Dimension start="{}"/>"#,
            fmi_master::describe3::MAX_ELEMENTS + 1
        ),
    ] {
        let message = refused(with_dimensions(&dimensions, ""));
        assert!(message.contains("`x`"), "{message}");
    }
    // A size from a structural parameter's start, too.
    let message = refused(with_dimensions(
        r#"<Dimension valueReference="0"/>"#,
        r#"<UInt64 name="n" valueReference="0" causality="structuralParameter" variability="fixed" start="99999999999"/>"#,
    ));
    assert!(message.contains("elements"), "{message}");
    // Within the bound, an array expands into its elements.
    let (info, _) = fmi_master::read::from_bytes(
        with_dimensions(r#"<Dimension start="2"/><Dimension start="3"/>"#, "").as_bytes(),
        path,
    )
    .unwrap();
    assert_eq!(info.variables.len(), 6);
    assert_eq!(info.variables[5].name, "x[2,3]");
    assert_eq!(info.outputs.len(), 6);
}

#[test]
fn deep_nesting_and_huge_attributes_do_not_crash_the_masters_reader() {
    let Some(path) = fmu3("RobotArm3") else {
        return;
    };
    let xml = String::from_utf8(description(&path)).unwrap();
    let at = xml.find("<ModelVariables>").unwrap() + "<ModelVariables>".len();
    for depth in [1_000, 100_000] {
        let nested = format!(
            "{}{}{}{}",
            &xml[..at],
            "<Float64>".repeat(depth),
            "</Float64>".repeat(depth),
            &xml[at..]
        );
        read(nested.as_bytes());
    }
    let huge = xml.replacen(
        "description=\"",
        &format!("description=\"{}", "x".repeat(8 << 20)),
        1,
    );
    read(huge.as_bytes());
}

/// The FMU at `from` rebuilt at `to`: each entry passed through `edit` (which may rename or
/// drop it), then `extra` entries added.
fn rewrite(
    from: &Path,
    to: &Path,
    edit: impl Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)>,
    extra: &[Entry<'_>],
) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(from).unwrap()).unwrap();
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for k in 0..zip.len() {
        let mut entry = zip.by_index(k).unwrap();
        if entry.is_dir() {
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        files.extend(edit(entry.name(), bytes));
    }
    let mut entries: Vec<Entry<'_>> = files
        .iter()
        .map(|(n, b)| Entry::File(n.as_str(), b.as_slice()))
        .collect();
    entries.extend(extra.iter().map(|e| match e {
        Entry::File(n, b) => Entry::File(n, b),
        Entry::Symlink(n, t) => Entry::Symlink(n, t),
    }));
    write_zip(to, &entries);
}

/// Every entry as it is.
fn same(name: &str, bytes: Vec<u8>) -> Option<(String, Vec<u8>)> {
    Some((name.to_owned(), bytes))
}

/// The description edited by `edit`, every other entry as it is.
fn description_edited(
    edit: impl Fn(Vec<u8>) -> Vec<u8>,
) -> impl Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)> {
    move |name, bytes| {
        let bytes = if name == "modelDescription.xml" {
            edit(bytes)
        } else {
            bytes
        };
        Some((name.to_owned(), bytes))
    }
}

#[test]
fn hostile_fmi3_archives_are_refused_naming_what_is_wrong_and_leave_nothing() {
    let Some(plant) = fmu3("RobotArm3") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let canary = dir.path().join("escaped.txt");
    let marker = unique_name("fmi3-hostile");
    let canary_name = canary.display().to_string();
    let cases: Vec<(&str, Vec<Entry<'_>>)> = vec![
        ("zip slip", vec![Entry::File("../escaped.txt", b"x")]),
        (
            "zip slip inside resources",
            vec![Entry::File("resources/x/../../../escaped.txt", b"x")],
        ),
        ("absolute path", vec![Entry::File(&canary_name, b"x")]),
        (
            "symbolic link",
            vec![Entry::Symlink("resources/link", "/etc")],
        ),
    ];
    for (k, (what, extra)) in cases.iter().enumerate() {
        let sub = dir.path().join(format!("case{k}"));
        std::fs::create_dir(&sub).unwrap();
        let path = sub.join("RobotArm3.fmu");
        let mut all: Vec<Entry<'_>> = vec![Entry::File(&marker, b"marker")];
        all.extend(extra.iter().map(|e| match e {
            Entry::File(n, b) => Entry::File(n, b),
            Entry::Symlink(n, t) => Entry::Symlink(n, t),
        }));
        rewrite(&plant, &path, same, &all);
        let error = Fmu::load(&path).unwrap_err();
        assert!(
            matches!(error, Error::UnsafeEntry { .. }),
            "{what}: {error}"
        );
        assert!(!canary.exists(), "{what}: escaped");
        assert_eq!(std::fs::read_dir(&sub).unwrap().count(), 1, "{what}");
        assert!(
            unpack_folders_holding(&marker).is_empty(),
            "{what}: left behind"
        );
    }

    // The binary where FMI 2.0 puts it: FMI 3.0's platform folder is x86_64-linux.
    let moved = dir.path().join("moved.fmu");
    rewrite(
        &plant,
        &moved,
        |name, bytes| Some((name.replace("x86_64-linux", "linux64"), bytes)),
        &[],
    );
    let error = Fmu::load(&moved).unwrap_err();
    assert!(
        matches!(&error, Error::MissingBinary { path, .. } if path.ends_with("binaries/x86_64-linux/RobotArm3.so")),
        "{error}"
    );

    // A model identifier that is not a C identifier is refused by the description's check.
    let renamed = dir.path().join("renamed.fmu");
    rewrite(
        &plant,
        &renamed,
        description_edited(|bytes| {
            String::from_utf8(bytes)
                .unwrap()
                .replace(
                    "modelIdentifier=\"RobotArm3\"",
                    "modelIdentifier=\"../../lib/x\"",
                )
                .into_bytes()
        }),
        &[],
    );
    let error = Fmu::load(&renamed).unwrap_err();
    assert!(matches!(error, Error::ModelDescription { .. }), "{error}");
    assert!(error.to_string().contains("modelIdentifier"), "{error}");

    // An oversized description: refused as a bomb, then (the ratio lifted) by its size.
    let big = dir.path().join("big.fmu");
    rewrite(
        &plant,
        &big,
        description_edited(|bytes| {
            let mut padded = b"<!--".to_vec();
            padded.resize(20 << 20, b' ');
            padded.extend_from_slice(b"-->");
            padded.extend_from_slice(&bytes);
            padded
        }),
        &[],
    );
    let error = Fmu::load(&big).unwrap_err();
    assert!(matches!(error, Error::CompressionRatio { .. }), "{error}");
    let no_ratio = fmi_master::Limits {
        max_ratio: u64::MAX,
        ..fmi_master::Limits::default()
    };
    let error = Fmu::load_with(&big, no_ratio).unwrap_err();
    assert!(error.to_string().contains("more than the limit"), "{error}");
}
