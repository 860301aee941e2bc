//! Reading an input file (a model, a mesh, a scenario, a JSON input) safely: only regular
//! files, at most [`MAX_INPUT_BYTES`], so `/dev/zero`, a FIFO or a directory give an error
//! instead of a read that never ends or fills the memory.
use std::io::Read;
use std::path::Path;

/// The largest input file read (256 MiB: far above any robot, mesh or scenario file).
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The bytes of the regular file `path`, or why not (a clause without the path, to follow
/// "cannot read the file: ").
pub fn read_input(path: &Path) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("it is a directory, not a file".into());
    }
    if !meta.is_file() {
        return Err("it is not a regular file (a device, a pipe or a socket)".into());
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(format!(
            "it is {} bytes, more than the {} MiB an input file may have",
            meta.len(),
            MAX_INPUT_BYTES >> 20
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!(
            "it grew past {} MiB while being read",
            MAX_INPUT_BYTES >> 20
        ));
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_text(path: &Path) -> Result<String, String> {
    String::from_utf8(read_input(path)?).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        // The prefix is valid UTF-8: count its characters on the last line.
        let column = 1 + String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count();
        format!(
            "it is not UTF-8 text (a binary file?): invalid byte at line {line}, column \
             {column} (offset {at})"
        )
    })
}
