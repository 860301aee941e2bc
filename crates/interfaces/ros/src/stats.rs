//! The link's timing, kept without allocating per cycle: a histogram of 1 µs bins.
use std::fmt;
use std::time::Duration;

/// Bins of 1 µs up to this many µs; longer samples go to the last bin (and `max` keeps them).
const BINS: usize = 20_000;

/// A latency distribution: count, percentiles (to 1 µs), maximum.
#[derive(Clone)]
pub struct LatencyHistogram {
    bins: Vec<u32>,
    count: u64,
    max: Duration,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram {
            bins: vec![0; BINS],
            count: 0,
            max: Duration::ZERO,
        }
    }
}

impl LatencyHistogram {
    /// Adds one sample.
    pub fn record(&mut self, d: Duration) {
        let us = (d.as_micros() as usize).min(BINS - 1);
        self.bins[us] += 1;
        self.count += 1;
        self.max = self.max.max(d);
    }

    /// The number of samples.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The `p`-quantile (0 ≤ p ≤ 1) to the µs above it: the smallest bin edge with at least
    /// that share of the samples at or below it.
    pub fn quantile(&self, p: f64) -> Duration {
        if self.count == 0 {
            return Duration::ZERO;
        }
        let target = ((p.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (us, n) in self.bins.iter().enumerate() {
            seen += u64::from(*n);
            if seen >= target {
                return Duration::from_micros(us as u64 + 1);
            }
        }
        self.max
    }

    /// The largest sample.
    pub fn max(&self) -> Duration {
        self.max
    }
}

impl fmt::Display for LatencyHistogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.count == 0 {
            return write!(f, "no samples");
        }
        write!(
            f,
            "p50 {} µs, p99 {} µs, max {} µs ({} samples)",
            self.quantile(0.5).as_micros(),
            self.quantile(0.99).as_micros(),
            self.max.as_micros(),
            self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_distribution() {
        let mut h = LatencyHistogram::default();
        // 1..=100 µs, one sample each (+0.5 µs so that each falls inside its bin).
        for us in 1..=100u64 {
            h.record(Duration::from_nanos(us * 1000 - 500));
        }
        assert_eq!(h.count(), 100);
        assert_eq!(h.quantile(0.5), Duration::from_micros(50));
        assert_eq!(h.quantile(0.99), Duration::from_micros(99));
        assert_eq!(h.max(), Duration::from_nanos(99_500));
        assert_eq!(LatencyHistogram::default().quantile(0.5), Duration::ZERO);
    }
}
