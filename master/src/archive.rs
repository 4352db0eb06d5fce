//! Opening an `.fmu`: a zip unpacked into a fresh temporary folder (removed on drop), refusing
//! entries that would escape it, symlinks, oversized entries and entries that inflate far more
//! than real files do; or a folder already unpacked.

use std::cell::Cell;
use std::fs;
use std::io::{self, Read, Seek, Write};
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;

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
    /// Most bytes an entry may unpack to per compressed byte read for it, past its first
    /// [`RATIO_FREE_BYTES`]; the same bound holds for the archive's entries together, past their
    /// first [`ARCHIVE_RATIO_FREE_BYTES`]. Checked
    /// while inflating, against the compressed bytes actually read (a header's sizes may lie), so
    /// a small file cannot cost much disk: with the default, a 1.4 MB file holding 1 GiB of
    /// zeros is refused after writing about 1 MiB.
    pub max_ratio: u64,
}

/// How much of an entry may unpack regardless of [`Limits::max_ratio`]: 1 MiB. A small file may
/// compress as well as it likes (a description of repeated elements, a table of zeros) without
/// risk, and the ratio of a few bytes says little.
pub const RATIO_FREE_BYTES: u64 = 1 << 20;

/// How much the entries together may unpack regardless of [`Limits::max_ratio`]: 16 MiB, room
/// for many small files each using its free MiB, while thousands of them (a bomb made of small
/// entries) still stop there.
pub const ARCHIVE_RATIO_FREE_BYTES: u64 = 16 << 20;

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_entry_bytes: 1 << 30,
            max_total_bytes: 4 << 30,
            max_entries: 100_000,
            // 100: no entry of a real FMU comes near it. The project's own units inflate 2.5
            // times (binaries) to 9.4 times (descriptions), their SSPs' SystemStructure.ssd 14.5
            // times, the Modelica Reference FMUs' sources at most 10.9 times; a deflated run of
            // zeros, the plain zip bomb, about 1000 times. 100 is also the bound Apache POI's
            // ZipSecureFile applies by default for the same purpose.
            max_ratio: 100,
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

/// Counts the bytes read through it: the compressed bytes an entry really consumed.
struct Counting<R> {
    inner: R,
    read: Rc<Cell<u64>>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read.set(self.read.get() + n as u64);
        Ok(n)
    }
}

impl<R: Seek> Seek for Counting<R> {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// Bytes unpacked against compressed bytes read, for one entry or the whole archive.
#[derive(Default, Clone, Copy)]
struct Inflation {
    unpacked: u64,
    compressed: u64,
}

impl Inflation {
    fn exceeds(self, max_ratio: u64, free_bytes: u64) -> bool {
        self.unpacked > free_bytes && self.unpacked > self.compressed.saturating_mul(max_ratio)
    }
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
    let read = Rc::new(Cell::new(0));
    let reader = Counting {
        inner: io::BufReader::new(file),
        read: Rc::clone(&read),
    };
    let mut archive = zip::ZipArchive::new(reader).map_err(zip_error)?;
    if archive.len() > limits.max_entries {
        return Err(Error::TooManyEntries {
            archive: archive_path.to_owned(),
            limit: limits.max_entries,
        });
    }
    let mut total = Inflation::default();
    let mut buffer = vec![0; 64 << 10];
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
        // The declared sizes may lie: what is actually inflated, and read, is what counts. Each
        // chunk is checked before it is written.
        let start = read.get();
        let mut this = Inflation::default();
        loop {
            let n = entry.read(&mut buffer).map_err(io_error(&target))?;
            if n == 0 {
                break;
            }
            this.unpacked += n as u64;
            this.compressed = read.get() - start;
            let all = Inflation {
                unpacked: total.unpacked + this.unpacked,
                compressed: total.compressed + this.compressed,
            };
            if this.unpacked > limits.max_entry_bytes {
                return Err(oversized());
            }
            if all.unpacked > limits.max_total_bytes {
                return Err(Error::OversizedArchive {
                    archive: archive_path.to_owned(),
                    limit: limits.max_total_bytes,
                });
            }
            for (inflation, free_bytes, whole_archive) in [
                (this, RATIO_FREE_BYTES, false),
                (all, ARCHIVE_RATIO_FREE_BYTES, true),
            ] {
                if inflation.exceeds(limits.max_ratio, free_bytes) {
                    return Err(Error::CompressionRatio {
                        archive: archive_path.to_owned(),
                        entry: name.clone(),
                        whole_archive,
                        max_ratio: limits.max_ratio,
                        free_bytes,
                        unpacked: inflation.unpacked,
                        compressed: inflation.compressed,
                    });
                }
            }
            out.write_all(&buffer[..n]).map_err(io_error(&target))?;
        }
        total.unpacked += this.unpacked;
        total.compressed += this.compressed;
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
