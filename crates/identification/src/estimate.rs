//! Ordinary least squares on the base parameters, with their standard deviations
//! (Swevers et al. 1997; Khalil & Dombre, ch. 12): with the base regressor W_b (the
//! independent columns of the stacked Φ) and the measured efforts τ,
//!
//! `β̂ = argmin |W_b β − τ|²`, `σ̂² = |W_b β̂ − τ|² / (N − r)`, `cov β̂ = σ̂² (W_bᵀ W_b)⁻¹`,
//!
//! computed through the thin SVD of W_b (its condition number, the ratio of the extreme
//! singular values, says how well the excitation determines β).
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
    /// The condition number of W_b.
    pub condition: f64,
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
    })
}
