//! How the commands' output reaches the terminal, as Unix tools do it: a command writes its
//! standard output into a `String`, which is written whole when it is done; a reader that
//! closed the pipe early (`inspect … | head -1`) ends the program quietly with status 0; a
//! failed write (`> /dev/full`) is an error with status 1. Nothing panics on a closed or full
//! stdout or stderr.
use std::io::{ErrorKind, Write};
use std::process::ExitCode;

/// Writes `text` to stderr, ignoring failure (there is nowhere left to report it).
pub fn to_stderr(text: &str) {
    let mut e = std::io::stderr().lock();
    let _ = e.write_all(text.as_bytes());
    let _ = e.flush();
}

/// Writes the command's output, then its error if it failed; the exit status.
pub fn finish(out: &str, result: Result<(), String>) -> ExitCode {
    let written = {
        let mut o = std::io::stdout().lock();
        o.write_all(out.as_bytes()).and_then(|_| o.flush())
    };
    let write_error = match written {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => Some(e),
        _ => None,
    };
    if let Err(e) = &result {
        to_stderr(&format!("error: {e}\n"));
    }
    if let Some(e) = &write_error {
        to_stderr(&format!("error: writing the output to stdout: {e}\n"));
    }
    if result.is_err() || write_error.is_some() {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
