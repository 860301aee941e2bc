//! Bilateral teleoperation of the closed PSM by the closed MTM, both in the built-in simulator
//! (loops exact, AMBF stepping: body damping, one step of command latency), the operator's
//! hand a 6-D spring–damper pulling the MTM handle along a scripted motion; the arms' servos
//! (`servo_cf` with gravity compensation, J_aᵀ F + G_aᵀ g) apply the wrenches of
//! `ambf_control::teleoperation::Bilateral`.
//!
//! Checked:
//! - free motion: the PSM tool follows the MTM tool's motion in the camera frame, scaled by
//!   0.4 (force-reflecting and position–position, 0 and 5 steps of delay each way);
//! - contact with a compliant block: in steady contact the force felt at the MTM handle (the
//!   hand's spring force, which the handle balances) equals the block's force on the PSM tool
//!   times the force scale, within 2 %, with and without channel delay and passivity layer;
//! - passivity: the position–position two-port with the passivity layer never gives out
//!   energy (the work of the wrenches that acted, with the twists they produced, within 1e-9
//!   of the energy exchanged) at 3 and 5 steps, and the layer's own books equal that work;
//! - a stiff wall at 5 steps: unstable without the layer; with it (the tools' mobilities
//!   known) the two-port gives out nothing and the PSM stays on the wall.
use ambf_algorithms::{solve_closure, Data, LoopData};
use ambf_control::teleoperation::{
    tool_mobility, tool_state, Architecture, Bilateral, BilateralSettings, Coupling, TankSettings,
    TeleopMapping, ToolState,
};
use ambf_control::{
    ClosedView, Controller, RobotState, Servo, ServoCommands, ServoGains, ToolFrame, WrenchFrame,
};
use ambf_model::Model;
use ambf_simulation::{Disturbance, Hand, LoopMode, Obstacle, SimOptions, Simulator};
use ambf_spatial::{Se3, Vec3, Vec6};
use ambf_test_support::models::shipped_arc;
use std::sync::Arc;

const DT: f64 = 1e-3;

struct Arm {
    sim: Simulator,
    servo: Servo<ClosedView>,
    view: ClosedView,
    tool: ToolFrame,
    tau: Vec<f64>,
}

fn arm(name: &str, joints: &[(&str, f64)]) -> Arm {
    let model: Arc<Model> = shipped_arc(name);
    let mut q = model.neutral();
    for (j, v) in joints {
        q[model.joint_index(j).expect(j)] = *v;
    }
    let mut ld = LoopData::new(&model);
    solve_closure(&model, &mut Data::new(&model), &mut ld, &mut q, 1e-12, 50).unwrap();
    let opts = SimOptions {
        loops: LoopMode::Exact,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new((*model).clone(), opts);
    let n = model.nv;
    sim.reset(&q, &vec![0.0; n]).unwrap();
    let b = &model.bodies[model.default_tool_body()];
    let tool = ToolFrame {
        link: b.link,
        placement: b.body_placement,
    };
    let mut view = ClosedView::new(model.clone()).unwrap();
    let gains = ServoGains::with_bandwidth(&mut view, &tool, &q, 1.0).unwrap();
    let mut servo = Servo::closed(model.clone(), tool, gains).unwrap();
    servo.gravity_compensation = true;
    servo
        .servo_cf(Vec6::zeros(), WrenchFrame::Spatial, &q)
        .unwrap();
    let mut tau = vec![0.0; n];
    let state = RobotState {
        t: 0.0,
        q: &q,
        qd: &vec![0.0; n],
        wrench_ext: None,
    };
    servo.update(&state, &mut tau).unwrap();
    sim.hold_command(&tau).unwrap();
    Arm {
        sim,
        servo,
        view,
        tool,
        tau,
    }
}

impl Arm {
    fn state(&mut self) -> ToolState {
        let (q, qd) = (self.sim.q().to_vec(), self.sim.qd().to_vec());
        let mut st = tool_state(&mut self.view, &self.tool, &q, &qd).unwrap();
        st.mobility = Some(tool_mobility(&mut self.view, &self.tool).unwrap());
        st
    }

    /// Commands `wrench` at the tool (with gravity compensation) and steps.
    fn step(&mut self, wrench: &Vec6) {
        let (q, qd) = (self.sim.q().to_vec(), self.sim.qd().to_vec());
        self.servo
            .servo_cf(*wrench, WrenchFrame::Spatial, &q)
            .unwrap();
        let state = RobotState {
            t: self.sim.t(),
            q: &q,
            qd: &qd,
            wrench_ext: None,
        };
        self.servo.update(&state, &mut self.tau).unwrap();
        self.sim.step(&self.tau).unwrap();
    }
}

fn mtm() -> Arm {
    arm(
        "mtm",
        &[
            ("TopPanel-OutPitchShoulder", -0.3),
            ("OutPitchShoulder-ArmParallel", 0.3),
            ("ArmParallel-BottomArm", -0.3),
            ("BottomArm-WristPlatform", 0.5),
            ("WristPlatform-WristPitch", 0.4),
            ("WristPitch-WristYaw", 0.2),
            ("WristYaw-WristRoll", 0.3),
        ],
    )
}

fn psm() -> Arm {
    arm(
        "psm",
        &[
            ("baselink-yawlink", 0.3),
            ("yawlink-pitchbacklink", 0.2),
            ("pitchendlink-maininsertionlink", 0.12),
            ("maininsertionlink-toolrolllink", 0.3),
            ("toolrolllink-toolpitchlink", 0.2),
        ],
    )
}

/// The coupling: k N/m and d N·s/m on translation, 0.05 N·m/rad and 3e-3 N·m·s/rad on rotation.
/// (The PSM tool's task inertia Λ has masses of 6 to 95 kg and rotational inertias from
/// 3e-5 kg·m²: gains of one bandwidth for all, K = ω² Λ, would reflect the heavy directions'
/// stiffness onto the far lighter MTM handle.)
fn coupling(k: f64, d: f64) -> Coupling {
    Coupling::diagonal(
        Vec6::new(k, k, k, 0.05, 0.05, 0.05),
        Vec6::new(d, d, d, 3e-3, 3e-3, 3e-3),
    )
}

struct Run {
    /// RMS and max over the run of |Δp_s − s R Δp_m| in the camera frame (m).
    tracking_rms: f64,
    tracking_max: f64,
    /// The slave's total displacement (m).
    slave_travel: f64,
    /// The largest |x_s − x_s,end| over the last 0.5 s (m): a swing that has not settled.
    late_motion: f64,
    /// Averaged over the last 0.3 s: the hand's force on the handle and the block's force on
    /// the PSM tool, in the camera frame (N).
    hand_force: Vec3,
    contact_force: Vec3,
    /// The largest net energy the two-port gave out (J, sampled power in slave units) and the
    /// energy exchanged.
    worst_net_output: f64,
    /// The same as the work the held wrenches did (with the twists each step produced).
    worst_net_work: f64,
    exchanged: f64,
}

struct Setup {
    architecture: Architecture,
    delay: usize,
    passivity: bool,
    /// A block under the PSM tool: its top this far (m) below the tool along the camera's −z,
    /// and its stiffness (N/m).
    block: Option<(f64, f64)>,
    /// The hand's motion in the camera frame (m).
    travel: Vec3,
    seconds: f64,
    /// Force on the master per unit slave force.
    force_scale: f64,
    /// The coupling's translational stiffness and damping.
    coupling: (f64, f64),
    /// The hand's translational damping (N·s/m).
    hand_damping: f64,
}

impl Setup {
    /// The defaults of the experiments: force scale 0.5, a 2 kN/m coupling damped at
    /// 200 N·s/m, a hand damped at 15 N·s/m.
    fn new(architecture: Architecture, delay: usize, passivity: bool) -> Setup {
        Setup {
            architecture,
            delay,
            passivity,
            block: None,
            travel: Vec3::zeros(),
            seconds: 3.0,
            force_scale: 0.5,
            coupling: (2000.0, 200.0),
            hand_damping: 15.0,
        }
    }
}

fn run(setup: &Setup) -> Run {
    let (mut m, mut s) = (mtm(), psm());
    let (m0, s0) = (m.state(), s.state());
    // The camera is the PSM's world frame; the console's is turned so that the two tools are
    // aligned in it at the start (the dVRK aligns the MTM before it engages).
    let camera_from_slave = ambf_spatial::Mat3::identity();
    let camera_from_master = camera_from_slave * s0.pose.rot * m0.pose.rot.transpose();
    let mapping = TeleopMapping {
        camera_from_master,
        camera_from_slave,
        motion_scale: 0.4,
        force_scale: setup.force_scale,
        alignment_tolerance: 1e-6,
    };
    let settings = BilateralSettings {
        mapping,
        architecture: setup.architecture,
        coupling: coupling(setup.coupling.0, setup.coupling.1),
        passivity: setup.passivity.then_some(TankSettings {
            cap: 0.05,
            share: 0.1,
        }),
        delay_master_to_slave: setup.delay,
        delay_slave_to_master: setup.delay,
        plant_latency: (m.sim.options().latency_steps, s.sim.options().latency_steps),
    };
    let mut tele = Bilateral::new(settings, &m0, &s0);
    tele.engage(&m0.pose, &s0.pose).unwrap();
    if let Some((gap, stiffness)) = setup.block {
        let top = s0.pose.trans.z - gap;
        let block = Obstacle::cuboid(
            Se3::from_translation(Vec3::new(s0.pose.trans.x, s0.pose.trans.y, top - 0.05)),
            Vec3::new(0.05, 0.05, 0.05),
            stiffness,
            5.0,
        )
        .with_probe(s.tool.link, s.tool.placement.trans);
        s.sim.add_obstacle(block).unwrap();
    }
    let travel_master = camera_from_master.transpose() * setup.travel;
    let hand = Hand::moving(
        m0.pose,
        travel_master,
        0.0,
        0.5 * setup.seconds,
        (300.0, 2.0),
        (setup.hand_damping, 0.05),
    );
    m.sim
        .add_disturbance(Disturbance::force(
            m.tool.link,
            m.tool.placement.trans,
            Vec3::zeros(),
            0.0,
            f64::INFINITY,
        ))
        .unwrap();
    let steps = (setup.seconds / DT).round() as usize;
    let (mut sq, mut worst_track, mut n_track) = (0.0, 0.0f64, 0usize);
    let (mut hand_sum, mut contact_sum, mut tail) = (Vec3::zeros(), Vec3::zeros(), 0usize);
    let (mut energy, mut exchanged, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    let (mut work, mut worst_work) = (0.0f64, 0.0f64);
    // The work as of the step before: what the tanks have booked at their last update (each
    // books a step's work at the next update).
    let mut booked = 0.0f64;
    let latency = s.sim.options().latency_steps;
    assert_eq!(latency, m.sim.options().latency_steps);
    let mut applied: Vec<(Vec6, Vec6)> = Vec::with_capacity(latency + 1);
    let ratio = mapping.motion_scale / mapping.force_scale;
    let mut last_slave = s0.pose.trans;
    let mut late = Vec::with_capacity(500);
    for k in 0..steps {
        let t = k as f64 * DT;
        let (ms, ss) = (m.state(), s.state());
        // The environment's wrench on the PSM tool as a sensor at the tool measures it (zero
        // in free motion).
        let contact = s.sim.contact_reports().first().map(|c| c.force);
        let f = contact.unwrap_or_default();
        let env = Vec6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
        let out = tele.step(&ms, &ss, Some(&env), DT);
        energy += DT * (out.master.dot(&ms.twist) * ratio + out.slave.dot(&ss.twist));
        exchanged +=
            DT * ((out.master.dot(&ms.twist) * ratio).abs() + out.slave.dot(&ss.twist).abs());
        worst = worst.max(energy);
        let wh = hand.wrench(t, &ms.pose, &ms.twist);
        m.sim.set_disturbance_wrench(0, wh).unwrap();
        m.step(&out.master);
        s.step(&out.slave);
        // The work the wrenches that acted over the step did (commanded `latency` steps
        // before: the plants' command latency), with the twists the step produced.
        let (ms1, ss1) = (m.state(), s.state());
        applied.push((out.master, out.slave));
        let (fm, fs) = if applied.len() > latency {
            applied.remove(0)
        } else {
            (Vec6::zeros(), Vec6::zeros())
        };
        booked = work;
        work += DT * (fm.dot(&ms1.twist) * ratio + fs.dot(&ss1.twist));
        worst_work = worst_work.max(work);
        // Tracking in the camera frame.
        let dm = camera_from_master * (ms.pose.trans - m0.pose.trans);
        let ds = camera_from_slave * (ss.pose.trans - s0.pose.trans);
        let e = (ds - mapping.motion_scale * dm).norm();
        sq += e * e;
        n_track += 1;
        worst_track = worst_track.max(e);
        last_slave = ss.pose.trans;
        if k + 500 >= steps {
            late.push(ss.pose.trans);
        }
        if !ss.pose.trans.iter().all(|x| x.is_finite())
            || (ss.pose.trans - s0.pose.trans).norm() > 1.0
        {
            late.clear();
            late.push(Vec3::repeat(f64::INFINITY));
            break;
        }
        if k + 300 >= steps {
            hand_sum += camera_from_master * wh.lin;
            contact_sum += camera_from_slave * contact.unwrap_or_default();
            tail += 1;
        }
    }
    // The passivity layer's books (in slave units) are the work measured here.
    if setup.passivity && late.last().is_some_and(|p| p.x.is_finite()) {
        let books = tele.master_tank.energy.net_output() + tele.slave_tank.energy.net_output();
        assert!(
            (books - booked).abs() <= 1e-9 * exchanged.max(1e-6),
            "books {books:+.6e} J, measured {booked:+.6e} J"
        );
    }
    Run {
        tracking_rms: (sq / n_track as f64).sqrt(),
        tracking_max: worst_track,
        slave_travel: (last_slave - s0.pose.trans).norm(),
        late_motion: late
            .iter()
            .map(|p| (p - last_slave).norm())
            .fold(
                0.0,
                |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
            ),
        hand_force: hand_sum / tail as f64,
        contact_force: contact_sum / tail as f64,
        worst_net_output: worst,
        worst_net_work: worst_work,
        exchanged,
    }
}

fn passive(r: &Run) -> bool {
    r.worst_net_work <= 1e-9 * r.exchanged
}

#[test]
fn free_motion_the_psm_follows_the_scaled_mtm_motion() {
    use Architecture::{ForceReflecting as Fr, PositionPosition as Pp};
    for (architecture, delay, passivity) in [(Fr, 0, false), (Pp, 0, false), (Pp, 5, true)] {
        let r = run(&Setup {
            travel: Vec3::new(0.0, 0.05, 0.0),
            ..Setup::new(architecture, delay, passivity)
        });
        eprintln!(
            "free motion, {architecture:?}, {delay} steps, passivity {passivity}: tracking RMS \
             {:.3e} m, max {:.3e} m, slave travel {:.4} m; net output {:+.3e} J (sampled \
             {:+.3e} J) of {:.3e} J",
            r.tracking_rms,
            r.tracking_max,
            r.slave_travel,
            r.worst_net_work,
            r.worst_net_output,
            r.exchanged
        );
        assert!(
            r.slave_travel > 0.019,
            "the slave moved {:.4} m",
            r.slave_travel
        );
        assert!(r.tracking_rms < 2e-3, "{:.3e}", r.tracking_rms);
        if architecture == Pp {
            assert!(passive(&r), "{:+.3e} J", r.worst_net_work);
        }
    }
}

#[test]
fn in_steady_contact_the_hand_feels_the_block_force_times_the_force_scale() {
    use Architecture::{ForceReflecting as Fr, PositionPosition as Pp};
    for (architecture, delay, passivity) in [
        (Fr, 0, false),
        (Fr, 5, false),
        (Pp, 0, false),
        (Pp, 3, true),
        (Pp, 5, true),
    ] {
        let r = run(&Setup {
            block: Some((0.005, 300.0)),
            travel: Vec3::new(0.0, 0.0, -0.05),
            seconds: 4.0,
            ..Setup::new(architecture, delay, passivity)
        });
        let expected = r.contact_force * 0.5;
        let felt = -r.hand_force;
        eprintln!(
            "contact, {architecture:?}, {delay} steps, passivity {passivity}: block on the PSM \
             {:.4} N, felt at the MTM {:.4} N (x {:.4}); net output {:+.3e} J (sampled \
             {:+.3e} J) of {:.3e} J",
            r.contact_force.norm(),
            felt.norm(),
            felt.norm() / r.contact_force.norm(),
            r.worst_net_work,
            r.worst_net_output,
            r.exchanged
        );
        assert!(
            r.contact_force.norm() > 1.0,
            "in contact: {:?}",
            r.contact_force
        );
        assert!(
            (felt - expected).norm() < 0.02 * expected.norm(),
            "{architecture:?}, {delay} steps: felt {:?} N for {:?} N",
            felt.as_slice(),
            expected.as_slice()
        );
        if architecture == Pp {
            assert!(passive(&r), "{:+.3e} J", r.worst_net_work);
        }
    }
}

/// A stiff wall (50 kN/m) under the PSM, 5 steps of delay each way, force scale 1, a stiff,
/// lightly damped coupling (20 kN/m, 20 N·s/m) and a loosely held handle (5 N·s/m): the plain
/// position–position loop goes unstable (the negative control) and gives out joules; with the
/// passivity layer (the tools' mobilities known) the two-port gives out nothing, within
/// round-off, the PSM stays on the wall, and the pair is an order of magnitude stiller.
#[test]
fn a_stiff_wall_with_latency_goes_unstable_without_the_passivity_layer() {
    let stiff = |passivity| Setup {
        block: Some((0.005, 50_000.0)),
        travel: Vec3::new(0.0, 0.0, -0.05),
        seconds: 4.0,
        force_scale: 1.0,
        coupling: (20_000.0, 20.0),
        hand_damping: 5.0,
        ..Setup::new(Architecture::PositionPosition, 5, passivity)
    };
    let (plain, layered) = (run(&stiff(false)), run(&stiff(true)));
    for (r, passivity) in [(&plain, false), (&layered, true)] {
        eprintln!(
            "stiff wall, 5 steps, passivity {passivity}: block on the PSM {:.4} N (late swing \
             {:.3e} m), felt {:.4} N; net output {:+.3e} J (sampled {:+.3e} J) of {:.3e} J",
            r.contact_force.norm(),
            r.late_motion,
            r.hand_force.norm(),
            r.worst_net_work,
            r.worst_net_output,
            r.exchanged
        );
    }
    assert!(plain.late_motion > 1e-3, "{:.3e} m", plain.late_motion);
    assert!(
        plain.worst_net_work > 1.0,
        "{:+.3e} J",
        plain.worst_net_work
    );
    assert!(passive(&layered), "{:+.3e} J", layered.worst_net_work);
    assert!(
        layered.contact_force.norm() > 1.0,
        "on the wall: {:?} N",
        layered.contact_force
    );
    assert!(
        layered.late_motion < 0.1 * plain.late_motion,
        "{:.3e} m",
        layered.late_motion
    );
}
