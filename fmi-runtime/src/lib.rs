//! The one generic FMI 2.0 Co-Simulation runtime.
//!
//! A unit implements [`CoSimModel`] (module [`model`], no C and no `unsafe`); its cdylib is a
//! single line, `fmi_runtime::export_fmu!(TheModel);`, which emits every `fmi2*` function as a
//! forward to the generic implementation in [`ffi`].
//!
//! | module | what |
//! |---|---|
//! | [`model`] | the contract a unit implements (variable table, life cycle, stepping) |
//! | [`declaration`](Declaration) | how a unit declares its variables, a family per statement |
//! | [`model_exchange`] | the Model Exchange contract of a unit (states, derivative function) |
//! | [`ffi_me`] | the Model Exchange functions: their state machine, checks and bodies |
//! | [`fixed_step`](forward_euler) | a co-simulation step derived from the Model Exchange equations |
//! | `describe_me` | the Model Exchange part of modelDescription.xml |
//! | [`c_types`] | the FMI 2.0 C types, as the headers spell them |
//! | [`export`] | `export_fmu!` |
//! | [`ffi`] | the generic bodies of the exported functions: pointers, panics, state checks |
//! | `instance` | one instance and the logic of every call, safe Rust |
//! | [`session`](Session) | the same logic for in-process callers, by variable name |
//! | [`state`] | the state machine: states and where each function is allowed |
//! | [`logging`] | logging through the master's callback, by category |
//! | `resources` | fmuResourceLocation to a path |
//! | [`envelope`] | the versioned, checked serialized FMU state |
//! | [`table`] | the per-model table cache |
//! | `access` | the per-row facts the hot get/set checks read, packed when the table is built |
//! | `derivative` | finite-difference directional derivatives |
//! | [`describe`] | the table -> modelDescription.xml generator, GUID, log categories |
//! | [`documentation`] | the table -> documentation/index.html |
//!
//! The modules without a link are internal: a unit and its tools see the contract, the
//! generators, the session and what `export_fmu!` needs.
pub mod model;
pub use model::*;
mod declaration;
pub use declaration::{Declaration, Family};
pub mod model_exchange;
pub use model_exchange::{EventUpdate, ModelExchange, StateDerivative};
mod fixed_step;
pub use fixed_step::{SolverGrid, forward_euler};
mod session;
pub use session::Session;
mod abi;
mod access;
pub mod arrays;
mod derivative;
pub mod describe;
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
