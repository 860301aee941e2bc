//! Output files written completely or not at all: into a temporary file beside the target,
//! flushed, then renamed over it, so a full disk or a crash never leaves a truncated log,
//! summary or plot where a complete one was (or seemed to be).
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name beside `path` (`.NAME.tmp-PID-THREAD`).
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let thread = format!("{:?}", std::thread::current().id());
    let thread: String = thread.chars().filter(char::is_ascii_digit).collect();
    path.with_file_name(format!(".{name}.tmp-{}-{thread}", std::process::id()))
}

/// Writes what `fill` writes to `path`, completely or not at all.
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), String> {
    let tmp = temporary(path);
    let result = (|| {
        let mut w = BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}

/// Writes `bytes` to `path`, completely or not at all.
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_with(path, |w| w.write_all(bytes))
}
