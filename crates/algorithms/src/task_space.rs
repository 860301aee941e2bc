//! Task-space (operational-space) inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (Khatib 1987).
use crate::crba::crba;
use crate::error::DynamicsError;
use crate::jacobian::{frame_jacobian_from_kinematics, ReferenceFrame};
use crate::kinematics::forward_kinematics;
use crate::linalg::{cholesky_in_place, damped_inverse};
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3};

/// Λ⁻¹ = J M⁻¹ Jᵀ of a frame into `data.lambda_inv`, as `Yᵀ Y` with `L Y = Jᵀ` (M = L Lᵀ).
/// Writes M into `data.m`, its Cholesky factor L into `data.chol`, the placements into
/// `data.o_m_i` and the Jacobian into `data.j`.
pub fn task_space_inverse_inertia<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Result<&'d Mat6, DynamicsError> {
    crba(model, data, q)?;
    forward_kinematics(model, data, q)?;
    task_space_inverse_inertia_from_kinematics(model, data, link, placement, rf)
}

/// As [`task_space_inverse_inertia`], using the M in `data.m` and the placements in
/// `data.o_m_i` already computed at the same q (a control step that has them saves a pass);
/// writes `data.j`, `data.chol` and `data.lambda_inv`.
pub fn task_space_inverse_inertia_from_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Result<&'d Mat6, DynamicsError> {
    frame_jacobian_from_kinematics(model, data, link, placement, rf)?;
    data.chol.copy_from(&data.m);
    if !cholesky_in_place(&mut data.chol) {
        return Err(DynamicsError::NotPositiveDefinite);
    }
    // W = J L⁻ᵀ row by row (L wᵢ = jᵢᵀ, in place), then J M⁻¹ Jᵀ = W Wᵀ; by hand, so that
    // nothing allocates.
    data.jt.copy_from(&data.j);
    let (n, l, w) = (model.nv, &data.chol, &mut data.jt);
    for r in 0..6 {
        for i in 0..n {
            let mut s = w[(r, i)];
            for k in 0..i {
                s -= l[(i, k)] * w[(r, k)];
            }
            w[(r, i)] = s / l[(i, i)];
        }
    }
    for a in 0..6 {
        for b in 0..=a {
            let v: f64 = (0..n).map(|k| w[(a, k)] * w[(b, k)]).sum();
            data.lambda_inv[(a, b)] = v;
            data.lambda_inv[(b, a)] = v;
        }
    }
    Ok(&data.lambda_inv)
}

/// Λ of a frame into `data.lambda`, inverted by [`damped_inverse`] so that it stays bounded
/// at singular configurations: `(J M⁻¹ Jᵀ + μ² 1)⁻¹` with `damping` μ > 0, else the exact
/// inverse, or the pseudo-inverse where the frame cannot move in some direction. Also leaves
/// what [`task_space_inverse_inertia`] leaves.
pub fn task_space_inertia<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
    damping: f64,
) -> Result<&'d Mat6, DynamicsError> {
    task_space_inverse_inertia(model, data, q, link, placement, rf)?;
    data.lambda = damped_inverse(&data.lambda_inv, damping);
    Ok(&data.lambda)
}
