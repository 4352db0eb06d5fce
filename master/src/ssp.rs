//! SSP 1.0 system files (`.ssp`: a zip of `SystemStructure.ssd` and `resources/<unit>.fmu`).
//!
//! Written and read through serde + quick-xml. Each instance becomes an `ssd:Component` with
//! connectors for its inputs, outputs and parameters, connections become `ssd:Connection`s, and
//! the system's parameter bindings become an inline `ssv:ParameterSet`. Element names are
//! written with the conventional `ssd:`/`ssc:`/`ssv:` prefixes; on reading, prefixes are ignored
//! (quick-xml matches local names).
//!
//! [`read`] takes files from anyone, our own and other tools' (OMSimulator's export): what it
//! refuses, naming the file and the element, and what it ignores is told in `reader`.

mod reader;

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::describe::{Causality, Enumeration, VariableType};
use crate::error::{Error, Result};
use crate::fmu::{Value, parse_value};
use crate::system::System;

pub use reader::read;

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// OMSimulator's vendor namespace, for the annotation that carries the fixed step.
const NS_OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
const OMS_ANNOTATION: &str = "org.openmodelica";
const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";
const SSD_NAME: &str = "SystemStructure.ssd";

#[derive(Debug, Serialize, Deserialize)]
struct Ssd {
    #[serde(rename = "@xmlns:ssd", default, skip_deserializing)]
    xmlns_ssd: String,
    #[serde(rename = "@xmlns:ssc", default, skip_deserializing)]
    xmlns_ssc: String,
    #[serde(rename = "@xmlns:ssv", default, skip_deserializing)]
    xmlns_ssv: String,
    #[serde(rename = "@xmlns:oms", default, skip_deserializing)]
    xmlns_oms: String,
    // Required attributes and elements are read as defaults and checked by `reader::check`, whose
    // messages say which is missing where.
    #[serde(rename = "@version", default)]
    version: String,
    #[serde(rename = "@name", default)]
    name: String,
    #[serde(
        rename(serialize = "ssd:System", deserialize = "System"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    system: Option<SsdSystem>,
    /// Written for the connectors' types; not read (the units' descriptions have them).
    #[serde(
        rename(serialize = "ssd:Enumerations", deserialize = "Enumerations"),
        default,
        skip_deserializing,
        skip_serializing_if = "Option::is_none"
    )]
    enumerations: Option<Enumerations>,
    #[serde(
        rename(serialize = "ssd:DefaultExperiment", deserialize = "DefaultExperiment"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    default_experiment: Option<SsdDefaultExperiment>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdSystem {
    #[serde(rename = "@name", default)]
    name: String,
    #[serde(
        rename(serialize = "ssd:Elements", deserialize = "Elements"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    elements: Option<Elements>,
    #[serde(
        rename(serialize = "ssd:Connections", deserialize = "Connections"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    connections: Option<Connections>,
    #[serde(
        rename(serialize = "ssd:Annotations", deserialize = "Annotations"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    annotations: Option<Annotations>,
}

/// `ssd:Annotations` of a system. Only OMSimulator's is read (for its fixed step); others are
/// ignored.
#[derive(Debug, Serialize, Deserialize)]
struct Annotations {
    #[serde(
        rename(serialize = "ssc:Annotation", deserialize = "Annotation"),
        default
    )]
    annotations: Vec<Annotation>,
}

#[derive(Debug, Serialize, Deserialize)]
struct Annotation {
    #[serde(rename = "@type", default)]
    kind: String,
    #[serde(
        rename(serialize = "oms:Annotations", deserialize = "Annotations"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    oms: Option<OmsAnnotations>,
}

#[derive(Debug, Serialize, Deserialize)]
struct OmsAnnotations {
    #[serde(
        rename(
            serialize = "oms:SimulationInformation",
            deserialize = "SimulationInformation"
        ),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    simulation: Option<OmsSimulationInformation>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
struct OmsSimulationInformation {
    /// On the default experiment: OMSimulator's result file, when no `--resultFile` is given.
    #[serde(
        rename = "@resultFile",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    result_file: Option<String>,
    #[serde(
        rename = "@loggingInterval",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    logging_interval: Option<String>,
    #[serde(
        rename = "@bufferSize",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    buffer_size: Option<String>,
    /// `.*`: record every signal (an empty filter is refused as a missing resource).
    #[serde(
        rename = "@signalFilter",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    signal_filter: Option<String>,
    #[serde(
        rename(serialize = "oms:FixedStepMaster", deserialize = "FixedStepMaster"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    fixed_step: Option<OmsFixedStepMaster>,
}

/// OMSimulator's weakly coupled master with a fixed communication step.
#[derive(Debug, Serialize, Deserialize)]
struct OmsFixedStepMaster {
    #[serde(rename = "@description", default)]
    description: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

/// `ssd:Enumerations`: the enumeration types the connectors name.
#[derive(Debug, Serialize, Deserialize)]
struct Enumerations {
    #[serde(
        rename(serialize = "ssc:Enumeration", deserialize = "Enumeration"),
        default
    )]
    enumerations: Vec<SscEnumeration>,
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct SscEnumeration {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename(serialize = "ssc:Item", deserialize = "Item"), default)]
    items: Vec<SscItem>,
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct SscItem {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@value")]
    value: i32,
}

/// `ssd:Elements`: read as one list, since the standard lets components, nested systems and
/// signal dictionary references alternate.
#[derive(Debug, Serialize, Deserialize)]
struct Elements {
    #[serde(rename = "$value", default)]
    elements: Vec<Element>,
}

#[derive(Debug, Serialize, Deserialize)]
enum Element {
    #[serde(rename(serialize = "ssd:Component", deserialize = "Component"))]
    Component(SsdComponent),
    /// A nested system: refused when read.
    #[serde(rename = "System", skip_serializing)]
    System {
        #[serde(rename = "@name", default)]
        name: String,
    },
    /// `ssd:SignalDictionaryReference`, or anything else: ignored.
    #[serde(other, skip_serializing)]
    Other,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdComponent {
    #[serde(rename = "@name", default)]
    name: String,
    #[serde(rename = "@type", default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
    #[serde(rename = "@source", default)]
    source: String,
    #[serde(
        rename(serialize = "ssd:Connectors", deserialize = "Connectors"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    connectors: Option<Connectors>,
    #[serde(
        rename(serialize = "ssd:ParameterBindings", deserialize = "ParameterBindings"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    parameter_bindings: Option<ParameterBindings>,
}

#[derive(Debug, Serialize, Deserialize)]
struct Connectors {
    #[serde(
        rename(serialize = "ssd:Connector", deserialize = "Connector"),
        default
    )]
    connectors: Vec<SsdConnector>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdConnector {
    #[serde(rename = "@name", default)]
    name: String,
    /// Not read: the unit's causality is what counts.
    #[serde(rename = "@kind", default)]
    kind: String,
    /// The type child, and whatever stands beside it (`ssd:ConnectorGeometry`,
    /// `ssd:Annotations`: ignored).
    #[serde(rename = "$value", default)]
    children: Vec<ConnectorType>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
enum ConnectorType {
    #[serde(rename(serialize = "ssc:Real", deserialize = "Real"))]
    Real,
    #[serde(rename(serialize = "ssc:Integer", deserialize = "Integer"))]
    Integer,
    #[serde(rename(serialize = "ssc:Boolean", deserialize = "Boolean"))]
    Boolean,
    #[serde(rename(serialize = "ssc:String", deserialize = "String"))]
    String,
    /// Names an entry of `ssd:Enumerations`.
    #[serde(rename(serialize = "ssc:Enumeration", deserialize = "Enumeration"))]
    Enumeration {
        #[serde(rename = "@name", default)]
        name: String,
    },
    /// Refused when read: FMI 2.0 has no binary variables.
    #[serde(rename = "Binary", skip_serializing)]
    Binary,
    /// Not a type: geometry, annotations, anything else.
    #[serde(other, skip_serializing)]
    Other,
}

#[derive(Debug, Serialize, Deserialize)]
struct Connections {
    #[serde(
        rename(serialize = "ssd:Connection", deserialize = "Connection"),
        default
    )]
    connections: Vec<SsdConnection>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdConnection {
    #[serde(
        rename = "@startElement",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    start_element: Option<String>,
    #[serde(rename = "@startConnector", default)]
    start_connector: String,
    #[serde(
        rename = "@endElement",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    end_element: Option<String>,
    #[serde(rename = "@endConnector", default)]
    end_connector: String,
}

#[derive(Debug, Serialize, Deserialize)]
struct ParameterBindings {
    #[serde(
        rename(serialize = "ssd:ParameterBinding", deserialize = "ParameterBinding"),
        default
    )]
    bindings: Vec<SsdParameterBinding>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdParameterBinding {
    #[serde(rename = "@source", default, skip_serializing_if = "Option::is_none")]
    source: Option<String>,
    #[serde(rename = "@prefix", default, skip_serializing_if = "Option::is_none")]
    prefix: Option<String>,
    #[serde(
        rename(serialize = "ssd:ParameterValues", deserialize = "ParameterValues"),
        default,
        skip_serializing_if = "Option::is_none"
    )]
    values: Option<ParameterValues>,
}

#[derive(Debug, Serialize, Deserialize)]
struct ParameterValues {
    #[serde(rename(serialize = "ssv:ParameterSet", deserialize = "ParameterSet"))]
    set: ParameterSet,
}

#[derive(Debug, Serialize, Deserialize)]
struct ParameterSet {
    #[serde(rename = "@version")]
    version: String,
    #[serde(rename = "@name")]
    name: String,
    #[serde(
        rename(serialize = "ssv:Parameters", deserialize = "Parameters"),
        default
    )]
    parameters: Parameters,
}

#[derive(Debug, Default, Serialize, Deserialize)]
struct Parameters {
    #[serde(
        rename(serialize = "ssv:Parameter", deserialize = "Parameter"),
        default
    )]
    parameters: Vec<SsvParameter>,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsvParameter {
    #[serde(rename = "@name", default)]
    name: String,
    /// The value, and whatever stands beside it (`ssd:Annotations`: ignored).
    #[serde(rename = "$value", default)]
    children: Vec<SsvValue>,
}

#[derive(Debug, Serialize, Deserialize)]
enum SsvValue {
    #[serde(rename(serialize = "ssv:Real", deserialize = "Real"))]
    Real {
        #[serde(rename = "@value", default, skip_serializing_if = "Option::is_none")]
        value: Option<String>,
    },
    #[serde(rename(serialize = "ssv:Integer", deserialize = "Integer"))]
    Integer {
        #[serde(rename = "@value", default, skip_serializing_if = "Option::is_none")]
        value: Option<String>,
    },
    #[serde(rename(serialize = "ssv:Boolean", deserialize = "Boolean"))]
    Boolean {
        #[serde(rename = "@value", default, skip_serializing_if = "Option::is_none")]
        value: Option<String>,
    },
    #[serde(rename(serialize = "ssv:String", deserialize = "String"))]
    String {
        #[serde(rename = "@value", default, skip_serializing_if = "Option::is_none")]
        value: Option<String>,
    },
    #[serde(rename(serialize = "ssv:Enumeration", deserialize = "Enumeration"))]
    Enumeration {
        #[serde(rename = "@value", default, skip_serializing_if = "Option::is_none")]
        value: Option<String>,
    },
    /// Refused when read.
    #[serde(rename = "Binary", skip_serializing)]
    Binary,
    /// Not a value: annotations, anything else.
    #[serde(other, skip_serializing)]
    Other,
}

#[derive(Debug, Serialize, Deserialize)]
struct SsdDefaultExperiment {
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    start_time: Option<String>,
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    stop_time: Option<String>,
    /// Written for OMSimulator; not read.
    #[serde(
        rename(serialize = "ssd:Annotations", deserialize = "Annotations"),
        default,
        skip_deserializing,
        skip_serializing_if = "Option::is_none"
    )]
    annotations: Option<Annotations>,
}

/// The default experiment of an SSP file, seconds. SSP 1.0 has no step size: it travels in
/// OMSimulator's annotation on the system (`oms:FixedStepMaster stepSize`), which OMSimulator
/// needs to run the file at all and which we read back.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SspExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
}

/// A system read from an `.ssp` file (cheap to clone: the units are shared).
#[derive(Debug, Clone)]
pub struct SspSystem {
    pub system: System,
    pub experiment: SspExperiment,
}

fn ssp_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Ssp {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// The archive name each instance's unit is stored under (`resources/<file>.fmu`); several
/// instances of one unit share one file, different units never collide.
fn resource_names(system: &System) -> Result<Vec<String>> {
    let mut sources: Vec<(std::path::PathBuf, String)> = Vec::new();
    let mut names = Vec::new();
    for (instance, fmu) in system.elements() {
        let source = fmu.source().to_owned();
        if !source.is_file() {
            return Err(ssp_error(
                &source,
                format!(
                    "instance `{instance}`: only a unit loaded from an .fmu file can be packaged"
                ),
            ));
        }
        if let Some((_, name)) = sources.iter().find(|(s, _)| *s == source) {
            names.push(name.clone());
            continue;
        }
        let stem = fmu.model_identifier();
        let mut name = format!("resources/{stem}.fmu");
        let mut n = 2;
        while sources.iter().any(|(_, existing)| *existing == name) {
            name = format!("resources/{stem}_{n}.fmu");
            n += 1;
        }
        sources.push((source, name.clone()));
        names.push(name);
    }
    Ok(names)
}

/// The name an enumeration type has in the SSD: the unit's type name, qualified by the unit so
/// that two units' types of one name do not collide.
fn enumeration_name(unit: &str, enumeration: &Enumeration) -> String {
    format!("{unit}.{}", enumeration.name)
}

/// The connector's type. OMSimulator needs one on every connector (it refuses a connector
/// without); an enumeration names its entry in `ssd:Enumerations`.
fn connector_type(unit: &str, ty: &VariableType) -> ConnectorType {
    match ty {
        VariableType::Real | VariableType::Float32 => ConnectorType::Real,
        VariableType::Integer | VariableType::Int(_) => ConnectorType::Integer,
        VariableType::Boolean => ConnectorType::Boolean,
        // SSP 1.0 has neither FMI 3.0's Binary nor its Clock: they are written as text.
        VariableType::String | VariableType::Binary | VariableType::Clock => ConnectorType::String,
        VariableType::Enumeration(e) => ConnectorType::Enumeration {
            name: enumeration_name(unit, e),
        },
    }
}

/// Every enumeration type the components' connectors name, each once.
fn enumerations(system: &System) -> Vec<SscEnumeration> {
    let mut out: Vec<SscEnumeration> = Vec::new();
    for (_, fmu) in system.elements() {
        let info = fmu.info();
        for v in &info.variables {
            let VariableType::Enumeration(e) = &v.ty else {
                continue;
            };
            let entry = SscEnumeration {
                name: enumeration_name(&info.model_identifier, e),
                items: e
                    .items
                    .iter()
                    .map(|(name, value)| SscItem {
                        name: name.clone(),
                        value: *value,
                    })
                    .collect(),
            };
            if !out.contains(&entry) {
                out.push(entry);
            }
        }
    }
    out
}

/// An enumeration value is written as `ssv:Integer` with the item's value, not as
/// `ssv:Enumeration` with its name: OMSimulator 3.0 applies only Real, Integer and Boolean
/// parameter values (it logs "Unknown ParameterBinding-type" for the others and drops them),
/// and fmpy sets an enumeration variable from `int(value)`. Both apply the integer.
fn parameter_value(value: &Value) -> SsvValue {
    match value {
        Value::Real(v) => SsvValue::Real {
            value: Some(model_description::format_double(*v)),
        },
        Value::Float32(v) => SsvValue::Real {
            value: Some(model_description::format_float(*v)),
        },
        Value::Int(..) => SsvValue::Integer {
            value: Some(value.to_string()),
        },
        Value::Binary(_) => SsvValue::String {
            value: Some(value.to_string()),
        },
        Value::Integer(v) => SsvValue::Integer {
            value: Some(v.to_string()),
        },
        Value::Boolean(v) => SsvValue::Boolean {
            value: Some(v.to_string()),
        },
        Value::String(v) => SsvValue::String {
            value: Some(v.clone()),
        },
    }
}

fn component(system: &System, index: usize, source: String) -> Result<SsdComponent> {
    let (instance, fmu) = &system.elements()[index];
    let info = fmu.info();
    let connectors = info
        .variables
        .iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Parameter => "parameter",
                Causality::CalculatedParameter => "calculatedParameter",
                _ => return None,
            };
            Some(SsdConnector {
                name: v.name.clone(),
                kind: kind.to_owned(),
                children: vec![connector_type(&info.model_identifier, &v.ty)],
            })
        })
        .collect::<Vec<_>>();
    let mut parameters = Vec::new();
    for binding in system
        .parameters()
        .iter()
        .filter(|p| p.target.instance == *instance)
    {
        let variable =
            info.variable(&binding.target.variable)
                .ok_or_else(|| Error::UnknownVariable {
                    unit: info.model_identifier.clone(),
                    name: binding.target.variable.clone(),
                })?;
        let bad = |reason| Error::BadValue {
            unit: info.model_identifier.clone(),
            name: variable.name.clone(),
            value: binding.value.clone(),
            reason,
        };
        // Every binding is written, one equal to the start value too: the file states what
        // the run was given.
        let value = parse_value(&variable.ty, &binding.value).map_err(bad)?;
        parameters.push(SsvParameter {
            name: variable.name.clone(),
            children: vec![parameter_value(&value)],
        });
    }
    let parameter_bindings = (!parameters.is_empty()).then(|| ParameterBindings {
        bindings: vec![SsdParameterBinding {
            source: None,
            prefix: None,
            values: Some(ParameterValues {
                set: ParameterSet {
                    version: "1.0".into(),
                    name: format!("{instance}-parameters"),
                    parameters: Parameters { parameters },
                },
            }),
        }],
    });
    Ok(SsdComponent {
        name: instance.clone(),
        kind: Some(FMU_TYPE.into()),
        source,
        connectors: (!connectors.is_empty()).then_some(Connectors { connectors }),
        parameter_bindings,
    })
}

fn oms_annotation(simulation: OmsSimulationInformation) -> Annotations {
    Annotations {
        annotations: vec![Annotation {
            kind: OMS_ANNOTATION.into(),
            oms: Some(OmsAnnotations {
                simulation: Some(simulation),
            }),
        }],
    }
}

/// OMSimulator's annotation for a weakly coupled system stepped at `step_size`: without it,
/// OMSimulator 3.0 cannot tell the system's type and refuses the file.
fn oms_system_annotations(step_size: f64) -> Annotations {
    oms_annotation(OmsSimulationInformation {
        fixed_step: Some(OmsFixedStepMaster {
            description: "oms-ma".into(),
            step_size: model_description::format_double(step_size),
        }),
        ..OmsSimulationInformation::default()
    })
}

/// OMSimulator's annotation on the default experiment: OMSimulator 3.0 warns ("wrong/deprecated
/// content") about a default experiment without one.
fn oms_experiment_annotations(system: &str) -> Annotations {
    oms_annotation(OmsSimulationInformation {
        result_file: Some(format!("{system}_res.csv")),
        logging_interval: Some("0".into()),
        buffer_size: Some("1".into()),
        signal_filter: Some(".*".into()),
        ..OmsSimulationInformation::default()
    })
}

/// The fixed step of OMSimulator's annotation on the system, if there is one.
fn oms_step_size(path: &Path, system: &SsdSystem) -> Result<Option<f64>> {
    let step = system
        .annotations
        .iter()
        .flat_map(|a| &a.annotations)
        .filter(|a| a.kind == OMS_ANNOTATION)
        .find_map(|a| a.oms.as_ref()?.simulation.as_ref()?.fixed_step.as_ref());
    step.map(|s| {
        model_description::parse_double(&s.step_size)
            .map_err(|e| ssp_error(path, format!("oms:FixedStepMaster stepSize: {e}")))
    })
    .transpose()
}

/// The `SystemStructure.ssd` text of `system`.
pub fn system_structure(system: &System, experiment: SspExperiment) -> Result<String> {
    let sources = resource_names(system)?;
    let components = sources
        .into_iter()
        .enumerate()
        .map(|(i, source)| component(system, i, source))
        .collect::<Result<Vec<_>>>()?;
    let enumerations = enumerations(system);
    let connections: Vec<SsdConnection> = system
        .connections()
        .iter()
        .map(|c| SsdConnection {
            start_element: Some(c.from.instance.clone()),
            start_connector: c.from.variable.clone(),
            end_element: Some(c.to.instance.clone()),
            end_connector: c.to.variable.clone(),
        })
        .collect();
    let ssd = Ssd {
        xmlns_ssd: NS_SSD.into(),
        xmlns_ssc: NS_SSC.into(),
        xmlns_ssv: NS_SSV.into(),
        xmlns_oms: NS_OMS.into(),
        version: "1.0".into(),
        name: system.name.clone(),
        system: Some(SsdSystem {
            name: system.name.clone(),
            elements: (!components.is_empty()).then(|| Elements {
                elements: components.into_iter().map(Element::Component).collect(),
            }),
            connections: (!connections.is_empty()).then_some(Connections { connections }),
            annotations: experiment.step_size.map(oms_system_annotations),
        }),
        enumerations: (!enumerations.is_empty()).then_some(Enumerations { enumerations }),
        default_experiment: (experiment.start_time.is_some() || experiment.stop_time.is_some())
            .then(|| SsdDefaultExperiment {
                start_time: experiment.start_time.map(model_description::format_double),
                stop_time: experiment.stop_time.map(model_description::format_double),
                annotations: Some(oms_experiment_annotations(&system.name)),
            }),
    };
    let mut body = String::new();
    let mut serializer =
        quick_xml::se::Serializer::with_root(&mut body, Some("ssd:SystemStructureDescription"))
            .map_err(|e| ssp_error(Path::new(SSD_NAME), e.to_string()))?;
    serializer.indent(' ', 2);
    ssd.serialize(serializer)
        .map_err(|e| ssp_error(Path::new(SSD_NAME), e.to_string()))?;
    Ok(format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
    ))
}

/// Writes `system` as an `.ssp` file at `path`: `SystemStructure.ssd` and every unit's `.fmu`.
pub fn write(system: &System, experiment: SspExperiment, path: &Path) -> Result<()> {
    let ssd = system_structure(system, experiment)?;
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let zip_error = |source| Error::Zip {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file(SSD_NAME, options).map_err(zip_error)?;
    zip.write_all(ssd.as_bytes()).map_err(io)?;
    let mut written: Vec<String> = Vec::new();
    for (name, (_, fmu)) in resource_names(system)?.into_iter().zip(system.elements()) {
        if written.contains(&name) {
            continue;
        }
        let bytes = std::fs::read(fmu.source()).map_err(|source| Error::Io {
            path: fmu.source().to_owned(),
            source,
        })?;
        // Already compressed: store as is.
        let stored = options.compression_method(zip::CompressionMethod::Stored);
        zip.start_file(name.as_str(), stored).map_err(zip_error)?;
        zip.write_all(&bytes).map_err(io)?;
        written.push(name);
    }
    zip.finish().map_err(zip_error)?;
    Ok(())
}
