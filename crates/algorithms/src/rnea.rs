//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3; `spatial_v2` `ID.m`).
use crate::error::{check, check_links, DynamicsError};
use crate::kinematics::{joint_placement_padded, joint_sin_cos};
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Force, PaddedForce, PaddedInertia, PaddedMotion, PaddedSe3};
use nalgebra::DVector;

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q), with gravity as a fictitious base acceleration a₀ = −g:
/// forward pass `v_i = iX_λ v_λ + S q̇_i`, `a_i = iX_λ a_λ + S q̈_i + v_i × S q̇_i`,
/// `f_i = I_i a_i + v_i ×* I_i v_i`; backward pass `τ_i = Sᵀ f_i`, `f_λ += λX_i f_i`.
/// Result in `data.tau`, the only public field of `Data` it writes: the passes run on padded
/// scratch (`iX_λ` from the batched sines and cosines).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("qdd", qdd, model.nv)?;
    rnea_impl(model, data, q, qd, Some(qdd), None)
}

/// RNEA with external forces (Pinocchio's `rnea(model, data, q, v, a, fext)`):
/// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q) − Σ_i J_iᵀ fext_i`, for the wrench `fext[i]` applied to
/// link i, in link i's frame (one entry per link; entry 0, the world, is not used). The
/// forward pass takes `f_i = I_i a_i + v_i ×* I_i v_i − fext_i`; the backward pass is the
/// map of [`link_wrench_torques`]. Result in `data.tau`, as [`rnea`].
pub fn rnea_with_external_forces<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    fext: &[Force],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("qdd", qdd, model.nv)?;
    check_links("fext", fext, model)?;
    rnea_impl(model, data, q, qd, Some(qdd), Some(fext))
}

/// Nonlinear effects h(q, q̇) = C(q, q̇) q̇ + g(q) (RNEA with q̈ = 0), into `data.tau` (as
/// [`rnea`], the only public field it writes).
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    rnea_impl(model, data, q, qd, None, None)
}

fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: Option<&[f64]>,
    fext: Option<&[Force]>,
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
        let mut f = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        if let Some(fext) = fext {
            f = f - PaddedForce::from(&fext[i]);
        }
        data.f_padded[i] = f;
        (data.li_m_i_padded[i], data.v_padded[i], data.a_padded[i]) = (li, v, a);
    }
    backward_pass(
        model,
        &data.li_m_i_padded,
        &mut data.f_padded,
        &mut data.tau,
    );
    Ok(&data.tau)
}

/// The joint torques of link wrenches, `τ = Σ_i J_i(q)ᵀ f_i`, for the wrench `f[i]` on link
/// i in link i's frame (one entry per link; entry 0, the world, is not used), into
/// `data.tau` (the only public field it writes): RNEA's backward pass on the wrenches alone,
/// O(n), at the placements of `q`. (`J_i` is link i's Jacobian in its own frame,
/// [`crate::ReferenceFrame::Local`].)
pub fn link_wrench_torques<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    f: &[Force],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    check_links("f", f, model)?;
    joint_sin_cos(data, q);
    for (i, fi) in f.iter().enumerate().skip(1) {
        data.li_m_i_padded[i] = joint_placement_padded(model, data, i, q);
        data.f_padded[i] = PaddedForce::from(fi);
    }
    backward_pass(
        model,
        &data.li_m_i_padded,
        &mut data.f_padded,
        &mut data.tau,
    );
    Ok(&data.tau)
}

/// RNEA's backward pass (`ID.m`): `τ_i = S_iᵀ f_i`, `f_λ += λX_i* f_i` from the leaves to
/// the root, for link-frame forces `f` (consumed: each becomes its subtree's total) and the
/// link placements in their parents `li_m_i`.
#[inline(always)]
fn backward_pass(
    model: &Model,
    li_m_i: &[PaddedSe3],
    f: &mut [PaddedForce],
    tau: &mut DVector<f64>,
) {
    for i in (1..=model.nv).rev() {
        let fi = f[i];
        tau[model.idx_v[i]] = model.kinds[i].joint_force_padded(&fi);
        let p = model.parents[i];
        if p > 0 {
            f[p] += li_m_i[i].act_force(&fi);
        }
    }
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
