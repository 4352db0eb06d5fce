use model_description::*;

fn real(declared: Option<&str>, unit: Option<&str>, start: Option<f64>) -> VariableKind {
    VariableKind::Real(RealVariable {
        declared_type: declared.map(str::to_owned),
        unit: unit.map(str::to_owned),
        start,
        ..RealVariable::default()
    })
}

fn var(
    name: &str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    kind: VariableKind,
) -> ScalarVariable {
    ScalarVariable {
        name: name.to_owned(),
        value_reference: vr,
        description: Some(format!("the variable {name} <&> \"quoted\"")),
        causality,
        variability,
        initial,
        can_handle_multiple_set_per_time_instant: None,
        kind,
    }
}

/// A description using every element we write, with awkward values.
fn sample() -> ModelDescription {
    use Causality::*;
    use Variability::*;
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: "Sample".into(),
        guid: "{3f2504e0-4f89-11d3-9a0c-0305e82c3301}".into(),
        description: Some("A sample & test".into()),
        author: Some("team".into()),
        version: Some("0.1.0".into()),
        copyright: None,
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("tests".into()),
        generation_date_and_time: Some("2024-01-01T00:00:00Z".into()),
        variable_naming_convention: Some(VariableNamingConvention::Structured),
        number_of_event_indicators: Some(0),
        model_exchange: None,
        co_simulation: Some(CoSimulation {
            model_identifier: "Sample".into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
            source_files: vec![],
        }),
        unit_definitions: vec![
            Unit {
                name: "rad".into(),
                base_unit: Some(BaseUnit {
                    rad: 1,
                    ..BaseUnit::default()
                }),
                display_units: vec![DisplayUnit {
                    name: "deg".into(),
                    factor: 57.29577951308232,
                    offset: 0.0,
                }],
            },
            Unit {
                name: "N.m".into(),
                base_unit: Some(BaseUnit {
                    kg: 1,
                    m: 2,
                    s: -2,
                    ..BaseUnit::default()
                }),
                display_units: vec![],
            },
            Unit {
                name: "degC".into(),
                base_unit: Some(BaseUnit {
                    k: 1,
                    offset: 273.15,
                    ..BaseUnit::default()
                }),
                display_units: vec![],
            },
        ],
        type_definitions: vec![
            SimpleType {
                name: "Angle".into(),
                description: None,
                kind: SimpleTypeKind::Real(RealTypeDef {
                    quantity: Some("Angle".into()),
                    unit: Some("rad".into()),
                    display_unit: Some("deg".into()),
                    ..RealTypeDef::default()
                }),
            },
            SimpleType {
                name: "Count".into(),
                description: Some("a count".into()),
                kind: SimpleTypeKind::Integer(IntegerTypeDef {
                    quantity: None,
                    min: Some(0),
                    max: Some(10),
                }),
            },
            SimpleType {
                name: "Flag".into(),
                description: None,
                kind: SimpleTypeKind::Boolean,
            },
            SimpleType {
                name: "Text".into(),
                description: None,
                kind: SimpleTypeKind::String,
            },
            SimpleType {
                name: "Robust".into(),
                description: Some("robust term".into()),
                kind: SimpleTypeKind::Enumeration(EnumerationTypeDef {
                    quantity: None,
                    items: vec![
                        Item {
                            name: "sign".into(),
                            value: 1,
                            description: Some("sign(s)".into()),
                        },
                        Item {
                            name: "sat".into(),
                            value: 2,
                            description: None,
                        },
                    ],
                }),
            },
        ],
        log_categories: vec![
            Category {
                name: "logEvents".into(),
                description: Some("events".into()),
            },
            Category {
                name: "logAll".into(),
                description: None,
            },
        ],
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(20.0),
            tolerance: Some(1e-7),
            step_size: Some(1e-3),
        }),
        model_variables: vec![
            var(
                "u",
                0,
                Input,
                Continuous,
                None,
                real(Some("Angle"), None, Some(0.1 + 0.2)),
            ),
            var(
                "k",
                1,
                Parameter,
                Fixed,
                Some(Initial::Exact),
                VariableKind::Real(RealVariable {
                    unit: Some("N.m".into()),
                    min: Some(0.0),
                    max: Some(f64::INFINITY),
                    nominal: Some(1e300),
                    start: Some(-2.5e-300),
                    ..RealVariable::default()
                }),
            ),
            var(
                "y",
                2,
                Output,
                Continuous,
                Some(Initial::Calculated),
                real(None, Some("N.m"), None),
            ),
            var(
                "n",
                0,
                Parameter,
                Fixed,
                Some(Initial::Exact),
                VariableKind::Integer(IntegerVariable {
                    declared_type: Some("Count".into()),
                    start: Some(-3),
                    ..IntegerVariable::default()
                }),
            ),
            var(
                "robust",
                1,
                Parameter,
                Tunable,
                Some(Initial::Exact),
                VariableKind::Enumeration(EnumerationVariable {
                    declared_type: "Robust".into(),
                    start: Some(2),
                    ..EnumerationVariable::default()
                }),
            ),
            var(
                "on",
                0,
                Parameter,
                Fixed,
                Some(Initial::Exact),
                VariableKind::Boolean(BooleanVariable {
                    declared_type: None,
                    start: Some(true),
                }),
            ),
            var(
                "label",
                0,
                Parameter,
                Fixed,
                Some(Initial::Exact),
                VariableKind::String(StringVariable {
                    declared_type: None,
                    start: Some("a <b> & 'c'".into()),
                }),
            ),
            var(
                "y_min",
                3,
                Output,
                Discrete,
                Some(Initial::Calculated),
                real(None, Some("N.m"), None),
            ),
        ],
        model_structure: ModelStructure {
            outputs: vec![
                Unknown {
                    index: 3,
                    dependencies: Some(vec![1]),
                    dependencies_kind: None,
                },
                Unknown {
                    index: 8,
                    dependencies: Some(vec![]),
                    dependencies_kind: None,
                },
            ],
            derivatives: vec![],
            initial_unknowns: vec![
                Unknown {
                    index: 3,
                    dependencies: Some(vec![1, 2]),
                    dependencies_kind: Some(vec![DependencyKind::Dependent, DependencyKind::Fixed]),
                },
                Unknown {
                    index: 8,
                    dependencies: None,
                    dependencies_kind: None,
                },
            ],
        },
    }
}

#[test]
fn write_then_read_gives_the_same_description() {
    let md = sample();
    let xml = md.to_xml().unwrap();
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md, "{xml}");
    // And writing again gives the same bytes.
    assert_eq!(back.to_xml().unwrap(), xml);
    md.validate().unwrap();
}

#[test]
fn written_xml_has_declaration_indentation_and_xsd_spellings() {
    let xml = sample().to_xml().unwrap();
    assert!(
        xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "),
        "{xml}"
    );
    assert!(xml.contains("\n  <CoSimulation "), "{xml}");
    assert!(xml.contains("\n    <ScalarVariable "), "{xml}");
    assert!(xml.contains("max=\"INF\""), "{xml}");
    assert!(
        !xml.contains("\"inf\"") && !xml.contains("\"-inf\""),
        "{xml}"
    );
    assert!(xml.contains("nominal=\"1e300\""), "{xml}");
    assert!(xml.contains("start=\"-2.5e-300\""), "{xml}");
    assert!(xml.contains("start=\"0.30000000000000004\""), "{xml}");
    assert!(xml.contains("factor=\"57.29577951308232\""), "{xml}");
    assert!(xml.contains("dependencies=\"\""), "{xml}");
    assert!(
        xml.contains("dependenciesKind=\"dependent fixed\""),
        "{xml}"
    );
    assert!(xml.contains("canRunAsynchronuously=\"false\""), "{xml}");
    assert!(xml.contains("start=\"true\""), "{xml}");
    assert!(xml.contains("&lt;&amp;&gt;"), "{xml}");
    for forbidden in [
        "canHandleMultipleSetPerTimeInstant",
        "Annotations",
        "xmlns:xsi",
        "xsi:",
    ] {
        assert!(!xml.contains(forbidden), "{forbidden} in {xml}");
    }
    // Schema defaults are not spelled out.
    assert!(!xml.contains("offset=\"0\""), "{xml}");
    assert!(xml.contains("offset=\"273.15\""), "{xml}");
}

#[test]
fn multiple_set_flag_is_read_but_never_written() {
    let mut md = sample();
    md.model_variables[0].can_handle_multiple_set_per_time_instant = Some(true);
    let xml = md.to_xml().unwrap();
    assert!(!xml.contains("canHandleMultipleSetPerTimeInstant"));
}

#[test]
fn written_xml_validates_against_the_fmi2_schema() {
    if skip_schema_check() {
        return;
    }
    let xml = sample().to_xml().unwrap();
    if let Err(e) = xsd::validate_xml(&xml) {
        panic!("{e}\n{xml}");
    }
}

#[test]
fn schema_check_rejects_an_invalid_description() {
    if skip_schema_check() {
        return;
    }
    // Proves the validation is real: an unknown causality must fail.
    let xml = sample()
        .to_xml()
        .unwrap()
        .replace("causality=\"input\"", "causality=\"sideways\"");
    xsd::locate_schema().expect("the schema must be present for this test");
    let err = xsd::validate_xml(&xml).unwrap_err().to_string();
    assert!(err.contains("sideways"), "{err}");
}

const THIRD_PARTY: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- written by some other tool -->
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  fmiVersion="2.0" modelName="BouncingBall" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f003}"
  description="This model calculates the trajectory" generationTool="Reference FMUs"
  numberOfEventIndicators="1" vendorAttribute="ignored">
  <ModelExchange modelIdentifier="BouncingBall_me" canGetAndSetFMUstate="1" canSerializeFMUstate="true">
    <SourceFiles><File name="model.c"/><File name="all.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="BouncingBall" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" unknownFlag="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Position" unit="m" min="-INF" max="+INF"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Log events"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>
  <VendorAnnotations><Tool name="X"><Anything deep="1"><More/></Anything></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" initial="exact" canHandleMultipleSetPerTimeInstant="false">
      <Real declaredType="Position" start="1"/>
      <Annotations><Tool name="Y"><z/></Tool></Annotations>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" description="velocity">
      <Real derivative="2" unit="m/s" reinit="false"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="3" causality="parameter" variability="tunable">
      <Real start="0.7" min="0.5" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="flag" valueReference="0" causality="input" variability="discrete">
      <Boolean start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/></Outputs>
    <Derivatives><Unknown index="3" dependencies="2 4" dependenciesKind="dependent fixed"/></Derivatives>
    <InitialUnknowns><Unknown index="2" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

#[test]
fn reads_a_third_party_description() {
    let md = ModelDescription::from_xml(THIRD_PARTY).unwrap();
    assert_eq!(md.model_name, "BouncingBall");
    assert_eq!(md.model_identifier(), Some("BouncingBall"));
    assert_eq!(md.number_of_event_indicators, Some(1));
    let me = md.model_exchange.as_ref().unwrap();
    assert_eq!(me.model_identifier, "BouncingBall_me");
    assert!(me.can_get_and_set_fmu_state && me.can_serialize_fmu_state);
    assert_eq!(me.source_files.len(), 2);
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.provides_directional_derivative);

    assert_eq!(md.unit_definitions.len(), 3);
    assert_eq!(md.unit("m/s").unwrap().display_units[0].factor, 3.6);
    assert_eq!(md.unit("m/s").unwrap().base_unit.as_ref().unwrap().s, -1);
    assert_eq!(md.unit("1").unwrap().base_unit, None);
    match &md.type_definition("Position").unwrap().kind {
        SimpleTypeKind::Real(r) => {
            assert_eq!(r.min, Some(f64::NEG_INFINITY));
            assert_eq!(r.max, Some(f64::INFINITY));
        }
        other => panic!("{other:?}"),
    }
    match &md.type_definition("Mode").unwrap().kind {
        SimpleTypeKind::Enumeration(e) => assert_eq!(e.items.len(), 2),
        other => panic!("{other:?}"),
    }
    assert_eq!(md.log_categories[1].description, None);
    assert_eq!(
        md.default_experiment.as_ref().unwrap().step_size,
        Some(0.01)
    );
    assert_eq!(md.default_experiment.as_ref().unwrap().tolerance, None);

    assert_eq!(md.model_variables.len(), 6);
    let h = md.variable("h").unwrap();
    assert_eq!(h.causality, Causality::Output);
    assert_eq!(h.variability, Variability::Continuous, "schema default");
    assert_eq!(h.can_handle_multiple_set_per_time_instant, Some(false));
    assert_eq!(md.unit_of(h), Some("m"));
    let der = md.variable("der(h)").unwrap();
    assert_eq!(der.causality, Causality::Local, "schema default");
    match &der.kind {
        VariableKind::Real(r) => assert_eq!(r.derivative, Some(2)),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        md.variable_by_reference(BaseType::Real, 3).unwrap().name,
        "e"
    );
    assert_eq!(
        md.variable_by_reference(BaseType::Integer, 3).unwrap().name,
        "mode"
    );
    assert_eq!(
        md.variable_by_reference(BaseType::Boolean, 0).unwrap().name,
        "flag"
    );
    assert!(md.variable_by_reference(BaseType::String, 0).is_none());
    match &md.variable("flag").unwrap().kind {
        VariableKind::Boolean(b) => assert_eq!(b.start, Some(false)),
        other => panic!("{other:?}"),
    }

    let outputs = md.outputs().unwrap();
    assert_eq!(outputs.len(), 1);
    assert_eq!(outputs[0].variable.name, "h");
    assert_eq!(
        outputs[0].dependency_names(),
        None,
        "absent = may depend on all"
    );
    let d = &md.model_structure.derivatives[0];
    assert_eq!(d.dependencies, Some(vec![2, 4]));
    assert_eq!(
        d.dependencies_kind,
        Some(vec![DependencyKind::Dependent, DependencyKind::Fixed])
    );
    assert_eq!(
        md.model_structure.initial_unknowns[0].dependencies,
        Some(vec![])
    );
    md.validate().unwrap();

    // What we read, we can write, and the result is schema-valid.
    let xml = md.to_xml().unwrap();
    assert!(!xml.contains("Annotations") && !xml.contains("canHandleMultipleSetPerTimeInstant"));
    if !skip_schema_check() {
        xsd::validate_xml(&xml).unwrap();
    }
}

#[test]
fn output_dependencies_resolve_to_names() {
    let md = sample();
    let outputs = md.outputs().unwrap();
    let names: Vec<_> = outputs
        .iter()
        .map(|o| (o.variable.name.as_str(), o.dependency_names()))
        .collect();
    assert_eq!(names, vec![("y", Some(vec!["u"])), ("y_min", Some(vec![]))]);
    assert_eq!(md.index_of("y"), Some(3));
    assert_eq!(md.variable_by_index(0), None);
    assert_eq!(md.variable_by_index(1).unwrap().name, "u");
}

#[test]
fn rejects_bad_documents() {
    assert!(matches!(
        ModelDescription::from_xml(
            "<?xml version=\"1.0\"?><fmiModelDescriptio fmiVersion=\"2.0\"/>"
        ),
        Err(Error::WrongRoot(_))
    ));
    let v3 = sample()
        .to_xml()
        .unwrap()
        .replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
    assert!(matches!(
        ModelDescription::from_xml(&v3),
        Err(Error::UnsupportedVersion(_))
    ));
    // An FMI 3.0 description has no guid: refused for its version all the same.
    let fmi3 = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
      <ModelVariables><Float64 name="x" valueReference="0"/></ModelVariables>
    </fmiModelDescription>"#;
    assert!(matches!(
        ModelDescription::from_xml(fmi3),
        Err(Error::UnsupportedVersion(v)) if v == "3.0"
    ));
    let two_types = THIRD_PARTY.replace("<Real start=\"0.7\"", "<Integer/><Real start=\"0.7\"");
    let err = ModelDescription::from_xml(&two_types).unwrap_err();
    assert!(err.to_string().contains("exactly one"), "{err}");
    let no_type = THIRD_PARTY.replace("<Real derivative=\"2\" unit=\"m/s\" reinit=\"false\"/>", "");
    assert!(ModelDescription::from_xml(&no_type).is_err());
    let bad_double = THIRD_PARTY.replace("start=\"0.7\"", "start=\"zero point seven\"");
    assert!(ModelDescription::from_xml(&bad_double).is_err());

    let mut md = sample();
    md.model_structure.outputs[0].dependencies = Some(vec![99]);
    assert!(matches!(
        md.outputs(),
        Err(Error::BadIndex { index: 99, .. })
    ));
    assert!(md.validate().is_err());
    let mut md = sample();
    md.model_structure.outputs.pop();
    assert!(
        md.validate().is_err(),
        "an output missing from ModelStructure"
    );
    let mut md = sample();
    md.model_variables[1].name = "u".into();
    assert!(md.validate().is_err(), "duplicate name");
}

/// Whether the XSD checks cannot run here (no FMI 2.0 schema or no xmllint): reported as a
/// skip, or a failure under the test command.
fn skip_schema_check() -> bool {
    testkit::skip_without_xmllint()
        || (xsd::locate_schema().is_err()
            && testkit::skip("the FMI 2.0 schema (fmpy in target/venv)"))
}
