//! Opening an `.fmu`: a zip unpacked into a fresh temporary folder (removed on drop), refusing
//! entries that would escape it, symlinks and oversized entries; or a folder already unpacked.

use std::fs;
use std::io::{self, Read};
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// Caps on what an archive may unpack to, so a hostile file cannot fill the disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest single entry, bytes.
    pub max_entry_bytes: u64,
    /// Largest total of all entries, bytes.
    pub max_total_bytes: u64,
    /// Most entries.
    pub max_entries: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_entry_bytes: 1 << 30,
            max_total_bytes: 4 << 30,
            max_entries: 100_000,
        }
    }
}

/// The files of one FMU on disk. When unpacked from an archive they live in a temporary folder
/// that is removed when this value is dropped.
#[derive(Debug)]
pub struct Unpacked {
    root: PathBuf,
    source: PathBuf,
    _temp: Option<tempfile::TempDir>,
}

impl Unpacked {
    /// Opens `path`: a folder is used in place, a file is unpacked with default [`Limits`].
    pub fn open(path: &Path) -> Result<Self> {
        Self::open_with(path, Limits::default())
    }

    /// As [`Unpacked::open`], with explicit limits.
    pub fn open_with(path: &Path, limits: Limits) -> Result<Self> {
        let metadata = fs::metadata(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        if metadata.is_dir() {
            let root = fs::canonicalize(path).map_err(|source| Error::Io {
                path: path.to_owned(),
                source,
            })?;
            return Ok(Self {
                root,
                source: path.to_owned(),
                _temp: None,
            });
        }
        let temp = tempfile::Builder::new()
            .prefix("fmi-master-")
            .tempdir()
            .map_err(|source| Error::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        let root = fs::canonicalize(temp.path()).map_err(|source| Error::Io {
            path: temp.path().to_owned(),
            source,
        })?;
        extract(path, &root, limits)?;
        Ok(Self {
            root,
            source: path.to_owned(),
            _temp: Some(temp),
        })
    }

    /// The folder holding `modelDescription.xml` (absolute).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The `.fmu` file or folder this was opened from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The `resources` folder (which may not exist).
    pub fn resources(&self) -> PathBuf {
        self.root.join("resources")
    }
}

/// Why an entry name is refused, if it is: it must be a relative path that stays inside the
/// destination. Backslashes count as separators so a Windows-made `..\x` is caught too.
pub(crate) fn unsafe_name(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        return Some("empty name");
    }
    if name.contains('\0') {
        return Some("NUL byte in name");
    }
    let normalized = name.replace('\\', "/");
    if normalized.starts_with('/') {
        return Some("absolute path");
    }
    let bytes = normalized.as_bytes();
    if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        return Some("absolute path (drive letter)");
    }
    for component in Path::new(&normalized).components() {
        match component {
            Component::Normal(_) | Component::CurDir => {}
            Component::ParentDir => return Some("`..` leaves the destination folder"),
            Component::RootDir | Component::Prefix(_) => return Some("absolute path"),
        }
    }
    None
}

fn extract(archive_path: &Path, destination: &Path, limits: Limits) -> Result<()> {
    let io_error = |path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io { path, source }
    };
    let zip_error = |source| Error::Zip {
        path: archive_path.to_owned(),
        source,
    };
    let file = fs::File::open(archive_path).map_err(io_error(archive_path))?;
    let mut archive = zip::ZipArchive::new(io::BufReader::new(file)).map_err(zip_error)?;
    if archive.len() > limits.max_entries {
        return Err(Error::TooManyEntries {
            archive: archive_path.to_owned(),
            limit: limits.max_entries,
        });
    }
    let mut total: u64 = 0;
    for index in 0..archive.len() {
        let mut entry = archive.by_index(index).map_err(zip_error)?;
        let name = entry.name().to_owned();
        let refuse = |reason| Error::UnsafeEntry {
            archive: archive_path.to_owned(),
            entry: name.clone(),
            reason,
        };
        if let Some(reason) = unsafe_name(&name) {
            return Err(refuse(reason));
        }
        if entry.is_symlink() {
            return Err(refuse("symbolic link"));
        }
        let oversized = || Error::OversizedEntry {
            archive: archive_path.to_owned(),
            entry: name.clone(),
            limit: limits.max_entry_bytes,
        };
        if entry.size() > limits.max_entry_bytes {
            return Err(oversized());
        }
        let target = destination.join(name.replace('\\', "/"));
        if entry.is_dir() {
            fs::create_dir_all(&target).map_err(io_error(&target))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(io_error(parent))?;
        }
        // `create_new`: a repeated name must not overwrite (or write through) an earlier entry.
        let mut out = fs::File::create_new(&target).map_err(io_error(&target))?;
        // The declared size may lie: cap what is actually inflated.
        let written = io::copy(&mut (&mut entry).take(limits.max_entry_bytes + 1), &mut out)
            .map_err(io_error(&target))?;
        if written > limits.max_entry_bytes {
            return Err(oversized());
        }
        total += written;
        if total > limits.max_total_bytes {
            return Err(Error::OversizedArchive {
                archive: archive_path.to_owned(),
                limit: limits.max_total_bytes,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_escaping_the_destination_are_refused() {
        assert!(unsafe_name("../evil").is_some());
        assert!(unsafe_name("binaries/../../evil").is_some());
        assert!(unsafe_name("..\\evil").is_some());
        assert!(unsafe_name("/etc/passwd").is_some());
        assert!(unsafe_name("C:/x").is_some());
        assert!(unsafe_name("").is_some());
    }

    #[test]
    fn ordinary_names_are_accepted() {
        assert_eq!(unsafe_name("modelDescription.xml"), None);
        assert_eq!(unsafe_name("binaries/linux64/X.so"), None);
        assert_eq!(unsafe_name("./resources/a..b.txt"), None);
        assert_eq!(unsafe_name("documentation/"), None);
    }
}
