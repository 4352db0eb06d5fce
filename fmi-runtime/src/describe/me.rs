//! The Model Exchange part of the generated modelDescription.xml (docs/FMI.md section 4a): the
//! `<ModelExchange>` element, `numberOfEventIndicators` (as the unit declares), the `derivative=` attribute of the
//! rows `der(<state>)` and `ModelStructure/Derivatives`. Nothing here for a co-simulation-only
//! unit.

use super::common::{DescribeError, Row, dependency_indices, is_input};
use crate::model::CoSimModel;
use model_description as md;
use std::collections::HashMap;

/// `<ModelExchange>` beside `<CoSimulation>`, same modelIdentifier (one binary).
pub(crate) fn model_exchange<M: CoSimModel>() -> Option<md::ModelExchange> {
    M::model_exchange()?;
    Some(md::ModelExchange {
        model_identifier: M::MODEL_IDENTIFIER.to_owned(),
        needs_execution_tool: false,
        completed_integrator_step_not_needed: true,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
        source_files: Vec::new(),
    })
}

/// The number of event indicators a Model Exchange unit declares, absent otherwise.
pub(crate) fn number_of_event_indicators<M: CoSimModel>() -> Option<u32> {
    M::model_exchange().map(|me| u32::try_from(me.event_indicators).expect("fewer than 2^32"))
}

fn is_continuous_real(v: &md::ScalarVariable) -> bool {
    v.variability == md::Variability::Continuous && matches!(v.kind, md::VariableKind::Real(_))
}

/// Sets `derivative=` on the last rows (the derivative rows) to the 1-based index of their
/// state; each state must be a continuous Real output or local.
pub(crate) fn link_derivatives<M: CoSimModel>(rows: &mut [Row]) -> Result<(), DescribeError> {
    let Some(me) = M::model_exchange() else {
        return Ok(());
    };
    let first = rows.len() - me.states.len();
    for (k, state) in me.states.iter().enumerate() {
        let bad = |reason| DescribeError::BadDependency {
            output: crate::rows::derivative_name(state),
            dependency: (*state).to_owned(),
            reason,
        };
        let j = rows[..first]
            .iter()
            .position(|r| r.scalar.name == *state)
            .ok_or_else(|| bad("the state is not a variable of the table"))?;
        let s = &rows[j].scalar;
        if !(is_continuous_real(s)
            && matches!(s.causality, md::Causality::Output | md::Causality::Local))
        {
            return Err(bad("a state must be a continuous Real output or local"));
        }
        let index = u32::try_from(j + 1).expect("fewer than 2^32 variables");
        if let md::VariableKind::Real(r) = &mut rows[first + k].scalar.kind {
            r.derivative = Some(index);
        }
    }
    Ok(())
}

/// `ModelStructure/Derivatives`: each derivative row with the states and inputs it depends on.
pub(crate) fn derivatives<M: CoSimModel>(
    rows: &[Row],
    index_of: &HashMap<&str, usize>,
) -> Result<Vec<md::Unknown>, DescribeError> {
    let Some(me) = M::model_exchange() else {
        return Ok(Vec::new());
    };
    let first = rows.len() - me.states.len();
    // Only states (of this unit's list, which link_derivatives checked) and inputs.
    let is_state_or_input = |v: &md::ScalarVariable| is_input(v) || me.states.contains(&&*v.name);
    let mut out = Vec::new();
    for (k, on) in (me.derivative_dependencies)().iter().enumerate() {
        let of = first + k;
        let dependencies = dependency_indices(
            rows,
            index_of,
            of,
            on,
            &is_state_or_input,
            "a derivative can depend only on states and inputs",
        )?;
        out.push(md::Unknown {
            index: u32::try_from(of + 1).expect("fewer than 2^32 variables"),
            dependencies: Some(dependencies),
            dependencies_kind: None,
        });
    }
    Ok(out)
}
