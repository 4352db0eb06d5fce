//! RobotArm3 in-process through its exported C functions: no heap allocation in doStep, get or set
//! after initialisation; 8 threads with their own instances and parameters reproduce their
//! single-threaded results bit for bit (issue 5).
#![cfg(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
))]

mod reliability_alloc_common;

use reliability_alloc_common::*;

#[global_allocator]
static ALLOC: Counting = Counting;

fmi_runtime::export_fmu!(fmu_units::robot_arm3::RobotArm3);

type Model = fmu_units::robot_arm3::RobotArm3;

include!("reliability_alloc_common/body.rs");

const MODEL: &str = "RobotArm3";
/// A tunable parameter varied per thread.
const VARIED: &str = "m[2]";
