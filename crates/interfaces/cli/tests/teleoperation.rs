//! `ambf-force run` on a teleoperation file: `--compare` runs each variant and overlays them,
//! the options a teleoperation run does not take are refused with their name, and a plant's
//! options are refused without the plant.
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

fn shipped(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../../scenarios/teleoperation/{name}.yaml"))
        .display()
        .to_string()
}

#[test]
fn compare_runs_the_variants_of_a_teleoperation_file() {
    let out = std::env::temp_dir().join(format!("ambf-force-cli-teleop-{}", std::process::id()));
    let o = out.display().to_string();
    let (code, stdout, stderr) = cli(&[
        "run",
        &shipped("stiff_wall"),
        "--quiet",
        "--duration",
        "1.0",
        "--out",
        &o,
        "--compare",
        "teleoperation.passivity=off",
        "--compare",
        "teleoperation.delay_steps=2",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("[teleoperation.passivity=off]"), "{stdout}");
    assert!(stdout.contains("[teleoperation.delay_steps=2]"), "{stdout}");
    assert!(stdout.contains("delay 2/2 steps"), "{stdout}");
    assert!(out.join("compare.png").is_file());
    assert!(out.join("teleoperation.passivity=off/teleop.csv").is_file());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn options_a_teleoperation_run_does_not_take_are_named() {
    let (code, _, stderr) = cli(&["run", &shipped("free_motion"), "--quiet", "--realtime"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("--realtime is not supported"), "{stderr}");
    let (code, _, stderr) = cli(&["run", &shipped("free_motion"), "--quiet", "--lockstep"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--lockstep is an option of --plant ambf"),
        "{stderr}"
    );
    let (code, _, stderr) = cli(&["run", &shipped("free_motion"), "--quiet", "--plant", "crtk"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("--plant crtk needs --ns"), "{stderr}");
}
