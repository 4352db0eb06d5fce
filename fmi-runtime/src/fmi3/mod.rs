//! The FMI 3.0 C-ABI layer: the C types, the exported functions' generic bodies (common,
//! co-simulation, Model Exchange) and `export_fmu!`'s FMI 3.0 half. As [`crate::fmi2`], it
//! only turns C arguments into the core's calls.
pub mod c_types;
pub mod export;
pub mod ffi;
pub mod ffi_me;
