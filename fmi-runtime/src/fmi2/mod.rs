//! The FMI 2.0 C-ABI layer: the C types, the exported functions' generic bodies (co-simulation
//! and Model Exchange) and `export_fmu!`'s FMI 2.0 half. Everything here turns C arguments
//! into the core's calls; the logic is the core's, shared with FMI 3.0.
pub mod c_types;
pub mod export;
pub mod ffi;
pub mod ffi_me;
