//! `ambf-force run --plant bullet`: a scenario on AMBF's restated world, the solver-aware
//! gravity compensation holding the KUKA there, and the plant's options refused elsewhere.
use std::path::PathBuf;
use std::process::Command;

fn cli(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ambf-force"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scenario(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../../scenarios/{name}.yaml"))
        .display()
        .to_string()
}

/// The drift the summary reports.
fn drift(stdout: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.contains("drift max |q - q0|"))
        .unwrap_or_else(|| panic!("no drift line in {stdout}"));
    line.split_whitespace()
        .find_map(|w| w.parse::<f64>().ok())
        .unwrap()
}

#[test]
fn the_kuka_holds_on_the_restated_world_only_with_the_solver_aware_law() {
    let out = std::env::temp_dir().join(format!("ambf-force-cli-bullet-{}", std::process::id()));
    let o = out.display().to_string();
    let base = [
        "run",
        &scenario("kuka_gravity_hold"),
        "--plant",
        "bullet",
        "--approach",
        "2",
        "--duration",
        "2",
        "--quiet",
        "--out",
        &o,
    ];
    let (code, exact, stderr) = cli(&base);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        exact.contains("restated AMBF world (Bullet, 10 solver iterations)"),
        "{exact}"
    );
    let mut aware_args = base.to_vec();
    aware_args.extend(["--set", "controller.ambf_solver_iterations=10"]);
    let (code, aware, stderr) = cli(&aware_args);
    assert_eq!(code, 0, "{stderr}");
    let (exact, aware) = (drift(&exact), drift(&aware));
    assert!(
        exact > 3e-2 && aware < 1e-3,
        "exact {exact:.2e}, aware {aware:.2e}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_bullet_plants_options_are_its_own() {
    let s = scenario("kuka_gravity_hold");
    let (code, _, stderr) = cli(&["run", &s, "--quiet", "--solver-iterations", "20"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--solver-iterations is an option of --plant bullet"),
        "{stderr}"
    );
    let (code, _, stderr) = cli(&["run", &s, "--quiet", "--plant", "bullet", "--lockstep"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--lockstep is an option of --plant ambf"),
        "{stderr}"
    );
    let (code, _, stderr) = cli(&[
        "run",
        &s,
        "--quiet",
        "--plant",
        "bullet",
        "--solver-iterations",
        "0",
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("solver iterations 1 to"), "{stderr}");
}
