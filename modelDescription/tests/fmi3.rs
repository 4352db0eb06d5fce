//! The FMI 3.0 model: a description using every element the writer writes survives a write
//! and a read unchanged, byte for byte on the second write, and validates against the FMI
//! 3.0.2 schema; the lookups a master and a runtime use; and what the reader refuses.

mod fmi3_common;

use fmi3_common::{float64, integer, sample, schema};
use model_description::Error;
use model_description::fmi3::*;

/// A sample with its `f64::NAN` start replaced: NaN != NaN, so equality needs a number.
fn comparable() -> ModelDescription {
    let mut md = sample();
    let k = md
        .model_variables
        .iter_mut()
        .find(|v| v.name == "k")
        .unwrap();
    let VariableKind::Float64(f) = &mut k.kind else {
        unreachable!()
    };
    f.start = Some(vec![-0.0]);
    md
}

#[test]
fn write_then_read_gives_the_same_description() {
    let md = comparable();
    let xml = md.to_xml().unwrap();
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md, "{xml}");
    assert_eq!(
        back.to_xml().unwrap(),
        xml,
        "a second write gives the same bytes"
    );
    // With the NaN: equal text, as the model cannot compare.
    let with_nan = sample().to_xml().unwrap();
    assert_eq!(
        ModelDescription::from_xml(&with_nan)
            .unwrap()
            .to_xml()
            .unwrap(),
        with_nan
    );
}

#[test]
fn written_xml_keeps_the_order_and_the_xsd_spellings() {
    let xml = sample().to_xml().unwrap();
    assert!(
        xml.starts_with(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"3.0\" "
        ),
        "{xml}"
    );
    // Variables in the order given, whatever their types.
    let mut at = 0;
    for v in &sample().model_variables {
        let tag = format!("<{} name=\"{}\"", v.variable_type(), v.name);
        let found = xml[at..]
            .find(&tag)
            .unwrap_or_else(|| panic!("{tag} in order"));
        at += found;
    }
    for expected in [
        "\n  <ModelExchange modelIdentifier=\"Sample\" ",
        "\n    <Float64Type name=\"Angle\" ",
        "<ClockType name=\"Tick\" ",
        "start=\"0.30000000000000004 -2.5e-300 INF\"",
        "min=\"-INF\"",
        "nominal=\"1e30\"",
        "start=\"0.1\"",
        "start=\"NaN\"",
        "start=\"-100\"",
        "start=\"18446744073709551615\"",
        "start=\"-9223372036854775808\"",
        "start=\"true false\"",
        "<Start value=\"a &lt;b&gt; &amp; 'c'\"/>",
        "<Start value=\"\"/>",
        "<Start value=\"00ff6162\"/>",
        "<Dimension start=\"2\"/>",
        "<Dimension valueReference=\"1\"/>",
        "<Alias name=\"y_deg\" description=\"y in degrees\" displayUnit=\"deg\"/>",
        "<DisplayUnit name=\"Hz\" inverse=\"true\"/>",
        "clocks=\"18\"",
        "intervalVariability=\"fixed\"",
        "causality=\"structuralParameter\"",
        "dependencies=\"\"",
        "dependenciesKind=\"dependent fixed\"",
        "<ClockedState valueReference=\"23\"/>",
        "<EventIndicator valueReference=\"22\" dependencies=\"19\"/>",
        "&lt;&amp;&gt;",
    ] {
        assert!(xml.contains(expected), "{expected} in {xml}");
    }
    for forbidden in [
        "\"inf\"",
        "\"-inf\"",
        "offset=\"0\"",
        "factor=\"1\"",
        "xmlns:xsi",
    ] {
        assert!(!xml.contains(forbidden), "{forbidden} in {xml}");
    }
}

#[test]
fn written_xml_validates_against_the_fmi3_schema() {
    let Some(schema) = schema() else { return };
    let xml = sample().to_xml().unwrap();
    if let Err(e) = model_description::xsd::validate_xml_against(&xml, &schema) {
        panic!("{e}\n{xml}");
    }
}

#[test]
fn schema_check_rejects_an_invalid_description() {
    let Some(schema) = schema() else { return };
    // Proves the validation is real: an unknown causality must fail.
    let xml =
        sample()
            .to_xml()
            .unwrap()
            .replacen("causality=\"input\"", "causality=\"sideways\"", 1);
    let err = model_description::xsd::validate_xml_against(&xml, &schema)
        .unwrap_err()
        .to_string();
    assert!(err.contains("sideways"), "{err}");
}

#[test]
fn lookups_resolve_names_references_arrays_and_structure() {
    let md = sample();
    assert_eq!(md.model_identifier(), Some("Sample"));
    assert!(md.has_model_exchange() && md.has_co_simulation() && md.has_scheduled_execution());
    let y = md.variable("y").unwrap();
    assert_eq!(md.variable("y_deg"), Some(y), "an alias names its variable");
    assert_eq!(md.variable_by_reference(4), Some(y));
    assert_eq!(md.variable_by_reference(99), None);
    assert_eq!(md.unit_of(y), Some("rad"), "from the declared type");
    assert_eq!(md.unit_of(md.variable("k").unwrap()), Some("N.m"));
    assert_eq!(md.unit_of(md.variable("i8").unwrap()), None);

    assert_eq!(
        md.dimension_sizes(md.variable("M").unwrap()).unwrap(),
        [2, 3]
    );
    assert_eq!(md.element_count(md.variable("M").unwrap()).unwrap(), 6);
    assert_eq!(md.element_count(y).unwrap(), 3);
    assert_eq!(md.element_count(md.variable("k").unwrap()).unwrap(), 1);
    assert!(!md.variable("k").unwrap().is_array());

    let mode = md.variable("mode").unwrap();
    assert_eq!(mode.variable_type(), VariableType::Enumeration);
    assert_eq!(mode.variable_type().exchanged_as(), VariableType::Int64);
    assert_eq!(mode.effective_variability(), Variability::Tunable);
    assert_eq!(
        md.variable("i8").unwrap().effective_variability(),
        Variability::Discrete
    );
    assert_eq!(y.effective_variability(), Variability::Continuous);

    let outputs = md.outputs().unwrap();
    let names: Vec<_> = outputs
        .iter()
        .map(|o| (o.variable.name.as_str(), o.dependency_names()))
        .collect();
    assert_eq!(names, [("y", Some(vec!["u"])), ("sampled", Some(vec![]))]);
    assert_eq!(outputs[0].kinds, Some(&[DependencyKind::Dependent][..]));
    let initial = md
        .dependencies(&md.model_structure.initial_unknowns[1])
        .unwrap();
    assert_eq!(initial.variable.name, "der(x)");
    assert_eq!(
        initial.depends_on, None,
        "absent: may depend on every known"
    );

    assert_eq!(fmi3_common::names(&md.continuous_states().unwrap()), ["x"]);
    assert_eq!(md.number_of_continuous_states().unwrap(), 1);
    assert_eq!(md.number_of_event_indicators().unwrap(), 1);
    match &md.type_definition("Mode").unwrap().kind {
        TypeKind::Enumeration(e) => assert_eq!(e.items[1].name, "sat"),
        other => panic!("{other:?}"),
    }
    assert!(md.unit("s").unwrap().display_units[0].inverse);
}

#[test]
fn arrays_take_their_size_from_a_structural_parameter() {
    let mut md = sample();
    let n = md
        .model_variables
        .iter_mut()
        .find(|v| v.name == "n")
        .unwrap();
    n.kind = VariableKind::UInt64(integer(5));
    let err = md.validate().unwrap_err().to_string();
    assert!(
        err.contains("`u` has 3 start values for 5 elements"),
        "{err}"
    );
    let u = md
        .model_variables
        .iter_mut()
        .find(|v| v.name == "u")
        .unwrap();
    u.kind = float64(Some(vec![7.0]));
    md.validate().expect("one value for all elements");
    assert_eq!(md.element_count(md.variable("M").unwrap()).unwrap(), 10);
}

/// The error `from_xml` gives for the sample's XML after `edit`.
fn read_edited(edit: impl Fn(String) -> String) -> Error {
    let xml = edit(sample().to_xml().unwrap());
    ModelDescription::from_xml(&xml).unwrap_err()
}

/// The sample's XML with the first `from` replaced by `to`, which must be there.
fn replaced(from: &'static str, to: &'static str) -> impl Fn(String) -> String {
    move |xml: String| {
        assert!(xml.contains(from), "{from} is not in the sample");
        xml.replacen(from, to, 1)
    }
}

#[test]
fn the_version_picks_the_reader() {
    use model_description::{FmiVersion, fmi_version};
    let v3 = sample().to_xml().unwrap();
    assert_eq!(fmi_version(&v3).unwrap(), FmiVersion::Fmi3);
    let v2 = "<?xml version=\"1.0\"?>\n<!-- a comment -->\n<fmiModelDescription guid=\"g\" fmiVersion=\"2.0\">";
    assert_eq!(
        fmi_version(v2).unwrap(),
        FmiVersion::Fmi2,
        "only the root is read"
    );
    for (version, fmi) in [("2.0.4", FmiVersion::Fmi2), ("3.1", FmiVersion::Fmi3)] {
        let xml = format!("<fmiModelDescription fmiVersion=\"{version}\"/>");
        assert_eq!(fmi_version(&xml).unwrap(), fmi, "{version}");
    }
    let err = fmi_version("<fmiModelDescription fmiVersion=\"1.0\"/>").unwrap_err();
    assert!(
        matches!(&err, Error::UnsupportedVersion(v) if v == "1.0"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("only FMI 2.0 and FMI 3 are supported"),
        "{err}"
    );
    let err = fmi_version("<fmiModelDescription modelName=\"m\"/>").unwrap_err();
    assert!(err.to_string().contains("has no fmiVersion"), "{err}");
    assert!(matches!(
        fmi_version("<other fmiVersion=\"3.0\"/>"),
        Err(Error::WrongRoot(_))
    ));
    assert!(matches!(fmi_version(""), Err(Error::NoRoot)));
}

#[test]
fn refuses_other_versions_and_says_which_reader_reads_them() {
    let err = read_edited(replaced("fmiVersion=\"3.0\"", "fmiVersion=\"2.0\""));
    assert!(
        matches!(&err, Error::UnsupportedVersion(v) if v == "2.0"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("an FMI 2.0 description: read it with model_description::ModelDescription"),
        "{err}"
    );
    let err = read_edited(replaced("fmiVersion=\"3.0\"", "fmiVersion=\"4.0\""));
    assert!(matches!(err, Error::UnsupportedVersion(_)), "{err}");
    // A 3.x minor version is read, if of the schema's form.
    let md = ModelDescription::from_xml(&replaced("fmiVersion=\"3.0\"", "fmiVersion=\"3.1-dev\"")(
        sample().to_xml().unwrap(),
    ))
    .unwrap();
    assert_eq!(md.fmi_version, "3.1-dev");
    md.to_xml().unwrap();
    for bad in ["3.", "3.01", "3.0.0.0", "3.x", "3.0-"] {
        let md = ModelDescription {
            fmi_version: bad.into(),
            ..sample()
        };
        let err = md.to_xml().unwrap_err().to_string();
        assert!(err.contains("fmiVersion"), "{bad}: {err}");
        let err = read_edited(|xml| {
            xml.replacen("fmiVersion=\"3.0\"", &format!("fmiVersion=\"{bad}\""), 1)
        });
        assert!(err.to_string().contains("schema's form"), "{bad}: {err}");
    }
    // An FMI 2.0 description, whole.
    let v2 = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
      <ModelVariables><ScalarVariable name="x" valueReference="0"><Real/></ScalarVariable></ModelVariables>
    </fmiModelDescription>"#;
    assert!(matches!(
        ModelDescription::from_xml(v2),
        Err(Error::UnsupportedVersion(_))
    ));
    // And the 2.0 reader names the 3.0 one.
    let err = model_description::ModelDescription::from_xml(&sample().to_xml().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(
            "an FMI 3 description: read it with model_description::fmi3::ModelDescription"
        ),
        "{err}"
    );
    assert!(matches!(
        ModelDescription::from_xml("<fmiModelDescriptio fmiVersion=\"3.0\"/>"),
        Err(Error::WrongRoot(_))
    ));
    assert!(matches!(
        ModelDescription::from_xml(" "),
        Err(Error::NoRoot)
    ));
}

#[test]
fn refuses_what_the_schema_or_the_standard_forbids() {
    let cases: &[(&str, &str, &str, &str)] = &[
        // (why, from, to, what the error says)
        (
            "start does not parse",
            "start=\"0.30000000000000004",
            "start=\"zero",
            "<Float64> `u`: start: `zero` is not an xs:double",
        ),
        (
            "an integer start out of range",
            "start=\"255\"",
            "start=\"256\"",
            "<UInt8> `u8`: start: `256` is not an xs:unsignedByte",
        ),
        (
            "a bad bound",
            "quantity=\"Count\" min=\"-100\"",
            "quantity=\"Count\" min=\"-1e3\"",
            "`i8`: min: `-1e3` is not an xs:byte",
        ),
        (
            "bad hexBinary",
            "<Start value=\"00ff6162\"/>",
            "<Start value=\"00ff616\"/>",
            "an odd number of digits",
        ),
        (
            "too few start values",
            "start=\"true false\"",
            "start=\"true false true\"",
            "`on` has 3 start values for 2 elements",
        ),
        (
            "an empty start for a scalar",
            "start=\"-3\"",
            "start=\"\"",
            "`i32` has 0 start values for 1 element (",
        ),
        (
            "a duplicate value reference",
            "name=\"u8\" valueReference=\"7\"",
            "name=\"u8\" valueReference=\"6\"",
            "`i8` and `u8` have the same value reference 6",
        ),
        (
            "a duplicate name",
            "name=\"u8\"",
            "name=\"i8\"",
            "two variables are called `i8`",
        ),
        (
            "an alias named as a variable",
            "<Alias name=\"y_deg\"",
            "<Alias name=\"k\"",
            "two variables are called `k`",
        ),
        (
            "an output missing from ModelStructure",
            "<Output valueReference=\"21\" dependencies=\"\"/>",
            "",
            "`sampled` has causality output, but ModelStructure lists no <Output> for it",
        ),
        (
            "an unknown ModelStructure reference",
            "<EventIndicator valueReference=\"22\"",
            "<EventIndicator valueReference=\"99\"",
            "<EventIndicator> has valueReference 99, which no variable has",
        ),
        (
            "an unknown dependency",
            "dependencies=\"19\"",
            "dependencies=\"19 77\"",
            "`indicator` depends on value reference 77",
        ),
        (
            "dependencies and kinds disagree",
            "dependenciesKind=\"dependent fixed\"",
            "dependenciesKind=\"dependent\"",
            "has 2 dependencies but 1 dependenciesKind",
        ),
        (
            "a kind without dependencies",
            "<ClockedState valueReference=\"23\"/>",
            "<ClockedState valueReference=\"23\" dependenciesKind=\"fixed\"/>",
            "dependenciesKind without dependencies",
        ),
        (
            "a dependency that is not a list of references",
            "dependencies=\"19\"",
            "dependencies=\"19 x\"",
            "ModelStructure unknown 22: dependencies: `x` is not an xs:unsignedInt",
        ),
        (
            "a derivative of nothing",
            "derivative=\"19\"",
            "derivative=\"98\"",
            "`der(x)` has derivative 98, which no variable has",
        ),
        (
            "a dimension from a missing variable",
            "<Dimension valueReference=\"1\"/>",
            "<Dimension valueReference=\"97\"/>",
            "a <Dimension> of `u` refers to value reference 97, which no variable has",
        ),
        (
            "a dimension from a Float",
            "<Dimension valueReference=\"1\"/>",
            "<Dimension valueReference=\"5\"/>",
            "`k` is a Float64, not a UInt64",
        ),
        (
            "a dimension from a non-structural UInt64",
            "<Dimension valueReference=\"1\"/>",
            "<Dimension valueReference=\"13\"/>",
            "`u64` is neither a structural parameter nor a constant",
        ),
        (
            "a dimension with both attributes",
            "<Dimension start=\"2\"/>",
            "<Dimension start=\"2\" valueReference=\"1\"/>",
            "<Float32> `M`: a <Dimension> must have exactly one of start and valueReference",
        ),
        (
            "a dimension with neither",
            "<Dimension start=\"2\"/>",
            "<Dimension/>",
            "exactly one of start and valueReference",
        ),
        (
            "a missing modelIdentifier",
            "<CoSimulation modelIdentifier=\"Sample\"",
            "<CoSimulation",
            "<CoSimulation> has no modelIdentifier",
        ),
        (
            "a modelIdentifier that is a path",
            "<CoSimulation modelIdentifier=\"Sample\"",
            "<CoSimulation modelIdentifier=\"../Sample\"",
            "not a C identifier",
        ),
        (
            "a missing valueReference",
            "name=\"u8\" valueReference=\"7\"",
            "name=\"u8\"",
            "<UInt8> `u8` has no valueReference",
        ),
        (
            "an undeclared type",
            "declaredType=\"Small\"",
            "declaredType=\"Big\"",
            "`i8` refers to undeclared type `Big`",
        ),
        (
            "a declared type of another type",
            "declaredType=\"Small\"",
            "declaredType=\"Byte\"",
            "`i8` is a Int8, but its declared type `Byte` is a UInt8Type",
        ),
        (
            "an Enumeration without a type",
            "declaredType=\"Mode\"",
            "",
            "Enumeration `mode` has no declaredType",
        ),
        (
            "an undefined unit",
            "unit=\"N.m\"",
            "unit=\"N.mm\"",
            "`k` has undefined unit `N.mm`",
        ),
        (
            "a clock without intervalVariability",
            "<Clock name=\"tick\" valueReference=\"18\" description=\"the variable tick &lt;&amp;&gt; &quot;quoted&quot;\" causality=\"input\" declaredType=\"Tick\" priority=\"1\" intervalVariability=\"fixed\"",
            "<Clock name=\"tick\" valueReference=\"18\" causality=\"input\" declaredType=\"Tick\" priority=\"1\"",
            "a clock needs intervalVariability",
        ),
        (
            "a clock that is not a Clock",
            "clocks=\"18\"",
            "clocks=\"17\"",
            "`sampled` lists clock 17, which is not a Clock",
        ),
        (
            "two enumeration items of one value",
            "<Item name=\"sat\" value=\"2\"",
            "<Item name=\"sat\" value=\"1\"",
            "two items of `Mode` have the value 1",
        ),
        (
            "a causality the standard does not have",
            "causality=\"input\"",
            "causality=\"sideways\"",
            "<Float64> `u`: causality: unknown variant `sideways`",
        ),
        (
            "a value reference that is not a number",
            "name=\"u8\" valueReference=\"7\"",
            "name=\"u8\" valueReference=\"seven\"",
            "<UInt8> `u8`: valueReference: `seven` is not an xs:unsignedInt",
        ),
        (
            "a boolean that is not one",
            "intermediateUpdate=\"false\"",
            "intermediateUpdate=\"no\"",
            "<Float64> `sampled`: intermediateUpdate: `no` is not an xs:boolean",
        ),
        (
            "a variability the standard does not have",
            "variability=\"tunable\"",
            "variability=\"sometimes\"",
            "<Float64> `k`: variability: unknown variant `sometimes`",
        ),
        (
            "a dimension that is not a number",
            "<Dimension start=\"2\"/>",
            "<Dimension start=\"-2\"/>",
            "<Float32> `M`: <Dimension start>: `-2` is not an xs:unsignedLong",
        ),
        (
            "an unknown dependency kind",
            "dependenciesKind=\"dependent fixed\"",
            "dependenciesKind=\"dependent sometimes\"",
            "ModelStructure unknown 4: dependenciesKind: unknown dependenciesKind `sometimes`",
        ),
        (
            "an unknown without a reference",
            "<ClockedState valueReference=\"23\"/>",
            "<ClockedState/>",
            "a ModelStructure unknown: it has no valueReference",
        ),
        (
            "an output listed twice",
            "<Output valueReference=\"21\" dependencies=\"\"/>",
            "<Output valueReference=\"21\" dependencies=\"\"/><Output valueReference=\"21\"/>",
            "lists the <Output> `sampled` twice",
        ),
        (
            "an output that is not one",
            "<Output valueReference=\"21\" dependencies=\"\"/>",
            "<Output valueReference=\"21\" dependencies=\"\"/><Output valueReference=\"5\"/>",
            "lists `k` as an <Output>, but its causality is not output",
        ),
    ];
    for (why, from, to, says) in cases {
        let err = read_edited(replaced(from, to)).to_string();
        assert!(err.contains(says), "{why}: `{err}` does not say `{says}`");
    }
    let mut md = sample();
    md.model_exchange = None;
    md.co_simulation = None;
    md.scheduled_execution = None;
    let err = md.validate().unwrap_err().to_string();
    assert!(err.contains("none of <ModelExchange>"), "{err}");
    let mut md = sample();
    md.model_variables.clear();
    md.model_structure = ModelStructure::default();
    let err = md.to_xml().unwrap_err().to_string();
    assert!(err.contains("<ModelVariables> holds no variable"), "{err}");
}
