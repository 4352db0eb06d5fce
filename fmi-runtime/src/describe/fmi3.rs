//! The FMI 3.0 modelDescription.xml and instantiation token, from the same checked rows as FMI
//! 2.0's: each [`crate::arrays`] variable is one `<Float64>` (`<Int32>`, `<Boolean>`,
//! `<String>`, `<Enumeration>`) element with its `<Dimension>`s, `time` is the independent
//! variable, the event indicators are local variables, and ModelStructure names whole
//! variables by value reference. Where the elements of one array disagree on a declared type,
//! unit, bound or nominal (RbfSmc's centres `c[d,j]`, one unit per network input d), the array
//! carries none of them: the FMU still refuses out-of-range elements one by one.

use std::collections::BTreeSet;

use model_description as md;
use model_description::fmi3 as md3;

use super::common::*;
use crate::arrays::{Layout, Source, Variable3};
use crate::model::CoSimModel;

/// The checked rows, their FMI 3.0 variables, and the row of each name.
struct Described {
    rows: Vec<Row>,
    layout: Layout,
}

impl Described {
    fn of<M: CoSimModel>() -> Result<Self, DescribeError> {
        let mut rows = describe_rows::<M>()?;
        super::me::link_derivatives::<M>(&mut rows)?;
        let all = crate::rows::all_rows::<M>();
        let indicators = M::MODEL_EXCHANGE
            .map(|me| (me.event_indicator_names)())
            .unwrap_or_default();
        let layout = Layout::new(&all, &indicators).map_err(DescribeError::NoArray)?;
        // The derivative rows (the last ones) state their dependencies on the unit's
        // Model Exchange declaration, not on the rows.
        if let Some(me) = M::MODEL_EXCHANGE {
            let first = rows.len() - me.states.len();
            for (row, deps) in rows[first..].iter_mut().zip((me.derivative_dependencies)()) {
                row.depends_on = deps;
            }
        }
        Ok(Self { rows, layout })
    }

    /// The rows of a variable of rows.
    fn rows_of(&self, v: &Variable3) -> &[Row] {
        match v.source {
            Source::Rows { first } => &self.rows[first..first + v.count()],
            _ => &[],
        }
    }

    /// The value reference of the variable a dependency names: a row, or `time`.
    fn known(&self, name: &str, of: &str) -> Result<u32, DescribeError> {
        if name == TIME {
            return self
                .layout
                .by_name(TIME)
                .map(|v| v.vr)
                .ok_or_else(|| DescribeError::NoArray("no time variable".into()));
        }
        let row = self
            .rows
            .iter()
            .position(|r| r.scalar.name == name)
            .ok_or_else(|| DescribeError::BadDependency {
                output: of.to_owned(),
                dependency: name.to_owned(),
                reason: "no such variable",
            })?;
        Ok(self.layout.of_row(row).map_or(row as u32, |(v, _)| v.vr))
    }

    /// The union of the elements' dependencies, as sorted value references.
    fn dependencies<'a>(
        &self,
        of: &str,
        lists: impl Iterator<Item = &'a [String]>,
    ) -> Result<Vec<u32>, DescribeError> {
        let mut set = BTreeSet::new();
        for list in lists {
            for name in list {
                set.insert(self.known(name, of)?);
            }
        }
        Ok(set.into_iter().collect())
    }
}

/// One value shared by every element, or none.
fn common<T: PartialEq + Clone>(mut values: impl Iterator<Item = T>) -> Option<T> {
    let first = values.next()?;
    values.all(|v| v == first).then_some(first)
}

fn causality(c: md::Causality) -> md3::Causality {
    match c {
        md::Causality::Parameter => md3::Causality::Parameter,
        md::Causality::CalculatedParameter => md3::Causality::CalculatedParameter,
        md::Causality::Input => md3::Causality::Input,
        md::Causality::Output => md3::Causality::Output,
        md::Causality::Local => md3::Causality::Local,
        md::Causality::Independent => md3::Causality::Independent,
    }
}

/// The start values of the elements, where they have one.
fn starts<T>(rows: &[Row], of: impl Fn(&md::VariableKind) -> Option<T>) -> Option<Vec<T>> {
    rows.iter().map(|r| of(&r.scalar.kind)).collect()
}

/// The FMI 3.0 element of a variable of rows.
fn variable(d: &Described, v: &Variable3) -> Result<md3::Variable, DescribeError> {
    let rows = d.rows_of(v);
    let first = &rows[0].scalar;
    let kind = match &first.kind {
        md::VariableKind::Real(_) => {
            let reals: Vec<&md::RealVariable> = rows
                .iter()
                .filter_map(|r| match &r.scalar.kind {
                    md::VariableKind::Real(x) => Some(x),
                    _ => None,
                })
                .collect();
            let derivative = match reals[0].derivative {
                Some(index) => Some(state_of(d, v, index as usize - 1)?),
                None => None,
            };
            md3::VariableKind::Float64(md3::FloatVariable {
                unit: common(reals.iter().map(|r| r.unit.clone())).flatten(),
                min: common(reals.iter().map(|r| r.min)).flatten(),
                max: common(reals.iter().map(|r| r.max)).flatten(),
                nominal: common(reals.iter().map(|r| r.nominal)).flatten(),
                start: starts(rows, |k| match k {
                    md::VariableKind::Real(x) => x.start,
                    _ => None,
                }),
                derivative,
                ..Default::default()
            })
        }
        md::VariableKind::Integer(_) => md3::VariableKind::Int32(md3::IntegerVariable {
            min: common(rows.iter().map(|r| match &r.scalar.kind {
                md::VariableKind::Integer(x) => x.min,
                _ => None,
            }))
            .flatten(),
            max: common(rows.iter().map(|r| match &r.scalar.kind {
                md::VariableKind::Integer(x) => x.max,
                _ => None,
            }))
            .flatten(),
            start: starts(rows, |k| match k {
                md::VariableKind::Integer(x) => x.start,
                _ => None,
            }),
            ..Default::default()
        }),
        md::VariableKind::Boolean(_) => md3::VariableKind::Boolean(md3::BooleanVariable {
            start: starts(rows, |k| match k {
                md::VariableKind::Boolean(x) => x.start,
                _ => None,
            }),
        }),
        md::VariableKind::String(_) => md3::VariableKind::String(md3::StringVariable {
            start: starts(rows, |k| match k {
                md::VariableKind::String(x) => x.start.clone(),
                _ => None,
            })
            .unwrap_or_default(),
        }),
        md::VariableKind::Enumeration(_) => md3::VariableKind::Enumeration(md3::IntegerVariable {
            start: starts(rows, |k| match k {
                md::VariableKind::Enumeration(x) => x.start.map(i64::from),
                _ => None,
            }),
            ..Default::default()
        }),
    };
    let mut declared_type = common(rows.iter().map(|r| declared_type(&r.scalar.kind))).flatten();
    let mut kind = kind;
    // A bare unit travels as a type named after it (see `unit_types`).
    if let md3::VariableKind::Float64(f) = &mut kind
        && declared_type.is_none()
    {
        declared_type = f.unit.take();
    }
    let mut out = md3::Variable::new(v.name.clone(), v.vr, kind);
    out.description = Some(v.description.clone());
    out.causality = causality(first.causality);
    out.variability = Some(first.variability);
    out.initial = first.initial;
    out.declared_type = declared_type;
    out.dimensions = v
        .dims
        .iter()
        .map(|&n| md3::Dimension::Fixed(n as u64))
        .collect();
    Ok(out)
}

fn declared_type(kind: &md::VariableKind) -> Option<String> {
    match kind {
        md::VariableKind::Real(x) => x.declared_type.clone(),
        md::VariableKind::Enumeration(x) => Some(x.declared_type.clone()),
        _ => None,
    }
}

/// The value reference of the state a derivative variable `v` is of: the state row `row` must
/// be the first element of a variable whose elements are the derivative's, in order.
fn state_of(d: &Described, v: &Variable3, row: usize) -> Result<u32, DescribeError> {
    let Some((state, 0)) = d.layout.of_row(row) else {
        return Err(DescribeError::NoArray(format!(
            "{} is not the derivative of a whole state variable",
            v.name
        )));
    };
    let aligned = state.count() == v.count()
        && d.rows_of(v).iter().enumerate().all(|(k, r)| {
            matches!(&r.scalar.kind, md::VariableKind::Real(x)
                if x.derivative == Some((row + k + 1) as u32))
        });
    if !aligned {
        return Err(DescribeError::NoArray(format!(
            "the elements of {} are not the derivatives of {}'s elements in order",
            v.name, state.name
        )));
    }
    Ok(state.vr)
}

/// A Float64 variable FMI 2.0 has no row for: `time` or an event indicator.
fn extra(v: &Variable3) -> md3::Variable {
    let mut out = md3::Variable::new(
        v.name.clone(),
        v.vr,
        md3::VariableKind::Float64(Default::default()),
    );
    out.description = Some(v.description.clone());
    out.variability = Some(md::Variability::Continuous);
    out.dimensions = v
        .dims
        .iter()
        .map(|&n| md3::Dimension::Fixed(n as u64))
        .collect();
    match v.source {
        Source::Time => out.causality = md3::Causality::Independent,
        _ => {
            out.causality = md3::Causality::Local;
            out.initial = Some(md::Initial::Calculated);
        }
    }
    out
}

/// `Output`, `ContinuousStateDerivative`, `InitialUnknown` and `EventIndicator`, whole
/// variables, their dependencies the union of their elements'.
fn model_structure(d: &Described) -> Result<md3::ModelStructure, DescribeError> {
    let mut s = md3::ModelStructure::default();
    for v in &d.layout.vars {
        match v.source {
            Source::Rows { .. } => {}
            Source::EventIndicators { .. } => {
                s.event_indicators.push(md3::Unknown {
                    value_reference: v.vr,
                    dependencies: None,
                    dependencies_kind: None,
                });
                continue;
            }
            Source::Time => continue,
        }
        let rows = d.rows_of(v);
        let first = &rows[0].scalar;
        let unknown = |deps| md3::Unknown {
            value_reference: v.vr,
            dependencies: deps,
            dependencies_kind: None,
        };
        let is_derivative =
            matches!(&first.kind, md::VariableKind::Real(x) if x.derivative.is_some());
        if first.causality == md::Causality::Output || is_derivative {
            let deps = d.dependencies(&v.name, rows.iter().map(|r| r.depends_on.as_slice()))?;
            if is_derivative {
                s.continuous_state_derivatives.push(unknown(Some(deps)));
            } else {
                s.outputs.push(unknown(Some(deps)));
            }
        }
        if is_initial_unknown(first) {
            let lists: Option<Vec<&[String]>> = rows
                .iter()
                .map(|r| r.initial_depends_on.as_deref())
                .collect();
            let deps = match lists {
                Some(lists) => Some(d.dependencies(&v.name, lists.into_iter())?),
                None => None,
            };
            s.initial_unknowns.push(unknown(deps));
        }
    }
    Ok(s)
}

/// The FMI 2.0 units (same SI decomposition) in FMI 3.0's element.
fn unit3(u: md::Unit) -> md3::Unit {
    md3::Unit {
        name: u.name,
        base_unit: u.base_unit,
        display_units: u
            .display_units
            .into_iter()
            .map(|d| md3::DisplayUnit {
                name: d.name,
                factor: d.factor,
                offset: d.offset,
                inverse: false,
            })
            .collect(),
    }
}

/// The FMI 2.0 type definitions in FMI 3.0's elements (Real as Float64).
fn type3(t: md::SimpleType) -> md3::TypeDefinition {
    let kind = match t.kind {
        md::SimpleTypeKind::Real(r) => md3::TypeKind::Float64(md3::FloatType {
            quantity: r.quantity,
            unit: r.unit,
            display_unit: r.display_unit,
            min: r.min,
            max: r.max,
            nominal: r.nominal,
            ..Default::default()
        }),
        md::SimpleTypeKind::Integer(i) => md3::TypeKind::Int32(md3::IntegerType {
            quantity: i.quantity,
            min: i.min,
            max: i.max,
        }),
        md::SimpleTypeKind::Enumeration(e) => md3::TypeKind::Enumeration(md3::EnumerationType {
            quantity: e.quantity,
            items: e
                .items
                .into_iter()
                .map(|it| md3::Item {
                    name: it.name,
                    value: i64::from(it.value),
                    description: it.description,
                })
                .collect(),
            ..Default::default()
        }),
        md::SimpleTypeKind::Boolean => md3::TypeKind::Boolean,
        md::SimpleTypeKind::String => md3::TypeKind::String,
    };
    md3::TypeDefinition {
        name: t.name,
        description: t.description,
        kind,
    }
}

/// A type per unit that a variable gives without a declared type, named after the unit: FMI 3.0
/// allows a `unit` on the variable too, but strict importers (the `fmi` crate's) refuse it
/// there, and a type says the same.
fn unit_types(
    variables: &[md3::Variable],
    known: &[md3::TypeDefinition],
) -> Vec<md3::TypeDefinition> {
    let mut out: Vec<md3::TypeDefinition> = Vec::new();
    for v in variables {
        let Some(name) = &v.declared_type else {
            continue;
        };
        let taken = known.iter().chain(&out).any(|t| &t.name == name);
        if !taken {
            out.push(md3::TypeDefinition {
                name: name.clone(),
                description: None,
                kind: md3::TypeKind::Float64(md3::FloatType {
                    unit: Some(name.clone()),
                    ..Default::default()
                }),
            });
        }
    }
    out
}

/// The FMI 3.0 description with an empty token and no generation date: the token's input.
fn content<M: CoSimModel>() -> Result<md3::ModelDescription, DescribeError> {
    let d = Described::of::<M>()?;
    let v2 = super::fmi2::content::<M>()?;
    let mut variables = Vec::with_capacity(d.layout.vars.len());
    for v in &d.layout.vars {
        variables.push(match v.source {
            Source::Rows { .. } => variable(&d, v)?,
            _ => extra(v),
        });
    }
    let flags = |v2: &md::CoSimulation| md3::CoSimulation {
        model_identifier: v2.model_identifier.clone(),
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivatives: true,
        provides_adjoint_derivatives: true,
        can_handle_variable_communication_step_size: v2.can_handle_variable_communication_step_size,
        ..Default::default()
    };
    Ok(md3::ModelDescription {
        fmi_version: "3.0".to_owned(),
        model_name: v2.model_name,
        instantiation_token: String::new(),
        description: v2.description,
        version: v2.version,
        generation_tool: v2.generation_tool,
        variable_naming_convention: v2.variable_naming_convention,
        model_exchange: v2.model_exchange.map(|me| md3::ModelExchange {
            model_identifier: me.model_identifier,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            ..Default::default()
        }),
        co_simulation: v2.co_simulation.as_ref().map(flags),
        unit_definitions: v2.unit_definitions.into_iter().map(unit3).collect(),
        type_definitions: {
            let mut types: Vec<md3::TypeDefinition> =
                v2.type_definitions.into_iter().map(type3).collect();
            types.extend(unit_types(&variables, &types));
            types
        },
        log_categories: v2
            .log_categories
            .into_iter()
            .map(|c| md3::Category {
                description: c.description.map(|d| d.replace("fmi2", "fmi3")),
                ..c
            })
            .collect(),
        default_experiment: v2.default_experiment,
        model_structure: model_structure(&d)?,
        model_variables: variables,
        ..Default::default()
    })
}

fn token_of(content: &md3::ModelDescription) -> Result<String, DescribeError> {
    Ok(name_based_uuid(&content.to_xml()?))
}

/// The FMI 3.0 model description of `M`, or why the table cannot be described.
/// `generation_date_and_time` as for [`super::try_model_description`].
pub fn try_model_description3<M: CoSimModel>(
    generation_date_and_time: &str,
) -> Result<md3::ModelDescription, DescribeError> {
    let mut description = content::<M>()?;
    description.instantiation_token = token_of(&description)?;
    description.generation_date_and_time =
        (!generation_date_and_time.is_empty()).then(|| generation_date_and_time.to_owned());
    Ok(description)
}

/// The instantiationToken of `M`'s FMI 3.0 description: a name-based UUID of its content, as
/// the FMI 2.0 GUID is of FMI 2.0's.
///
/// # Panics
/// When the table cannot be described (a unit declaration bug).
pub fn instantiation_token<M: CoSimModel>() -> String {
    content::<M>()
        .and_then(|c| token_of(&c))
        .unwrap_or_else(|e| panic!("{}: cannot compute the token: {e}", M::MODEL_IDENTIFIER))
}
