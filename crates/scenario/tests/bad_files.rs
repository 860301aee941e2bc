//! Malformed scenarios: every error names the file, the line and the object, and nothing is
//! run half-configured.
use ambf_scenario::{Scenario, ScenarioError};
use std::path::{Path, PathBuf};

fn path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/bad.yaml")
}

/// A valid scenario; the cases below replace one of its lines.
const BASE: &str = "\
name: base
model: ../models/blender-kuka.yaml
gravity: [0, 0, -9.81]
duration: 0.05
initial:
  q: {link1-link2: 0.5, link3-link4: -1.2, link5-link6: 0.6}
tool:
  body: link7
  offset: [0, 0, 0.05]
controller:
  type: cartesian_impedance
  stiffness_scale: 0.5
  posture_stiffness: 5.0
trajectory:
  type: hold
disturbances:
  - force: [1, 0, 0]
    start: 0.01
";

/// BASE with line `line` (1-based) replaced by `text` (may hold several lines).
fn with_line(line: usize, text: &str) -> String {
    BASE.lines()
        .enumerate()
        .map(|(k, l)| if k + 1 == line { text } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

fn err(text: &str) -> ScenarioError {
    match Scenario::from_str_with(text, &path(), &[]) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

fn check(e: &ScenarioError, line: usize, object: &str, needles: &[&str]) {
    let shown = e.to_string();
    assert_eq!(e.line, line, "wrong line: {shown}");
    assert!(
        e.object.contains(object),
        "object '{}' is not '{object}': {shown}",
        e.object
    );
    assert!(shown.contains("bad.yaml:"), "{shown}");
    for n in needles {
        assert!(shown.contains(n), "'{n}' missing from: {shown}");
    }
}

#[test]
fn the_base_is_valid() {
    Scenario::from_str_with(BASE, &path(), &[]).unwrap();
}

#[test]
fn unknown_top_level_key_lists_the_valid_ones() {
    let e = err(&with_line(4, "durration: 0.05"));
    check(
        &e,
        4,
        "scenario",
        &[
            "unknown key `durration`",
            "did you mean `duration`",
            "valid keys:",
            "effort_limits",
        ],
    );
}

#[test]
fn unknown_nested_key() {
    let e = err(&with_line(12, "  stifness_scale: 0.5"));
    check(
        &e,
        12,
        "controller",
        &["`stifness_scale`", "did you mean `stiffness_scale`"],
    );
}

#[test]
fn missing_keys() {
    let e = err(&with_line(2, "# no model"));
    check(&e, 1, "scenario", &["missing the required key `model`"]);
    let e = err(&with_line(4, "# no duration"));
    check(&e, 1, "scenario", &["`duration`"]);
    let e = err(&with_line(11, "  mode: pose"));
    check(&e, 11, "controller", &["missing the required key `type`"]);
}

#[test]
fn wrong_types() {
    let e = err(&with_line(4, "duration: long"));
    check(
        &e,
        4,
        "scenario",
        &["`duration` must be a number", "the string 'long'"],
    );
    let e = err(&with_line(3, "gravity: [0, 0]"));
    check(&e, 3, "scenario", &["`gravity` must have 3 numbers"]);
    let e = err(&with_line(12, "  stiffness_scale: [1, 2]"));
    check(
        &e,
        12,
        "controller",
        &["`stiffness_scale` must have 6 numbers"],
    );
    let e = err(&with_line(15, "  type: hold\n  offset: yes"));
    check(&e, 16, "trajectory", &["`offset` must be a list"]);
}

#[test]
fn unknown_body_suggests_the_nearest() {
    let e = err(&with_line(8, "  body: lnik7"));
    check(
        &e,
        8,
        "tool",
        &["unknown body `lnik7`", "did you mean `link7`", "link1"],
    );
    let e = err(&with_line(8, "  body: base"));
    check(&e, 8, "tool", &["fixed to the world"]);
    let e = err(&with_line(17, "  - force: [1, 0, 0]\n    body: lnk3"));
    check(
        &e,
        18,
        "disturbances[0]",
        &["unknown body `lnk3`", "did you mean `link3`"],
    );
}

#[test]
fn unknown_joint_suggests_the_nearest() {
    let e = err(&with_line(6, "  q: {link1-link2: 0.5, link3-lnik4: -1.2}"));
    check(
        &e,
        6,
        "initial",
        &[
            "unknown joint `link3-lnik4`",
            "did you mean `link3-link4`",
            "base-link1",
        ],
    );
}

#[test]
fn gains_of_the_wrong_size() {
    let text = with_line(11, "  type: joint_pd\n  kp: [100, 100, 100]\n  kd: 2");
    let e = err(&text.replace("  stiffness_scale: 0.5\n  posture_stiffness: 5.0\n", ""));
    check(
        &e,
        12,
        "controller (joint_pd)",
        &["`kp` has 3 gains, the model has 7 joints"],
    );
    let text = with_line(11, "  type: joint_pd\n  kp: {base-link1: 10}\n  kd: 2");
    let e = err(&text.replace("  stiffness_scale: 0.5\n  posture_stiffness: 5.0\n", ""));
    check(
        &e,
        12,
        "controller (joint_pd)",
        &["no value for joint `link1-link2`", "default"],
    );
}

#[test]
fn negative_stiffness() {
    let e = err(&with_line(12, "  stiffness_scale: -0.5"));
    check(&e, 12, "controller", &["must not be negative", "-0.5"]);
    let e = err(&with_line(12, "  stiffness: {x: 100, z: -3}"));
    check(
        &e,
        12,
        "controller",
        &["`stiffness.z` must not be negative"],
    );
    let text = with_line(
        11,
        "  type: joint_impedance\n  stiffness: {default: 10, link1-link2: -1}\n  damping: 1",
    );
    let e = err(&text.replace("  stiffness_scale: 0.5\n  posture_stiffness: 5.0\n", ""));
    check(
        &e,
        12,
        "controller",
        &["`stiffness` of `link1-link2` must not be negative"],
    );
}

#[test]
fn unreadable_model() {
    let e = err(&with_line(2, "model: ../models/no-such-robot.yaml"));
    check(&e, 2, "scenario", &["does not exist", "no-such-robot.yaml"]);
    // A file that exists but is not an ADF robot.
    let e = err(&with_line(2, "model: kuka_gravity_hold.yaml"));
    check(&e, 2, "scenario", &["cannot load the model"]);
}

#[test]
fn invalid_choices() {
    let e = err(&with_line(11, "  type: impedance"));
    check(
        &e,
        11,
        "controller",
        &["'impedance'", "cartesian_impedance", "valid values"],
    );
    // `euler` is the short name of `semi_implicit_euler`, as in Python's `Simulator`.
    let e = err(&with_line(4, "duration: 0.05\nintegrator: verlet"));
    check(
        &e,
        5,
        "scenario",
        &["'verlet'", "semi_implicit_euler, euler, rk4"],
    );
    let e = err(&with_line(
        15,
        "  type: joint_quintic\n  to: {link1-link2: 0.1}\n  duration: 1",
    ));
    check(&e, 15, "trajectory", &["joint-space trajectory"]);
}

#[test]
fn semantic_errors() {
    let e = err(&with_line(18, "    start: 0.01\n    end: 0.005"));
    check(&e, 17, "disturbances[0]", &["must be after"]);
    let e = err(&with_line(6, "  q: {link1-link2: 0.5, link3-link4: -2.5}"));
    check(&e, 6, "initial", &["outside its limits", "link3-link4"]);
    let e = err(&with_line(
        6,
        "  q: {link1-link2: 0.5}\n  tool_pose: {position: [3, 3, 3]}",
    ));
    check(&e, 7, "initial", &["not reachable"]);
    let e = err(&with_line(4, "duration: -1"));
    check(&e, 4, "scenario", &["must be positive"]);
    let e = err(&BASE.replace("  - force: [1, 0, 0]\n    start", "  - start"));
    check(&e, 17, "disturbances[0]", &["needs a `force`"]);
}

#[test]
fn yaml_syntax_error_has_a_line() {
    let e = err(&with_line(6, "  q: {link1-link2: 0.5, link3-link4: -1.2"));
    assert!(e.line >= 6, "{e}");
    assert!(e.to_string().contains("not a valid YAML file"), "{e}");
}

#[test]
fn override_errors_name_the_override() {
    let e = Scenario::from_str_with(
        BASE,
        &path(),
        &[("controller.stiffness_scale".into(), "-1".into())],
    )
    .err()
    .unwrap();
    assert_eq!(
        e.from_override.as_deref(),
        Some("controller.stiffness_scale=-1"),
        "{e}"
    );
    assert!(e.to_string().contains("command-line override"), "{e}");
    let e = Scenario::from_str_with(BASE, &path(), &[("duration.x".into(), "1".into())])
        .err()
        .unwrap();
    assert!(e.to_string().contains("not a mapping"), "{e}");
    // An override of an absent key adds it.
    let s = Scenario::from_str_with(BASE, &path(), &[("dt".into(), "0.002".into())]).unwrap();
    assert_eq!(s.sim.dt, 0.002);
}

/// `loops: closed` reports an unreachable tool pose (closed-loop IK), `controller_model:
/// serial` needs a closed plant, and a loop-free model has nothing to close; the messages say why.
#[test]
fn closed_loop_options_are_checked() {
    let mtm = "\
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
duration: 0.05
loops: closed
controller:
  type: gravity_compensation
";
    let load = |extra: &str| Scenario::from_str_with(&format!("{mtm}{extra}"), &path(), &[]);
    assert!(load("").is_ok());
    for (extra, needle) in [
        (
            "initial: {tool_pose: {position: [0, 0, 3.0]}}\n",
            "not reachable",
        ),
        ("controller_model: partial\n", "controller_model"),
        ("closure: springy\n", "closure"),
    ] {
        let e = load(extra)
            .err()
            .unwrap_or_else(|| panic!("{extra} accepted"));
        assert!(e.to_string().contains(needle), "{extra}: {e}");
    }
    let cut = mtm.replace("loops: closed", "loops: cut");
    let e = Scenario::from_str_with(&format!("{cut}controller_model: serial\n"), &path(), &[])
        .err()
        .expect("serial needs a closed plant");
    assert!(e.to_string().contains("needs `loops: closed`"), "{e}");
    let e = Scenario::from_str_with(&format!("{cut}closure: soft\n"), &path(), &[])
        .err()
        .expect("closure needs a closed plant");
    assert!(e.to_string().contains("needs `loops: closed`"), "{e}");
    // A model without closures has nothing to close: the closed law is the tree law, said
    // once (the same answer as `dynamics --closed`, `ik --closed` and Python's loops="closed").
    let kuka = BASE.replace("name: base", "name: base\nloops: closed");
    let s = Scenario::from_str_with(&kuka, &path(), &[]).expect("closed on a loop-free model");
    assert!(
        s.warnings.iter().any(|w| w.contains("no loop closures")),
        "{:?}",
        s.warnings
    );
}

/// A Cartesian stiffness too high for the step is reported at load (the MTM's light wrist
/// under a 50 N·m/rad pose task: the stiffest mode of K^½ Λ⁻¹ K^½ has ω_n·dt > 0.5), a soft
/// rotational stiffness is not, and the shipped scenarios load without warnings.
#[test]
fn too_stiff_cartesian_axes_are_warned_about() {
    let mtm = "\
model: ../models/blender-mtm.yaml
gravity: [0, 0, -9.81]
duration: 0.05
initial:
  q: {OutPitchShoulder-ArmParallel: 0.3, ArmParallel-BottomArm: -0.3, WristPlatform-WristPitch: 0.4}
tool:
  body: WristRoll
controller:
  type: cartesian_impedance
  mode: pose
  stiffness_reference: {translational: 1000, rotational: 50}
";
    let s = Scenario::from_str_with(mtm, &path(), &[]).unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("ω_n·dt")),
        "{:?}",
        s.warnings
    );
    let soft = Scenario::from_str_with(
        &mtm.replace("rotational: 50", "rotational: 0.0001"),
        &path(),
        &[],
    )
    .unwrap();
    assert!(soft.warnings.is_empty(), "{:?}", soft.warnings);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "yaml") {
            let s = Scenario::load(&p).unwrap();
            assert!(s.warnings.is_empty(), "{}: {:?}", p.display(), s.warnings);
        }
    }
}

/// An error made from a library error keeps it as its `source()`; the positioned message
/// already holds its text, and an error of the scenario's own has no source.
#[test]
fn library_errors_are_the_source() {
    use ambf_scenario::LibraryError;
    use ambf_simulation::SimError;
    use std::error::Error;

    let e = err(&with_line(2, "model: kuka_gravity_hold.yaml"));
    let source = e.source().expect("a model that cannot load is the source");
    let Some(LibraryError::Model(model_err)) = e.source.as_deref() else {
        panic!("expected a model error as the source, got {source:?}");
    };
    assert_eq!(
        source.downcast_ref::<Box<LibraryError>>().map(|b| &**b),
        e.source.as_deref()
    );
    let model_file = path().with_file_name("kuka_gravity_hold.yaml");
    assert_eq!(model_err.loc.file, model_file);
    assert_eq!(
        e.message,
        format!("cannot load the model: {model_err}"),
        "{e}"
    );
    assert_eq!(source.to_string(), model_err.to_string());
    assert!(model_err.source().is_none());

    let e = err(&with_line(6, "  q: {link1-link2: 0.5, link3-link4: -2.5}"));
    match e.source.as_deref() {
        Some(LibraryError::Simulation(s)) => {
            assert!(
                matches!(s, SimError::OutsideLimits { joint, .. } if joint == "link3-link4"),
                "{s:?}"
            );
            assert_eq!(e.message, s.to_string());
        }
        other => panic!("expected the simulator's limit error as the source, got {other:?}"),
    }
    assert!(e.source().is_some());

    let e = err(&with_line(4, "durration: 0.05"));
    assert!(e.source().is_none(), "{e}");
}

/// A latency the command queue cannot hold is refused at its line before anything allocates
/// (`latency_steps: 1000000000000` used to abort on a 24 TB allocation).
#[test]
fn absurd_latency_is_refused_before_allocating() {
    let e = err(&with_line(
        4,
        "duration: 0.05\nlatency_steps: 1000000000000",
    ));
    check(
        &e,
        5,
        "scenario",
        &["latency_steps = 1000000000000 is more than 10000 steps"],
    );
    let ok = with_line(4, "duration: 0.05\nlatency_steps: 10000");
    assert!(Scenario::from_str_with(&ok, &path(), &[]).is_ok());
}

/// A run of more steps than a run may take is refused by the loader, before anything is
/// allocated (the log's own bound, 256 GB, is checked in the log's unit tests).
#[test]
fn a_run_of_absurd_length_is_refused_before_allocating() {
    let e = err(&with_line(4, "duration: 60000"));
    assert!(e.to_string().contains("more than 50 million steps"), "{e}");
}

/// A run whose log passes the in-memory bound (1.2 million steps of the KUKA, 614 MB) is
/// prepared with its log in a temporary file, its blocks reserved up front.
#[test]
fn a_long_run_logs_to_a_file() {
    let s = Scenario::from_str_with(&with_line(4, "duration: 1200"), &path(), &[]).unwrap();
    let p = ambf_scenario::Prepared::new(s, &ambf_scenario::RunOptions::default()).unwrap();
    assert_eq!(p.steps(), 1_200_000);
    assert!(p.log().is_file_backed());
    assert!(p
        .scenario()
        .warnings
        .iter()
        .any(|w| w.contains("614.4 MB") && w.contains("file")));
    assert!(1_200_000 * p.log().width() * 8 > ambf_scenario::IN_MEMORY_LOG_BYTES);
    let s = Scenario::from_str_with(&with_line(4, "duration: 2"), &path(), &[]).unwrap();
    let p = ambf_scenario::Prepared::new(s, &ambf_scenario::RunOptions::default()).unwrap();
    assert!(!p.log().is_file_backed());
}

/// A gain that takes a number, a list or a mapping says so when given a string.
#[test]
fn a_gain_of_the_wrong_kind_names_every_form_it_takes() {
    let e = err(&with_line(12, "  stiffness_scale: abc"));
    check(
        &e,
        12,
        "controller",
        &[
            "`stiffness_scale` must be a number, a list of 6 numbers or a mapping",
            "got the string 'abc'",
        ],
    );
}

/// A joint-space `fourier` excitation in place of BASE's controller and trajectory.
fn fourier(joints: &str) -> String {
    BASE.replace(
        "controller:\n  type: cartesian_impedance\n  stiffness_scale: 0.5\n  posture_stiffness: 5.0\ntrajectory:\n  type: hold\n",
        &format!(
            "controller:\n  type: computed_torque\n  kp: 400\n  kd: 40\ntrajectory:\n  type: fourier\n  base_hz: 0.5\n  periods: 1\n  joints:\n{joints}"
        ),
    )
}

#[test]
fn a_fourier_excitation_must_start_at_rest_and_stay_in_the_limits() {
    // Valid: Σ a = 0, Σ l·b = 0.
    let ok = fourier("    link1-link2: {a: [0.2, -0.2], b: [0.2, -0.1]}\n");
    Scenario::from_str_with(&ok, &path(), &[]).unwrap();
    let e = err(&fourier(
        "    link1-link2: {a: [0.2, 0.1], b: [0.0, 0.0]}\n",
    ));
    check(&e, 15, "trajectory", &["does not start at rest", "Σ a = 0"]);
    let e = err(&fourier("    link1-link2: {a: [20, -20], b: [0, 0]}\n"));
    check(
        &e,
        15,
        "trajectory",
        &["leaves the limits of joint `link1-link2`"],
    );
    let e = err(&fourier("    link1-link2: {a: [0.2], b: [0.2, -0.1]}\n"));
    check(&e, 19, "trajectory", &["same length"]);
    let e = err(&fourier("    nojoint: {a: [0.2, -0.2], b: [0.2, -0.1]}\n"));
    check(&e, 19, "trajectory", &["nojoint"]);
}
