//! Hostile `.ssp` files (issue 17): each is refused quickly with a message that names the file
//! and the element (archive entry, component, connection, parameter), and leaves no unpack
//! folder behind. The archives are made by hand from the fixture units of `fixtures/units.c` and
//! the SSD our writer makes of them, edited.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use common::{Entry, FIXTURES, unique_name, unpack_folders_holding, write_zip};
use fmi_master::ssp::{self, SspExperiment};
use fmi_master::{Error, Fmu, System};
use testkit::mutate::{Rng, mutate_xml};

/// The fixture units' files and the SSD of a system of them: `ctrl` (Gain: parameters `k`, the
/// enumeration `mode`; input `u`, output `y`) and `plant` (Integrator: parameters `x0`,
/// `fail_at`; input `u`, output `x`), wired `plant.x -> ctrl.u` and `ctrl.y -> plant.u`, with
/// `ctrl.k` and `ctrl.mode` bound.
struct Fixture {
    gain_binary: Vec<u8>,
    integrator_binary: Vec<u8>,
    ssd: String,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut system = System::new("loop");
        let mut binaries = Vec::new();
        for (instance, unit) in [("ctrl", "Gain"), ("plant", "Integrator")] {
            let fmu = common::build_fmu(dir.path(), unit, &[]);
            system
                .add_instance(instance, Fmu::load(&fmu).unwrap())
                .unwrap();
            let so = dir.path().join(format!("{unit}-.so"));
            binaries.push(std::fs::read(so).unwrap());
        }
        system.connect("plant.x", "ctrl.u").unwrap();
        system.connect("ctrl.y", "plant.u").unwrap();
        system.set_parameter("ctrl.k", "0.5").unwrap();
        system.set_parameter("ctrl.mode", "negated").unwrap();
        let experiment = SspExperiment {
            start_time: Some(0.0),
            stop_time: Some(1.0),
            step_size: Some(0.1),
        };
        let ssd = ssp::system_structure(&system, experiment).unwrap();
        let integrator_binary = binaries.pop().unwrap();
        Fixture {
            gain_binary: binaries.pop().unwrap(),
            integrator_binary,
            ssd,
        }
    })
}

fn description(unit: &str) -> String {
    std::fs::read_to_string(format!("{FIXTURES}/{unit}.xml")).unwrap()
}

/// One hostile `.ssp` in its own folder. Every archive in it, the `.ssp` and each unit's
/// `.fmu`, holds the entry `marker` (`resources/hostile-...`), so that any unpack folder left
/// behind is found.
struct Hostile {
    dir: tempfile::TempDir,
    marker: String,
}

impl Hostile {
    fn new(case: &str) -> Self {
        Self {
            dir: tempfile::tempdir().unwrap(),
            marker: unique_name(&format!("hostile-{case}")),
        }
    }

    /// The bytes of a unit's `.fmu` with the fixture binary and `xml` as its description.
    fn fmu(&self, unit: &str, xml: &str) -> Vec<u8> {
        let binary = match unit {
            "Gain" => &fixture().gain_binary,
            _ => &fixture().integrator_binary,
        };
        let path = self.dir.path().join(format!("{unit}.fmu"));
        let binary_name = format!("binaries/linux64/{unit}.so");
        let marker = &self.marker;
        write_zip(
            &path,
            &[
                Entry::File("modelDescription.xml", xml.as_bytes()),
                Entry::File(&binary_name, binary),
                Entry::File(marker, b"marker"),
            ],
        );
        std::fs::read(path).unwrap()
    }

    /// Writes `hostile.ssp`: the marker, `extra` entries, then the SSD (if given) and both units.
    fn ssp_with(&self, ssd: Option<&[u8]>, extra: &[Entry<'_>]) -> PathBuf {
        let gain = self.fmu("Gain", &description("Gain"));
        let integrator = self.fmu("Integrator", &description("Integrator"));
        self.pack(ssd, extra, &gain, &integrator)
    }

    fn pack(
        &self,
        ssd: Option<&[u8]>,
        extra: &[Entry<'_>],
        gain: &[u8],
        integrator: &[u8],
    ) -> PathBuf {
        let path = self.dir.path().join("hostile.ssp");
        let marker = &self.marker;
        let mut entries = vec![Entry::File(marker, b"marker")];
        entries.extend(extra.iter().map(|e| match e {
            Entry::File(name, bytes) => Entry::File(name, bytes),
            Entry::Symlink(name, target) => Entry::Symlink(name, target),
        }));
        if let Some(ssd) = ssd {
            entries.push(Entry::File("SystemStructure.ssd", ssd));
        }
        entries.push(Entry::File("resources/Gain.fmu", gain));
        entries.push(Entry::File("resources/Integrator.fmu", integrator));
        write_zip(&path, &entries);
        path
    }

    fn ssp(&self, ssd: &str) -> PathBuf {
        self.ssp_with(Some(ssd.as_bytes()), &[])
    }

    /// Reads `path`, which must be refused within a few seconds with a message naming the
    /// file and each of `named`, leaving no unpack folder behind; returns the error.
    fn refused(&self, path: &Path, named: &[&str]) -> Error {
        let started = Instant::now();
        let error = ssp::read(path).expect_err("a hostile SSP must be refused");
        let took = started.elapsed();
        let text = error.to_string();
        assert!(took < Duration::from_secs(5), "took {took:?}: {text}");
        assert!(
            text.contains(&path.display().to_string()),
            "`{text}` does not name the file"
        );
        for name in named {
            assert!(text.contains(name), "`{text}` does not name {name}");
        }
        assert_eq!(
            unpack_folders_holding(&self.marker),
            Vec::<PathBuf>::new(),
            "left behind after: {text}"
        );
        eprintln!("refused: {text}");
        error
    }
}

/// `ssd` with the first `from` after the `anchors` (each found after the one before) replaced
/// by `to`.
fn edit_after(ssd: &str, anchors: &[&str], from: &str, to: &str) -> String {
    let mut at = 0;
    for anchor in anchors.iter().chain([&from]) {
        at += ssd[at..]
            .find(anchor)
            .unwrap_or_else(|| panic!("no {anchor}"));
    }
    let offset = at;
    format!("{}{to}{}", &ssd[..offset], &ssd[offset + from.len()..])
}

/// `ssd` with `from` (which must be there) replaced by `to`.
fn edit(ssd: &str, from: &str, to: &str) -> String {
    assert!(ssd.contains(from), "no {from} in\n{ssd}");
    ssd.replace(from, to)
}

const CTRL: &str = "<ssd:Component name=\"ctrl\"";
const PLANT: &str = "<ssd:Component name=\"plant\"";
const WIRE: &str =
    "startElement=\"ctrl\" startConnector=\"y\" endElement=\"plant\" endConnector=\"u\"";
const K_PARAMETER: &str = "<ssv:Parameter name=\"k\">";
const K_VALUE: &str = "<ssv:Real value=\"0.5\"/>";
const MODE_VALUE: &str = "<ssv:Integer value=\"2\"/>";

#[test]
fn the_unedited_fixture_ssp_is_read() {
    let hostile = Hostile::new("valid");
    let read = ssp::read(&hostile.ssp(&fixture().ssd)).unwrap();
    assert_eq!(read.system.connections().len(), 2);
    assert_eq!(read.system.parameters().len(), 2);
}

#[test]
fn zip_slip_and_symlink_entries_are_refused_naming_the_entry() {
    for (case, entry) in [("parent", "../../"), ("resources", "resources/../../")] {
        let hostile = Hostile::new(case);
        let file_name = hostile.marker.strip_prefix("resources/").unwrap();
        let escaped = format!("{entry}{file_name}");
        let path = hostile.ssp_with(
            Some(fixture().ssd.as_bytes()),
            &[Entry::File(&escaped, b"escaped")],
        );
        let error = hostile.refused(&path, &[&format!("entry `{escaped}`"), "`..`"]);
        assert!(matches!(error, Error::UnsafeEntry { .. }), "{error}");
        // Nothing was written where the entry points, from the temp dir (`../../`: its parent).
        let temp = std::env::temp_dir();
        for place in [temp.join(file_name), temp.join("..").join(file_name)] {
            assert!(!place.exists(), "{} was written", place.display());
        }
    }
    for (case, target) in [("link-out", "/etc/passwd"), ("link-in", "Integrator.fmu")] {
        let hostile = Hostile::new(case);
        let path = hostile.ssp_with(
            Some(fixture().ssd.as_bytes()),
            &[Entry::Symlink("resources/Linked.fmu", target)],
        );
        let error = hostile.refused(&path, &["entry `resources/Linked.fmu`", "symbolic link"]);
        assert!(matches!(error, Error::UnsafeEntry { .. }), "{error}");
    }
}

#[test]
fn component_sources_outside_the_archive_are_refused() {
    for (source, why) in [
        ("../Gain.fmu", "`..`"),
        ("resources/../../Gain.fmu", "`..`"),
        ("/etc/Gain.fmu", "absolute path"),
        ("C:/units/Gain.fmu", "absolute path"),
        ("http://host/Gain.fmu", "scheme `http:`"),
        ("file:///tmp/Gain.fmu", "scheme `file:`"),
        ("file:resources/Gain.fmu", "scheme `file:`"),
        ("%2e%2e/Gain.fmu", "`..`"),
        ("resources/Gain.fmu#x", "fragment"),
    ] {
        let hostile = Hostile::new("source");
        let ssd = edit(&fixture().ssd, "resources/Gain.fmu", source);
        let path = hostile.ssp(&ssd);
        let error = hostile.refused(&path, &["component `ctrl`", &format!("`{source}`"), why]);
        assert!(matches!(error, Error::Ssp { .. }), "{error}");
    }
    // A relative reference into the archive is served, percent-encoded or with `./` too.
    for source in ["./resources/Gain.fmu", "resources/%47ain.fmu"] {
        let hostile = Hostile::new("served");
        let ssd = edit(&fixture().ssd, "resources/Gain.fmu", source);
        assert!(ssp::read(&hostile.ssp(&ssd)).is_ok(), "{source}");
    }
}

#[test]
fn a_component_whose_fmu_is_not_in_the_archive_is_refused() {
    for (source, why) in [
        ("resources/Missing.fmu", "no file"),
        ("resources", "folder"),
    ] {
        let hostile = Hostile::new("missing");
        let ssd = edit(&fixture().ssd, "resources/Gain.fmu", source);
        let path = hostile.ssp(&ssd);
        hostile.refused(&path, &["component `ctrl`", &format!("`{source}`"), why]);
    }
    // The entry is there but is no FMU.
    let hostile = Hostile::new("not-a-zip");
    let integrator = hostile.fmu("Integrator", &description("Integrator"));
    let path = hostile.pack(Some(fixture().ssd.as_bytes()), &[], b"no zip", &integrator);
    hostile.refused(
        &path,
        &["component `ctrl`", "Gain.fmu", "not a readable zip"],
    );
}

#[test]
fn bad_connections_are_refused_naming_the_connection() {
    let wire = |from: &str, to: &str| {
        let (start, start_connector) = from.split_once('.').unwrap();
        let (end, end_connector) = to.split_once('.').unwrap();
        edit(
            &fixture().ssd,
            WIRE,
            &format!(
                "startElement=\"{start}\" startConnector=\"{start_connector}\" \
                 endElement=\"{end}\" endConnector=\"{end_connector}\""
            ),
        )
    };
    for (from, to, why) in [
        ("ghost.y", "plant.u", "no instance named `ghost`"),
        ("ctrl.y", "plant.nope", "no variable named `nope`"),
        ("ctrl.k", "plant.u", "not output"),
        ("plant.x", "ctrl.y", "not input"),
    ] {
        let hostile = Hostile::new("connection");
        let path = hostile.ssp(&wire(from, to));
        hostile.refused(&path, &[&format!("connection `{from} -> {to}`"), why]);
    }

    // Real to Boolean: the plant's input is a Boolean, in its description and its connector.
    let hostile = Hostile::new("types");
    let xml = edit(
        &description("Integrator"),
        "variability=\"continuous\" description=\"derivative\"><Real start=\"0\"/>",
        "variability=\"discrete\" description=\"derivative\"><Boolean start=\"false\"/>",
    );
    let gain = hostile.fmu("Gain", &description("Gain"));
    let integrator = hostile.fmu("Integrator", &xml);
    let ssd = edit_after(
        &fixture().ssd,
        &[PLANT, "<ssd:Connector name=\"u\""],
        "<ssc:Real/>",
        "<ssc:Boolean/>",
    );
    let path = hostile.pack(Some(ssd.as_bytes()), &[], &gain, &integrator);
    hostile.refused(
        &path,
        &[
            "connection `ctrl.y -> plant.u`",
            "Real output cannot drive a Boolean input",
        ],
    );

    // A connector the SSD types otherwise than the unit's variable.
    let hostile = Hostile::new("connector-type");
    let ssd = edit_after(&fixture().ssd, &[CTRL], "<ssc:Real/>", "<ssc:Boolean/>");
    let path = hostile.ssp(&ssd);
    hostile.refused(
        &path,
        &["component `ctrl`", "connector `k`", "Boolean", "Real"],
    );

    // A connector of the system itself.
    let hostile = Hostile::new("system-connector");
    let ssd = edit(&fixture().ssd, "startElement=\"ctrl\" ", "");
    let path = hostile.ssp(&ssd);
    hostile.refused(&path, &["connection `y -> plant.u`", "not supported"]);
}

#[test]
fn bad_parameter_bindings_are_refused_naming_the_parameter() {
    for (from, to, named, why) in [
        (
            K_PARAMETER,
            "<ssv:Parameter name=\"nope\">",
            "parameter `nope`",
            "no variable named `nope`",
        ),
        (
            K_VALUE,
            "<ssv:Real value=\"abc\"/>",
            "parameter `k`",
            "not a real number",
        ),
        (
            K_VALUE,
            "<ssv:Boolean value=\"1\"/>",
            "parameter `k`",
            "Boolean",
        ),
        (
            K_VALUE,
            "<ssv:Integer value=\"1\"/>",
            "parameter `k`",
            "Integer",
        ),
        (
            K_VALUE,
            "<ssv:Binary value=\"00\"/>",
            "parameter `k`",
            "ssv:Binary",
        ),
        (K_VALUE, "", "parameter `k`", "has 0 values"),
        (
            MODE_VALUE,
            "<ssv:Integer value=\"7\"/>",
            "parameter `mode`",
            "not an item",
        ),
        (
            MODE_VALUE,
            "<ssv:Enumeration value=\"bogus\"/>",
            "parameter `mode`",
            "not an item",
        ),
        (
            MODE_VALUE,
            "<ssv:Real value=\"2\"/>",
            "parameter `mode`",
            "Real",
        ),
    ] {
        let hostile = Hostile::new("parameter");
        let path = hostile.ssp(&edit(&fixture().ssd, from, to));
        hostile.refused(&path, &["component `ctrl`", named, why]);
    }
    // A calculated or constant variable cannot be bound.
    let hostile = Hostile::new("output");
    let path = hostile.ssp(&edit(
        &fixture().ssd,
        K_PARAMETER,
        "<ssv:Parameter name=\"y\">",
    ));
    hostile.refused(
        &path,
        &["component `ctrl`", "parameter `y`", "cannot be set"],
    );
}

#[test]
fn malformed_ssds_are_refused_saying_what_is_wrong() {
    let ssd = &fixture().ssd;
    let cut = &ssd[..ssd.len() / 2];
    let root = edit(
        ssd,
        "<ssd:SystemStructureDescription ",
        "<fmiModelDescription ",
    )
    .replace(
        "</ssd:SystemStructureDescription>",
        "</fmiModelDescription>",
    );
    // `é` in ISO 8859-1: one byte that is no UTF-8.
    let latin1: Vec<u8> = edit(ssd, "name=\"loop\"", "name=\"l@\"")
        .bytes()
        .map(|b| if b == b'@' { 0xe9 } else { b })
        .collect();
    // What the SSD holds as a document is refused naming it; an element, naming the element.
    const SSD: &str = "SystemStructure.ssd";
    let cases: Vec<(Vec<u8>, Vec<&str>)> = vec![
        (b"this is not XML".to_vec(), vec!["no element", SSD]),
        (b"".to_vec(), vec!["no element", SSD]),
        (cut.as_bytes().to_vec(), vec!["not well-formed", SSD]),
        (
            ssd.replacen("<ssd:Elements>", "<ssd:Elements><x>", 1)
                .into_bytes(),
            vec!["not well-formed", SSD],
        ),
        (
            root.into_bytes(),
            vec!["<fmiModelDescription>", "SystemStructureDescription", SSD],
        ),
        (
            b"\xff\xfe<\0s\0s\0d\0:\0".to_vec(),
            vec!["not UTF-8", "UTF-16", SSD],
        ),
        (latin1, vec!["not UTF-8", "at byte", SSD]),
        (
            edit(ssd, " source=\"resources/Gain.fmu\"", "").into_bytes(),
            vec!["component `ctrl`", "`source`"],
        ),
        (
            edit(ssd, " name=\"ctrl\"", "").into_bytes(),
            vec!["component 1", "`name`"],
        ),
        (
            edit(
                ssd,
                " endConnector=\"u\"/>\n    </ssd:Connections>",
                "/>\n    </ssd:Connections>",
            )
            .into_bytes(),
            vec!["connection 2", "`endConnector`"],
        ),
        (
            edit(
                ssd,
                "<ssd:Connector name=\"k\" kind=\"parameter\">",
                "<ssd:Connector kind=\"parameter\">",
            )
            .into_bytes(),
            vec!["component `ctrl`", "connector 1", "`name`"],
        ),
        (
            edit(ssd, K_PARAMETER, "<ssv:Parameter>").into_bytes(),
            vec!["component `ctrl`", "parameter 1", "`name`"],
        ),
        (
            edit(ssd, K_VALUE, "<ssv:Real/>").into_bytes(),
            vec!["parameter `k`", "`value`"],
        ),
        (
            edit(ssd, "version=\"1.0\" name=\"loop\">", "name=\"loop\">").into_bytes(),
            vec!["`version`", SSD],
        ),
        (
            edit(ssd, "<ssd:System name=\"loop\">", "<ssd:System>").into_bytes(),
            vec!["ssd:System", "`name`", SSD],
        ),
        (
            edit(
                ssd,
                "<ssd:System name=\"loop\">",
                "<ssd:Systems name=\"loop\">",
            )
            .replace("</ssd:System>", "</ssd:Systems>")
            .into_bytes(),
            vec!["ssd:System", SSD],
        ),
    ];
    for (bytes, named) in cases {
        let hostile = Hostile::new("malformed");
        let path = hostile.ssp_with(Some(&bytes), &[]);
        hostile.refused(&path, &named);
    }
    // No SSD at all.
    let hostile = Hostile::new("no-ssd");
    let path = hostile.ssp_with(None, &[]);
    hostile.refused(&path, &["no SystemStructure.ssd"]);
}

/// The fixture system as OMSimulator's `oms_export` writes an SSD: attributes one a line,
/// `ssd:ConnectorGeometry` beside each connector's type, its vendor annotations (with
/// attributes we do not read), and elements of the standard we ignore (geometry, units,
/// annotations of other tools).
const OMS_SHAPED: &str = include_str!("fixtures/omsimulator-shaped.ssd");

#[test]
fn an_ssd_shaped_like_omsimulator_export_is_read_ignoring_what_we_do_not_use() {
    let hostile = Hostile::new("omsimulator");
    let path = hostile.ssp(OMS_SHAPED);
    let read = ssp::read(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read.system.name, "root");
    assert_eq!(
        read.experiment,
        SspExperiment {
            start_time: Some(0.0),
            stop_time: Some(1.0),
            step_size: Some(0.1),
        }
    );
    let wired: Vec<String> = read
        .system
        .connections()
        .iter()
        .map(|c| format!("{} -> {}", c.from, c.to))
        .collect();
    assert_eq!(wired, ["plant.x -> ctrl.u", "ctrl.y -> plant.u"]);
    let bound: Vec<String> = read
        .system
        .parameters()
        .iter()
        .map(|p| format!("{}={}", p.target, p.value))
        .collect();
    assert_eq!(bound, ["ctrl.k=0.5", "ctrl.mode=2"]);
    // With a UTF-8 byte-order mark too.
    let hostile = Hostile::new("bom");
    let path = hostile.ssp(&format!("\u{feff}{OMS_SHAPED}"));
    assert!(ssp::read(&path).is_ok());
}

// ---------------------------------------------------------------------------------------------
// Fuzz: seeded mutations of the fixture system's SSD never panic the reader
// ---------------------------------------------------------------------------------------------

/// Beside the XML snippets every reader gets: what strains an SSD.
const SNIPPETS: &[&str] = &[
    "<ssd:System name=\"nested\"/>",
    "<ssd:Component name=\"extra\" source=\"resources/Gain.fmu\"/>",
    "<ssd:Component name=\"ctrl\" source=\"resources/Integrator.fmu\"/>",
    "<ssd:Connection startElement=\"ctrl\" startConnector=\"y\" endElement=\"plant\" \
     endConnector=\"u\"/>",
    "<ssd:Connection startConnector=\"y\" endConnector=\"u\"/>",
    "<ssd:Connector name=\"zz\" kind=\"input\"><ssc:Real/><ssc:Integer/></ssd:Connector>",
    "<ssd:ConnectorGeometry x=\"0\" y=\"0\"/>",
    "<ssd:Annotations><ssc:Annotation type=\"x\"><y/></ssc:Annotation></ssd:Annotations>",
    "<ssc:Binary/>",
    "<ssv:Binary value=\"00\"/>",
    "<ssv:Enumeration value=\"plain\"/>",
    "<ssv:Boolean value=\"true\"/>",
    "source=\"../Gain.fmu\"",
    "source=\"/etc/passwd\"",
    "source=\"http://host/Gain.fmu\"",
    "source=\"resources\"",
    "source=\"SystemStructure.ssd\"",
    "source=\"%2e%2e/x.fmu\"",
    "prefix=\"ctrl.\"",
    "value=\"NaN\"",
    "value=\"1e999\"",
    "stepSize=\"0\"",
    "stepSize=\"-1e-300\"",
    "startTime=\"INF\"",
    "type=\"application/x-ssp-package\"",
];

/// Reads `bytes` as the SSD of the unpacked SSP `folder`, inside `catch_unwind`: a refusal must
/// say something and name the folder. Returns whether the SSD was read.
fn read_ssd_bytes(folder: &Path, bytes: &[u8]) -> bool {
    std::fs::write(folder.join("SystemStructure.ssd"), bytes).unwrap();
    let outcome = std::panic::catch_unwind(|| ssp::read(folder).map(drop));
    let shown = || String::from_utf8_lossy(&bytes[..bytes.len().min(2000)]).into_owned();
    match outcome {
        Err(_) => panic!("ssp::read panicked on:\n{}", shown()),
        Ok(Ok(())) => true,
        Ok(Err(error)) => {
            let text = error.to_string();
            assert!(
                !text.trim().is_empty() && text.contains(&folder.display().to_string()),
                "`{text}` is empty or does not name {}, for:\n{}",
                folder.display(),
                shown()
            );
            false
        }
    }
}

/// An unpacked SSP of the fixture units, whose SSD each read rewrites.
fn fuzz_folder(hostile: &Hostile) -> PathBuf {
    let folder = hostile.dir.path().join("unpacked");
    std::fs::create_dir_all(folder.join("resources")).unwrap();
    for unit in ["Gain", "Integrator"] {
        let fmu = hostile.fmu(unit, &description(unit));
        std::fs::write(folder.join(format!("resources/{unit}.fmu")), fmu).unwrap();
    }
    folder
}

fn mutation_loop(iterations: usize, seed: u64) -> (usize, usize) {
    let hostile = Hostile::new("fuzz");
    let folder = fuzz_folder(&hostile);
    let ssd = fixture().ssd.as_bytes();
    assert!(read_ssd_bytes(&folder, ssd), "the real SSD must read");
    let mut rng = Rng(seed);
    let mut read = 0;
    for _ in 0..iterations {
        read += usize::from(read_ssd_bytes(
            &folder,
            &mutate_xml(&mut rng, ssd, SNIPPETS),
        ));
    }
    assert_eq!(
        unpack_folders_holding(&hostile.marker),
        Vec::<PathBuf>::new()
    );
    (iterations, read)
}

#[test]
fn mutated_ssds_never_panic_the_reader() {
    let started = Instant::now();
    let (tried, read) = mutation_loop(1_000, 0x55D_0001);
    eprintln!(
        "SSD mutations: {tried} tried, {read} still read, in {:?}",
        started.elapsed()
    );
}

#[test]
fn deep_nesting_and_huge_attributes_in_an_ssd_do_not_crash_the_reader() {
    let hostile = Hostile::new("deep");
    let folder = fuzz_folder(&hostile);
    let ssd = &fixture().ssd;
    // Inside elements the reader ignores and inside ones it reads.
    for anchor in [
        "<ssd:Elements>",
        "<ssd:Connector name=\"u\" kind=\"input\">",
        "<ssv:Parameter name=\"k\">",
    ] {
        let at = ssd.find(anchor).unwrap() + anchor.len();
        for depth in [1_000, 100_000] {
            let deep = format!(
                "{}{}{}{}",
                &ssd[..at],
                "<a>".repeat(depth),
                "</a>".repeat(depth),
                &ssd[at..]
            );
            read_ssd_bytes(&folder, deep.as_bytes());
        }
    }
    let huge = ssd.replacen(
        "name=\"loop\"",
        &format!("name=\"{}\"", "x".repeat(8 << 20)),
        1,
    );
    read_ssd_bytes(&folder, huge.as_bytes());
}

#[test]
#[ignore = "long: 50000 mutations of the SSD"]
fn mutated_ssds_long() {
    let (tried, read) = mutation_loop(50_000, 0x55D_0002);
    eprintln!("SSD mutations: {tried} tried, {read} still read");
}
