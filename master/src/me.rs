//! Model Exchange in our master: a unit instantiated with `fmi2ModelExchange` steps like a
//! co-simulation unit, by fixed-step classic RK4 over its continuous states, its inputs held
//! over the step (as set at the communication point).
//!
//! Each of the `substeps` RK4 steps of length `dt = h / substeps` from `(ts, x)` evaluates
//! `fmi2GetDerivatives` at `(ts, x)`, `(ts + dt/2, x + dt/2 k1)`, `(ts + dt/2, x + dt/2 k2)`
//! and `(ts + dt, x + dt k3)` and takes `x + (k1 + 2 (k2 + k3) + k4) dt/6`, each operation in the
//! order the co-simulation plant (`robotarm::plant::Arm::step`) does it, so that the same
//! derivative function gives the same states to the last bit. The end state is set at
//! `t + h`, then `fmi2CompletedIntegratorStep`, then the event indicators are read: a unit that
//! asks for Event Mode, an indicator that changed its domain (`z > 0` to `z <= 0` or back,
//! FMI 2.0 section 3.1) or a time event the step reached gets its event at `t + h`
//! (fmi2EnterEventMode, fmi2NewDiscreteStates until no new discrete states are needed,
//! fmi2EnterContinuousTimeMode). A fixed step does not locate an event inside the step; the
//! next step starts from the states as the event left them (fmi2GetContinuousStates).

use crate::error::{Error, Result};
use crate::fmu::{Fmu, Instance};

/// The number of continuous states of `fmu` (its `ModelStructure/Derivatives`), or why it
/// cannot be integrated here.
pub fn state_count(fmu: &Fmu) -> Result<usize> {
    let md = fmu.model_description();
    if md.model_exchange.is_none() {
        return Err(Error::NotModelExchange {
            path: fmu.source().to_owned(),
            unit: fmu.model_identifier().to_owned(),
        });
    }
    Ok(md.model_structure.derivatives.len())
}

/// The number of event indicators of `fmu` (`numberOfEventIndicators`, 0 when absent).
pub fn event_indicator_count(fmu: &Fmu) -> usize {
    let n = fmu.model_description().number_of_event_indicators;
    n.map_or(0, |n| n as usize)
}

/// The integrator's buffers, allocated once per instance, and what the event handling keeps
/// between steps.
#[derive(Debug, Clone)]
pub struct Integrator {
    substeps: u32,
    x: Vec<f64>,
    stage: Vec<f64>,
    k: [Vec<f64>; 4],
    /// The event indicators after the last step or event, and at the end of the step.
    z: Vec<f64>,
    z_end: Vec<f64>,
    /// The next time event the unit announced.
    next_event_time: Option<f64>,
    /// The experiment's start time (where the event after initialization happens).
    pub(crate) start_time: f64,
}

impl Integrator {
    pub fn new(nx: usize, nz: usize, substeps: u32) -> Self {
        Self {
            substeps: substeps.max(1),
            x: vec![0.0; nx],
            stage: vec![0.0; nx],
            k: std::array::from_fn(|_| vec![0.0; nx]),
            z: vec![0.0; nz],
            z_end: vec![0.0; nz],
            next_event_time: None,
            start_time: 0.0,
        }
    }
}

/// After fmi2ExitInitializationMode: the event iteration, then Continuous-Time Mode.
pub(crate) fn enter_continuous_time_mode(instance: &mut Instance) -> Result<()> {
    with_integrator(instance, |instance, rk| event(instance, rk, None))
}

/// How many fmi2NewDiscreteStates calls one event may take before the run stops: a unit that
/// keeps asking for another iteration is refused, not followed forever.
const MAX_EVENT_ITERATIONS: u32 = 1000;

/// Event Mode at time `t` (`None`: after initialization): the event iteration, Continuous-Time
/// Mode, and the event indicators there (the reference the next step's are compared with).
fn event(instance: &mut Instance, rk: &mut Integrator, t: Option<f64>) -> Result<()> {
    rk.next_event_time = None;
    let mut iterations = 0;
    loop {
        if iterations == MAX_EVENT_ITERATIONS {
            return Err(Error::EventIterationUnsettled {
                unit: instance.fmu().model_identifier().to_owned(),
                instance: instance.name().to_owned(),
                when: t.map_or("after initialization".into(), |t| format!("at t = {t}")),
                iterations,
            });
        }
        iterations += 1;
        let info = instance.call("fmi2NewDiscreteStates", |c| c.new_discrete_states())?;
        rk.next_event_time = (info.next_event_time_defined != 0).then_some(info.next_event_time);
        if info.terminate_simulation != 0 {
            // The unit ends the simulation here: no Continuous-Time Mode follows.
            instance.ended = Some((t.unwrap_or(rk.start_time), true));
            return Ok(());
        }
        if info.new_discrete_states_needed == 0 {
            break;
        }
    }
    instance.status_only("fmi2EnterContinuousTimeMode", |c| {
        c.enter_continuous_time_mode()
    })?;
    if !rk.z.is_empty() {
        instance.status_only("fmi2GetEventIndicators", |c| {
            c.get_event_indicators(&mut rk.z)
        })?;
    }
    Ok(())
}

/// Runs `f` with the instance's integrator taken out of it.
fn with_integrator(
    instance: &mut Instance,
    f: impl FnOnce(&mut Instance, &mut Integrator) -> Result<()>,
) -> Result<()> {
    let Some(mut rk) = instance.me.take() else {
        return Ok(());
    };
    let result = f(instance, &mut rk);
    instance.me = Some(rk);
    result
}

/// One communication step from `t` by `h`.
pub(crate) fn step(instance: &mut Instance, t: f64, h: f64) -> Result<()> {
    with_integrator(instance, |instance, rk| integrate(instance, rk, t, h))
}

/// Whether an event indicator left its domain: `z > 0` before and `z <= 0` after, or back.
fn crossed(before: &[f64], after: &[f64]) -> bool {
    before
        .iter()
        .zip(after)
        .any(|(b, a)| (*b > 0.0) != (*a > 0.0))
}

/// `k = der(x)` at `(t, x)`.
fn derivatives(instance: &mut Instance, t: f64, x: &[f64], k: &mut [f64]) -> Result<()> {
    instance.status_only("fmi2SetTime", |c| c.set_time(t))?;
    instance.status_only("fmi2SetContinuousStates", |c| c.set_continuous_states(x))?;
    instance.status_only("fmi2GetDerivatives", |c| c.get_derivatives(k))
}

fn integrate(instance: &mut Instance, rk: &mut Integrator, t: f64, h: f64) -> Result<()> {
    let Integrator {
        substeps,
        x,
        stage,
        k: [k1, k2, k3, k4],
        ..
    } = rk;
    instance.status_only("fmi2GetContinuousStates", |c| c.get_continuous_states(x))?;
    let n = *substeps;
    let dt = h / f64::from(n);
    // The start of each substep is the end of the one before, as the plant counts it.
    let mut start = t;
    for j in 0..n {
        let ts = t + dt * f64::from(j);
        let (mid, end) = (ts + 0.5 * dt, ts + dt);
        derivatives(instance, start, x, k1)?;
        for ((s, x), k) in stage.iter_mut().zip(x.iter()).zip(k1.iter()) {
            *s = x + k * (0.5 * dt);
        }
        derivatives(instance, mid, stage, k2)?;
        for ((s, x), k) in stage.iter_mut().zip(x.iter()).zip(k2.iter()) {
            *s = x + k * (0.5 * dt);
        }
        derivatives(instance, mid, stage, k3)?;
        for ((s, x), k) in stage.iter_mut().zip(x.iter()).zip(k3.iter()) {
            *s = x + k * dt;
        }
        derivatives(instance, end, stage, k4)?;
        let w = dt / 6.0;
        for (i, x) in x.iter_mut().enumerate() {
            *x += (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) * w;
        }
        start = end;
    }
    let end = t + h;
    instance.status_only("fmi2SetTime", |c| c.set_time(end))?;
    instance.status_only("fmi2SetContinuousStates", |c| c.set_continuous_states(x))?;
    let (enter_event_mode, terminate) = instance.call("fmi2CompletedIntegratorStep", |c| {
        let (status, enter, stop) = c.completed_integrator_step(true);
        (status, (enter, stop))
    })?;
    if terminate {
        instance.ended = Some((end, true));
        return Ok(());
    }
    let mut state_event = false;
    if !rk.z.is_empty() {
        instance.status_only("fmi2GetEventIndicators", |c| {
            c.get_event_indicators(&mut rk.z_end)
        })?;
        state_event = crossed(&rk.z, &rk.z_end);
        rk.z.copy_from_slice(&rk.z_end);
    }
    let time_event = rk.next_event_time.is_some_and(|te| te <= end);
    if enter_event_mode || state_event || time_event {
        instance.status_only("fmi2EnterEventMode", |c| c.enter_event_mode())?;
        event(instance, rk, Some(end))?;
    }
    Ok(())
}
