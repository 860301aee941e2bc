//! Numbers that summarise a run: tracking errors, drift, settling, forces, and the steady
//! displacement under a constant force against F/K.
use crate::log::Log;
use crate::spec::Scenario;
use ambf_control::ControllerSpec;
use std::fmt;

/// Steady displacement along one axis under a constant disturbance force at the tool.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// The disturbance (index into the scenario's `disturbances`).
    pub disturbance: usize,
    /// 0, 1, 2 = x, y, z.
    pub axis: usize,
    /// F: the disturbance force along the axis (N).
    pub force: f64,
    /// K: the Cartesian stiffness along the axis (N/m).
    pub stiffness: f64,
    /// F/K (m).
    pub predicted: f64,
    /// x − x_des at the end of the force window (m).
    pub measured: f64,
    /// |measured − predicted| / |predicted| (%).
    pub error_percent: f64,
    /// Time at which it was measured (s): the last logged step before the force ends.
    pub t: f64,
}

/// The numbers that summarise one run ([`Summary::compute`]); `Display` prints them as the
/// CLI's `summary.txt`.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// The scenario's name.
    pub name: String,
    /// The plant the run drove (`built-in simulator`, …).
    pub plant: String,
    /// Why the run ended before its duration (the plant was interrupted), if it did.
    pub stopped_early: Option<String>,
    /// The plant's own report (a link's timing and faults), if it has one.
    pub plant_report: Option<String>,
    /// The controller's type name (`cartesian_impedance`, …).
    pub controller: String,
    /// Control steps logged.
    pub steps: usize,
    /// Simulated duration: steps · dt (s).
    pub duration: f64,
    /// Joint tracking: the largest per-joint RMS of q_des − q (rad or m).
    pub joint_rms: f64,
    /// Joint tracking: the largest |q_des − q| (rad or m).
    pub joint_max: f64,
    /// Tool position tracking: RMS of |x_des − x| (m).
    pub cartesian_rms: f64,
    /// Tool position tracking: max of |x_des − x| (m).
    pub cartesian_max: f64,
    /// The largest orientation error (rad).
    pub orientation_max: f64,
    /// max |q − q0| over joints and time (rad or m).
    pub drift: f64,
    /// max |q − q0| over time, per joint.
    pub drift_per_joint: Vec<f64>,
    /// Hold scenario (the drift is the measure).
    pub hold: bool,
    /// Time after the last event (end of the reference or a disturbance switching) until the
    /// tracking error stays within 2 % of its excursion about its final value.
    pub settling_time: Option<f64>,
    /// The largest magnitude of the obstacles' total contact force (N).
    pub peak_contact_force: f64,
    /// The magnitude of the contact force at the last step (N).
    pub final_contact_force: f64,
    /// The largest magnitude of the total disturbance force (N).
    pub peak_external_force: f64,
    /// The largest magnitude of the task force (N; Cartesian impedance only).
    pub peak_task_force: f64,
    /// The largest magnitude of the sensed force (N).
    pub peak_sensor_force: f64,
    /// Per constant disturbance force at the tool and axis, the steady displacement vs F/K
    /// (Cartesian impedance only).
    pub steady: Vec<SteadyState>,
    /// Steps in which the safe output replaced the law.
    pub safe_steps: usize,
    /// Steps in which an effort was clamped.
    pub saturated_steps: usize,
    /// The plant's command latency (control periods).
    pub latency_steps: usize,
    /// The latency compensation that acted (`None` without latency or with it off).
    pub latency_compensation: Option<String>,
    /// The loop's velocity filter on the measured velocities (`None`: raw).
    pub velocity_filter: Option<String>,
    /// The law's latency margin without compensation at the initial state (with latency
    /// only).
    pub latency_margin: Option<ambf_simulation::LatencyMargin>,
    /// The same at the run's last logged state (time, margin): a disturbance or a contact
    /// may have moved the operating point.
    pub latency_margin_final: Option<(f64, ambf_simulation::LatencyMargin)>,
    /// The scenario loader's warnings (e.g. a stiffness too high for the step).
    pub warnings: Vec<String>,
}

fn norm3(log: &Log, r: usize, c0: usize) -> f64 {
    (0..3)
        .map(|a| log.get(r, c0 + a).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl Summary {
    /// The summary of the run of `s` logged in `log`.
    pub fn compute(s: &Scenario, log: &Log) -> Summary {
        let c = &log.cols;
        let rows = log.rows();
        let n = c.n;
        let mut out = Summary {
            name: s.name.clone(),
            controller: s.controller.type_name().into(),
            steps: rows,
            duration: rows as f64 * s.sim.dt,
            hold: s.reference.is_hold(),
            drift_per_joint: vec![0.0; n],
            warnings: s.warnings.clone(),
            ..Summary::default()
        };
        if rows == 0 {
            return out;
        }
        let mut sq = vec![0.0; n];
        let mut sq_cart = 0.0;
        for r in 0..rows {
            for k in 0..n {
                let e = log.get(r, c.q_des(k)) - log.get(r, c.q(k));
                sq[k] += e * e;
                out.joint_max = out.joint_max.max(e.abs());
                // Drift from the first measured state (the scenario's q0 on the built-in
                // simulator; wherever a real plant was when the run began).
                let d = (log.get(r, c.q(k)) - log.get(0, c.q(k))).abs();
                out.drift_per_joint[k] = out.drift_per_joint[k].max(d);
            }
            let pe = log.get(r, c.pos_err());
            sq_cart += pe * pe;
            out.cartesian_max = out.cartesian_max.max(pe);
            out.orientation_max = out.orientation_max.max(log.get(r, c.orient_err()));
            out.peak_contact_force = out.peak_contact_force.max(norm3(log, r, c.f_contact(0)));
            out.peak_external_force = out.peak_external_force.max(norm3(log, r, c.f_ext(0)));
            out.peak_task_force = out.peak_task_force.max(norm3(log, r, c.f_task(0)));
            out.peak_sensor_force = out.peak_sensor_force.max(norm3(log, r, c.sensor(0)));
            out.safe_steps += usize::from(log.get(r, c.safe()) > 0.5);
            out.saturated_steps += usize::from(log.get(r, c.saturated()) > 0.5);
        }
        out.final_contact_force = norm3(log, rows - 1, c.f_contact(0));
        out.joint_rms = sq
            .iter()
            .map(|x| (x / rows as f64).sqrt())
            .fold(0.0, f64::max);
        out.cartesian_rms = (sq_cart / rows as f64).sqrt();
        out.drift = out.drift_per_joint.iter().copied().fold(0.0, f64::max);

        // Settling after the last event.
        let t_end = rows as f64 * s.sim.dt;
        let mut event = s.reference.end_time().min(t_end);
        for d in &s.disturbances {
            for te in [d.t_start, d.t_end] {
                if te < t_end && te > event {
                    event = te;
                }
            }
        }
        let signal = if s.controller.is_cartesian() {
            c.pos_err()
        } else {
            c.q_err()
        };
        let first = (0..rows).find(|&r| log.get(r, Log_T) >= event - 1e-12);
        if let Some(first) = first {
            let last = log.get(rows - 1, signal);
            let excursion = (first..rows)
                .map(|r| (log.get(r, signal) - last).abs())
                .fold(0.0, f64::max);
            let band = (0.02 * excursion).max(1e-9);
            let settled_from = (first..rows)
                .rev()
                .find(|&r| (log.get(r, signal) - last).abs() > band)
                .map_or(first, |r| r + 1);
            out.settling_time = Some((settled_from - first) as f64 * s.sim.dt);
        }

        // Steady displacement under constant forces at the tool vs F/K.
        if let ControllerSpec::CartesianImpedance { gains, .. } = &s.controller {
            for (i, d) in s.disturbances.iter().enumerate() {
                if !s.disturbance_at_tool[i] {
                    continue;
                }
                let te = d.t_end.min(t_end);
                let Some(r) = (0..rows).rev().find(|&r| log.get(r, Log_T) < te) else {
                    continue;
                };
                let f = d.wrench.lin;
                for a in 0..3 {
                    let k = gains.stiffness[a];
                    if f[a].abs() <= 1e-9 * f.norm() || k <= 0.0 {
                        continue;
                    }
                    let predicted = f[a] / k;
                    let measured = log.get(r, c.x(a)) - log.get(r, c.x_des(a));
                    out.steady.push(SteadyState {
                        disturbance: i,
                        axis: a,
                        force: f[a],
                        stiffness: k,
                        predicted,
                        measured,
                        error_percent: 100.0 * (measured - predicted).abs() / predicted.abs(),
                        t: log.get(r, Log_T),
                    });
                }
            }
        }
        out
    }
}

#[allow(non_upper_case_globals)]
const Log_T: usize = crate::log::Columns::T;

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} for {:.3} s ({} steps) on the {}",
            self.name, self.controller, self.duration, self.steps, self.plant
        )?;
        if let Some(why) = &self.stopped_early {
            writeln!(f, "  stopped early              {why}")?;
        }
        if let Some(report) = &self.plant_report {
            for (k, line) in report.lines().enumerate() {
                let label = if k == 0 { "plant link" } else { "" };
                writeln!(f, "  {label:<26} {line}")?;
            }
        }
        if let Some(v) = &self.velocity_filter {
            writeln!(f, "  velocity filter            {v}")?;
        }
        if self.latency_steps > 0 {
            let comp = self.latency_compensation.as_deref().unwrap_or("off");
            writeln!(
                f,
                "  latency                    {} steps, compensation: {comp}",
                self.latency_steps
            )?;
            if let Some(m) = &self.latency_margin {
                writeln!(f, "  margin, no compensation    at t = 0: {m}")?;
            }
            if let Some((t, m)) = &self.latency_margin_final {
                writeln!(f, "  {:<26} at t = {t:.3} s (last state): {m}", "")?;
            }
        }
        if self.hold {
            writeln!(f, "  drift max |q - q0|         {:.3e} rad", self.drift)?;
        }
        if self.controller == "cartesian_impedance" {
            writeln!(
                f,
                "  tool tracking              RMS {:.3e} m, max {:.3e} m, orientation max {:.3e} rad",
                self.cartesian_rms, self.cartesian_max, self.orientation_max
            )?;
        } else {
            writeln!(
                f,
                "  joint tracking             RMS {:.3e}, max {:.3e} (rad or m)",
                self.joint_rms, self.joint_max
            )?;
            writeln!(
                f,
                "  tool tracking              RMS {:.3e} m, max {:.3e} m",
                self.cartesian_rms, self.cartesian_max
            )?;
        }
        if let Some(ts) = self.settling_time {
            writeln!(f, "  settling time (2 %)        {ts:.3} s")?;
        }
        if self.peak_task_force > 0.0 {
            writeln!(
                f,
                "  peak feedback force        {:.3} N",
                self.peak_task_force
            )?;
        }
        if self.peak_contact_force > 0.0 {
            writeln!(
                f,
                "  contact force              peak {:.3} N, final {:.3} N",
                self.peak_contact_force, self.final_contact_force
            )?;
        }
        if self.peak_external_force > 0.0 {
            writeln!(
                f,
                "  peak external force        {:.3} N",
                self.peak_external_force
            )?;
        }
        for s in &self.steady {
            writeln!(
                f,
                "  displacement {} at force end {:+.6e} m vs F/K = {}/{} = {:+.6e} m (error {:.2e} %)",
                ["x", "y", "z"][s.axis],
                s.measured,
                s.force,
                s.stiffness,
                s.predicted,
                s.error_percent
            )?;
        }
        if self.safe_steps > 0 || self.saturated_steps > 0 {
            writeln!(
                f,
                "  safety                     {} safe-output steps, {} saturated steps",
                self.safe_steps, self.saturated_steps
            )?;
        }
        for w in &self.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        Ok(())
    }
}
