//! Co-simulation derived from a unit's Model Exchange equations: forward Euler on a fixed solver
//! grid, the way the Modelica Reference FMUs step. A unit whose co-simulation step is exactly
//! that writes no step of its own: its `do_step` calls [`forward_euler`].
//!
//! Like [`crate::model`], this module holds no C and no `unsafe`.

use serde::{Deserialize, Serialize};

use crate::{ModelExchange, StepOutcome};

/// Where the solver stands: solver steps taken since `start`. The solver time is always on
/// this grid (counted, not summed, so it does not drift). The step size is the unit's constant,
/// not part of the state: a restored state cannot change it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolverGrid {
    start: f64,
    taken: u64,
}

impl SolverGrid {
    /// Restarts the grid at `t` (the start time exitInitializationMode gives).
    pub fn start_at(&mut self, t: f64) {
        (self.start, self.taken) = (t, 0);
    }

    /// The solver steps taken since the start.
    pub fn taken(&self) -> u64 {
        self.taken
    }

    #[inline]
    fn time(&self, step: f64, steps: u64) -> f64 {
        self.start + steps as f64 * step
    }
}

/// One communication step from `t` by `h`: forward Euler steps of `step` seconds (a positive
/// constant of the unit) while the next
/// solver time does not pass `t + h` (within the Reference FMUs' tolerance of 1e-5, absolute or
/// relative). `parts` hands out the model's state vector (the rows `M::STATES` name, in order)
/// and its grid. Each step evaluates `M::derivatives` at the solver time (set through
/// `M::set_time`) and the current states.
///
/// A state that would not be finite, or derivatives the model cannot evaluate, discard the step
/// and keep the state. At most a few steps more than `h` holds are taken: a grid far behind `t`
/// (a restored state of another run) is refused, not caught up.
pub fn forward_euler<M: ModelExchange, const N: usize>(
    model: &mut M,
    step: f64,
    parts: fn(&mut M) -> (&mut [f64; N], &mut SolverGrid),
    t: f64,
    h: f64,
) -> Result<StepOutcome, String> {
    let end = t + h;
    let passes = |s: f64| s > end && (s - end).abs() > 1e-5 * s.abs().max(end.abs()).max(1.0);
    let (x, grid) = parts(model);
    let (before, grid) = (*x, grid.clone());
    let mut dx = [0.0; N];
    for extra in 0..=((h / step).ceil() as u64).saturating_add(2) {
        let steps = grid.taken + extra;
        if passes(grid.time(step, steps) + step) {
            let (x, kept) = parts(model);
            if !x.iter().all(|v| v.is_finite()) {
                *x = before;
                return Ok(StepOutcome::Discard("the state would not be finite".into()));
            }
            kept.taken = steps;
            return Ok(StepOutcome::Ok);
        }
        model.set_time(grid.time(step, steps));
        if let Err(e) = model.derivatives(&mut dx) {
            *parts(model).0 = before;
            return Ok(StepOutcome::Discard(e));
        }
        for (x, d) in parts(model).0.iter_mut().zip(&dx) {
            *x += step * d;
        }
    }
    *parts(model).0 = before;
    Err(format!("the solver time is far behind t = {t}"))
}
