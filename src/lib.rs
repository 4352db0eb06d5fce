//! The models of the project, free of any FMI concern.
//!
//! * [`plant`]: the 3-joint arm (models "paper", "planar", "elbow"), its parameters and the RK4
//!   integrator.
//! * [`control`]: the RBF-NN adaptive sliding-mode controller and the fuzzy sliding-mode
//!   controller, with their reference trajectory.
//! * [`closed_loop`]: plant + controller simulated in-process (sample = step).
//! * [`metrics`]: tracking, effort and chattering measures of docs/MODEL.md section 4.
//! * [`tuner`]: particle swarm optimisation of the RBF centres and widths.

#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod control;
pub mod metrics;
pub mod plant;
pub mod tuner;
