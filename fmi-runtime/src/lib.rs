//! The one generic FMI runtime, FMI 2.0 and FMI 3.0, co-simulation and Model Exchange.
//!
//! A unit implements [`CoSimModel`] (module [`model`], no C and no `unsafe`; with
//! [`ModelExchange`] for Model Exchange); its cdylib is a single line,
//! `fmi_runtime::export_fmu!(TheModel);`, which emits every `fmi2*` and `fmi3*` function as a
//! forward to the generic bodies of [`fmi2`] and [`fmi3`].
//!
//! The core knows no C type and no FMI version: the declaration ([`Declaration`]), the table
//! ([`table`]), FMI 3.0's variables over its rows ([`arrays`]), the one state table ([`state`]),
//! the status ([`status`]), every call's logic (`instance`, `instance_me`, `instance_arrays`),
//! logging ([`logging`]), the serialized state ([`envelope`]), the in-process [`Session`], and
//! the description writers ([`describe`], [`documentation`]) with their parser of unit strings
//! ([`units_of_measure`]). The C boundary is `abi` (what both versions share) and the two
//! sibling layers [`fmi2`] and [`fmi3`], where all `unsafe` lives.
#![warn(missing_docs)]

pub mod model;
pub use model::*;
mod declaration;
pub use declaration::{Declaration, Family};
pub mod model_exchange;
pub use model_exchange::{EventUpdate, ModelExchange, StateDerivative, StateVector};
mod fixed_step;
pub use fixed_step::{SolverGrid, forward_euler};
mod session;
pub use session::Session;
mod abi;
mod access;
pub mod arrays;
mod derivative;
pub mod describe;
pub mod describer;
pub use describe::TIME;
pub mod documentation;
pub mod envelope;
mod fingerprint;
pub mod fmi2;
pub use fmi2::{c_types, ffi, ffi_me};
pub mod fmi3;
mod instance;
mod instance_arrays;
mod instance_me;
pub mod logging;
mod resources;
mod rows;
pub mod state;
pub mod status;
pub mod table;
pub mod units_of_measure;
