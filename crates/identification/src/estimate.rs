//! Ordinary least squares on the base parameters, with their standard deviations
//! (Swevers et al. 1997; Khalil & Dombre, ch. 12): with the base regressor W_b (the
//! independent columns of the stacked Φ) and the measured efforts τ,
//!
//! `β̂ = argmin |W_b β − τ|²`, `σ̂² = |W_b β̂ − τ|² / (N − r)`, `cov β̂ = σ̂² (W_bᵀ W_b)⁻¹`,
//!
//! computed through the thin SVD of W_b (its condition number, the ratio of the extreme
//! singular values, says how well the excitation determines β).
//!
//! Weighted least squares (Gautier & Poignet 2001) weighs each joint's rows by the inverse of
//! its own noise level, estimated from the residuals of that joint's rows,
//! `σ_j² = |ρ_j|² / (N_j − r_j)` (r_j the rank of the joint's rows of W_b), first of the OLS
//! fit and then of the weighted one (three fits in all); `cov β̂ = (W_bᵀ Σ⁻¹ W_b)⁻¹`.
use ambf_algorithms::BaseParameters;
use nalgebra::{DMatrix, DVector};

/// A least-squares estimate of the base parameters.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// β̂, one per base parameter.
    pub beta: Vec<f64>,
    /// The standard deviation of each β̂_i (from the residual's variance).
    pub std: Vec<f64>,
    /// The RMS of the residual W_b β̂ − τ.
    pub residual_rms: f64,
    /// The condition number of W_b (weighted, for WLS).
    pub condition: f64,
    /// WLS: the noise level σ_j of each joint's rows (empty for OLS).
    pub joint_sigma: Vec<f64>,
}

/// β̂ from the stacked regressor `w` (all parameters) and the efforts `tau` (stacked the same
/// way), on the base parameters `base` of `w`. `None` when there are no more rows than base
/// parameters.
pub fn ordinary_least_squares(
    w: &DMatrix<f64>,
    tau: &[f64],
    base: &BaseParameters,
) -> Option<Estimate> {
    let r = base.len();
    let rows = w.nrows();
    if rows <= r || tau.len() != rows {
        return None;
    }
    let wb = w.select_columns(&base.independent);
    let svd = wb.clone().svd(true, true);
    let (s_max, s_min) = (svd.singular_values.max(), svd.singular_values.min());
    let t = DVector::from_column_slice(tau);
    let beta = svd.solve(&t, 0.0).ok()?;
    let residual = &wb * &beta - &t;
    let sigma2 = residual.norm_squared() / (rows - r) as f64;
    // (W_bᵀ W_b)⁻¹ = V S⁻² Vᵀ: the diagonal is Σ_j V_ij² / s_j².
    let v_t = svd.v_t.as_ref()?;
    let std = (0..r)
        .map(|i| {
            let d: f64 = (0..r)
                .map(|j| v_t[(j, i)].powi(2) / svd.singular_values[j].powi(2))
                .sum();
            (sigma2 * d).sqrt()
        })
        .collect();
    Some(Estimate {
        beta: beta.iter().copied().collect(),
        std,
        residual_rms: (residual.norm_squared() / rows as f64).sqrt(),
        condition: s_max / s_min,
        joint_sigma: Vec::new(),
    })
}

/// β̂ by weighted least squares, for a stack whose rows cycle through `joints` joints (the
/// driven joints of each sample, as [`crate::IdentificationModel::stack`] writes them).
/// `None` when a joint has no more rows than its rank, or its residual is zero (nothing to
/// weigh by: use OLS).
pub fn weighted_least_squares(
    w: &DMatrix<f64>,
    tau: &[f64],
    base: &BaseParameters,
    joints: usize,
) -> Option<Estimate> {
    let rows = w.nrows();
    if joints == 0 || !rows.is_multiple_of(joints) {
        return None;
    }
    let wb = w.select_columns(&base.independent);
    let t = DVector::from_column_slice(tau);
    let ranks: Vec<usize> = (0..joints)
        .map(|j| {
            let idx: Vec<usize> = (j..rows).step_by(joints).collect();
            let wj = wb.select_rows(&idx);
            let tol = 1e-10 * wj.amax().max(1e-300);
            wj.svd(false, false).rank(tol)
        })
        .collect();
    let n_j = rows / joints;
    if ranks.iter().any(|&r| n_j <= r) {
        return None;
    }
    // σ_j from the residual of the current fit, refitted: the OLS residual of a quiet joint
    // carries the error the noisy joints put into β̂; two reweightings remove most of it.
    let mut beta = DVector::from_vec(ordinary_least_squares(w, tau, base)?.beta);
    let mut sigma = vec![0.0; joints];
    let mut est = None;
    for _ in 0..3 {
        let residual = &wb * &beta - &t;
        for j in 0..joints {
            let rho: f64 = (j..rows).step_by(joints).map(|r| residual[r].powi(2)).sum();
            sigma[j] = (rho / (n_j - ranks[j]) as f64).sqrt();
            if sigma[j] <= 0.0 || !sigma[j].is_finite() {
                return None;
            }
        }
        // Rows scaled by 1/σ_j: unit noise, so cov β̂ = (W̃ᵀW̃)⁻¹ (the unit variance is used,
        // not the weighted residual's).
        let mut ws = w.clone();
        let mut ts = tau.to_vec();
        for r in 0..rows {
            let s = sigma[r % joints];
            ws.row_mut(r).scale_mut(1.0 / s);
            ts[r] /= s;
        }
        let mut e = ordinary_least_squares(&ws, &ts, base)?;
        let scale = (e.residual_rms.powi(2) * rows as f64 / (rows - base.len()) as f64).sqrt();
        for s in &mut e.std {
            *s /= scale.max(1e-300);
        }
        beta = DVector::from_vec(e.beta.clone());
        est = Some(e);
    }
    let mut est = est?;
    let r = &wb * &beta - &t;
    est.residual_rms = (r.norm_squared() / rows as f64).sqrt();
    est.joint_sigma = sigma;
    Some(est)
}
