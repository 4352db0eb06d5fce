//! VanDerPol: the Van der Pol oscillator of the Modelica Reference FMUs, a unit outside the
//! robot domain (docs/UNITS.md writes it step by step). It declares its variables and its Model
//! Exchange equations; its co-simulation is the runtime's forward Euler over those equations at
//! a fixed internal step, as the Reference FMU steps, so the two agree exactly.

use fmi_runtime::{
    CoSimModel, Declaration, DefaultExperiment, ModelExchange, SolverGrid, StateDerivative,
    StepOutcome, Variable,
};
use serde::{Deserialize, Serialize};

/// The internal step of forward Euler [s].
const SOLVER_STEP: f64 = 1e-2;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VanDerPol {
    mu: f64,
    x: [f64; 2],
    grid: SolverGrid,
}

impl CoSimModel for VanDerPol {
    const MODEL_IDENTIFIER: &'static str = "VanDerPol";
    const DESCRIPTION: &'static str = "Van der Pol oscillator (the Modelica Reference FMU's model)";

    fn variables() -> Vec<Variable<Self>> {
        let mut d = Declaration::<Self>::new();
        // At initialization the states are their start values, which depend on no parameter.
        // The writer serves fmi2SetContinuousStates; outputs are never the master's to set.
        d.output("x0", "State x0 (start 2)")
            .initially(&[])
            .and("x1", "State x1 (start 0)")
            .slice(|m| &m.x, |m| &mut m.x);
        d.fixed("mu", "Damping mu").scalar(|m| &m.mu, |m| &mut m.mu);
        d.rows()
    }

    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment::with_step(SOLVER_STEP)
    }

    fn new(_resources: Option<&std::path::Path>) -> Self {
        Self {
            mu: 1.0,
            x: [2.0, 0.0],
            grid: SolverGrid::default(),
        }
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        self.grid.start_at(start_time);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        fmi_runtime::forward_euler(self, SOLVER_STEP, |m| (&mut m.x, &mut m.grid), t, h)
    }

    const MODEL_EXCHANGE: Option<fmi_runtime::ModelExchangeHooks<Self>> =
        Some(fmi_runtime::model_exchange::hooks::<Self>());
}

/// Model Exchange (docs/FMI.md section 4a, docs/UNITS.md section 9): the states `x0`, `x1`
/// and their derivatives, which the co-simulation's Euler steps take too.
impl ModelExchange for VanDerPol {
    const STATES: &'static [&'static str] = &["x0", "x1"];

    /// At initialization both follow from the fixed start values (2, 0) alone: mu multiplies
    /// x1, which starts at 0.
    fn state_derivatives() -> Vec<StateDerivative> {
        vec![
            StateDerivative::new("der(x0) = x1", &["x1"], &[]),
            StateDerivative::new("der(x1) = mu ((1 - x0^2) x1) - x0", &["x0", "x1"], &[]),
        ]
    }

    // Inlined into the runtime's fmi2GetDerivatives (MODEL_EXCHANGE is a constant, so the call
    // is direct; across crates a function is inlined only when marked).
    #[inline]
    fn derivatives(&self, dx: &mut [f64]) -> Result<(), String> {
        let (mu, [x0, x1]) = (self.mu, self.x);
        dx.copy_from_slice(&[x1, mu * ((1.0 - x0 * x0) * x1) - x0]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stepped(h: f64, n: usize) -> VanDerPol {
        let mut m = VanDerPol::new(None);
        m.exit_initialization(0.0).unwrap();
        for k in 0..n {
            assert_eq!(m.do_step(k as f64 * h, h), Ok(StepOutcome::Ok));
        }
        m
    }

    #[test]
    fn forward_euler_on_the_solver_grid() {
        // One communication step of 0.01 is one Euler step from (2, 0): x1 += 0.01 * (-2).
        assert_eq!(stepped(0.01, 1).x, [2.0, -0.02]);
        // Ten of 0.01 and one of 0.1 take the same ten steps; 0.005 takes none, two take one.
        assert_eq!(stepped(0.1, 1).x, stepped(0.01, 10).x);
        assert_eq!(stepped(0.005, 1).x, [2.0, 0.0]);
        assert_eq!(stepped(0.005, 2).x, stepped(0.01, 1).x);
    }

    #[test]
    fn a_solver_time_far_behind_is_refused_not_caught_up() {
        let mut m = stepped(0.01, 1);
        m.grid.start_at(-1e30);
        assert!(m.do_step(0.01, 0.01).unwrap_err().contains("far behind"));
        assert_eq!(m.x, stepped(0.01, 1).x);
    }

    #[test]
    fn a_step_to_a_non_finite_state_is_discarded_keeping_the_state() {
        let mut m = VanDerPol::new(None);
        m.mu = 1e308;
        m.x = [2.0, 1.0];
        m.exit_initialization(0.0).unwrap();
        assert!(matches!(m.do_step(0.0, 0.1), Ok(StepOutcome::Discard(_))));
        assert_eq!((m.x, m.grid.taken()), ([2.0, 1.0], 0));
    }
}
