//! Joint-velocity estimates from a real link's measurements. AMBF publishes each joint's
//! velocity as the float32 backward difference (q_k − q_{k−1}) / dt of Bullet's hinge angle
//! (docs/stepping.md §4, docs/ros_bridge.md §2): unbiased, but noisy at float32 resolution (a 6e-8 rad step in q is a
//! 6e-5 rad/s step in q̇ at 1 ms). A derivative gain multiplies that noise.
use std::f64::consts::PI;
use std::fmt;

/// How the loop turns the measured velocity into the one the law sees.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum VelocityFilter {
    /// The peer's velocity as published.
    #[default]
    Raw,
    /// First-order low pass `y ← y + α (x − y)`, `α = 1 − exp(−2π f_c Δt)` (the exact
    /// discretisation of `ẏ = 2π f_c (x − y)` under a held input): unity gain at rest, a lag
    /// of about 1 / (2π f_c) seconds.
    LowPass {
        /// Cut-off frequency (Hz).
        cutoff_hz: f64,
    },
}

impl VelocityFilter {
    /// Reads `raw`, `lowpass:HZ` (or `lowpass HZ`).
    pub fn parse(s: &str) -> Result<VelocityFilter, String> {
        let s = s.trim();
        if s == "raw" {
            return Ok(VelocityFilter::Raw);
        }
        let rest = s
            .strip_prefix("lowpass")
            .map(|r| r.trim_start_matches([':', ' ', '=']));
        match rest.map(str::parse::<f64>) {
            Some(Ok(f)) if f.is_finite() && f > 0.0 => Ok(VelocityFilter::LowPass { cutoff_hz: f }),
            Some(_) => Err(format!(
                "velocity filter `{s}`: the cut-off must be a positive number of Hz (lowpass:50)"
            )),
            None => Err(format!(
                "velocity filter `{s}`: expected `raw` or `lowpass:HZ` (e.g. lowpass:50)"
            )),
        }
    }
}

impl VelocityFilter {
    /// The keyword [`VelocityFilter::parse`] reads back (`raw`, `lowpass:HZ`).
    pub fn keyword(&self) -> String {
        match self {
            VelocityFilter::Raw => "raw".to_string(),
            VelocityFilter::LowPass { cutoff_hz } => format!("lowpass:{cutoff_hz}"),
        }
    }
}

impl fmt::Display for VelocityFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VelocityFilter::Raw => write!(f, "raw (the peer's backward difference)"),
            VelocityFilter::LowPass { cutoff_hz } => {
                write!(f, "first-order low pass at {cutoff_hz} Hz")
            }
        }
    }
}

/// A [`VelocityFilter`] running over n joints (its state allocated once).
#[derive(Clone, Debug)]
pub struct VelocityFilterState {
    filter: VelocityFilter,
    y: Vec<f64>,
    started: bool,
}

impl VelocityFilterState {
    /// A filter over `n` joints; the first sample passes through.
    pub fn new(filter: VelocityFilter, n: usize) -> Self {
        VelocityFilterState {
            filter,
            y: vec![0.0; n],
            started: false,
        }
    }

    /// The filter.
    pub fn filter(&self) -> VelocityFilter {
        self.filter
    }

    /// Forgets the past (after a peer reset).
    pub fn reset(&mut self) {
        self.started = false;
    }

    /// Writes the last output into `qd` (no new sample: a stale measurement); leaves `qd`
    /// as it is before the first sample or without filtering.
    pub fn hold(&self, qd: &mut [f64]) {
        if self.started && matches!(self.filter, VelocityFilter::LowPass { .. }) {
            qd.copy_from_slice(&self.y);
        }
    }

    /// Filters `qd` in place, `dt` seconds after the previous sample.
    pub fn apply(&mut self, qd: &mut [f64], dt: f64) {
        let VelocityFilter::LowPass { cutoff_hz } = self.filter else {
            return;
        };
        if !self.started || dt.is_nan() || dt <= 0.0 {
            self.y.copy_from_slice(qd);
            self.started = true;
            return;
        }
        let alpha = 1.0 - (-2.0 * PI * cutoff_hz * dt).exp();
        for (y, x) in self.y.iter_mut().zip(qd.iter_mut()) {
            *y += alpha * (*x - *y);
            *x = *y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!(VelocityFilter::parse("raw"), Ok(VelocityFilter::Raw));
        assert_eq!(
            VelocityFilter::parse("lowpass:50"),
            Ok(VelocityFilter::LowPass { cutoff_hz: 50.0 })
        );
        for bad in ["lowpass:0", "lowpass:nan", "lowpass", "kalman"] {
            assert!(VelocityFilter::parse(bad).is_err(), "{bad}");
        }
    }

    /// The step response of the discretised first-order lag is 1 − exp(−2π f_c t) at the
    /// sample times (the analytic response of ẏ = 2π f_c (x − y)).
    #[test]
    fn low_pass_step_response_is_the_analytic_one() {
        let mut f = VelocityFilterState::new(VelocityFilter::LowPass { cutoff_hz: 10.0 }, 1);
        let mut x = [0.0];
        f.apply(&mut x, 1e-3);
        for k in 1..=200 {
            let mut x = [1.0];
            f.apply(&mut x, 1e-3);
            let t = k as f64 * 1e-3;
            let exact = 1.0 - (-2.0 * PI * 10.0 * t).exp();
            assert!((x[0] - exact).abs() < 1e-12, "k={k}: {} vs {exact}", x[0]);
        }
    }

    #[test]
    fn raw_passes_through() {
        let mut f = VelocityFilterState::new(VelocityFilter::Raw, 2);
        let mut x = [1.5, -2.0];
        f.apply(&mut x, 1e-3);
        assert_eq!(x, [1.5, -2.0]);
    }
}
