//! Where a run log's values live. A log up to [`IN_MEMORY_LOG_BYTES`] is a vector in memory;
//! a longer one is streamed into an unlinked temporary file mapped into memory, so that its
//! size is bounded by the disk, not by RAM, and the kernel writes the pages out as the run
//! goes. The file's blocks are reserved before the first step: a full disk is an error before
//! the run, never a crash (SIGBUS) in its ten-millionth step.
use memmap2::MmapMut;
use std::fs::File;
use std::path::PathBuf;

/// The largest log kept in memory; beyond it, the log goes to a file (see the module doc).
pub const IN_MEMORY_LOG_BYTES: usize = 512 << 20;

/// The largest log a run may write at all, in memory or on disk.
pub const MAX_LOG_BYTES: usize = 256 << 30;

/// The folder of the file-backed logs: `AMBF_FORCE_LOG_DIR` if set, else the system's
/// temporary folder.
pub fn log_dir() -> PathBuf {
    std::env::var_os("AMBF_FORCE_LOG_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
}

/// The values of a log, row-major, appended at the end.
pub enum LogStorage {
    /// In memory.
    Memory(Vec<f64>),
    /// In a temporary file (already unlinked), mapped.
    File(FileValues),
}

/// A file-backed, growable array of f64.
pub struct FileValues {
    file: File,
    map: MmapMut,
    len: usize,
    capacity: usize,
    dir: PathBuf,
}

fn gigabytes(values: usize) -> f64 {
    values as f64 * 8.0 / 1e9
}

impl FileValues {
    /// Room for `capacity` values in a new unlinked file in `dir`, its blocks reserved.
    fn new(dir: PathBuf, capacity: usize) -> Result<FileValues, String> {
        let file = tempfile::tempfile_in(&dir).map_err(|e| {
            format!(
                "the log ({:.1} GB) goes to a temporary file in {}, which could not be \
                 created: {e}; set AMBF_FORCE_LOG_DIR to another folder",
                gigabytes(capacity),
                dir.display()
            )
        })?;
        let map = reserve(&file, &dir, capacity)?;
        Ok(FileValues {
            file,
            map,
            len: 0,
            capacity,
            dir,
        })
    }

    fn values(&self) -> &[f64] {
        // Any 8 bytes are a valid f64; the mapping is page-aligned (no unaligned head) and
        // `capacity` f64 long, of which the first `len` are written.
        let (head, body, _) = unsafe { self.map[..self.capacity * 8].align_to::<f64>() };
        debug_assert!(head.is_empty());
        &body[..self.len]
    }

    fn extend(&mut self, v: &[f64]) -> Result<(), String> {
        if self.len + v.len() > self.capacity {
            let capacity = (2 * self.capacity).max(self.len + v.len());
            self.map = reserve(&self.file, &self.dir, capacity)?;
            self.capacity = capacity;
        }
        // As in `values`: any bytes are a valid f64, and the page-aligned mapping has no head.
        let (head, body, _) = unsafe { self.map[..self.capacity * 8].align_to_mut::<f64>() };
        debug_assert!(head.is_empty());
        body[self.len..self.len + v.len()].copy_from_slice(v);
        self.len += v.len();
        Ok(())
    }
}

/// Sizes `file` to `capacity` values with its disk blocks allocated, and maps it.
fn reserve(file: &File, dir: &std::path::Path, capacity: usize) -> Result<MmapMut, String> {
    let bytes = capacity.max(1) as u64 * 8;
    let failed = |e: std::io::Error| {
        format!(
            "the log needs {:.1} GB of disk in {}: {e}; shorten `duration`, lengthen `dt`, \
             or set AMBF_FORCE_LOG_DIR to a folder with room",
            bytes as f64 / 1e9,
            dir.display()
        )
    };
    allocate(file, bytes).map_err(failed)?;
    // The file is ours alone (unlinked) and outlives the mapping, which `FileValues` owns.
    unsafe { MmapMut::map_mut(file) }.map_err(failed)
}

#[cfg(target_os = "linux")]
fn allocate(file: &File, bytes: u64) -> std::io::Result<()> {
    rustix::fs::fallocate(file, rustix::fs::FallocateFlags::empty(), 0, bytes)
        .map_err(std::io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn allocate(file: &File, bytes: u64) -> std::io::Result<()> {
    file.set_len(bytes)
}

impl LogStorage {
    /// Storage for `values` f64 (in memory up to [`IN_MEMORY_LOG_BYTES`], else in a file in
    /// [`log_dir`]); an error past [`MAX_LOG_BYTES`] or when the disk has no room.
    pub fn for_values(values: usize) -> Result<LogStorage, String> {
        let bytes = values as f64 * 8.0;
        if bytes > MAX_LOG_BYTES as f64 {
            return Err(format!(
                "the log would take {:.1} GB, more than the {} GB a run may log; shorten \
                 `duration` or lengthen `dt`",
                bytes / 1e9,
                MAX_LOG_BYTES >> 30
            ));
        }
        if bytes <= IN_MEMORY_LOG_BYTES as f64 {
            Ok(LogStorage::Memory(Vec::with_capacity(values)))
        } else {
            FileValues::new(log_dir(), values).map(LogStorage::File)
        }
    }

    /// Storage for `values` f64 in a new temporary file in `dir`, whatever the size.
    pub fn in_file(dir: PathBuf, values: usize) -> Result<LogStorage, String> {
        FileValues::new(dir, values).map(LogStorage::File)
    }

    /// The values appended so far.
    pub fn values(&self) -> &[f64] {
        match self {
            LogStorage::Memory(v) => v,
            LogStorage::File(f) => f.values(),
        }
    }

    /// Appends `v` (an error only when a file-backed log must grow and the disk is full).
    pub fn extend(&mut self, v: &[f64]) -> Result<(), String> {
        match self {
            LogStorage::Memory(d) => {
                d.extend_from_slice(v);
                Ok(())
            }
            LogStorage::File(f) => f.extend(v),
        }
    }

    /// Whether the values are in a file.
    pub fn is_file(&self) -> bool {
        matches!(self, LogStorage::File(_))
    }
}

impl Clone for LogStorage {
    /// A copy in memory (a file-backed log is copied into a new file; if that fails, the copy
    /// is in memory).
    fn clone(&self) -> LogStorage {
        match self {
            LogStorage::Memory(v) => LogStorage::Memory(v.clone()),
            LogStorage::File(f) => {
                let values = f.values();
                FileValues::new(f.dir.clone(), values.len())
                    .and_then(|mut g| g.extend(values).map(|()| g))
                    .map_or_else(|_| LogStorage::Memory(values.to_vec()), LogStorage::File)
            }
        }
    }
}

impl std::fmt::Debug for LogStorage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (kind, len) = match self {
            LogStorage::Memory(v) => ("memory", v.len()),
            LogStorage::File(v) => ("file", v.len),
        };
        write!(f, "LogStorage({kind}, {len} values)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_values_grow_and_read_back() {
        let mut f = FileValues::new(std::env::temp_dir(), 3).expect("a temporary file");
        let xs: Vec<f64> = (0..1000).map(|k| k as f64 * 0.5 - 7.0).collect();
        for chunk in xs.chunks(7) {
            f.extend(chunk).expect("room on the disk");
        }
        assert_eq!(f.values(), &xs[..]);
        let copy = LogStorage::File(f).clone();
        assert!(copy.is_file());
        assert_eq!(copy.values(), &xs[..]);
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_it() {
        let dir = std::env::temp_dir().join("ambf-force-no-such-folder/deeper");
        let e = FileValues::new(dir, 10).err().expect("no such folder");
        assert!(e.contains("ambf-force-no-such-folder"), "{e}");
    }

    #[test]
    fn past_the_bound_is_refused_before_allocating() {
        let e = LogStorage::for_values(usize::MAX / 16).unwrap_err();
        assert!(e.contains("more than the 256 GB"), "{e}");
    }
}
