//! The one generic FMI 2.0 Co-Simulation runtime.
//!
//! A unit implements [`CoSimModel`] (module [`model`], no C and no `unsafe`); its cdylib is a
//! single line, `fmi_runtime::export_fmu!(TheModel);`, which emits every `fmi2*` function as a
//! forward to the generic implementation in [`ffi`].
//!
//! | module | what |
//! |---|---|
//! | [`model`] | the contract a unit implements (variable table, life cycle, stepping) |
//! | [`c_types`] | the FMI 2.0 C types, as the headers spell them |
//! | [`export`] | `export_fmu!` |
//! | [`ffi`] | the generic bodies of the exported functions: pointers, panics, state checks |
//! | [`instance`] | one instance and the logic of every call, safe Rust |
//! | [`state`] | the state machine: states and where each function is allowed |
//! | [`logging`] | logging through the master's callback, by category |
//! | [`resources`] | fmuResourceLocation to a path |
//! | [`envelope`] | the versioned, checked serialized FMU state |
//! | [`table`] | the per-model table cache |
//! | `access` | the per-row facts the hot get/set checks read, packed when the table is built |
//! | [`derivative`] | finite-difference directional derivatives |
//! | [`describe`] | the table -> modelDescription.xml generator, GUID, log categories |
pub mod model;
pub use model::*;
mod fast_paths;
mod session;
pub use fast_paths::check_real_fast_paths;
pub use session::Session;
mod access;
pub mod c_types;
pub mod derivative;
pub mod describe;
pub mod documentation;
pub mod envelope;
pub mod export;
pub mod ffi;
pub mod instance;
pub mod logging;
pub mod resources;
pub mod state;
pub mod table;
