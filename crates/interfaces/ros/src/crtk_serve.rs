//! An arm served under CRTK's topics (see [`crate::crtk`]): any [`Plant`] — the built-in
//! simulator paced to wall-clock time, or a robot in AMBF through [`crate::AmbfPlant`] —
//! driven by a [`ServoArm`] (its operating state and servo commands, our gravity compensation
//! and Cartesian wrench laws, closed arms in actuated coordinates), so that dVRK client code
//! runs against it unchanged.
//!
//! Every control period: the plant's measurement (a closed arm's passive joints completed
//! from the closure), the commands that arrived (state commands, `use_gravity_compensation`,
//! the servo setpoints), the arm's efforts sent to the plant, then `measured_js` (efforts:
//! what was commanded), `setpoint_js`, `measured_cp`, `measured_cv` published, and
//! `operating_state` whenever it changes and at `state_rate`.
//!
//! Rules (as a dVRK arm, with one addition for a simulated arm's safety):
//! - the arm starts `DISABLED`, not homed; servo commands are refused (counted, the first
//!   reason kept) until it is enabled and homed;
//! - a command without joint names lists every joint in `measured_js`'s order; one with
//!   names is matched by name; a command that does not fit is refused, one that is not
//!   finite puts the arm in `FAULT` (holding its position);
//! - a stream of `servo_jf` or `servo_cf` that stops for `servo_timeout` (0.5 s, AMBF's
//!   command watchdog) leaves the arm holding its position (counted), as a client that died
//!   must not leave a simulated arm under its last effort;
//! - a measurement that is missing or older than the plant allows gets the arm's safe
//!   output (gravity compensation, zero when disabled).
use crate::crtk::{pose_from_msg, pose_to_msg, topic, wrench_from_msg, CrtkJoints};
use crate::error::BridgeError;
use crate::link::now_stamp;
use crate::node::Ros;
use crate::{crtk_msgs, geometry_msgs, sensor_msgs, std_msgs};
use ambf_algorithms::{close_state, Data, LoopData};
use ambf_control::{
    Controller, OperatingState, RobotState, SafeReason, ServoArm, ServoMode, StateCommand,
    WrenchFrame,
};
use ambf_simulation::{Freshness, Plant, PlantError};
use std::fmt;
use std::time::{Duration, Instant};

/// How to serve an arm over CRTK.
#[derive(Clone, Debug)]
pub struct CrtkServeOptions {
    /// The arm's namespace (`/MTMR`).
    pub namespace: String,
    /// `header.frame_id` of `measured_cp` and `measured_cv` (the base frame's name).
    pub frame_id: String,
    /// A `servo_jf`/`servo_cf` stream silent this long leaves the arm holding its position
    /// (`None`: never).
    pub servo_timeout: Option<Duration>,
    /// `operating_state` is published at least this often (Hz), and on every change.
    pub state_rate: f64,
    /// Stop after this much wall-clock time (default: until Ctrl-C).
    pub duration: Option<Duration>,
}

impl Default for CrtkServeOptions {
    fn default() -> Self {
        Self {
            namespace: "/arm".to_string(),
            frame_id: "world".to_string(),
            servo_timeout: Some(Duration::from_millis(500)),
            state_rate: 10.0,
            duration: None,
        }
    }
}

/// What a CRTK session did.
#[derive(Clone, Debug, Default)]
pub struct CrtkServeReport {
    /// Control periods.
    pub periods: u64,
    /// Servo commands applied.
    pub servo_commands: u64,
    /// Servo commands refused (not ready, or not fitting).
    pub refused: u64,
    /// State commands taken (and unknown ones ignored).
    pub state_commands: u64,
    /// Unknown state commands.
    pub unknown_state_commands: u64,
    /// Command streams that stopped (the arm then held its position).
    pub servo_timeouts: u64,
    /// Periods with the safe output (measurement missing or too old).
    pub safe_outputs: u64,
    /// Messages that did not decode.
    pub malformed: u64,
    /// The first refusal's reason, and the first unknown state command.
    pub first_refusal: Option<String>,
}

impl fmt::Display for CrtkServeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} periods, {} servo commands ({} refused), {} state commands ({} unknown), \
             {} stopped command streams, {} periods with the safe output, {} malformed messages",
            self.periods,
            self.servo_commands,
            self.refused,
            self.state_commands,
            self.unknown_state_commands,
            self.servo_timeouts,
            self.safe_outputs,
            self.malformed
        )?;
        if let Some(r) = &self.first_refusal {
            write!(f, "; first refusal: {r}")?;
        }
        Ok(())
    }
}

impl CrtkServeReport {
    fn refuse(&mut self, why: impl FnOnce() -> String) {
        self.refused += 1;
        if self.first_refusal.is_none() {
            self.first_refusal = Some(why());
        }
    }
}

/// Serves `plant` under CRTK's topics with `arm` until Ctrl-C (or `opts.duration`), or until
/// the plant fails. `ready` is called once the topics are advertised, with the namespace.
pub fn serve_crtk(
    ros: &Ros,
    plant: &mut dyn Plant,
    mut arm: ServoArm,
    opts: &CrtkServeOptions,
    ready: impl FnOnce(&str),
) -> Result<CrtkServeReport, BridgeError> {
    let model = plant.model().clone();
    let n = model.nv;
    // Model order, whatever order the plant's link uses (AMBF's differs).
    let mut actuated = plant.actuated().to_vec();
    actuated.sort_unstable();
    let mut joints = CrtkJoints::new(&model, &actuated).map_err(BridgeError::Mismatch)?;
    let ns = opts.namespace.as_str();
    let measured_js =
        ros.advertise::<sensor_msgs::JointState>(&topic(ns, "measured_js"), 10, false)?;
    let setpoint_js =
        ros.advertise::<sensor_msgs::JointState>(&topic(ns, "setpoint_js"), 10, false)?;
    let measured_cp =
        ros.advertise::<geometry_msgs::PoseStamped>(&topic(ns, "measured_cp"), 10, false)?;
    let measured_cv =
        ros.advertise::<geometry_msgs::TwistStamped>(&topic(ns, "measured_cv"), 10, false)?;
    let operating_state =
        ros.advertise::<crtk_msgs::OperatingState>(&topic(ns, "operating_state"), 10, true)?;
    let mut state_command =
        ros.subscribe::<crtk_msgs::StringStamped>(&topic(ns, "state_command"), 10)?;
    let mut gravity_sub =
        ros.subscribe::<std_msgs::Bool>(&topic(ns, "use_gravity_compensation"), 10)?;
    let mut servo_jp = ros.subscribe::<sensor_msgs::JointState>(&topic(ns, "servo_jp"), 10)?;
    let mut servo_jf = ros.subscribe::<sensor_msgs::JointState>(&topic(ns, "servo_jf"), 10)?;
    let mut servo_cp = ros.subscribe::<geometry_msgs::PoseStamped>(&topic(ns, "servo_cp"), 10)?;
    let mut body_cf =
        ros.subscribe::<geometry_msgs::WrenchStamped>(&topic(ns, "body/servo_cf"), 10)?;
    let mut spatial_cf =
        ros.subscribe::<geometry_msgs::WrenchStamped>(&topic(ns, "spatial/servo_cf"), 10)?;
    ready(ns);

    let mut report = CrtkServeReport::default();
    let mut data = Data::new(&model);
    let mut loops = (!model.loops.is_empty()).then(|| LoopData::new(&model));
    let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut setpoint = vec![0.0; n];
    let mut js = crate::crtk::joint_state(joints.names());
    let mut sp = crate::crtk::joint_state(joints.names());
    let mut cp = geometry_msgs::PoseStamped::default();
    let mut cv = geometry_msgs::TwistStamped::default();
    cp.header.frame_id = opts.frame_id.clone();
    cv.header.frame_id = opts.frame_id.clone();
    let mut os = crtk_msgs::OperatingState::default();
    let mut last_state: Option<(OperatingState, bool, bool)> = None;
    let mut last_state_sent = Instant::now();
    let state_period = Duration::from_secs_f64(1.0 / opts.state_rate.max(1e-3));
    let mut last_stream = Instant::now();
    let end = opts.duration.map(|d| Instant::now() + d);
    let max_age = plant.max_state_age();
    let tool = arm.servo().tool();
    let mut seeded = false;
    loop {
        if ros.interrupted() || end.is_some_and(|e| Instant::now() >= e) {
            break;
        }
        // The measurement, completed.
        let (t, usable) = {
            let m = plant.measure()?;
            let usable = match m.freshness {
                Freshness::Fresh => true,
                Freshness::Stale { age } => age <= max_age,
                Freshness::Missing => false,
            };
            for k in 0..n {
                if !m.unmeasured.contains(&k) || !seeded {
                    q[k] = m.q[k];
                    qd[k] = m.qd[k];
                }
            }
            let complete = m.unmeasured.is_empty()
                || loops.as_mut().is_some_and(|ld| {
                    m.unmeasured.iter().all(|k| ld.passive.contains(k))
                        && close_state(&model, &mut data, ld, &mut q, &mut qd, 1e-12, 50).is_ok()
                });
            (m.t, usable && complete)
        };
        seeded = true;

        // The commands that arrived.
        while let Some(c) = next(ros, &mut state_command, &mut report)? {
            report.state_commands += 1;
            match c.string.parse::<StateCommand>() {
                Ok(cmd) => arm.command(cmd, &q),
                Err(e) => {
                    report.unknown_state_commands += 1;
                    if report.first_refusal.is_none() {
                        report.first_refusal = Some(e);
                    }
                }
            }
        }
        while let Some(b) = next(ros, &mut gravity_sub, &mut report)? {
            arm.set_gravity_compensation(b.data);
        }
        while let Some(m) = next(ros, &mut servo_jp, &mut report)? {
            setpoint.copy_from_slice(&q);
            let r = joints.scatter(&model, &m.name, &m.position, &mut setpoint);
            let r = r.and_then(|()| arm.servo_jp(&setpoint, None).map_err(|e| e.to_string()));
            count(&mut report, "servo_jp", r);
        }
        while let Some(m) = next(ros, &mut servo_jf, &mut report)? {
            setpoint.fill(0.0);
            let r = joints.scatter(&model, &m.name, &m.effort, &mut setpoint);
            let r = r.and_then(|()| arm.servo_jf(&setpoint).map_err(|e| e.to_string()));
            if count(&mut report, "servo_jf", r) {
                last_stream = Instant::now();
            }
        }
        while let Some(m) = next(ros, &mut servo_cp, &mut report)? {
            let r = match pose_from_msg(&m.pose) {
                Some(x) => arm.servo_cp(x).map_err(|e| e.to_string()),
                None => Err("the pose is not finite or its quaternion is zero".to_string()),
            };
            count(&mut report, "servo_cp", r);
        }
        for (sub, frame, name) in [
            (&mut body_cf, WrenchFrame::Body, "body/servo_cf"),
            (&mut spatial_cf, WrenchFrame::Spatial, "spatial/servo_cf"),
        ] {
            while let Some(m) = next(ros, sub, &mut report)? {
                let w = wrench_from_msg(&m.wrench);
                let r = arm.servo_cf(w, frame, &q).map_err(|e| e.to_string());
                if count(&mut report, name, r) {
                    last_stream = Instant::now();
                }
            }
        }
        let streaming = matches!(arm.mode(), ServoMode::JointEffort | ServoMode::Wrench);
        if streaming
            && opts
                .servo_timeout
                .is_some_and(|d| last_stream.elapsed() > d)
        {
            arm.hold();
            report.servo_timeouts += 1;
        }

        // The efforts.
        let state = RobotState {
            t,
            q: &q,
            qd: &qd,
            wrench_ext: None,
        };
        let status = if usable {
            arm.update(&state, &mut tau)
                .map_err(|e| BridgeError::Invalid(e.to_string()))?
        } else {
            arm.safe_output(&q, &mut tau, SafeReason::StaleState)
        };
        if status.safe.is_some() {
            report.safe_outputs += 1;
        }
        match plant.step(&tau) {
            Ok(()) => {}
            Err(PlantError::Interrupted(_)) => break,
            Err(e) => return Err(e.into()),
        }
        report.periods += 1;

        // The state.
        let stamp = now_stamp();
        js.header.seq = js.header.seq.wrapping_add(1);
        js.header.stamp = stamp.clone();
        joints.gather_into(&q, &mut js.position);
        joints.gather_into(&qd, &mut js.velocity);
        joints.gather_into(&tau, &mut js.effort);
        ros.publish(&measured_js, &js)?;
        sp.header = js.header.clone();
        joints.gather_into(arm.servo().joint_setpoint(), &mut sp.position);
        joints.gather_into(arm.servo().effort_setpoint(), &mut sp.effort);
        ros.publish(&setpoint_js, &sp)?;
        if ambf_algorithms::forward_kinematics_velocity(&model, &mut data, &q, &qd).is_ok() {
            if let (Ok(x), Ok(v)) = (
                ambf_algorithms::frame_placement(&data, tool.link, &tool.placement),
                ambf_algorithms::frame_velocity(&data, tool.link, &tool.placement),
            ) {
                cp.header.seq = js.header.seq;
                cp.header.stamp = stamp.clone();
                cp.pose = pose_to_msg(&x);
                ros.publish(&measured_cp, &cp)?;
                cv.header.seq = js.header.seq;
                cv.header.stamp = stamp.clone();
                cv.twist.linear = vector(v.lin);
                cv.twist.angular = vector(v.ang);
                ros.publish(&measured_cv, &cv)?;
            }
        }
        let now_state = (arm.state(), arm.is_homed(), arm.is_busy());
        if last_state != Some(now_state) || last_state_sent.elapsed() >= state_period {
            os.header.seq = os.header.seq.wrapping_add(1);
            os.header.stamp = stamp;
            os.state = now_state.0.crtk_name().to_string();
            os.is_homed = now_state.1;
            os.is_busy = now_state.2;
            ros.publish(&operating_state, &os)?;
            last_state = Some(now_state);
            last_state_sent = Instant::now();
        }
    }
    // Leave the arm safe: a disabled arm sends nothing.
    arm.command(StateCommand::Disable, &q);
    tau.fill(0.0);
    let _ = plant.hold(&tau);
    Ok(report)
}

/// The next queued message, if any; one that does not decode is counted and skipped.
fn next<T: roslibrust::RosMessageType>(
    ros: &Ros,
    sub: &mut roslibrust::ros1::Subscriber<T>,
    report: &mut CrtkServeReport,
) -> Result<Option<T>, BridgeError> {
    loop {
        match ros.next_within(sub, Duration::ZERO) {
            Err(BridgeError::Mismatch(_)) => report.malformed += 1,
            other => return other,
        }
    }
}

/// Counts a servo command; whether it was applied.
fn count(report: &mut CrtkServeReport, what: &str, r: Result<(), String>) -> bool {
    match r {
        Ok(()) => {
            report.servo_commands += 1;
            true
        }
        Err(e) => {
            report.refuse(|| format!("{what}: {e}"));
            false
        }
    }
}

fn vector(v: ambf_spatial::Vec3) -> geometry_msgs::Vector3 {
    geometry_msgs::Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}
