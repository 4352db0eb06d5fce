//! The VanDerPol FMU: the declaration in `fmu_units::van_der_pol`, exported.
fmi_runtime::export_fmu!(fmu_units::van_der_pol::VanDerPol, model_exchange);
