//! Directional derivatives by finite differences through the variable table.
use crate::model::{CoSimModel, Value, Variable};

/// Relative step of the central difference: the cube root of the machine epsilon balances
/// truncation (O(h^2)) against rounding (O(eps/h)).
fn step(x: f64) -> f64 {
    f64::EPSILON.cbrt() * x.abs().max(1.0)
}

fn real_of<M>(var: &Variable<M>, v: Value) -> Result<f64, String> {
    match v {
        Value::Real(x) => Ok(x),
        other => Err(format!(
            "{} is not a Real variable (read {other:?})",
            var.name
        )),
    }
}

/// The unknowns of a copy of `model` with `known` set to `x`, or `None` when the row refuses
/// the value (e.g. it lies outside the variable's range).
fn evaluate<M: CoSimModel>(
    model: &M,
    t: f64,
    (known_vr, known): (usize, &Variable<M>),
    x: Option<f64>,
    unknowns: &[&Variable<M>],
) -> Result<Option<Vec<f64>>, String> {
    let mut m = model.clone();
    if let Some(x) = x {
        if !known.writable() {
            return Err(format!("{} has no setter", known.name));
        }
        if crate::table::table::<M>()
            .set(&mut m, known_vr, Value::Real(x))
            .is_err()
        {
            return Ok(None);
        }
    }
    m.calculate(t);
    unknowns
        .iter()
        .map(|u| real_of(u, u.get(&m)))
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// Central finite difference of outputs with respect to inputs through the variable table:
/// `dv_unknown[i] = sum_j (d unknown_i / d known_j) * dv_known[j]`, each partial derivative
/// taken by perturbing known `j` alone on a copy of the model (the model itself is untouched).
/// Where the setter refuses one side of the perturbation, a one-sided difference is used.
///
/// `unknowns` and `knowns` are value references (table positions) of Real variables.
pub fn central_difference<M: CoSimModel>(
    model: &M,
    t: f64,
    unknowns: &[usize],
    knowns: &[usize],
    dv_known: &[f64],
    dv_unknown: &mut [f64],
) -> Result<(), String> {
    if unknowns.len() != dv_unknown.len() || knowns.len() != dv_known.len() {
        return Err(format!(
            "length mismatch: {} unknowns for {} results, {} knowns for {} seeds",
            unknowns.len(),
            dv_unknown.len(),
            knowns.len(),
            dv_known.len()
        ));
    }
    let table = crate::table::table::<M>();
    let var = |vr: usize| {
        table
            .variable(vr)
            .ok_or_else(|| format!("unknown value reference {vr}"))
    };
    let unknown_vars = unknowns
        .iter()
        .map(|vr| var(*vr))
        .collect::<Result<Vec<_>, _>>()?;
    dv_unknown.iter_mut().for_each(|d| *d = 0.0);
    let mut base: Option<Vec<f64>> = None;
    for (j, &k) in knowns.iter().enumerate() {
        if dv_known[j] == 0.0 {
            continue;
        }
        let known = var(k)?;
        let x = real_of(known, known.get(model))?;
        let h = step(x);
        let (xp, xm) = (x + h, x - h);
        let plus = evaluate(model, t, (k, known), Some(xp), &unknown_vars)?;
        let minus = evaluate(model, t, (k, known), Some(xm), &unknown_vars)?;
        let mut base_values = || -> Result<Vec<f64>, String> {
            if base.is_none() {
                base = evaluate(model, t, (k, known), None, &unknown_vars)?;
            }
            base.clone()
                .ok_or_else(|| "the model cannot be evaluated".to_string())
        };
        let (hi, lo, dx) = match (plus, minus) {
            (Some(p), Some(m)) => (p, m, xp - xm),
            (Some(p), None) => (p, base_values()?, xp - x),
            (None, Some(m)) => (base_values()?, m, x - xm),
            (None, None) => {
                return Err(format!(
                    "{} refuses both {xp} and {xm}: no difference can be taken",
                    known.name
                ));
            }
        };
        for ((d, a), b) in dv_unknown.iter_mut().zip(&hi).zip(&lo) {
            *d += (a - b) / dx * dv_known[j];
        }
    }
    if let Some(i) = dv_unknown.iter().position(|d| !d.is_finite()) {
        return Err(format!(
            "the derivative of {} is not finite",
            unknown_vars[i].name
        ));
    }
    Ok(())
}
