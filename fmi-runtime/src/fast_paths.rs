//! The check a unit's tests run on its optional fast paths ([`CoSimModel::get_real_fast`],
//! [`CoSimModel::set_real_fast`], [`CoSimModel::real_block`], [`CoSimModel::real_block_mut`]):
//! each must answer as the table's getters and setters do.

use crate::access::Access;
use crate::model::{CoSimModel, Value, VarType, Variable};

/// Checks that a model's [`CoSimModel::get_real_fast`] and [`CoSimModel::set_real_fast`] agree
/// with the getters and setters of its table on `model`: for every Real row the fast getter (when
/// it answers) returns the getter's value bit for bit, and the fast setter (when it answers),
/// given each of `probes` that the runtime lets through (finite, within the row's `min`/`max`:
/// the only values it ever hands to the fast setter), answers as the setter does and leaves the
/// same model (compared through serde) behind. Meant for a unit's tests; the error names the first row that differs.
pub fn check_real_fast_paths<M: CoSimModel>(model: &M, probes: &[f64]) -> Result<(), String> {
    let rows = M::variables();
    for (vr, var) in rows.iter().enumerate() {
        if !matches!(var.var_type, VarType::Real { .. }) {
            continue;
        }
        if let Some(x) = model.get_real_fast(vr) {
            match (var.get)(model, var.index) {
                Value::Real(y) if y.to_bits() == x.to_bits() => {}
                other => {
                    return Err(format!(
                        "{} (vr {vr}): get_real_fast gives {x}, the getter {other:?}",
                        var.name
                    ));
                }
            }
        }
        // The values the runtime lets through: its own packed check of the row.
        let access = Access::of(var);
        for &p in probes.iter().filter(|p| access.accepts(**p)) {
            let mut fast = model.clone();
            let Some(r_fast) = fast.set_real_fast(vr, p) else {
                continue;
            };
            let Some(set) = var.set else {
                return Err(format!(
                    "{} (vr {vr}): set_real_fast answers for a row without a setter",
                    var.name
                ));
            };
            let mut slow = model.clone();
            let r_slow = set(&mut slow, var.index, Value::Real(p));
            if r_fast != r_slow {
                return Err(format!(
                    "{} (vr {vr}) = {p}: set_real_fast answers {r_fast:?}, the setter {r_slow:?}",
                    var.name
                ));
            }
            if state_bytes(&fast)? != state_bytes(&slow)? {
                return Err(format!(
                    "{} (vr {vr}) = {p}: set_real_fast leaves a different model than the setter",
                    var.name
                ));
            }
        }
    }
    check_real_blocks(model, probes)
}

/// The model's serialized state, to compare two models by.
fn state_bytes<M: CoSimModel>(m: &M) -> Result<Vec<u8>, String> {
    postcard::to_allocvec(m).map_err(|e| format!("serialize: {e}"))
}

/// Every Real row's value as its getter reads it, bit for bit.
fn real_readings<M: CoSimModel>(model: &M, rows: &[Variable<M>]) -> Vec<u64> {
    rows.iter()
        .filter_map(|var| match (var.get)(model, var.index) {
            Value::Real(x) => Some(x.to_bits()),
            _ => None,
        })
        .collect()
}

/// The block half of [`check_real_fast_paths`]: for every run `first..first + len` of Real rows
/// where [`CoSimModel::real_block`] answers, the slice is `len` long and each value is the
/// getter's, bit for bit; where [`CoSimModel::real_block_mut`] answers, writing each probe the
/// runtime lets through into each slot leaves the same model, and after a calculation the same
/// readings of every Real row, as the row's setter.
fn check_real_blocks<M: CoSimModel>(model: &M, probes: &[f64]) -> Result<(), String> {
    let rows = M::variables();
    let is_real = |vr: usize| matches!(rows[vr].var_type, VarType::Real { .. });
    for first in 0..rows.len() {
        let reals = (first..rows.len()).take_while(|&vr| is_real(vr)).count();
        for len in 1..=reals {
            let name = |k: usize| &rows[first + k].name;
            if let Some(block) = model.real_block(first, len) {
                if block.len() != len {
                    return Err(format!(
                        "real_block({first}, {len}) is {} long",
                        block.len()
                    ));
                }
                for (k, &x) in block.iter().enumerate() {
                    let var = &rows[first + k];
                    match (var.get)(model, var.index) {
                        Value::Real(y) if y.to_bits() == x.to_bits() => {}
                        other => {
                            return Err(format!(
                                "{} (vr {}): real_block({first}, {len}) gives {x}, the getter {other:?}",
                                name(k),
                                first + k
                            ));
                        }
                    }
                }
            }
            let mut probe_model = model.clone();
            let Some(slots) = probe_model.real_block_mut(first, len).map(|b| b.len()) else {
                continue;
            };
            if slots != len {
                return Err(format!("real_block_mut({first}, {len}) is {slots} long"));
            }
            for k in 0..len {
                let var = &rows[first + k];
                let Some(set) = var.set else {
                    return Err(format!(
                        "{} (vr {}): real_block_mut answers for a row without a setter",
                        var.name,
                        first + k
                    ));
                };
                let access = Access::of(var);
                for &p in probes.iter().filter(|p| access.accepts(**p)) {
                    let mut fast = model.clone();
                    if let Some(block) = fast.real_block_mut(first, len) {
                        block[k] = p;
                    }
                    let mut slow = model.clone();
                    let r_slow = set(&mut slow, var.index, Value::Real(p));
                    // The runtime calculates before the next read: the readings must agree too
                    // (they depend on fields the serialized state may leave out).
                    fast.calculate();
                    slow.calculate();
                    if r_slow.is_err()
                        || state_bytes(&fast)? != state_bytes(&slow)?
                        || real_readings(&fast, &rows) != real_readings(&slow, &rows)
                    {
                        return Err(format!(
                            "{} (vr {}) = {p}: a real_block_mut({first}, {len}) write differs \
                             from the setter ({r_slow:?})",
                            var.name,
                            first + k
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
