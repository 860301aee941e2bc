//! The plant seam: what a control loop needs of a robot, whether simulated (the built-in
//! [`Simulator`]), real (AMBF or a dVRK arm over ROS), or stepped from Python.
//!
//! A plant measures the joint state (in SI joint coordinates, model order, with the time it
//! was taken), takes joint efforts, and advances — or waits — one control period. A real
//! link's measurement may be stale (no new message this period), partial (a closed arm's
//! passive joints are not published) or missing; [`Measurement`] says which, and the loop
//! decides what to do with it. Nothing in the runner, the log, the summaries or the plots
//! depends on which plant it drives.
use crate::error::SimError;
use crate::simulator::Simulator;
use ambf_model::Model;
use ambf_spatial::{Force, Se3, Vec3};
use std::time::{Duration, Instant};

/// How current a measurement is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Freshness {
    /// Taken since the last command was sent.
    Fresh,
    /// No new measurement arrived this period; the values are `age` seconds old.
    Stale {
        /// Age of the values (s).
        age: f64,
    },
    /// There is no measurement (none arrived yet, or the link was lost).
    Missing,
}

/// A plant's measurement of the joint state.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// The plant's time of the measurement (s).
    pub t: f64,
    /// Joint positions (rad or m), model order.
    pub q: &'a [f64],
    /// Joint velocities (rad/s or m/s), model order.
    pub qd: &'a [f64],
    /// The joints whose `q` and `qd` were not measured (model indices; a closed arm's passive
    /// joints). Their entries hold the plant's last estimate and are to be completed from
    /// the loop closure.
    pub unmeasured: &'a [usize],
    /// Whether the values are current.
    pub freshness: Freshness,
}

/// What a plant knows of the forces that acted on the robot during the last period: the
/// ground truth of a simulator (a real link knows none of it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantForces {
    /// Sum of the contact forces of the obstacles on the robot (N, world axes).
    pub contact: Vec3,
    /// Sum of the external disturbance forces (N, world axes).
    pub external: Vec3,
}

/// Errors of a plant: the simulator's, or a link's (transport, protocol, timeouts).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The built-in simulator refused an input or diverged; the source is its error.
    #[error("{0}")]
    Simulation(#[from] SimError),
    /// A link to a real plant failed.
    #[error("{0}")]
    Link(String),
    /// The operator stopped the plant (Ctrl-C); the plant has been left safe. The loop ends
    /// here and keeps what it logged.
    #[error("interrupted: {0}")]
    Interrupted(String),
}

/// A robot a control loop drives, one control period at a time.
pub trait Plant {
    /// A short description for logs and summaries (`built-in simulator`, `AMBF at /ambf/env`).
    fn describe(&self) -> String;
    /// The robot's model: states and efforts are in its joint order.
    fn model(&self) -> &Model;
    /// The control period (s).
    fn period(&self) -> f64;
    /// The oldest measurement (s) the law may act on; an older one gets the safe output
    /// (default: two periods; a link with jitter allows more).
    fn max_state_age(&self) -> f64 {
        2.0 * self.period()
    }
    /// The command latency (control periods): a command sent at step k acts from step k + L
    /// (0 for an ideal actuator; the loop's [`crate::LatencyCompensator`] predicts over it).
    fn latency_steps(&self) -> usize {
        0
    }
    /// The joints whose efforts act (model indices); the others have no motor (a closed
    /// arm's passive joints) and the loop sends them zero.
    fn actuated(&self) -> &[usize];
    /// The latest measurement.
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError>;
    /// The command the robot has been receiving before the loop starts (a robot at rest at
    /// t = 0 has been receiving it): it fills any command latency of the plant.
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError>;
    /// Sends the joint efforts `tau` (length nv, model order) and advances, or waits, one
    /// control period.
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError>;
    /// The forces that acted during the last period, where the plant knows them.
    fn forces(&self) -> Option<PlantForces> {
        None
    }
    /// A force/torque sensor at `placement` on `link`: the external wrench on that link during
    /// the last period, `[f; n]` in world axes, moment about the sensor origin; `None` where the
    /// plant has no such sensor.
    fn sensor_wrench(&self, _link: usize, _placement: &Se3) -> Option<Force> {
        None
    }
    /// What the plant has to say about the run when it ends (a link's timing and faults),
    /// for the summary; `None` for a plant with nothing to add.
    fn report(&self) -> Option<String> {
        None
    }
}

impl Plant for Simulator {
    fn describe(&self) -> String {
        "built-in simulator".to_string()
    }
    fn model(&self) -> &Model {
        Simulator::model(self)
    }
    fn period(&self) -> f64 {
        self.options().dt
    }
    fn latency_steps(&self) -> usize {
        self.options().latency_steps
    }
    fn actuated(&self) -> &[usize] {
        Simulator::actuated(self)
    }
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError> {
        Ok(Measurement {
            t: self.t(),
            q: self.q(),
            qd: self.qd(),
            unmeasured: &[],
            freshness: Freshness::Fresh,
        })
    }
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        Ok(self.hold_command(tau)?)
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        Simulator::step(self, tau)?;
        Ok(())
    }
    fn forces(&self) -> Option<PlantForces> {
        let contact = self.contact_reports().iter().map(|c| c.force).sum();
        // The disturbances that acted during the last step.
        let t = self.last_step_start();
        let external = self
            .disturbances()
            .iter()
            .filter(|d| d.is_active(t))
            .map(|d| d.wrench.lin)
            .sum();
        Some(PlantForces { contact, external })
    }
    fn sensor_wrench(&self, link: usize, placement: &Se3) -> Option<Force> {
        Simulator::sensor_wrench(self, link, placement).ok()
    }
}

/// Any plant paced to wall-clock time: each step returns no earlier than one period after the
/// previous one (for watching a simulated run in real time, or a free-running peer).
pub struct Paced<P: Plant> {
    /// The paced plant.
    pub plant: P,
    start: Option<Instant>,
    steps: u32,
}

impl<P: Plant> Paced<P> {
    /// Paces `plant` from its first step on.
    pub fn new(plant: P) -> Self {
        Self {
            plant,
            start: None,
            steps: 0,
        }
    }
}

impl<P: Plant> Plant for Paced<P> {
    fn describe(&self) -> String {
        format!("{} (paced to wall-clock time)", self.plant.describe())
    }
    fn model(&self) -> &Model {
        self.plant.model()
    }
    fn period(&self) -> f64 {
        self.plant.period()
    }
    fn max_state_age(&self) -> f64 {
        self.plant.max_state_age()
    }
    fn latency_steps(&self) -> usize {
        self.plant.latency_steps()
    }
    fn actuated(&self) -> &[usize] {
        self.plant.actuated()
    }
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError> {
        self.plant.measure()
    }
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        self.plant.hold(tau)
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        let start = *self.start.get_or_insert_with(Instant::now);
        self.plant.step(tau)?;
        self.steps = self.steps.saturating_add(1);
        let target = Duration::from_secs_f64(self.steps as f64 * self.plant.period());
        if let Some(wait) = target.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        Ok(())
    }
    fn forces(&self) -> Option<PlantForces> {
        self.plant.forces()
    }
    fn sensor_wrench(&self, link: usize, placement: &Se3) -> Option<Force> {
        self.plant.sensor_wrench(link, placement)
    }
    fn report(&self) -> Option<String> {
        self.plant.report()
    }
}
