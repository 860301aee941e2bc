//! Composite-rigid-body algorithm for the joint-space inertia M(q) (Featherstone 2008, §6.2;
//! `spatial_v2` `HandC.m`).
use crate::error::{check, DynamicsError};
use crate::kinematics::joint_placement;
use crate::rnea::joint_force;
use crate::Data;
use ambf_model::{JointKind, Model};
use ambf_spatial::{Force, Inertia, Motion, Vec3};
use nalgebra::DMatrix;

/// `I S` for a z-axis joint: the momentum of a unit joint motion.
#[inline(always)]
fn inertia_times_axis(kind: JointKind, i: &Inertia) -> Force {
    match kind {
        JointKind::Revolute => i.mul_motion(&Motion::new(Vec3::zeros(), Vec3::z())),
        JointKind::Prismatic => i.mul_motion(&Motion::new(Vec3::z(), Vec3::zeros())),
    }
}

/// M(q) into `data.m` (full symmetric): composite inertias `I^c_λ += λX_i* I^c_i iX_λ`, then
/// `F = I^c_i S_i`, `M_ii = S_iᵀ F`, and up the support `F ← λX_j* F`, `M_ij = M_ji = S_jᵀ F`.
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check("q", q, model.nv)?;
    for i in 1..=model.nv {
        let li = joint_placement(model.kinds[i], &model.joint_placements[i], q[i - 1]);
        data.li_m_i[i] = li;
        data.ycrb[i] = model.inertias[i];
    }
    for i in (1..=model.nv).rev() {
        let mut f = inertia_times_axis(model.kinds[i], &data.ycrb[i]);
        data.m[(i - 1, i - 1)] = joint_force(model.kinds[i], &f);
        let mut j = i;
        while model.parents[j] > 0 {
            f = data.li_m_i[j].act_force(&f);
            j = model.parents[j];
            let mij = joint_force(model.kinds[j], &f);
            data.m[(i - 1, j - 1)] = mij;
            data.m[(j - 1, i - 1)] = mij;
        }
        let p = model.parents[i];
        if p > 0 {
            let yc = data.ycrb[i].transformed(&data.li_m_i[i]);
            data.ycrb[p] += yc;
        }
    }
    Ok(&data.m)
}
