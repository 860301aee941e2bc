//! Closed-loop IK: on the full MTM and PSM, targets made by forward kinematics at random closed
//! poses are reached from other closed poses, with the loops closed in the answer; the tree IK
//! on the same targets ignores the loops (its answer does not close).
use ambf_algorithms::{forward_kinematics, loop_constraints, solve_closure, Data, LoopData};
use ambf_control::{solve_ik, solve_ik_closed, IkMode, IkOptions, ToolFrame};
use ambf_model::Model;
use ambf_spatial::Se3;

fn load(name: &str) -> Model {
    ambf_test_support::models::shipped(name)
}

fn closed_pose(m: &Model, d: &mut Data, ld: &mut LoopData, s: f64) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for (c, &k) in ld.actuated.clone().iter().enumerate() {
        let (lo, hi) = (m.lower[k].max(-1.0), m.upper[k].min(1.0));
        q[k] = 0.5 * (lo + hi) + 0.3 * (hi - lo) * (s * (c as f64 + 1.0)).sin();
    }
    solve_closure(m, d, ld, &mut q, 1e-12, 50).unwrap();
    q
}

fn residual(m: &Model, d: &mut Data, ld: &mut LoopData, q: &[f64]) -> f64 {
    loop_constraints(m, d, ld, q).unwrap();
    ld.phi_pos.amax()
}

#[test]
fn closed_ik_reaches_poses_with_the_loops_closed() {
    for (name, mode) in [("mtm", IkMode::Pose), ("psm", IkMode::Position)] {
        let m = load(name);
        let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
        let tool = ToolFrame {
            link: m.nv,
            placement: Se3::identity(),
        };
        for s in [0.7, 1.9, 3.1] {
            let goal = closed_pose(&m, &mut d, &mut ld, s);
            forward_kinematics(&m, &mut d, &goal).unwrap();
            let target = d.o_m_i[tool.link] * tool.placement;
            let start = closed_pose(&m, &mut d, &mut ld, s + 0.4);
            let r = solve_ik_closed(
                &m,
                &mut d,
                &mut ld,
                tool,
                &target,
                mode,
                &start,
                &IkOptions::default(),
            )
            .unwrap();
            assert!(r.converged, "{name} {s}: {r:?}");
            forward_kinematics(&m, &mut d, &r.q).unwrap();
            let x = d.o_m_i[tool.link] * tool.placement;
            let err = (x.trans - target.trans).norm();
            let res = residual(&m, &mut d, &mut ld, &r.q);
            eprintln!(
                "{name} s={s}: {} iterations, tool error {err:.1e} m, closure {res:.1e} m",
                r.iterations
            );
            assert!(err < 1e-8, "{name}: tool error {err}");
            assert!(res < 1e-9, "{name}: closure residual {res}");
            // The tree IK on the same target ignores the loops: its answer leaves them open.
            let t = solve_ik(
                &m,
                &mut d,
                tool,
                &target,
                mode,
                &start,
                &IkOptions::default(),
            )
            .unwrap();
            let open = residual(&m, &mut d, &mut ld, &t.q);
            assert!(open > 1e-6, "{name}: the tree IK closed the loops ({open})");
        }
    }
}

/// Options no solver can use are refused by name, on the tree and the closed IK alike
/// (`--tolerance nan` used to run 2000 iterations and report "did not converge").
#[test]
fn bad_options_are_refused_by_name() {
    let m = load("mtm");
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    let tool = ToolFrame {
        link: m.nv,
        placement: Se3::identity(),
    };
    let q0 = vec![0.0; m.nv];
    let target = Se3::identity();
    for (opts, says) in [
        (
            IkOptions {
                tolerance: f64::NAN,
                ..IkOptions::default()
            },
            "tolerance must be a positive number, got NaN",
        ),
        (
            IkOptions {
                tolerance: 0.0,
                ..IkOptions::default()
            },
            "tolerance must be a positive number, got 0",
        ),
        (
            IkOptions {
                damping: -1.0,
                ..IkOptions::default()
            },
            "damping must be a positive number",
        ),
        (
            IkOptions {
                max_step: f64::INFINITY,
                ..IkOptions::default()
            },
            "max_step must be a positive number",
        ),
        (
            IkOptions {
                posture_gain: f64::NAN,
                ..IkOptions::default()
            },
            "posture_gain must be a non-negative number",
        ),
        (
            IkOptions {
                posture: Some(vec![f64::NAN; m.nv]),
                ..IkOptions::default()
            },
            "posture is not finite",
        ),
    ] {
        let e = solve_ik(&m, &mut d, tool, &target, IkMode::Pose, &q0, &opts).unwrap_err();
        assert!(e.contains(says), "{e}");
        let e = solve_ik_closed(&m, &mut d, &mut ld, tool, &target, IkMode::Pose, &q0, &opts)
            .unwrap_err();
        assert!(e.contains(says), "{e}");
    }
}
