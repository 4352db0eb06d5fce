//! Builds the units' cdylibs with the same cargo and profile that built this command, so the
//! FMUs and the tools that test them share one set of build artefacts.

use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use std::process::Command;

/// The workspace root (this crate sits one level below it).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu-build lives inside the workspace")
        .to_path_buf()
}

/// The cargo target folder: `CARGO_TARGET_DIR` when set, else `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| {
            if p.is_absolute() {
                p
            } else {
                workspace_root().join(p)
            }
        })
        .unwrap_or_else(|| workspace_root().join("target"))
}

/// The profile this binary was built with: "release" or "dev".
pub fn own_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "dev"
    } else {
        "release"
    }
}

/// Builds the given cdylib packages and returns the folder holding their `lib*.so`.
pub fn build_cdylibs(packages: &[&str], profile: &str) -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root())
        .args(["build", "--profile", profile]);
    for p in packages {
        cmd.args(["-p", p]);
    }
    // Built on their own, the cdylibs resolve their shared dependencies (serde, nalgebra, the
    // runtime, the models) with fewer features than this command did, and cargo compiles all of
    // them a second time. Built beside this command's own package, they resolve to the features
    // already compiled: nothing is rebuilt but the cdylibs themselves (this binary is fresh).
    if profile == own_profile() {
        cmd.args(["-p", env!("CARGO_PKG_NAME")]);
    }
    let status = cmd
        .status()
        .context("cannot run cargo to build the units")?;
    if !status.success() {
        bail!("cargo build of the units failed ({status})");
    }
    let folder = if profile == "dev" { "debug" } else { profile };
    Ok(target_dir().join(folder))
}
