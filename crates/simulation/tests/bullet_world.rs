//! AMBF's world restated ([`ambf_algorithms::bullet`]) against AMBF itself (tests/data): the
//! KUKA's free fall under gravity and its effort step, each recorded with AMBF's default 10
//! solver iterations and with 200, and the full MTM under the closed model's gravity torques
//! (10 iterations); and the holding efforts it finds, against the exact gravity torques
//! (a converged solver) and in closed loop (AMBF's default solver).
mod common;
use ambf_algorithms::bullet::{BulletOptions, BulletWorld};
use ambf_description::{load_adf, LoadOptions};
use ambf_spatial::Vec3;

/// A recording's joint names (the `q_` columns), and per row the time, q and tau.
struct Recording {
    joints: Vec<String>,
    rows: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

fn recording(name: &str) -> Recording {
    let csv = std::fs::read_to_string(common::manifest().join("tests/data").join(name)).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |prefix: &str| -> Vec<usize> {
        (0..header.len())
            .filter(|&i| header[i].starts_with(prefix))
            .collect()
    };
    let (qc, tc) = (col("q_"), col("tau_"));
    let t = header.iter().position(|h| *h == "t").unwrap();
    let joints = qc.iter().map(|&i| header[i][2..].to_string()).collect();
    let rows = lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let f = |i: &usize| v[*i].parse::<f64>().unwrap();
            (
                f(&t),
                qc.iter().map(f).collect(),
                tc.iter().map(f).collect(),
            )
        })
        .collect();
    Recording { joints, rows }
}

/// Replays the recording's efforts (row k's acting over the step after it) from the file's
/// pose in a Bullet world of `model` and returns per step the max |q − q_AMBF| over the
/// recorded joints, and the world's q of the recorded joints per step.
fn replay(
    model: &str,
    name: &str,
    gravity: bool,
    iterations: usize,
    steps: usize,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let opts = LoadOptions {
        gravity: gravity.then(|| Vec3::new(0.0, 0.0, -9.81)),
        ..Default::default()
    };
    let adf = load_adf(&common::manifest().join("../../models").join(model), &opts).unwrap();
    let mut world = BulletWorld::from_adf(
        &adf,
        BulletOptions {
            iterations,
            ..Default::default()
        },
    )
    .unwrap();
    let rec = recording(name);
    let names: Vec<String> = world.joint_names().map(String::from).collect();
    let index: Vec<usize> = rec
        .joints
        .iter()
        .map(|j| names.iter().position(|n| n == j).unwrap())
        .collect();
    let mut q = vec![0.0; names.len()];
    let mut tau = vec![0.0; names.len()];
    let mut errors = Vec::new();
    let mut qs = Vec::new();
    for (_, q_ambf, tau_row) in rec.rows.iter().take(steps) {
        world.step(&tau).unwrap();
        world.positions(&mut q);
        let err = index
            .iter()
            .zip(q_ambf)
            .map(|(&i, qa)| (q[i] - qa).abs())
            .fold(0.0, f64::max);
        errors.push(err);
        qs.push(index.iter().map(|&i| q[i]).collect());
        for (&i, t) in index.iter().zip(tau_row) {
            tau[i] = *t;
        }
    }
    (errors, qs)
}

fn max_up_to(errors: &[f64], steps: usize) -> f64 {
    errors[..steps].iter().cloned().fold(0.0, f64::max)
}

fn kuka_world(iterations: usize) -> BulletWorld {
    let opts = LoadOptions {
        gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
        ..Default::default()
    };
    let adf = load_adf(
        &common::manifest().join("../../models/blender-kuka.yaml"),
        &opts,
    )
    .unwrap();
    BulletWorld::from_adf(
        &adf,
        BulletOptions {
            iterations,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Measured max |q − q_AMBF| (rad) up to 0.1 s, 0.25 s, 0.5 s and the first joint limit
/// (0.538 s), then over the whole 2 s with the limits acting: 10 iterations 9.2e-10, 7.2e-9,
/// 5.8e-8, 1.2e-7 and 1.3e-7; 200 iterations 8.0e-10, 7.4e-9, 6.3e-8, 9.5e-8 and 2.0e-7 — the
/// float32 of AMBF's messages. Asserted: 1e-8, 5e-8, 3e-7, 5e-7 and 1e-6. (The
/// reduced-coordinate simulator: 1.7e-3 up to the limit at 10 iterations.)
#[test]
fn the_restated_world_follows_ambfs_free_fall_at_10_and_200_iterations() {
    for (name, iterations) in [
        ("kuka_gravity_free_fall_nofloor.csv", 10),
        ("kuka_gravity_free_fall_200_iterations.csv", 200),
    ] {
        let (e, _) = replay("blender-kuka.yaml", name, true, iterations, usize::MAX);
        assert_eq!(e.len(), 2000);
        for (steps, bound) in [
            (100, 1e-8),
            (250, 5e-8),
            (500, 3e-7),
            (538, 5e-7),
            (2000, 1e-6),
        ] {
            let err = max_up_to(&e, steps);
            assert!(
                err < bound,
                "{name}: {err:.2e} rad up to step {steps} (bound {bound:.0e})"
            );
        }
    }
}

/// The effort step (no gravity): measured 2.2e-8 and 2.1e-8 rad (10 and 200 iterations) up to
/// 0.1 s, 1.4e-7 and 1.8e-7 up to 0.278 s, before the first joint limit, and 3.9e-7 and 3.6e-7
/// over the whole 1.5 s with the limits acting. Asserted: 1e-7, 5e-7 and 1e-6. (The
/// reduced-coordinate simulator: 6.5e-3 and 1.9e-4 up to the limit.)
#[test]
fn the_restated_world_follows_ambfs_effort_step() {
    for (name, iterations) in [
        ("kuka_effort_step_10_iterations.csv", 10),
        ("kuka_effort_step_200_iterations.csv", 200),
    ] {
        let (e, _) = replay("blender-kuka.yaml", name, false, iterations, usize::MAX);
        for (steps, bound) in [(100, 1e-7), (278, 5e-7), (1500, 1e-6)] {
            let err = max_up_to(&e, steps);
            assert!(
                err < bound,
                "{name}: {err:.2e} rad up to step {steps} (bound {bound:.0e})"
            );
        }
    }
}

/// The solver's iterations are what the early error was: the 10-iteration world is 9.2e-10 rad
/// from the 10-iteration free fall up to 0.1 s, the 200-iteration world 1.5e-4.
#[test]
fn the_iteration_count_decides_the_first_tenth_of_a_second() {
    let name = "kuka_gravity_free_fall_nofloor.csv";
    let (right, _) = replay("blender-kuka.yaml", name, true, 10, 100);
    let (wrong, _) = replay("blender-kuka.yaml", name, true, 200, 100);
    let (right, wrong) = (max_up_to(&right, 100), max_up_to(&wrong, 100));
    assert!(
        1e4 * right < wrong,
        "10 iterations {right:.2e}, 200 {wrong:.2e}"
    );
}

/// The full MTM (closed, 3 loop closures, all hinges) from its ADF pose under the closed
/// model's gravity torques as AMBF logged them (10 iterations, tests/data): measured 6.1e-8
/// rad over the 2 s, while AMBF itself crept 3.74e-2 on `WristPitch-WristYaw`. Asserted: 5e-7,
/// and each joint's last position within 1e-6 of AMBF's.
#[test]
fn the_restated_world_creeps_as_ambfs_mtm_does() {
    let name = "mtm_full_gravity_compensation_hold.csv";
    let (e, qs) = replay("blender-mtm.yaml", name, true, 10, usize::MAX);
    let rec = recording(name);
    let err = max_up_to(&e, e.len());
    assert!(err < 5e-7, "{err:.2e} rad");
    let last = rec.rows.len() - 1;
    for (j, (ambf, world)) in rec.rows[last].1.iter().zip(&qs[last]).enumerate() {
        let name = &rec.joints[j];
        assert!(
            (ambf - world).abs() < 1e-6,
            "{name}: AMBF {ambf}, world {world}"
        );
    }
    let wrist = rec
        .joints
        .iter()
        .position(|j| j == "WristPitch-WristYaw")
        .unwrap();
    assert!(rec.rows[last].1[wrist].abs() > 3e-2, "AMBF's wrist crept");
}

const KUKA_POSE: [f64; 7] = [0.3, -0.5, 0.2, 0.8, -0.3, 0.4, 0.1];

/// With the solver converged (200 iterations) the efforts that hold the KUKA still in the
/// restated world are the exact gravity torques of the reduced model (RNEA): a maximal-
/// coordinate solve against a recursive one. Measured: within 3.6e-13 of the largest torque.
#[test]
fn a_converged_solver_holds_with_the_exact_gravity_torques() {
    let model = common::kuka();
    let mut data = ambf_algorithms::Data::new(&model);
    let g = ambf_algorithms::gravity(&model, &mut data, &KUKA_POSE)
        .unwrap()
        .clone();
    let mut world = kuka_world(200);
    let all: Vec<usize> = (0..7).collect();
    let hold = world.hold_efforts(&KUKA_POSE, &[true; 7], &all).unwrap();
    let scale = g.amax();
    for j in 0..7 {
        assert!(
            (hold[j] - g[j]).abs() < 1e-9 * scale,
            "joint {j}: {} vs g {}",
            hold[j],
            g[j]
        );
    }
}

/// With AMBF's 10 iterations the holding efforts differ from g(q) by up to 0.3 %
/// (`link2-link3` −0.26 %, `link6-link7` +0.30 %), and from the pose they find the world
/// holds to round-off under them.
#[test]
fn ten_iterations_hold_with_other_efforts() {
    let model = common::kuka();
    let mut data = ambf_algorithms::Data::new(&model);
    let g = ambf_algorithms::gravity(&model, &mut data, &KUKA_POSE)
        .unwrap()
        .clone();
    let mut world = kuka_world(10);
    let all: Vec<usize> = (0..7).collect();
    let hold = world
        .hold_efforts(&KUKA_POSE, &[true; 7], &all)
        .unwrap()
        .to_vec();
    let rel = |j: usize| (hold[j] - g[j]) / g[j].abs();
    assert!(rel(2) < -1e-3 && rel(6) > 1e-3, "{} {}", rel(2), rel(6));
    let mut q = vec![0.0; 7];
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        world.step(&hold).unwrap();
        world.positions(&mut q);
        worst = worst.max(
            (0..7)
                .map(|j| (q[j] - KUKA_POSE[j]).abs())
                .fold(0.0, f64::max),
        );
    }
    assert!(worst < 1e-9, "{worst:.2e} rad in 2 s");
}

/// The law in closed loop on the restated world with AMBF's 10 iterations and one step of
/// latency, from the exact pose at rest, 2 s: the exact gravity torques let the KUKA creep
/// (measured 7.45e-2 rad; AMBF itself crept 7.5e-2 in the shared recording and 8.0e-2 in
/// our lock-step run), the holding efforts hold it (5.8e-4).
#[test]
fn the_solver_aware_gravity_compensation_holds_the_kuka_at_10_iterations() {
    use ambf_control::trajectory::{JointHold, Reference};
    use ambf_control::{ControllerSpec, Loops, RobotState};
    let model = std::sync::Arc::new(common::kuka());
    let drift = |ambf_solver_iterations: Option<usize>| {
        let spec = ControllerSpec::GravityCompensation {
            friction: None,
            ambf_solver_iterations,
        };
        let hold = Reference::JointHold(JointHold {
            q: KUKA_POSE.to_vec(),
        });
        let mut law = spec.build(model.clone(), Loops::Cut, &hold, None).unwrap();
        let mut world = kuka_world(10);
        world.set_configuration(&KUKA_POSE, &[true; 7]).unwrap();
        let (mut q, mut q_prev, mut qd) = (KUKA_POSE.to_vec(), vec![0.0; 7], vec![0.0; 7]);
        let (mut tau, mut acting) = (vec![0.0; 7], None::<Vec<f64>>);
        let mut worst = 0.0f64;
        for k in 0..2000 {
            let s = RobotState {
                t: k as f64 * 1e-3,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            };
            law.update(&s, &mut tau).unwrap();
            // One step of latency; before the loop the robot was receiving the first output.
            let now = acting.replace(tau.clone()).unwrap_or_else(|| tau.clone());
            world.step(&now).unwrap();
            q_prev.copy_from_slice(&q);
            world.positions(&mut q);
            for j in 0..7 {
                qd[j] = (q[j] - q_prev[j]) / 1e-3;
            }
            worst = worst.max(
                (0..7)
                    .map(|j| (q[j] - KUKA_POSE[j]).abs())
                    .fold(0.0, f64::max),
            );
        }
        worst
    };
    let (exact, aware) = (drift(None), drift(Some(10)));
    assert!(exact > 3e-2, "the exact torques: {exact:.2e} rad");
    assert!(aware < 1e-3, "the holding efforts: {aware:.2e} rad");
}

/// The PSM (closed: two parallelogram closures and the soft remote-centre p2p, the insertion
/// slider pushed at its bodies' COMs) from its ADF pose under the closed model's gravity
/// torques as AMBF logged them (10 iterations, tests/data), while its pitch falls 0.61 rad to
/// its stop (−0.6109 rad, reached at 1.5 s). Measured: 3.8e-10 rad up to 0.1 s, 2.8e-5 up to
/// 1 s, 5.7e-4 up to 1.5 s; the world has no contacts, and AMBF's overlapping gripper jaws
/// touch. Asserted: 1e-8, 1e-4 and 1e-3.
#[test]
fn the_restated_world_falls_as_ambfs_psm_does() {
    let name = "psm_gravity_compensation_hold.csv";
    let (e, _) = replay("blender-psm.yaml", name, true, 10, usize::MAX);
    for (steps, bound) in [(100, 1e-8), (1000, 1e-4), (1500, 1e-3)] {
        let err = max_up_to(&e, steps);
        assert!(
            err < bound,
            "{err:.2e} rad up to step {steps} (bound {bound:.0e})"
        );
    }
}
