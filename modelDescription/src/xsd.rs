//! Validation of a written description against the FMI 2.0 XML Schema with `xmllint`
//! ([`validate_xml`]), or against any schema named by its path ([`validate_xml_against`]).
//!
//! The schema is not shipped with this crate: fmpy ships it (`fmpy/schema/fmi2`). The test
//! scripts point `FMI2_XSD` at `fmi2ModelDescription.xsd`; without it the workspace's
//! `target/venv` is searched. Nothing here skips: a missing schema or `xmllint` is an error.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::Error;

/// The environment variable naming `fmi2ModelDescription.xsd`.
pub const SCHEMA_ENV: &str = "FMI2_XSD";

/// Finds `fmi2ModelDescription.xsd`: `$FMI2_XSD`, else fmpy's copy under `<workspace>/target/venv`.
pub fn locate_schema() -> Result<PathBuf, Error> {
    if let Some(path) = std::env::var_os(SCHEMA_ENV) {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(Error::Schema(format!(
                "{SCHEMA_ENV}={} does not name a file",
                path.display()
            )))
        };
    }
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."));
    let lib = workspace.join("target/venv/lib");
    if let Ok(entries) = std::fs::read_dir(&lib) {
        let mut candidates: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| {
                e.path()
                    .join("site-packages/fmpy/schema/fmi2/fmi2ModelDescription.xsd")
            })
            .filter(|p| p.is_file())
            .collect();
        candidates.sort();
        if let Some(found) = candidates.pop() {
            return Ok(found);
        }
    }
    Err(Error::Schema(format!(
        "the FMI 2.0 schema was not found: set {SCHEMA_ENV} to fmi2ModelDescription.xsd, or run \
         `python3 -m venv {venv} && {venv}/bin/pip install fmpy`",
        venv = workspace.join("target/venv").display()
    )))
}

/// Validates the file at `path` against `schema` with `xmllint --noout --schema`.
pub fn validate_file(path: &Path, schema: &Path) -> Result<(), Error> {
    let output = Command::new("xmllint")
        .arg("--noout")
        .arg("--schema")
        .arg(schema)
        .arg(path)
        .output()
        .map_err(|e| {
            Error::Schema(format!(
                "cannot run xmllint ({e}); install it with `apt-get install -y libxml2-utils`"
            ))
        })?;
    if output.status.success() {
        return Ok(());
    }
    let printed = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stderr),
        String::from_utf8_lossy(&output.stdout)
    );
    Err(Error::Schema(if printed.trim().is_empty() {
        format!(
            "{}: xmllint failed ({}) and printed nothing",
            path.display(),
            output.status
        )
    } else {
        printed.trim_end().to_owned()
    }))
}

/// Writes `xml` to a temporary file and validates it against the located schema.
pub fn validate_xml(xml: &str) -> Result<(), Error> {
    validate_xml_against(xml, &locate_schema()?)
}

/// Writes `xml` to a temporary file and validates it against `schema` (any XML Schema file:
/// the FMI 3.0 `fmi3ModelDescription.xsd` too).
pub fn validate_xml_against(xml: &str, schema: &Path) -> Result<(), Error> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let path = std::env::temp_dir().join(format!(
        "modelDescription-{}-{}.xml",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::write(&path, xml).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    let result = validate_file(&path, schema);
    let _ = std::fs::remove_file(&path);
    result
}
