//! Forward kinematics: link placements `oMi = oM(λ(i)) · X_tree(i) · X_J(q_i)` and velocities.
use crate::error::{check, DynamicsError};
use crate::trig::sin_cos_all;
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Motion, PaddedSe3, Se3};

/// sin and cos of every joint angle, into `data.sin_q` and `data.cos_q` (one SIMD pass).
#[inline(always)]
pub(crate) fn joint_sin_cos(data: &mut Data, q: &[f64]) {
    sin_cos_all(q, &mut data.sin_q, &mut data.cos_q);
}

/// `X_tree · X_J(q)` of joint i after [`joint_sin_cos`] (`JointKind::joint_placement_at`).
#[inline(always)]
pub(crate) fn joint_placement_of(model: &Model, data: &Data, i: usize, q: &[f64]) -> Se3 {
    let x_tree = &model.joint_placements[i];
    let k = model.idx_q[i];
    model.kinds[i].joint_placement_at(x_tree, q, &data.sin_q, &data.cos_q, k)
}

/// [`joint_placement_of`] in the padded layout.
#[inline(always)]
pub(crate) fn joint_placement_padded(model: &Model, data: &Data, i: usize, q: &[f64]) -> PaddedSe3 {
    let x_tree = PaddedSe3::from(&model.joint_placements[i]);
    let k = model.idx_q[i];
    model.kinds[i].joint_placement_padded_at(&x_tree, q, &data.sin_q, &data.cos_q, k)
}

/// World placements of all links, `data.o_m_i = oM(λ) · (X_tree · X_J(q))`; of `Data`'s
/// public fields, writes only `data.o_m_i`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    check("q", q, model.nq)?;
    world_placements_padded(model, data, q);
    for (o, padded) in data.o_m_i.iter_mut().zip(&data.o_m_i_padded).skip(1) {
        *o = Se3::from(padded);
    }
    Ok(())
}

/// `data.o_m_i_padded[i] = oM(λ) · (X_tree · X_J(q))`, from the base placement `data.o_m_i[0]`.
/// The joint placements do not depend on each other, so only one product per link is on the
/// chain, and the chain runs on [`PaddedSe3`] (whole-register products, reloads without
/// store-forwarding stalls).
#[inline(always)]
pub(crate) fn world_placements_padded(model: &Model, data: &mut Data, q: &[f64]) {
    joint_sin_cos(data, q);
    data.o_m_i_padded[0] = PaddedSe3::from(&data.o_m_i[0]);
    for i in 1..=model.nv {
        let li = joint_placement_of(model, data, i, q);
        data.o_m_i_padded[i] = data.o_m_i_padded[model.parents[i]].mul_se3(&li);
    }
}

/// Placements (`data.li_m_i`, `data.o_m_i`) and spatial velocities `v_i = iX_λ v_λ + S_i q̇_i`
/// (`data.v`, in link frames).
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    joint_sin_cos(data, q);
    for i in 1..=model.nv {
        let p = model.parents[i];
        let li = joint_placement_of(model, data, i, q);
        data.o_m_i[i] = data.o_m_i[p] * li;
        data.li_m_i[i] = li;
        let vp = data.v[p];
        data.v[i] = model.kinds[i].plus_joint_motion(li.inv_act_motion(&vp), qd[model.idx_v[i]]);
    }
    Ok(())
}

/// World placement of a frame fixed on `link` at `placement` (after [`forward_kinematics`]).
pub fn frame_placement(data: &Data, link: usize, placement: &Se3) -> Result<Se3, DynamicsError> {
    let o = data
        .o_m_i
        .get(link)
        .ok_or(DynamicsError::UnknownLink(link))?;
    Ok(o * placement)
}

/// The twist of a frame fixed on `link` at `placement` (after [`forward_kinematics_velocity`]),
/// local-world-aligned: the linear velocity of the frame's origin and the angular velocity,
/// both in world axes, `[R (v + ω × p); R ω]` with `(v, ω)` the link's spatial velocity in its
/// own frame, `R` its world rotation and `p` the frame's origin in link coordinates.
pub fn frame_velocity(data: &Data, link: usize, placement: &Se3) -> Result<Motion, DynamicsError> {
    let (o, v) = match (data.o_m_i.get(link), data.v.get(link)) {
        (Some(o), Some(v)) => (o, v),
        _ => return Err(DynamicsError::UnknownLink(link)),
    };
    let p = placement.trans;
    Ok(Motion {
        lin: o.rot * (v.lin + v.ang.cross(&p)),
        ang: o.rot * v.ang,
    })
}
