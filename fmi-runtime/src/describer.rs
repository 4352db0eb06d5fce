//! What a packager reads of a unit without loading its binary: the unit's model descriptions
//! (FMI 2.0 and FMI 3.0) and its documentation, as one JSON object.
//!
//! [`export_fmu!`](crate::export_fmu) names the model of a cdylib in a Rust-only item, the unit
//! struct `__FmuUnit` implementing [`Exported`]; it emits no function, so the shipped binary
//! exports nothing but the `fmi2*` and `fmi3*` symbols. `fmu-build package` writes a small
//! program that links the unit's crate as an ordinary Rust library (its `rlib`, built by the
//! same toolchain) and prints [`describe_json`] of that item; nothing crosses a dynamic-library
//! boundary. The object carries [`FORMAT`] and the runtime's version first, so that a packager
//! reading another format refuses it naming both versions instead of misreading it.

use serde::{Deserialize, Serialize};

use crate::model::CoSimModel;

/// The version of the JSON [`describe_json`] writes: raised whenever [`Description`] changes
/// in a way an older packager would misread.
pub const FORMAT: u32 = 1;

/// The version of this runtime (the crate's `CARGO_PKG_VERSION`).
pub const RUNTIME_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The model a cdylib exports, as [`export_fmu!`](crate::export_fmu) states it: implemented
/// by the crate's `__FmuUnit`, a unit struct with no code.
pub trait Exported {
    /// The model type given to `export_fmu!`.
    type Model: CoSimModel;
    /// Whether `export_fmu!` was given `model_exchange`, that is whether the binary exports
    /// FMI 2.0's Model Exchange functions.
    const MODEL_EXCHANGE: bool;
}

/// What the packager needs of one unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Description {
    /// [`FORMAT`] of the runtime that wrote it.
    pub format: u32,
    /// [`RUNTIME_VERSION`] of the runtime that wrote it.
    pub runtime_version: String,
    /// The model's `MODEL_IDENTIFIER`.
    pub model_identifier: String,
    /// Whether the binary exports FMI 2.0's Model Exchange functions ([`Exported::MODEL_EXCHANGE`]).
    pub exports_model_exchange: bool,
    /// Whether the model declares Model Exchange ([`CoSimModel::MODEL_EXCHANGE`] is `Some`).
    pub declares_model_exchange: bool,
    /// The files, or why the declaration cannot be described.
    pub files: Result<Files, String>,
}

/// The generated files of one unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Files {
    /// The FMI 2.0 `modelDescription.xml`.
    pub model_description: String,
    /// The FMI 3.0 `modelDescription.xml`.
    pub model_description3: String,
    /// `documentation/index.html`.
    pub documentation: String,
}

/// The description of the exported unit `U`, with `generation_date_and_time` (an
/// `xs:dateTime`, or empty for none) in both model descriptions.
pub fn describe<U: Exported>(generation_date_and_time: &str) -> Description {
    let files = || -> Result<Files, String> {
        let fmi2 = crate::describe::try_model_description::<U::Model>(generation_date_and_time)
            .map_err(|e| e.to_string())?;
        let fmi3 = crate::describe::try_model_description3::<U::Model>(generation_date_and_time)
            .map_err(|e| e.to_string())?;
        Ok(Files {
            model_description: fmi2.to_xml().map_err(|e| e.to_string())?,
            model_description3: fmi3.to_xml().map_err(|e| e.to_string())?,
            documentation: crate::documentation::documentation_html::<U::Model>(),
        })
    };
    Description {
        format: FORMAT,
        runtime_version: RUNTIME_VERSION.to_owned(),
        model_identifier: U::Model::MODEL_IDENTIFIER.to_owned(),
        exports_model_exchange: U::MODEL_EXCHANGE,
        declares_model_exchange: U::Model::MODEL_EXCHANGE.is_some(),
        files: files(),
    }
}

/// [`describe`] as one line of JSON, `format` and `runtime_version` its first fields.
pub fn describe_json<U: Exported>(generation_date_and_time: &str) -> String {
    serde_json::to_string(&describe::<U>(generation_date_and_time))
        .expect("a description is plain strings and flags")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{StepOutcome, Variable};
    use crate::{Declaration, describe};

    #[derive(Clone, Debug, Serialize, Deserialize)]
    struct Gain {
        k: f64,
    }

    impl CoSimModel for Gain {
        const MODEL_IDENTIFIER: &'static str = "Gain";
        const DESCRIPTION: &'static str = "A parameter";
        fn variables() -> Vec<Variable<Self>> {
            let mut d = Declaration::<Self>::new();
            d.fixed("k", "Gain").scalar(|m| &m.k, |m| &mut m.k);
            d.rows()
        }
        fn new(_: Option<&std::path::Path>) -> Self {
            Self { k: 2.0 }
        }
        fn exit_initialization(&mut self, _: f64) -> Result<(), String> {
            Ok(())
        }
        fn do_step(&mut self, _: f64, _: f64) -> Result<StepOutcome, String> {
            Ok(StepOutcome::Ok)
        }
    }

    struct Unit;
    impl Exported for Unit {
        type Model = Gain;
        const MODEL_EXCHANGE: bool = false;
    }

    #[test]
    fn the_json_holds_the_files_the_writers_give() {
        let date = "2024-01-01T00:00:00Z";
        let json = describe_json::<Unit>(date);
        assert!(json.starts_with(&format!(
            "{{\"format\":{FORMAT},\"runtime_version\":\"{RUNTIME_VERSION}\","
        )));
        let read: Description = serde_json::from_str(&json).unwrap();
        let files = read.files.as_ref().unwrap();
        let fmi2 = describe::try_model_description::<Gain>(date).unwrap();
        assert_eq!(files.model_description, fmi2.to_xml().unwrap());
        let fmi3 = describe::try_model_description3::<Gain>(date).unwrap();
        assert_eq!(files.model_description3, fmi3.to_xml().unwrap());
        assert_eq!(
            files.documentation,
            crate::documentation::documentation_html::<Gain>()
        );
        assert_eq!(read.model_identifier, "Gain");
        assert!(!read.exports_model_exchange && !read.declares_model_exchange);
    }
}
