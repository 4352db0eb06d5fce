//! A minimal FMI 2.0 co-simulation master.
//!
//! It knows units only as a foreign tool does: through their `.fmu` files ([`archive`]), their
//! `modelDescription.xml` ([`describe`]) and the C ABI of their binary ([`binding`], the one
//! module with `unsafe`). [`Fmu`] and [`Instance`] are the safe surface over one unit; a
//! [`System`] wires named instances, orders them from the declared output dependencies and runs
//! them with a fixed communication step, recording to memory and CSV ([`Recording`]); [`ssp`]
//! writes and reads the same system as an SSP 1.0 `.ssp` file.

pub mod archive;
pub mod binding;
pub mod describe;
mod error;
pub mod fmu;
pub mod log;
pub mod me;
pub mod record;
mod record_csv;
pub mod ssp;
pub mod status;
pub mod system;

pub use archive::{Limits, Unpacked};
pub use describe::{Causality, UnitInfo, Variable, VariableType};
pub use error::{Error, Messages, Result};
pub use fmu::{Fmu, FmuState, Instance, InstanceOptions, Phase, Value};
pub use log::LogMessage;
pub use record::{EndRequest, Recording};
pub use status::{Status, ValueReference};
pub use system::{Connection, Endpoint, Experiment, ParameterBinding, RunOptions, System};
