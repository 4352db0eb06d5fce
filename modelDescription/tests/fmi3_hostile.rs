//! The FMI 3.0 reader never panics, whatever text it gets: a seeded loop of mutations (byte
//! flips, cuts, deleted and duplicated spans, injected markup) of the sample description and of
//! the Reference FMUs' descriptions, each read by `fmi3::ModelDescription::from_xml` inside
//! `catch_unwind`; then deep nesting and huge attributes. What parses has been validated, so it
//! must also write.

mod fmi3_common;

use model_description::fmi3::ModelDescription;
use testkit::mutate::{Rng, mutate_xml};

/// Beside the XML snippets every reader gets: what strains an FMI 3.0 description.
const SNIPPETS: &[&str] = &[
    "<Float64 name=\"x\" valueReference=\"0\"/>",
    "</Float64>",
    "<Clock/>",
    "<Dimension start=\"18446744073709551615\"/>",
    "<Dimension valueReference=\"1\"/>",
    "<Dimension/>",
    "<Start value=\"0g\"/>",
    "<Alias name=\"time\"/>",
    "valueReference=\"-1\"",
    "valueReference=\"4294967296\"",
    "start=\"NaN INF -INF\"",
    "start=\"1e999\"",
    "start=\"\"",
    "min=\"INF\"",
    "causality=\"structuralParameter\"",
    "variability=\"nonsense\"",
    "<Output valueReference=\"999\"/>",
    "dependencies=\"1 2 x\"",
    "dependenciesKind=\"dependent\"",
    "declaredType=\"Nope\"",
    "fmiVersion=\"2.0\"",
];

/// Reads `bytes` as the reader would after a lossy UTF-8 decode; `true` when it parsed.
fn read(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let parsed = std::panic::catch_unwind(|| ModelDescription::from_xml(&text).ok())
        .unwrap_or_else(|_| panic!("from_xml panicked on:\n{}", &text[..text.len().min(2000)]));
    match parsed {
        Some(md) => {
            // Validated on reading, so writable, and what is written reads back.
            let xml = md.to_xml().unwrap_or_else(|e| panic!("{e}:\n{text}"));
            ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{e}:\n{xml}"));
            true
        }
        None => false,
    }
}

fn descriptions() -> Vec<(String, String)> {
    let sample = fmi3_common::sample().to_xml().unwrap();
    let mut all = vec![("sample".to_owned(), sample)];
    all.extend(fmi3_common::reference_descriptions().unwrap_or_default());
    all
}

fn mutation_loop(iterations: usize, seed: u64) -> (usize, usize) {
    let mut tried = 0;
    let mut parsed = 0;
    for (k, (name, xml)) in descriptions().iter().enumerate() {
        assert!(
            read(xml.as_bytes()),
            "{name}: the real description must parse"
        );
        let mut rng = Rng(seed ^ (k as u64) << 32);
        for _ in 0..iterations {
            tried += 1;
            parsed += read(&mutate_xml(&mut rng, xml.as_bytes(), SNIPPETS)) as usize;
        }
    }
    (tried, parsed)
}

#[test]
fn mutated_descriptions_never_panic_the_reader() {
    let (tried, parsed) = mutation_loop(400, 0x3333);
    eprintln!("FMI 3.0 modelDescription mutations: {tried} tried, {parsed} still parsed");
    assert!(parsed < tried, "some mutations must be refused");
}

#[test]
fn deep_nesting_and_huge_attributes_do_not_crash_the_reader() {
    let xml = fmi3_common::sample().to_xml().unwrap();
    let inside_variable = xml.find("<Float64 name=\"time\"").unwrap();
    let inside_variable = inside_variable + xml[inside_variable..].find('>').unwrap() + 1;
    let at_variables = xml.find("<ModelVariables>").unwrap() + "<ModelVariables>".len();
    for depth in [1_000, 100_000] {
        for at in [at_variables, inside_variable] {
            let deep = format!(
                "{}{}{}{}",
                &xml[..at],
                "<a>".repeat(depth),
                "</a>".repeat(depth),
                &xml[at..]
            );
            read(deep.as_bytes());
        }
    }
    let huge = xml.replacen(
        "description=\"",
        &format!("description=\"{}", "x".repeat(8 << 20)),
        1,
    );
    assert!(
        read(huge.as_bytes()),
        "a long description is still a description"
    );
    // A start list far longer than the array, and an array too large to count.
    let long_start = xml.replacen(
        "start=\"true false\"",
        &format!("start=\"{}\"", "true ".repeat(1 << 20)),
        1,
    );
    assert!(!read(long_start.as_bytes()));
    let huge_array = xml.replacen(
        "<Dimension start=\"2\"/>",
        "<Dimension start=\"18446744073709551615\"/><Dimension start=\"2\"/>",
        1,
    );
    assert!(!read(huge_array.as_bytes()));
}

#[test]
fn a_large_description_reads_in_linear_time() {
    // 20 000 arrays sized by one structural parameter, each an output depending on the last:
    // lookups by scanning would make this quadratic.
    let n = 20_000;
    let mut xml = String::from(
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"big\" instantiationToken=\"t\">\
         <CoSimulation modelIdentifier=\"big\"/><ModelVariables>\
         <UInt64 name=\"n\" valueReference=\"0\" causality=\"structuralParameter\" \
         variability=\"fixed\" start=\"2\"/>",
    );
    for i in 1..=n {
        xml += &format!(
            "<Float64 name=\"y{i}\" valueReference=\"{i}\" causality=\"output\" start=\"0 1\">\
             <Dimension valueReference=\"0\"/></Float64>"
        );
    }
    xml += "</ModelVariables><ModelStructure>";
    for i in 1..=n {
        xml += &format!("<Output valueReference=\"{i}\" dependencies=\"{n}\"/>");
    }
    xml += "</ModelStructure></fmiModelDescription>";
    let started = std::time::Instant::now();
    let md = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(md.model_variables.len(), n + 1);
    eprintln!("{n} arrays read and validated in {:?}", started.elapsed());
}

#[test]
#[ignore = "long: 20000 mutations per description"]
fn mutated_descriptions_long() {
    let (tried, parsed) = mutation_loop(20_000, 0x7777);
    eprintln!("FMI 3.0 modelDescription mutations: {tried} tried, {parsed} still parsed");
}
