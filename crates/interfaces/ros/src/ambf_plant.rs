//! A robot in a running AMBF 2.0 (or in `ambf-force serve`), as a [`Plant`]: the root body's
//! `State` in, its `Command` out, joints matched by name.
//!
//! Protocol (docs/stepping.md §2, §7; docs/ros_bridge.md §2):
//! - the root body (`NS ROOT /State`, a RigidBodyState) lists its active joints in AMBF's
//!   order; the command (`NS ROOT /Command`, a RigidBodyCmd) carries TYPE_FORCE efforts in
//!   the same order, with `publish_joint_positions` set (AMBF publishes positions only once a
//!   command asks for them). A closed arm's passive joints are not published: they are the
//!   measurement's `unmeasured` joints, which the loop completes from the closure.
//! - lock-step (`WorldCmd.enable_step_throttling`, `n_skip_steps` = period / 1 ms, one toggle
//!   of `step_clock` per period): AMBF steps once per toggle, then reads the latest command
//!   and publishes the new state; the command computed from state k acts over
//!   (t_{k+1}, t_{k+2}], one period of latency, as the built-in simulator's default.
//!   AMBF takes a body's command into the physics only once that body's own ROS thread has
//!   read it, and that thread runs apart from the World's, which takes the toggle (each
//!   loops at 1 kHz); so the toggle follows the command by `command_read_wait` (2.5 ms).
//!   Sent at once, the command acted a period later whenever the two threads' phases had
//!   it so: for most of a run.
//!   Time is AMBF's step counter × 1 ms, from the first state.
//! - free-running: AMBF steps on its own clock; we command at the control rate and act on
//!   the newest state (time: AMBF's float32 `sim_time`, from the first state).
//! - watchdogs: AMBF zeroes a body's efforts 0.5 s after its last command and releases the
//!   step throttle 0.5 s after the last World command; a command every period keeps both
//!   fed. Our side: a state older than `state_timeout` (default 0.1 s, the AMBF Python
//!   client's watchdog) is missing, and the loop sends the law's safe output.
//! - faults (non-finite values, another joint list, fewer positions than names, AMBF's step
//!   counter going back) make the measurement missing or are noted; they are counted and
//!   the first of each kind is kept for the run's report.
//! - Ctrl-C or drop: zero efforts are sent and the throttle is released.
use crate::error::BridgeError;
use crate::link::{freshness, joint_state_fits, max_state_age, Deadline, LinkReport};
use crate::node::Ros;
use crate::{ambf_msgs, std_msgs, topics};
use ambf_algorithms::LoopData;
use ambf_control::{VelocityFilter, VelocityFilterState};
use ambf_model::{JointMap, Model};
use ambf_simulation::{Measurement, Plant, PlantError, Vec3};
use roslibrust::ros1::{Publisher, Subscriber};
use std::time::{Duration, Instant};

/// How long after advertising the reset publisher the first reset is sent (a subscriber
/// connected up to 0.45 s late in a debug build here; what is sent before is lost).
const RESET_CONNECT: Duration = Duration::from_secs(1);

/// AMBF's fixed physics step (s) when run with `-t true -p 1000`.
pub const AMBF_PHYSICS_STEP: f64 = 1e-3;

/// Lock-step: how long a command is given to be read before the toggle. AMBF takes a body's
/// command off the ROS queue in that body's own thread (`RosComBase::run_publishers`, a
/// loop at 1 kHz), apart from the World's thread, which takes the toggle; a command that the
/// body's thread has not read when the physics runs acts a step later. Two of its loops.
pub const COMMAND_READ_WAIT: Duration = Duration::from_micros(2500);

/// How to drive AMBF.
#[derive(Clone, Debug)]
pub struct AmbfOptions {
    /// The namespace of the robot's topics (default: the model's, e.g. `/ambf/env/mtm/`).
    pub namespace: Option<String>,
    /// The namespace of AMBF's World topics.
    pub world_namespace: String,
    /// Lock-step: one AMBF step per control period, clocked by us.
    pub lockstep: bool,
    /// The control period (s); in lock-step a whole number of AMBF's 1 ms steps.
    pub period: f64,
    /// What the law sees of AMBF's backward-difference joint velocities.
    pub velocity_filter: VelocityFilter,
    /// A state older than this is missing (AMBF's Python client: 0.1 s).
    pub state_timeout: Duration,
    /// The oldest state (s) the law acts on (default: 10 periods; free-running states
    /// arrive with the jitter of two schedulers).
    pub max_state_age: Option<f64>,
    /// How long to wait for AMBF at start.
    pub connect_timeout: Duration,
    /// Reset AMBF's world (every body to its ADF pose) before the run (lock-step only).
    pub reset: bool,
    /// The command latency the loop compensates (control periods; default 1, lock-step's:
    /// a free-running link that was measured to be slower says so here).
    pub latency_steps: usize,
    /// Lock-step: the time between a command and the toggle that must act on it
    /// (default [`COMMAND_READ_WAIT`]).
    pub command_read_wait: Duration,
}

impl Default for AmbfOptions {
    fn default() -> Self {
        AmbfOptions {
            namespace: None,
            world_namespace: topics::DEFAULT_NAMESPACE.to_string(),
            lockstep: false,
            period: AMBF_PHYSICS_STEP,
            velocity_filter: VelocityFilter::Raw,
            state_timeout: Duration::from_millis(100),
            max_state_age: None,
            connect_timeout: Duration::from_secs(10),
            reset: false,
            latency_steps: 1,
            command_read_wait: COMMAND_READ_WAIT,
        }
    }
}

/// The gravity check between the law's model and what the plant applies. AMBF applies the
/// robot file's `gravity` when it has one (the shipped files set it to zero) and the world's
/// (−9.81 z by default) otherwise; the topics do not tell which. `file_gravity` is the
/// model file's (as loaded: −9.81 z without the key), `declared` what the user says the plant
/// applies (`--plant-gravity`). Returns a warning, or an error when a declared value differs.
pub fn check_gravity(
    law: Vec3,
    file_gravity: Vec3,
    declared: Option<Vec3>,
) -> Result<Option<String>, String> {
    let fmt = |g: Vec3| format!("({}, {}, {})", g.x, g.y, g.z);
    let close = |a: Vec3, b: Vec3| (a - b).norm() <= 1e-9 * (1.0 + a.norm());
    match declared {
        Some(p) if !close(p, law) => Err(format!(
            "the controller's model uses gravity {} m/s² but the plant applies {} \
             (--plant-gravity): the law would fight gravity it does not model; set the \
             scenario's `gravity` to the plant's",
            fmt(law),
            fmt(p)
        )),
        Some(_) => Ok(None),
        None if !close(file_gravity, law) => Ok(Some(format!(
            "the controller's model uses gravity {} m/s², but AMBF applies the robot file's {}: \
             run AMBF on a copy of the file without its `gravity` line (AMBF's world gravity \
             then applies), or declare the plant's gravity with --plant-gravity",
            fmt(law),
            fmt(file_gravity)
        ))),
        None => Ok(None),
    }
}

/// A robot in AMBF over ROS 1.
pub struct AmbfPlant {
    ros: Ros,
    model: Model,
    opts: AmbfOptions,
    describe: String,
    state_topic: String,
    state_sub: Subscriber<ambf_msgs::RigidBodyState>,
    command: Publisher<ambf_msgs::RigidBodyCmd>,
    world: Publisher<ambf_msgs::WorldCmd>,
    reset: Publisher<std_msgs::Empty>,
    map: JointMap,
    actuated: Vec<usize>,
    cmd: ambf_msgs::RigidBodyCmd,
    world_cmd: ambf_msgs::WorldCmd,
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    t_prev: f64,
    first: Option<(u32, f64)>,
    sim_step: Option<u32>,
    /// AMBF's step counter of the newest message, complete or not.
    seen_step: Option<u32>,
    sim_time: f64,
    received_at: Option<Instant>,
    fresh: bool,
    fault: bool,
    filter: VelocityFilterState,
    deadline: Deadline,
    report: LinkReport,
    stopped: bool,
    /// Whether a period has been stepped since the start (a hold before the first step may
    /// still restart the robot at its reset pose).
    stepped: bool,
    /// When the publishers were advertised.
    advertised: Instant,
    /// How long the last lock-step state took to decode into model order.
    last_take: Duration,
}

impl AmbfPlant {
    /// Connects to the robot of `model` in AMBF: subscribes its root body's state, checks
    /// that AMBF lists the model's joints, asks AMBF to publish the joint positions, engages
    /// lock-step (and resets the world) when asked, and waits for a first complete state.
    pub fn connect(ros: Ros, model: Model, opts: AmbfOptions) -> Result<AmbfPlant, BridgeError> {
        if model.ambf_root.is_empty() {
            return Err(BridgeError::Invalid(format!(
                "{}: the model has no AMBF root body (a static body with joints), so AMBF \
                 publishes no joints for it",
                model.source.display()
            )));
        }
        let steps_per_period = opts.period / AMBF_PHYSICS_STEP;
        if !(opts.period.is_finite() && opts.period > 0.0)
            || (opts.lockstep && (steps_per_period.round() - steps_per_period).abs() > 1e-9)
            || (opts.lockstep && !(1.0..=255.0).contains(&steps_per_period.round()))
        {
            return Err(BridgeError::Invalid(format!(
                "the control period {} s is not a whole number (1 to 255) of AMBF's 1 ms \
                 steps, as lock-step needs",
                opts.period
            )));
        }
        if !(1..=ambf_simulation::MAX_LATENCY_STEPS).contains(&opts.latency_steps) {
            return Err(BridgeError::Invalid(format!(
                "the latency of {} periods must be 1 to {} (AMBF acts on a command one step \
                 after its state at the earliest)",
                opts.latency_steps,
                ambf_simulation::MAX_LATENCY_STEPS
            )));
        }
        let namespace = opts.namespace.clone().unwrap_or_else(|| {
            if model.namespace.is_empty() {
                topics::DEFAULT_NAMESPACE.to_string()
            } else {
                model.namespace.clone()
            }
        });
        let state_topic = topics::state(&namespace, &model.ambf_root);
        let command_topic = topics::command(&namespace, &model.ambf_root);
        let world_topic = topics::command(&opts.world_namespace, "World");
        let reset_topic = format!("{world_topic}/Reset");
        let advertised = Instant::now();
        let mut state_sub = ros.subscribe::<ambf_msgs::RigidBodyState>(&state_topic, 100)?;
        let command = ros.advertise::<ambf_msgs::RigidBodyCmd>(&command_topic, 10, false)?;
        let world = ros.advertise::<ambf_msgs::WorldCmd>(&world_topic, 10, false)?;
        let reset = ros.advertise::<std_msgs::Empty>(&reset_topic, 1, false)?;

        let no_state = || {
            BridgeError::Timeout(format!(
                "no message on {state_topic} within {:.0} s: is AMBF (or `ambf-force \
                     serve`) running {} under the namespace {namespace}?",
                opts.connect_timeout.as_secs_f64(),
                model.source.display()
            ))
        };
        let mut first = ros
            .next_within(&mut state_sub, opts.connect_timeout)?
            .ok_or_else(no_state)?;
        // AMBF fills in the joint names only every so many writes, or once a command asks
        // for them: ask (with no joint command) until they come.
        let asked = Instant::now();
        let ask = ambf_msgs::RigidBodyCmd {
            publish_joint_names: true,
            publish_joint_positions: true,
            ..Default::default()
        };
        while first.joint_names.is_empty() {
            if asked.elapsed() > opts.connect_timeout {
                return Err(BridgeError::Timeout(format!(
                    "{state_topic} publishes no joint names (asked for them on \
                     {command_topic} for {:.0} s)",
                    opts.connect_timeout.as_secs_f64()
                )));
            }
            ros.publish(&command, &ask)?;
            if let Some(m) = ros.next_within(&mut state_sub, Duration::from_millis(50))? {
                first = m;
            }
        }
        let passive = if model.loops.is_empty() {
            Vec::new()
        } else {
            LoopData::new(&model).passive
        };
        let required: Vec<usize> = (0..model.nv).filter(|k| !passive.contains(k)).collect();
        let map = JointMap::new(&model, &first.joint_names, &required).map_err(|e| {
            BridgeError::Mismatch(format!(
                "{state_topic} lists the joints [{}]: {e} of {} (is AMBF running another file?)",
                first.joint_names.join(", "),
                model.source.display()
            ))
        })?;
        let actuated: Vec<usize> = map.slots().iter().flatten().copied().collect();
        // AMBF connects to our command and World publishers now.
        ros.settle(advertised);
        let cmd = ambf_msgs::RigidBodyCmd {
            cartesian_cmd_type: ambf_msgs::RigidBodyCmd::TYPE_FORCE,
            joint_cmds_types: vec![ambf_msgs::RigidBodyCmd::TYPE_FORCE; map.len()],
            joint_cmds: vec![0.0; map.len()],
            publish_joint_names: true,
            publish_joint_positions: true,
            ..Default::default()
        };
        let n = model.nv;
        let mode = if opts.lockstep {
            format!("lock-step, {} ms per period", steps_per_period.round())
        } else {
            format!("free-running, commanded every {} ms", opts.period * 1e3)
        };
        let describe = format!(
            "AMBF at {} ({mode}; joint velocities: {})",
            state_topic.trim_end_matches("/State"),
            opts.velocity_filter
        );
        let mut plant = AmbfPlant {
            filter: VelocityFilterState::new(opts.velocity_filter, n),
            ros,
            model,
            describe,
            state_topic,
            state_sub,
            command,
            world,
            reset,
            map,
            actuated,
            cmd,
            world_cmd: ambf_msgs::WorldCmd {
                enable_step_throttling: opts.lockstep,
                n_skip_steps: steps_per_period.round() as u8,
                step_clock: false,
            },
            q: vec![0.0; n],
            qd: vec![0.0; n],
            t: 0.0,
            t_prev: 0.0,
            first: None,
            sim_step: None,
            seen_step: None,
            sim_time: 0.0,
            received_at: None,
            fresh: false,
            fault: true,
            deadline: Deadline::default(),
            report: LinkReport::default(),
            stopped: false,
            stepped: false,
            advertised,
            last_take: Duration::ZERO,
            opts,
        };
        plant.start()?;
        Ok(plant)
    }

    /// Asks for positions, engages lock-step (resets), and waits for a complete state.
    fn start(&mut self) -> Result<(), BridgeError> {
        self.ros.publish(&self.command, &self.cmd)?;
        let timeout = self.opts.connect_timeout;
        if self.opts.lockstep {
            self.engage_throttle(timeout)?;
            if self.opts.reset {
                // A reset's effect cannot be confirmed from the state (the reset pose is
                // AMBF's to know): give AMBF a second from our advertising to connect to the
                // reset publisher, then reset three times, one step apart (the second and
                // third clear the velocity estimate's cache, docs/ros_bridge.md §2; the third
                // also lands if the first was lost).
                std::thread::sleep(RESET_CONNECT.saturating_sub(self.advertised.elapsed()));
                for _ in 0..3 {
                    self.ros.publish(&self.reset, &std_msgs::Empty {})?;
                    std::thread::sleep(Duration::from_millis(20));
                    self.clock_and_wait(timeout)?;
                }
            }
        }
        let start = Instant::now();
        while self.fault {
            if start.elapsed() > timeout {
                return Err(BridgeError::Timeout(format!(
                    "{} sent no complete joint state within {:.0} s{}",
                    self.state_topic,
                    timeout.as_secs_f64(),
                    self.first_fault()
                )));
            }
            // Until AMBF publishes positions, ask again (a message sent while the
            // connection was still being made is lost).
            self.ros.publish(&self.command, &self.cmd)?;
            if self.opts.lockstep {
                self.clock_and_wait(Duration::from_millis(500))?;
            } else {
                if let Some(m) = self
                    .ros
                    .next_within(&mut self.state_sub, Duration::from_millis(50))?
                {
                    self.take(&m);
                }
            }
        }
        self.report = LinkReport::default();
        self.restart_clock();
        Ok(())
    }

    /// The run's time starts at the current state.
    fn restart_clock(&mut self) {
        if let Some(step) = self.sim_step {
            self.first = Some((step, self.sim_time));
        }
        self.t = 0.0;
        self.t_prev = 0.0;
    }

    /// Engages AMBF's step throttle and checks that it works: one toggle of the clock must
    /// advance AMBF's step counter by exactly `n_skip_steps`, and the counter must then stand
    /// still. A World command sent before AMBF had connected is lost: it is sent again.
    fn engage_throttle(&mut self, timeout: Duration) -> Result<(), BridgeError> {
        let start = Instant::now();
        let n = u32::from(self.world_cmd.n_skip_steps);
        loop {
            self.ros.publish(&self.world, &self.world_cmd)?;
            // Engaging lets AMBF finish the steps it was making (up to n_skip_steps).
            std::thread::sleep(Duration::from_millis(60));
            let before = self.drain_latest()?;
            let toggled = self.clock_and_wait(Duration::from_millis(500))?;
            let after = self.seen_step;
            std::thread::sleep(Duration::from_millis(60));
            let standing = self.drain_latest()?;
            let works = toggled
                && before.is_some()
                && after == before.map(|b| b.wrapping_add(n))
                && standing == after;
            if works {
                return Ok(());
            }
            if start.elapsed() > timeout || self.ros.interrupted() {
                return Err(BridgeError::Timeout(format!(
                    "AMBF does not step in lock-step after {}World/Command engaged its step \
                     throttling (one toggle took its step counter from {before:?} to \
                     {after:?}, then {standing:?}; expected +{n} and no more): is AMBF's \
                     World under that namespace?",
                    self.opts.world_namespace
                )));
            }
        }
    }

    /// Takes every queued state; AMBF's step counter of the newest.
    fn drain_latest(&mut self) -> Result<Option<u32>, BridgeError> {
        while let Some(m) = self.ros.next_within(&mut self.state_sub, Duration::ZERO)? {
            if Some(m.sim_step) != self.seen_step {
                self.take(&m);
            }
        }
        Ok(self.seen_step)
    }

    fn first_fault(&self) -> String {
        self.report
            .faults
            .first()
            .map(|(m, _)| format!(" ({m})"))
            .unwrap_or_default()
    }

    /// Lock-step: toggles AMBF's step clock and waits for the state of the new step.
    fn clock_and_wait(&mut self, timeout: Duration) -> Result<bool, BridgeError> {
        // States already queued (AMBF republishes the last one while it waits, and engaging
        // the throttle may have run steps) are older than the one this toggle makes.
        self.drain_latest()?;
        self.world_cmd.step_clock = !self.world_cmd.step_clock;
        self.ros.publish(&self.world, &self.world_cmd)?;
        let sent = Instant::now();
        let before = self.seen_step;
        loop {
            let left = timeout.saturating_sub(sent.elapsed());
            let Some(m) = self.ros.next_within(&mut self.state_sub, left)? else {
                return Ok(false);
            };
            let newer = match before {
                None => true,
                Some(b) => m.sim_step != b,
            };
            if newer {
                let arrived = Instant::now();
                self.take(&m);
                self.report.round_trip.record(arrived - sent);
                self.last_take = arrived.elapsed();
                return Ok(true);
            }
        }
    }

    /// Reads one state message; a message that does not fit marks the state missing.
    fn take(&mut self, m: &ambf_msgs::RigidBodyState) {
        self.seen_step = Some(m.sim_step);
        self.fault = true;
        if !joint_state_fits(
            &self.map,
            &m.joint_names,
            &m.joint_positions,
            &m.joint_velocities,
            &mut self.report,
            "AMBF lists",
            " (AMBF restarted with another file?)",
        ) {
            return;
        }
        if let Some(prev) = self.sim_step {
            if m.sim_step < prev {
                self.report.restarts += 1;
                self.report.fault("restart", || {
                    format!(
                        "AMBF's step counter went back from {prev} to {}",
                        m.sim_step
                    )
                });
                self.filter.reset();
                self.first = None;
            }
        }
        let (step0, time0) = *self
            .first
            .get_or_insert((m.sim_step, f64::from(m.sim_time)));
        self.t_prev = self.t;
        self.t = if self.opts.lockstep {
            f64::from(m.sim_step.wrapping_sub(step0)) * AMBF_PHYSICS_STEP
        } else {
            f64::from(m.sim_time) - time0
        };
        self.sim_step = Some(m.sim_step);
        self.sim_time = f64::from(m.sim_time);
        self.map.to_model(&m.joint_positions, &mut self.q);
        self.map.to_model(&m.joint_velocities, &mut self.qd);
        self.filter.apply(&mut self.qd, self.t - self.t_prev);
        self.received_at = Some(Instant::now());
        self.fresh = true;
        self.fault = false;
    }

    /// Sends zero efforts and releases the step throttle (once).
    fn stop_safely(&mut self) {
        if self.stopped {
            return;
        }
        self.stopped = true;
        self.cmd.joint_cmds.iter_mut().for_each(|c| *c = 0.0);
        let _ = self.ros.publish(&self.command, &self.cmd);
        if self.opts.lockstep {
            self.world_cmd.enable_step_throttling = false;
            let _ = self.ros.publish(&self.world, &self.world_cmd);
        }
        // Let the network task write them before the node goes away.
        std::thread::sleep(Duration::from_millis(50));
    }

    /// What the link did so far.
    pub fn link_report(&self) -> &LinkReport {
        &self.report
    }

    /// The AMBF joint order the run uses (AMBF's names).
    pub fn ambf_joints(&self) -> &[String] {
        self.map.names()
    }
}

impl Drop for AmbfPlant {
    fn drop(&mut self) {
        self.stop_safely();
    }
}

impl Plant for AmbfPlant {
    fn describe(&self) -> String {
        self.describe.clone()
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn period(&self) -> f64 {
        self.opts.period
    }
    /// AMBF applies a command from the physics step after the state it was computed from
    /// (docs/ros_bridge.md, "Time and latency": one period in lock-step; free-running, at
    /// least one): `AmbfOptions::latency_steps`, 1 by default.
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
        self.fill_command(tau);
        self.ros.publish(&self.command, &self.cmd)?;
        if self.opts.lockstep && self.opts.reset && !self.stepped {
            // AMBF acts on a command from the step after it read it: one step to read `tau`,
            // then a reset, so that the robot starts from its ADF pose at rest with `tau`
            // acting from the first step, as a robot that has been receiving it. (Not once
            // the robot has been driven, e.g. to the scenario's initial state.)
            let timeout = self.opts.connect_timeout;
            // Give AMBF's body thread time to read it (start-up: more than in the loop).
            std::thread::sleep(self.opts.command_read_wait.max(Duration::from_millis(10)));
            self.clock_and_wait(timeout)?;
            self.ros.publish(&self.reset, &std_msgs::Empty {})?;
            std::thread::sleep(Duration::from_millis(20));
            self.clock_and_wait(timeout)?;
            self.restart_clock();
        }
        Ok(())
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        if self.ros.interrupted() {
            self.stop_safely();
            return Err(PlantError::Interrupted(format!(
                "Ctrl-C or SIGTERM after {} periods: zero efforts sent to AMBF{}",
                self.report.cycles,
                if self.opts.lockstep {
                    ", step throttling released"
                } else {
                    ""
                }
            )));
        }
        let entered = Instant::now();
        self.fill_command(tau);
        self.ros.publish(&self.command, &self.cmd)?;
        let mut bridge = entered.elapsed();
        self.stepped = true;
        if let (true, Some(at)) = (self.fresh, self.received_at) {
            self.report.state_to_command.record(at.elapsed());
        }
        self.fresh = false;
        self.report.cycles += 1;
        if self.opts.lockstep {
            // AMBF's body thread must have read the command when the toggle's step runs.
            std::thread::sleep(self.opts.command_read_wait);
            if self.clock_and_wait(self.opts.state_timeout)? {
                bridge += self.last_take;
            } else {
                self.report.missed += 1;
            }
        } else {
            self.deadline
                .wait(Duration::from_secs_f64(self.opts.period));
            let mut got = false;
            let draining = Instant::now();
            while let Some(m) = self.ros.next_within(&mut self.state_sub, Duration::ZERO)? {
                self.take(&m);
                got = true;
            }
            bridge += draining.elapsed();
            if !got {
                self.report.missed += 1;
            }
        }
        self.report.bridge.record(bridge);
        Ok(())
    }
    fn report(&self) -> Option<String> {
        Some(
            self.report
                .describe(self.opts.lockstep, "AMBF restarted or reset"),
        )
    }
}

impl AmbfPlant {
    fn fill_command(&mut self, tau: &[f64]) {
        for (c, v) in self.cmd.joint_cmds.iter_mut().zip(self.map.gather(tau)) {
            *c = v.unwrap_or(0.0) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_check_warns_refuses_and_accepts() {
        let down = Vec3::new(0.0, 0.0, -9.81);
        let none = Vec3::zeros();
        // The shipped file sets zero, the scenario −9.81: AMBF would apply zero.
        let w = check_gravity(down, none, None).unwrap().expect("a warning");
        assert!(w.contains("without its `gravity` line"), "{w}");
        assert_eq!(check_gravity(down, down, None), Ok(None));
        // Declared: it must agree with the law's model.
        assert_eq!(check_gravity(down, none, Some(down)), Ok(None));
        let e = check_gravity(down, none, Some(none)).unwrap_err();
        assert!(
            e.contains("(0, 0, 0)") && e.contains("(0, 0, -9.81)"),
            "{e}"
        );
    }
}
