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

/// `q.ceil() as u64` (saturating, NaN to 0) without the call to libm's `ceil`: the truncated
/// count, plus one where that lies below `q`.
#[inline]
fn ceil_count(q: f64) -> u64 {
    let t = q as u64;
    if (t as f64) < q {
        t.saturating_add(1)
    } else {
        t
    }
}

/// Whether the solver time `s` passes the end `end` of the communication step by more than
/// the tolerance (1e-5, absolute or relative): `s > end && |s - end| > 1e-5 max(|s|, |end|,
/// 1)`. Once `s > end` neither is NaN, so the maxima are plain compares.
#[inline]
fn passes(s: f64, end: f64) -> bool {
    s > end && {
        let (a, b) = (s.abs(), end.abs());
        let m = if a > b { a } else { b };
        let m = if m > 1.0 { m } else { 1.0 };
        (s - end).abs() > 1e-5 * m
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
#[inline]
pub fn forward_euler<M: ModelExchange, const N: usize>(
    model: &mut M,
    step: f64,
    parts: fn(&mut M) -> (&mut [f64; N], &mut SolverGrid),
    t: f64,
    h: f64,
) -> Result<StepOutcome, String> {
    let end = t + h;
    let (x, grid) = parts(model);
    let (before, grid) = (*x, grid.clone());
    let mut dx = [0.0; N];
    for extra in 0..=ceil_count(h / step).saturating_add(2) {
        let steps = grid.taken + extra;
        if passes(grid.time(step, steps) + step, end) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_and_the_tolerance_are_those_of_the_libm_and_std_functions() {
        let probes = [
            0.0,
            -0.0,
            0.5,
            1.0,
            1.0000000000000002,
            2.5,
            99.99999999999999,
            100.0,
            -0.5,
            -3.0,
            4503599627370495.5,
            9007199254740993.0,
            9.223372036854776e18,
            1.8446744073709552e19,
            1e30,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for q in probes {
            assert_eq!(ceil_count(q), q.ceil() as u64, "{q}");
        }
        let ends = [0.0, 1.0, -1.0, 0.01, 1e6, -1e6, f64::NAN, f64::INFINITY];
        for end in ends {
            for s in [
                end,
                end + 1e-6,
                end + 1e-4,
                end * 1.000001,
                end - 1.0,
                f64::NAN,
            ] {
                let want = s > end && (s - end).abs() > 1e-5 * s.abs().max(end.abs()).max(1.0);
                assert_eq!(passes(s, end), want, "{s} {end}");
            }
        }
    }
}
