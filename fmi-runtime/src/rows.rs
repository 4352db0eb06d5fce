//! Every row of a unit and what follows from the rows alone (no table, no description): the
//! unit's own rows then the derivative rows of a Model Exchange unit, the enumeration types
//! they are bound to, the derivative rows' names. The table and both descriptions read these.

use crate::model::{CoSimModel, EnumType, Place, Variable};

/// Every row of `M`: the unit's own ([`CoSimModel::variables`]), then, for a Model Exchange
/// unit, the derivative rows. The table and the description are built from this list.
pub fn all_rows<M: CoSimModel>() -> Vec<Variable<M>> {
    let mut rows = M::variables();
    if let Some(me) = M::MODEL_EXCHANGE {
        rows.extend((me.derivative_rows)());
    }
    rows
}

/// `der(q[1])` for `q[1]`.
pub fn derivative_name(state: &str) -> String {
    format!("der({state})")
}

/// `types` followed by those of the rows bound to an [`crate::Enumeration`] it lacks.
pub(crate) fn bound_enum_types<M>(
    mut types: Vec<EnumType>,
    variables: &[Variable<M>],
) -> Vec<EnumType> {
    for var in variables {
        if let Place::Bound { binding, .. } = var.place {
            let t = binding.enum_type();
            if types.iter().all(|known| known.name != t.name) {
                types.push(t);
            }
        }
    }
    types
}
