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

/// A time in seconds for messages: to the nanosecond, without the round-off digits of a sum
/// of steps (`3.1`, not `3.1000000000000014`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seconds(pub f64);

impl std::fmt::Display for Seconds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if !self.0.is_finite() {
            return write!(f, "{}", self.0);
        }
        let s = format!("{:.9}", self.0);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        f.write_str(if s == "-0" { "0" } else { s })
    }
}

#[cfg(test)]
mod tests {
    use super::Seconds;

    #[test]
    fn seconds_drop_round_off_digits() {
        let t: f64 = (0..31).map(|_| 0.1).sum();
        assert_ne!(t.to_string(), "3.1");
        assert_eq!(Seconds(t).to_string(), "3.1");
        assert_eq!(Seconds(0.0).to_string(), "0");
        assert_eq!(Seconds(-1e-12).to_string(), "0");
        assert_eq!(Seconds(0.001).to_string(), "0.001");
        assert_eq!(Seconds(12.5).to_string(), "12.5");
        assert_eq!(Seconds(f64::NAN).to_string(), "NaN");
    }
}
