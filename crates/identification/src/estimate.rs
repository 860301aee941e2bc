//! Least squares on the base parameters, with their standard deviations (Swevers et al. 1997;
//! Khalil & Dombre, ch. 12), over a [`LeastSquares`] problem: the rows of the base regressor
//! W_b (the independent columns of Φ) and the efforts τ, grouped by joint. Two forms hold
//! the rows: [`StackedRows`], the stacked matrix itself, solved by its SVD (exact to
//! round-off at any conditioning; for what fits in memory), and [`NormalEquations`], each
//! joint's `N_j = Σ φ_b φ_bᵀ`, `b_j = Σ φ_b τ`, `s_j = Σ τ²` accumulated as the samples stream by
//! (a minute of 1 kHz data is never stacked; the error grows with cond(W_b)², 1e-7 relative at
//! cond 1e5).
//!
//! - Ordinary least squares: `β̂ = N⁻¹ b` with `N = Σ_j N_j`, `b = Σ_j b_j`;
//!   `σ̂² = |W_b β̂ − τ|² / (N_rows − r)`, `cov β̂ = σ̂² N⁻¹`.
//! - Weighted least squares (Gautier & Poignet 2001): each joint's rows weighted by the
//!   inverse of its own noise variance, estimated from that joint's residual,
//!   `σ_j² = |ρ_j|² / (N_j − r_j)` (r_j the rank of N_j), first of the OLS fit and then of the
//!   weighted one (three fits in all); `cov β̂ = (Σ_j N_j / σ_j²)⁻¹`.
//!
//! The condition number is W_b's (weighted, for WLS). A residual from the normal equations,
//! `|ρ_j|² = s_j − 2β̂ᵀb_j + β̂ᵀN_jβ̂`, is clamped at zero (round-off on exact data).
use ambf_algorithms::BaseParameters;
use nalgebra::{DMatrix, DVector};

/// A least-squares estimate of the base parameters.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// β̂, one per base parameter.
    pub beta: Vec<f64>,
    /// The standard deviation of each β̂_i (from the residual's variance).
    pub std: Vec<f64>,
    /// The RMS of the residual W_b β̂ − τ over all rows.
    pub residual_rms: f64,
    /// Per joint: the RMS of its residual.
    pub joint_residual_rms: Vec<f64>,
    /// Per joint: the RMS of its efforts.
    pub joint_effort_rms: Vec<f64>,
    /// The condition number of W_b (weighted, for WLS).
    pub condition: f64,
    /// WLS: the noise level σ_j of each joint's rows (empty for OLS).
    pub joint_sigma: Vec<f64>,
}

/// The solution of the (weighted) least-squares problem at some joint weights.
pub struct Solution {
    /// β̂.
    pub beta: DVector<f64>,
    /// `(W_bᵀ Ω W_b)⁻¹`, Ω the row weights.
    pub inverse: DMatrix<f64>,
    /// The condition number of `Ω^½ W_b`.
    pub condition: f64,
}

/// The rows of `W_b β = τ`, grouped by joint, as the estimators see them.
pub trait LeastSquares {
    /// The number of base parameters r.
    fn base(&self) -> usize;
    /// The number of joints.
    fn joints(&self) -> usize;
    /// Joint j's number of rows.
    fn rows(&self, j: usize) -> usize;
    /// The rank of joint j's rows.
    fn rank(&self, j: usize) -> usize;
    /// Σ τ² over joint j's rows.
    fn effort_squares(&self, j: usize) -> f64;
    /// |ρ_j|² = |W_b,j β − τ_j|².
    fn residual(&self, j: usize, beta: &DVector<f64>) -> f64;
    /// β̂ with every row of joint j weighted by `w[j]`; `None` when the rows do not determine β.
    fn solve(&self, w: &[f64]) -> Option<Solution>;
    /// The square-root form of the weighted cost: R (r × r) and z with
    /// `Σ_j w_j |W_b,j β − τ_j|² = |R β − z|² + const`; `None` when the rows do not
    /// determine β. (Stacked rows: the thin QR of W_b, exact at any conditioning; normal
    /// equations: `R = Lᵀ`, `z = L⁻¹ b` of the Cholesky factor.)
    fn square_root(&self, w: &[f64]) -> Option<(DMatrix<f64>, DVector<f64>)>;
}

/// The estimate at β with covariance `scale · inverse`.
fn estimate(p: &impl LeastSquares, s: Solution, scale: f64) -> Estimate {
    let joints = p.joints();
    let rss: Vec<f64> = (0..joints).map(|j| p.residual(j, &s.beta)).collect();
    let rows: Vec<usize> = (0..joints).map(|j| p.rows(j)).collect();
    let total = rows.iter().sum::<usize>().max(1) as f64;
    Estimate {
        std: (0..p.base())
            .map(|i| (scale * s.inverse[(i, i)]).max(0.0).sqrt())
            .collect(),
        beta: s.beta.iter().copied().collect(),
        residual_rms: (rss.iter().sum::<f64>() / total).sqrt(),
        joint_residual_rms: rss
            .iter()
            .zip(&rows)
            .map(|(e, &n)| (e / n.max(1) as f64).sqrt())
            .collect(),
        joint_effort_rms: (0..joints)
            .map(|j| (p.effort_squares(j) / rows[j].max(1) as f64).sqrt())
            .collect(),
        condition: s.condition,
        joint_sigma: Vec::new(),
    }
}

/// Ordinary least squares. `None` when there are no more rows than base parameters or the
/// rows do not determine β.
pub fn ordinary(p: &impl LeastSquares) -> Option<Estimate> {
    let rows: usize = (0..p.joints()).map(|j| p.rows(j)).sum();
    if rows <= p.base() {
        return None;
    }
    let s = p.solve(&vec![1.0; p.joints()])?;
    let rss: f64 = (0..p.joints()).map(|j| p.residual(j, &s.beta)).sum();
    let sigma2 = rss / (rows - p.base()) as f64;
    Some(estimate(p, s, sigma2))
}

/// Weighted least squares (three fits; see the module documentation). `None` when a joint has
/// no more rows than its rank, or a residual is zero (nothing to weigh by: use OLS).
pub fn weighted(p: &impl LeastSquares) -> Option<Estimate> {
    let joints = p.joints();
    let ranks: Vec<usize> = (0..joints).map(|j| p.rank(j)).collect();
    if (0..joints).any(|j| p.rows(j) <= ranks[j]) {
        return None;
    }
    // σ_j from the residual of the current fit, refitted: the OLS residual of a quiet joint
    // carries the error the noisy joints put into β̂; two reweightings remove most of it.
    let mut beta = p.solve(&vec![1.0; joints])?.beta;
    let mut sigma = vec![0.0; joints];
    let mut last = None;
    for _ in 0..3 {
        for j in 0..joints {
            sigma[j] = (p.residual(j, &beta) / (p.rows(j) - ranks[j]) as f64).sqrt();
            if !(sigma[j] > 0.0 && sigma[j].is_finite()) {
                return None;
            }
        }
        let w: Vec<f64> = sigma.iter().map(|s| 1.0 / (s * s)).collect();
        let s = p.solve(&w)?;
        beta = s.beta.clone();
        last = Some(s);
    }
    // Rows scaled by 1/σ_j have unit noise: cov β̂ = (W_bᵀ Σ⁻¹ W_b)⁻¹.
    let mut e = estimate(p, last?, 1.0);
    e.joint_sigma = sigma;
    Some(e)
}

/// The stacked rows themselves, solved by the SVD of the (weighted) base regressor.
pub struct StackedRows {
    wb: DMatrix<f64>,
    tau: DVector<f64>,
    joints: usize,
}

impl StackedRows {
    /// Rows of the base regressor `wb`, cycling through `joints` joints, and their efforts;
    /// `None` when the lengths disagree.
    pub fn new(wb: DMatrix<f64>, tau: &[f64], joints: usize) -> Option<Self> {
        (joints > 0 && tau.len() == wb.nrows() && wb.nrows().is_multiple_of(joints)).then(|| Self {
            tau: DVector::from_column_slice(tau),
            wb,
            joints,
        })
    }
    fn joint_rows(&self, j: usize) -> Vec<usize> {
        (j..self.wb.nrows()).step_by(self.joints).collect()
    }
}

impl StackedRows {
    /// The rows and efforts, row r scaled by √w of its joint (r mod joints).
    fn weighted(&self, w: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let mut ws = self.wb.clone();
        let mut ts = self.tau.clone();
        for r in 0..ws.nrows() {
            let s = w[r % self.joints].sqrt();
            ws.row_mut(r).scale_mut(s);
            ts[r] *= s;
        }
        (ws, ts)
    }
}

impl LeastSquares for StackedRows {
    fn base(&self) -> usize {
        self.wb.ncols()
    }
    fn joints(&self) -> usize {
        self.joints
    }
    fn rows(&self, _j: usize) -> usize {
        self.wb.nrows() / self.joints
    }
    fn rank(&self, j: usize) -> usize {
        let wj = self.wb.select_rows(&self.joint_rows(j));
        let tol = 1e-10 * wj.amax().max(1e-300);
        wj.svd(false, false).rank(tol)
    }
    fn effort_squares(&self, j: usize) -> f64 {
        self.joint_rows(j)
            .iter()
            .map(|&r| self.tau[r].powi(2))
            .sum()
    }
    fn residual(&self, j: usize, beta: &DVector<f64>) -> f64 {
        self.joint_rows(j)
            .iter()
            .map(|&r| (self.wb.row(r).transpose().dot(beta) - self.tau[r]).powi(2))
            .sum()
    }
    fn square_root(&self, w: &[f64]) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let (ws, mut ts) = self.weighted(w);
        let r = ws.ncols();
        if ws.nrows() < r {
            return None;
        }
        let qr = ws.qr();
        qr.q_tr_mul(&mut ts);
        Some((qr.r(), ts.rows(0, r).into_owned()))
    }
    fn solve(&self, w: &[f64]) -> Option<Solution> {
        let (ws, ts) = self.weighted(w);
        let svd = ws.svd(true, true);
        let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
        if s_min.is_nan() || s_min <= 0.0 {
            return None;
        }
        let beta = svd.solve(&ts, 0.0).ok()?;
        // (WᵀW)⁻¹ = V S⁻² Vᵀ.
        let v_t = svd.v_t.as_ref()?;
        let r = v_t.nrows();
        let inverse = DMatrix::from_fn(r, r, |i, k| {
            (0..r)
                .map(|c| v_t[(c, i)] * v_t[(c, k)] / svd.singular_values[c].powi(2))
                .sum()
        });
        Some(Solution {
            beta,
            inverse,
            condition: s_max / s_min,
        })
    }
}

/// Rows buffered per joint before they are folded into its normal matrix (one matrix
/// product per block instead of one rank-one update per row).
const BLOCK: usize = 128;

/// The normal equations of each joint's rows of `W_b β = τ` (see the module documentation).
#[derive(Clone, Debug)]
pub struct NormalEquations {
    r: usize,
    n: Vec<DMatrix<f64>>,
    b: Vec<DVector<f64>>,
    s: Vec<f64>,
    rows: Vec<usize>,
    block: Vec<DMatrix<f64>>,
    block_tau: Vec<DVector<f64>>,
    filled: Vec<usize>,
}

impl NormalEquations {
    /// Empty equations for `base` parameters over `joints` joints' rows.
    pub fn new(base: usize, joints: usize) -> Self {
        Self {
            r: base,
            n: vec![DMatrix::zeros(base, base); joints],
            b: vec![DVector::zeros(base); joints],
            s: vec![0.0; joints],
            rows: vec![0; joints],
            block: vec![DMatrix::zeros(BLOCK, base); joints],
            block_tau: vec![DVector::zeros(BLOCK); joints],
            filled: vec![0; joints],
        }
    }

    /// The rows added so far, in all.
    pub fn total_rows(&self) -> usize {
        self.rows.iter().sum()
    }

    /// Adds one row of joint `j`: the base regressor's entries `phi` (length r) and the
    /// effort `tau`.
    pub fn add_row(&mut self, j: usize, phi: impl IntoIterator<Item = f64>, tau: f64) {
        let f = self.filled[j];
        for (c, v) in phi.into_iter().enumerate().take(self.r) {
            self.block[j][(f, c)] = v;
        }
        self.block_tau[j][f] = tau;
        self.filled[j] += 1;
        self.rows[j] += 1;
        self.s[j] += tau * tau;
        if self.filled[j] == BLOCK {
            self.flush(j);
        }
    }

    /// Folds joint j's buffered rows into N_j and b_j.
    fn flush(&mut self, j: usize) {
        let f = self.filled[j];
        if f == 0 {
            return;
        }
        let x = self.block[j].rows(0, f);
        let t = self.block_tau[j].rows(0, f);
        self.n[j].gemm_tr(1.0, &x, &x, 1.0);
        self.b[j].gemv_tr(1.0, &x, &t, 1.0);
        self.filled[j] = 0;
    }

    /// Folds the buffered rows in: call before estimating (adding rows afterwards is fine).
    pub fn finish(&mut self) {
        for j in 0..self.n.len() {
            self.flush(j);
        }
    }
}

impl LeastSquares for NormalEquations {
    fn base(&self) -> usize {
        self.r
    }
    fn joints(&self) -> usize {
        self.n.len()
    }
    fn rows(&self, j: usize) -> usize {
        self.rows[j]
    }
    fn rank(&self, j: usize) -> usize {
        let ev = self.n[j].clone().symmetric_eigen().eigenvalues;
        let top = ev.amax();
        ev.iter().filter(|&&l| l > 1e-12 * top).count()
    }
    fn effort_squares(&self, j: usize) -> f64 {
        self.s[j]
    }
    fn square_root(&self, w: &[f64]) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let r = self.r;
        let (mut n, mut b) = (DMatrix::zeros(r, r), DVector::zeros(r));
        for (j, &wj) in w.iter().enumerate() {
            n += &self.n[j] * wj;
            b += &self.b[j] * wj;
        }
        let l = n.cholesky()?.l();
        let z = l.solve_lower_triangular(&b)?;
        Some((l.transpose(), z))
    }
    /// (Call [`NormalEquations::finish`] first.)
    fn residual(&self, j: usize, beta: &DVector<f64>) -> f64 {
        let nb = &self.n[j] * beta;
        (self.s[j] - 2.0 * beta.dot(&self.b[j]) + beta.dot(&nb)).max(0.0)
    }
    /// β̂, the inverse normal matrix and the condition number of W_b for joint weights `w`.
    /// The normal matrix is equilibrated first (`D N D`, `D = diag(N_ii)^(-1/2)`: the base
    /// parameters mix kg, kg·m, kg·m² and friction units) and β̂ refined once,
    /// `β̂ += N⁻¹ (b − N β̂)`; the condition number reported is that of the unscaled W_b.
    fn solve(&self, w: &[f64]) -> Option<Solution> {
        let r = self.r;
        let mut n = DMatrix::zeros(r, r);
        let mut b = DVector::zeros(r);
        for (j, &wj) in w.iter().enumerate() {
            n += &self.n[j] * wj;
            b += &self.b[j] * wj;
        }
        let eig = n.clone().symmetric_eigen();
        let (lmax, lmin) = (eig.eigenvalues.max(), eig.eigenvalues.min());
        if !(lmin > 0.0 && lmax.is_finite()) {
            return None;
        }
        let d = DVector::from_iterator(r, (0..r).map(|i| 1.0 / n[(i, i)].sqrt()));
        let scaled = DMatrix::from_fn(r, r, |i, k| d[i] * n[(i, k)] * d[k]);
        let chol = scaled.cholesky()?;
        let solve = |rhs: &DVector<f64>| chol.solve(&rhs.component_mul(&d)).component_mul(&d);
        let mut beta = solve(&b);
        let correction = solve(&(&b - &n * &beta));
        beta += correction;
        let inv_scaled = chol.inverse();
        let inv = DMatrix::from_fn(r, r, |i, k| d[i] * inv_scaled[(i, k)] * d[k]);
        Some(Solution {
            beta,
            inverse: inv,
            condition: (lmax / lmin).sqrt(),
        })
    }
}

/// β̂ by OLS from the stacked regressor `w` (all parameters) and the efforts `tau` (stacked the
/// same way), on the base parameters `base` of `w`. `None` when there are no more rows than
/// base parameters.
pub fn ordinary_least_squares(
    w: &DMatrix<f64>,
    tau: &[f64],
    base: &BaseParameters,
) -> Option<Estimate> {
    ordinary(&StackedRows::new(
        w.select_columns(&base.independent),
        tau,
        1,
    )?)
}

/// β̂ by WLS, for a stack whose rows cycle through `joints` joints (the driven joints of each
/// sample, as [`crate::IdentificationModel::stack`] writes them).
pub fn weighted_least_squares(
    w: &DMatrix<f64>,
    tau: &[f64],
    base: &BaseParameters,
    joints: usize,
) -> Option<Estimate> {
    weighted(&StackedRows::new(
        w.select_columns(&base.independent),
        tau,
        joints,
    )?)
}
