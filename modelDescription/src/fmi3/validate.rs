//! What the schema cannot check, checked on reading and before writing.

use std::collections::{HashMap, HashSet};

use super::{
    Causality, Dimension, Error, ModelDescription, TypeDefinition, TypeKind, Unknown, Variability,
    Variable, VariableKind, VariableType, is_fmi3,
};

/// The variables, types and units by name or reference, for checks linear in the size.
struct Index<'a> {
    by_reference: HashMap<u32, &'a Variable>,
    types: HashMap<&'a str, &'a TypeDefinition>,
    units: HashSet<&'a str>,
}

fn invalid<T>(message: String) -> Result<T, Error> {
    Err(Error::Invalid(message))
}

/// `fmiVersion` as the schema spells it: `3.minor[.patch][-suffix]`, no leading zeros.
fn check_version_form(version: &str) -> Result<(), Error> {
    let number = |s: &str| {
        !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) && (s == "0" || !s.starts_with('0'))
    };
    let core = version.split_once('-').map_or(
        version,
        |(core, suffix)| {
            if suffix.is_empty() { "" } else { core }
        },
    );
    let parts: Vec<&str> = core.split('.').collect();
    let ok = parts.len() >= 2
        && parts.len() <= 3
        && parts[0] == "3"
        && parts[1..].iter().all(|p| number(p));
    if ok {
        Ok(())
    } else {
        invalid(format!(
            "fmiVersion \"{version}\" is not of the schema's form 3.minor[.patch][-suffix]"
        ))
    }
}

/// A C identifier: what `modelIdentifier` must be (it names the binary).
fn is_c_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl ModelDescription {
    /// The size of each dimension of `variable` (empty for a scalar): a fixed `start`, or the
    /// start of the UInt64 structural parameter or constant a `valueReference` names.
    pub fn dimension_sizes(&self, variable: &Variable) -> Result<Vec<u64>, Error> {
        dimension_sizes(variable, |vr| self.variable_by_reference(vr))
    }

    /// The number of elements of `variable`: 1 for a scalar, the product of its dimension
    /// sizes for an array.
    pub fn element_count(&self, variable: &Variable) -> Result<u64, Error> {
        element_count(variable, |vr| self.variable_by_reference(vr))
    }

    /// Checks what the schema cannot, and the few schema rules this model can break: an FMI
    /// 3.x version of the schema's form (`3.0`, `3.1.2`, `3.0-dev`); at least one interface
    /// and one variable; modelIdentifiers that are C identifiers; unique names (aliases included), value references, type and unit names
    /// and enumeration items; declared types that exist and are of the variable's type (an
    /// Enumeration must have one); units that exist (where units are defined); dimensions that
    /// resolve, and start values that fill them (one value each, or one for all);
    /// references (`derivative`, `previous`, `clocks`, `ModelStructure`) that name variables of
    /// the right kind; `dependenciesKind` only with `dependencies` and as many; and that
    /// `ModelStructure` lists exactly the outputs.
    pub fn validate(&self) -> Result<(), Error> {
        if !is_fmi3(&self.fmi_version) {
            return Err(Error::UnsupportedVersion(self.fmi_version.clone()));
        }
        check_version_form(&self.fmi_version)?;
        self.validate_interfaces()?;
        self.validate_definitions()?;
        let index = self.validate_variables()?;
        self.validate_structure(&index)
    }

    fn validate_interfaces(&self) -> Result<(), Error> {
        let identifiers = [
            (
                "ModelExchange",
                self.model_exchange.as_ref().map(|i| &i.model_identifier),
            ),
            (
                "CoSimulation",
                self.co_simulation.as_ref().map(|i| &i.model_identifier),
            ),
            (
                "ScheduledExecution",
                self.scheduled_execution
                    .as_ref()
                    .map(|i| &i.model_identifier),
            ),
        ];
        let mut any = false;
        for (interface, identifier) in identifiers {
            let Some(identifier) = identifier else {
                continue;
            };
            any = true;
            if identifier.is_empty() {
                return invalid(format!("<{interface}> has no modelIdentifier"));
            }
            if !is_c_identifier(identifier) {
                return invalid(format!(
                    "<{interface}> has modelIdentifier \"{identifier}\", which is not a C identifier"
                ));
            }
        }
        if !any {
            return invalid(
                "the description has none of <ModelExchange>, <CoSimulation>, <ScheduledExecution>"
                    .into(),
            );
        }
        Ok(())
    }

    fn validate_definitions(&self) -> Result<(), Error> {
        unique(
            self.unit_definitions.iter().map(|u| u.name.as_str()),
            |name| format!("two units are called `{name}`"),
        )?;
        unique(
            self.type_definitions.iter().map(|t| t.name.as_str()),
            |name| format!("two type definitions are called `{name}`"),
        )?;
        for t in &self.type_definitions {
            if let TypeKind::Enumeration(e) = &t.kind {
                if e.items.is_empty() {
                    return invalid(format!("<EnumerationType> `{}` has no <Item>", t.name));
                }
                let items = format!("two items of `{}`", t.name);
                unique(e.items.iter().map(|i| i.name.as_str()), |name| {
                    format!("{items} are called `{name}`")
                })?;
                unique(e.items.iter().map(|i| i.value), |value| {
                    format!("{items} have the value {value}")
                })?;
            }
        }
        Ok(())
    }

    /// The per-variable checks; returns the variables by value reference.
    fn validate_variables(&self) -> Result<Index<'_>, Error> {
        if self.model_variables.is_empty() {
            return invalid("<ModelVariables> holds no variable".into());
        }
        unique(
            self.model_variables.iter().flat_map(Variable::names),
            |name| format!("two variables are called `{name}` (names and aliases are unique)"),
        )?;
        let mut by_reference = HashMap::new();
        for v in &self.model_variables {
            if let Some(other) = by_reference.insert(v.value_reference, v) {
                return invalid(format!(
                    "`{}` and `{}` have the same value reference {}",
                    other.name, v.name, v.value_reference
                ));
            }
        }
        let index = Index {
            by_reference,
            types: self
                .type_definitions
                .iter()
                .map(|t| (t.name.as_str(), t))
                .collect(),
            units: self
                .unit_definitions
                .iter()
                .map(|u| u.name.as_str())
                .collect(),
        };
        for v in &self.model_variables {
            self.validate_variable(v, &index)?;
        }
        Ok(index)
    }

    fn validate_variable(&self, v: &Variable, index: &Index<'_>) -> Result<(), Error> {
        let name = &v.name;
        let element = v.variable_type();
        match &v.declared_type {
            Some(t) => match index.types.get(t.as_str()) {
                None => return invalid(format!("`{name}` refers to undeclared type `{t}`")),
                Some(d) if d.kind.variable_type() != element => {
                    return invalid(format!(
                        "`{name}` is a {element}, but its declared type `{t}` is a {}Type",
                        d.kind.variable_type()
                    ));
                }
                Some(_) => {}
            },
            None if element == VariableType::Enumeration => {
                return invalid(format!("Enumeration `{name}` has no declaredType"));
            }
            None => {}
        }
        if let Some(unit) = v.kind.unit()
            && !index.units.is_empty()
            && !index.units.contains(unit)
        {
            return invalid(format!("`{name}` has undefined unit `{unit}`"));
        }
        if !element.is_float() && v.aliases.iter().any(|a| a.display_unit.is_some()) {
            return invalid(format!(
                "`{name}` is a {element}: its aliases cannot have a displayUnit"
            ));
        }
        let refers = |attribute: &str, vr: u32| match index.by_reference.get(&vr) {
            Some(target) => Ok(*target),
            None => invalid(format!(
                "`{name}` has {attribute} {vr}, which no variable has"
            )),
        };
        if let Some(vr) = v.kind.derivative()
            && !refers("derivative", vr)?.variable_type().is_float()
        {
            return invalid(format!(
                "`{name}` is the derivative of {vr}, which is not a Float"
            ));
        }
        if let Some(vr) = v.previous {
            refers("previous", vr)?;
        }
        for &vr in v.clocks.iter().flatten() {
            if refers("clock", vr)?.variable_type() != VariableType::Clock {
                return invalid(format!("`{name}` lists clock {vr}, which is not a Clock"));
            }
        }
        if element == VariableType::Clock {
            if v.is_array()
                || v.initial.is_some()
                || v.intermediate_update.is_some()
                || v.previous.is_some()
            {
                return invalid(format!(
                    "Clock `{name}` cannot have dimensions, initial, intermediateUpdate or previous"
                ));
            }
            return Ok(());
        }
        let count = element_count(v, |vr| index.by_reference.get(&vr).copied())?;
        if let Some(given) = v.kind.start_count() {
            let given = given as u64;
            if given != count && given != 1 {
                let elements = if count == 1 { "element" } else { "elements" };
                return invalid(format!(
                    "`{name}` has {given} start values for {count} {elements} (give one each, or one for all)"
                ));
            }
        }
        Ok(())
    }

    fn validate_structure(&self, index: &Index<'_>) -> Result<(), Error> {
        let by_reference = &index.by_reference;
        let structure = &self.model_structure;
        let lists: [(&str, &[Unknown]); 5] = [
            ("Output", &structure.outputs),
            (
                "ContinuousStateDerivative",
                &structure.continuous_state_derivatives,
            ),
            ("ClockedState", &structure.clocked_states),
            ("InitialUnknown", &structure.initial_unknowns),
            ("EventIndicator", &structure.event_indicators),
        ];
        for (element, unknowns) in lists {
            for u in unknowns {
                let vr = u.value_reference;
                let Some(variable) = by_reference.get(&vr) else {
                    return invalid(format!(
                        "ModelStructure <{element}> has valueReference {vr}, which no variable has"
                    ));
                };
                let name = &variable.name;
                if let Some(unknown) = u
                    .dependencies
                    .iter()
                    .flatten()
                    .find(|d| !by_reference.contains_key(d))
                {
                    return invalid(format!(
                        "ModelStructure <{element}> `{name}` depends on value reference {unknown}, which no variable has"
                    ));
                }
                match (&u.dependencies, &u.dependencies_kind) {
                    (None, Some(_)) => {
                        return invalid(format!(
                            "ModelStructure <{element}> `{name}` has dependenciesKind without dependencies"
                        ));
                    }
                    (Some(deps), Some(kinds)) if deps.len() != kinds.len() => {
                        return invalid(format!(
                            "ModelStructure <{element}> `{name}` has {} dependencies but {} dependenciesKind",
                            deps.len(),
                            kinds.len()
                        ));
                    }
                    _ => {}
                }
                if element == "ContinuousStateDerivative" && variable.kind.derivative().is_none() {
                    return invalid(format!(
                        "ModelStructure <ContinuousStateDerivative> `{name}` has no derivative attribute"
                    ));
                }
            }
        }
        // Exactly the outputs, each once (every reference resolves: checked above).
        let mut listed = HashSet::new();
        for (u, variable) in structure
            .outputs
            .iter()
            .filter_map(|u| Some((u, *by_reference.get(&u.value_reference)?)))
        {
            if variable.causality != Causality::Output {
                return invalid(format!(
                    "ModelStructure lists `{}` as an <Output>, but its causality is not output",
                    variable.name
                ));
            }
            if !listed.insert(u.value_reference) {
                return invalid(format!(
                    "ModelStructure lists the <Output> `{}` twice",
                    variable.name
                ));
            }
        }
        if let Some(missing) = self
            .model_variables
            .iter()
            .find(|v| v.causality == Causality::Output && !listed.contains(&v.value_reference))
        {
            return invalid(format!(
                "`{}` has causality output, but ModelStructure lists no <Output> for it",
                missing.name
            ));
        }
        Ok(())
    }
}

/// [`ModelDescription::dimension_sizes`], finding variables with `find`.
fn dimension_sizes<'a>(
    variable: &Variable,
    find: impl Fn(u32) -> Option<&'a Variable>,
) -> Result<Vec<u64>, Error> {
    variable
        .dimensions
        .iter()
        .map(|d| match *d {
            Dimension::Fixed(n) => Ok(n),
            Dimension::Reference(vr) => dimension_size(variable, vr, find(vr)),
        })
        .collect()
}

/// [`ModelDescription::element_count`], finding variables with `find`.
fn element_count<'a>(
    variable: &Variable,
    find: impl Fn(u32) -> Option<&'a Variable>,
) -> Result<u64, Error> {
    dimension_sizes(variable, find)?
        .into_iter()
        .try_fold(1u64, |count, size| count.checked_mul(size))
        .ok_or_else(|| {
            Error::Invalid(format!(
                "`{}` has more elements than a u64 counts",
                variable.name
            ))
        })
}

/// The size the `<Dimension valueReference="vr">` of `variable` gives, `size` being the
/// variable with that reference.
fn dimension_size(variable: &Variable, vr: u32, size: Option<&Variable>) -> Result<u64, Error> {
    let at = || {
        format!(
            "a <Dimension> of `{}` refers to value reference {vr}",
            variable.name
        )
    };
    let Some(size) = size else {
        return invalid(format!("{}, which no variable has", at()));
    };
    let VariableKind::UInt64(parameter) = &size.kind else {
        return invalid(format!(
            "{}: `{}` is a {}, not a UInt64",
            at(),
            size.name,
            size.variable_type()
        ));
    };
    if size.causality != Causality::StructuralParameter
        && size.variability != Some(Variability::Constant)
    {
        return invalid(format!(
            "{}: `{}` is neither a structural parameter nor a constant",
            at(),
            size.name
        ));
    }
    if size.is_array() {
        return invalid(format!("{}: `{}` is itself an array", at(), size.name));
    }
    match parameter.start.as_deref() {
        Some(&[n]) => Ok(n),
        _ => invalid(format!(
            "{}: `{}` has no single start value to give the size",
            at(),
            size.name
        )),
    }
}

/// Fails with `twice(value)` for the first value `values` holds twice.
fn unique<T: std::hash::Hash + Eq>(
    values: impl IntoIterator<Item = T>,
    twice: impl Fn(T) -> String,
) -> Result<(), Error> {
    let mut seen = HashSet::new();
    for value in values {
        if seen.contains(&value) {
            return invalid(twice(value));
        }
        seen.insert(value);
    }
    Ok(())
}
