//! The RobotArm3 FMU: the declaration in `fmu_units::robot_arm3`, exported.
fmi_runtime::export_fmu!(fmu_units::robot_arm3::RobotArm3, model_exchange);
