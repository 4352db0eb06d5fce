//! Third-party FMI 3.0 descriptions: every `modelDescription.xml` of the Modelica Reference
//! FMUs 3.0 (in the third-party tools folder) is read and validated, what the model keeps of
//! it is written back schema-valid and reads back equal, and the facts a master relies on are
//! as the files say.

mod fmi3_common;

use std::collections::BTreeMap;

use model_description::fmi3::*;

fn descriptions() -> Option<BTreeMap<String, ModelDescription>> {
    let read = fmi3_common::reference_descriptions()?;
    Some(
        read.into_iter()
            .map(|(name, xml)| {
                let md =
                    ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{name}.fmu: {e}"));
                (name, md)
            })
            .collect(),
    )
}

#[test]
fn every_reference_description_reads_and_writes_back() {
    let Some(all) = descriptions() else { return };
    for name in [
        "BouncingBall",
        "Dahlquist",
        "Feedthrough",
        "Resource",
        "Stair",
        "StateSpace",
        "VanDerPol",
    ] {
        assert!(
            all.contains_key(name),
            "{name}.fmu is among the Reference FMUs"
        );
    }
    let schema = fmi3_common::schema();
    for (name, md) in &all {
        assert_eq!(md.fmi_version, "3.0", "{name}");
        assert!(md.has_model_exchange() && md.has_co_simulation(), "{name}");
        assert!(!md.has_scheduled_execution(), "{name}");
        let xml = md.to_xml().unwrap_or_else(|e| panic!("{name}: {e}"));
        let back = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(&back, md, "{name}");
        assert_eq!(back.to_xml().unwrap(), xml, "{name}");
        if let Some(schema) = &schema
            && let Err(e) = model_description::xsd::validate_xml_against(&xml, schema)
        {
            panic!("{name}: {e}\n{xml}");
        }
        // Every array's size resolves, and every start value fits it.
        for v in &md.model_variables {
            md.element_count(v)
                .unwrap_or_else(|e| panic!("{name} `{}`: {e}", v.name));
        }
        md.outputs().unwrap();
        md.number_of_continuous_states().unwrap();
        md.number_of_event_indicators().unwrap();
    }
}

#[test]
fn feedthrough_has_every_type() {
    let Some(all) = descriptions() else { return };
    let md = &all["Feedthrough"];
    assert_eq!(md.model_identifier(), Some("Feedthrough"));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.fixed_internal_step_size, Some(0.1));
    assert!(cs.has_event_mode && cs.provides_intermediate_update);
    assert!(!cs.might_return_early_from_do_step);
    let types: Vec<VariableType> = md
        .model_variables
        .iter()
        .map(Variable::variable_type)
        .collect();
    use VariableType::*;
    for t in [
        Float32,
        Float64,
        Int8,
        UInt8,
        Int16,
        UInt16,
        Int32,
        UInt32,
        Int64,
        UInt64,
        Boolean,
        String,
        Binary,
        Enumeration,
    ] {
        assert!(types.contains(&t), "Feedthrough has a {t} variable");
    }
    // Document order is kept across types.
    assert_eq!(md.model_variables[0].name, "time");
    assert_eq!(md.model_variables[1].name, "Float32_continuous_input");
    assert_eq!(
        md.model_variables.last().unwrap().name,
        "Enumeration_output"
    );

    let f32_in = md.variable("Float32_continuous_input").unwrap();
    assert_eq!(f32_in.causality, Causality::Input);
    assert_eq!(f32_in.effective_variability(), Variability::Continuous);
    let f64_param = md.variable("Float64_fixed_parameter").unwrap();
    assert_eq!(f64_param.variability, Some(Variability::Fixed));
    match &md.variable("String_input").unwrap().kind {
        VariableKind::String(s) => assert_eq!(s.start, ["Set me!"]),
        other => panic!("{other:?}"),
    }
    match &md.variable("Binary_input").unwrap().kind {
        VariableKind::Binary(b) => assert_eq!(b.start, [b"foo".to_vec()]),
        other => panic!("{other:?}"),
    }
    match &md.variable("Boolean_input").unwrap().kind {
        VariableKind::Boolean(b) => assert_eq!(b.start, Some(vec![false])),
        other => panic!("{other:?}"),
    }
    let e = md.variable("Enumeration_input").unwrap();
    assert_eq!(e.declared_type.as_deref(), Some("Option"));
    assert_eq!(e.variable_type().exchanged_as(), Int64);
    match &md.type_definition("Option").unwrap().kind {
        TypeKind::Enumeration(t) => {
            let names: Vec<_> = t.items.iter().map(|i| (i.name.as_str(), i.value)).collect();
            assert_eq!(names, [("Option 1", 1), ("Option 2", 2)]);
        }
        other => panic!("{other:?}"),
    }
    let outputs = md.outputs().unwrap();
    assert_eq!(outputs.len(), 16);
    assert_eq!(outputs[0].variable.name, "Float32_continuous_output");
    assert_eq!(
        outputs[0].dependency_names(),
        Some(vec!["Float32_continuous_input"])
    );
    assert_eq!(outputs[0].kinds, Some(&[DependencyKind::Constant][..]));
    assert_eq!(md.model_structure.initial_unknowns.len(), 16);
}

#[test]
fn state_space_sizes_its_arrays_by_structural_parameters() {
    let Some(all) = descriptions() else { return };
    let md = &all["StateSpace"];
    let n = md.variable("n").unwrap();
    assert_eq!(n.causality, Causality::StructuralParameter);
    assert_eq!(n.variable_type(), VariableType::UInt64);
    let a = md.variable("A").unwrap();
    assert_eq!(
        a.dimensions,
        [Dimension::Reference(2), Dimension::Reference(2)]
    );
    assert_eq!(md.dimension_sizes(a).unwrap(), [3, 3]);
    assert_eq!(md.element_count(a).unwrap(), 9);
    match &a.kind {
        VariableKind::Float64(f) => assert_eq!(
            f.start.as_deref(),
            Some(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0][..])
        ),
        other => panic!("{other:?}"),
    }
    assert_eq!(md.element_count(md.variable("u").unwrap()).unwrap(), 3);
    assert_eq!(md.element_count(md.variable("y").unwrap()).unwrap(), 3);
    let der_x = md.variable("der(x)").unwrap();
    assert_eq!(der_x.kind.derivative(), Some(11));
    assert_eq!(fmi3_common::names(&md.continuous_states().unwrap()), ["x"]);
    assert_eq!(md.number_of_continuous_states().unwrap(), 3);

    // A size the parameter's start does not fit is refused.
    let xml = fmi3_common::reference_descriptions().unwrap();
    let text = &xml.iter().find(|(name, _)| name == "StateSpace").unwrap().1;
    let smaller = text.replacen("start=\"3\"", "start=\"2\"", 2);
    let err = ModelDescription::from_xml(&smaller)
        .unwrap_err()
        .to_string();
    assert!(err.contains("start values for 4 elements"), "{err}");
}

#[test]
fn van_der_pol_structure_and_bouncing_ball_event_indicator() {
    let Some(all) = descriptions() else { return };
    let md = &all["VanDerPol"];
    assert_eq!(md.model_name, "van der Pol oscillator");
    let me = md.model_exchange.as_ref().unwrap();
    assert!(me.provides_directional_derivatives && me.provides_adjoint_derivatives);
    let s = &md.model_structure;
    let outputs: Vec<_> = md
        .outputs()
        .unwrap()
        .into_iter()
        .map(|o| (o.variable.name.as_str(), o.dependency_names()))
        .collect();
    assert_eq!(outputs, [("x0", Some(vec![])), ("x1", Some(vec![]))]);
    let der_x1 = md.dependencies(&s.continuous_state_derivatives[1]).unwrap();
    assert_eq!(der_x1.variable.name, "der(x1)");
    assert_eq!(der_x1.dependency_names(), Some(vec!["x0", "x1"]));
    assert_eq!(
        der_x1.kinds,
        Some(&[DependencyKind::Dependent, DependencyKind::Dependent][..])
    );
    let initial = md.dependencies(&s.initial_unknowns[1]).unwrap();
    assert_eq!(initial.dependency_names(), Some(vec!["x0", "x1", "mu"]));
    assert_eq!(
        fmi3_common::names(&md.continuous_states().unwrap()),
        ["x0", "x1"]
    );
    assert!(s.event_indicators.is_empty() && s.clocked_states.is_empty());
    assert_eq!(
        md.default_experiment.as_ref().unwrap().step_size,
        Some(1e-2)
    );

    let md = &all["BouncingBall"];
    let s = &md.model_structure;
    assert_eq!(s.event_indicators.len(), 1);
    let indicator = md.dependencies(&s.event_indicators[0]).unwrap();
    assert_eq!(indicator.variable.name, "h");
    assert_eq!(indicator.depends_on, None);
    assert_eq!(md.number_of_event_indicators().unwrap(), 1);
    let h = md.variable("h").unwrap();
    assert_eq!(md.variable("h_ft"), Some(h), "the alias names h");
    assert_eq!(h.aliases[0].display_unit.as_deref(), Some("ft"));
    assert_eq!(md.unit_of(h), Some("m"), "from the declared type Position");
    assert_eq!(md.unit("m").unwrap().display_units[0].factor, 3.280839895);
    assert_eq!(h.intermediate_update, Some(true));
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(cs.might_return_early_from_do_step);
    assert_eq!(cs.fixed_internal_step_size, Some(1e-3));
}
