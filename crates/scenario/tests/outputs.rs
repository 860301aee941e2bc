//! A run's output folder holds one run: a rerun into it says what it replaced, removes the
//! earlier run's plots it does not make, and leaves no temporary file behind.
use ambf_scenario::{execute, RunOptions};
use std::path::Path;

#[test]
fn a_rerun_replaces_and_removes_and_says_so() {
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/kuka_impedance_line.yaml");
    let out = std::env::temp_dir().join(format!("ambf-outputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        duration: Some(0.02),
        ..RunOptions::default()
    };
    let first = execute(
        &scenario,
        &[("plots".into(), "[position, efforts]".into())],
        &out,
        &opts,
    )
    .unwrap();
    assert!(first.replaced.is_empty() && first.removed.is_empty());
    assert!(out.join("position.png").is_file() && out.join("efforts.svg").is_file());

    let second = execute(
        &scenario,
        &[("plots".into(), "[efforts]".into())],
        &out,
        &opts,
    )
    .unwrap();
    let names = |v: &[std::path::PathBuf]| {
        let mut n: Vec<String> = v
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    };
    assert_eq!(
        names(&second.replaced),
        ["efforts.png", "efforts.svg", "log.csv", "summary.txt"]
    );
    assert_eq!(names(&second.removed), ["position.png", "position.svg"]);
    assert!(!out.join("position.png").exists());
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        left.iter().all(|n| !n.starts_with('.')),
        "temporary files left: {left:?}"
    );
    assert_eq!(left.len(), 4, "{left:?}");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A write that fails leaves neither a truncated file nor a temporary one.
#[test]
fn a_failed_write_leaves_nothing() {
    let dir = std::env::temp_dir().join(format!("ambf-atomic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("log.csv");
    std::fs::write(&target, "the earlier, complete log\n").unwrap();
    let e = ambf_scenario::output_file::write_with(&target, |w| {
        use std::io::Write;
        w.write_all(b"half a ")?;
        Err(std::io::Error::other("disk full"))
    })
    .unwrap_err();
    assert!(e.contains("log.csv") && e.contains("disk full"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&target).unwrap(),
        "the earlier, complete log\n"
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}
