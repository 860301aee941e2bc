//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3; `spatial_v2` `ID.m`).
use crate::error::{check, DynamicsError};
use crate::kinematics::{cross_joint_motion, joint_motion, joint_placement_of, joint_sin_cos};
use crate::Data;
use ambf_model::{JointKind, Model};
use ambf_spatial::{Force, Motion, PaddedForce, PaddedMotion, Vec3};
use nalgebra::DVector;

/// `Sᵀ f` for a z-axis joint.
#[inline(always)]
pub(crate) fn joint_force(kind: JointKind, f: &Force) -> f64 {
    match kind {
        JointKind::Revolute => f.ang.z,
        JointKind::Prismatic => f.lin.z,
    }
}

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q), with gravity as a fictitious base acceleration a₀ = −g:
/// forward pass `v_i = iX_λ v_λ + S q̇_i`, `a_i = iX_λ a_λ + S q̈_i + v_i × S q̇_i`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass `τ_i = Sᵀ f_i`, `f_λ += λX_i f_i`.
/// Result in `data.tau`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("qdd", qdd, model.nv)?;
    rnea_impl(model, data, q, qd, Some(qdd))
}

/// Nonlinear effects h(q, q̇) = C(q, q̇) q̇ + g(q) (RNEA with q̈ = 0), into `data.tau`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    rnea_impl(model, data, q, qd, None)
}

fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nv)?;
    check("qd", qd, model.nv)?;
    joint_sin_cos(data, q);
    data.a[0] = Motion::new(-model.gravity, Vec3::zeros());
    for i in 1..=model.nv {
        let (p, kind) = (model.parents[i], model.kinds[i]);
        let li = joint_placement_of(model, data, i, q);
        data.li_m_i[i] = li;
        let v = li.inv_act_motion(&data.v[p]) + joint_motion(kind, qd[i - 1]);
        let mut a = li.inv_act_motion(&data.a[p]) + cross_joint_motion(kind, &v, qd[i - 1]);
        if let Some(qdd) = qdd {
            a += joint_motion(kind, qdd[i - 1]);
        }
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        data.v[i] = v;
        data.a[i] = a;
    }
    for i in (1..=model.nv).rev() {
        data.tau[i - 1] = joint_force(model.kinds[i], &data.f[i]);
        let p = model.parents[i];
        if p > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
    Ok(&data.tau)
}

/// The base acceleration `a₀ = (−g, 0)` (gravity as a fictitious acceleration), padded.
#[inline(always)]
pub(crate) fn base_acceleration(model: &Model) -> PaddedMotion {
    let g = &model.gravity;
    PaddedMotion {
        lin: [-g.x, -g.y, -g.z, 0.0],
        ang: [0.0; 4],
    }
}

/// `τ_i = oS_iᵀ f_i`, `f_λ += f_i` for world-frame axes `s` and forces `f` (consumed).
#[inline(always)]
pub(crate) fn world_backward_pass(
    model: &Model,
    s: &[PaddedMotion],
    f: &mut [PaddedForce],
    tau: &mut DVector<f64>,
) {
    for i in (1..=model.nv).rev() {
        tau[i - 1] = s[i].dot(&f[i]);
        let (p, fi) = (model.parents[i], f[i]);
        if p > 0 {
            f[p] += fi;
        }
    }
}
