//! Any CRTK arm as a [`Plant`] (`run SCENARIO --plant crtk --ns /MTMR`): `measured_js` in,
//! `servo_jf` out — a real dVRK arm, another simulator's CRTK arm, or `ambf-force serve
//! MODEL --crtk NS`.
//!
//! Start-up, as a CRTK client does it: the joints of `measured_js` are matched to the
//! model's by name (a closed arm's passive joints are not listed: the loop completes them
//! from the closure); `use_gravity_compensation` is turned off (the scenario's law computes
//! the whole effort, gravity included); the arm is enabled and homed through
//! `state_command`, each step confirmed on `operating_state`, and the run waits until the
//! arm is at rest (every joint slower than 1e-4 rad/s, or m/s, over 100 states; at most
//! 5 s, else the report says so). Then every period the
//! newest `measured_js` is the measurement and the law's efforts go out on `servo_jf`,
//! deadline-paced at the control rate (a CRTK arm runs on its own clock). The run's time is
//! the arm's: `measured_js`'s stamps from the first.
//!
//! Safety and watchdog as on the AMBF plant: a state older than `state_timeout` (0.1 s) is
//! missing and gets the law's flagged safe output; faults (names that change, missing or
//! non-finite values) are counted, the first of each kind kept. On Ctrl-C or drop the arm is
//! left holding its last measured position (`servo_jp`): a position-controlled arm (a PSM) is
//! safe there, and so is an MTM.
use crate::crtk::{stamp_seconds, topic};
use crate::error::BridgeError;
use crate::link::{freshness, joint_state_fits, max_state_age, now_stamp, Deadline, LinkReport};
use crate::node::Ros;
use crate::{crtk_msgs, sensor_msgs, std_msgs};
use ambf_algorithms::LoopData;
use ambf_model::{JointMap, Model};
use ambf_simulation::{Measurement, Plant, PlantError};
use roslibrust::ros1::{Publisher, Subscriber};
use std::time::{Duration, Instant};

/// After homing the run waits for this many consecutive states with every joint slower
/// than [`REST_VELOCITY`] (rad/s or m/s), for at most [`REST_TIMEOUT`].
const REST_STATES: usize = 100;
const REST_VELOCITY: f64 = 1e-4;
const REST_TIMEOUT: Duration = Duration::from_secs(5);

/// How to drive a CRTK arm.
#[derive(Clone, Debug)]
pub struct CrtkOptions {
    /// The arm's namespace (`/MTMR`).
    pub namespace: String,
    /// The control period (s).
    pub period: f64,
    /// A state older than this is missing.
    pub state_timeout: Duration,
    /// The oldest state (s) the law acts on (default: 10 periods).
    pub max_state_age: Option<f64>,
    /// How long to wait for the arm's first messages.
    pub connect_timeout: Duration,
    /// How long enabling and homing may take.
    pub home_timeout: Duration,
    /// The command latency the loop compensates (periods; at least 1).
    pub latency_steps: usize,
}

impl Default for CrtkOptions {
    fn default() -> Self {
        Self {
            namespace: "/arm".to_string(),
            period: 1e-3,
            state_timeout: Duration::from_millis(100),
            max_state_age: None,
            connect_timeout: Duration::from_secs(10),
            home_timeout: Duration::from_secs(30),
            latency_steps: 1,
        }
    }
}

/// A CRTK arm over ROS 1.
pub struct CrtkPlant {
    ros: Ros,
    model: Model,
    opts: CrtkOptions,
    describe: String,
    js_sub: Subscriber<sensor_msgs::JointState>,
    os_sub: Subscriber<crtk_msgs::OperatingState>,
    servo_jf: Publisher<sensor_msgs::JointState>,
    servo_jp: Publisher<sensor_msgs::JointState>,
    map: JointMap,
    actuated: Vec<usize>,
    cmd: sensor_msgs::JointState,
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    first_stamp: Option<f64>,
    received_at: Option<Instant>,
    fresh: bool,
    fault: bool,
    deadline: Deadline,
    report: LinkReport,
    stopped: bool,
    operating: crtk_msgs::OperatingState,
}

impl CrtkPlant {
    /// Connects to the CRTK arm of `model` under `opts.namespace`: matches its joints, turns
    /// its own gravity compensation off, enables and homes it, and waits for a first state.
    pub fn connect(ros: Ros, model: Model, opts: CrtkOptions) -> Result<CrtkPlant, BridgeError> {
        if !(opts.period.is_finite() && opts.period > 0.0) {
            return Err(BridgeError::Invalid(format!(
                "the control period {} s must be positive",
                opts.period
            )));
        }
        if !(1..=ambf_simulation::MAX_LATENCY_STEPS).contains(&opts.latency_steps) {
            return Err(BridgeError::Invalid(format!(
                "the latency of {} periods must be 1 to {} (an arm acts on a command one period \
                 after its state at the earliest)",
                opts.latency_steps,
                ambf_simulation::MAX_LATENCY_STEPS
            )));
        }
        let ns = opts.namespace.clone();
        let js_topic = topic(&ns, "measured_js");
        let advertised = Instant::now();
        let mut js_sub = ros.subscribe::<sensor_msgs::JointState>(&js_topic, 100)?;
        let os_sub =
            ros.subscribe::<crtk_msgs::OperatingState>(&topic(&ns, "operating_state"), 10)?;
        let servo_jf =
            ros.advertise::<sensor_msgs::JointState>(&topic(&ns, "servo_jf"), 10, false)?;
        let servo_jp =
            ros.advertise::<sensor_msgs::JointState>(&topic(&ns, "servo_jp"), 10, false)?;
        let first = ros
            .next_within(&mut js_sub, opts.connect_timeout)?
            .ok_or_else(|| {
                BridgeError::Timeout(format!(
                    "no message on {js_topic} within {:.0} s: is the CRTK arm (a dVRK console, or \
                 `ambf-force serve {} --crtk {ns}`) running?",
                    opts.connect_timeout.as_secs_f64(),
                    model.source.display()
                ))
            })?;
        if first.name.is_empty() {
            return Err(BridgeError::Mismatch(format!(
                "{js_topic} lists no joint names: its joints cannot be matched to those of {}",
                model.source.display()
            )));
        }
        let passive = if model.loops.is_empty() {
            Vec::new()
        } else {
            LoopData::new(&model).passive
        };
        let required: Vec<usize> = (0..model.nv).filter(|k| !passive.contains(k)).collect();
        let map = JointMap::new(&model, &first.name, &required).map_err(|e| {
            BridgeError::Mismatch(format!(
                "{js_topic} lists the joints [{}]: {e} of {}",
                first.name.join(", "),
                model.source.display()
            ))
        })?;
        let actuated: Vec<usize> = map.slots().iter().flatten().copied().collect();
        let n = model.nv;
        let describe = format!(
            "CRTK arm at {ns} (servo_jf every {} ms; joint velocities: the arm's)",
            opts.period * 1e3
        );
        let cmd = crate::crtk::joint_state(map.names());
        let mut plant = CrtkPlant {
            ros,
            model,
            describe,
            js_sub,
            os_sub,
            servo_jf,
            servo_jp,
            map,
            actuated,
            cmd,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            t: 0.0,
            first_stamp: None,
            received_at: None,
            fresh: false,
            fault: true,
            deadline: Deadline::default(),
            report: LinkReport::default(),
            stopped: false,
            operating: crtk_msgs::OperatingState::default(),
            opts,
        };
        plant.take(&first);
        plant.start(advertised)?;
        Ok(plant)
    }

    /// Gravity compensation off, enable, home; a complete state.
    fn start(&mut self, advertised: Instant) -> Result<(), BridgeError> {
        let ns = self.opts.namespace.clone();
        let gravity = self.ros.advertise::<std_msgs::Bool>(
            &topic(&ns, "use_gravity_compensation"),
            1,
            true,
        )?;
        let command = self.ros.advertise::<crtk_msgs::StringStamped>(
            &topic(&ns, "state_command"),
            1,
            true,
        )?;
        self.ros.settle(advertised);
        self.ros
            .publish(&gravity, &std_msgs::Bool { data: false })?;
        let os_topic = topic(&ns, "operating_state");
        let start = Instant::now();
        // The arm's state (published on change and periodically).
        while self.operating.state.is_empty() {
            if start.elapsed() > self.opts.connect_timeout {
                return Err(BridgeError::Timeout(format!(
                    "no message on {os_topic} within {:.0} s (a CRTK arm publishes its \
                     operating state)",
                    self.opts.connect_timeout.as_secs_f64()
                )));
            }
            self.poll_state(Duration::from_millis(50))?;
        }
        for (word, done) in [
            (
                "enable",
                (|s: &crtk_msgs::OperatingState| s.state == "ENABLED") as fn(&_) -> bool,
            ),
            ("home", |s: &crtk_msgs::OperatingState| {
                s.state == "ENABLED" && s.is_homed && !s.is_busy
            }),
        ] {
            let asked = Instant::now();
            let mut sent: Option<Instant> = None;
            while !done(&self.operating) {
                if asked.elapsed() > self.opts.home_timeout {
                    return Err(BridgeError::Timeout(format!(
                        "the arm at {ns} did not {word} within {:.0} s (its operating state: \
                         {}, homed {}, busy {})",
                        self.opts.home_timeout.as_secs_f64(),
                        self.operating.state,
                        self.operating.is_homed,
                        self.operating.is_busy
                    )));
                }
                // Resent every 2 s (a latched message reaches a late subscriber, but a
                // server may have dropped it while busy).
                if sent.is_none_or(|s| s.elapsed() > Duration::from_secs(2)) {
                    let msg = crtk_msgs::StringStamped {
                        header: std_msgs::Header {
                            stamp: now_stamp(),
                            ..Default::default()
                        },
                        string: word.to_string(),
                    };
                    self.ros.publish(&command, &msg)?;
                    sent = Some(Instant::now());
                }
                self.poll_state(Duration::from_millis(50))?;
            }
        }
        // A complete state after homing.
        let start = Instant::now();
        self.fault = true;
        while self.fault {
            if start.elapsed() > self.opts.connect_timeout {
                return Err(BridgeError::Timeout(format!(
                    "{} sent no complete joint state within {:.0} s{}",
                    topic(&ns, "measured_js"),
                    self.opts.connect_timeout.as_secs_f64(),
                    self.report
                        .faults
                        .first()
                        .map(|(m, _)| format!(" ({m})"))
                        .unwrap_or_default()
                )));
            }
            if let Some(m) = self
                .ros
                .next_within(&mut self.js_sub, Duration::from_millis(50))?
            {
                self.take(&m);
            }
        }
        // At rest: homing ends within a tolerance, still moving a little.
        let settle = Instant::now();
        let mut calm = 0;
        let mut fastest: f64 = 0.0;
        while calm < REST_STATES && settle.elapsed() < REST_TIMEOUT {
            if let Some(m) = self
                .ros
                .next_within(&mut self.js_sub, Duration::from_millis(50))?
            {
                self.take(&m);
                let speed = self
                    .actuated
                    .iter()
                    .map(|&k| self.qd[k].abs())
                    .fold(0.0, f64::max);
                fastest = speed;
                calm = if !self.fault && speed < REST_VELOCITY {
                    calm + 1
                } else {
                    0
                };
            }
        }
        let at_rest = calm >= REST_STATES;
        self.report = LinkReport::default();
        if !at_rest {
            self.report.fault("not at rest", || {
                format!(
                    "{:.0} s after homing a joint still moved at {fastest:.1e} rad/s (or m/s), \
                     above {REST_VELOCITY:.0e}: the run starts from there (AMBF's float32 \
                     velocities are quantised near 1e-4 rad/s)",
                    REST_TIMEOUT.as_secs_f64()
                )
            });
        }
        self.first_stamp = None;
        self.drain();
        self.t = 0.0;
        Ok(())
    }

    /// Takes the operating-state messages that arrived (waiting up to `wait` for one).
    fn poll_state(&mut self, wait: Duration) -> Result<(), BridgeError> {
        if let Some(s) = self.ros.next_within(&mut self.os_sub, wait)? {
            self.operating = s;
        }
        while let Some(s) = self.ros.next_within(&mut self.os_sub, Duration::ZERO)? {
            self.operating = s;
        }
        // Keep the state queue from filling meanwhile.
        while let Some(m) = self.ros.next_within(&mut self.js_sub, Duration::ZERO)? {
            self.take(&m);
        }
        Ok(())
    }

    /// Takes every queued state (the newest wins); whether one came.
    fn drain(&mut self) -> bool {
        let mut got = false;
        loop {
            match self.ros.next_within(&mut self.js_sub, Duration::ZERO) {
                Ok(Some(m)) => {
                    self.take(&m);
                    got = true;
                }
                Ok(None) => return got,
                Err(e) => self.report.fault("malformed", || e.to_string()),
            }
        }
    }

    /// Reads one `measured_js`; one that does not fit marks the state missing.
    fn take(&mut self, m: &sensor_msgs::JointState) {
        self.fault = true;
        if !joint_state_fits(
            &self.map,
            &m.name,
            &m.position,
            &m.velocity,
            &mut self.report,
            "the arm lists",
            "",
        ) {
            return;
        }
        let stamp = stamp_seconds(&m.header.stamp);
        let first = *self.first_stamp.get_or_insert(stamp);
        self.t = stamp - first;
        self.map.to_model(&m.position, &mut self.q);
        self.map.to_model(&m.velocity, &mut self.qd);
        self.received_at = Some(Instant::now());
        self.fresh = true;
        self.fault = false;
    }

    /// Leaves the arm holding its last measured position (once).
    fn stop_safely(&mut self) {
        if self.stopped {
            return;
        }
        self.stopped = true;
        let mut hold = crate::crtk::joint_state(self.map.names());
        hold.header.stamp = now_stamp();
        hold.position
            .extend(self.map.gather(&self.q).map(|v| v.unwrap_or(0.0)));
        let _ = self.ros.publish(&self.servo_jp, &hold);
        std::thread::sleep(Duration::from_millis(50));
    }

    /// What the link did so far.
    pub fn link_report(&self) -> &LinkReport {
        &self.report
    }

    /// The arm's joints, in its order.
    pub fn joints(&self) -> &[String] {
        self.map.names()
    }

    fn send(&mut self, tau: &[f64]) -> Result<(), BridgeError> {
        self.cmd.effort.clear();
        self.cmd
            .effort
            .extend(self.map.gather(tau).map(|v| v.unwrap_or(0.0)));
        self.cmd.header.seq = self.cmd.header.seq.wrapping_add(1);
        self.cmd.header.stamp = now_stamp();
        self.ros.publish(&self.servo_jf, &self.cmd)
    }
}

impl Drop for CrtkPlant {
    fn drop(&mut self) {
        self.stop_safely();
    }
}

impl Plant for CrtkPlant {
    fn describe(&self) -> String {
        self.describe.clone()
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn period(&self) -> f64 {
        self.opts.period
    }
    fn latency_steps(&self) -> usize {
        self.opts.latency_steps
    }
    fn max_state_age(&self) -> f64 {
        max_state_age(
            self.opts.max_state_age,
            self.opts.period,
            self.opts.state_timeout,
        )
    }
    fn actuated(&self) -> &[usize] {
        &self.actuated
    }
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError> {
        let freshness = freshness(
            self.received_at,
            self.fresh,
            self.fault,
            self.opts.state_timeout,
            &mut self.report,
        );
        Ok(Measurement {
            t: self.t,
            q: &self.q,
            qd: &self.qd,
            unmeasured: self.map.unmapped(),
            freshness,
        })
    }
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        Ok(self.send(tau)?)
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        if self.ros.interrupted() {
            self.stop_safely();
            return Err(PlantError::Interrupted(format!(
                "Ctrl-C or SIGTERM after {} periods: the arm at {} holds its position \
                 (servo_jp)",
                self.report.cycles, self.opts.namespace
            )));
        }
        let entered = Instant::now();
        self.send(tau)?;
        let mut bridge = entered.elapsed();
        if let (true, Some(at)) = (self.fresh, self.received_at) {
            self.report.state_to_command.record(at.elapsed());
        }
        self.fresh = false;
        self.report.cycles += 1;
        self.deadline
            .wait(Duration::from_secs_f64(self.opts.period));
        let draining = Instant::now();
        if !self.drain() {
            self.report.missed += 1;
        }
        bridge += draining.elapsed();
        self.report.bridge.record(bridge);
        Ok(())
    }
    fn report(&self) -> Option<String> {
        Some(self.report.describe(false, "the arm restarted"))
    }
}
