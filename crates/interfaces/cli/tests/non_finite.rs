//! No command exits 0 with a non-finite number: an overflowing input is an error that names
//! the result, the joint and the input that made it so.
use std::process::Command;

fn cli(args: &[&str]) -> (Option<i32>, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_ambf-force"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn kuka() -> String {
    ambf_test_support::models::shipped_path("kuka")
        .display()
        .to_string()
}

#[test]
fn a_huge_velocity_is_named() {
    let (code, out, err) = cli(&[
        "dynamics",
        &kuka(),
        "--json",
        "--qd",
        r#"{"link1-link2": 1e200}"#,
    ]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("is not finite") && err.contains("qd['link1-link2'] = 1e200"),
        "{err}"
    );
}

#[test]
fn a_huge_gravity_is_named() {
    let (code, out, err) = cli(&["dynamics", &kuka(), "--gravity", "0,0,-1e308", "--json"]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        err.contains("is not finite") && err.contains("a gravity component of 1e308 m/s²"),
        "{err}"
    );
}

#[test]
fn eval_refuses_states_that_are_not_objects_and_unknown_keys() {
    let dir = std::env::temp_dir().join(format!("ambf-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (doc, says) in [
        (r#"{"states": [1, 2]}"#, "states[0] must be an object"),
        (r#"{"states": [{"qdot": [0]}]}"#, r#"unknown key "qdot""#),
        (
            r#"{"states": [{"q": {"nope": 1}}]}"#,
            "unknown joint 'nope'",
        ),
    ] {
        let input = dir.join("states.json");
        std::fs::write(&input, doc).unwrap();
        let p = input.display().to_string();
        let (code, out, err) = cli(&["eval", &kuka(), "--input", &p]);
        assert_eq!(code, Some(1), "{doc}: {out}{err}");
        assert!(err.contains(says) && err.contains(&p), "{doc}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_refuses_zero_calls_and_unknown_operations() {
    let (code, out, err) = cli(&["bench", &kuka(), "--calls", "0"]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        err.contains("--calls and --runs must be at least 1"),
        "{err}"
    );
    let (code, out, err) = cli(&[
        "bench",
        &kuka(),
        "--only",
        "foo",
        "--calls",
        "10",
        "--runs",
        "1",
    ]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        err.contains("'foo' is not an operation of this model") && err.contains("rnea"),
        "{err}"
    );
    // The closed-loop operations are not offered on the loop-free KUKA.
    let (code, _, err) = cli(&[
        "bench",
        &kuka(),
        "--only",
        "closed_fd",
        "--calls",
        "10",
        "--runs",
        "1",
    ]);
    assert_eq!(code, Some(1), "{err}");
}
