//! The generationDateAndTime of every model description: reproducible, so two builds of the same
//! sources give identical files.

use std::process::Command;
use std::time::{Duration, UNIX_EPOCH};

/// `SOURCE_DATE_EPOCH` when set (the reproducible-builds convention), else the commit time of the
/// checked-out revision, else the Unix epoch; formatted as the XSD's dateTime in UTC.
pub fn generation_date_and_time() -> String {
    let seconds = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .or_else(commit_time)
        .unwrap_or(0);
    humantime::format_rfc3339_seconds(UNIX_EPOCH + Duration::from_secs(seconds)).to_string()
}

fn commit_time() -> Option<u64> {
    let out = Command::new("git")
        .args(["log", "-1", "--format=%ct"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    String::from_utf8(out.stdout).ok()?.trim().parse().ok()
}
