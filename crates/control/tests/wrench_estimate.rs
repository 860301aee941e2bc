//! The tool wrench estimated from joint efforts (`ServoCommands::estimate_tool_wrench`,
//! F = (J Jᵀ)⁺ J (h − u)) against the wrench the built-in simulator applies: each arm holds
//! its pose under gravity behind its joint servo (the closed arms in actuated coordinates,
//! loops exact, AMBF stepping with one step of command latency and AMBF's slider actuation),
//! a constant force and moment push at its tool, and once it has settled the estimate from
//! the efforts that acted (the command sent one step before the last period) is compared
//! with the applied wrench. The arms with six or more independent coordinates feel the whole
//! wrench; the 4-DOF ECM feels J_aᵀ F, which is what the estimate must reproduce.
use ambf_algorithms::{solve_closure, Data, LoopData};
use ambf_control::{
    servo_for, ClosedView, DynamicsView, Loops, PlantStep, RobotState, ServoGains, ToolFrame,
    TreeView,
};
use ambf_simulation::{Disturbance, LoopMode, SimOptions, Simulator};
use ambf_spatial::{Force, Vec3, Vec6};
use ambf_test_support::models::shipped_arc;

/// Holds `name` at `joints` (others at zero, passive ones closed) under `wrench` at the tool
/// for 8 s — or, with `motion` (a joint and an amplitude), while that joint follows a
/// 0.5 Hz sine — and estimates it each step (`dynamic`: with the inertial term); returns
/// (applied, estimated at the end, J of the view at the end, the largest |F̂ − F| over the
/// last 6 s).
fn settle(
    name: &str,
    joints: &[(&str, f64)],
    wrench: Vec6,
    motion: Option<(&str, f64)>,
    dynamic: bool,
) -> (Vec6, Vec6, nalgebra::Matrix6xX<f64>, f64) {
    let model = shipped_arc(name);
    let mut q = model.neutral();
    for (j, v) in joints {
        q[model.joint_index(j).expect(j)] = *v;
    }
    let closed = !model.loops.is_empty();
    if closed {
        let mut ld = LoopData::new(&model);
        solve_closure(&model, &mut Data::new(&model), &mut ld, &mut q, 1e-12, 50).unwrap();
    }
    let n = model.nv;
    let opts = SimOptions {
        loops: if closed {
            LoopMode::Exact
        } else {
            LoopMode::Cut
        },
        ..SimOptions::default()
    };
    assert_eq!(opts.latency_steps, 1);
    let mut sim = Simulator::new((*model).clone(), opts);
    sim.reset(&q, &vec![0.0; n]).unwrap();
    let b = &model.bodies[model.default_tool_body()];
    let tool = ToolFrame {
        link: b.link,
        placement: b.body_placement,
    };
    let loops = if closed { Loops::Closed } else { Loops::Cut };
    let gains = ServoGains::for_loops(&model, loops, &tool, &q, 4.0).unwrap();
    let mut servo = servo_for(model.clone(), loops, tool, gains).unwrap();
    servo.servo_jp(&q, None).unwrap();
    // The wrench at the tool origin: its force at that point, its moment as a pure couple.
    let mut d = Disturbance::force(
        tool.link,
        tool.placement.trans,
        Vec3::zeros(),
        0.0,
        f64::INFINITY,
    );
    d.wrench = Force::new(
        Vec3::new(wrench[0], wrench[1], wrench[2]),
        Vec3::new(wrench[3], wrench[4], wrench[5]),
    );
    sim.add_disturbance(d).unwrap();
    let mut tau = vec![0.0; n];
    let mut sent = vec![0.0; n];
    let mut acted = vec![0.0; n];
    let step = dynamic.then(|| PlantStep {
        period: opts.dt,
        damping_factor: model.uniform_body_damping_factor(opts.dt).unwrap(),
    });
    let mut estimate = Vec6::zeros();
    let mut worst = 0.0f64;
    let mut target = q.clone();
    let moving = motion.map(|(j, a)| (model.joint_index(j).expect(j), a));
    for k in 0..8000 {
        let (qm, qdm) = (sim.q().to_vec(), sim.qd().to_vec());
        if k > 0 {
            // One step of latency: the command of two updates ago acted over the last period.
            estimate = servo.estimate_tool_wrench(&qm, &qdm, &acted, step).unwrap();
            if k >= 2000 {
                worst = worst.max((estimate - wrench).norm());
            }
        }
        if let Some((j, a)) = moving {
            let t = k as f64 * 1e-3;
            target[j] = q[j] + a * (std::f64::consts::PI * t).sin();
            servo.servo_jp(&target, None).unwrap();
        }
        let state = RobotState {
            t: sim.t(),
            q: &qm,
            qd: &qdm,
            wrench_ext: None,
        };
        servo.update(&state, &mut tau).unwrap();
        if k == 0 {
            sim.hold_command(&tau).unwrap();
            sent.copy_from_slice(&tau);
        }
        acted.copy_from_slice(&sent);
        sent.copy_from_slice(&tau);
        sim.step(&tau).unwrap();
    }
    assert!(
        moving.is_some() || sim.qd().iter().all(|v| v.abs() < 1e-6),
        "{name} has not settled: {:?}",
        sim.qd()
    );
    // The view's tool Jacobian at the final state (J_a = J G on a closed arm), independently
    // of the servo.
    let mut view: Box<dyn DynamicsView> = if closed {
        Box::new(ClosedView::new(model.clone()).unwrap())
    } else {
        Box::new(TreeView::new(model.clone()))
    };
    view.set_state(sim.q(), sim.qd()).unwrap();
    let j = view.tool_jacobian(&tool).unwrap().1.clone();
    (wrench, estimate, j, worst)
}

fn relative(a: &Vec6, b: &Vec6) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn the_kuka_estimate_is_the_applied_wrench() {
    let f = Vec6::new(3.0, -2.0, 4.0, 0.2, 0.1, -0.3);
    let joints = [
        ("base-link1", 0.3),
        ("link1-link2", -0.5),
        ("link2-link3", 0.2),
        ("link3-link4", 0.8),
        ("link4-link5", -0.3),
        ("link5-link6", 0.4),
        ("link6-link7", 0.1),
    ];
    let (applied, estimate, _, _) = settle("kuka", &joints, f, None, false);
    println!("kuka: applied {applied:?}, estimated {estimate:?}");
    assert!(
        relative(&estimate, &applied) < 1e-6,
        "{}",
        relative(&estimate, &applied)
    );
}

const PSM_FORCE: Vec6 = Vec6::new(0.5, -0.3, 0.8, 0.0, 0.0, 0.0);

const PSM_POSE: [(&str, f64); 5] = [
    ("baselink-yawlink", 0.3),
    ("yawlink-pitchbacklink", 0.2),
    ("pitchendlink-maininsertionlink", 0.12),
    ("maininsertionlink-toolrolllink", 0.3),
    ("toolrolllink-toolpitchlink", 0.2),
];

#[test]
fn the_psm_estimate_in_motion_needs_the_inertial_term() {
    // The PSM's yaw swings ±0.2 rad at 0.5 Hz under the same push: the quasi-static estimate
    // mistakes the arm's inertial forces for contact; with M q̈ from the velocities' difference
    // they are removed.
    let motion = Some(("baselink-yawlink", 0.2));
    let (_, _, _, dynamic) = settle("psm", &PSM_POSE, PSM_FORCE, motion, true);
    let (_, _, _, quasi_static) = settle("psm", &PSM_POSE, PSM_FORCE, motion, false);
    let f = PSM_FORCE.norm();
    println!(
        "psm in motion: largest |F̂ − F| / |F| {:.3e} with M q̈, {:.3e} quasi-static",
        dynamic / f,
        quasi_static / f
    );
    assert!(dynamic < 1e-9 * f, "{}", dynamic / f);
    assert!(quasi_static > 10.0 * dynamic);
}

#[test]
fn the_closed_psm_and_mtm_estimates_are_the_applied_wrench() {
    // The PSM: its insertion is a slider that AMBF (and the simulator) pushes at two COMs.
    let (applied, estimate, _, _) = settle("psm", &PSM_POSE, PSM_FORCE, None, false);
    println!("psm: applied {applied:?}, estimated {estimate:?}");
    assert!(
        relative(&estimate, &applied) < 1e-6,
        "{}",
        relative(&estimate, &applied)
    );
    let mtm = [
        ("TopPanel-OutPitchShoulder", -0.3),
        ("OutPitchShoulder-ArmParallel", 0.3),
        ("ArmParallel-BottomArm", -0.3),
        ("BottomArm-WristPlatform", 0.5),
        ("WristPlatform-WristPitch", 0.4),
        ("WristPitch-WristYaw", 0.2),
        ("WristYaw-WristRoll", 0.3),
    ];
    let f = Vec6::new(1.0, 0.5, -1.5, 0.02, -0.01, 0.03);
    let (applied, estimate, _, _) = settle("mtm", &mtm, f, None, false);
    println!("mtm: applied {applied:?}, estimated {estimate:?}");
    assert!(
        relative(&estimate, &applied) < 1e-6,
        "{}",
        relative(&estimate, &applied)
    );
}

#[test]
fn the_ecm_estimate_reproduces_what_its_four_joints_feel() {
    let ecm = [
        ("baselink-yawlink", 0.2),
        ("yawlink-pitchbacklink", 0.1),
        ("pitchendlink-maininsertionlink", 0.05),
        ("maininsertionlink-toollink", 0.3),
    ];
    let f = Vec6::new(0.4, 0.6, -0.5, 0.01, 0.02, 0.0);
    let (applied, estimate, j, _) = settle("ecm", &ecm, f, None, true);
    let (felt, felt_estimate) = (j.transpose() * applied, j.transpose() * estimate);
    println!("ecm: Jᵀ F applied {felt:?}, Jᵀ F estimated {felt_estimate:?}");
    assert_eq!(j.ncols(), 4);
    let err = (&felt - &felt_estimate).norm() / felt.norm();
    assert!(err < 1e-6, "{err}");
    // Least norm: the estimate lies in the range of J (what the ECM cannot feel is zero).
    assert!(estimate.norm() < applied.norm());
}
