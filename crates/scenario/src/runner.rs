//! The closed loop: the controller reads the simulator's state after every step; the
//! simulator applies the command latency. Everything is built before the first step, and
//! every row of the log is preallocated.
use crate::error::ScenarioError;
use crate::log::Log;
use crate::spec::{ControllerSpec, Loops, Scenario};
use crate::summary::Summary;
use ambf_algorithms::{
    closed_motion, forward_kinematics, frame_jacobian_from_kinematics, solve_closure, Data,
    LoopData, ReferenceFrame,
};
use ambf_control::trajectory::{CartesianTrajectory, JointTrajectory};
use ambf_control::{
    pose_error, CartesianImpedance, ClosedView, ComputedTorque, ControlStatus, Controller,
    GravityCompensation, JointImpedance, JointPd, RobotState, Safety,
};
use ambf_simulation::{Simulator, Vec3};
use ambf_spatial::{Force, Vec6};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Pace the loop to wall-clock time.
    pub realtime: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
    /// Replace the scenario's duration.
    pub duration: Option<f64>,
}

/// The controller, kept by type so the Cartesian task force can be logged.
pub enum AnyController {
    Cartesian(Box<CartesianImpedance>),
    /// Cartesian impedance on the actuated joints of a closed-loop model.
    ClosedCartesian(Box<CartesianImpedance<ClosedView>>),
    Other(Box<dyn Controller>),
}

impl AnyController {
    pub fn update(
        &mut self,
        s: &RobotState,
        tau: &mut [f64],
    ) -> Result<ControlStatus, ambf_control::ControlError> {
        match self {
            AnyController::Cartesian(c) => c.update(s, tau),
            AnyController::ClosedCartesian(c) => c.update(s, tau),
            AnyController::Other(c) => c.update(s, tau),
        }
    }
    /// The commanded task wrench (Cartesian impedance), else zero.
    pub fn task_force(&self) -> Vec6 {
        match self {
            AnyController::Cartesian(c) => c.last_force,
            AnyController::ClosedCartesian(c) => c.last_force,
            AnyController::Other(_) => Vec6::zeros(),
        }
    }
    pub fn name(&self) -> &str {
        match self {
            AnyController::Cartesian(c) => c.name(),
            AnyController::ClosedCartesian(c) => c.name(),
            AnyController::Other(c) => c.name(),
        }
    }
}

fn safety(s: &Scenario) -> Safety {
    let mut safety = Safety::new(&s.model);
    safety.effort_limit.clone_from(&s.effort_limits);
    safety
}

/// Builds the controller of a scenario (errors point at the `controller` entry): the tree law,
/// or with `loops: closed` the closed-loop law on the actuated joints.
pub fn build_controller(s: &Scenario) -> Result<AnyController, ScenarioError> {
    let m = Arc::clone(&s.model);
    let closed = s.loops == Loops::Closed;
    let err = |e: ambf_control::ControlError| {
        ScenarioError::at(&s.path, &s.controller_origin, "controller", e.to_string())
    };
    let joint_traj = || -> Result<Box<dyn JointTrajectory>, ScenarioError> {
        s.reference.joint().ok_or_else(|| {
            ScenarioError::at(
                &s.path,
                &s.controller_origin,
                "controller",
                "this controller needs a joint-space trajectory",
            )
        })
    };
    Ok(match &s.controller {
        ControllerSpec::GravityCompensation { friction } if closed => {
            let mut c = GravityCompensation::closed(m).map_err(err)?;
            if let Some(f) = friction {
                c = c.with_friction(f.clone()).map_err(err)?;
            }
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::GravityCompensation { friction } => {
            let mut c = GravityCompensation::new(m);
            if let Some(f) = friction {
                c = c.with_friction(f.clone()).map_err(err)?;
            }
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::JointPd { kp, kd } if closed => {
            let mut c = JointPd::closed(m, joint_traj()?, kp.clone(), kd.clone()).map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::JointPd { kp, kd } => {
            let mut c = JointPd::new(m, joint_traj()?, kp.clone(), kd.clone()).map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::JointImpedance { stiffness, damping } if closed => {
            let mut c =
                JointImpedance::closed(m, joint_traj()?, stiffness.clone(), damping.clone())
                    .map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::JointImpedance { stiffness, damping } => {
            let mut c = JointImpedance::new(m, joint_traj()?, stiffness.clone(), damping.clone())
                .map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::ComputedTorque { kp, kd } if closed => {
            let mut c =
                ComputedTorque::closed(m, joint_traj()?, kp.clone(), kd.clone()).map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::ComputedTorque { kp, kd } => {
            let mut c =
                ComputedTorque::new(m, joint_traj()?, kp.clone(), kd.clone()).map_err(err)?;
            c.safety = safety(s);
            AnyController::Other(Box::new(c))
        }
        ControllerSpec::CartesianImpedance { gains, mode } => {
            let traj = s.reference.cartesian().ok_or_else(|| {
                ScenarioError::at(
                    &s.path,
                    &s.controller_origin,
                    "controller",
                    "Cartesian impedance needs a Cartesian trajectory",
                )
            })?;
            let mut gains = (**gains).clone();
            if gains.posture.is_some() {
                gains.posture = Some(s.q0.clone());
            }
            if closed {
                let mut c =
                    CartesianImpedance::closed(m, s.tool, *mode, traj, gains).map_err(err)?;
                c.safety = safety(s);
                AnyController::ClosedCartesian(Box::new(c))
            } else {
                let mut c = CartesianImpedance::new(m, s.tool, *mode, traj, gains).map_err(err)?;
                c.safety = safety(s);
                AnyController::Cartesian(Box::new(c))
            }
        }
    })
}

/// Desired motion for the log: a joint or a Cartesian reference.
enum Desired {
    Joint {
        traj: Box<dyn JointTrajectory>,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
    },
    Cartesian(Box<dyn CartesianTrajectory>),
}

/// A scenario ready to step: simulator, controller, log, all built.
pub struct Prepared {
    pub scenario: Scenario,
    pub sim: Simulator,
    pub controller: AnyController,
    desired: Desired,
    data: Data,
    /// The closure of the desired joint motion (closed plants: the passive entries of q_des).
    desired_loops: Option<(LoopData, Vec<f64>)>,
    /// Joints whose commanded effort is dropped (the passive joints under a serial law).
    dropped: Vec<usize>,
    pub log: Log,
    steps: usize,
    tau: Vec<f64>,
}

/// What a run produced.
pub struct RunResult {
    pub log: Log,
    pub summary: Summary,
    /// Wall-clock time of the stepping loop.
    pub elapsed: Duration,
}

impl Prepared {
    /// Builds everything a run needs; nothing is stepped.
    pub fn new(scenario: Scenario, opts: &RunOptions) -> Result<Prepared, ScenarioError> {
        let s = scenario;
        let duration = opts.duration.unwrap_or(s.duration);
        let controller = build_controller(&s)?;
        // The simulator applies the command latency; the run primes its pipeline with the
        // first command (a robot at rest at t = 0 has been receiving it), see `hold_command`.
        let sim_opts = s.sim;
        let sim_err = |e: ambf_simulation::SimError| ScenarioError::file(&s.path, e.to_string());
        let n = s.model.nv;
        // With `loops: closed` the options select the closed plant (LoopMode::Exact, or
        // LoopMode::Soft with `closure: soft`).
        let mut sim = Simulator::new((*s.model).clone(), sim_opts);
        sim.reset(&s.q0, &s.qd0).map_err(sim_err)?;
        for d in &s.disturbances {
            sim.add_disturbance(*d).map_err(sim_err)?;
        }
        for o in &s.obstacles {
            sim.add_obstacle(o.clone()).map_err(sim_err)?;
        }
        let dropped = match s.loops {
            Loops::SerialOnClosed => LoopData::new(&s.model).passive,
            _ => Vec::new(),
        };
        let desired = match (s.reference.joint(), s.reference.cartesian()) {
            (Some(traj), _) => Desired::Joint {
                traj,
                q: vec![0.0; n],
                qd: vec![0.0; n],
                qdd: vec![0.0; n],
            },
            (None, Some(c)) => Desired::Cartesian(c),
            (None, None) => unreachable!("a reference is joint or Cartesian"),
        };
        let steps = (duration / s.sim.dt).round().max(1.0) as usize;
        let names: Vec<String> = s.model.joint_names().map(str::to_string).collect();
        Ok(Prepared {
            log: Log::new(&names, steps),
            data: Data::new(&s.model),
            desired_loops: s.loops.closed_plant().then(|| {
                let ld = LoopData::new(&s.model);
                let na = ld.actuated.len();
                (ld, vec![0.0; na])
            }),
            dropped,
            tau: vec![0.0; n],
            scenario: s,
            sim,
            controller,
            desired,
            steps,
        })
    }

    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Runs the closed loop to the end and summarises it.
    pub fn run(mut self, opts: &RunOptions) -> Result<RunResult, ScenarioError> {
        let n = self.scenario.model.nv;
        let dt = self.scenario.sim.dt;
        let tool = self.scenario.tool;
        let bar = if opts.progress {
            let b = indicatif::ProgressBar::new(self.steps as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            Some(b)
        } else {
            None
        };
        let mut q = vec![0.0; n];
        let mut qd = vec![0.0; n];
        let mut q_des = self.scenario.q0.clone();
        let mut qd_des = vec![0.0; n];
        let mut wrench: Option<Force> = self.scenario.force_sensor.then(Force::zero);
        let mut sensor = Force::zero();
        let start = Instant::now();
        let err = |e: String| ScenarioError::file(&self.scenario.path, e);
        for k in 0..self.steps {
            let t = self.sim.t();
            q.copy_from_slice(self.sim.q());
            qd.copy_from_slice(self.sim.qd());
            let state = RobotState {
                t,
                q: &q,
                qd: &qd,
                wrench_ext: wrench,
            };
            let status = self
                .controller
                .update(&state, &mut self.tau)
                .map_err(|e| err(format!("controller failed at t = {t} s: {e}")))?;
            for &k in &self.dropped {
                self.tau[k] = 0.0;
            }
            // Desired and actual tool motion.
            let (x_des, v_des) = match &mut self.desired {
                Desired::Joint { traj, q, qd, qdd } => {
                    traj.sample(t, q, qd, qdd);
                    if let Some((ld, qd_a)) = &mut self.desired_loops {
                        // The passive entries of the desired configuration follow from its
                        // actuated ones (warm start: the last desired configuration).
                        for &k in &ld.passive {
                            q[k] = q_des[k];
                        }
                        let model = &self.scenario.model;
                        if solve_closure(model, &mut self.data, ld, q, 1e-12, 50).is_ok() {
                            for (c, &k) in ld.actuated.iter().enumerate() {
                                qd_a[c] = qd[k];
                            }
                            if let Ok((v, _)) = closed_motion(model, &mut self.data, ld, q, qd_a) {
                                qd.copy_from_slice(v.as_slice());
                            }
                        }
                    }
                    q_des.copy_from_slice(q);
                    qd_des.copy_from_slice(qd);
                    tool_motion(&self.scenario.model, &mut self.data, tool, &q_des, &qd_des)
                        .map_err(err)?
                }
                Desired::Cartesian(c) => {
                    let smp = c.sample(t);
                    (smp.pose, smp.vel.lin)
                }
            };
            let (x, v) =
                tool_motion(&self.scenario.model, &mut self.data, tool, &q, &qd).map_err(err)?;
            let e = pose_error(&x, &x_des);
            if k == 0 {
                self.sim
                    .hold_command(&self.tau)
                    .map_err(|e| err(e.to_string()))?;
            }
            let report = self
                .sim
                .step(&self.tau)
                .map_err(|e| err(format!("simulation failed at t = {t} s: {e}")))?;
            let mut contact = Vec3::zeros();
            for c in report.contacts {
                contact += c.force;
            }
            let mut f_ext = Vec3::zeros();
            for d in self.sim.disturbances() {
                if d.is_active(t) {
                    f_ext += d.wrench.lin;
                }
            }
            if self.scenario.force_sensor || !self.scenario.obstacles.is_empty() {
                sensor = self
                    .sim
                    .sensor_wrench(tool.link, &tool.placement)
                    .map_err(|e| err(e.to_string()))?;
                if self.scenario.force_sensor {
                    wrench = Some(sensor);
                }
            }
            self.log.push(crate::log::Row {
                t,
                q: &q,
                qd: &qd,
                tau: &self.tau,
                q_des: &q_des,
                x_des: x_des.trans,
                x: x.trans,
                v_des,
                v,
                orientation_error: e.fixed_rows::<3>(3).norm(),
                f_ext,
                f_contact: contact,
                sensor: sensor.to_vec6(),
                f_task: self.controller.task_force(),
                safe: status.safe.is_some(),
                saturated: status.saturated,
            });
            if let Some(b) = &bar {
                if k % 200 == 0 {
                    b.set_position(k as u64);
                }
            }
            if opts.realtime {
                let target = Duration::from_secs_f64((k + 1) as f64 * dt);
                let now = start.elapsed();
                if target > now {
                    std::thread::sleep(target - now);
                }
            }
        }
        let elapsed = start.elapsed();
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let summary = Summary::compute(&self.scenario, &self.log);
        Ok(RunResult {
            log: self.log,
            summary,
            elapsed,
        })
    }
}

/// World position and linear velocity of the tool origin.
fn tool_motion(
    model: &ambf_model::Model,
    data: &mut Data,
    tool: ambf_control::ToolFrame,
    q: &[f64],
    qd: &[f64],
) -> Result<(ambf_spatial::Se3, Vec3), String> {
    forward_kinematics(model, data, q).map_err(|e| e.to_string())?;
    let x = data.o_m_i[tool.link] * tool.placement;
    let j = frame_jacobian_from_kinematics(
        model,
        data,
        tool.link,
        &tool.placement,
        ReferenceFrame::LocalWorldAligned,
    )
    .map_err(|e| e.to_string())?;
    let mut v = Vec3::zeros();
    for (k, qdk) in qd.iter().enumerate() {
        v += j.fixed_view::<3, 1>(0, k) * *qdk;
    }
    Ok((x, v))
}

/// Loads, builds and runs a scenario.
pub fn run_scenario(scenario: Scenario, opts: &RunOptions) -> Result<RunResult, ScenarioError> {
    Prepared::new(scenario, opts)?.run(opts)
}
