//! Joint-space trajectories.
use super::min_jerk_profile;

/// A desired joint motion: position, velocity and acceleration at time t.
pub trait JointTrajectory: Send {
    /// Writes the desired q (rad or m), q̇ and q̈ at time `t` (s); each slice has
    /// [`dim`](JointTrajectory::dim) entries.
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
    /// Time (s) after which the trajectory holds still.
    fn end_time(&self) -> f64;
    /// The number of joints it drives.
    fn dim(&self) -> usize;
}

/// Hold a posture.
#[derive(Clone, Debug)]
pub struct JointHold {
    /// The posture held (rad or m, model order).
    pub q: Vec<f64>,
}

impl JointTrajectory for JointHold {
    fn sample(&self, _t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        q.copy_from_slice(&self.q);
        qd.fill(0.0);
        qdd.fill(0.0);
    }
    fn end_time(&self) -> f64 {
        0.0
    }
    fn dim(&self) -> usize {
        self.q.len()
    }
}

/// Rest-to-rest quintic from `q0` (at `t0`) to `q1` (at `t0 + duration`): zero velocity and
/// acceleration at both ends; holds `q0` before and `q1` after.
#[derive(Clone, Debug)]
pub struct JointQuintic {
    /// The start posture (rad or m, model order).
    pub q0: Vec<f64>,
    /// The end posture, as long as `q0`.
    pub q1: Vec<f64>,
    /// The start time (s).
    pub t0: f64,
    /// The motion's duration (s).
    pub duration: f64,
}

impl JointTrajectory for JointQuintic {
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let d = self.duration.max(1e-12);
        let (s, sd, sdd) = min_jerk_profile((t - self.t0) / d);
        for k in 0..q.len() {
            let dq = self.q1[k] - self.q0[k];
            q[k] = self.q0[k] + dq * s;
            qd[k] = dq * sd / d;
            qdd[k] = dq * sdd / (d * d);
        }
    }
    fn end_time(&self) -> f64 {
        self.t0 + self.duration
    }
    fn dim(&self) -> usize {
        self.q0.len()
    }
}

/// A finite Fourier series about `q0` (Swevers, Ganseman, Tükel, De Schutter & Van Brussel
/// 1997, the excitation trajectory of robot identification): per joint k, with `ω = 2π·base_hz`
/// and `s = t − t0`,
///
/// `q_k = q0_k + Σ_l (a_kl/(lω)) sin(lωs) − (b_kl/(lω)) (cos(lωs) − 1)`,
/// `q̇_k = Σ_l a_kl cos(lωs) + b_kl sin(lωs)`, `q̈_k = Σ_l lω (−a_kl sin(lωs) + b_kl cos(lωs))`,
///
/// for `0 ≤ s ≤ periods/base_hz`; `q0` is held before and after. It starts at `q0`, and at rest
/// when `Σ_l a_kl = 0` and `Σ_l l·b_kl = 0` ([`JointFourier::rest_start`]); with a whole
/// number of periods it ends where it started, as it started.
#[derive(Clone, Debug)]
pub struct JointFourier {
    /// The centre posture and start (rad or m, model order).
    pub q0: Vec<f64>,
    /// The fundamental frequency (Hz).
    pub base_hz: f64,
    /// Per joint, the sine-velocity coefficients a_k1…a_kL (rad/s or m/s; empty: hold).
    pub a: Vec<Vec<f64>>,
    /// Per joint, the cosine-velocity coefficients b_k1…b_kL (as long as `a[k]`).
    pub b: Vec<Vec<f64>>,
    /// The start time (s).
    pub t0: f64,
    /// How many periods it runs.
    pub periods: f64,
}

impl JointFourier {
    /// The motion's duration (s).
    pub fn duration(&self) -> f64 {
        self.periods / self.base_hz
    }
    /// The largest |q̇(t0)| and |q̈(t0)| over the joints: zero when it starts at rest.
    pub fn rest_start(&self) -> (f64, f64) {
        let w = 2.0 * std::f64::consts::PI * self.base_hz;
        let mut v: f64 = 0.0;
        let mut acc: f64 = 0.0;
        for (a, b) in self.a.iter().zip(&self.b) {
            v = v.max(a.iter().sum::<f64>().abs());
            let s: f64 = b
                .iter()
                .enumerate()
                .map(|(l, bl)| (l + 1) as f64 * w * bl)
                .sum();
            acc = acc.max(s.abs());
        }
        (v, acc)
    }
}

impl JointTrajectory for JointFourier {
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        q.copy_from_slice(&self.q0);
        qd.fill(0.0);
        qdd.fill(0.0);
        let s = t - self.t0;
        if !(0.0..=self.duration()).contains(&s) {
            return;
        }
        let w = 2.0 * std::f64::consts::PI * self.base_hz;
        for k in 0..q.len().min(self.a.len()) {
            for (l, (a, b)) in self.a[k].iter().zip(&self.b[k]).enumerate() {
                let lw = (l + 1) as f64 * w;
                let (sn, cs) = (lw * s).sin_cos();
                q[k] += a / lw * sn - b / lw * (cs - 1.0);
                qd[k] += a * cs + b * sn;
                qdd[k] += lw * (-a * sn + b * cs);
            }
        }
    }
    fn end_time(&self) -> f64 {
        self.t0 + self.duration()
    }
    fn dim(&self) -> usize {
        self.q0.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series() -> JointFourier {
        // Rest start: Σ a = 0 and Σ l·b = 0 per joint.
        JointFourier {
            q0: vec![0.3, -0.2],
            base_hz: 0.25,
            a: vec![vec![0.4, -0.1, -0.3], vec![]],
            b: vec![vec![-0.5, 0.1, 0.1], vec![]],
            t0: 1.0,
            periods: 2.0,
        }
    }

    #[test]
    fn fourier_derivatives_match_central_differences() {
        let f = series();
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let (mut qp, mut qm, mut scratch, mut vd) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        let h = 1e-5;
        for i in 1..40 {
            let t = 1.0 + 0.2 * i as f64;
            f.sample(t, &mut q, &mut qd, &mut qdd);
            f.sample(t + h, &mut qp, &mut vd, &mut scratch);
            let v_plus = vd[0];
            f.sample(t - h, &mut qm, &mut vd, &mut scratch);
            let v_minus = vd[0];
            assert!(
                ((qp[0] - qm[0]) / (2.0 * h) - qd[0]).abs() < 1e-8,
                "q̇ at {t}"
            );
            assert!(
                ((v_plus - v_minus) / (2.0 * h) - qdd[0]).abs() < 1e-7,
                "q̈ at {t}"
            );
            assert_eq!(q[1], -0.2, "a joint without coefficients holds");
        }
    }

    #[test]
    fn a_rest_start_series_starts_and_ends_at_rest_at_q0() {
        let f = series();
        let (v, a) = f.rest_start();
        assert!(v < 1e-15 && a < 1e-12, "{v} {a}");
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for t in [f.t0, f.end_time()] {
            f.sample(t, &mut q, &mut qd, &mut qdd);
            assert!((q[0] - 0.3).abs() < 1e-12 && qd[0].abs() < 1e-12 && qdd[0].abs() < 1e-12);
        }
        // It moves in between.
        f.sample(f.t0 + 1.0, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - 0.3).abs() > 1e-2);
    }
}
