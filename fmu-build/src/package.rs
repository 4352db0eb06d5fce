//! Writes a `.fmu` archive deterministically: entries sorted, fixed timestamps and permissions,
//! so the same sources give the same bytes.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// The files of one archive, by path inside the archive.
#[derive(Default)]
pub struct Archive {
    entries: Vec<(String, Vec<u8>, u32)>,
}

impl Archive {
    /// Adds a regular file (mode 0644).
    pub fn add(&mut self, path: impl Into<String>, bytes: Vec<u8>) {
        self.entries.push((path.into(), bytes, 0o644));
    }

    /// Adds an executable file such as a shared library (mode 0755).
    pub fn add_executable(&mut self, path: impl Into<String>, bytes: Vec<u8>) {
        self.entries.push((path.into(), bytes, 0o755));
    }

    /// Adds an empty folder (e.g. `resources/`, which importers expect even when empty).
    pub fn add_folder(&mut self, path: &str) {
        self.entries.push((
            format!("{}/", path.trim_end_matches('/')),
            Vec::new(),
            0o755,
        ));
    }

    /// Writes the archive to `out` (replacing it atomically: a failed write leaves the old file).
    pub fn write(mut self, out: &Path) -> Result<()> {
        self.entries.sort_by(|a, b| a.0.cmp(&b.0));
        let tmp = out.with_extension("partial");
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut zip = ZipWriter::new(file);
        let mut folders: Vec<String> = Vec::new();
        for (path, bytes, mode) in &self.entries {
            if path.ends_with('/') {
                if !folders.contains(path) {
                    zip.add_directory(path.clone(), options(*mode))?;
                    folders.push(path.clone());
                }
                continue;
            }
            // Explicit folder entries: some importers look for `binaries/` before files.
            let mut prefix = String::new();
            for part in path
                .split('/')
                .collect::<Vec<_>>()
                .iter()
                .rev()
                .skip(1)
                .rev()
            {
                prefix.push_str(part);
                prefix.push('/');
                if !folders.contains(&prefix) {
                    zip.add_directory(prefix.clone(), options(0o755))?;
                    folders.push(prefix.clone());
                }
            }
            zip.start_file(path.clone(), options(*mode))?;
            zip.write_all(bytes)?;
        }
        zip.finish()?.sync_all()?;
        std::fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))?;
        Ok(())
    }
}

fn options(mode: u32) -> SimpleFileOptions {
    SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(mode)
}
