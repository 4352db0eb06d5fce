//! Directional derivatives (in progress).
use crate::model::CoSimModel;

/// Central finite difference of outputs with respect to inputs through the variable table.
pub fn central_difference<M: CoSimModel>(
    _model: &M,
    _unknowns: &[usize],
    _knowns: &[usize],
    _dv_known: &[f64],
    _dv_unknown: &mut [f64],
) -> Result<(), String> {
    Err("directional derivatives are not implemented yet".into())
}
