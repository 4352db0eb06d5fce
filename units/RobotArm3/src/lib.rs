//! The RobotArm3 FMU (in progress).
