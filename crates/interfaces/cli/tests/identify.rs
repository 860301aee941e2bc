//! The identification workflow through the CLI, as a user runs it: `excite` designs an
//! excitation scenario, `run` executes it in the built-in simulator (AMBF's stepping: body
//! damping, one step of latency), `identify` reads the log and must return the model file's
//! own base parameters — the simulator (ABA) made the data, not the regressor under test.
//! Bad logs are refused with the file, line and column.
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ambf-force"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ambf-force-identify-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn workflow(robot: &str, loops: &str) {
    let model = ambf_test_support::models::shipped_path(robot);
    let dir = scratch(robot);
    let scenario = dir.join("excite.yaml");
    let model_s = model.display().to_string();
    let gravity = ["--gravity", "0,0,-9.81"];
    let text = ok(cli()
        .args(["excite", &model_s, "--loops", loops, "--periods", "1"])
        .args(["--iterations", "60", "--out"])
        .arg(&scenario)
        .args(gravity));
    assert!(text.contains("condition number"), "{text}");
    let run_dir = dir.join("run");
    ok(cli()
        .arg("run")
        .arg(&scenario)
        .arg("--quiet")
        .arg("--out")
        .arg(&run_dir));
    let log = run_dir.join("log.csv");
    let json = ok(cli()
        .args(["identify", &model_s, "--loops", loops, "--json"])
        .arg(&log)
        .args(gravity));
    let v: Value = serde_json::from_str(&json).unwrap();
    let base = v["base_parameters"].as_array().unwrap();
    let cond = v["condition"].as_f64().unwrap();
    let mut worst: f64 = 0.0;
    for p in base {
        let (est, file) = (p["value"].as_f64().unwrap(), p["file"].as_f64().unwrap());
        worst = worst.max((est - file).abs() / (1e-3 + file.abs()));
    }
    println!(
        "{robot}: {} base parameters, condition {cond:.3e}, worst relative error vs the file {worst:.2e}",
        base.len()
    );
    assert!(
        cond < 1e6,
        "{robot}: the excitation leaves the condition at {cond:.3e}"
    );
    assert!(
        worst < 1e-6,
        "{robot}: the file's parameters came back to {worst:.2e}"
    );
    // The consistent estimate: the same parameters (the file's are a rigid body), every
    // link physical.
    let json = ok(cli()
        .args([
            "identify",
            &model_s,
            "--loops",
            loops,
            "--method",
            "consistent",
            "--json",
        ])
        .arg(&log)
        .args(gravity));
    let c: Value = serde_json::from_str(&json).unwrap();
    assert!(
        c["inconsistent_links"].as_array().unwrap().is_empty(),
        "{c}"
    );
    for p in c["base_parameters"].as_array().unwrap() {
        let (est, file) = (p["value"].as_f64().unwrap(), p["file"].as_f64().unwrap());
        assert!((est - file).abs() <= 1e-6 * (1e-3 + file.abs()), "{p}");
    }
    // The parameter file is written whole, and the efforts plot beside it.
    let params = dir.join("params.yaml");
    ok(cli()
        .args(["identify", &model_s, "--loops", loops, "--out"])
        .arg(&params)
        .arg("--plot")
        .arg(&dir)
        .arg(&log)
        .args(gravity));
    // The ADF file with the estimate in its bodies loads (meshes beside it) and gives the
    // file's dynamics back (the data came from it).
    if robot == "kuka" {
        let adf = dir.join("identified.yaml");
        ok(cli()
            .args(["identify", &model_s, "--loops", loops, "--adf"])
            .arg(&adf)
            .arg(&log)
            .args(gravity));
        #[cfg(unix)]
        std::os::unix::fs::symlink(model.parent().unwrap().join("meshes"), dir.join("meshes"))
            .unwrap();
        let inspect = ok(cli().arg("inspect").arg(&adf));
        assert!(inspect.contains("given"), "{inspect}");
        let g = |path: &Path| -> Vec<f64> {
            let out = ok(cli()
                .arg("dynamics")
                .arg(path)
                .args(["--json", "--q", "[0.3, -0.4, 0.2, 0.5, -0.1, 0.2, 0.1]"])
                .args(gravity));
            let v: Value = serde_json::from_str(&out).unwrap();
            v["g"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        for (a, b) in g(&model).iter().zip(g(&adf)) {
            assert!(
                (a - b).abs() < 1e-7 * (1.0 + a.abs()),
                "g from the written ADF: {a} vs {b}"
            );
        }
    }
    for ext in ["png", "svg"] {
        let f = dir.join(format!("identify_efforts.{ext}"));
        let size = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
        assert!(size > 10_000, "{}: {size} bytes", f.display());
    }
    let text = std::fs::read_to_string(&params).unwrap();
    assert!(
        text.contains("links:") && text.contains("base_parameters:"),
        "{text}"
    );
    // Loaded back on top of the model (`--params`), the identified links give the file's own
    // dynamics (the data came from it), and an edited mass changes them.
    if robot == "kuka" {
        let dynamics = |extra: &[&str]| -> Vec<f64> {
            let out = ok(cli()
                .args(["dynamics", &model_s, "--json"])
                .args(["--q", "[0.3, -0.4, 0.2, 0.5, -0.1, 0.2, 0.1]"])
                .args(gravity)
                .args(extra));
            let v: Value = serde_json::from_str(&out).unwrap();
            v["g"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let plain = dynamics(&[]);
        let p = params.display().to_string();
        for (a, b) in plain.iter().zip(dynamics(&["--params", &p])) {
            assert!((a - b).abs() < 1e-8 * (1.0 + a.abs()), "g: {a} vs {b}");
        }
        let heavier = dir.join("heavier.yaml");
        // link3's mass doubled (link1 turns about the vertical: its mass is not in g).
        let at = text.find("\"link3\":").unwrap();
        let (head, tail) = text.split_at(at);
        let edited = format!(
            "{head}{}",
            tail.replacen("    mass: ", "    mass: 2.0e0 #", 1)
        );
        std::fs::write(&heavier, edited).unwrap();
        let h = heavier.display().to_string();
        let changed = dynamics(&["--params", &h]);
        let moved = plain
            .iter()
            .zip(&changed)
            .any(|(a, b)| (a - b).abs() > 1e-3);
        assert!(moved, "a heavier link3 changes g: {plain:?} vs {changed:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_parameter_files_are_refused_with_the_place() {
    let dir = scratch("badparams");
    let kuka = ambf_test_support::models::shipped_path("kuka")
        .display()
        .to_string();
    let inertia =
        "    com: [0, 0, 0]\n    inertia: {ixx: 1, iyy: 1, izz: IZZ, ixy: 0, ixz: 0, iyz: 0}\n";
    let cases = [
        (
            "links:\n  link9:\n    mass: 1\n".to_string(),
            ":2:3: parameters: `link9` is not a moving link",
        ),
        (
            format!(
                "links:\n  link1:\n    mass: -1\n{}",
                inertia.replace("IZZ", "1")
            ),
            "mass -1 kg must be positive",
        ),
        (
            format!(
                "links:\n  link1:\n    mass: 1\n{}",
                inertia.replace("IZZ", "3")
            ),
            "not those of a rigid body",
        ),
        (
            "links:\n  link1:\n    mass: 1\n    com: [0, 0]\n".to_string(),
            "must have 3 numbers",
        ),
    ];
    for (text, needle) in cases {
        let p = dir.join("p.yaml");
        std::fs::write(&p, text).unwrap();
        let out = cli()
            .args(["dynamics", &kuka, "--params"])
            .arg(&p)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("p.yaml:") && err.contains(needle),
            "{needle}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn excite_run_identify_returns_the_kukas_own_parameters() {
    workflow("kuka", "cut");
}

#[test]
fn excite_run_identify_returns_the_closed_mtms_own_parameters() {
    workflow("mtm", "closed");
}

fn identify_error(log_text: &str) -> String {
    let dir = scratch("bad");
    let log = dir.join("log.csv");
    std::fs::write(&log, log_text).unwrap();
    let out = cli()
        .arg("identify")
        .arg(ambf_test_support::models::shipped_path("kuka"))
        .arg(&log)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "a bad log is an error");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        err.contains(&log.display().to_string()),
        "names the file: {err}"
    );
    let _ = std::fs::remove_dir_all(Path::new(&dir));
    err
}

#[test]
fn bad_logs_are_refused_with_the_place() {
    let e = identify_error("t,q[base-link1],tau[base-link1]\n0,0,0\n0.001,nan,0\n0.002,0,0\n");
    assert!(e.contains(":3:2:") && e.contains("finite"), "{e}");
    let e = identify_error("t,q[base-link1],tau[base-link1]\n0,0,0\n0.001,x,0\n0.002,0,0\n");
    assert!(e.contains(":3:2:") && e.contains("not a number"), "{e}");
    let e = identify_error("t,q[base-link1]\n0,0\n0.001,0\n0.002,0\n");
    assert!(e.contains("no effort column"), "{e}");
    let e = identify_error("t,q[nojoint],tau[nojoint]\n0,0,0\n0.001,0,0\n0.002,0,0\n");
    assert!(e.contains("'nojoint' is not a joint of the model"), "{e}");
    let e = identify_error("t,q[base-link1],tau[base-link1]\n0,0,0\n0.001,0,0\n0.005,0,0\n");
    assert!(e.contains("not evenly spaced"), "{e}");
    let e = identify_error("t,q[base-link1],tau[base-link1]\n0,0,0\n0.001,0,0\n");
    assert!(e.contains("at least 3"), "{e}");
}
