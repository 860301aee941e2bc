//! How much command latency a law tolerates at an operating point: the discrete closed loop
//! of law, L-step command delay and the plant's stepping, linearised.
//!
//! With x = (u, u̇) the independent coordinates of the plant and c_1 … c_L the actuated
//! efforts in flight (c_1 the oldest, acting now), one control step is
//!
//!   x⁺ = A x + B c_1,   c_i⁺ = c_{i+1},   c_L⁺ = K x        (L = 0: x⁺ = (A + B K) x),
//!
//! where A = ∂Φ/∂x and B = ∂Φ/∂c are the plant step's Jacobians (semi-implicit Euler or RK4,
//! body damping, loop closures; limits left out: they are not smooth) and K = ∂u/∂x the law's,
//! all by central differences at the operating point. The loop is stable when every
//! eigenvalue of that matrix lies inside the unit circle (|λ| ≤ 1 + [`NEUTRAL_TOLERANCE`]:
//! a free coordinate's neutral mode, λ = 1, is not an instability). The mode that fails first
//! is the eigenvector of the largest |λ| at the first unstable latency, described by its
//! kinetic-energy shares: the tool's translation and rotation (operational-space inertias of
//! Khatib 1987), the null space (the rest), and per joint.
use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::options::SimOptions;
use crate::simulator::Simulator;
use ambf_algorithms::{crba, frame_jacobian, Data, ReferenceFrame};
use ambf_control::{Controller, RobotState, ToolFrame};
use ambf_model::Model;
use nalgebra::{Complex, DMatrix, DVector};

/// |λ| − 1 below which an eigenvalue counts as neutral, not unstable (a mode growing by
/// less than e in 10⁵ steps).
pub const NEUTRAL_TOLERANCE: f64 = 1e-5;

/// The most latency steps the search looks at by default.
pub const DEFAULT_MAX_LATENCY: usize = 20;

/// The mode that goes unstable first.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalMode {
    /// The latency (steps) at which it is unstable.
    pub latency_steps: usize,
    /// Its eigenvalue's modulus (> 1: grows by this factor per step).
    pub modulus: f64,
    /// Its oscillation frequency (Hz), `|arg λ| / (2π dt)`.
    pub frequency_hz: f64,
    /// Kinetic-energy share of the tool's translation (0 when no tool is given).
    pub translation: f64,
    /// Kinetic-energy share of the tool's rotation.
    pub rotation: f64,
    /// Kinetic-energy share of the null-space motion (what the tool does not see).
    pub null_space: f64,
    /// The joint with the largest share of the mode's kinetic energy, and that share.
    pub dominant_joint: (String, f64),
}

impl CriticalMode {
    /// What the mode is: `task translation`, `task rotation`, `null-space posture`, or
    /// `joint NAME` when one joint holds more than half of its energy.
    pub fn label(&self) -> String {
        if self.dominant_joint.1 > 0.5 {
            return format!("joint {}", self.dominant_joint.0);
        }
        let parts = [
            (self.translation, "task translation"),
            (self.rotation, "task rotation"),
            (self.null_space, "null-space posture"),
        ];
        let best = parts.iter().max_by(|a, b| a.0.total_cmp(&b.0));
        best.map(|p| p.1).unwrap_or("task translation").to_string()
    }
}

impl std::fmt::Display for CriticalMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (|λ| = {:.6} at {} steps, {:.1} Hz; energy: translation {:.0} %, rotation {:.0} %, \
             null space {:.0} %, {} {:.0} %)",
            self.label(),
            self.modulus,
            self.latency_steps,
            self.frequency_hz,
            100.0 * self.translation,
            100.0 * self.rotation,
            100.0 * self.null_space,
            self.dominant_joint.0,
            100.0 * self.dominant_joint.1
        )
    }
}

/// The latency margin of a law at an operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct LatencyMargin {
    /// The largest eigenvalue modulus of the linearised loop at latency 0, 1, … (as far as
    /// the search went).
    pub spectral_radius: Vec<f64>,
    /// The largest latency (steps) at which the loop is stable; `None` when it is unstable
    /// even without latency.
    pub max_stable: Option<usize>,
    /// The search stopped at its cap with the loop still stable (the margin is at least
    /// `max_stable`).
    pub capped: bool,
    /// The mode that fails first (none when the search was capped).
    pub critical: Option<CriticalMode>,
    /// The control period (s).
    pub dt: f64,
}

impl LatencyMargin {
    /// Whether the loop is stable with `latency` steps (beyond the searched range: only
    /// when the search was capped stable).
    pub fn is_stable(&self, latency: usize) -> bool {
        match self.spectral_radius.get(latency) {
            Some(&r) => r <= 1.0 + NEUTRAL_TOLERANCE,
            None => self.capped,
        }
    }
}

impl std::fmt::Display for LatencyMargin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ms = |l: usize| l as f64 * self.dt * 1e3;
        match (self.max_stable, self.capped) {
            (Some(l), true) => write!(f, "stable up to at least {l} steps ({} ms)", ms(l))?,
            (Some(l), false) => write!(f, "stable up to {l} steps ({} ms)", ms(l))?,
            (None, _) => write!(f, "unstable even without latency")?,
        }
        if let Some(c) = &self.critical {
            write!(f, "; fails first: {c}")?;
        }
        Ok(())
    }
}

/// The linearised plant and law at an operating point (see the module documentation).
pub struct LinearLoop {
    /// ∂Φ/∂x (2m × 2m), x = (u, u̇) on the m independent coordinates.
    pub a: DMatrix<f64>,
    /// ∂Φ/∂c (2m × p), c the efforts of the p actuated joints.
    pub b: DMatrix<f64>,
    /// ∂u/∂x of the law (p × 2m).
    pub k: DMatrix<f64>,
    /// Tree configuration change per unit independent coordinate, ∂q/∂u (n × m).
    pub g: DMatrix<f64>,
    /// The operating point's tree configuration (loops closed).
    pub q: Vec<f64>,
    dt: f64,
}

/// Builds the [`LinearLoop`] of `law` on a plant of `model` stepping as `stepping`, at the
/// state (q0, q̇0) and time t0: the reference is frozen there, and the `disturbances` active
/// at t0 act throughout (their moment arm moves with the robot, which is part of A).
pub fn linearise(
    law: &mut dyn Controller,
    model: &Model,
    stepping: SimOptions,
    disturbances: &[Disturbance],
    q0: &[f64],
    qd0: &[f64],
    t0: f64,
) -> Result<LinearLoop, SimError> {
    let mut opts = stepping;
    opts.latency_steps = 0;
    opts.joint_limits = false;
    let n = model.nv;
    let mut sim = Simulator::new(model.clone(), opts);
    for d in disturbances.iter().filter(|d| d.is_active(t0)) {
        sim.add_disturbance(Disturbance {
            t_start: 0.0,
            t_end: f64::INFINITY,
            ..*d
        })?;
    }
    sim.reset(q0, qd0)?;
    let q_star = sim.q().to_vec();
    let qd_star = sim.qd().to_vec();
    let ind = sim.independent().to_vec();
    let act = sim.actuated().to_vec();
    let (m, p) = (ind.len(), act.len());
    let mut tau = vec![0.0; n];
    let mut tau_star = vec![0.0; n];
    fn state<'a>(t: f64, q: &'a [f64], qd: &'a [f64]) -> RobotState<'a> {
        RobotState {
            t,
            q,
            qd,
            wrench_ext: None,
        }
    }
    let law_err = |e: ambf_control::ControlError| SimError::InvalidValue(format!("the law: {e}"));
    law.update(&state(t0, &q_star, &qd_star), &mut tau_star)
        .map_err(law_err)?;
    // The tree state of x = (u, u̇) (loops closed by reset), and one plant step from it.
    let mut q = q_star.clone();
    let mut qd = qd_star.clone();
    let mut place = |sim: &mut Simulator, x: &[f64]| -> Result<(), SimError> {
        q.copy_from_slice(&q_star);
        qd.copy_from_slice(&qd_star);
        for (j, &k) in ind.iter().enumerate() {
            q[k] = x[j];
            qd[k] = x[m + j];
        }
        sim.reset(&q, &qd)
    };
    let x_star: Vec<f64> = ind
        .iter()
        .map(|&k| q_star[k])
        .chain(ind.iter().map(|&k| qd_star[k]))
        .collect();
    let read = |sim: &Simulator, out: &mut [f64]| {
        for (j, &k) in ind.iter().enumerate() {
            out[j] = sim.q()[k];
            out[m + j] = sim.qd()[k];
        }
    };
    let (mut a, mut b) = (DMatrix::zeros(2 * m, 2 * m), DMatrix::zeros(2 * m, p));
    let mut kmat = DMatrix::zeros(p, 2 * m);
    let mut g = DMatrix::zeros(n, m);
    let (mut plus, mut minus) = (vec![0.0; 2 * m], vec![0.0; 2 * m]);
    let mut x = x_star.clone();
    let eps_x = 1e-6;
    for col in 0..2 * m {
        for (sign, out) in [(1.0, &mut plus), (-1.0, &mut minus)] {
            x.copy_from_slice(&x_star);
            x[col] += sign * eps_x;
            place(&mut sim, &x)?;
            let (qs, qds) = (sim.q().to_vec(), sim.qd().to_vec());
            if col < m {
                for r in 0..n {
                    g[(r, col)] += sign * qs[r] / (2.0 * eps_x);
                }
            }
            law.update(&state(t0, &qs, &qds), &mut tau)
                .map_err(law_err)?;
            for (r, &k) in act.iter().enumerate() {
                kmat[(r, col)] += sign * tau[k] / (2.0 * eps_x);
            }
            sim.step(&tau_star)?;
            read(&sim, out);
        }
        for r in 0..2 * m {
            a[(r, col)] = (plus[r] - minus[r]) / (2.0 * eps_x);
        }
    }
    let eps_u = 1e-3;
    for (col, &k) in act.iter().enumerate() {
        for (sign, out) in [(1.0, &mut plus), (-1.0, &mut minus)] {
            place(&mut sim, &x_star)?;
            tau.copy_from_slice(&tau_star);
            tau[k] += sign * eps_u;
            sim.step(&tau)?;
            read(&sim, out);
        }
        for r in 0..2 * m {
            b[(r, col)] = (plus[r] - minus[r]) / (2.0 * eps_u);
        }
    }
    Ok(LinearLoop {
        a,
        b,
        k: kmat,
        g,
        q: q_star,
        dt: opts.dt,
    })
}

impl LinearLoop {
    /// The closed-loop matrix with `latency` steps of command delay (2m + p·L square).
    pub fn closed_loop(&self, latency: usize) -> DMatrix<f64> {
        let (nx, p) = (self.a.nrows(), self.b.ncols());
        if latency == 0 {
            return &self.a + &self.b * &self.k;
        }
        let dim = nx + p * latency;
        let mut f = DMatrix::zeros(dim, dim);
        f.view_mut((0, 0), (nx, nx)).copy_from(&self.a);
        f.view_mut((0, nx), (nx, p)).copy_from(&self.b);
        for i in 0..latency - 1 {
            let (r, c) = (nx + i * p, nx + (i + 1) * p);
            for j in 0..p {
                f[(r + j, c + j)] = 1.0;
            }
        }
        f.view_mut((nx + (latency - 1) * p, 0), (p, nx))
            .copy_from(&self.k);
        f
    }

    /// The same loop with the law's feedback replaced by `k` (p × 2m): another law at the same
    /// operating point.
    pub fn with_feedback(&self, k: DMatrix<f64>) -> LinearLoop {
        LinearLoop {
            a: self.a.clone(),
            b: self.b.clone(),
            k,
            g: self.g.clone(),
            q: self.q.clone(),
            dt: self.dt,
        }
    }

    /// The largest feedback scale s ∈ (0, `max_scale`] at which the loop with the law's
    /// feedback scaled about `gravity` (the linearised gravity compensation at the same point),
    /// `K_s = K_g + s (K − K_g)`, is stable with `latency` steps: `max_scale` when it is stable
    /// there, else found by bisection to 1e-4 between a stable and an unstable scale (the
    /// smallest unstable scale when stability is lost more than once). 0 when even a small
    /// scale is unstable.
    pub fn critical_feedback_scale(
        &self,
        gravity: &LinearLoop,
        latency: usize,
        max_scale: f64,
    ) -> f64 {
        let stable = |s: f64| {
            let k = &gravity.k + (&self.k - &gravity.k) * s;
            self.with_feedback(k).spectral_radius(latency) <= 1.0 + NEUTRAL_TOLERANCE
        };
        if stable(max_scale) {
            return max_scale;
        }
        // The first unstable scale on a coarse grid, then bisection below it.
        let grid = 32;
        let mut lo = 0.0;
        let mut hi = max_scale;
        for i in 1..=grid {
            let s = max_scale * i as f64 / grid as f64;
            if !stable(s) {
                hi = s;
                break;
            }
            lo = s;
        }
        while hi - lo > 1e-4 {
            let mid = 0.5 * (lo + hi);
            if stable(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// The eigenvalues of [`LinearLoop::closed_loop`]; `None` if the eigenvalue iteration
    /// did not converge (see [`eigenvalues_of`]).
    pub fn eigenvalues(&self, latency: usize) -> Option<Vec<Complex<f64>>> {
        eigenvalues_of(&self.closed_loop(latency))
    }

    /// The largest eigenvalue modulus at `latency` (NaN if the eigenvalues could not be
    /// computed: not stable, for every test of this module).
    pub fn spectral_radius(&self, latency: usize) -> f64 {
        self.eigenvalues(latency)
            .map_or(f64::NAN, |e| e.iter().map(|l| l.norm()).fold(0.0, f64::max))
    }

    /// Searches latency 0, 1, … up to `max_latency` for the first unstable one and describes
    /// its critical mode (`tool`: the frame whose translation and rotation the shares refer to).
    pub fn margin(
        &self,
        model: &Model,
        tool: Option<ToolFrame>,
        max_latency: usize,
    ) -> LatencyMargin {
        let mut radii = Vec::new();
        let mut critical = None;
        for l in 0..=max_latency {
            let f = self.closed_loop(l);
            let Some(eig) = eigenvalues_of(&f) else {
                // Unknown from here on: the search stops, the margin is what it had shown.
                radii.push(f64::NAN);
                break;
            };
            let (top, r) = eig
                .iter()
                .map(|e| (*e, e.norm()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((Complex::new(0.0, 0.0), 0.0));
            radii.push(r);
            if r > 1.0 + NEUTRAL_TOLERANCE {
                critical = self.describe(&f, top, l, model, tool);
                break;
            }
        }
        // NaN (eigenvalues not found) counts as unstable: the margin is what was shown.
        let first_unstable = radii
            .iter()
            .position(|&r| r.is_nan() || r > 1.0 + NEUTRAL_TOLERANCE);
        LatencyMargin {
            max_stable: match first_unstable {
                Some(0) => None,
                Some(l) => Some(l - 1),
                None => Some(max_latency),
            },
            capped: first_unstable.is_none(),
            spectral_radius: radii,
            critical,
            dt: self.dt,
        }
    }

    /// The energy shares of the eigenvector of `lambda` (inverse iteration on F − λI).
    fn describe(
        &self,
        f: &DMatrix<f64>,
        lambda: Complex<f64>,
        latency: usize,
        model: &Model,
        tool: Option<ToolFrame>,
    ) -> Option<CriticalMode> {
        let q = &self.q;
        let dim = f.nrows();
        let m = self.g.ncols();
        let shift = lambda + Complex::new(1e-9 * lambda.norm().max(1.0), 0.0);
        let fc: DMatrix<Complex<f64>> =
            f.map(|x| Complex::new(x, 0.0)) - DMatrix::<Complex<f64>>::identity(dim, dim) * shift;
        let lu = fc.lu();
        let mut v = DVector::from_fn(dim, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
        for _ in 0..3 {
            v = lu.solve(&v)?;
            let nrm = v.norm();
            if !(nrm.is_finite() && nrm > 0.0) {
                return None;
            }
            v /= Complex::new(nrm, 0.0);
        }
        // The mode's configuration part in tree coordinates, dq = G du.
        let gc = self.g.map(|x| Complex::new(x, 0.0));
        let du = v.rows(0, m).into_owned();
        let dq = &gc * &du;
        let mut data = Data::new(model);
        let mm = crba(model, &mut data, q).ok()?.clone();
        let mu = self.g.transpose() * &mm * &self.g;
        let muc = mu.map(|x| Complex::new(x, 0.0));
        let energy = |w: &DVector<Complex<f64>>, mat: &DMatrix<Complex<f64>>| {
            (w.adjoint() * mat * w)[(0, 0)].re.max(0.0)
        };
        let total = energy(&du, &muc);
        if !(total.is_finite() && total > 0.0) {
            return None;
        }
        // Per joint: |dq_i|² M_ii, normalised.
        let diag: Vec<f64> = (0..model.nv)
            .map(|i| dq[i].norm_sqr() * mm[(i, i)])
            .collect();
        let sum: f64 = diag.iter().sum();
        let (jmax, share) = diag
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, e)| (i, if sum > 0.0 { e / sum } else { 0.0 }))
            .unwrap_or((0, 0.0));
        let joint = model.joints[jmax + 1].name.clone();
        let (mut translation, mut rotation, mut null_space) = (0.0, 0.0, 1.0);
        if let Some(tool) = tool {
            if let Ok(j) = frame_jacobian(
                model,
                &mut data,
                q,
                tool.link,
                &tool.placement,
                ReferenceFrame::LocalWorldAligned,
            ) {
                let ju = j.clone() * &self.g;
                let mu_inv = mu.clone().try_inverse()?;
                // Operational-space energy of a block of rows: δxᴴ (J M⁻¹ Jᵀ)⁻¹ δx.
                let block = |rows: std::ops::Range<usize>| -> Option<f64> {
                    let jb = ju.rows(rows.start, rows.len()).into_owned();
                    let lam = (&jb * &mu_inv * jb.transpose()).try_inverse()?;
                    let dx = jb.map(|x| Complex::new(x, 0.0)) * &du;
                    Some(energy(&dx, &lam.map(|x| Complex::new(x, 0.0))))
                };
                let et = block(0..3).unwrap_or(0.0);
                let er = block(3..6).unwrap_or(0.0);
                let e6 = block(0..6).unwrap_or(et + er);
                translation = (et / total).min(1.0);
                rotation = (er / total).min(1.0);
                null_space = ((total - e6) / total).clamp(0.0, 1.0);
            }
        }
        Some(CriticalMode {
            latency_steps: latency,
            modulus: lambda.norm(),
            frequency_hz: lambda.arg().abs() / (2.0 * std::f64::consts::PI * self.dt),
            translation,
            rotation,
            null_space,
            dominant_joint: (joint, share),
        })
    }
}

/// The eigenvalues of a real square matrix from its real Schur form (nalgebra's implicit
/// double-shift QR), the iteration capped at 100 sweeps per row. Its deflation test is
/// relative: a subdiagonal entry below eps (|t_ii| + |t_jj|) is taken as zero. A loop whose
/// modes cluster at λ = 1 (a gravity-compensated arm's free coordinates, with Jordan blocks
/// [[1, dt], [0, 1]]: position integrates velocity) and at λ = 0 (the delay chain), with
/// finite-difference noise between them, can keep that iteration (which has no exceptional
/// shifts) from ever meeting eps = 1e-13; eps is then raised to 1e-11 and 1e-9, each tried on
/// F and on the similar matrix Q F Qᵀ (the same eigenvalues; Q a fixed orthogonal matrix
/// breaks exact structure). Deflating at 1e-9 moves a simple eigenvalue by about 1e-9 and
/// the Jordan pair of a neutral joint by √(1e-9 · dt) ≈ 1e-6 at 1 ms, inside
/// [`NEUTRAL_TOLERANCE`]. `None` when every attempt fails.
pub fn eigenvalues_of(f: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = f.nrows();
    let cap = 100 * n.max(1);
    let eig = |m: DMatrix<f64>, eps: f64| {
        nalgebra::Schur::try_new(m, eps, cap)
            .map(|s| s.complex_eigenvalues().iter().copied().collect::<Vec<_>>())
    };
    // A fixed, well-conditioned pseudo-random similarity (an LCG, orthogonalised), built only
    // when the QR iteration fails on the matrix itself.
    let rotated = || {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let r = DMatrix::from_fn(n, n, |_, _| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        let q = r.qr().q();
        &q * f * q.transpose()
    };
    let mut similar: Option<DMatrix<f64>> = None;
    for eps in [1e-13, 1e-11, 1e-9] {
        if let Some(e) = eig(f.clone(), eps) {
            return Some(e);
        }
        let m = similar.get_or_insert_with(rotated);
        if let Some(e) = eig(m.clone(), eps) {
            return Some(e);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loop of a gravity-compensated free joint with no damping is a Jordan block
    /// [[1, dt], [0, 1]] (λ = 1, twice, defective), with damping c it has λ = 1 and 1 − c dt;
    /// seven of them with a 1e-10 coupling (finite-difference noise) made the unbounded QR
    /// iteration hang (the shipped KUKA gravity hold at L = 0). Block upper triangular with a
    /// companion block of known roots below (a delay chain's), the eigenvalues are those of
    /// the diagonal blocks: the capped iteration finds them.
    #[test]
    fn eigenvalues_of_clustered_and_defective_loops() {
        let (dt, n) = (1e-3, 7);
        let roots = [0.5, -0.3, 0.2];
        let dim = 2 * n + roots.len();
        let mut f = DMatrix::<f64>::zeros(dim, dim);
        for j in 0..n {
            f[(j, j)] = 1.0;
            f[(j, n + j)] = dt;
            f[(n + j, n + j)] = if j % 2 == 0 { 1.0 } else { 1.0 - 0.5 * dt };
        }
        for i in 0..2 * n {
            for k in 0..dim {
                f[(i, k)] += 1e-10 * ((i * 7 + k * 3) % 5) as f64;
            }
        }
        // Companion matrix of (x − 0.5)(x + 0.3)(x − 0.2) = x³ − 0.4x² − 0.11x + 0.03.
        let c = 2 * n;
        f[(c, c + 1)] = 1.0;
        f[(c + 1, c + 2)] = 1.0;
        f[(c + 2, c)] = -0.03;
        f[(c + 2, c + 1)] = 0.11;
        f[(c + 2, c + 2)] = 0.4;
        let eig = eigenvalues_of(&f).expect("converges");
        assert_eq!(eig.len(), dim);
        let radius = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
        assert!((radius - 1.0).abs() < 1e-5, "{radius}");
        let near = |x: f64| {
            eig.iter()
                .filter(|l| (l.re - x).abs() < 1e-6 && l.im.abs() < 1e-6)
                .count()
        };
        for r in roots {
            assert_eq!(near(r), 1, "root {r}: {eig:?}");
        }
        assert_eq!(near(1.0 - 0.5 * dt), 3, "{eig:?}");
    }
}
