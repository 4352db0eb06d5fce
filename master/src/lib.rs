//! A minimal FMI 2.0 and FMI 3.0 master.
//!
//! It knows units only as a foreign tool does: through their `.fmu` files ([`archive`]), their
//! `modelDescription.xml` ([`read`]: FMI 2.0 in [`describe`], FMI 3.0 in [`describe3`]) and the
//! C ABI of their binary ([`binding`], whose `fmi2` and `fmi3` are the only modules with
//! `unsafe`). [`Fmu`] and [`Instance`] are the safe surface over one unit; a
//! [`System`] wires named instances, orders them from the declared output dependencies and runs
//! them with a fixed communication step, recording to memory and CSV ([`Recording`]); [`ssp`]
//! writes and reads the same system as an SSP 1.0 `.ssp` file.

pub mod archive;
pub mod binding;
pub mod describe;
pub mod describe3;
mod error;
pub mod fmu;
pub mod function;
pub mod inputs;
pub mod log;
pub mod me;
pub mod read;
pub mod record;
mod record_csv;
pub mod ssp;
pub mod status;
pub mod system;
pub mod value;

pub use archive::{Limits, Unpacked};
pub use describe::{Causality, FmiVersion, IntType, UnitInfo, Variable, VariableType};
pub use error::{Error, Messages, Result};
pub use fmu::{Fmu, FmuState, Instance, InstanceOptions, Phase, Value};
pub use inputs::InputSignals;
pub use log::LogMessage;
pub use record::{EndRequest, Recording};
pub use status::{Status, ValueReference};
pub use system::{Connection, Endpoint, Experiment, ParameterBinding, RunOptions, System};
