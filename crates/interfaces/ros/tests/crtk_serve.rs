//! The CRTK interface through a real `rosmaster` on loopback:
//! - a rospy CRTK client (tests/crtk_peer.py, messages built by genpy from the same .msg
//!   files) drives an arm served by `serve_crtk` as dVRK client code drives a dVRK arm:
//!   refused while disabled, enable and home confirmed on `operating_state`, `servo_jf`
//!   with the arm's gravity compensation holding, a `spatial/servo_cf` lifting the tool, the
//!   server holding the arm once the stream stops, `servo_jp` by name, disable;
//! - `run --plant crtk` (the `CrtkPlant`) runs the shipped gravity holds of the KUKA and of
//!   the closed MTM on a served arm — simulated, and in "AMBF" (`serve` under AMBF's topics,
//!   reached through the AMBF plant): the drift against the zero-effort fall.

mod common;

use ambf_algorithms::{solve_closure, Data, LoopData};
use ambf_control::{Loops, ServoArm, ServoGains, ToolFrame};
use ambf_force_ros::{
    serve, serve_crtk, AmbfOptions, AmbfPlant, CrtkOptions, CrtkPlant, CrtkServeOptions,
    CrtkServeReport, Ros, ServeOptions, ServeReport,
};
use ambf_scenario::{Prepared, RunOptions, Scenario};
use ambf_simulation::{Paced, Plant, SimOptions, Simulator};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

fn scenario(name: &str, duration: f64) -> Scenario {
    let path = common::crate_dir().join("../../../scenarios").join(name);
    Scenario::load_with(&path, &[("duration".into(), duration.to_string())])
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// What the served CRTK arm is.
#[derive(Clone, Copy, PartialEq)]
enum Behind {
    /// The built-in simulator, paced, no latency.
    Simulator,
    /// The built-in simulator under AMBF's topics (`serve`), reached through the AMBF plant
    /// (free-running): the CRTK interface of an arm in AMBF.
    Ambf,
}

/// An arm of the scenario's model served over CRTK, homed where it starts.
struct ServedArm {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<CrtkServeReport>,
    ambf: Option<(Arc<AtomicBool>, JoinHandle<ServeReport>)>,
}

impl ServedArm {
    fn start(master: &str, s: &Scenario, ns: &str, behind: Behind) -> ServedArm {
        let ambf = (behind == Behind::Ambf).then(|| {
            let (tx, rx) = mpsc::channel();
            let (master, model) = (master.to_string(), (*s.model).clone());
            let opts = ServeOptions {
                sim: s.sim,
                q0: Some(s.q0.clone()),
                ..ServeOptions::default()
            };
            let handle = std::thread::spawn(move || {
                let ros = Ros::connect(&master, "served_ambf_robot").expect("serve's node");
                let stop = ros.interrupt_flag();
                serve(&ros, model, &opts, move |_| {
                    let _ = tx.send(stop);
                })
                .expect("serve")
            });
            let stop = rx.recv_timeout(common::DEADLINE).expect("serve advertised");
            (stop, handle)
        });
        let (tx, rx) = mpsc::channel();
        let (master, ns) = (master.to_string(), ns.to_string());
        let model = s.model.clone();
        let q0 = s.q0.clone();
        let sim_opts = SimOptions {
            latency_steps: 0,
            ..s.sim
        };
        let handle = std::thread::spawn(move || {
            let ros = Ros::connect(&master, "served_crtk_arm").expect("the arm's node");
            let mut plant: Box<dyn Plant> = match behind {
                Behind::Simulator => {
                    let mut sim = Simulator::new((*model).clone(), sim_opts);
                    sim.reset(&q0, &vec![0.0; model.nv]).unwrap();
                    Box::new(Paced::new(sim))
                }
                Behind::Ambf => {
                    let link = Ros::connect(&master, "crtk_arm_ambf_link").unwrap();
                    let opts = AmbfOptions::default();
                    Box::new(AmbfPlant::connect(link, (*model).clone(), opts).expect("AMBF"))
                }
            };
            // Home: where the arm is (a closed arm's passive joints completed by the plant
            // or, from AMBF, by the closure).
            let mut home = plant.measure().unwrap().q.to_vec();
            if !model.loops.is_empty() {
                let mut ld = LoopData::new(&model);
                let mut d = Data::new(&model);
                solve_closure(&model, &mut d, &mut ld, &mut home, 1e-12, 50).unwrap();
            }
            let b = &model.bodies[model.default_tool_body()];
            let tool = ToolFrame {
                link: b.link,
                placement: b.body_placement,
            };
            let loops = if model.loops.is_empty() {
                Loops::Cut
            } else {
                Loops::Closed
            };
            let gains = ServoGains::for_loops(&model, loops, &tool, &home, 5.0).unwrap();
            let arm = ServoArm::new(model.clone(), loops, tool, gains, home).unwrap();
            let stop = ros.interrupt_flag();
            let opts = CrtkServeOptions {
                namespace: ns,
                ..CrtkServeOptions::default()
            };
            serve_crtk(&ros, &mut *plant, arm, &opts, move |_| {
                let _ = tx.send(stop);
            })
            .expect("serve_crtk")
        });
        let stop = rx
            .recv_timeout(common::DEADLINE)
            .expect("the arm advertised its topics");
        ServedArm { stop, handle, ambf }
    }

    fn stop(self) -> CrtkServeReport {
        self.stop.store(true, Ordering::SeqCst);
        let report = self.handle.join().expect("the arm's thread");
        if let Some((stop, handle)) = self.ambf {
            stop.store(true, Ordering::SeqCst);
            println!(
                "serve (AMBF's topics): {}",
                handle.join().expect("serve's thread")
            );
        }
        report
    }
}

#[test]
fn a_rospy_crtk_client_drives_the_served_kuka() {
    let test = "a_rospy_crtk_client_drives_the_served_kuka";
    if !common::require_python_modules(test, &["rospy", "genpy", "genmsg"]) {
        return;
    }
    let Some((_master, uri, home)) = common::master_for(test) else {
        return;
    };
    let s = scenario("kuka_gravity_hold.yaml", 1.0);
    let served = ServedArm::start(&uri, &s, "/KUKA", Behind::Simulator);
    let script = common::crate_dir().join("tests/crtk_peer.py");
    let mut cmd = Command::new(common::DEBIAN_PYTHON);
    cmd.arg(script)
        .arg(common::msg_dir())
        .arg("/KUKA")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    common::ros_env(&mut cmd, &uri, &home);
    let mut child = cmd.spawn().expect("start tests/crtk_peer.py");
    let stdout = child.stdout.take().unwrap();
    let _peer = common::Killed {
        child,
        name: "crtk_peer.py",
        scratch: None,
    };
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let until = Instant::now() + Duration::from_secs(90);
    let line = loop {
        let left = until.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(l) if l.starts_with("RESULT ") => break l["RESULT ".len()..].to_string(),
            Ok(_) => {}
            Err(e) => panic!("no RESULT from the CRTK client: {e}"),
        }
    };
    let r: serde_json::Value = serde_json::from_str(&line).unwrap();
    let report = served.stop();
    println!("CRTK client: {r}");
    println!("serve_crtk: {report}");
    let names: Vec<String> = serde_json::from_value(r["names"].clone()).unwrap();
    let model_names: Vec<String> = s.model.joint_names().map(str::to_string).collect();
    assert_eq!(names, model_names, "measured_js lists the arm's joints");
    assert_eq!(r["initial_state"], "DISABLED");
    let zero = |k: &str| {
        r[k].as_array()
            .unwrap()
            .iter()
            .all(|x| x.as_f64() == Some(0.0))
    };
    assert!(zero("disabled_efforts"), "a disabled arm sends no effort");
    assert!(r["enable_s"].is_number(), "enabled");
    assert!(
        r["home_s"].is_number() && r["saw_busy"] == true,
        "homed, busy meanwhile"
    );
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", r[k]));
    // servo_jf(0) + the arm's gravity compensation, computed at the measured state and
    // applied in the same step: the exact hold, from rest (|q̇| < 1e-4 rad/s, the residual of
    // the homing servo, which the arm then keeps: ≤ 1e-4 rad in 1 s). Without the
    // compensation this arm falls 0.23 rad in 0.2 s (crates/control/tests/servo.rs).
    assert!(f("rest_velocity") < 1e-4, "at rest: {}", f("rest_velocity"));
    assert!(
        f("hold_drift") < 2e-4,
        "servo_jf(0) + g drifts {}",
        f("hold_drift")
    );
    assert!(
        f("wrench_dz") > 1e-4,
        "a +z wrench lifts the tool: {}",
        f("wrench_dz")
    );
    assert!(
        f("velocity_after_stop") < 0.05,
        "held after the stream stopped: |q̇| {}",
        f("velocity_after_stop")
    );
    assert!(
        f("servo_jp_error") < 1e-3,
        "servo_jp by name: {}",
        f("servo_jp_error")
    );
    assert!(r["disable_s"].is_number() && r["final_state"] == "DISABLED");
    assert!(zero("disabled_after"), "disabled: no effort");
    // 20 servo_jf while disabled and the one with a joint too many.
    assert!(report.refused >= 21, "{report}");
    assert!(report.servo_timeouts >= 1, "{report}");
    assert!(
        report
            .first_refusal
            .as_deref()
            .is_some_and(|m| m.contains("DISABLED")),
        "{report}"
    );
}

/// max |q_k − q_first| over every joint the plant measures, from row 1 on.
fn drift(log: &ambf_scenario::Log, joints: &[usize]) -> f64 {
    let c = log.cols.clone();
    let mut worst: f64 = 0.0;
    for r in 1..log.rows() {
        for &k in joints {
            worst = worst.max((log.get(r, c.q(k)) - log.get(1, c.q(k))).abs());
        }
    }
    worst
}

fn gravity_hold_over_crtk(test: &str, file: &str, ns: &str, behind: Behind, bound: f64) {
    let Some((_master, uri, _home)) = common::master_for(test) else {
        return;
    };
    let s = scenario(file, 2.0);
    let served = ServedArm::start(&uri, &s, ns, behind);
    let ros = Ros::connect(&uri, "controller_under_test").unwrap();
    let opts = CrtkOptions {
        namespace: ns.to_string(),
        period: s.sim.dt,
        ..CrtkOptions::default()
    };
    let plant = CrtkPlant::connect(ros, (*s.model).clone(), opts).expect("connect over CRTK");
    let measured = plant.actuated().to_vec();
    let result = Prepared::with_plant(s.clone(), plant, &RunOptions::default())
        .expect("prepare")
        .run(&RunOptions::default())
        .expect("run over CRTK");
    let report = served.stop();
    println!("{}", result.summary);
    println!("serve_crtk: {report}");
    let c = result.log.cols.clone();
    let safe = (0..result.log.rows())
        .filter(|&r| result.log.get(r, c.safe()) > 0.5)
        .count();
    let d = drift(&result.log, &measured);
    // The fall with zero effort over the first 0.2 s: what the hold prevents.
    let mut sim = Simulator::new((*s.model).clone(), s.sim);
    sim.reset(&s.q0, &s.qd0).unwrap();
    let zero = vec![0.0; s.model.nv];
    for _ in 0..200 {
        sim.step(&zero).unwrap();
    }
    let fall = measured
        .iter()
        .map(|&k| (sim.q()[k] - s.q0[k]).abs())
        .fold(0.0, f64::max);
    println!(
        "{test}: drift over CRTK {d:.3e} rad in 2 s ({} periods, {safe} safe), zero-effort fall \
         in 0.2 s {fall:.3e} rad",
        result.log.rows()
    );
    assert!(fall > 1e-2, "without the law the arm falls ({fall:.3e})");
    assert!(
        d < bound,
        "over CRTK the hold drifts {d:.3e} rad (bound {bound:.0e})"
    );
    assert!(
        safe * 100 <= result.log.rows(),
        "{safe} of {} periods fell back to the safe output",
        result.log.rows()
    );
    assert!(report.servo_commands >= 1000, "{report}");
    assert_eq!(report.refused, 0, "{report}");
}

#[test]
fn run_plant_crtk_holds_the_kuka() {
    gravity_hold_over_crtk(
        "run_plant_crtk_holds_the_kuka",
        "kuka_gravity_hold.yaml",
        "/KUKA",
        Behind::Simulator,
        1e-3,
    );
}

#[test]
fn run_plant_crtk_holds_the_closed_mtm() {
    gravity_hold_over_crtk(
        "run_plant_crtk_holds_the_closed_mtm",
        "mtm_full_gravity_hold.yaml",
        "/MTMR",
        Behind::Simulator,
        1e-3,
    );
}

/// The CRTK interface of an arm in AMBF: the closed MTM under AMBF's topics (`serve`),
/// driven through the AMBF plant by the CRTK arm, driven by the scenario's law through the
/// CRTK plant — two free-running links, float32 states on the first.
#[test]
fn run_plant_crtk_holds_the_closed_mtm_in_ambf_through_the_bridge() {
    gravity_hold_over_crtk(
        "run_plant_crtk_holds_the_closed_mtm_in_ambf_through_the_bridge",
        "mtm_full_gravity_hold.yaml",
        "/MTML",
        Behind::Ambf,
        1e-3,
    );
}
