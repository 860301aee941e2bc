//! `serve` and the AMBF plant against each other through a real `rosmaster` on loopback:
//! the shipped scenarios' controllers run over ROS exactly as they run in the built-in
//! simulator, the loop's watchdog turns a vanished peer into the safe output, and the
//! served robot's watchdog zeroes the efforts of a client that stopped commanding.
//!
//! The reference of every comparison is the built-in simulator running the same scenario
//! in-process (latency 1, as the protocol's), or a physical bound stated where it is used.

mod common;

use ambf_force_ros::{
    ambf_msgs, serve, topics, AmbfOptions, AmbfPlant, Ros, ServeOptions, ServeReport,
};
use ambf_scenario::{run_scenario, Columns, Log, Prepared, RunOptions, Scenario};
use ambf_simulation::{Plant, SimOptions, Simulator};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

fn scenario(name: &str, duration: f64) -> Scenario {
    let path = common::crate_dir().join("../../../scenarios").join(name);
    Scenario::load_with(&path, &[("duration".into(), duration.to_string())])
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `serve` on its own node and thread, until stopped.
struct Served {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<ServeReport>,
}

impl Served {
    fn start(master: &str, s: &Scenario) -> Served {
        let opts = ServeOptions {
            sim: s.sim,
            q0: Some(s.q0.clone()),
            ..ServeOptions::default()
        };
        Served::start_with(master, (*s.model).clone(), opts)
    }

    fn start_with(master: &str, model: ambf_model::Model, opts: ServeOptions) -> Served {
        let (tx, rx) = mpsc::channel();
        let master = master.to_string();
        let handle = std::thread::spawn(move || {
            let ros = Ros::connect(&master, "served_robot").expect("serve's node");
            let stop = ros.interrupt_flag();
            serve(&ros, model, &opts, move |_| {
                let _ = tx.send(stop);
            })
            .expect("serve")
        });
        let stop = rx
            .recv_timeout(common::DEADLINE)
            .expect("serve advertised its topics");
        Served { stop, handle }
    }

    fn stop(self) -> ServeReport {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.join().expect("serve's thread")
    }
}

fn plant(master: &str, s: &Scenario, lockstep: bool) -> AmbfPlant {
    let ros = Ros::connect(master, "controller_under_test").expect("the controller's node");
    let opts = AmbfOptions {
        lockstep,
        reset: lockstep,
        period: s.sim.dt,
        ..AmbfOptions::default()
    };
    AmbfPlant::connect(ros, (*s.model).clone(), opts).expect("connect to the served robot")
}

/// max |q_k − q_first| over rows `first..` and all joints.
fn drift_from(log: &Log, first: usize) -> f64 {
    let c = log.cols.clone();
    let mut worst: f64 = 0.0;
    for r in first..log.rows() {
        for k in 0..log.cols.n {
            worst = worst.max((log.get(r, c.q(k)) - log.get(first, c.q(k))).abs());
        }
    }
    worst
}

/// The gravity hold of a scenario through serve, lock-step: the drift after the start-up
/// step (row 1 on; row 0 is the state before the plant's start-up reset) against the
/// built-in run's and the fall the same robot makes with no effort.
fn gravity_hold_through_serve(test: &str, file: &str, bound: f64) {
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario(file, 2.0);
    let builtin = run_scenario(s.clone(), &RunOptions::default()).expect("built-in run");
    let served = Served::start(&uri, &s);
    let p = plant(&uri, &s, true);
    let unmeasured = p.measure_unmeasured();
    let result = Prepared::with_plant(s.clone(), p, &RunOptions::default())
        .expect("prepare")
        .run(&RunOptions::default())
        .expect("run over ROS");
    let report = served.stop();
    println!("{}", result.summary);
    println!("serve: {report}");

    assert_eq!(result.log.rows(), 2000, "every period ran");
    let c = result.log.cols.clone();
    let safe = (0..result.log.rows())
        .filter(|&r| result.log.get(r, c.safe()) > 0.5)
        .count();
    assert_eq!(safe, 0, "no period fell back to the safe output");
    let drift = drift_from(&result.log, 1);
    let reference = builtin.summary.drift;
    // The fall with zero effort over the first 0.2 s: what the hold prevents.
    let mut sim = Simulator::new((*s.model).clone(), s.sim);
    sim.reset(&s.q0, &s.qd0).unwrap();
    let zero = vec![0.0; s.model.nv];
    let mut fall: f64 = 0.0;
    for _ in 0..200 {
        sim.step(&zero).unwrap();
    }
    for (a, b) in sim.q().iter().zip(&s.q0) {
        fall = fall.max((a - b).abs());
    }
    println!(
        "{test}: drift over ROS {drift:.3e} rad, built-in {reference:.3e} rad, zero-effort fall \
         in 0.2 s {fall:.3e} rad; AMBF does not publish {unmeasured:?}"
    );
    assert!(reference < 1e-9, "the built-in run holds ({reference:.3e})");
    assert!(fall > 1e-2, "without the law the arm falls ({fall:.3e})");
    assert!(
        drift < bound,
        "over ROS the hold drifts {drift:.3e} rad (bound {bound:.0e}: float32 states, one \
         step of latency)"
    );
    assert!(report.steps >= 2000, "serve stepped {}", report.steps);
    assert_eq!(report.refused, 0);
    // A command overtaken by its clock toggle acts a step late; rare on loopback.
    assert!(
        report.late_commands * 100 <= report.toggles,
        "{} of {} toggles found no new command",
        report.late_commands,
        report.toggles
    );
}

trait Unmeasured {
    fn measure_unmeasured(&self) -> Vec<String>;
}

impl Unmeasured for AmbfPlant {
    /// The model's joints AMBF does not publish (a closed arm's passive ones).
    fn measure_unmeasured(&self) -> Vec<String> {
        let names: Vec<&str> = self.model().joint_names().collect();
        names
            .iter()
            .filter(|n| !self.ambf_joints().iter().any(|a| a == *n))
            .map(|n| n.to_string())
            .collect()
    }
}

#[test]
fn kuka_gravity_hold_over_ros_lockstep() {
    gravity_hold_through_serve(
        "kuka_gravity_hold_over_ros_lockstep",
        "kuka_gravity_hold.yaml",
        1e-4,
    );
}

/// The closed MTM: AMBF publishes the seven actuated joints in its own order (not the
/// kinematic one); the two passive parallelogram joints are solved from the closure.
#[test]
fn mtm_full_gravity_hold_over_ros_lockstep() {
    let s = scenario("mtm_full_gravity_hold.yaml", 0.1);
    let model_order: Vec<&str> = s
        .model
        .joint_names()
        .filter(|n| s.model.ambf_active_joints.iter().any(|a| a == n))
        .collect();
    assert_ne!(
        model_order,
        s.model
            .ambf_active_joints
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        "AMBF's order differs from the model's, so the test checks the mapping"
    );
    gravity_hold_through_serve(
        "mtm_full_gravity_hold_over_ros_lockstep",
        "mtm_full_gravity_hold.yaml",
        1e-4,
    );
}

/// The poster's Cartesian impedance line on the KUKA: the served robot starts at its ADF
/// pose (q = 0), the approach brings it to the scenario's initial state, and over ROS in
/// lock-step the line is then tracked as in the built-in simulator (same latency; float32
/// states and the approach's residual are the differences).
#[test]
fn kuka_impedance_line_over_ros_matches_the_builtin_run() {
    let test = "kuka_impedance_line_over_ros_matches_the_builtin_run";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_impedance_line.yaml", 2.5);
    let builtin = run_scenario(s.clone(), &RunOptions::default()).expect("built-in run");
    let opts = ServeOptions {
        sim: s.sim,
        ..ServeOptions::default()
    };
    let served = Served::start_with(&uri, (*s.model).clone(), opts);
    let mut prepared =
        Prepared::with_plant(s.clone(), plant(&uri, &s, true), &RunOptions::default())
            .expect("prepare");
    let approach = prepared.approach(1.0).expect("approach");
    println!("{test}: approach {approach:?}");
    assert!(approach.start_error > 0.5, "the robot started away from q0");
    assert!(
        approach.end_error < 1e-3,
        "the approach reached q0 ({:.3e})",
        approach.end_error
    );
    let result = prepared.run(&RunOptions::default()).expect("run over ROS");
    served.stop();
    let (ros, reference) = (result.summary.cartesian_rms, builtin.summary.cartesian_rms);
    println!("{test}: tool RMS over ROS {ros:.4e} m, built-in {reference:.4e} m");
    println!("{}", result.summary);
    assert!(
        (ros - reference).abs() <= 0.05 * reference,
        "tool tracking RMS over ROS {ros:.4e} m vs built-in {reference:.4e} m (5 %)"
    );
    // Over ROS the loop compensates the plant's one period of latency, as built in.
    assert_eq!(result.summary.latency_steps, 1);
    assert_eq!(
        result.summary.latency_compensation,
        builtin.summary.latency_compensation
    );
    assert!(result.summary.latency_compensation.is_some());
    // A latency the link cannot have is refused before anything is sent.
    let ros = Ros::connect(&uri, "controller_bad_latency").expect("a node");
    let bad = AmbfOptions {
        lockstep: true,
        period: s.sim.dt,
        latency_steps: 0,
        ..AmbfOptions::default()
    };
    let e = AmbfPlant::connect(ros, (*s.model).clone(), bad)
        .err()
        .expect("latency 0 is refused")
        .to_string();
    assert!(e.contains("latency of 0 periods"), "{e}");
}

/// Free-running: the served robot steps on its own 1 kHz clock and the loop commands at
/// 1 kHz of its own; when the served robot disappears, the loop's measurement goes missing
/// within the state timeout (0.1 s) and every later period gets the safe output.
#[test]
fn free_running_loop_goes_safe_when_the_peer_stops() {
    let test = "free_running_loop_goes_safe_when_the_peer_stops";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 1.2);
    let served = Served::start(&uri, &s);
    let p = plant(&uri, &s, false);
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(600));
        let stopped_at = Instant::now();
        (served.stop(), stopped_at)
    });
    let result = Prepared::with_plant(s.clone(), p, &RunOptions::default())
        .expect("prepare")
        .run(&RunOptions::default())
        .expect("run over ROS");
    let (report, _) = stopper.join().unwrap();
    println!("{}", result.summary);
    println!("serve: {report}");
    let log = &result.log;
    let c = log.cols.clone();
    let safe: Vec<bool> = (0..log.rows())
        .map(|r| log.get(r, c.safe()) > 0.5)
        .collect();
    // The last period with a new state: t stops advancing there.
    let t_last = log.get(log.rows() - 1, Columns::T);
    let last_fresh = (0..log.rows())
        .position(|r| log.get(r, Columns::T) >= t_last)
        .unwrap();
    // (A loaded machine may also miss a state or two while the peer is alive: those periods
    // are safe too, and are not what this checks.)
    let first_safe = (last_fresh..log.rows())
        .find(|&r| safe[r])
        .expect("the loop went to the safe output once the peer stopped");
    let waited = (first_safe - last_fresh) as f64;
    println!(
        "{test}: last new state at row {last_fresh}, safe from row {first_safe} ({waited} periods later)"
    );
    assert!(
        safe[first_safe..].iter().all(|&x| x),
        "once the peer is gone every period is safe"
    );
    // The law acts on a state up to 10 periods old and the plant calls it missing after
    // 0.1 s. (A debug build under a parallel test load runs far below 1 kHz: periods, not
    // seconds, are what this checks.)
    assert!(last_fresh > 50, "the loop ran on real states first");
    assert!(
        (0.0..=150.0).contains(&waited),
        "safe output {waited} periods after the last state"
    );
    assert!(
        result
            .summary
            .plant_report
            .as_deref()
            .unwrap_or("")
            .contains("missing"),
        "the report counts the missing periods"
    );
}

/// The served robot's command watchdog: efforts sent once, then no more; after 0.5 s they
/// are zeroed (AMBF's ObjectCommPlugin), and the arm, held until then, falls.
#[test]
fn serve_zeroes_efforts_half_a_second_after_the_last_command() {
    let test = "serve_zeroes_efforts_half_a_second_after_the_last_command";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 1.0);
    // No body damping: the free fall after the trip is then fast and unmistakable.
    let opts = ServeOptions {
        sim: SimOptions {
            body_damping: false,
            ..s.sim
        },
        q0: Some(s.q0.clone()),
        ..ServeOptions::default()
    };
    let served = Served::start_with(&uri, (*s.model).clone(), opts);
    let ros = Ros::connect(&uri, "one_command").unwrap();
    let ns = topics::DEFAULT_NAMESPACE;
    let mut state = ros
        .subscribe::<ambf_msgs::RigidBodyState>(&topics::state(ns, "base"), 2000)
        .unwrap();
    let advertised = Instant::now();
    let command = ros
        .advertise::<ambf_msgs::RigidBodyCmd>(&topics::command(ns, "base"), 1, false)
        .unwrap();
    let reset = ros
        .advertise::<ambf_force_ros::std_msgs::Empty>(
            &format!("{}/Reset", topics::command(ns, "World")),
            1,
            false,
        )
        .unwrap();
    ros.settle(advertised);
    // g(q0) in AMBF's order, from the model (the arm holds while it acts).
    let mut data = ambf_algorithms::Data::new(&s.model);
    let g = ambf_algorithms::gravity(&s.model, &mut data, &s.q0)
        .unwrap()
        .as_slice()
        .to_vec();
    let map = ambf_model::JointMap::ambf(&s.model).unwrap();
    let efforts: Vec<f32> = map.gather(&g).map(|v| v.unwrap() as f32).collect();
    let cmd = ambf_msgs::RigidBodyCmd {
        joint_cmds_types: vec![ambf_msgs::RigidBodyCmd::TYPE_FORCE; efforts.len()],
        joint_cmds: efforts,
        publish_joint_positions: true,
        ..Default::default()
    };
    // The served robot has been falling since it started: the command, then a reset to q0
    // at rest (the command persists through it, as in AMBF); recorded from then on.
    // Commands until the served robot publishes positions (a message sent before the
    // subscriber has connected is lost), then resets until it is back at q0.
    let mut q = vec![0.0; s.model.nv];
    let start = Instant::now();
    let mut at_q0 = false;
    while !at_q0 {
        assert!(
            start.elapsed() < common::DEADLINE,
            "the served robot never reset to q0"
        );
        ros.publish(&command, &cmd).unwrap();
        if let Some(m) = ros
            .next_within(&mut state, Duration::from_millis(20))
            .unwrap()
        {
            if m.joint_positions.len() == map.len() {
                map.to_model(&m.joint_positions, &mut q);
                at_q0 = q.iter().zip(&s.q0).all(|(a, b)| (a - b).abs() < 1e-5);
                if !at_q0 {
                    ros.publish(&reset, &ambf_force_ros::std_msgs::Empty {})
                        .unwrap();
                }
            }
        }
    }
    let sent = Instant::now();
    let mut samples: Vec<(f64, Vec<f32>)> = Vec::new();
    while sent.elapsed() < Duration::from_millis(1200) {
        if let Some(m) = ros
            .next_within(&mut state, Duration::from_millis(50))
            .unwrap()
        {
            if !m.joint_positions.is_empty() {
                samples.push((sent.elapsed().as_secs_f64(), m.joint_positions));
            }
        }
    }
    let report = served.stop();
    println!("serve: {report}");
    assert_eq!(report.watchdog_trips, 1, "the watchdog tripped once");
    assert!(report.resets >= 1);
    let at = |t: f64| {
        &samples
            .iter()
            .find(|(ts, _)| *ts >= t)
            .unwrap_or_else(|| panic!("a state after {t} s"))
            .1
    };
    let moved = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| f64::from((x - y).abs()))
            .fold(0.0, f64::max)
    };
    let held = moved(at(0.05), at(0.40));
    let fell = moved(at(0.70), at(1.10));
    println!("{test}: moved {held:.3e} rad in 0.05-0.40 s (commanded), {fell:.3e} rad in 0.70-1.10 s (after the trip)");
    assert!(held < 1e-3, "held while the command acted ({held:.3e})");
    assert!(
        fell > 5e-2,
        "fell once the efforts were zeroed ({fell:.3e})"
    );
}

/// The served robot goes away and comes back (a restarted AMBF): the loop gives the safe
/// output while it is gone, notes that AMBF's step counter went back, and acts on the new
/// peer's states again.
#[test]
fn the_loop_recovers_when_the_peer_restarts() {
    let test = "the_loop_recovers_when_the_peer_restarts";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 4.0);
    let first = Served::start(&uri, &s);
    let p = plant(&uri, &s, false);
    let (s2, uri2) = (s.clone(), uri.clone());
    let restarter = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(600));
        first.stop();
        std::thread::sleep(Duration::from_millis(300));
        let second = Served::start(&uri2, &s2);
        std::thread::sleep(Duration::from_secs(8));
        second.stop()
    });
    let result = Prepared::with_plant(s.clone(), p, &RunOptions::default())
        .expect("prepare")
        .run(&RunOptions::default())
        .expect("run over ROS");
    println!("{}", result.summary);
    let log = &result.log;
    let c = log.cols.clone();
    let safe: Vec<bool> = (0..log.rows())
        .map(|r| log.get(r, c.safe()) > 0.5)
        .collect();
    let first_safe = safe
        .iter()
        .position(|&x| x)
        .expect("safe while the peer was gone");
    let last_safe = safe.iter().rposition(|&x| x).unwrap();
    println!(
        "{test}: safe rows {first_safe}..={last_safe} of {}",
        log.rows()
    );
    assert!(
        last_safe + 100 < log.rows(),
        "the loop acted on the restarted peer's states again"
    );
    let report = result.summary.plant_report.unwrap_or_default();
    assert!(report.contains("restarted or reset"), "{report}");
    restarter.join().unwrap();
}

/// Every non-passive body has its own State, as in AMBF: at the ADF pose (q = 0, no gravity,
/// at rest) link7's pose is the file's `location` of BODY link7 (position (−0.003, 0,
/// −0.136), no rotation: the numbers of models/blender-kuka.yaml), its twist is zero, and its
/// mass is the file's 1 kg.
#[test]
fn serve_publishes_each_bodys_pose_at_its_adf_location() {
    let test = "serve_publishes_each_bodys_pose_at_its_adf_location";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let path = common::crate_dir().join("../../../models/blender-kuka.yaml");
    let model = ambf_model::Model::from_file(&path, &Default::default()).unwrap();
    let served = Served::start_with(&uri, model, ServeOptions::default());
    let ros = Ros::connect(&uri, "body_reader").unwrap();
    let mut sub = ros
        .subscribe::<ambf_msgs::RigidBodyState>(
            &topics::state(topics::DEFAULT_NAMESPACE, "link7"),
            10,
        )
        .unwrap();
    let m = ros
        .next_within(&mut sub, common::DEADLINE)
        .unwrap()
        .expect("a State of link7");
    served.stop();
    let p = &m.pose.position;
    let o = &m.pose.orientation;
    println!(
        "{test}: link7 at ({}, {}, {}), q = ({}, {}, {}, {}), mass {}",
        p.x, p.y, p.z, o.x, o.y, o.z, o.w, m.mass
    );
    assert_eq!(m.name.data, "link7");
    for (got, want) in [(p.x, -0.003), (p.y, 0.0), (p.z, -0.136)] {
        assert!(
            (got - want).abs() < 1e-12,
            "position {got} vs the file's {want}"
        );
    }
    assert!((o.w.abs() - 1.0).abs() < 1e-12 && o.x.abs() + o.y.abs() + o.z.abs() < 1e-12);
    let t = &m.twist;
    let speed = [
        t.linear.x,
        t.linear.y,
        t.linear.z,
        t.angular.x,
        t.angular.y,
        t.angular.z,
    ];
    assert!(speed.iter().all(|v| v.abs() < 1e-12), "at rest: {speed:?}");
    assert_eq!(m.mass, 1.0);
    assert!(m.joint_names.is_empty(), "the root reports the joints");
}

/// A teleoperation scenario of the shipped set, with `overrides`.
fn teleop_scenario(name: &str, overrides: &[(&str, &str)]) -> ambf_scenario::TeleopScenario {
    let path = common::crate_dir()
        .join("../../../scenarios/teleoperation")
        .join(format!("{name}.yaml"));
    let o: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    ambf_scenario::TeleopScenario::load_with(&path, &o).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The MTM in the built-in simulator drives the PSM served over ROS (AMBF's topics,
/// lock-step, the PSM's passive joints unpublished and closed by the loop) in free motion:
/// the served PSM starts at its ADF pose, the approach brings it to the scenario's initial
/// state, and the pair then tracks as in the all-built-in run of the same file (float32
/// states and the approach's residual are the differences).
#[test]
fn the_mtm_drives_the_psm_over_ros_as_in_one_simulator() {
    let test = "the_mtm_drives_the_psm_over_ros_as_in_one_simulator";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let t = teleop_scenario("free_motion", &[("duration", "2.5")]);
    let builtin = ambf_scenario::run_teleoperation(&t, &RunOptions::default()).expect("built-in");
    let s = &t.slave;
    let served = Served::start_with(
        &uri,
        (*s.model).clone(),
        ServeOptions {
            sim: s.sim,
            ..ServeOptions::default()
        },
    );
    let mut psm = plant(&uri, s, true);
    let mut reader = ambf_scenario::StateReader::new(&s.model, &s.q0, &s.qd0, s.velocity_filter);
    let approach = ambf_scenario::approach(s, &mut psm, &mut reader, 1.0).expect("approach");
    println!("{test}: approach {approach:?}");
    assert!(approach.start_error > 0.1, "the PSM started away from q0");
    assert!(approach.end_error < 1e-3, "{:.3e}", approach.end_error);
    let ros = ambf_scenario::run_teleoperation_on(&t, psm, &RunOptions::default())
        .expect("teleoperation over ROS");
    served.stop();
    println!(
        "{test}: over ROS\n{}\nbuilt-in\n{}",
        ros.summary, builtin.summary
    );
    assert!(
        ros.summary.slave_plant.contains("AMBF"),
        "{}",
        ros.summary.slave_plant
    );
    assert_eq!(ros.summary.stale_steps, 0);
    assert!(!ros.summary.contact_measured);
    let (b, r) = (&builtin.summary, &ros.summary);
    assert!(
        (r.slave_travel - b.slave_travel).abs() < 0.02 * b.slave_travel,
        "the PSM moved {:.4e} m over ROS, {:.4e} m built in",
        r.slave_travel,
        b.slave_travel
    );
    assert!(
        (r.tracking_rms - b.tracking_rms).abs() < 0.02 * b.tracking_rms,
        "tracking RMS {:.4e} m over ROS, {:.4e} m built in",
        r.tracking_rms,
        b.tracking_rms
    );
    assert!(
        r.worst_net_output <= 1e-9 * r.exchanged,
        "{:.3e} J of {:.3e} J",
        r.worst_net_output,
        r.exchanged
    );
}

/// Force reflection without a force sensor over ROS: the served PSM presses on the
/// scenario's block (in the served simulator, which publishes no contact force, as AMBF),
/// the loop estimates the tool wrench from the efforts it sent, and the MTM handle renders
/// it. The reference is the all-built-in run of the same file, where the simulator's contact
/// force is known: the estimate over ROS and the force felt at the handle agree with it.
#[test]
fn the_psm_contact_estimated_over_ros_is_felt_at_the_mtm() {
    let test = "the_psm_contact_estimated_over_ros_is_felt_at_the_mtm";
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let t = teleop_scenario(
        "block_contact",
        &[
            ("duration", "3.0"),
            ("teleoperation.architecture", "force_reflecting"),
            ("teleoperation.environment_wrench", "estimated"),
            ("teleoperation.estimate_lowpass_hz", "50"),
            ("teleoperation.passivity", "off"),
        ],
    );
    let builtin = ambf_scenario::run_teleoperation(&t, &RunOptions::default()).expect("built-in");
    let s = &t.slave;
    let served = Served::start_with(
        &uri,
        (*s.model).clone(),
        ServeOptions {
            sim: s.sim,
            q0: Some(s.q0.clone()),
            obstacles: s.obstacles.clone(),
            ..ServeOptions::default()
        },
    );
    let ros = ambf_scenario::run_teleoperation_on(&t, plant(&uri, s, true), &RunOptions::default())
        .expect("teleoperation over ROS");
    served.stop();
    println!(
        "{test}: over ROS\n{}\nbuilt-in\n{}",
        ros.summary, builtin.summary
    );
    let contact = builtin.summary.contact_force;
    assert!(contact > 1.0, "{contact}");
    let estimated = ros.summary.estimated_force.expect("estimated");
    assert!(
        (estimated - contact).abs() < 0.02 * contact,
        "estimated over ROS {estimated:.4} N, built-in contact {contact:.4} N"
    );
    let felt = ros.summary.felt_force;
    assert!(
        (felt - t.force_scale * contact).abs() < 0.02 * t.force_scale * contact,
        "felt {felt:.4} N, force scale x built-in contact {:.4} N",
        t.force_scale * contact
    );
}
