//! The FuzzySmc FMU: the declaration in `fmu_units::fuzzy_smc`, exported.
fmi_runtime::export_fmu!(fmu_units::fuzzy_smc::FuzzySmc);
