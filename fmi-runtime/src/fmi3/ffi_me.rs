//! The generic bodies of FMI 3.0's Model Exchange functions: the same logic as FMI 2.0's
//! (`crate::instance_me`, the shared bodies of `crate::abi::calls`), with FMI 3.0's update
//! of discrete states, integrator step and number queries. A Model Exchange function on an
//! instance made for co-simulation is an fmi3Error, as in FMI 2.0.
//!
//! # Safety (all functions)
//!
//! As [`super::ffi`].

use super::c_types::*;
use super::ffi::{put_count, shared, with};
use crate::instance::{Instance, Res};
use crate::model::CoSimModel;
use crate::state::Func;
use crate::status::Status;

shared! {
    set_time(time: fmi3Float64);
    set_continuous_states(x: *const fmi3Float64, nx: usize);
    get_derivatives(derivatives: *mut fmi3Float64, nx: usize);
    get_continuous_states(x: *mut fmi3Float64, nx: usize);
    get_nominals_of_continuous_states(nominals: *mut fmi3Float64, nx: usize);
    get_event_indicators(event_indicators: *mut fmi3Float64, ni: usize);
    enter_event_mode();
    enter_continuous_time_mode();
}

/// The unit's event update ([`crate::ModelExchange::event_update`]).
///
/// # Safety
/// See the module documentation; every output is writable.
pub unsafe fn update_discrete_states<T: CoSimModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_of_continuous_states_changed: *mut fmi3Boolean,
    values_of_continuous_states_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        inst.me()?;
        let flags = [
            discrete_states_need_update,
            terminate_simulation,
            nominals_of_continuous_states_changed,
            values_of_continuous_states_changed,
            next_event_time_defined,
        ];
        if flags.iter().any(|p| p.is_null()) || next_event_time.is_null() {
            return Err("an output argument is NULL".into());
        }
        let info = inst.me_new_discrete_states()?;
        let next = info.update.next_event_time.filter(|t| t.is_finite());
        let values = [
            info.update.new_discrete_states_needed,
            info.update.terminate_simulation,
            info.update.nominals_changed,
            info.states_changed,
            next.is_some(),
        ];
        for (p, v) in flags.iter().zip(values) {
            // SAFETY: non-NULL and writable (FMI contract).
            unsafe { p.write(u8::from(v)) };
        }
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe { next_event_time.write(next.unwrap_or(0.0)) };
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
    c: fmi3Instance,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let body = move |inst: &mut Instance<T>| -> Res {
        inst.me()?;
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return Err("enterEventMode or terminateSimulation is NULL".into());
        }
        // SAFETY: non-NULL and writable (FMI contract).
        unsafe {
            enter_event_mode.write(fmi3False);
            terminate_simulation.write(fmi3False);
        }
        Ok(Status::Ok)
    };
    let args = move || {
        format!("noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior_to_current_point}")
    };
    // SAFETY: forwarded from the caller.
    unsafe { with::<T>(c, Func::CompletedIntegratorStep, args, body) }
}

/// The number queries: `name = Func, |instance| count;` (0 for a co-simulation-only unit).
macro_rules! counts {
    ($($name:ident = $func:ident, |$inst:ident| $count:expr;)*) => {$(
        /// # Safety
        /// See the module documentation; `n` is writable.
        pub unsafe fn $name<T: CoSimModel>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
            let body = move |$inst: &mut Instance<T>| -> Res {
                let count = $count;
                // SAFETY: NULL (refused) or writable (FMI contract).
                unsafe { put_count(n, count, stringify!($name)) }
            };
            // SAFETY: forwarded from the caller.
            unsafe { with::<T>(c, Func::$func, String::new, body) }
        }
    )*};
}

counts! {
    get_number_of_event_indicators = GetNumberOfEventIndicators, |inst| inst.table.event_indicators;
    get_number_of_continuous_states = GetNumberOfContinuousStates, |inst| inst.table.states.len();
}
