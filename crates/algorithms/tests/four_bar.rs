//! A planar parallelogram four-bar in closed form (the loop RBDL's documentation uses): crank
//! 1 (actuated) and crank 2 of length L, coupler of length a, gravity along −y. With the
//! cranks at angle π/2 + q from the x axis, V = g L (m₁/2 + m₂ + m₃/2) cos q, so the actuated
//! gravity torque is −g L (m₁/2 + m₂ + m₃/2) sin q, the passive joints read (−q, q), and the
//! actuated inertia is I₁ + m₁L²/4 + I₃ + m₃L²/4 + m₂L² (the coupler translates).
use ambf_algorithms::*;
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions};
use std::path::Path;

const L: f64 = 0.4;
const A: f64 = 0.3;
const M: [f64; 3] = [1.2, 0.7, 0.9];
const IZZ: [f64; 3] = [0.011, 0.006, 0.008];

fn four_bar() -> ambf_model::Model {
    build(&four_bar_source(0.0, false))
}

/// The four-bar's ADF, the closing hinge's child axis tilted by `tilt` (rad) about x, and with
/// `p2p`, two point-to-point closures (the crank then limited to ±1 rad): one from the ground
/// to the coupler's origin where it is at q = 0 (which the coupler leaves: it translates on a
/// circle), one from the ground to crank 1's hinge pivot (which never moves: implied).
fn four_bar_source(tilt: f64, p2p: bool) -> String {
    let body = |id: &str, mass: f64, izz: f64, loc: (f64, f64), com: (f64, f64)| {
        format!(
            "BODY {id}:\n  name: {id}\n  mass: {mass}\n  inertia: {{ix: {izz}, iy: {izz}, iz: {izz}}}\n  inertial offset: {{position: {{x: {}, y: {}, z: 0}}}}\n  location: {{position: {{x: {}, y: {}, z: 0}}, orientation: {{r: 0, p: 0, y: 0}}}}\n",
            com.0, com.1, loc.0, loc.1
        )
    };
    let joint = |id: &str, p: &str, c: &str, pp: (f64, f64), cp: (f64, f64), passive: bool| {
        let (ty, child_axis) = match id {
            "coupler-crank2" => ("revolute", (tilt.sin(), tilt.cos())),
            "ground-coupler" | "ground-crank1-pivot" => ("p2p", (0.0, 1.0)),
            _ => ("revolute", (0.0, 1.0)),
        };
        let limits = if p2p && id == "ground-crank1" {
            "  joint limits: {low: -1.0, high: 1.0}\n"
        } else {
            ""
        };
        format!(
            "JOINT {id}:\n  name: {id}\n  parent: BODY {p}\n  child: BODY {c}\n  parent pivot: {{x: {}, y: {}, z: 0}}\n  parent axis: {{x: 0, y: 0, z: 1}}\n  child pivot: {{x: {}, y: {}, z: 0}}\n  child axis: {{x: 0, y: {}, z: {}}}\n  type: {ty}\n  passive: {passive}\n{limits}",
            pp.0, pp.1, cp.0, cp.1, child_axis.0, child_axis.1
        )
    };
    let mut s = String::from("bodies: [BODY ground, BODY crank1, BODY coupler, BODY crank2]\njoints: [JOINT ground-crank1, JOINT ground-crank2, JOINT crank1-coupler, JOINT coupler-crank2");
    s += if p2p {
        ", JOINT ground-coupler, JOINT ground-crank1-pivot]\n"
    } else {
        "]\n"
    };
    s += &body("ground", 0.0, 0.0, (0.0, 0.0), (0.0, 0.0));
    s += &body("crank1", M[0], IZZ[0], (0.0, 0.0), (0.0, L / 2.0));
    s += &body("coupler", M[1], IZZ[1], (0.0, L), (A / 2.0, 0.0));
    s += &body("crank2", M[2], IZZ[2], (A, 0.0), (0.0, L / 2.0));
    s += &joint(
        "ground-crank1",
        "ground",
        "crank1",
        (0.0, 0.0),
        (0.0, 0.0),
        false,
    );
    s += &joint(
        "ground-crank2",
        "ground",
        "crank2",
        (A, 0.0),
        (0.0, 0.0),
        true,
    );
    s += &joint(
        "crank1-coupler",
        "crank1",
        "coupler",
        (0.0, L),
        (0.0, 0.0),
        true,
    );
    s += &joint(
        "coupler-crank2",
        "coupler",
        "crank2",
        (A, 0.0),
        (0.0, L),
        true,
    );
    if p2p {
        s += &joint(
            "ground-coupler",
            "ground",
            "coupler",
            (0.0, L),
            (0.0, 0.0),
            true,
        );
        s += &joint(
            "ground-crank1-pivot",
            "ground",
            "crank1",
            (0.0, 0.0),
            (0.0, 0.0),
            true,
        );
    }
    s
}

fn build(source: &str) -> ambf_model::Model {
    let opts = LoadOptions {
        gravity: Some(ambf_spatial::Vec3::new(0.0, -9.81, 0.0)),
        ..Default::default()
    };
    let adf = load_adf_str(source, Path::new("four_bar.yaml"), &opts).unwrap();
    build_model(&adf, &BuildOptions::default()).unwrap()
}

/// The closures' strain over the workspace in closed form: a hinge closure whose child axis is
/// tilted by α stays α out of line at every pose (its pivots meet; the best-fitting axis
/// leaves none); a p2p from the ground to the coupler's origin at q = 0 opens by the coupler's
/// translation, |P(q) − P(0)| = 2 L |sin(q/2)| with P(q) = L (−sin q, cos q), at most
/// 2 L sin(1/2) at the crank's limits ±1 rad, and with its pivots fitted by
/// max_k |P(q_k) − mean_k P(q_k)| over the 41 grid points; a p2p at crank 1's fixed hinge
/// pivot never opens. The crank is the only sampled coordinate.
#[test]
fn loop_consistency_of_a_tilted_four_bar_with_a_redundant_p2p_in_closed_form() {
    let alpha = 0.01;
    let m = build(&four_bar_source(alpha, true));
    assert_eq!(m.loops.len(), 3);
    let r = loop_consistency(&m, None).unwrap();
    assert_eq!(r.sampled, vec![m.joint_index("ground-crank1").unwrap()]);
    assert_eq!(
        (r.points_per_axis, r.closed_poses, r.unclosed_poses),
        (41, 41, 0)
    );
    let (hinge, p2p, implied) = (&r.closures[0], &r.closures[1], &r.closures[2]);
    assert_eq!(hinge.name, "coupler-crank2");
    assert!(hinge.pivot_gap < 1e-12, "{}", hinge.pivot_gap);
    let angle = hinge.axis_angle.unwrap();
    assert!((angle - alpha).abs() < 1e-12, "{angle} vs {alpha}");
    let fit = hinge.fitted.as_ref().unwrap();
    assert!(fit.gap < 1e-12 && fit.angle.unwrap() < 1e-12, "{fit:?}");
    assert_eq!(p2p.name, "ground-coupler");
    assert_eq!(p2p.axis_angle, None);
    assert_eq!(implied.name, "ground-crank1-pivot");
    assert!(implied.pivot_gap < 1e-12 && implied.fitted.as_ref().unwrap().gap < 1e-12);
    let p = |q: f64| (-L * q.sin(), L * q.cos());
    let grid: Vec<f64> = (0..41).map(|k| -1.0 + 2.0 * k as f64 / 40.0).collect();
    let mean = grid.iter().fold((0.0, 0.0), |(x, y), &q| {
        (x + p(q).0 / 41.0, y + p(q).1 / 41.0)
    });
    let fitted_gap = grid
        .iter()
        .map(|&q| (p(q).0 - mean.0).hypot(p(q).1 - mean.1))
        .fold(0.0, f64::max);
    let fit = p2p.fitted.as_ref().unwrap();
    assert!(
        (fit.gap - fitted_gap).abs() < 1e-12,
        "{} vs {fitted_gap}",
        fit.gap
    );
    // The smallest change: the two pivots move apart by P(0) − mean P, half each.
    let moved =
        (fit.parent_pivot - fit.parent_pivot_file) - (fit.child_pivot - fit.child_pivot_file);
    assert!(
        (moved.x - (mean.0 - p(0.0).0)).abs() < 1e-12
            && (moved.y - (mean.1 - p(0.0).1)).abs() < 1e-12,
        "{moved:?}"
    );
    // Ground and coupler never rotate, so shifting both pivots together changes nothing: the
    // least change splits the move, half each.
    let (da, db) = (
        fit.parent_pivot - fit.parent_pivot_file,
        fit.child_pivot - fit.child_pivot_file,
    );
    assert!((da + db).norm() < 1e-12, "{da:?} {db:?}");
    let expected = 2.0 * L * 0.5f64.sin();
    assert!(
        (p2p.pivot_gap - expected).abs() < 1e-12,
        "{} vs {expected}",
        p2p.pivot_gap
    );
    assert!((p2p.pivot_gap_at[0].abs() - 1.0).abs() < 1e-12);
    // The consistent four-bar has nothing to push on.
    let r = loop_consistency(&four_bar(), Some(9)).unwrap();
    assert_eq!(r.closed_poses, 9);
    assert!(r.closures[0].pivot_gap < 1e-12 && r.closures[0].axis_angle.unwrap() < 1e-12);
}

#[test]
fn parallelogram_four_bar_in_closed_form() {
    let m = four_bar();
    assert_eq!(m.nv, 3);
    assert_eq!(m.loops.len(), 1);
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    assert_eq!(ld.actuated.len(), 1);
    let crank1 = m.joint_index("ground-crank1").unwrap();
    let crank2 = m.joint_index("ground-crank2").unwrap();
    let coupler = m.joint_index("crank1-coupler").unwrap();
    let gl = 9.81 * L * (M[0] / 2.0 + M[1] + M[2] / 2.0);
    for q1 in [-0.9, -0.3, 0.0, 0.4, 1.1] {
        let mut q = vec![0.0; 3];
        q[crank1] = q1;
        solve_closure(&m, &mut d, &mut ld, &mut q, 1e-14, 50).unwrap();
        assert!(
            (q[crank2] - q1).abs() < 1e-12 && (q[coupler] + q1).abs() < 1e-12,
            "passive joints {q:?}"
        );
        assert_eq!(constraint_rank(&m, &mut d, &mut ld, &q).unwrap(), 2);
        let g = actuated_gravity(&m, &mut d, &mut ld, &q).unwrap()[0];
        assert!(
            (g - (-gl * q1.sin())).abs() < 1e-12,
            "gravity {g} vs {}",
            -gl * q1.sin()
        );
        let ma = closed_mass_matrix(&m, &mut d, &mut ld, &q).unwrap()[(0, 0)];
        let expected = IZZ[0] + M[0] * L * L / 4.0 + IZZ[2] + M[2] * L * L / 4.0 + M[1] * L * L;
        assert!((ma - expected).abs() < 1e-12, "M_a {ma} vs {expected}");
    }
}

/// Limits that are finite but huge, as a file may write them, are sampled within ±π (no walk
/// of 10³⁰⁸ steps); a tree has nothing to measure and one pose.
#[test]
fn loop_consistency_is_bounded_on_huge_limits_and_empty_on_a_tree() {
    let source =
        four_bar_source(0.0, true).replace("{low: -1.0, high: 1.0}", "{low: -1e308, high: 1e308}");
    let m = build(&source);
    let r = loop_consistency(&m, None).unwrap();
    assert_eq!(
        r.ranges,
        vec![(-std::f64::consts::PI, std::f64::consts::PI)]
    );
    assert_eq!(r.closed_poses + r.unclosed_poses, 41);
    assert!(r.closed_poses > 0);
    // An explicit grid is cut to at most MAX_POSES poses.
    let r = loop_consistency(&m, Some(100_000)).unwrap();
    assert_eq!(r.points_per_axis, MAX_POSES);
    let tree = ambf_test_support::models::shipped("kuka");
    let r = loop_consistency(&tree, None).unwrap();
    assert!(r.closures.is_empty() && r.sampled.is_empty());
    assert_eq!((r.closed_poses, r.unclosed_poses), (1, 0));
}
