//! Running a teleoperation scenario: the two robots stepped together, each behind its own
//! servo (`servo_cf` with gravity compensation) applying the wrench of
//! `ambf_control::teleoperation::Bilateral`, the operator's hand on the master. The master is
//! the built-in simulator (the scripted hand acts on it); the slave is any
//! `ambf_simulation::Plant` — the built-in simulator, or the PSM in AMBF over ROS
//! ([`run_teleoperation_on`]), whose passive joints the loop closes from the measured ones
//! ([`crate::StateReader`]) and whose contact wrench it estimates from the efforts that acted
//! (`environment_wrench: estimated`).
//!
//! Besides each robot's log, the pair's log holds what the experiment is about, in the
//! camera frame: the slave tool's motion Δp_s and the scaled master's s Δp_m from their
//! starts, the tracking error `Δp_s − s Δp_m`, the force felt at the handle (the
//! handle's push on the hand) and the environment's force on the slave tool, the wrenches the
//! channel commands, and the energy at the two ports — measured as the work the wrenches that
//! acted did with the twists they produced (a plant applies a command `latency_steps` periods
//! after it is sent), in the slave's units (the master's times s / k_f) — beside the passivity
//! tanks' levels.
use super::spec::{EnvironmentWrench, TeleopScenario};
use crate::error::ScenarioError;
use crate::log::{Log, Row};
use crate::log_storage::LogStorage;
use crate::measurement::StateReader;
use crate::runner::{simulated_plant, RunOptions};
use ambf_control::teleoperation::{
    Bilateral, BilateralSettings, DelayLine, PortEnergyMeter, TeleopMapping, ToolState,
};
use ambf_control::{
    servo_for, ControlStatus, PlantStep, RobotState, SafeReason, ServoCommands, ServoGains,
    TreeView, VelocityFilter, VelocityFilterState, WrenchFrame,
};
use ambf_simulation::{Disturbance, Hand, Plant, PlantError};
use ambf_spatial::{Mat6, Vec3, Vec6};
use std::fmt;
use std::time::{Duration, Instant};

/// The time between two evaluations of the tools' inverse task inertias for the passivity
/// layer (s): they change with the configuration, by a fraction of a percent over the tool's
/// travel in this time, and what the stale value misses the tanks' miss bound takes.
const MOBILITY_INTERVAL: f64 = 0.02;

/// The columns of the pair's log.
pub const PAIR_COLUMNS: &[&str] = &[
    "t",
    "slave_dx",
    "slave_dy",
    "slave_dz",
    "master_scaled_dx",
    "master_scaled_dy",
    "master_scaled_dz",
    "track_x",
    "track_y",
    "track_z",
    "track",
    "felt_x",
    "felt_y",
    "felt_z",
    "contact_x",
    "contact_y",
    "contact_z",
    "estimate_x",
    "estimate_y",
    "estimate_z",
    "master_fx",
    "master_fy",
    "master_fz",
    "slave_fx",
    "slave_fy",
    "slave_fz",
    "master_in",
    "master_out",
    "slave_in",
    "slave_out",
    "net_output",
    "tank_master",
    "tank_slave",
];

/// The pair's log (see the module documentation).
pub struct PairLog {
    /// The column names ([`PAIR_COLUMNS`]).
    pub header: Vec<String>,
    data: LogStorage,
    rows: usize,
}

impl PairLog {
    fn width() -> usize {
        PAIR_COLUMNS.len()
    }
    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The value at row r, column `name`.
    pub fn get(&self, r: usize, name: &str) -> Option<f64> {
        let c = PAIR_COLUMNS.iter().position(|h| *h == name)?;
        self.data.values().get(r * Self::width() + c).copied()
    }
    /// Column `name`, every row.
    pub fn column(&self, name: &str) -> Vec<f64> {
        (0..self.rows).filter_map(|r| self.get(r, name)).collect()
    }
    /// Writes the log as CSV, completely or not at all.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<(), String> {
        use std::io::Write;
        crate::output_file::write_with(path, |w| {
            writeln!(w, "{}", self.header.join(","))?;
            for row in self.data.values().chunks_exact(Self::width()) {
                let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
                writeln!(w, "{}", line.join(","))?;
            }
            Ok(())
        })
    }
}

/// The figures of a teleoperation run.
#[derive(Clone, Debug, Default)]
pub struct TeleopSummary {
    /// The scenario's name.
    pub name: String,
    /// `architecture`, delays, passivity, scales, as a line.
    pub setup: String,
    /// Periods run.
    pub steps: usize,
    /// Simulated time (s).
    pub duration: f64,
    /// RMS and largest |Δp_s − s Δp_m| (m, camera frame).
    pub tracking_rms: f64,
    /// The largest tracking error (m).
    pub tracking_max: f64,
    /// How far the slave tool moved from its start (m).
    pub slave_travel: f64,
    /// The environment's force on the slave tool, averaged over the last 0.3 s (N).
    pub contact_force: f64,
    /// The force felt at the handle, averaged over the last 0.3 s (N).
    pub felt_force: f64,
    /// felt / (k_f · contact) when in contact.
    pub force_ratio: Option<f64>,
    /// Whether the slave's plant measures its contact force (the built-in simulator does;
    /// AMBF does not).
    pub contact_measured: bool,
    /// The wrench estimated from the slave's efforts, averaged over the last 0.3 s (N), when
    /// the scenario estimates it.
    pub estimated_force: Option<f64>,
    /// What the slave is (`built-in simulator`, `AMBF at /ambf/env/psm/`).
    pub slave_plant: String,
    /// Periods the slave's measurement was too old or incomplete (its servo sent the safe
    /// output).
    pub stale_steps: usize,
    /// What the slave's plant says of the run (a link's timing and faults).
    pub plant_report: Option<String>,
    /// The largest net energy the two-port gave out (J, slave units).
    pub worst_net_output: f64,
    /// The energy through the two ports (J).
    pub exchanged: f64,
    /// The largest |p_s − p_s,end| over the last 0.5 s (m).
    pub late_swing: f64,
    /// The energy the passivity tanks discarded above their caps (J).
    pub dissipated: f64,
    /// The work the passivity controllers did not let through (their predicted bound, J).
    pub withheld: f64,
    /// Both robots' loader warnings.
    pub warnings: Vec<String>,
}

impl fmt::Display for TeleopSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: teleoperation for {:.3} s ({} steps); master: built-in simulator, slave: {}",
            self.name, self.duration, self.steps, self.slave_plant
        )?;
        writeln!(f, "  setup                      {}", self.setup)?;
        writeln!(
            f,
            "  tracking (camera frame)    RMS {:.3e} m, max {:.3e} m; slave moved {:.4} m",
            self.tracking_rms, self.tracking_max, self.slave_travel
        )?;
        if let Some(r) = self.force_ratio {
            writeln!(
                f,
                "  contact                    {:.4} N on the slave, {:.4} N felt at the handle \
                 (felt / (force scale x contact) = {r:.4})",
                self.contact_force, self.felt_force
            )?;
        }
        if !self.contact_measured {
            writeln!(
                f,
                "  contact                    not measured by the slave's plant; {:.4} N felt at \
                 the handle",
                self.felt_force
            )?;
        }
        if let Some(e) = self.estimated_force {
            writeln!(
                f,
                "  estimated from efforts     {e:.4} N on the slave tool (last 0.3 s)"
            )?;
        }
        if self.stale_steps > 0 {
            writeln!(
                f,
                "  slave measurement          {} periods too old or incomplete (safe output sent)",
                self.stale_steps
            )?;
        }
        if let Some(r) = &self.plant_report {
            writeln!(f, "  slave link                 {r}")?;
        }
        writeln!(
            f,
            "  two-port energy            worst net output {:+.3e} J of {:.3e} J exchanged; \
             passivity layer withheld {:.3e} J (predicted), discarded {:.3e} J",
            self.worst_net_output, self.exchanged, self.withheld, self.dissipated
        )?;
        writeln!(f, "  slave swing, last 0.5 s    {:.3e} m", self.late_swing)?;
        for w in &self.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        Ok(())
    }
}

/// What a teleoperation run produced.
pub struct TeleopResult {
    /// The master's log.
    pub master_log: Log,
    /// The slave's log.
    pub slave_log: Log,
    /// The pair's log.
    pub pair: PairLog,
    /// The figures.
    pub summary: TeleopSummary,
    /// Wall-clock time of the stepping loop.
    pub elapsed: Duration,
}

/// One robot: its plant, its servo, and its buffers.
struct Arm<P: Plant> {
    plant: P,
    servo: Box<dyn ServoCommands>,
    /// The measured state (velocity filter; a closed arm's unmeasured passive joints closed).
    reader: StateReader,
    /// The tree's kinematics, for the tool state: the reader's state is the whole tree's,
    /// passive joints and loops closed included, so no closure is solved to read it.
    kinematics: TreeView,
    tool: ambf_control::ToolFrame,
    tau: Vec<f64>,
    /// The commands in flight through the plant's latency: what `transmit` returns acts
    /// over the next period.
    in_flight: DelayLine,
    /// The command that acted over the last period.
    acted: Vec<f64>,
    /// The plant's step, for the wrench estimate's inertial term.
    step: PlantStep,
}

fn arm<P: Plant>(s: &crate::spec::Scenario, plant: P) -> Result<Arm<P>, ScenarioError> {
    let fail = |e: String| ScenarioError::file(&s.path, format!("robot `{}`: {e}", s.name));
    let pm = plant.model();
    if pm.nv != s.model.nv || !pm.joint_names().eq(s.model.joint_names()) {
        return Err(fail(format!(
            "the plant ({}) has the joints [{}], the robot's model [{}]",
            plant.describe(),
            pm.joint_names().collect::<Vec<_>>().join(", "),
            s.model.joint_names().collect::<Vec<_>>().join(", ")
        )));
    }
    let model = s.controller_model.clone();
    // Servo gains matter only for the position servos; the wrench servo ignores them.
    let gains = ServoGains::for_loops(&model, s.controller_loops, &s.tool, &s.q0, 1.0)
        .map_err(|e| fail(e.to_string()))?;
    let mut servo =
        servo_for(model, s.controller_loops, s.tool, gains).map_err(|e| fail(e.to_string()))?;
    servo.set_gravity_compensation(true);
    let n = s.model.nv;
    let period = plant.period();
    let damping_factor = if s.sim.body_damping {
        s.model
            .uniform_body_damping_factor(period)
            .map_err(|e| fail(format!("the wrench estimate: {e}")))?
    } else {
        1.0
    };
    Ok(Arm {
        in_flight: DelayLine::new(plant.latency_steps(), &vec![0.0; n]),
        plant,
        servo,
        reader: StateReader::new(&s.model, &s.q0, &s.qd0, s.velocity_filter),
        kinematics: TreeView::new(s.model.clone()),
        tool: s.tool,
        tau: vec![0.0; n],
        acted: vec![0.0; n],
        step: PlantStep {
            period,
            damping_factor,
        },
    })
}

impl<P: Plant> Arm<P> {
    /// Reads the plant; the tool state, and whether the law may act on the measurement.
    fn measure(&mut self) -> Result<(ToolState, bool), String> {
        let max_age = self.plant.max_state_age();
        let (_, usable) = self
            .reader
            .read(&mut self.plant, max_age)
            .map_err(|e| format!("the measurement failed: {e}"))?;
        let st = ambf_control::teleoperation::tool_state(
            &mut self.kinematics,
            &self.tool,
            &self.reader.q,
            &self.reader.qd,
        )
        .map_err(|e| e.to_string())?;
        Ok((st, usable))
    }

    /// The tool's inverse task inertia at the state measured (the loops' mobility on a
    /// closed arm), for the passivity layer's prediction.
    fn mobility(&mut self) -> Result<Mat6, String> {
        self.servo
            .tool_mobility(&self.reader.q, &self.reader.qd)
            .map_err(|e| e.to_string())
    }

    /// Commands `wrench` at the tool (gravity compensation added) for the state measured, or
    /// the safe output for a measurement the law must not use.
    fn command(&mut self, wrench: &Vec6, t: f64, usable: bool) -> Result<ControlStatus, String> {
        let (q, qd) = (&self.reader.q, &self.reader.qd);
        if !usable {
            return Ok(self
                .servo
                .safe_output(q, &mut self.tau, SafeReason::StaleState));
        }
        self.servo
            .servo_cf(*wrench, WrenchFrame::Spatial, q)
            .map_err(|e| e.to_string())?;
        let state = RobotState {
            t,
            q,
            qd,
            wrench_ext: None,
        };
        self.servo
            .update(&state, &mut self.tau)
            .map_err(|e| e.to_string())
    }

    /// The command a robot at rest has been receiving before the loop starts.
    fn hold(&mut self) -> Result<(), PlantError> {
        self.in_flight.fill(&self.tau);
        self.acted.copy_from_slice(&self.tau);
        self.plant.hold(&self.tau)
    }

    /// Sends the command and advances one period; books which command acted over it.
    fn step(&mut self) -> Result<(), PlantError> {
        self.plant.step(&self.tau)?;
        let acting = self.in_flight.transmit(&self.tau);
        self.acted.copy_from_slice(acting);
        Ok(())
    }

    /// The environment's wrench on the tool, estimated from the command that acted over the
    /// last period (see `ambf_control::WrenchEstimator`).
    fn estimate(&mut self) -> Result<Vec6, String> {
        self.servo
            .estimate_tool_wrench(
                &self.reader.q,
                &self.reader.qd,
                &self.acted,
                Some(self.step),
            )
            .map_err(|e| e.to_string())
    }
}

fn v3(v: &Vec6) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// Runs the scenario (for `opts.duration` if given) in the built-in simulator.
pub fn run_teleoperation(
    s: &TeleopScenario,
    opts: &RunOptions,
) -> Result<TeleopResult, ScenarioError> {
    run_teleoperation_on(s, simulated_plant(&s.slave)?, opts)
}

/// One robot's log row.
#[allow(clippy::too_many_arguments)]
fn log_row<P: Plant>(
    log: &mut Log,
    a: &Arm<P>,
    status: ControlStatus,
    tool: &ToolState,
    t: f64,
    q_des: &[f64],
    x_des: Vec3,
    f_task: Vec6,
    f_ext: Vec3,
    f_contact: Vec3,
) -> Result<(), String> {
    log.push(Row {
        t,
        q: &a.reader.q,
        qd: &a.reader.qd,
        tau: &a.tau,
        q_des,
        x_des,
        x: tool.pose.trans,
        v_des: Vec3::zeros(),
        v: v3(&tool.twist),
        orientation_error: 0.0,
        f_ext,
        f_contact,
        sensor: Vec6::zeros(),
        f_task,
        safe: status.safe.is_some(),
        saturated: status.saturated,
    })
}

/// Runs the scenario with the slave on `slave` (the built-in simulator, AMBF, any plant with
/// the slave model's joints and the scenario's `dt` as its period); the master is the
/// built-in simulator with the scripted hand. The slave starts wherever the plant has it
/// (bring it to the scenario's initial state first with [`crate::approach`]); the mapping
/// engages at the measured start.
pub fn run_teleoperation_on<S: Plant>(
    s: &TeleopScenario,
    slave: S,
    opts: &RunOptions,
) -> Result<TeleopResult, ScenarioError> {
    let path = &s.path;
    let err = |e: String| ScenarioError::file(path, e);
    let dt = s.master.sim.dt;
    if (slave.period() - dt).abs() > 1e-12 * dt {
        return Err(err(format!(
            "the slave's plant ({}) runs at {} s, the scenario at dt = {dt} s",
            slave.describe(),
            slave.period()
        )));
    }
    let contact_measured = slave.forces().is_some();
    let reflecting = s.architecture == ambf_control::teleoperation::Architecture::ForceReflecting;
    if reflecting && s.environment == EnvironmentWrench::Measured && !contact_measured {
        return Err(err(format!(
            "`teleoperation.environment_wrench` is `measured`, but the slave's plant ({}) \
             measures no contact force: set it to `estimated` (from the slave's efforts) or \
             `coupling`",
            slave.describe()
        )));
    }
    let slave_plant = slave.describe();
    // The master's plant carries the hand's mass at the handle (the master's controller does
    // not know it).
    let mut master_plant = simulated_plant(&s.master)?;
    if s.hand.mass > 0.0 {
        let tool = s.master.tool;
        let mut model = (*s.master.model).clone();
        Hand::add_mass_to(&mut model, tool.link, tool.placement.trans, s.hand.mass);
        let mut scenario = s.master.clone();
        scenario.model = std::sync::Arc::new(model);
        master_plant = simulated_plant(&scenario)?;
    }
    let (mut m, mut sl) = (arm(&s.master, master_plant)?, arm(&s.slave, slave)?);
    let duration = opts.duration.unwrap_or(s.duration);
    let steps = (duration / dt).round().max(1.0) as usize;
    let (m0, _) = m.measure().map_err(&err)?;
    let (s0, usable) = sl.measure().map_err(&err)?;
    if !usable {
        return Err(err(format!(
            "the slave's plant ({slave_plant}) has no usable measurement to engage from"
        )));
    }
    // The camera's axes are the scenario's (the slave's world frame by default); the
    // console's are turned so that the two tools are aligned in the camera frame at the start
    // (the dVRK aligns the master before it engages).
    let camera_from_slave = s.camera.transpose();
    let camera_from_master = camera_from_slave * s0.pose.rot * m0.pose.rot.transpose();
    let mapping = TeleopMapping {
        camera_from_master,
        camera_from_slave,
        motion_scale: s.motion_scale,
        force_scale: s.force_scale,
        alignment_tolerance: 1e-6,
    };
    let latency = (m.plant.latency_steps(), sl.plant.latency_steps());
    let settings = BilateralSettings {
        mapping,
        architecture: s.architecture,
        coupling: s.coupling,
        passivity: s.passivity,
        delay_master_to_slave: s.delays.0,
        delay_slave_to_master: s.delays.1,
        plant_latency: latency,
    };
    let mut tele = Bilateral::new(settings, &m0, &s0);
    tele.engage(&m0.pose, &s0.pose)
        .map_err(|e| err(e.to_string()))?;
    // The hand on the master's handle (its tool), moving in the camera frame.
    let hand = Hand::moving(
        m0.pose,
        camera_from_master.transpose() * s.hand.offset,
        s.hand.start,
        s.hand.duration,
        s.hand.stiffness,
        s.hand.damping,
    )
    .with_mass(s.hand.mass, s.master.model.gravity);
    let tool_m = s.master.tool;
    let hand_index = s.master.disturbances.len();
    m.plant
        .add_disturbance(Disturbance::force(
            tool_m.link,
            tool_m.placement.trans,
            Vec3::zeros(),
            0.0,
            f64::INFINITY,
        ))
        .map_err(|e| err(e.to_string()))?;
    let held = |sc: &crate::spec::Scenario, e: PlantError| {
        ScenarioError::file(&sc.path, format!("holding the start: {e}"))
    };
    m.command(&Vec6::zeros(), 0.0, true).map_err(&err)?;
    m.hold().map_err(|e| held(&s.master, e))?;
    sl.command(&Vec6::zeros(), 0.0, true).map_err(&err)?;
    sl.hold().map_err(|e| held(&s.slave, e))?;
    let names = |sc: &crate::spec::Scenario| -> Vec<String> {
        sc.model.joint_names().map(str::to_string).collect()
    };
    let mut master_log = Log::for_rows(&names(&s.master), steps).map_err(&err)?;
    let mut slave_log = Log::for_rows(&names(&s.slave), steps).map_err(&err)?;
    let mut pair = PairLog {
        header: PAIR_COLUMNS.iter().map(|c| c.to_string()).collect(),
        data: LogStorage::for_values(steps.saturating_mul(PairLog::width())).map_err(&err)?,
        rows: 0,
    };
    let ratio = s.motion_scale / s.force_scale;
    let mut meter = PortEnergyMeter::new(latency, ratio);
    let estimating = s.environment == EnvironmentWrench::Estimated;
    let mut estimate_filter = VelocityFilterState::new(
        s.estimate_lowpass_hz
            .map_or(VelocityFilter::Raw, |cutoff_hz| VelocityFilter::LowPass {
                cutoff_hz,
            }),
        6,
    );
    let mut estimate = Vec6::zeros();
    let (mut sq, mut worst_track) = (0.0, 0.0f64);
    let (mut felt_sum, mut contact_sum, mut estimate_sum, mut tail) =
        (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0usize);
    let late_window = 500.min(steps);
    let mut late: Vec<Vec3> = Vec::with_capacity(late_window);
    let mut last_slave = s0.pose.trans;
    let mut row = vec![0.0; PairLog::width()];
    let start = Instant::now();
    let mut done = 0;
    let mut stale_steps = 0;
    let mut previous: Option<(Vec6, Vec6)> = None;
    let mut mobility = (None, None);
    let mobility_periods = ((MOBILITY_INTERVAL / dt).round() as usize).max(1);
    let (mut ms, mut ss, mut slave_usable) = (m0, s0, true);
    for k in 0..steps {
        let t = k as f64 * dt;
        if k > 0 {
            (ms, _) = m.measure().map_err(&err)?;
            (ss, slave_usable) = sl.measure().map_err(&err)?;
        }
        // The last period's wrenches, with the twists they produced.
        if let Some((fm, fs)) = previous {
            meter.record(&fm, &ms.twist, &fs, &ss.twist, dt);
        }
        let contact: Vec3 = sl.plant.forces().map_or(Vec3::zeros(), |f| f.contact);
        if estimating && slave_usable && k > 0 {
            estimate = sl.estimate().map_err(&err)?;
            estimate_filter.apply(estimate.as_mut_slice(), dt);
        }
        let env = match s.environment {
            EnvironmentWrench::Measured => {
                Some(Vec6::new(contact.x, contact.y, contact.z, 0.0, 0.0, 0.0))
            }
            EnvironmentWrench::Estimated => Some(estimate),
            EnvironmentWrench::Coupling => None,
        };
        if s.passivity.is_some() && k % mobility_periods == 0 {
            mobility = (
                Some(m.mobility().map_err(&err)?),
                Some(sl.mobility().map_err(&err)?),
            );
        }
        (ms.mobility, ss.mobility) = mobility;
        let out = tele.step(&ms, &ss, env.as_ref(), dt);
        // The hand's spring–damper (what the operator feels), and the force that carries the
        // hand's weight.
        let hw = hand.wrench(t, &ms.pose, &ms.twist);
        m.plant
            .set_disturbance_wrench(hand_index, hand.applied(t, &ms.pose, &ms.twist))
            .map_err(|e| err(e.to_string()))?;
        let st_m = m.command(&out.master, t, true).map_err(&err)?;
        let st_s = sl.command(&out.slave, t, slave_usable).map_err(&err)?;
        if !slave_usable {
            stale_steps += 1;
        }
        let fail = |who: &str, e: PlantError| err(format!("the {who} failed at t = {t:.4} s: {e}"));
        m.step().map_err(|e| fail("master", e))?;
        let interrupted = match sl.step() {
            Ok(()) => None,
            Err(PlantError::Interrupted(why)) => Some(why),
            Err(e) => return Err(fail("slave", e)),
        };
        previous = Some((out.master, out.slave));
        // The logs.
        let dm = camera_from_master * (ms.pose.trans - m0.pose.trans);
        let ds = camera_from_slave * (ss.pose.trans - s0.pose.trans);
        let track = ds - s.motion_scale * dm;
        sq += track.norm_squared();
        worst_track = worst_track.max(track.norm());
        let felt = -(camera_from_master * hw.lin);
        let contact_cam = camera_from_slave * contact;
        let estimate_cam = camera_from_slave * v3(&estimate);
        let x_des = out.slave_target.map_or(ss.pose.trans, |p| p.trans);
        let hand_target = hand.target(t);
        log_row(
            &mut master_log,
            &m,
            st_m,
            &ms,
            t,
            &s.master.q0,
            hand_target.trans,
            out.master,
            hw.lin,
            Vec3::zeros(),
        )
        .map_err(&err)?;
        log_row(
            &mut slave_log,
            &sl,
            st_s,
            &ss,
            t,
            &s.slave.q0,
            x_des,
            out.slave,
            Vec3::zeros(),
            contact,
        )
        .map_err(&err)?;
        let e = meter.energy();
        let fm = camera_from_master * v3(&out.master);
        let fs = camera_from_slave * v3(&out.slave);
        let dm_scaled = s.motion_scale * dm;
        let values = [
            t,
            ds.x,
            ds.y,
            ds.z,
            dm_scaled.x,
            dm_scaled.y,
            dm_scaled.z,
            track.x,
            track.y,
            track.z,
            track.norm(),
            felt.x,
            felt.y,
            felt.z,
            contact_cam.x,
            contact_cam.y,
            contact_cam.z,
            estimate_cam.x,
            estimate_cam.y,
            estimate_cam.z,
            fm.x,
            fm.y,
            fm.z,
            fs.x,
            fs.y,
            fs.z,
            e.0.input,
            e.0.output,
            e.1.input,
            e.1.output,
            meter.net_output(),
            tele.master_tank.level,
            tele.slave_tank.level,
        ];
        row.copy_from_slice(&values);
        pair.data.extend(&row).map_err(&err)?;
        pair.rows += 1;
        if k + 300 >= steps {
            felt_sum += felt;
            contact_sum += contact_cam;
            estimate_sum += estimate_cam;
            tail += 1;
        }
        last_slave = ss.pose.trans;
        if k + late_window >= steps {
            late.push(ss.pose.trans);
        }
        done = k + 1;
        if !ss
            .pose
            .trans
            .iter()
            .chain(ms.pose.trans.iter())
            .chain(estimate.iter())
            .all(|x| x.is_finite())
        {
            return Err(err(format!("the state became non-finite at t = {t:.4} s")));
        }
        if let Some(why) = interrupted {
            return Err(err(format!("the slave's plant was {why} at t = {t:.4} s")));
        }
    }
    if let Some((fm, fs)) = previous {
        let ((ms, _), (ss, _)) = (m.measure().map_err(&err)?, sl.measure().map_err(&err)?);
        meter.record(&fm, &ms.twist, &fs, &ss.twist, dt);
    }
    let elapsed = start.elapsed();
    let tail = tail.max(1) as f64;
    let contact_force = (contact_sum / tail).norm();
    let felt_force = (felt_sum / tail).norm();
    let mut warnings: Vec<String> = s
        .master
        .warnings
        .iter()
        .map(|w| format!("{}: {w}", s.master_name))
        .collect();
    warnings.extend(
        s.slave
            .warnings
            .iter()
            .map(|w| format!("{}: {w}", s.slave_name)),
    );
    let summary = TeleopSummary {
        name: s.name.clone(),
        setup: format!(
            "{} ({} = master, {} = slave), motion scale {}, force scale {}, delay {}/{} steps, \
             plant latency {}/{} steps, passivity {}, environment wrench {}",
            s.architecture.name(),
            s.master_name,
            s.slave_name,
            s.motion_scale,
            s.force_scale,
            s.delays.0,
            s.delays.1,
            latency.0,
            latency.1,
            s.passivity.map_or("off".to_string(), |p| format!(
                "tanks (cap {} J, share {})",
                p.cap, p.share
            )),
            match (s.environment, s.estimate_lowpass_hz) {
                (EnvironmentWrench::Measured, _) => "measured".to_string(),
                (EnvironmentWrench::Coupling, _) => "the coupling's".to_string(),
                (EnvironmentWrench::Estimated, None) => "estimated from efforts".to_string(),
                (EnvironmentWrench::Estimated, Some(hz)) =>
                    format!("estimated from efforts, low-pass {hz} Hz"),
            } + if reflecting || s.environment == EnvironmentWrench::Coupling {
                ""
            } else {
                " (logged; position-position renders the coupling)"
            }
        ),
        steps: done,
        duration: done as f64 * dt,
        tracking_rms: (sq / done.max(1) as f64).sqrt(),
        tracking_max: worst_track,
        slave_travel: (last_slave - s0.pose.trans).norm(),
        contact_force,
        felt_force,
        force_ratio: (contact_measured && contact_force > 1e-6)
            .then(|| felt_force / (s.force_scale * contact_force)),
        contact_measured,
        estimated_force: estimating.then(|| (estimate_sum / tail).norm()),
        slave_plant,
        stale_steps,
        plant_report: sl.plant.report(),
        worst_net_output: meter.worst_net_output(),
        exchanged: meter.exchanged(),
        late_swing: late
            .iter()
            .map(|p| (p - last_slave).norm())
            .fold(0.0, f64::max),
        dissipated: tele.master_tank.dissipated + tele.slave_tank.dissipated,
        withheld: tele.master_tank.withheld + tele.slave_tank.withheld,
        warnings,
    };
    Ok(TeleopResult {
        master_log,
        slave_log,
        pair,
        summary,
        elapsed,
    })
}
