//! The master's view of a unit: the parts of its model description a master needs (variables by
//! name and value reference, output dependencies, the co-simulation identifier, the default
//! experiment), taken from the `model-description` crate in one place.

use std::collections::HashMap;
use std::fmt;

use crate::status::ValueReference;

/// The base type of a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    String,
    /// An enumeration, with its declared type.
    Enumeration(Enumeration),
}

/// A declared enumeration type: its name in the description's TypeDefinitions and its items.
#[derive(Debug, Clone, PartialEq)]
pub struct Enumeration {
    pub name: String,
    /// (item name, value), in declaration order.
    pub items: Vec<(String, i32)>,
}

impl Enumeration {
    /// The value of the item named `name`.
    pub fn value_of(&self, name: &str) -> Option<i32> {
        self.items.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

impl VariableType {
    /// The FMI element name (`Real`, `Integer`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration(_) => "Enumeration",
        }
    }

    /// Whether values can move over a connection between the two types (enumerations travel as
    /// integers).
    pub fn connectable_to(&self, other: &Self) -> bool {
        use VariableType::*;
        matches!(
            (self, other),
            (Real, Real)
                | (Boolean, Boolean)
                | (String, String)
                | (Integer | Enumeration(_), Integer | Enumeration(_))
        )
    }
}

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    /// Parses the attribute value; `None` for anything FMI 2.0 does not define.
    pub fn parse(text: &str) -> Option<Self> {
        Some(match text {
            "parameter" => Self::Parameter,
            "calculatedParameter" => Self::CalculatedParameter,
            "input" => Self::Input,
            "output" => Self::Output,
            "local" => Self::Local,
            "independent" => Self::Independent,
            _ => return None,
        })
    }
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
        })
    }
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: ValueReference,
    pub ty: VariableType,
    pub causality: Causality,
    /// `constant`, `fixed`, `tunable`, `discrete` or `continuous`.
    pub variability: String,
    /// The start value as written in the description, if any.
    pub start: Option<String>,
    pub description: Option<String>,
}

/// A declared output and what it depends on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDependencies {
    /// Index into [`UnitInfo::variables`].
    pub output: usize,
    /// Indices into [`UnitInfo::variables`]; `None` when the description leaves the dependencies
    /// out, which FMI 2.0 defines as "depends on every known" (so: on every input).
    pub dependencies: Option<Vec<usize>>,
}

/// `DefaultExperiment` (seconds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// What the master knows about a unit.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitInfo {
    pub model_name: String,
    /// The co-simulation `modelIdentifier`: the binary's file stem.
    pub model_identifier: String,
    pub guid: String,
    pub variables: Vec<Variable>,
    pub outputs: Vec<OutputDependencies>,
    pub default_experiment: DefaultExperiment,
    by_name: HashMap<String, usize>,
}

impl UnitInfo {
    /// Assembles the view and its name index.
    pub fn new(
        model_name: String,
        model_identifier: String,
        guid: String,
        variables: Vec<Variable>,
        outputs: Vec<OutputDependencies>,
        default_experiment: DefaultExperiment,
    ) -> Self {
        let by_name = variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Self {
            model_name,
            model_identifier,
            guid,
            variables,
            outputs,
            default_experiment,
            by_name,
        }
    }

    /// The index of the variable named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// The variable named `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.index_of(name).map(|i| &self.variables[i])
    }

    /// Indices of the inputs output `output` (a variable index) depends on directly.
    /// An output not listed in `ModelStructure` is taken to depend on every input, as is one
    /// whose dependencies are not given.
    pub fn feedthrough_inputs(&self, output: usize) -> Vec<usize> {
        let all_inputs = || {
            self.variables
                .iter()
                .enumerate()
                .filter(|(_, v)| v.causality == Causality::Input)
                .map(|(i, _)| i)
                .collect()
        };
        match self.outputs.iter().find(|o| o.output == output) {
            Some(OutputDependencies {
                dependencies: Some(deps),
                ..
            }) => deps
                .iter()
                .copied()
                .filter(|&d| self.variables.get(d).map(|v| v.causality) == Some(Causality::Input))
                .collect(),
            _ => all_inputs(),
        }
    }

    /// Indices of every output variable.
    pub fn output_indices(&self) -> Vec<usize> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, _)| i)
            .collect()
    }
}

/// Reads the bytes of `modelDescription.xml` (of the unit at `path`, named in errors) into the
/// master's view and the full description.
pub fn from_bytes(
    bytes: &[u8],
    path: &std::path::Path,
) -> crate::error::Result<(UnitInfo, model_description::ModelDescription)> {
    use crate::error::Error;
    use model_description as md;

    let malformed = |message: String| Error::ModelDescription {
        path: path.to_owned(),
        message,
    };
    let description = md::utf8_text(bytes)
        .and_then(md::ModelDescription::from_xml)
        .map_err(|e| malformed(e.to_string()))?;
    description
        .validate()
        .map_err(|e| malformed(e.to_string()))?;
    let Some(co_simulation) = &description.co_simulation else {
        return Err(Error::NotCoSimulation {
            path: path.to_owned(),
            unit: description.model_name.clone(),
        });
    };
    // The identifier names the binary, binaries/linux64/<modelIdentifier>.so: it must be a plain
    // file name, or the messages would name no unit and a hostile one could load a library
    // outside the FMU.
    let identifier = co_simulation.model_identifier.as_str();
    if identifier.is_empty() || identifier.contains(['/', '\\', '\0']) {
        return Err(malformed(format!(
            "CoSimulation modelIdentifier `{identifier}` is not a plain file name"
        )));
    }

    let mut variables = Vec::with_capacity(description.model_variables.len());
    for variable in &description.model_variables {
        let (ty, start) = match &variable.kind {
            md::VariableKind::Real(v) => (VariableType::Real, v.start.map(md::format_double)),
            md::VariableKind::Integer(v) => (VariableType::Integer, v.start.map(|s| s.to_string())),
            md::VariableKind::Boolean(v) => (VariableType::Boolean, v.start.map(|s| s.to_string())),
            md::VariableKind::String(v) => (VariableType::String, v.start.clone()),
            md::VariableKind::Enumeration(v) => {
                let items = match description.type_definition(&v.declared_type) {
                    Some(md::SimpleType {
                        kind: md::SimpleTypeKind::Enumeration(def),
                        ..
                    }) => def
                        .items
                        .iter()
                        .map(|item| (item.name.clone(), item.value))
                        .collect(),
                    _ => {
                        return Err(malformed(format!(
                            "variable `{}` declares enumeration type `{}`, which is not defined",
                            variable.name, v.declared_type
                        )));
                    }
                };
                (
                    VariableType::Enumeration(Enumeration {
                        name: v.declared_type.clone(),
                        items,
                    }),
                    v.start.map(|s| s.to_string()),
                )
            }
        };
        variables.push(Variable {
            name: variable.name.clone(),
            value_reference: variable.value_reference,
            ty,
            causality: match variable.causality {
                md::Causality::Parameter => Causality::Parameter,
                md::Causality::CalculatedParameter => Causality::CalculatedParameter,
                md::Causality::Input => Causality::Input,
                md::Causality::Output => Causality::Output,
                md::Causality::Local => Causality::Local,
                md::Causality::Independent => Causality::Independent,
            },
            variability: match variable.variability {
                md::Variability::Constant => "constant",
                md::Variability::Fixed => "fixed",
                md::Variability::Tunable => "tunable",
                md::Variability::Discrete => "discrete",
                md::Variability::Continuous => "continuous",
            }
            .to_owned(),
            start,
            description: variable.description.clone(),
        });
    }

    let count = variables.len();
    let to_index = |one_based: u32| -> crate::error::Result<usize> {
        (one_based as usize)
            .checked_sub(1)
            .filter(|&i| i < count)
            .ok_or_else(|| {
                malformed(format!(
                    "ModelStructure index {one_based} is outside 1..={count}"
                ))
            })
    };
    let mut outputs = Vec::new();
    for unknown in &description.model_structure.outputs {
        let dependencies = match &unknown.dependencies {
            None => None,
            Some(list) => Some(
                list.iter()
                    .map(|&d| to_index(d))
                    .collect::<crate::error::Result<Vec<_>>>()?,
            ),
        };
        outputs.push(OutputDependencies {
            output: to_index(unknown.index)?,
            dependencies,
        });
    }

    let default_experiment = description
        .default_experiment
        .as_ref()
        .map(|d| DefaultExperiment {
            start_time: d.start_time,
            stop_time: d.stop_time,
            tolerance: d.tolerance,
            step_size: d.step_size,
        })
        .unwrap_or_default();
    let info = UnitInfo::new(
        description.model_name.clone(),
        co_simulation.model_identifier.clone(),
        description.guid.clone(),
        variables,
        outputs,
        default_experiment,
    );
    Ok((info, description))
}
