//! The variable table -> modelDescription.xml (FMI 2.0 and FMI 3.0) and the GUID: `common`
//! checks every row once and states it in the shared vocabulary, `me` adds Model Exchange's
//! facts, and each version's writer (`fmi2`, `fmi3`) builds its own description from them.
mod common;
mod fmi2;
mod fmi3;
mod me;

pub use common::{DescribeError, GENERATION_TOOL, LOG_CATEGORIES, TIME};
pub(crate) use common::{has_start, initial_for};
pub use fmi2::{guid, model_description, try_model_description};
pub use fmi3::{instantiation_token, try_model_description3};
