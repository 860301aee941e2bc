//! The latency margin of a scenario along its run: the law linearised (without compensation)
//! at states the run passes through, not only at its start — a disturbance or a contact
//! moves the operating point, and the margin with it (docs/latency.md).
use crate::error::ScenarioError;
use crate::runner::{run_scenario, RunOptions};
use crate::spec::Scenario;
use ambf_simulation::LatencyMargin;
use std::fmt;

/// The margins at sampled states of a scenario's zero-latency run.
#[derive(Clone, Debug)]
pub struct LatencyCheck {
    /// The scenario's name.
    pub name: String,
    /// Its configured latency (steps) and compensation.
    pub latency_steps: usize,
    /// The compensation the scenario runs with.
    pub compensation: ambf_simulation::LatencyCompensation,
    /// Per sampled time (s): the margin there.
    pub points: Vec<(f64, LatencyMargin)>,
}

impl LatencyCheck {
    /// Runs `s` without latency (the motion its law is meant to give) and linearises the
    /// uncompensated loop at `samples` evenly spaced logged states (the first and the last
    /// among them), searching up to `max_latency` steps.
    pub fn run(s: &Scenario, samples: usize, max_latency: usize) -> Result<Self, ScenarioError> {
        let mut ideal = s.clone();
        ideal.sim.latency_steps = 0;
        let r = run_scenario(ideal, &RunOptions::default())?;
        let log = &r.log;
        let rows = log.rows();
        let samples = samples.clamp(1, rows.max(1));
        let mut points = Vec::with_capacity(samples);
        for i in 0..samples {
            let row = match samples {
                1 => 0,
                _ => i * (rows - 1) / (samples - 1),
            };
            let (t, q, qd) = log.state(row);
            points.push((t, s.latency_margin_at(&q, &qd, t, max_latency)?));
        }
        Ok(Self {
            name: s.name.clone(),
            latency_steps: s.sim.latency_steps,
            compensation: s.latency_compensation,
            points,
        })
    }

    /// The sampled point with the smallest margin.
    pub fn worst(&self) -> Option<&(f64, LatencyMargin)> {
        self.points
            .iter()
            .min_by_key(|(_, m)| m.max_stable.map_or(-1, |l| l as i64))
    }

    /// Whether the configured latency is beyond the margin somewhere along the run while
    /// compensation is off (what `--strict` refuses).
    pub fn fails(&self) -> bool {
        self.compensation == ambf_simulation::LatencyCompensation::Off
            && self
                .points
                .iter()
                .any(|(_, m)| !m.is_stable(self.latency_steps))
    }
}

impl fmt::Display for LatencyCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: latency_steps {}, compensation {}; margin of the law without compensation:",
            self.name, self.latency_steps, self.compensation
        )?;
        writeln!(
            f,
            "  {:>8}  {:>9}  {:>11}  fails first",
            "t (s)", "stable ≤", "|λ| at L"
        )?;
        for (t, m) in &self.points {
            let stable = match (m.max_stable, m.capped) {
                (Some(l), true) => format!("≥ {l}"),
                (Some(l), false) => format!("{l}"),
                (None, _) => "none".to_string(),
            };
            let at_l = m
                .spectral_radius
                .get(self.latency_steps)
                .map_or("> 1 below L".to_string(), |r| format!("{r:.6}"));
            let mode = m
                .critical
                .as_ref()
                .map_or("-".to_string(), |c| c.to_string());
            writeln!(f, "  {t:>8.3}  {stable:>9}  {at_l:>11}  {mode}")?;
        }
        if let Some((t, m)) = self.worst() {
            writeln!(f, "  smallest margin at t = {t:.3} s: {m}")?;
        }
        let verdict = match (self.fails(), self.compensation) {
            (true, _) => format!(
                "latency_steps {} is beyond the margin: the plain loop loses stability (the \
                 predictor, `latency_compensation: predictor`, compensates it)",
                self.latency_steps
            ),
            (false, ambf_simulation::LatencyCompensation::Off) => format!(
                "latency_steps {} is within the margin at every sampled state",
                self.latency_steps
            ),
            (false, c) => format!(
                "the scenario runs with {c}: with its model exact the loop is the zero-latency one"
            ),
        };
        writeln!(f, "  {verdict}")
    }
}
