//! Task-space (operational-space) inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (Khatib 1987).
use crate::crba::crba;
use crate::error::DynamicsError;
use crate::jacobian::{frame_jacobian_from_kinematics, ReferenceFrame};
use crate::kinematics::forward_kinematics;
use crate::linalg::{cholesky_in_place, forward_substitute};
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3};
use nalgebra::SymmetricEigen;

/// Λ of a frame into `data.lambda`. `J M⁻¹ Jᵀ = Yᵀ Y` with `L Y = Jᵀ` (M = L Lᵀ). The inverse
/// is taken by eigen-decomposition: with `damping` μ > 0 each eigenvalue σ becomes
/// σ / (σ² + μ²) (damped least squares), otherwise directions with σ below 1e-12 σ_max are
/// dropped, so Λ stays bounded at singular configurations (where a direction cannot be moved).
/// Also leaves M in `data.m` and the Jacobian in `data.j`.
pub fn task_space_inertia<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
    damping: f64,
) -> Result<&'d Mat6, DynamicsError> {
    crba(model, data, q)?;
    forward_kinematics(model, data, q)?;
    frame_jacobian_from_kinematics(model, data, link, placement, rf)?;
    data.chol.copy_from(&data.m);
    if !cholesky_in_place(&mut data.chol) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    data.jt.copy_from(&data.j);
    for r in 0..6 {
        let mut row = data.jt.row_mut(r).transpose();
        forward_substitute(&data.chol, row.column_mut(0));
        data.jt.row_mut(r).copy_from(&row.transpose());
    }
    let a: Mat6 = &data.jt * data.jt.transpose();
    let eig = SymmetricEigen::new(a);
    let smax = eig.eigenvalues.max().max(0.0);
    let mut inv = Mat6::zeros();
    for k in 0..6 {
        let s = eig.eigenvalues[k];
        let w = if damping > 0.0 {
            s.max(0.0) / (s * s + damping * damping)
        } else if s > 1e-12 * smax && s > 0.0 {
            1.0 / s
        } else {
            0.0
        };
        let v = eig.eigenvectors.column(k);
        inv += v * v.transpose() * w;
    }
    data.lambda = inv;
    Ok(&data.lambda)
}
