//! The CLI on a closed or full stdout/stderr: a closed pipe ends it quietly, a full disk is an
//! error with status 1, never a panic (exit 101).
use std::process::{Command, Stdio};

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ambf-force"))
}

fn kuka() -> String {
    ambf_test_support::models::shipped_path("kuka")
        .display()
        .to_string()
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    // A pipe whose read end is already closed: every write gets EPIPE.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    for args in [
        vec!["inspect", &kuka()],
        vec!["dynamics", &kuka(), "--json"],
        vec!["export-urdf", &kuka()],
    ] {
        let out = cli()
            .args(&args)
            .stdout(writer.try_clone().unwrap())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?} wrote to stderr: {err}");
    }
}

#[test]
fn a_full_disk_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = cli()
        .args(["inspect", &kuka()])
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("writing the output") && err.contains("No space left"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_failing_command_still_reports_on_a_full_stderr() {
    // stderr is /dev/full: the error cannot be shown, but the status still says so.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = cli()
        .args(["inspect", "/nonexistent.yaml"])
        .stderr(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}
