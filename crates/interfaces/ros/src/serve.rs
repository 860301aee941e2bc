//! `ambf-force serve MODEL`: the built-in simulator behind AMBF 2.0's topics, messages,
//! rates, World commands and watchdogs, so that a client written for AMBF (its Python
//! client, `run --plant ambf`) drives it unchanged.
//!
//! What is served (docs/stepping.md §2, §7; docs/ros_bridge.md §3; AMBF's `WorldRosCom::sub_cb`,
//! `World::increment_sim_step`):
//! - `NS ROOT /State` (RigidBodyState): the root's active joints in AMBF's order, joint
//!   positions, velocities as AMBF reports them (the float32 backward difference
//!   (q_k − q_{k−1}) / dt of the positions) and zero efforts (AMBF reports efforts only with
//!   `enable feedback`). Names are always published; positions, velocities and efforts once
//!   a command has set `publish_joint_positions` (it sticks), as in AMBF. Published at
//!   `idle_rate` (50 Hz) until the first command, then every step (1 kHz) while commanded,
//!   and after every lock-step batch.
//! - `NS ROOT /Command` (RigidBodyCmd): TYPE_FORCE joint efforts in the same order. The
//!   command read after step k acts during step k + 1 (AMBF reads commands after each step).
//!   Extra entries are ignored, missing ones are zero; other command types and non-finite
//!   efforts are refused (counted). The watchdog: 0.5 s after the last command, the efforts
//!   go to zero and the rate back to idle.
//! - `NS BODY /State` for every other non-passive body: its pose (the body frame), Bullet's
//!   twist (COM linear velocity, angular velocity, world axes), mass and `pInertia` (no
//!   joints: the root reports them); the root's State carries its pose too.
//! - `/ambf/env/World/State` (WorldState), `/ambf/env/World/Command` (WorldCmd): with
//!   `enable_step_throttling` the physics waits; a `step_clock` different from the previous
//!   message's releases `n_skip_steps` steps (0 never blocks); 0.5 s without a World command
//!   releases the throttle. Unlike AMBF, a toggle from a client that commands every step
//!   waits up to 5 ms for that step's command when the toggle overtook it (the two travel on
//!   different connections), so that lock-step is deterministic.
//!   `/ambf/env/World/Command/Reset` (Empty) puts the robot back at
//!   its initial state before the next step (the velocity estimate's cache is kept, as AMBF
//!   keeps it).
//! - Free-running (no throttle): one step per `dt` of wall-clock time.
use crate::error::BridgeError;
use crate::node::Ros;
use crate::{ambf_msgs, geometry_msgs, std_msgs, topics};
use ambf_model::{JointMap, Model};
use ambf_simulation::{SimOptions, Simulator};
use roslibrust::codegen::Time;
use std::fmt;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// How long a lock-step toggle waits for the command of its step from a client that has
/// been commanding every step.
const COMMAND_WAIT: Duration = Duration::from_millis(5);

/// How to serve.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The robot's namespace (default: the model's, e.g. `/ambf/env/mtm/`).
    pub namespace: Option<String>,
    /// The namespace of the World topics.
    pub world_namespace: String,
    /// The simulator (its `latency_steps` is replaced by 0: the protocol itself delays a
    /// command by one step, as AMBF does).
    pub sim: SimOptions,
    /// The initial (and reset) joint positions, model order (default: q = 0 clamped into the
    /// limits, loops closed).
    pub q0: Option<Vec<f64>>,
    /// State rate before the first command and after a watchdog trip (Hz).
    pub idle_rate: f64,
    /// The command watchdog (AMBF: 0.5 s) and the World watchdog.
    pub watchdog: Duration,
    /// Stop after this much wall-clock time (default: until Ctrl-C).
    pub duration: Option<Duration>,
    /// What the robot touches (a scenario's `obstacles`): its contact forces act in the
    /// simulation and are not published, as in AMBF.
    pub obstacles: Vec<ambf_simulation::Obstacle>,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            namespace: None,
            world_namespace: topics::DEFAULT_NAMESPACE.to_string(),
            sim: SimOptions::default(),
            q0: None,
            idle_rate: 50.0,
            watchdog: Duration::from_millis(500),
            duration: None,
            obstacles: Vec::new(),
        }
    }
}

/// What a serve session did.
#[derive(Clone, Debug, Default)]
pub struct ServeReport {
    /// Physics steps.
    pub steps: u64,
    /// Body commands accepted.
    pub commands: u64,
    /// Body commands refused (non-finite, or not TYPE_FORCE).
    pub refused: u64,
    /// Step-clock toggles that released steps.
    pub toggles: u64,
    /// World resets.
    pub resets: u64,
    /// Command-watchdog trips (efforts zeroed).
    pub watchdog_trips: u64,
    /// World-watchdog trips (throttle released).
    pub world_watchdog_trips: u64,
    /// States published.
    pub states: u64,
    /// Simulator failures (the robot was reset to its initial state).
    pub diverged: u64,
    /// Messages that did not decode (or were dropped from a full queue), per topic kind.
    pub malformed: u64,
    /// Lock-step toggles of a client that commands every step whose command did not come
    /// within 5 ms of the toggle (its step used the command before).
    pub late_commands: u64,
}

impl fmt::Display for ServeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} steps, {} states published, {} commands ({} refused), {} clock toggles, \
             {} resets, {} command-watchdog and {} World-watchdog trips, {} divergences, \
             {} malformed messages, {} lock-step toggles without a new command",
            self.steps,
            self.states,
            self.commands,
            self.refused,
            self.toggles,
            self.resets,
            self.watchdog_trips,
            self.world_watchdog_trips,
            self.diverged,
            self.malformed,
            self.late_commands
        )
    }
}

/// A non-root body's State: its pose, COM twist, mass and principal inertia (AMBF publishes
/// one per non-passive body; the joints are the root's).
struct BodyState {
    /// Index into the model's bodies.
    frame: usize,
    msg: ambf_msgs::RigidBodyState,
}

/// The served robot: the simulator and the protocol state around it.
struct Served {
    sim: Simulator,
    map: JointMap,
    q0: Vec<f64>,
    /// Efforts acting during the next step (model order).
    applied: Vec<f64>,
    /// The latest command's efforts (model order), read after each step.
    latest: Vec<f64>,
    q_prev: Vec<f64>,
    publish_positions: bool,
    commanded: bool,
    last_command: Instant,
    throttle: bool,
    step_sim: bool,
    skip: u32,
    skip_count: u32,
    prev_clock: bool,
    last_world: Instant,
    reset_pending: bool,
    /// Commands received since the last released lock-step batch.
    fresh_commands: u64,
    /// Whether the client sent a command before each of the last toggles (then a toggle
    /// waits briefly for its command).
    per_step_client: bool,
    sim_step: u32,
    state: ambf_msgs::RigidBodyState,
    /// The root body's index into the model's bodies.
    root_frame: Option<usize>,
    bodies: Vec<BodyState>,
    data: ambf_algorithms::Data,
    world_state: ambf_msgs::WorldState,
    started: Instant,
    report: ServeReport,
}

impl Served {
    fn new(model: Model, opts: &ServeOptions) -> Result<Served, BridgeError> {
        let map = JointMap::ambf(&model).map_err(|e| {
            BridgeError::Mismatch(format!("AMBF's active joints of the model: {e}"))
        })?;
        if model.ambf_root.is_empty() {
            return Err(BridgeError::Invalid(format!(
                "{}: the model has no AMBF root body (a static body with joints) to serve",
                model.source.display()
            )));
        }
        let n = model.nv;
        let q0 = opts.q0.clone().unwrap_or_else(|| model.neutral());
        if q0.len() != n {
            return Err(BridgeError::Invalid(format!(
                "the initial state has {} joints, the model {n}",
                q0.len()
            )));
        }
        let mut sim_opts = opts.sim;
        sim_opts.latency_steps = 0;
        sim_opts.check()?;
        let root = model.ambf_root.clone();
        let root_frame = model.bodies.iter().position(|b| b.name == root);
        let bodies = model
            .bodies
            .iter()
            .enumerate()
            .filter(|(k, b)| !b.passive && Some(*k) != root_frame)
            .map(|(k, b)| BodyState {
                frame: k,
                msg: ambf_msgs::RigidBodyState {
                    name: std_msgs::String {
                        data: b.name.clone(),
                    },
                    mass: b.mass as f32,
                    pInertia: principal_inertia(&b.inertia),
                    ..Default::default()
                },
            })
            .collect();
        let data = ambf_algorithms::Data::new(&model);
        let mut sim = Simulator::new(model, sim_opts);
        sim.reset(&q0, &vec![0.0; n])?;
        for o in &opts.obstacles {
            sim.add_obstacle(o.clone())?;
        }
        // The reset closes the loops: serve the closed configuration.
        let q0 = sim.q().to_vec();
        let now = Instant::now();
        let m = map.len();
        Ok(Served {
            state: ambf_msgs::RigidBodyState {
                name: std_msgs::String { data: root },
                joint_names: map.names().to_vec(),
                joint_positions: Vec::with_capacity(m),
                joint_velocities: Vec::with_capacity(m),
                joint_efforts: Vec::with_capacity(m),
                ..Default::default()
            },
            world_state: ambf_msgs::WorldState::default(),
            root_frame,
            bodies,
            data,
            map,
            q_prev: q0.clone(),
            q0,
            sim,
            applied: vec![0.0; n],
            latest: vec![0.0; n],
            publish_positions: false,
            commanded: false,
            last_command: now,
            throttle: false,
            step_sim: true,
            skip: 0,
            skip_count: 0,
            prev_clock: false,
            last_world: now,
            reset_pending: false,
            fresh_commands: 0,
            per_step_client: false,
            sim_step: 0,
            started: now,
            report: ServeReport::default(),
        })
    }

    /// A body command: efforts in AMBF's order.
    fn on_command(&mut self, c: &ambf_msgs::RigidBodyCmd) {
        let force = |k: usize| {
            c.joint_cmds_types
                .get(k)
                .is_none_or(|t| *t == ambf_msgs::RigidBodyCmd::TYPE_FORCE)
        };
        let n = self.map.len().min(c.joint_cmds.len());
        if (0..n).any(|k| !c.joint_cmds[k].is_finite() || !force(k)) {
            self.report.refused += 1;
            return;
        }
        self.latest.iter_mut().for_each(|x| *x = 0.0);
        self.map.to_model(&c.joint_cmds[..n], &mut self.latest);
        self.publish_positions |= c.publish_joint_positions;
        self.commanded = true;
        self.last_command = Instant::now();
        self.report.commands += 1;
        self.fresh_commands += 1;
    }

    /// A World command (AMBF's `WorldRosCom::sub_cb`).
    fn on_world(&mut self, w: &ambf_msgs::WorldCmd) {
        self.last_world = Instant::now();
        self.skip = u32::from(w.n_skip_steps);
        // n_skip_steps = 0 never blocks (AMBF's counter never reaches it).
        self.throttle = w.enable_step_throttling && w.n_skip_steps > 0;
        if self.throttle {
            if !self.step_sim {
                self.step_sim = w.step_clock != self.prev_clock;
                if self.step_sim {
                    self.report.toggles += 1;
                }
            }
        } else {
            self.step_sim = true;
        }
        self.prev_clock = w.step_clock;
    }

    /// One physics step, then the command read after it (AMBF's order).
    fn physics_step(&mut self) {
        if self.reset_pending {
            self.reset_pending = false;
            self.report.resets += 1;
            let zeros = vec![0.0; self.q0.len()];
            // q0 was accepted at start; a failure here leaves the state as it is. The
            // command is kept (AMBF's ROS plugin re-applies the latest after every step).
            let _ = self.sim.reset(&self.q0, &zeros);
        }
        self.q_prev.copy_from_slice(self.sim.q());
        if self.sim.step(&self.applied).is_err() {
            self.report.diverged += 1;
            let zeros = vec![0.0; self.q0.len()];
            let _ = self.sim.reset(&self.q0, &zeros);
        }
        self.sim_step = self.sim_step.wrapping_add(1);
        self.report.steps += 1;
        self.applied.copy_from_slice(&self.latest);
        // World::increment_sim_step: a throttled world stops after n_skip_steps.
        if self.throttle {
            self.skip_count += 1;
            if self.skip_count == self.skip {
                self.step_sim = false;
                self.skip_count = 0;
            }
        }
    }

    /// Whether the physics may step now (lock-step: released by the clock).
    fn may_step(&self) -> bool {
        !self.throttle || self.step_sim
    }

    /// The watchdogs: efforts to zero after `timeout` without a command; the throttle
    /// released after `timeout` without a World command.
    fn watchdogs(&mut self, timeout: Duration) {
        if self.commanded && self.last_command.elapsed() > timeout {
            self.commanded = false;
            self.latest.iter_mut().for_each(|x| *x = 0.0);
            self.report.watchdog_trips += 1;
        }
        if self.throttle && self.last_world.elapsed() > timeout {
            self.throttle = false;
            self.step_sim = true;
            self.report.world_watchdog_trips += 1;
        }
    }

    fn fill_state(&mut self) {
        let dt = self.sim.options().dt;
        let t = self.sim.t();
        let wall = self.started.elapsed().as_secs_f64();
        let stamp = crate::link::now_stamp();
        let s = &mut self.state;
        s.header.seq = s.header.seq.wrapping_add(1);
        s.header.stamp = stamp.clone();
        s.sim_step = self.sim_step;
        s.sim_time = t as f32;
        s.wall_time = wall as f32;
        s.joint_positions.clear();
        s.joint_velocities.clear();
        s.joint_efforts.clear();
        if self.publish_positions {
            let q = self.sim.q();
            for slot in self.map.slots() {
                let (p, v) = match slot {
                    Some(k) => (q[*k], (q[*k] - self.q_prev[*k]) / dt),
                    None => (0.0, 0.0),
                };
                s.joint_positions.push(p as f32);
                s.joint_velocities.push(v as f32);
                s.joint_efforts.push(0.0);
            }
        }
        self.fill_bodies(t as f32, wall as f32, &stamp);
        let w = &mut self.world_state;
        w.header.seq = w.header.seq.wrapping_add(1);
        w.header.stamp = stamp;
        w.sim_step = self.sim_step;
        w.sim_time = t as f32;
        w.wall_time = wall as f32;
        w.dynamic_loop_freq = (1.0 / dt) as u64;
    }
}

impl Served {
    /// Every body's pose (the body (mesh) frame in the world) and Bullet's twist (the COM's
    /// linear velocity and the angular velocity, world axes), the root's included.
    fn fill_bodies(&mut self, t: f32, wall: f32, stamp: &Time) {
        let model = self.sim.model();
        if ambf_algorithms::forward_kinematics_velocity(
            model,
            &mut self.data,
            self.sim.q(),
            self.sim.qd(),
        )
        .is_err()
        {
            return;
        }
        let (data, sim_step) = (&self.data, self.sim_step);
        let fill = |frame: usize, m: &mut ambf_msgs::RigidBodyState| {
            let b = &model.bodies[frame];
            let o = data.o_m_i[b.link];
            let pose = o * b.body_placement;
            let q = nalgebra::UnitQuaternion::from_matrix(&pose.rot);
            m.pose.position = geometry_msgs::Point {
                x: pose.trans.x,
                y: pose.trans.y,
                z: pose.trans.z,
            };
            m.pose.orientation = geometry_msgs::Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            };
            let v = data.v[b.link];
            let com = b.com_placement.trans;
            let lin = o.rot * (v.lin + v.ang.cross(&com));
            let ang = o.rot * v.ang;
            m.twist.linear = geometry_msgs::Vector3 {
                x: lin.x,
                y: lin.y,
                z: lin.z,
            };
            m.twist.angular = geometry_msgs::Vector3 {
                x: ang.x,
                y: ang.y,
                z: ang.z,
            };
            m.header.seq = m.header.seq.wrapping_add(1);
            m.header.stamp = stamp.clone();
            m.sim_step = sim_step;
            m.sim_time = t;
            m.wall_time = wall;
        };
        if let Some(r) = self.root_frame {
            fill(r, &mut self.state);
        }
        for b in &mut self.bodies {
            fill(b.frame, &mut b.msg);
        }
    }
}

/// AMBF's `pInertia`: the diagonal of the body's inertia in its COM (inertial-offset) frame,
/// the diagonal local inertia Bullet is given (an ADF body's inertia is diagonal there).
fn principal_inertia(i: &ambf_spatial::Mat3) -> geometry_msgs::Point {
    geometry_msgs::Point {
        x: i[(0, 0)],
        y: i[(1, 1)],
        z: i[(2, 2)],
    }
}

/// Serves `model` under AMBF's topics until Ctrl-C (or `opts.duration`). `ready` is called
/// once the topics are advertised, with the robot's state topic.
pub fn serve(
    ros: &Ros,
    model: Model,
    opts: &ServeOptions,
    ready: impl FnOnce(&str),
) -> Result<ServeReport, BridgeError> {
    let namespace = opts.namespace.clone().unwrap_or_else(|| {
        if model.namespace.is_empty() {
            topics::DEFAULT_NAMESPACE.to_string()
        } else {
            model.namespace.clone()
        }
    });
    let mut served = Served::new(model, opts)?;
    let root = served.state.name.data.clone();
    let state_topic = topics::state(&namespace, &root);
    let world_state_topic = topics::state(&opts.world_namespace, "World");
    let world_command_topic = topics::command(&opts.world_namespace, "World");
    let state_pub = ros.advertise::<ambf_msgs::RigidBodyState>(&state_topic, 10, false)?;
    let world_pub = ros.advertise::<ambf_msgs::WorldState>(&world_state_topic, 10, false)?;
    let body_pubs = served
        .bodies
        .iter()
        .map(|b| {
            ros.advertise::<ambf_msgs::RigidBodyState>(
                &topics::state(&namespace, &b.msg.name.data),
                10,
                false,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut command_sub =
        ros.subscribe::<ambf_msgs::RigidBodyCmd>(&topics::command(&namespace, &root), 10)?;
    let mut world_sub = ros.subscribe::<ambf_msgs::WorldCmd>(&world_command_topic, 10)?;
    let mut reset_sub =
        ros.subscribe::<std_msgs::Empty>(&format!("{world_command_topic}/Reset"), 10)?;
    ready(&state_topic);

    let dt = Duration::from_secs_f64(served.sim.options().dt);
    let idle_period = Duration::from_secs_f64(1.0 / opts.idle_rate.max(1e-3));
    let stop = ros.interrupt_flag();
    let end = opts.duration.map(|d| Instant::now() + d);
    ros.block_on(async {
        let mut tick = tokio::time::interval(dt);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut last_publish = Instant::now() - idle_period;
        loop {
            if stop.load(Ordering::SeqCst) || end.is_some_and(|e| Instant::now() >= e) {
                break;
            }
            let mut batch = false;
            // Biased, commands first: a client publishes its command before it toggles the
            // clock, and a command and a toggle that are both waiting are taken in that order
            // (an unbiased select would pick at random and delay the command by a step).
            tokio::select! {
                biased;
                m = command_sub.next() => match m {
                    Some(Ok(c)) => served.on_command(&c),
                    Some(Err(_)) => served.report.malformed += 1,
                    None => break,
                },
                m = world_sub.next() => match m {
                    Some(Ok(w)) => {
                        served.on_world(&w);
                        if served.throttle && served.step_sim {
                            // A client that commands every step publishes the command, then
                            // toggles; on two connections the toggle may come first. Wait
                            // for the command briefly, so that lock-step is deterministic
                            // (AMBF does not wait: there it would act a step later).
                            let mut had = served.fresh_commands > 0;
                            if !had && served.commanded && served.per_step_client {
                                let wait = tokio::time::timeout(COMMAND_WAIT, command_sub.next());
                                if let Ok(Some(Ok(c))) = wait.await {
                                    served.on_command(&c);
                                    had = true;
                                } else {
                                    served.report.late_commands += 1;
                                }
                            }
                            served.per_step_client = had;
                            served.fresh_commands = 0;
                        }
                        // A released lock-step batch runs at once.
                        while served.throttle && served.step_sim {
                            served.physics_step();
                            batch = true;
                        }
                    }
                    Some(Err(_)) => served.report.malformed += 1,
                    None => break,
                },
                m = reset_sub.next() => match m {
                    Some(Ok(_)) => served.reset_pending = true,
                    Some(Err(e)) => {
                        eprintln!("reset: {e}");
                        served.report.malformed += 1
                    }
                    None => break,
                },
                _ = tick.tick() => {
                    served.watchdogs(opts.watchdog);
                    if !served.throttle && served.may_step() {
                        served.physics_step();
                        batch = served.commanded;
                    }
                }
            }
            let heartbeat = last_publish.elapsed() >= idle_period;
            if batch || heartbeat {
                served.fill_state();
                let _ = state_pub.publish(&served.state).await;
                let _ = world_pub.publish(&served.world_state).await;
                for (p, b) in body_pubs.iter().zip(&served.bodies) {
                    let _ = p.publish(&b.msg).await;
                }
                served.report.states += 1;
                last_publish = Instant::now();
            }
        }
    });
    Ok(served.report)
}
