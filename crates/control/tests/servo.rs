//! The CRTK servo commands and the arm's operating state, checked independently:
//! `servo_cf`'s efforts against virtual work (the tool's displacement under finite joint
//! perturbations, the closure re-solved on the closed arms: no Jacobian of ours involved),
//! the commands' own work taken as AMBF applies them (a slider pushes at its bodies' COMs);
//! `servo_jf` + gravity compensation, `servo_jp` and `servo_cp` in the simulators (the exact
//! plants: the tree's and the closed-loop one), and the state machine's rules (servo
//! commands refused until enabled and homed, homing busy then done, disable sends nothing).
use ambf_algorithms::{solve_closure, Data, LoopData};
use ambf_control::*;
use ambf_model::{EffortApplication, LinkPoint, Model};
use ambf_simulation::{ClosedLoopSimulator, Integrator, SimOptions, Simulator};
use ambf_spatial::{Se3, Vec3, Vec6};
use std::sync::Arc;

fn load(name: &str) -> Arc<Model> {
    ambf_test_support::models::shipped_arc(name)
}

/// The last link's body, as a scenario's default tool.
fn last_body_tool(m: &Model) -> ToolFrame {
    let b = m
        .bodies
        .iter()
        .rev()
        .find(|b| b.link == m.nv)
        .expect("a body on the last link");
    ToolFrame {
        link: b.link,
        placement: b.body_placement * Se3::from_translation(Vec3::new(0.0, 0.0, 0.01)),
    }
}

fn state<'a>(t: f64, q: &'a [f64], qd: &'a [f64]) -> RobotState<'a> {
    RobotState {
        t,
        q,
        qd,
        wrench_ext: None,
    }
}

fn tool_pose(m: &Model, q: &[f64], tool: &ToolFrame) -> Se3 {
    let mut d = Data::new(m);
    ambf_algorithms::forward_kinematics(m, &mut d, q).unwrap();
    d.o_m_i[tool.link] * tool.placement
}

/// Every actuated joint at `frac` of the way from the middle of its range to its upper limit.
fn pose(m: &Model, coords: &[usize], frac: f64) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for &k in coords {
        let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
        q[k] = 0.5 * (lo + hi) + frac * 0.5 * (hi - lo);
    }
    q
}

fn closed(m: &Model, ld: &mut LoopData, q: &mut [f64]) {
    let mut d = Data::new(m);
    solve_closure(m, &mut d, ld, q, 1e-14, 50).unwrap();
}

/// q with coordinate k moved by s, the closure re-solved on a closed arm (`ld`).
fn moved(m: &Model, ld: &mut Option<LoopData>, q: &[f64], k: usize, s: f64) -> Vec<f64> {
    let mut qp = q.to_vec();
    qp[k] += s;
    if let Some(ld) = ld.as_mut() {
        closed(m, ld, &mut qp);
    }
    qp
}

/// Virtual work: u_k = f·∂p/∂q_k + n·∂θ/∂q_k by central differences of the tool pose (the
/// closure re-solved at every perturbed configuration on a closed arm).
fn virtual_work(m: &Model, q: &[f64], coords: &[usize], tool: &ToolFrame, w: &Vec6) -> Vec<f64> {
    let mut ld = (!m.loops.is_empty()).then(|| LoopData::new(m));
    let h = 1e-6;
    coords
        .iter()
        .map(|&k| {
            let mut at = |s: f64| tool_pose(m, &moved(m, &mut ld, q, k, s), tool);
            let (a, b) = (at(h), at(-h));
            let dp = (a.trans - b.trans) / (2.0 * h);
            let dr = log_so3(&(a.rot * b.rot.transpose())) / (2.0 * h);
            w[0] * dp.x + w[1] * dp.y + w[2] * dp.z + w[3] * dr.x + w[4] * dr.y + w[5] * dr.z
        })
        .collect()
}

/// The generalized forces of the joint commands `tau` on the coordinates, by virtual work as
/// AMBF applies them: a hinge's effort works on its own angle, a slider's pair of central
/// forces `±u·â` on its two bodies' COMs (â held at q), the closure re-solved on a closed arm.
fn command_work(m: &Model, q: &[f64], coords: &[usize], tau: &[f64]) -> Vec<f64> {
    let mut ld = (!m.loops.is_empty()).then(|| LoopData::new(m));
    let mut d = Data::new(m);
    ambf_algorithms::forward_kinematics(m, &mut d, q).unwrap();
    let axes: Vec<Vec3> = (0..m.nv).map(|j| d.o_m_i[j + 1].rot * Vec3::z()).collect();
    let h = 1e-6;
    coords
        .iter()
        .map(|&k| {
            let mut at = |s: f64| {
                let qp = moved(m, &mut ld, q, k, s);
                ambf_algorithms::forward_kinematics(m, &mut d, &qp).unwrap();
                let point = |p: &LinkPoint| d.o_m_i[p.link].act_point(&p.point);
                (0..m.nv)
                    .map(|j| match m.effort_application[j] {
                        EffortApplication::CentralForces { parent, child } => {
                            tau[j] * axes[j].dot(&(point(&child) - point(&parent)))
                        }
                        EffortApplication::Generalized => tau[j] * qp[j],
                    })
                    .sum::<f64>()
            };
            (at(h) - at(-h)) / (2.0 * h)
        })
        .collect()
}

fn ready_arm(m: &Arc<Model>, loops: Loops, q: &[f64]) -> ServoArm {
    let tool = last_body_tool(m);
    let gains = ServoGains::for_loops(m, loops, &tool, q, 5.0).unwrap();
    let mut arm = ServoArm::new(m.clone(), loops, tool, gains, q.to_vec()).unwrap();
    arm.set_gravity_compensation(true);
    arm.command(StateCommand::Home, q);
    // Homing from the home itself: done after its minimum half second.
    let mut tau = vec![0.0; m.nv];
    let zeros = vec![0.0; m.nv];
    for i in 0..=600 {
        arm.update(&state(i as f64 * 1e-3, q, &zeros), &mut tau)
            .unwrap();
    }
    assert!(arm.is_homed() && !arm.is_busy(), "homed after 0.6 s");
    arm
}

#[test]
fn servo_cf_is_virtual_work_on_the_tree_and_on_the_closed_arms() {
    let w = Vec6::new(1.5, -2.0, 0.7, 0.3, -0.2, 0.1);
    for (name, loops) in [
        ("kuka", Loops::Cut),
        ("mtm", Loops::Closed),
        ("psm", Loops::Closed),
        ("ecm", Loops::Closed),
    ] {
        let m = load(name);
        let coords: Vec<usize> = if loops == Loops::Closed {
            LoopData::new(&m).actuated.clone()
        } else {
            (0..m.nv).collect()
        };
        let mut q = pose(&m, &coords, 0.2);
        if loops == Loops::Closed {
            closed(&m, &mut LoopData::new(&m), &mut q);
        }
        let mut arm = ready_arm(&m, loops, &q);
        arm.set_gravity_compensation(false);
        let tool = arm.servo().tool();
        let reference = virtual_work(&m, &q, &coords, &tool, &w);
        arm.servo_cf(w, WrenchFrame::Spatial, &q).unwrap();
        let mut tau = vec![0.0; m.nv];
        let zeros = vec![0.0; m.nv];
        arm.update(&state(1.0, &q, &zeros), &mut tau).unwrap();
        let produced = command_work(&m, &q, &coords, &tau);
        for (c, &k) in coords.iter().enumerate() {
            let tol = 1e-6 * (1.0 + reference[c].abs());
            assert!(
                (produced[c] - reference[c]).abs() < tol,
                "{name}: joint {k}: servo_cf's commands do {} vs the wrench's virtual work {}",
                produced[c],
                reference[c]
            );
        }
        // The same wrench in the tool's own axes.
        let r = tool_pose(&m, &q, &tool).rot;
        let (f, n) = (Vec3::new(w[0], w[1], w[2]), Vec3::new(w[3], w[4], w[5]));
        let (fb, nb) = (r.transpose() * f, r.transpose() * n);
        let body = Vec6::new(fb.x, fb.y, fb.z, nb.x, nb.y, nb.z);
        arm.servo_cf(body, WrenchFrame::Body, &q).unwrap();
        let mut tau_b = vec![0.0; m.nv];
        arm.update(&state(1.0, &q, &zeros), &mut tau_b).unwrap();
        for k in 0..m.nv {
            assert!(
                (tau_b[k] - tau[k]).abs() < 1e-9,
                "{name}: body vs spatial wrench"
            );
        }
        // Gravity compensation adds what holds the arm: checked in the simulator below.
        println!("{name}: servo_cf = virtual work on {} joints", coords.len());
    }
}

#[test]
fn servo_jf_with_gravity_compensation_holds_and_servo_jp_servo_cp_converge_on_the_kuka() {
    let m = load("kuka");
    let coords: Vec<usize> = (0..m.nv).collect();
    let q0 = pose(&m, &coords, 0.2);
    let mut arm = ready_arm(&m, Loops::Cut, &q0);
    let opts = SimOptions {
        dt: 1e-3,
        latency_steps: 0,
        ..Default::default()
    };
    let run = |arm: &mut ServoArm, q_start: &[f64], seconds: f64| -> Vec<f64> {
        let mut sim = Simulator::new((*m).clone(), opts);
        sim.reset(q_start, &vec![0.0; m.nv]).unwrap();
        let mut tau = vec![0.0; m.nv];
        for _ in 0..(seconds / 1e-3).round() as usize {
            let (q, qd) = (sim.q().to_vec(), sim.qd().to_vec());
            let st = arm.update(&state(sim.t(), &q, &qd), &mut tau).unwrap();
            assert_eq!(st.safe, None);
            sim.step(&tau).unwrap();
        }
        sim.q().to_vec()
    };
    // Zero effort with the arm's gravity compensation: it holds (to round-off).
    arm.servo_jf(&vec![0.0; m.nv]).unwrap();
    let q = run(&mut arm, &q0, 1.0);
    let drift = q
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 1e-9,
        "servo_jf(0) + gravity compensation drifts {drift:e} rad"
    );
    // Without it the same command lets the arm fall (the negative control).
    arm.set_gravity_compensation(false);
    let q = run(&mut arm, &q0, 0.2);
    let fall = q
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        fall > 1e-2,
        "zero effort without compensation falls {fall:e} rad"
    );
    arm.set_gravity_compensation(true);
    // servo_jp to another posture: PD + exact gravity converges to it.
    let q1 = pose(&m, &coords, 0.35);
    arm.servo_jp(&q1, None).unwrap();
    let q = run(&mut arm, &q0, 3.0);
    let err = q
        .iter()
        .zip(&q1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        err < 1e-4,
        "servo_jp: {err:e} rad from the setpoint after 3 s"
    );
    // servo_cp to the tool pose of q1 from q0: the impedance reaches it.
    let tool = arm.servo().tool();
    let target = tool_pose(&m, &q1, &tool);
    arm.servo_cp(target).unwrap();
    let q = run(&mut arm, &q0, 3.0);
    let x = tool_pose(&m, &q, &tool);
    let e = pose_error(&x, &target);
    assert!(
        e.fixed_rows::<3>(0).norm() < 1e-4 && e.fixed_rows::<3>(3).norm() < 1e-3,
        "servo_cp: pose error {e:?} after 3 s"
    );
}

#[test]
fn servo_jf_with_gravity_compensation_holds_the_closed_arms() {
    for name in ["mtm", "psm"] {
        let m = load(name);
        let mut sim =
            ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let act = sim.actuated().to_vec();
        sim.reset(&pose(&m, &act, 0.2), &vec![0.0; act.len()])
            .unwrap();
        let q0 = sim.q().to_vec();
        let mut arm = ready_arm(&m, Loops::Closed, &q0);
        arm.servo_jf(&vec![0.0; m.nv]).unwrap();
        let mut tau = vec![0.0; m.nv];
        for _ in 0..1000 {
            let (q, qd) = (sim.q().to_vec(), sim.qd().to_vec());
            arm.update(&state(sim.t(), &q, &qd), &mut tau).unwrap();
            sim.step(&tau).unwrap();
        }
        let drift = act
            .iter()
            .map(|&k| (sim.q()[k] - q0[k]).abs())
            .fold(0.0, f64::max);
        assert!(
            drift < 1e-8,
            "{name}: servo_jf(0) + Gᵀg drifts {drift:e} in 1 s"
        );
    }
}

#[test]
fn the_operating_state_gates_the_servo_commands() {
    let m = load("kuka");
    let tool = last_body_tool(&m);
    let home = vec![0.1; m.nv];
    let gains =
        ServoGains::with_bandwidth(&mut TreeView::new(m.clone()), &tool, &home, 5.0).unwrap();
    let mut arm = ServoArm::new(m.clone(), Loops::Cut, tool, gains, home.clone()).unwrap();
    let zeros = vec![0.0; m.nv];
    let mut tau = vec![1.0; m.nv];
    // Disabled: nothing is accepted and nothing is sent.
    assert_eq!(arm.state(), OperatingState::Disabled);
    let e = arm.servo_jf(&zeros).unwrap_err();
    assert!(e.to_string().contains("DISABLED, not homed"), "{e}");
    arm.update(&state(0.0, &zeros, &zeros), &mut tau).unwrap();
    assert!(tau.iter().all(|x| *x == 0.0));
    // Enabled, not homed: still refused, but the arm holds where it is (g + PD).
    arm.command(StateCommand::Enable, &zeros);
    assert_eq!(arm.state(), OperatingState::Enabled);
    assert!(arm.servo_jf(&zeros).is_err());
    arm.update(&state(0.0, &zeros, &zeros), &mut tau).unwrap();
    assert_eq!(arm.mode(), ServoMode::JointPosition);
    // Homing from q = 0 to 0.1 rad: at least 0.5 s, busy meanwhile, along the quintic; an
    // arm that never gets there faults after the timeout.
    arm.command(StateCommand::Home, &zeros);
    let mut t = 0.0;
    while arm.is_busy() {
        arm.update(&state(t, &zeros, &zeros), &mut tau).unwrap();
        t += 1e-3;
        assert!(t < 12.0, "homing never ends");
    }
    assert_eq!(arm.state(), OperatingState::Fault);
    assert!(
        !arm.is_homed() && (t - 0.5 - HOMING_TIMEOUT).abs() < 2e-3,
        "failed after {t} s"
    );
    // Enabled again, homed: an arm that is home at the end of the quintic is homed then.
    arm.command(StateCommand::Enable, &zeros);
    arm.command(StateCommand::Home, &zeros);
    t = 0.0;
    let off = vec![0.1 + 2e-3; m.nv];
    while arm.is_busy() {
        // 2 mm (mrad) off home: not homed until within the tolerance.
        let q = if t < 0.7 { &off } else { &home };
        arm.update(&state(t, q, &zeros), &mut tau).unwrap();
        t += 1e-3;
        assert!(t < 2.0, "homing never ends");
    }
    assert!(
        arm.is_homed() && (t - 0.701).abs() < 2e-3,
        "homed after {t} s"
    );
    assert_eq!(arm.servo().joint_setpoint(), &home[..]);
    arm.servo_jf(&zeros).unwrap();
    // A bad command faults the arm, which then holds; enable clears it.
    let e = arm.servo_jf(&[f64::NAN; 7]).unwrap_err();
    assert!(e.to_string().contains("not finite"), "{e}");
    assert_eq!(arm.state(), OperatingState::Fault);
    assert!(arm.servo_jf(&zeros).is_err());
    arm.command(StateCommand::Enable, &home);
    arm.servo_jf(&zeros).unwrap();
    // Pause refuses, resume accepts; disable sends nothing but stays homed.
    arm.command(StateCommand::Pause, &home);
    assert!(arm.servo_jf(&zeros).is_err());
    arm.command(StateCommand::Resume, &home);
    arm.servo_jf(&zeros).unwrap();
    arm.command(StateCommand::Disable, &home);
    arm.update(&state(t, &home, &zeros), &mut tau).unwrap();
    assert!(tau.iter().all(|x| *x == 0.0) && arm.is_homed());
    assert!("dance".parse::<StateCommand>().is_err());
}
