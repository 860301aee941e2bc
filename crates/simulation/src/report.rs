//! What one step did.
use crate::contact::ContactReport;

/// The outcome of [`crate::Simulator::step`], borrowed from the simulator (no allocation).
#[derive(Clone, Copy, Debug)]
pub struct StepReport<'a> {
    /// Time at the end of the step.
    pub t: f64,
    /// The effort that acted during the step (after latency).
    pub applied_tau: &'a [f64],
    /// Per joint: whether it was stopped at a limit this step.
    pub limits_hit: &'a [bool],
    /// Per obstacle, in the order they were added.
    pub contacts: &'a [ContactReport],
}

impl StepReport<'_> {
    /// Indices of the joints stopped at a limit this step.
    pub fn limited_joints(&self) -> impl Iterator<Item = usize> + '_ {
        self.limits_hit
            .iter()
            .enumerate()
            .filter_map(|(j, h)| h.then_some(j))
    }
    /// `true` if any joint was stopped at a limit this step.
    pub fn any_limit(&self) -> bool {
        self.limits_hit.iter().any(|h| *h)
    }
}
