//! Builds the `.fmu` of every unit: binary, model description, documentation, resources.

use crate::cargo_build::{build_cdylibs, workspace_root};
use crate::package::Archive;
use crate::timestamp::generation_date_and_time;
use crate::units::{self, Unit};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The FMI version of an archive: its description and its platform folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    /// The folder of the binary (FMI 2.0's platform name, FMI 3.0's platform tuple).
    fn platform(self) -> &'static str {
        match self {
            Version::Fmi2 => "linux64",
            Version::Fmi3 => "x86_64-linux",
        }
    }
}

/// Builds every unit once and packs it into `out/<id>.fmu` (FMI 2.0) and `out3/<id>.fmu`
/// (FMI 3.0, the same binary); returns the paths written.
pub fn build_all(out: &Path, out3: &Path, profile: &str) -> Result<Vec<PathBuf>> {
    let units = units::all();
    let packages: Vec<&str> = units.iter().map(|u| u.package).collect();
    let lib_dir = build_cdylibs(&packages, profile)?;
    let date = generation_date_and_time();
    let mut written = Vec::new();
    for (dir, version) in [(out, Version::Fmi2), (out3, Version::Fmi3)] {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for unit in &units {
            let path = dir.join(format!("{}.fmu", unit.id));
            archive(unit, &lib_dir, &date, version)?.write(&path)?;
            written.push(path);
        }
    }
    Ok(written)
}

fn archive(unit: &Unit, lib_dir: &Path, date: &str, version: Version) -> Result<Archive> {
    let mut archive = Archive::default();
    let describe = match version {
        Version::Fmi2 => unit.model_description,
        Version::Fmi3 => unit.model_description3,
    };
    let xml = describe(date).with_context(|| format!("model description of {}", unit.id))?;
    archive.add("modelDescription.xml", xml.into_bytes());
    let so = lib_dir.join(format!("lib{}.so", unit.lib_name));
    let binary = std::fs::read(&so).with_context(|| format!("cannot read {}", so.display()))?;
    let platform = version.platform();
    archive.add_executable(format!("binaries/{platform}/{}.so", unit.id), binary);
    archive.add(
        "documentation/index.html",
        (unit.documentation)().into_bytes(),
    );
    archive.add_folder("resources");
    let resources = workspace_root()
        .join("units")
        .join(unit.id)
        .join("resources");
    for (name, bytes) in read_folder(&resources)? {
        archive.add(format!("resources/{name}"), bytes);
    }
    Ok(archive)
}

/// Every file below `folder` as (path relative to it with '/' separators, bytes); an absent
/// folder has none.
fn read_folder(folder: &Path) -> Result<Vec<(String, Vec<u8>)>> {
    let mut files = Vec::new();
    if !folder.exists() {
        return Ok(files);
    }
    let mut stack = vec![folder.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in
            std::fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))?
        {
            let path = entry?.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path
                    .strip_prefix(folder)?
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join("/");
                files.push((rel, std::fs::read(&path)?));
            }
        }
    }
    Ok(files)
}
