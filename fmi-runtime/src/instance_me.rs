//! The Model Exchange logic of an instance, in safe Rust over slices, for both FMI versions:
//! time, states, derivatives, event indicators, the event update and the mode changes. Each ABI
//! layer checks its C arguments and counts, then calls these.

use crate::instance::{Fail, Instance, Res};
use crate::model::{CoSimModel, ModelExchangeHooks, StateVector};
use crate::model_exchange::{EventUpdate, NOT_MODEL_EXCHANGE, derivative_name};
use crate::state::{Func, State};
use crate::status::Status;

/// What an event update answers: the unit's own flags, and whether the continuous states
/// changed (the runtime compares them bit for bit before and after).
#[derive(Clone, Copy, Debug)]
pub(crate) struct EventInfo {
    pub update: EventUpdate,
    pub states_changed: bool,
}

impl<T: CoSimModel> Instance<T> {
    /// The Model Exchange side of the model ([`CoSimModel::MODEL_EXCHANGE`], a constant: its
    /// functions are called directly). Only the bodies of Model Exchange functions ask, and
    /// those run only on an instance made for it: the entry checked the interface
    /// ([`Instance::opens`], [`Instance::check_interface`]).
    #[inline]
    pub(crate) fn me(&self) -> Result<&'static ModelExchangeHooks<T>, Fail> {
        debug_assert!(
            self.model_exchange(),
            "an ME body on a co-simulation instance"
        );
        // A reference into the constant, so that no call copies the hooks.
        match const { &T::MODEL_EXCHANGE } {
            Some(me) => Ok(me),
            None => Err(not_model_exchange()),
        }
    }

    /// A Model Exchange function on an instance made for co-simulation is refused (after the
    /// state check, as its body would); the bodies of those functions can then take the hooks
    /// without testing the interface again ([`Self::me`]).
    #[inline]
    pub(crate) fn check_interface(&self, func: Func) -> Result<(), Fail> {
        if func.is_model_exchange_only() && !self.model_exchange() {
            return Err(not_model_exchange());
        }
        Ok(())
    }

    /// `n` must be the number of continuous states; the hooks, for the call's body.
    #[inline]
    pub(crate) fn me_count(
        &self,
        what: &'static str,
        n: usize,
    ) -> Result<&'static ModelExchangeHooks<T>, Fail> {
        let me = self.me()?;
        if n != me.states.len() {
            return Err(state_count_refusal(what, n, me.states.len()));
        }
        Ok(me)
    }

    #[inline]
    pub(crate) fn me_set_time(&mut self, t: f64) -> Res {
        let me = self.me()?;
        if !t.is_finite() {
            return Err(non_finite_time(t));
        }
        self.time = t;
        (me.set_time)(&mut self.model, t);
        self.dirty = true;
        Ok(Status::Ok)
    }

    /// `x` has the number of states (checked by [`Self::me_count`], which gave `me`).
    #[inline]
    pub(crate) fn me_set_continuous_states(
        &mut self,
        me: &ModelExchangeHooks<T>,
        x: &[f64],
    ) -> Res {
        if !all_finite(x) {
            return Err(non_finite_state(me, x));
        }
        let stored = match me.state_vector {
            StateVector::Rows => self.table.set_continuous_states(&mut self.model, x),
            StateVector::Own { set, .. } => set(&mut self.model, x),
        };
        match stored {
            Ok(()) => {
                self.dirty = true;
                Ok(Status::Ok)
            }
            Err(msg) => self.discard(
                Func::SetContinuousStates,
                &format!("states refused, the FMU keeps its states: {msg}"),
            ),
        }
    }

    /// `dx` has the number of states (checked by [`Self::me_count`], which gave `me`).
    #[inline]
    pub(crate) fn me_get_derivatives(&mut self, me: &ModelExchangeHooks<T>, dx: &mut [f64]) -> Res {
        self.calculate_if_dirty();
        match (me.derivatives)(&self.model, dx) {
            Ok(()) if all_finite(dx) => Ok(Status::Ok),
            evaluated => self.derivatives_discarded(me, evaluated, dx),
        }
    }

    /// The discard of derivatives the model could not evaluate, or that are not finite (the
    /// error path only).
    #[cold]
    #[inline(never)]
    fn derivatives_discarded(
        &self,
        me: &ModelExchangeHooks<T>,
        evaluated: Result<(), String>,
        dx: &[f64],
    ) -> Res {
        if let Err(msg) = evaluated {
            return self.discard(
                Func::GetDerivatives,
                &format!(
                    "the derivatives cannot be evaluated at t = {}: {msg}",
                    self.time
                ),
            );
        }
        let (k, v) = first_non_finite(dx);
        self.discard(
            Func::GetDerivatives,
            &format!(
                "{} evaluates to {v} at t = {}",
                derivative_name(me.states[k]),
                self.time
            ),
        )
    }

    /// `z` has the declared number of event indicators (checked by the caller, which gave
    /// `me`).
    #[inline]
    pub(crate) fn me_get_event_indicators(
        &mut self,
        me: &ModelExchangeHooks<T>,
        z: &mut [f64],
    ) -> Res {
        // A unit without event indicators has nothing to evaluate (its hook fills nothing).
        if z.is_empty() {
            return Ok(Status::Ok);
        }
        self.calculate_if_dirty();
        match (me.get_event_indicators)(&self.model, z) {
            Ok(()) if all_finite(z) => Ok(Status::Ok),
            evaluated => self.indicators_discarded(evaluated, z),
        }
    }

    /// The discard of event indicators the model could not evaluate, or that are not finite
    /// (the error path only).
    #[cold]
    #[inline(never)]
    fn indicators_discarded(&self, evaluated: Result<(), String>, z: &[f64]) -> Res {
        if let Err(msg) = evaluated {
            return self.discard(
                Func::GetEventIndicators,
                &format!(
                    "the event indicators cannot be evaluated at t = {}: {msg}",
                    self.time
                ),
            );
        }
        let (k, v) = first_non_finite(z);
        self.discard(
            Func::GetEventIndicators,
            &format!("event indicator {k} evaluates to {v} at t = {}", self.time),
        )
    }

    /// The event update of fmi2NewDiscreteStates: the unit's, and whether it changed the
    /// continuous states (compared bit for bit before and after).
    pub(crate) fn me_new_discrete_states(&mut self) -> Result<EventInfo, Fail> {
        let me = self.me()?;
        let n = me.states.len();
        let mut before = vec![0.0; n];
        self.read_states(me, &mut before);
        let update: EventUpdate = (me.event_update)(&mut self.model)
            .map_err(|msg| Fail::from(format!("the event update failed: {msg}")))?;
        let mut after = vec![0.0; n];
        self.read_states(me, &mut after);
        let states_changed = before
            .iter()
            .zip(&after)
            .any(|(a, b)| a.to_bits() != b.to_bits());
        self.dirty = true;
        Ok(EventInfo {
            update,
            states_changed,
        })
    }

    /// `x` has the number of states (checked by [`Self::me_count`], which gave `me`).
    #[inline]
    pub(crate) fn me_get_continuous_states(
        &mut self,
        me: &ModelExchangeHooks<T>,
        x: &mut [f64],
    ) -> Res {
        self.read_states(me, x);
        Ok(Status::Ok)
    }

    /// The current states into `x` (one value per state).
    #[inline]
    fn read_states(&self, me: &ModelExchangeHooks<T>, x: &mut [f64]) {
        match me.state_vector {
            StateVector::Rows => self.table.continuous_states(&self.model, x),
            StateVector::Own { get, .. } => get(&self.model, x),
        }
    }

    /// As [`Self::me_get_continuous_states`].
    pub(crate) fn me_get_nominals(&mut self, me: &ModelExchangeHooks<T>, x: &mut [f64]) -> Res {
        (me.nominals)(x);
        Ok(Status::Ok)
    }

    pub(crate) fn me_mode(&mut self, to: State) -> Res {
        self.me()?;
        self.set_state(to);
        Ok(Status::Ok)
    }
}

/// Whether every value is finite: a loop that stops at the first that is not.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// The first value that is not finite, with its index (one exists: the caller found it).
fn first_non_finite(values: &[f64]) -> (usize, f64) {
    values
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .unwrap_or((0, f64::NAN))
}

/// The refusal of states that are not all finite (the error path only).
#[cold]
#[inline(never)]
fn non_finite_state<T>(me: &ModelExchangeHooks<T>, x: &[f64]) -> Fail {
    let (i, v) = first_non_finite(x);
    format!("x[{i}] ({}) = {v} is not finite", me.states[i]).into()
}

/// The refusal of a time that is not finite (the error path only).
#[cold]
#[inline(never)]
fn non_finite_time(t: f64) -> Fail {
    format!("time {t} is not finite").into()
}

/// The refusal of `n` values for `states` continuous states (the error path only).
#[cold]
#[inline(never)]
fn state_count_refusal(what: &str, n: usize, states: usize) -> Fail {
    format!("{what} = {n}, but this FMU has {states} continuous states").into()
}

/// The refusal of a Model Exchange function on an instance made for co-simulation (the error
/// path only).
#[cold]
#[inline(never)]
pub(crate) fn not_model_exchange() -> Fail {
    NOT_MODEL_EXCHANGE.into()
}
