//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3; `spatial_v2` `ID.m`).
use crate::error::{check, DynamicsError};
use crate::kinematics::{joint_placement_padded, joint_sin_cos};
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{PaddedForce, PaddedInertia, PaddedMotion};
use nalgebra::DVector;

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q), with gravity as a fictitious base acceleration a₀ = −g:
/// forward pass `v_i = iX_λ v_λ + S q̇_i`, `a_i = iX_λ a_λ + S q̈_i + v_i × S q̇_i`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass `τ_i = Sᵀ f_i`, `f_λ += λX_i f_i`.
/// Result in `data.tau`. The passes run on the padded layout (`iX_λ` from the batched sines
/// and cosines); the link-frame `data.li_m_i`, `data.v`, `data.a`, `data.f` and `data.o_m_i`
/// are left as they were.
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
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    joint_sin_cos(data, q);
    data.v_padded[0] = PaddedMotion::default();
    data.a_padded[0] = base_acceleration(model);
    for i in 1..=model.nv {
        let (p, kind) = (model.parents[i], model.kinds[i]);
        let li = joint_placement_padded(model, data, i, q);
        let iv = model.idx_v[i];
        let v = kind.plus_joint_motion_padded(li.inv_act_motion(&data.v_padded[p]), qd[iv]);
        let mut a = kind
            .cross_joint_axis_padded(&v)
            .scale_add(qd[iv], &li.inv_act_motion(&data.a_padded[p]));
        if let Some(qdd) = qdd {
            a = kind.plus_joint_motion_padded(a, qdd[iv]);
        }
        let inertia = PaddedInertia::from(&model.inertias[i]);
        data.f_padded[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        (data.li_m_i_padded[i], data.v_padded[i], data.a_padded[i]) = (li, v, a);
    }
    for i in (1..=model.nv).rev() {
        let f = data.f_padded[i];
        data.tau[model.idx_v[i]] = model.kinds[i].joint_force_padded(&f);
        let p = model.parents[i];
        if p > 0 {
            data.f_padded[p] += data.li_m_i_padded[i].act_force(&f);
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
        tau[model.idx_v[i]] = s[i].dot(&f[i]);
        let (p, fi) = (model.parents[i], f[i]);
        if p > 0 {
            f[p] += fi;
        }
    }
}
