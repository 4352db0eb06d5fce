//! Helpers that build variable tables and check the values their setters receive, shared by
//! every unit of this crate (one copy, so that every unit names variables, words its range
//! errors and refuses late changes of fixed parameters the same way).
//!
//! Error messages always start with the variable's name and say the allowed range, as
//! docs/FMI.md section 1 ("Refused values") promises.

use fmi_runtime::{Causality, Getter, Setter, Value, VarType, Variability, Variable};

/// Range text of a parameter that must be > 0.
pub const POSITIVE: &str = "must be > 0 and finite";
/// Range text of a parameter that must be >= 0.
pub const NON_NEGATIVE: &str = "must be >= 0 and finite";

/// `base[i]` with a 0-based `i` written 1-based, e.g. `elem("q", 0)` shows as `q[1]`.
///
/// A name that is only formatted when shown: the setters pass it to the checks below on every
/// call, and a set must not allocate (only an error message does).
#[inline]
pub fn elem(base: &str, i: usize) -> Elem<'_> {
    Elem(base, i)
}

/// The name `base[i + 1]`, see [`elem`].
#[derive(Clone, Copy, Debug)]
pub struct Elem<'a>(&'a str, usize);

impl std::fmt::Display for Elem<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]", self.0, self.1 + 1)
    }
}

/// A finite Real, or an error naming the variable.
#[inline]
pub fn finite_real(name: impl std::fmt::Display, v: Value) -> Result<f64, String> {
    match v {
        Value::Real(x) if x.is_finite() => Ok(x),
        Value::Real(x) => Err(format!("{name} = {x} is not allowed: must be finite")),
        other => Err(format!("{name} is a Real variable, got {other:?}")),
    }
}

/// A finite Real for which `ok` holds, or an error naming the variable and `range` (the text
/// of the allowed range, e.g. [`POSITIVE`]).
pub fn real_in(
    name: impl std::fmt::Display,
    v: Value,
    ok: fn(f64) -> bool,
    range: &str,
) -> Result<f64, String> {
    let x = finite_real(&name, v)?;
    if ok(x) {
        Ok(x)
    } else {
        Err(format!("{name} = {x} is out of range: {range}"))
    }
}

/// The value of an Integer or Enumeration variable, or an error naming the variable.
pub fn integer(name: impl std::fmt::Display, v: Value) -> Result<i32, String> {
    match v {
        Value::Integer(x) => Ok(x),
        other => Err(format!(
            "{name} is an Integer/Enumeration variable, got {other:?}"
        )),
    }
}

/// A Real type without bounds: `declared` names a declared type (e.g. "Angle"), `unit` is the
/// variable's own unit when it has none.
pub fn real_type(declared: Option<&'static str>, unit: Option<&'static str>) -> VarType {
    bounded(declared, unit, None, None)
}

/// A Real type with the model description's `min`/`max` (the setters check the same range).
pub fn bounded(
    declared: Option<&'static str>,
    unit: Option<&'static str>,
    min: Option<f64>,
    max: Option<f64>,
) -> VarType {
    VarType::Real {
        declared_type: declared,
        unit,
        min,
        max,
    }
}

/// One row with no input dependencies (set [`Variable::depends_on`] afterwards for outputs
/// with direct feedthrough).
#[allow(clippy::too_many_arguments)]
pub fn row<M>(
    name: String,
    description: String,
    causality: Causality,
    variability: Variability,
    var_type: VarType,
    index: usize,
    get: Getter<M>,
    set: Option<Setter<M>>,
) -> Variable<M> {
    Variable {
        name,
        description,
        causality,
        variability,
        var_type,
        index,
        get,
        set,
        depends_on: Vec::new(),
        initial_depends_on: None,
    }
}

/// The three rows `base[1..3]` of a per-joint family, with indices 0..3 and the description
/// "`what` of joint i [`unit_text`]".
#[allow(clippy::too_many_arguments)]
pub fn per_joint<M>(
    rows: &mut Vec<Variable<M>>,
    base: &str,
    what: &str,
    unit_text: &str,
    causality: Causality,
    variability: Variability,
    var_type: VarType,
    get: Getter<M>,
    set: Option<Setter<M>>,
) {
    for i in 0..3 {
        rows.push(row(
            elem(base, i).to_string(),
            format!("{what} of joint {} [{unit_text}]", i + 1),
            causality,
            variability,
            var_type.clone(),
            i,
            get,
            set,
        ));
    }
}

/// Checks the lengths of a directional-derivative call.
pub fn check_derivative_lengths(
    unknowns: &[usize],
    knowns: &[usize],
    dv_known: &[f64],
    dv_unknown: &[f64],
) -> Result<(), String> {
    if knowns.len() != dv_known.len() || unknowns.len() != dv_unknown.len() {
        Err(format!(
            "directional derivative: {} knowns with {} values, {} unknowns with {} slots",
            knowns.len(),
            dv_known.len(),
            unknowns.len(),
            dv_unknown.len()
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The name as a String, as the tests compare and look up names.
    fn elem(base: &str, i: usize) -> String {
        crate::table::elem(base, i).to_string()
    }

    #[test]
    fn checks_name_the_variable_and_the_range() {
        assert_eq!(elem("c", 15), "c[16]");
        assert_eq!(finite_real("x", Value::Real(1.5)), Ok(1.5));
        let e = finite_real("x", Value::Real(f64::NAN)).unwrap_err();
        assert!(e.starts_with("x = NaN") && e.contains("finite"), "{e}");
        assert!(
            finite_real("x", Value::Integer(1))
                .unwrap_err()
                .contains("Real")
        );
        assert_eq!(
            real_in("b[2]", Value::Real(2.0), |x| x > 0.0, POSITIVE),
            Ok(2.0)
        );
        let e = real_in("b[2]", Value::Real(0.0), |x| x > 0.0, POSITIVE).unwrap_err();
        assert!(e.starts_with("b[2] = 0") && e.contains("> 0"), "{e}");
        let e = real_in("b[2]", Value::Real(f64::INFINITY), |_| true, POSITIVE).unwrap_err();
        assert!(e.contains("finite"), "{e}");
        assert_eq!(integer("n", Value::Integer(3)), Ok(3));
        assert!(
            integer("n", Value::Real(3.0))
                .unwrap_err()
                .contains("Integer")
        );
        assert!(check_derivative_lengths(&[1], &[2], &[1.0], &[0.0]).is_ok());
        assert!(check_derivative_lengths(&[1], &[2], &[1.0, 2.0], &[0.0]).is_err());
        assert!(check_derivative_lengths(&[1, 2], &[2], &[1.0], &[0.0]).is_err());
    }

    #[test]
    fn per_joint_rows_are_numbered_and_described() {
        let mut rows: Vec<Variable<f64>> = Vec::new();
        per_joint(
            &mut rows,
            "Kv",
            "Gain",
            "N.m.s/rad",
            Causality::Parameter,
            Variability::Tunable,
            bounded(None, Some("N.m.s/rad"), Some(0.0), None),
            |s, i| Value::Real(*s + i as f64),
            None,
        );
        let names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["Kv[1]", "Kv[2]", "Kv[3]"]);
        assert_eq!(rows[1].description, "Gain of joint 2 [N.m.s/rad]");
        assert_eq!((rows[2].get)(&10.0, rows[2].index), Value::Real(12.0));
        assert!(
            rows.iter()
                .all(|r| r.depends_on.is_empty() && r.set.is_none())
        );
    }
}
