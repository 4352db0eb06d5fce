//! The registry of units this project ships: where each one's binary comes from and how its
//! model description, documentation and resources are produced (all from its declaration).

use fmi_runtime::CoSimModel;
use fmi_runtime::{describe, documentation};
use fmu_units::{
    fuzzy_smc::FuzzySmc, rbf_smc::RbfSmc, robot_arm3::RobotArm3, van_der_pol::VanDerPol,
};

/// One FMU of the project. Its resources/ are the files under `units/<id>/resources/`.
pub struct Unit {
    /// The modelIdentifier, also the file stem of `<id>.fmu` and `<id>.so`.
    pub id: &'static str,
    /// The cargo package of its cdylib.
    pub package: &'static str,
    /// The cdylib's crate name: cargo writes `lib<lib_name>.so`.
    pub lib_name: &'static str,
    /// modelDescription.xml for a generationDateAndTime.
    pub model_description: fn(&str) -> anyhow::Result<String>,
    /// The FMI 3.0 modelDescription.xml for a generationDateAndTime.
    pub model_description3: fn(&str) -> anyhow::Result<String>,
    /// documentation/index.html.
    pub documentation: fn() -> String,
}

fn model_description<M: CoSimModel>(date: &str) -> anyhow::Result<String> {
    Ok(describe::try_model_description::<M>(date)?.to_xml()?)
}

fn model_description3<M: CoSimModel>(date: &str) -> anyhow::Result<String> {
    Ok(describe::try_model_description3::<M>(date)?.to_xml()?)
}

/// Every unit, in the order they are built.
pub fn all() -> Vec<Unit> {
    vec![
        Unit {
            id: RobotArm3::MODEL_IDENTIFIER,
            package: "robotarm3-fmu",
            lib_name: "robotarm3",
            model_description: model_description::<RobotArm3>,
            model_description3: model_description3::<RobotArm3>,
            documentation: documentation::documentation_html::<RobotArm3>,
        },
        Unit {
            id: RbfSmc::MODEL_IDENTIFIER,
            package: "rbfsmc-fmu",
            lib_name: "rbfsmc",
            model_description: model_description::<RbfSmc>,
            model_description3: model_description3::<RbfSmc>,
            documentation: documentation::documentation_html::<RbfSmc>,
        },
        Unit {
            id: FuzzySmc::MODEL_IDENTIFIER,
            package: "fuzzysmc-fmu",
            lib_name: "fuzzysmc",
            model_description: model_description::<FuzzySmc>,
            model_description3: model_description3::<FuzzySmc>,
            documentation: documentation::documentation_html::<FuzzySmc>,
        },
        Unit {
            id: VanDerPol::MODEL_IDENTIFIER,
            package: "vanderpol-fmu",
            lib_name: "vanderpol",
            model_description: model_description::<VanDerPol>,
            model_description3: model_description3::<VanDerPol>,
            documentation: documentation::documentation_html::<VanDerPol>,
        },
    ]
}

/// The name of the registry `build` writes beside the FMUs.
pub const MANIFEST: &str = "manifest.json";

/// What a folder of built units holds, for everything outside this command that iterates over
/// the units (the Rust tests, the bench's per-call benchmark, the pytest suite): `units` by
/// model identifier (`<id>.fmu`), in build order, and the SSP files beside them.
#[derive(serde::Serialize)]
struct Manifest<'a> {
    units: Vec<&'a str>,
    systems: Vec<String>,
}

/// Writes `<dir>/manifest.json`: every unit of [`all`] and the `systems` (SSP files in `dir`).
pub fn write_manifest(
    dir: &std::path::Path,
    systems: &[std::path::PathBuf],
) -> anyhow::Result<std::path::PathBuf> {
    let units = all();
    let manifest = Manifest {
        units: units.iter().map(|u| u.id).collect(),
        systems: systems
            .iter()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect(),
    };
    let path = dir.join(MANIFEST);
    let text = serde_json::to_string_pretty(&manifest)? + "\n";
    std::fs::write(&path, text)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// The model identifiers of every unit, in build order.
pub fn ids() -> Vec<&'static str> {
    all().iter().map(|u| u.id).collect()
}
