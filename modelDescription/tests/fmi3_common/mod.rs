//! What the FMI 3.0 tests share: a sample description using every element the writer writes,
//! the FMI 3.0.2 schema and the Reference FMUs' descriptions from the third-party tools folder
//! (`testkit::checkers_dir`), each reported as a skip where absent.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;

use model_description::fmi3::*;

pub fn float64(start: Option<Vec<f64>>) -> VariableKind {
    VariableKind::Float64(FloatVariable {
        start,
        ..FloatVariable::default()
    })
}

/// A variable with a description full of characters XML escapes.
pub fn var(name: &str, vr: u32, causality: Causality, kind: VariableKind) -> Variable {
    Variable {
        description: Some(format!("the variable {name} <&> \"quoted\"")),
        causality,
        ..Variable::new(name, vr, kind)
    }
}

fn item(name: &str, value: i64) -> Item {
    Item {
        name: name.into(),
        value,
        description: Some(format!("item {name}")),
    }
}

fn type_def(name: &str, kind: TypeKind) -> TypeDefinition {
    TypeDefinition {
        name: name.into(),
        description: None,
        kind,
    }
}

fn integer_type<T>(min: T, max: T) -> IntegerType<T> {
    IntegerType {
        quantity: None,
        min: Some(min),
        max: Some(max),
    }
}

pub fn integer<T: Default>(start: T) -> IntegerVariable<T> {
    IntegerVariable {
        start: Some(vec![start]),
        ..IntegerVariable::default()
    }
}

fn unknown(vr: u32, dependencies: Option<Vec<u32>>) -> Unknown {
    Unknown {
        value_reference: vr,
        dependencies,
        dependencies_kind: None,
    }
}

/// A description using every element and variable type the writer writes, arrays with fixed
/// and structural dimensions, and awkward values.
pub fn sample() -> ModelDescription {
    use Causality::*;
    let n = Dimension::Reference(1);
    let variables = vec![
        Variable {
            variability: Some(Variability::Continuous),
            ..var("time", 0, Independent, float64(None))
        },
        Variable {
            variability: Some(Variability::Fixed),
            initial: Some(Initial::Exact),
            ..var(
                "n",
                1,
                StructuralParameter,
                VariableKind::UInt64(integer(3)),
            )
        },
        Variable {
            dimensions: vec![n],
            ..var(
                "u",
                2,
                Input,
                float64(Some(vec![0.1 + 0.2, -2.5e-300, f64::INFINITY])),
            )
        },
        Variable {
            variability: Some(Variability::Fixed),
            dimensions: vec![Dimension::Fixed(2), n],
            ..var(
                "M",
                3,
                Parameter,
                VariableKind::Float32(FloatVariable {
                    min: Some(f32::NEG_INFINITY),
                    nominal: Some(1e30),
                    start: Some(vec![0.1]),
                    ..FloatVariable::default()
                }),
            )
        },
        Variable {
            declared_type: Some("Angle".into()),
            initial: Some(Initial::Calculated),
            dimensions: vec![n],
            aliases: vec![Alias {
                name: "y_deg".into(),
                description: Some("y in degrees".into()),
                display_unit: Some("deg".into()),
            }],
            ..var("y", 4, Output, float64(None))
        },
        Variable {
            variability: Some(Variability::Tunable),
            ..var(
                "k",
                5,
                Parameter,
                VariableKind::Float64(FloatVariable {
                    quantity: Some("Torque".into()),
                    unit: Some("N.m".into()),
                    display_unit: Some("N.m".into()),
                    relative_quantity: Some(false),
                    unbounded: Some(true),
                    min: Some(0.0),
                    max: Some(f64::INFINITY),
                    nominal: Some(1e300),
                    start: Some(vec![f64::NAN]),
                    derivative: None,
                    reinit: None,
                }),
            )
        },
        Variable {
            declared_type: Some("Small".into()),
            ..var(
                "i8",
                6,
                Input,
                VariableKind::Int8(IntegerVariable {
                    quantity: Some("Count".into()),
                    min: Some(-100),
                    max: Some(100),
                    start: Some(vec![-100]),
                }),
            )
        },
        var("u8", 7, Input, VariableKind::UInt8(integer(u8::MAX))),
        var("i16", 8, Input, VariableKind::Int16(integer(i16::MIN))),
        var("u16", 9, Input, VariableKind::UInt16(integer(u16::MAX))),
        var("i32", 10, Input, VariableKind::Int32(integer(-3))),
        var("u32", 11, Input, VariableKind::UInt32(integer(u32::MAX))),
        var("i64", 12, Input, VariableKind::Int64(integer(i64::MIN))),
        var("u64", 13, Input, VariableKind::UInt64(integer(u64::MAX))),
        Variable {
            variability: Some(Variability::Fixed),
            dimensions: vec![Dimension::Fixed(2)],
            ..var(
                "on",
                14,
                Parameter,
                VariableKind::Boolean(BooleanVariable {
                    start: Some(vec![true, false]),
                }),
            )
        },
        Variable {
            variability: Some(Variability::Fixed),
            dimensions: vec![Dimension::Fixed(2)],
            ..var(
                "label",
                15,
                Parameter,
                VariableKind::String(StringVariable {
                    start: vec!["a <b> & 'c'".into(), String::new()],
                }),
            )
        },
        Variable {
            variability: Some(Variability::Fixed),
            ..var(
                "blob",
                16,
                Parameter,
                VariableKind::Binary(BinaryVariable {
                    mime_type: Some("application/x-test".into()),
                    max_size: Some(16),
                    start: vec![b"\x00\xffab".to_vec()],
                }),
            )
        },
        Variable {
            declared_type: Some("Mode".into()),
            variability: Some(Variability::Tunable),
            ..var(
                "mode",
                17,
                Parameter,
                VariableKind::Enumeration(IntegerVariable {
                    start: Some(vec![2]),
                    ..IntegerVariable::default()
                }),
            )
        },
        Variable {
            declared_type: Some("Tick".into()),
            ..var(
                "tick",
                18,
                Input,
                VariableKind::Clock(ClockAttributes {
                    interval_variability: IntervalVariability::Fixed,
                    interval_decimal: Some(0.5),
                    priority: Some(1),
                    ..ClockAttributes::default()
                }),
            )
        },
        Variable {
            initial: Some(Initial::Exact),
            ..var("x", 19, Local, float64(Some(vec![1.0])))
        },
        var(
            "der(x)",
            20,
            Local,
            VariableKind::Float64(FloatVariable {
                derivative: Some(19),
                ..FloatVariable::default()
            }),
        ),
        Variable {
            variability: Some(Variability::Discrete),
            clocks: Some(vec![18]),
            intermediate_update: Some(false),
            ..var("sampled", 21, Output, float64(None))
        },
        Variable {
            variability: Some(Variability::Discrete),
            clocks: Some(vec![18]),
            previous: Some(24),
            ..var("count", 23, Local, VariableKind::Int32(integer(0)))
        },
        Variable {
            variability: Some(Variability::Discrete),
            ..var("count_previous", 24, Local, VariableKind::Int32(integer(0)))
        },
        var("indicator", 22, Local, float64(None)),
    ];
    ModelDescription {
        fmi_version: "3.0".into(),
        model_name: "Sample & <test>".into(),
        instantiation_token: "{3f2504e0-4f89-11d3-9a0c-0305e82c3301}".into(),
        description: Some("A sample \"description\"".into()),
        author: Some("team".into()),
        version: Some("0.1.0".into()),
        copyright: Some("none".into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("tests".into()),
        generation_date_and_time: Some("2024-01-01T00:00:00Z".into()),
        variable_naming_convention: Some(VariableNamingConvention::Structured),
        model_exchange: Some(ModelExchange {
            model_identifier: "Sample".into(),
            needs_completed_integrator_step: true,
            provides_directional_derivatives: true,
            ..ModelExchange::default()
        }),
        co_simulation: Some(CoSimulation {
            model_identifier: "Sample".into(),
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            can_handle_variable_communication_step_size: true,
            fixed_internal_step_size: Some(1e-3),
            max_output_derivative_order: 1,
            recommended_intermediate_input_smoothness: -1,
            has_event_mode: true,
            ..CoSimulation::default()
        }),
        scheduled_execution: Some(ScheduledExecution {
            model_identifier: "Sample_se".into(),
            ..ScheduledExecution::default()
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
                    ..DisplayUnit::default()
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
                name: "s".into(),
                base_unit: Some(BaseUnit {
                    s: 1,
                    ..BaseUnit::default()
                }),
                display_units: vec![DisplayUnit {
                    name: "Hz".into(),
                    inverse: true,
                    ..DisplayUnit::default()
                }],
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
            type_def(
                "Angle",
                TypeKind::Float64(FloatType {
                    quantity: Some("Angle".into()),
                    unit: Some("rad".into()),
                    display_unit: Some("deg".into()),
                    ..FloatType::default()
                }),
            ),
            type_def(
                "Ratio",
                TypeKind::Float32(FloatType {
                    relative_quantity: true,
                    unbounded: true,
                    min: Some(-1.0),
                    max: Some(1.0),
                    nominal: Some(0.5),
                    ..FloatType::default()
                }),
            ),
            type_def("Small", TypeKind::Int8(integer_type(-100, 100))),
            type_def("Byte", TypeKind::UInt8(integer_type(0, 255))),
            type_def("Short", TypeKind::Int16(integer_type(-1, 1))),
            type_def("Word", TypeKind::UInt16(integer_type(1, 2))),
            type_def("Count", TypeKind::Int32(integer_type(0, 10))),
            type_def("Index", TypeKind::UInt32(integer_type(0, 9))),
            type_def("Long", TypeKind::Int64(integer_type(i64::MIN, i64::MAX))),
            type_def("Size", TypeKind::UInt64(integer_type(0, u64::MAX))),
            type_def("Flag", TypeKind::Boolean),
            type_def("Text", TypeKind::String),
            type_def(
                "Blob",
                TypeKind::Binary(BinaryType {
                    mime_type: Some("application/octet-stream".into()),
                    max_size: Some(16),
                }),
            ),
            TypeDefinition {
                description: Some("the robust term".into()),
                ..type_def(
                    "Mode",
                    TypeKind::Enumeration(EnumerationType {
                        quantity: None,
                        min: Some(1),
                        max: Some(2),
                        items: vec![item("sign", 1), item("sat", 2)],
                    }),
                )
            },
            type_def(
                "Tick",
                TypeKind::Clock(ClockAttributes {
                    interval_variability: IntervalVariability::Fixed,
                    can_be_deactivated: Some(true),
                    shift_decimal: Some(0.0),
                    supports_fraction: Some(false),
                    resolution: Some(1000),
                    interval_counter: Some(500),
                    shift_counter: Some(0),
                    ..ClockAttributes::default()
                }),
            ),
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
        model_variables: variables,
        model_structure: ModelStructure {
            outputs: vec![
                Unknown {
                    dependencies_kind: Some(vec![DependencyKind::Dependent]),
                    ..unknown(4, Some(vec![2]))
                },
                unknown(21, Some(vec![])),
            ],
            continuous_state_derivatives: vec![unknown(20, Some(vec![19, 5]))],
            clocked_states: vec![unknown(23, None)],
            initial_unknowns: vec![
                Unknown {
                    dependencies_kind: Some(vec![DependencyKind::Dependent, DependencyKind::Fixed]),
                    ..unknown(4, Some(vec![2, 5]))
                },
                unknown(20, None),
            ],
            event_indicators: vec![unknown(22, Some(vec![19]))],
        },
    }
}

/// The FMI 3.0.2 schema in the third-party tools folder, when xmllint and it are here.
pub fn schema() -> Option<PathBuf> {
    if testkit::skip_without_xmllint() {
        return None;
    }
    let schema = testkit::checkers_dir().join("schema/fmi3-3.0.2/fmi3ModelDescription.xsd");
    if schema.is_file() {
        Some(schema)
    } else {
        testkit::skip_tool("the FMI 3.0.2 schema (schema/fmi3-3.0.2 of the FMI checkers)");
        None
    }
}

/// The names of `variables`.
pub fn names<'a>(variables: &[&'a Variable]) -> Vec<&'a str> {
    variables.iter().map(|v| v.name.as_str()).collect()
}

/// `modelDescription.xml` of each Reference FMU for FMI 3.0 (`reference-fmus-fmi3/*.fmu`), by
/// model name, in name order; `None` (after reporting the skip) where the folder is absent.
pub fn reference_descriptions() -> Option<Vec<(String, String)>> {
    let dir = testkit::checkers_dir().join("reference-fmus-fmi3");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        testkit::skip_tool(&format!("the FMI 3.0 Reference FMUs ({})", dir.display()));
        return None;
    };
    let mut fmus: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    fmus.sort();
    assert!(!fmus.is_empty(), "{} holds no .fmu", dir.display());
    Some(
        fmus.iter()
            .map(|path| {
                let file = std::fs::File::open(path).unwrap();
                let mut zip = zip::ZipArchive::new(file).unwrap();
                let mut xml = String::new();
                zip.by_name("modelDescription.xml")
                    .unwrap()
                    .read_to_string(&mut xml)
                    .unwrap();
                let name = path.file_stem().unwrap().to_string_lossy().into_owned();
                (name, xml)
            })
            .collect(),
    )
}
