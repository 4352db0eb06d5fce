//! The RbfSmc FMU: the declaration in `fmu_units::rbf_smc`, exported.
fmi_runtime::export_fmu!(fmu_units::rbf_smc::RbfSmc);
