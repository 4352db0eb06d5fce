//! FuzzySmc in-process through its exported C functions: no heap allocation in doStep, get or set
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

fmi_runtime::export_fmu!(fmu_units::fuzzy_smc::FuzzySmc);

type Model = fmu_units::fuzzy_smc::FuzzySmc;

include!("reliability_alloc_common/body.rs");

const MODEL: &str = "FuzzySmc";
/// A tunable parameter varied per thread.
const VARIED: &str = "Kv[1]";
