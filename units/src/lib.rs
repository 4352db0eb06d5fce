//! The unit declarations: each binds a model of the `robotarm` crate to an FMI variable table
//! (a [`fmi_runtime::CoSimModel`]). The cdylib crates beside this one (`units/<Id>/`) each add
//! the one `export_fmu!` line that turns a declaration into an FMU binary; `fmu-build` reads the
//! same declarations to write modelDescription.xml and the documentation.

#![forbid(unsafe_code)]

pub mod common;
pub mod controller;
pub mod fuzzy_smc;
pub mod rbf_smc;
pub mod robot_arm3;
#[cfg(test)]
pub(crate) mod test_support;
pub mod van_der_pol;
