//! The Model Exchange functions (docs/FMI.md section 4a): the logic of each call on an
//! `Instance` in safe Rust, and the generic bodies the exported `fmi2*` functions of
//! [`crate::export_fmu!`]`(Model, model_exchange)` forward to, with the pointer handling,
//! state checks and panic catching every function of [`crate::ffi`] has.
//!
//! A Model Exchange function on an instance made for Co-Simulation is an fmi2Error, as is any
//! call outside the states of `crate::state` (illegal call sequence), a count that is not the
//! number of states (`nx`) or of event indicators (`ni`, as the unit declares), a NULL array or
//! output, and a non-finite time or state. A state the model refuses (outside its domain) or a
//! derivative or event indicator it cannot evaluate is fmi2Discard, leaving the instance as it
//! was.
//!
//! # Safety (all functions)
//!
//! As [`crate::ffi`]: the caller upholds the FMI 2.0 contract of the function of the same name.

use super::c_types::*;
use super::ffi::with;
use crate::abi::write_out;
use crate::instance::{Instance, Res};
use crate::model::CoSimModel;
use crate::state::Func;
use crate::status::Status;

super::ffi::shared! {
    set_time(time: fmi2Real);
    set_continuous_states(x: *const fmi2Real, nx: usize);
    get_derivatives(derivatives: *mut fmi2Real, nx: usize);
    get_continuous_states(x: *mut fmi2Real, nx: usize);
    get_nominals_of_continuous_states(x_nominal: *mut fmi2Real, nx: usize);
    get_event_indicators(event_indicators: *mut fmi2Real, ni: usize);
    enter_event_mode();
    enter_continuous_time_mode();
}

/// The unit's event update ([`crate::ModelExchange::event_update`]; by default nothing
/// changes and every flag is false).
///
/// # Safety
/// See the module documentation; `event_info` is writable.
pub unsafe fn new_discrete_states<T: CoSimModel>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        inst.me()?;
        if event_info.is_null() {
            return Err("fmi2EventInfo is NULL".into());
        }
        let info = inst.me_new_discrete_states()?;
        let flag = |b: bool| if b { fmi2True } else { fmi2False };
        let next = info.update.next_event_time.filter(|t| t.is_finite());
        let info = fmi2EventInfo {
            newDiscreteStatesNeeded: flag(info.update.new_discrete_states_needed),
            terminateSimulation: flag(info.update.terminate_simulation),
            nominalsOfContinuousStatesChanged: flag(info.update.nominals_changed),
            valuesOfContinuousStatesChanged: flag(info.states_changed),
            nextEventTimeDefined: flag(next.is_some()),
            nextEventTime: next.unwrap_or(0.0),
        };
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(event_info, info, "fmi2EventInfo") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::NewDiscreteStates, String::new, body) }
}

/// No step event and no request to terminate.
///
/// # Safety
/// See the module documentation; both outputs are writable.
#[inline]
pub unsafe fn completed_integrator_step<T: CoSimModel>(
    c: fmi2Component,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        inst.me()?;
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return Err("enterEventMode or terminateSimulation is NULL".into());
        }
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { write_out(enter_event_mode, fmi2False, "enterEventMode") }?;
        // SAFETY: as above.
        unsafe { write_out(terminate_simulation, fmi2False, "terminateSimulation") }?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded from the caller.
    unsafe {
        with::<T>(
            c,
            Func::CompletedIntegratorStep,
            move || {
                format!(
                    "noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}"
                )
            },
            body,
        )
    }
}
