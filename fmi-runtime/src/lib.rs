//! Generic FMI 2.0 co-simulation runtime (in progress).
pub mod model;
pub use model::*;
pub mod derivative;
