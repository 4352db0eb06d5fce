//! BouncingBall: the Modelica Reference FMUs' ball dropped from 1 m, written against
//! fmi-runtime's public API only, as a user outside this project would write it.
//!
//! The equations, start values and event handling are those of the Reference FMU
//! (`BouncingBall/model.c`): `der(h) = v`, `der(v) = g`; the state event `h = 0` (with the
//! same hysteresis) reverses and damps the velocity, `v := -e v`, and stops the ball when that
//! is below `v_min`. Its co-simulation is the Reference FMU's too: forward Euler steps of
//! 1 ms on a counted grid, the event indicator checked after each step and the event handled
//! there, so that both give the same numbers.

use fmi_runtime::{
    Causality, CoSimModel, Declaration, DefaultExperiment, EventUpdate, ModelExchange, RealType,
    StateDerivative, StepOutcome, Variability, Variable,
};
use serde::{Deserialize, Serialize};

/// The co-simulation's fixed internal step [s] (the Reference FMU's `FIXED_SOLVER_STEP`).
const SOLVER_STEP: f64 = 1e-3;
/// The velocity below which the ball stops bouncing [m/s] (`V_MIN`).
static V_MIN: [f64; 1] = [0.1];
/// The hysteresis of the event indicator [m] (`EVENT_EPSILON`).
const EVENT_EPSILON: f64 = 1e-10;

/// The ball: its states, parameters, whether it has stopped, and where the co-simulation's
/// solver stands.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BouncingBall {
    /// Height `h` and velocity `v`, the state vector.
    x: [f64; 2],
    /// Gravity `g` [m/s2].
    g: f64,
    /// Coefficient of restitution `e`.
    e: f64,
    /// The ball has come to rest: `der(v) = 0` from then on (the Reference FMU sets `g = 0`).
    stopped: bool,
    /// The co-simulation's start time and solver steps taken since (its time is counted).
    start: f64,
    steps: u64,
    /// The event indicator after the last solver step.
    pre_z: f64,
}

impl BouncingBall {
    /// The event indicator: the height, held just below 0 while the ball leaves the ground.
    fn indicator(&self) -> f64 {
        let [h, v] = self.x;
        if h > -EVENT_EPSILON && h <= 0.0 && v > 0.0 {
            -EVENT_EPSILON
        } else {
            h
        }
    }

    /// The bounce, where the ball is at or below the ground and falling.
    fn bounce(&mut self) {
        let [h, v] = &mut self.x;
        if *h <= 0.0 && *v < 0.0 {
            *h = f64::MIN_POSITIVE;
            *v = -*v * self.e;
            if *v < V_MIN[0] {
                *v = 0.0;
                self.stopped = true;
            }
        }
    }

    /// The co-simulation's solver time.
    fn solver_time(&self) -> f64 {
        self.start + self.steps as f64 * SOLVER_STEP
    }
}

/// The Reference FMUs' `isClose`: equal within 1e-5, absolute or relative.
fn is_close(a: f64, b: f64) -> bool {
    let d = (a - b).abs();
    d <= 1e-5 || d <= 1e-5 * a.abs().max(b.abs())
}

impl CoSimModel for BouncingBall {
    const MODEL_IDENTIFIER: &'static str = "BouncingBall";
    const DESCRIPTION: &'static str =
        "This model calculates the trajectory, over time, of a ball dropped from a height of 1 m";

    fn variables() -> Vec<Variable<Self>> {
        let mut d = Declaration::<Self>::new();
        d.output("h", "Position of the ball")
            .of("Position")
            .initially(&[])
            .and("v", "Velocity of the ball")
            .of("Velocity")
            .slice(|m| &m.x, |m| &mut m.x);
        d.fixed("g", "Gravity acting on the ball")
            .of("Acceleration")
            .scalar(|m| &m.g, |m| &mut m.g);
        d.tunable("e", "Coefficient of restitution")
            .within(0.5, 1.0)
            .scalar(|m| &m.e, |m| &mut m.e);
        d.family(
            "v_min",
            "Velocity below which the ball stops bouncing",
            Causality::Local,
            Variability::Constant,
        )
        .of("Velocity")
        .view(|_| &V_MIN);
        d.rows()
    }

    fn real_types() -> Vec<RealType> {
        let real = RealType::named;
        vec![
            real("Position", "m"),
            real("Velocity", "m/s"),
            real("Acceleration", "m/s2"),
        ]
    }

    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment {
            stop_time: 3.0,
            ..DefaultExperiment::with_step(1e-2)
        }
    }

    fn documentation_html() -> String {
        "<h2>Equations</h2>\n<p><code>der(h) = v</code>, <code>der(v) = g</code>. Where the \
         falling ball reaches <code>h = 0</code> (state event), <code>v := -e v</code>; below \
         <code>v_min</code> the ball stops. Co-simulation: forward Euler at 1 ms, events at \
         the solver steps, as the Modelica Reference FMU.</p>\n"
            .to_owned()
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        Self {
            x: [1.0, 0.0],
            g: -9.81,
            e: 0.7,
            stopped: false,
            start: 0.0,
            steps: 0,
            pre_z: 0.0,
        }
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        (self.start, self.steps) = (start_time, 0);
        self.pre_z = self.indicator();
        Ok(())
    }

    /// Solver steps while the next one does not pass `t + h`, each followed by the event check.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        let end = t + h;
        loop {
            let next = self.solver_time() + SOLVER_STEP;
            if next > end && !is_close(next, end) {
                return Ok(StepOutcome::Ok);
            }
            let mut dx = [0.0; 2];
            self.derivatives(&mut dx)?;
            for (x, d) in self.x.iter_mut().zip(dx) {
                *x += SOLVER_STEP * d;
            }
            self.steps += 1;
            let z = self.indicator();
            let crossed = (self.pre_z <= 0.0 && z > 0.0) || (self.pre_z > 0.0 && z <= 0.0);
            self.pre_z = z;
            if crossed {
                self.bounce();
            }
        }
    }

    const MODEL_EXCHANGE: Option<fmi_runtime::ModelExchangeHooks<Self>> =
        Some(fmi_runtime::model_exchange::hooks::<Self>());
}

impl ModelExchange for BouncingBall {
    const STATES: &'static [&'static str] = &["h", "v"];
    const EVENT_INDICATORS: &'static [(&'static str, &'static str)] =
        &[("z", "h, held at -1e-10 as the ball leaves the ground")];

    fn state_derivatives() -> Vec<StateDerivative> {
        vec![
            StateDerivative::new("Derivative of h", &["v"], &[]),
            StateDerivative::new("Derivative of v", &[], &["g"]),
        ]
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), String> {
        let g = if self.stopped { 0.0 } else { self.g };
        dx.copy_from_slice(&[self.x[1], g]);
        Ok(())
    }

    fn event_indicators(&self, z: &mut [f64]) -> Result<(), String> {
        z[0] = self.indicator();
        Ok(())
    }

    fn event_update(&mut self) -> Result<EventUpdate, String> {
        self.bounce();
        Ok(EventUpdate::default())
    }
}

fmi_runtime::export_fmu!(BouncingBall, model_exchange);

#[cfg(test)]
mod tests {
    use super::*;

    fn started() -> BouncingBall {
        let mut ball = BouncingBall::new(None);
        ball.exit_initialization(0.0).unwrap();
        ball
    }

    #[test]
    fn the_ball_falls_by_euler_steps_of_one_millisecond() {
        let mut ball = started();
        ball.do_step(0.0, 0.01).unwrap();
        assert_eq!(ball.steps, 10);
        let (mut h, mut v) = (1.0, 0.0);
        for _ in 0..10 {
            (h, v) = (h + SOLVER_STEP * v, v + SOLVER_STEP * -9.81);
        }
        assert_eq!(ball.x, [h, v]);
    }

    #[test]
    fn it_bounces_at_the_ground_and_comes_to_rest() {
        let mut ball = started();
        let mut bounced = false;
        for k in 0..300 {
            ball.do_step(k as f64 * 0.01, 0.01).unwrap();
            bounced |= ball.x[1] > 0.0;
            assert!(ball.x[0] >= -0.01, "{:?} at step {k}", ball.x);
        }
        assert!(bounced && ball.stopped && ball.x[1] == 0.0, "{ball:?}");
    }

    #[test]
    fn the_table_describes_as_fmi_2_and_fmi_3() {
        fmi_runtime::describe::try_model_description::<BouncingBall>("").unwrap();
        fmi_runtime::describe::try_model_description3::<BouncingBall>("").unwrap();
    }
}
