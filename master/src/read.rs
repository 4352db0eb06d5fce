//! Reading a unit's `modelDescription.xml`, FMI 2.0 ([`crate::describe`]) or FMI 3.0
//! ([`crate::describe3`]), as its root's `fmiVersion` says.

use crate::describe::{FmiVersion, UnitInfo};

/// A unit's full model description, of its version.
#[derive(Debug, Clone, PartialEq)]
pub enum Description {
    Fmi2(model_description::ModelDescription),
    Fmi3(model_description::fmi3::ModelDescription),
}

/// Reads the bytes of `modelDescription.xml` (of the unit at `path`, named in errors), FMI 2.0
/// or FMI 3.0 as its root says, into the master's view and the full description.
pub fn from_bytes(
    bytes: &[u8],
    path: &std::path::Path,
) -> crate::error::Result<(UnitInfo, Description)> {
    use model_description as md;

    let malformed = |message: String| crate::error::Error::ModelDescription {
        path: path.to_owned(),
        message,
    };
    let text = md::utf8_text(bytes).map_err(|e| malformed(e.to_string()))?;
    match md::fmi_version(text).map_err(|e| malformed(e.to_string()))? {
        FmiVersion::Fmi2 => {
            let (info, description) = crate::describe::from_fmi2(text, path)?;
            Ok((info, Description::Fmi2(description)))
        }
        FmiVersion::Fmi3 => {
            let description =
                md::fmi3::ModelDescription::from_xml(text).map_err(|e| malformed(e.to_string()))?;
            let info = crate::describe3::unit_info(&description, path, &[])?;
            Ok((info, Description::Fmi3(description)))
        }
    }
}
