//! Bad closure input on a small planar four-bar (crank, coupler, rocker; the coupler–rocker
//! hinge closes the loop): pivots that cannot meet, an unsupported closing joint type, starts
//! far from closure and non-finite starts. Every case ends in a clear error or a closed
//! configuration, never a panic or NaN.
use ambf_algorithms::{solve_closure, Data, LoopData, LoopError};
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions, ClosureKind, Model};
use std::path::Path;

fn body(id: &str, mass: f64, x: f64, y: f64) -> String {
    format!(
        "{id}:\n  name: {}\n  mass: {mass}\n  inertia: {{ix: 0.01, iy: 0.01, iz: 0.01}}\n  inertial offset: {{position: {{x: 0, y: 0, z: 0}}}}\n  location: {{position: {{x: {x}, y: {y}, z: 0}}, orientation: {{r: 0, p: 0, y: 0}}}}\n",
        id.trim_start_matches("BODY ")
    )
}

fn joint(id: &str, parent: &str, child: &str, pp: (f64, f64), cp: (f64, f64), ty: &str) -> String {
    format!(
        "{id}:\n  name: {}\n  parent: {parent}\n  child: {child}\n  parent pivot: {{x: {}, y: {}, z: 0}}\n  parent axis: {{x: 0, y: 0, z: 1}}\n  child pivot: {{x: {}, y: {}, z: 0}}\n  child axis: {{x: 0, y: 0, z: 1}}\n  type: {ty}\n  passive: {}\n",
        id.trim_start_matches("JOINT "),
        pp.0,
        pp.1,
        cp.0,
        cp.1,
        id != "JOINT base-crank"
    )
}

/// The four-bar: ground 0.3 m, crank 0.1 m (actuated), coupler 0.3 m, rocker `rocker` m, in
/// the x–y plane, hinges along z. With `rocker = 0.1` it is a parallelogram closed at q = 0.
/// `closing` is the type of the coupler–rocker joint (the loop closure).
fn four_bar(rocker: f64, closing: &str) -> String {
    let mut s = String::from(
        "bodies: [BODY base, BODY crank, BODY coupler, BODY rocker]\njoints: [JOINT base-crank, JOINT crank-coupler, JOINT base-rocker, JOINT coupler-rocker]\n",
    );
    s += &body("BODY base", 0.0, 0.0, 0.0);
    s += &body("BODY crank", 0.5, 0.0, 0.0);
    s += &body("BODY coupler", 0.5, 0.0, 0.1);
    s += &body("BODY rocker", 0.5, 0.3, 0.0);
    s += &joint(
        "JOINT base-crank",
        "BODY base",
        "BODY crank",
        (0.0, 0.0),
        (0.0, 0.0),
        "revolute",
    );
    s += &joint(
        "JOINT crank-coupler",
        "BODY crank",
        "BODY coupler",
        (0.0, 0.1),
        (0.0, 0.0),
        "revolute",
    );
    s += &joint(
        "JOINT base-rocker",
        "BODY base",
        "BODY rocker",
        (0.3, 0.0),
        (0.0, 0.0),
        "revolute",
    );
    s += &joint(
        "JOINT coupler-rocker",
        "BODY coupler",
        "BODY rocker",
        (0.3, 0.0),
        (0.0, rocker),
        closing,
    );
    s
}

fn build(src: &str) -> Model {
    let adf = load_adf_str(src, Path::new("fourbar.yaml"), &LoadOptions::default()).unwrap();
    build_model(&adf, &BuildOptions::default()).unwrap()
}

fn line_of(src: &str, needle: &str) -> usize {
    src.lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

fn finite(q: &[f64]) -> bool {
    q.iter().all(|x| x.is_finite())
}

#[test]
fn the_parallelogram_closes_and_follows_the_crank() {
    let m = build(&four_bar(0.1, "revolute"));
    assert_eq!((m.nv, m.loops.len()), (3, 1));
    assert_eq!(m.loops[0].kind, ClosureKind::Revolute);
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    assert_eq!(ld.actuated, vec![0]);
    let mut q = vec![0.4, 0.0, 0.0];
    let rep = solve_closure(&m, &mut d, &mut ld, &mut q, 1e-12, 50).unwrap();
    assert!(rep.pivot_residual < 1e-12, "{rep:?}");
    // A parallelogram: the coupler stays parallel to the ground (q₂ = −q₁) and the rocker
    // turns with the crank (q₃ = q₁). The tree order is breadth first: crank, rocker, coupler.
    let names: Vec<&str> = m.joint_names().collect();
    let at = |n: &str| q[names.iter().position(|x| *x == n).unwrap()];
    assert!((at("base-crank") - 0.4).abs() < 1e-15);
    assert!((at("crank-coupler") + 0.4).abs() < 1e-9, "{q:?}");
    assert!((at("base-rocker") - 0.4).abs() < 1e-9, "{q:?}");
}

#[test]
fn pivots_that_cannot_meet_are_an_error_not_nan() {
    // Rocker 1 m: its pivot stays ≥ 0.6 m away from anything the crank and coupler reach.
    let src = four_bar(1.0, "revolute");
    let m = build(&src);
    // The loader already warns, naming the closing joint and its line.
    let w = m
        .warnings
        .iter()
        .find(|w| w.object == "JOINT coupler-rocker")
        .expect("a warning for the open loop");
    assert!(w.message.contains("open by"), "{}", w.message);
    assert_eq!(w.loc.line, line_of(&src, "JOINT coupler-rocker:"));
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    for start in [[0.0, 0.0, 0.0], [0.3, -1.0, 2.0], [-2.0, 3.0, -3.0]] {
        let mut q = start.to_vec();
        match solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 50) {
            Err(LoopError::NotClosed {
                iterations,
                pivot_residual,
            }) => {
                // The gap is at least 1 − 0.4 − 0.3 = 0.3 m; the error says how far and why.
                assert!(
                    pivot_residual > 0.1 && pivot_residual.is_finite(),
                    "{pivot_residual}"
                );
                assert!(iterations <= 50);
                let msg = LoopError::NotClosed {
                    iterations,
                    pivot_residual,
                }
                .to_string();
                assert!(
                    msg.contains("did not close") && msg.contains("cannot close"),
                    "{msg}"
                );
            }
            other => panic!("start {start:?}: expected NotClosed, got {other:?}"),
        }
        assert!(finite(&q), "{q:?}");
        assert_eq!(q[0], start[0], "the actuated coordinate is left alone");
    }
}

#[test]
fn far_starts_close_or_fail_cleanly() {
    let m = build(&four_bar(0.1, "revolute"));
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    // Passive starts radians (and 1e3 rad) away from the closed configuration still close
    // (the step limit keeps Newton from jumping across the workspace), possibly on the other
    // assembly branch; the residual is what the report says.
    for start in [[0.4, 2.5, -2.5], [0.4, -3.0, 3.0], [1.0, 1e3, -1e3]] {
        let mut q = start.to_vec();
        let rep = solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 100)
            .unwrap_or_else(|e| panic!("{start:?}: {e}"));
        assert!(rep.pivot_residual < 1e-10, "{start:?}: {rep:?}");
        assert!(finite(&q) && q[0] == start[0], "{q:?}");
    }
    // 1e8 rad: the angles have lost their precision (ulp ~1e-8), so the loop cannot close to
    // 1e-10 m: a clean NotClosed with a finite residual.
    let mut q = vec![-0.7, 1e8, 1e8];
    match solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 100) {
        Err(LoopError::NotClosed { pivot_residual, .. }) => {
            assert!(
                pivot_residual.is_finite() && pivot_residual > 1e-10,
                "{pivot_residual}"
            )
        }
        other => panic!("expected NotClosed, got {other:?}"),
    }
    assert!(finite(&q), "{q:?}");
}

/// A NaN or infinite start is refused before any step, naming the coordinate; the other
/// coordinates are untouched.
#[test]
fn non_finite_starts_are_an_error() {
    let m = build(&four_bar(0.1, "revolute"));
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    for (k, bad) in [(0, f64::NAN), (1, f64::INFINITY), (2, f64::NAN)] {
        let mut q = vec![0.1, 0.2, 0.3];
        q[k] = bad;
        let before = q.clone();
        let e = solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 50).unwrap_err();
        assert_eq!(e, LoopError::NonFiniteStart { index: k }, "{k}: {e:?}");
        assert!(e.to_string().contains(&format!("coordinate {k}")), "{e}");
        for j in (0..3).filter(|j| *j != k) {
            assert_eq!(q[j], before[j], "{k}: coordinate {j} changed");
        }
    }
}

#[test]
fn unsupported_closing_joint_types_name_the_joint_file_and_line() {
    for ty in [
        "spring",
        "cone twist",
        "six dof",
        "six dof spring",
        "torsion spring",
    ] {
        let src = four_bar(0.1, ty);
        let e =
            load_adf_str(&src, Path::new("fourbar.yaml"), &LoadOptions::default()).expect_err(ty);
        let msg = e.to_string();
        assert_eq!(e.object, "JOINT coupler-rocker", "{msg}");
        // The `type:` line of the closing joint (the last joint in the file).
        let line = src
            .lines()
            .enumerate()
            .filter(|(_, l)| l.starts_with("  type:"))
            .last()
            .unwrap()
            .0
            + 1;
        assert_eq!(e.loc.line, line, "{msg}");
        assert!(
            msg.contains("fourbar.yaml")
                && msg.contains(&format!("joint type '{ty}' is not supported"))
                && msg.contains("p2p"),
            "{msg}"
        );
    }
}
