//! AMBF's world restated (`ambf_algorithms::bullet`): its frames against the reduced model's
//! kinematics, AMBF's reading of a slider, the efforts that hold, and bad input. (Against
//! AMBF's own recordings: crates/simulation/tests/bullet_world.rs.)
use ambf_algorithms::bullet::{
    BulletError, BulletOptions, BulletWorld, ModelJoints, MAX_SOLVER_ITERATIONS,
};
use ambf_algorithms::{gravity, Data};
use ambf_test_support::models::shipped;
use ambf_test_support::rng::Lcg;

fn world(name: &str, iterations: usize) -> (BulletWorld, ambf_model::Model, ModelJoints) {
    let model = shipped(name);
    let opts = BulletOptions {
        iterations,
        ..Default::default()
    };
    let (world, joints) = BulletWorld::for_model(&model, opts).unwrap();
    (world, model, joints)
}

/// Placing the bodies by the joints and reading the joints back gives the positions placed:
/// the hinge's angle (sign and zero) and the slider's position are those of the frames the
/// joints are built on, on a tree (the KUKA, 7 hinges) and on the PSM's tree joints (its
/// insertion slider included), 20 random poses each.
#[test]
fn placing_by_the_joints_and_reading_them_back_agree() {
    let mut rng = Lcg(7);
    for name in ["kuka", "psm"] {
        let (mut w, model, joints) = world(name, 10);
        let n = w.joint_names().count();
        let (index, known) = (&joints.index, &joints.known);
        for _ in 0..20 {
            let mut q = vec![0.0; n];
            for (k, &j) in index.iter().enumerate() {
                let (lo, hi) = (model.lower[k], model.upper[k]);
                q[j] = if lo.is_finite() && hi.is_finite() {
                    rng.range(lo, hi)
                } else {
                    rng.sym(1.0)
                };
            }
            w.set_configuration(&q, known).unwrap();
            let mut back = vec![0.0; n];
            w.current_positions(&mut back);
            for &j in index {
                assert!(
                    (back[j] - q[j]).abs() < 1e-12,
                    "{name} joint {j}: {} vs {}",
                    back[j],
                    q[j]
                );
            }
        }
    }
}

/// AMBF publishes a slider's position from the start of the last step (what the last solve
/// computed), a hinge's from the bodies now.
#[test]
fn a_slider_reads_one_step_late_a_hinge_does_not() {
    let (mut w, _, _) = world("psm", 10);
    let n = w.joint_names().count();
    let slider = w
        .joint_names()
        .position(|j| j == "pitchendlink-maininsertionlink")
        .unwrap();
    let hinge = w
        .joint_names()
        .position(|j| j == "yawlink-pitchbacklink")
        .unwrap();
    let (mut before, mut reported, mut now) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let tau = vec![0.0; n];
    for _ in 0..50 {
        w.step(&tau).unwrap();
    }
    w.current_positions(&mut before);
    w.step(&tau).unwrap();
    w.positions(&mut reported);
    w.current_positions(&mut now);
    assert!(
        (now[slider] - before[slider]).abs() > 1e-9,
        "the slider moves"
    );
    assert_eq!(reported[slider], before[slider]);
    assert_eq!(reported[hinge], now[hinge]);
}

/// With AMBF's 10 iterations every shipped arm — the KUKA and the closed MTM, PSM and ECM
/// (soft remote-centre p2p, insertion slider) — has a holding pose at its file's pose, and
/// under its efforts the world stays there (below 1e-8 rad over 0.5 s).
#[test]
fn the_world_stays_at_its_holding_pose() {
    for name in ["kuka", "mtm", "psm", "ecm"] {
        let (mut w, _, joints) = world(name, 10);
        let n = w.joint_names().count();
        let (known, driven) = (&joints.known, &joints.active);
        let mut q = vec![0.0; n];
        w.current_positions(&mut q);
        let hold = w.hold_efforts(&q, known, driven).unwrap().to_vec();
        let mut tau = vec![0.0; n];
        for (k, &j) in driven.iter().enumerate() {
            tau[j] = hold[k];
        }
        let (mut start, mut now) = (vec![0.0; n], vec![0.0; n]);
        w.current_positions(&mut start);
        for _ in 0..500 {
            w.step(&tau).unwrap();
        }
        w.current_positions(&mut now);
        let drift = (0..n)
            .map(|j| (now[j] - start[j]).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-8, "{name}: {drift:.2e} rad in 0.5 s");
    }
}

/// With the solver converged the KUKA's holding efforts are RNEA's gravity torques.
#[test]
fn converged_holding_efforts_are_the_gravity_torques() {
    let (mut w, model, joints) = world("kuka", 500);
    let index = joints.index;
    let mut data = Data::new(&model);
    let q_model = [0.5, 0.9, -0.4, -1.2, 0.7, 1.1, -0.3];
    let g = gravity(&model, &mut data, &q_model).unwrap().clone();
    let mut q = vec![0.0; 7];
    for (k, &j) in index.iter().enumerate() {
        q[j] = q_model[k];
    }
    let hold = w.hold_efforts(&q, &[true; 7], &index).unwrap();
    for k in 0..7 {
        assert!(
            (hold[k] - g[k]).abs() < 1e-9 * g.amax(),
            "{k}: {} vs {}",
            hold[k],
            g[k]
        );
    }
}

#[test]
fn bad_input_is_refused() {
    let (mut w, _, _) = world("kuka", 10);
    let nan = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(w.step(&nan), Err(BulletError::Input { .. })));
    assert!(matches!(w.step(&[0.0; 3]), Err(BulletError::Input { .. })));
    assert!(w.set_configuration(&nan, &[true; 7]).is_err());
    assert!(matches!(
        w.hold_efforts(&[0.0; 7], &[true; 7], &[9]),
        Err(BulletError::NoHold(_))
    ));
    let model = shipped("kuka");
    for iterations in [0, MAX_SOLVER_ITERATIONS + 1] {
        let opts = BulletOptions {
            iterations,
            ..Default::default()
        };
        assert!(BulletWorld::for_model(&model, opts).is_err());
    }
    let opts = BulletOptions {
        dt: f64::NAN,
        ..Default::default()
    };
    assert!(BulletWorld::for_model(&model, opts).is_err());
}
