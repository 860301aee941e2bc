//! The closed loop, generic over the [`Plant`]: measure, control, command, log. The
//! controller reads the plant's measurement before every period; the plant applies whatever
//! latency it has. Everything is built before the first step, and every row of the log is
//! preallocated. Nothing here knows which plant it drives: the built-in simulator
//! ([`simulated_plant`]) is one, a recorded-state replay (the tests) another, a robot over ROS
//! a third.
use crate::error::{LibraryError, ScenarioError};
use crate::log::Log;
use crate::measurement::{StateReader, CLOSURE_ITER, CLOSURE_TOL};
use crate::spec::Scenario;
use crate::summary::Summary;
use ambf_algorithms::{
    close_state, forward_kinematics, frame_jacobian_from_kinematics, Data, DynamicsError, LoopData,
    ReferenceFrame,
};
use ambf_control::trajectory::{CartesianTrajectory, JointQuintic, JointTrajectory, Reference};
use ambf_control::{
    pose_error, ControlStatus, Controller, ControllerSpec, FeedbackScaled, JointLawKind,
    RobotState, SafeReason, ToolFrame, VelocityFilter,
};
use ambf_simulation::{
    LatencyCompensation, LatencyCompensator, Paced, Plant, PlantError, PredictorOptions, Seconds,
    Simulator, Vec3, GAIN_SCALING_MARGIN,
};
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
    /// Advance this bar instead of a bar of the run's own (one display for a sweep).
    pub shared_progress: Option<indicatif::ProgressBar>,
    /// Replace the scenario's duration.
    pub duration: Option<f64>,
    /// The oldest measurement (s) the law may act on; an older or missing one gives the
    /// safe output (default: the plant's, two control periods for the built-in simulator).
    pub max_state_age: Option<f64>,
    /// Refuse to run a law whose latency margin (without compensation, at the initial
    /// state) is below the plant's latency when compensation is off.
    pub strict: bool,
}

/// Builds the controller of a scenario (errors point at the `controller` entry): the tree
/// law, or the closed-loop law on the actuated joints, behind the scenario's safety layer.
pub fn build_controller(s: &Scenario) -> Result<Box<dyn Controller>, ScenarioError> {
    s.build_law(&s.controller, "")
}

/// The built-in simulator set up as the scenario says: its options, the initial state, the
/// disturbances and obstacles.
pub fn simulated_plant(s: &Scenario) -> Result<Simulator, ScenarioError> {
    let sim_err =
        |e: ambf_simulation::SimError| ScenarioError::file(&s.path, e.to_string()).with_source(e);
    let mut sim = Simulator::new((*s.model).clone(), s.sim);
    sim.reset(&s.q0, &s.qd0).map_err(sim_err)?;
    for d in &s.disturbances {
        sim.add_disturbance(*d).map_err(sim_err)?;
    }
    for o in &s.obstacles {
        sim.add_obstacle(o.clone()).map_err(sim_err)?;
    }
    Ok(sim)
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

/// A scenario ready to run on a plant: controller, log and buffers, all built.
pub struct Prepared<P: Plant = Simulator> {
    /// The experiment.
    pub scenario: Scenario,
    /// The plant it drives.
    pub plant: P,
    /// The scenario's controller.
    pub controller: Box<dyn Controller>,
    desired: Desired,
    data: Data,
    /// The closure of a closed mechanism (when the model has loops): it completes the desired
    /// configuration's passive entries, and a measurement's unmeasured joints.
    loops: Option<LoopData>,
    /// Joints the plant has no motor on (they are sent zero effort).
    idle: Vec<usize>,
    /// The log (rows preallocated).
    pub log: Log,
    /// The plant's command latency (periods).
    latency: usize,
    /// The compensation wrapped around the law, as the summary names it.
    compensation: Option<String>,
    steps: usize,
    tau: Vec<f64>,
    /// The measured state the law acts on (velocity filter, unmeasured joints closed).
    reader: StateReader,
}

/// The bandwidth (Hz) of the computed-torque law of [`Prepared::approach`]: K_p = ω²,
/// K_d = 2ω (critically damped), ω = 2π · 4 Hz.
pub const APPROACH_BANDWIDTH_HZ: f64 = 4.0;

/// How an approach ended.
#[derive(Clone, Copy, Debug)]
pub struct Approach {
    /// The largest |q − q0| over the measured joints where the approach began (rad or m).
    pub start_error: f64,
    /// The same at its end.
    pub end_error: f64,
    /// Control periods it took.
    pub steps: usize,
}

/// What a run produced.
pub struct RunResult {
    /// One row per control period.
    pub log: Log,
    /// The figures of the run.
    pub summary: Summary,
    /// Wall-clock time of the stepping loop.
    pub elapsed: Duration,
}

/// How far (steps) a run's summary searches the law's latency margin.
pub const SUMMARY_MAX_LATENCY: usize = 10;

/// Wraps the law as the scenario's `latency_compensation` says, for a plant with `latency`
/// periods of `period` s (nothing without latency or with it off): the predictor, or the
/// gain-scaled law. Returns the law and how the summary names what wrapped it.
fn compensate_latency(
    s: &Scenario,
    law: Box<dyn Controller>,
    latency: usize,
    period: f64,
) -> Result<(Box<dyn Controller>, Option<String>), ScenarioError> {
    let fail = |e: String| ScenarioError::file(&s.path, format!("latency compensation: {e}"));
    if latency == 0 {
        return Ok((law, None));
    }
    match s.latency_compensation {
        LatencyCompensation::Off => Ok((law, None)),
        LatencyCompensation::Predictor { observer_hz } => {
            let mut stepping = s.sim;
            stepping.dt = period;
            let opts = PredictorOptions {
                latency_steps: latency,
                stepping,
                observer_hz,
            };
            let wrapped =
                LatencyCompensator::new(law, (*s.controller_model).clone(), opts).map_err(fail)?;
            Ok((Box::new(wrapped), Some(s.latency_compensation.to_string())))
        }
        LatencyCompensation::GainScaling => {
            let (scale, critical) = s.feedback_scale_for_latency(latency)?;
            let wrapped = FeedbackScaled::new(law, s.gravity_law()?, scale, s.model.nv)
                .map_err(|e| fail(e.to_string()))?;
            let name = format!(
                "gain scaling: feedback × {scale:.4} (unstable from × {critical:.4} at \
                 {latency} steps; gain margin {GAIN_SCALING_MARGIN})"
            );
            Ok((Box::new(wrapped), Some(name)))
        }
    }
}

impl Prepared<Simulator> {
    /// Builds everything a run in the built-in simulator needs; nothing is stepped.
    pub fn new(scenario: Scenario, opts: &RunOptions) -> Result<Self, ScenarioError> {
        let sim = simulated_plant(&scenario)?;
        Prepared::with_plant(scenario, sim, opts)
    }
}

impl<P: Plant> Prepared<P> {
    /// Builds everything a run on `plant` needs; nothing is stepped. The plant's model must
    /// have the scenario model's joints, in its order.
    pub fn with_plant(
        scenario: Scenario,
        plant: P,
        opts: &RunOptions,
    ) -> Result<Self, ScenarioError> {
        let mut s = scenario;
        let pm = plant.model();
        if pm.nv != s.model.nv || !pm.joint_names().eq(s.model.joint_names()) {
            return Err(ScenarioError::file(
                &s.path,
                format!(
                    "the plant ({}) has the joints [{}], the scenario's model [{}]",
                    plant.describe(),
                    pm.joint_names().collect::<Vec<_>>().join(", "),
                    s.model.joint_names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        let controller = build_controller(&s)?;
        let latency = plant.latency_steps();
        if opts.strict && latency > 0 && s.latency_compensation == LatencyCompensation::Off {
            let margin = s.latency_margin(latency)?;
            if !margin.is_stable(latency) {
                return Err(ScenarioError::file(
                    &s.path,
                    format!(
                        "the plant's latency of {latency} steps is beyond the law's margin \
                         without compensation: {margin} (strict: not run)"
                    ),
                ));
            }
        }
        let (controller, compensation) =
            compensate_latency(&s, controller, latency, plant.period())?;
        let n = s.model.nv;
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
        let duration = opts.duration.unwrap_or(s.duration);
        let steps = (duration / plant.period()).round().max(1.0) as usize;
        let names: Vec<String> = s.model.joint_names().map(str::to_string).collect();
        let log = Log::for_rows(&names, steps)
            .map_err(|e| ScenarioError::file(&s.path, format!("a run of {steps} steps: {e}")))?;
        if log.is_file_backed() {
            s.warnings.push(format!(
                "the log ({steps} rows, {:.1} MB) is streamed to a temporary file in {} \
                 (AMBF_FORCE_LOG_DIR), not kept in memory",
                (steps * log.width() * 8) as f64 / 1e6,
                crate::log_storage::log_dir().display()
            ));
        }
        let idle = (0..n).filter(|k| !plant.actuated().contains(k)).collect();
        Ok(Prepared {
            latency,
            compensation,
            log,
            data: Data::new(&s.model),
            loops: (!s.model.loops.is_empty()).then(|| LoopData::new(&s.model)),
            idle,
            tau: vec![0.0; n],
            reader: StateReader::new(&s.model, &s.q0, &s.qd0, s.velocity_filter),
            scenario: s,
            plant,
            controller,
            desired,
            steps,
        })
    }

    /// The number of control periods the run takes.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The scenario being run (with the warnings preparing it added).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The run's log (empty before the run; reserved for [`Prepared::steps`] rows).
    pub fn log(&self) -> &Log {
        &self.log
    }

    /// Reads the plant's measurement into the reader's q, q̇ (see [`StateReader::read`]).
    fn measure(&mut self, max_age: f64) -> Result<(f64, bool), PlantError> {
        self.reader.read(&mut self.plant, max_age)
    }

    /// Brings the plant to the scenario's initial state before the run (see [`approach`]).
    pub fn approach(&mut self, seconds: f64) -> Result<Approach, ScenarioError> {
        approach(&self.scenario, &mut self.plant, &mut self.reader, seconds)
    }

    /// Runs the closed loop to the end and summarises it.
    pub fn run(mut self, opts: &RunOptions) -> Result<RunResult, ScenarioError> {
        let n = self.scenario.model.nv;
        let tool = self.scenario.tool;
        let max_age = opts
            .max_state_age
            .unwrap_or_else(|| self.plant.max_state_age());
        let own_bar = (opts.progress && opts.shared_progress.is_none()).then(|| {
            let b = indicatif::ProgressBar::new(self.steps as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps ({eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        let bar = opts.shared_progress.as_ref().or(own_bar.as_ref());
        let mut q_des = self.scenario.q0.clone();
        let mut qd_des = vec![0.0; n];
        let mut wrench: Option<Force> = self.scenario.force_sensor.then(Force::zero);
        let mut sensor = Force::zero();
        let sense = self.scenario.force_sensor || !self.scenario.obstacles.is_empty();
        let start = Instant::now();
        let path = self.scenario.path.clone();
        let err = |message: String, source: LibraryError| {
            ScenarioError::file(&path, message).with_source(source)
        };
        let mut stopped_early = None;
        // The run's time starts at its first measurement (a real plant's clock has run
        // before, e.g. through an approach).
        let mut t_start = None;
        for k in 0..self.steps {
            let (t, usable) = match self.measure(max_age) {
                Ok((t, usable)) => (t - *t_start.get_or_insert(t), usable),
                Err(PlantError::Interrupted(why)) => {
                    stopped_early = Some(why);
                    break;
                }
                Err(e) => {
                    return Err(err(
                        format!("the plant's measurement failed: {e}"),
                        e.into(),
                    ))
                }
            };
            let status: ControlStatus = if usable {
                let state = RobotState {
                    t,
                    q: &self.reader.q,
                    qd: &self.reader.qd,
                    wrench_ext: wrench,
                };
                self.controller.update(&state, &mut self.tau).map_err(|e| {
                    err(
                        format!("controller failed at t = {} s: {e}", Seconds(t)),
                        e.into(),
                    )
                })?
            } else {
                self.controller
                    .safe_output(&self.reader.q, &mut self.tau, SafeReason::StaleState)
            };
            for &j in &self.idle {
                self.tau[j] = 0.0;
            }
            // Desired and actual tool motion.
            let (x_des, v_des) = match &mut self.desired {
                Desired::Joint { traj, q, qd, qdd } => {
                    traj.sample(t, q, qd, qdd);
                    if let (Some(ld), true) = (&mut self.loops, self.scenario.sim.loops.is_closed())
                    {
                        // The passive entries of the desired configuration follow from its
                        // actuated ones (warm start: the last desired configuration).
                        for &j in &ld.passive {
                            q[j] = q_des[j];
                        }
                        let model = &self.scenario.model;
                        // On failure the desired motion is logged as sampled.
                        let _ = close_state(
                            model,
                            &mut self.data,
                            ld,
                            q,
                            qd,
                            CLOSURE_TOL,
                            CLOSURE_ITER,
                        );
                    }
                    q_des.copy_from_slice(q);
                    qd_des.copy_from_slice(qd);
                    tool_motion(&self.scenario.model, &mut self.data, tool, &q_des, &qd_des)
                        .map_err(|e| err(e.to_string(), e.into()))?
                }
                Desired::Cartesian(c) => {
                    let smp = c.sample(t);
                    (smp.pose, smp.vel.lin)
                }
            };
            let (x, v) = tool_motion(
                &self.scenario.model,
                &mut self.data,
                tool,
                &self.reader.q,
                &self.reader.qd,
            )
            .map_err(|e| err(e.to_string(), e.into()))?;
            let e = pose_error(&x, &x_des);
            if k == 0 {
                self.plant
                    .hold(&self.tau)
                    .map_err(|e| err(e.to_string(), e.into()))?;
            }
            let stepped = self.plant.step(&self.tau);
            if let Err(PlantError::Interrupted(why)) = &stepped {
                stopped_early = Some(why.clone());
            }
            match stepped {
                Ok(()) | Err(PlantError::Interrupted(_)) => {}
                Err(e) => {
                    return Err(err(
                        format!("the plant failed at t = {} s: {e}", Seconds(t)),
                        e.into(),
                    ))
                }
            }
            let forces = self.plant.forces().unwrap_or_default();
            if sense {
                sensor = self
                    .plant
                    .sensor_wrench(tool.link, &tool.placement)
                    .unwrap_or_else(Force::zero);
                if self.scenario.force_sensor {
                    wrench = Some(sensor);
                }
            }
            let logged = self.log.push(crate::log::Row {
                t,
                q: &self.reader.q,
                qd: &self.reader.qd,
                tau: &self.tau,
                q_des: &q_des,
                x_des: x_des.trans,
                x: x.trans,
                v_des,
                v,
                orientation_error: e.fixed_rows::<3>(3).norm(),
                f_ext: forces.external,
                f_contact: forces.contact,
                sensor: sensor.to_vec6(),
                f_task: self.controller.task_wrench().unwrap_or_else(Vec6::zeros),
                safe: status.safe.is_some(),
                saturated: status.saturated,
            });
            logged
                .map_err(|e| ScenarioError::file(&path, format!("at t = {}: {e}", Seconds(t))))?;
            if let Some(b) = bar {
                if k % 200 == 199 {
                    b.inc(200);
                }
            }
            if stopped_early.is_some() {
                break;
            }
        }
        let elapsed = start.elapsed();
        if let Some(b) = bar {
            b.inc((self.steps % 200) as u64);
        }
        if let Some(b) = own_bar {
            b.finish_and_clear();
        }
        let mut summary = Summary::compute(&self.scenario, &self.log);
        summary.plant = self.plant.describe();
        summary.stopped_early = stopped_early;
        summary.plant_report = self.plant.report();
        summary.latency_steps = self.latency;
        summary.latency_compensation = self.compensation.clone();
        summary.velocity_filter = (self.scenario.velocity_filter != VelocityFilter::Raw)
            .then(|| self.scenario.velocity_filter.to_string());
        if self.latency > 0 {
            // The margin the loop would have without compensation (none if the analysis fails:
            // the run itself stands).
            let cap = SUMMARY_MAX_LATENCY.max(self.latency);
            summary.latency_margin = self.scenario.latency_margin(cap).ok();
            if let Some(last) = self.log.rows().checked_sub(1) {
                let (t, q, qd) = self.log.state(last);
                summary.latency_margin_final = self
                    .scenario
                    .latency_margin_at(&q, &qd, t, cap)
                    .ok()
                    .map(|m| (t, m));
            }
        }
        Ok(RunResult {
            log: self.log,
            summary,
            elapsed,
        })
    }
}

/// Brings the plant to the scenario's initial state before the run (a real robot starts
/// wherever it is): a computed-torque law (K_p = ω², K_d = 2ω at
/// [`APPROACH_BANDWIDTH_HZ`]) along a rest-to-rest quintic from the measured q to the
/// scenario's q0 over `seconds`, then half a second holding q0; not logged. The built-in
/// simulator already starts at q0 (the approach then holds it). `reader` holds the measured
/// state at its end.
pub fn approach<P: Plant + ?Sized>(
    scenario: &Scenario,
    plant: &mut P,
    reader: &mut StateReader,
    seconds: f64,
) -> Result<Approach, ScenarioError> {
    let path = scenario.path.clone();
    let max_age = plant.max_state_age();
    let fail = |m: String| ScenarioError::file(&path, m);
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(fail(format!(
            "the approach takes {seconds} s: give a positive time"
        )));
    }
    let (_, usable) = reader
        .read(plant, max_age)
        .map_err(|e| fail(format!("the plant's measurement failed: {e}")))?;
    if !usable {
        return Err(fail(
            "no usable measurement to approach the initial state from".into(),
        ));
    }
    let target = scenario.q0.clone();
    let error = |q: &[f64], unmeasured: &[usize]| {
        (0..q.len())
            .filter(|k| !unmeasured.contains(k))
            .map(|k| (q[k] - target[k]).abs())
            .fold(0.0, f64::max)
    };
    let start_error = error(&reader.q, &reader.unmeasured);
    let omega = 2.0 * std::f64::consts::PI * APPROACH_BANDWIDTH_HZ;
    let n = scenario.model.nv;
    let reference = Reference::JointQuintic(JointQuintic {
        q0: reader.q.clone(),
        q1: target.clone(),
        t0: 0.0,
        duration: seconds,
    });
    let spec = ControllerSpec::Joint {
        law: JointLawKind::ComputedTorque,
        kp: vec![omega * omega; n],
        kd: vec![2.0 * omega; n],
    };
    let mut law = spec
        .build(
            Arc::clone(&scenario.model),
            scenario.controller_loops,
            &reference,
            Some(&scenario.safety),
        )
        .map_err(|e| fail(format!("the approach law: {e}")))?;
    let period = plant.period();
    let mut tau = vec![0.0; n];
    let idle: Vec<usize> = (0..n).filter(|k| !plant.actuated().contains(k)).collect();
    let steps = ((seconds + 0.5) / period).round().max(1.0) as usize;
    let mut t0 = None;
    for k in 0..steps {
        let (t, usable) = reader.read(plant, max_age).map_err(|e| {
            fail(format!(
                "the plant's measurement failed during the approach: {e}"
            ))
        })?;
        let t_rel = t - *t0.get_or_insert(t);
        if usable {
            let state = RobotState {
                t: t_rel,
                q: &reader.q,
                qd: &reader.qd,
                wrench_ext: None,
            };
            law.update(&state, &mut tau)
                .map_err(|e| fail(format!("the approach law at t = {} s: {e}", Seconds(t_rel))))?;
        } else {
            law.safe_output(&reader.q, &mut tau, SafeReason::StaleState);
        }
        for &j in &idle {
            tau[j] = 0.0;
        }
        if k == 0 {
            plant.hold(&tau).map_err(|e| fail(e.to_string()))?;
        }
        plant.step(&tau).map_err(|e| match e {
            PlantError::Interrupted(why) => fail(format!("the approach was {why}")),
            e => fail(format!("the plant failed during the approach: {e}")),
        })?;
    }
    reader
        .read(plant, max_age)
        .map_err(|e| fail(format!("the plant's measurement failed: {e}")))?;
    Ok(Approach {
        start_error,
        end_error: error(&reader.q, &reader.unmeasured),
        steps,
    })
}

/// World position and linear velocity of the tool origin.
fn tool_motion(
    model: &ambf_model::Model,
    data: &mut Data,
    tool: ToolFrame,
    q: &[f64],
    qd: &[f64],
) -> Result<(ambf_spatial::Se3, Vec3), DynamicsError> {
    forward_kinematics(model, data, q)?;
    let x = data.o_m_i[tool.link] * tool.placement;
    let j = frame_jacobian_from_kinematics(
        model,
        data,
        tool.link,
        &tool.placement,
        ReferenceFrame::LocalWorldAligned,
    )?;
    let mut v = Vec3::zeros();
    for (k, qdk) in qd.iter().enumerate() {
        v += j.fixed_view::<3, 1>(0, k) * *qdk;
    }
    Ok((x, v))
}

/// Builds and runs a scenario in the built-in simulator (paced to wall-clock time with
/// `opts.realtime`).
pub fn run_scenario(scenario: Scenario, opts: &RunOptions) -> Result<RunResult, ScenarioError> {
    let sim = simulated_plant(&scenario)?;
    if opts.realtime {
        Prepared::with_plant(scenario, Paced::new(sim), opts)?.run(opts)
    } else {
        Prepared::with_plant(scenario, sim, opts)?.run(opts)
    }
}
