//! The RobotArm3 FMU (in progress).
fmi_runtime::export_fmu!(fmu_units::robot_arm3::RobotArm3);
