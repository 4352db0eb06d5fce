//! The modelDescription.xml reader never panics, whatever text it gets (issue 5): a seeded loop
//! of mutations of the three real descriptions (byte flips, cuts, deleted and duplicated
//! spans, injected markup, deep nesting), each read by `ModelDescription::from_xml` inside
//! `catch_unwind`.

mod reliability_common;

use model_description::ModelDescription;
use reliability_common::Built;
use std::io::Read;
use testkit::mutate::{Rng, mutate_xml};

fn description(built: &Built, model: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(built.fmu(model)).unwrap()).unwrap();
    let mut xml = Vec::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_end(&mut xml)
        .unwrap();
    xml
}

/// Beside the XML snippets every reader gets: what strains a model description.
const SNIPPETS: &[&str] = &[
    "<ScalarVariable>",
    "</ScalarVariable>",
    "<Real/>",
    "valueReference=\"-1\"",
    "valueReference=\"99999999999\"",
    "start=\"NaN\"",
    "start=\"1e999\"",
    "min=\"INF\"",
    "causality=\"nonsense\"",
    "<Unknown index=\"0\"/>",
    "<Unknown index=\"999\"/>",
    "dependencies=\"1 2 x\"",
];

fn mutate(rng: &mut Rng, xml: &[u8]) -> Vec<u8> {
    mutate_xml(rng, xml, SNIPPETS)
}

fn read(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    std::panic::catch_unwind(|| ModelDescription::from_xml(&text).is_ok())
        .unwrap_or_else(|_| panic!("from_xml panicked on:\n{}", &text[..text.len().min(2000)]))
}

fn mutation_loop(built: &Built, iterations: usize, seed: u64) -> (usize, usize) {
    let mut tried = 0;
    let mut parsed = 0;
    for (k, model) in built.units().iter().enumerate() {
        let xml = description(built, model);
        assert!(read(&xml), "{model}: the real description must parse");
        let mut rng = Rng(seed ^ (k as u64) << 32);
        for _ in 0..iterations {
            tried += 1;
            parsed += read(&mutate(&mut rng, &xml)) as usize;
        }
    }
    (tried, parsed)
}

#[test]
fn mutated_descriptions_never_panic_the_reader() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let (tried, parsed) = mutation_loop(&built, 700, 0x0123);
    eprintln!("modelDescription mutations: {tried} tried, {parsed} still parsed");
}

#[test]
fn deep_nesting_and_huge_attributes_do_not_crash_the_reader() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let xml = String::from_utf8(description(&built, "RobotArm3")).unwrap();
    let at = xml.find("<ModelVariables>").unwrap() + "<ModelVariables>".len();
    for depth in [1_000, 100_000] {
        let deep = format!(
            "{}{}{}{}",
            &xml[..at],
            "<a>".repeat(depth),
            "</a>".repeat(depth),
            &xml[at..]
        );
        read(deep.as_bytes());
    }
    let huge = xml.replacen(
        "description=\"",
        &format!("description=\"{}", "x".repeat(8 << 20)),
        1,
    );
    read(huge.as_bytes());
}

#[test]
#[ignore = "long: 50000 mutations per description"]
fn mutated_descriptions_long() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let (tried, parsed) = mutation_loop(&built, 50_000, 0x4567);
    eprintln!("modelDescription mutations: {tried} tried, {parsed} still parsed");
}
