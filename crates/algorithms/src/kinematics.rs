//! Forward kinematics: link placements `oMi = oM(λ(i)) · X_tree(i) · X_J(q_i)` and velocities.
use crate::error::{check, DynamicsError};
use crate::trig::sin_cos_all;
use crate::Data;
use ambf_model::{JointKind, Model};
use ambf_spatial::{Motion, PaddedMotion, PaddedSe3, Se3, Vec3};

/// `X_tree · X_J(q)`: rotation about or translation along the local z axis.
#[inline(always)]
pub(crate) fn joint_placement(kind: JointKind, x_tree: &Se3, q: f64) -> Se3 {
    match kind {
        JointKind::Revolute => {
            let (s, c) = q.sin_cos();
            x_tree.mul_rot_z(s, c)
        }
        JointKind::Prismatic => x_tree.mul_trans_z(q),
    }
}

/// sin and cos of every joint angle, into `data.sin_q` and `data.cos_q` (one SIMD pass).
#[inline(always)]
pub(crate) fn joint_sin_cos(data: &mut Data, q: &[f64]) {
    sin_cos_all(q, &mut data.sin_q, &mut data.cos_q);
}

/// [`joint_placement`] of joint i after [`joint_sin_cos`].
#[inline(always)]
pub(crate) fn joint_placement_of(model: &Model, data: &Data, i: usize, q: &[f64]) -> Se3 {
    let x_tree = &model.joint_placements[i];
    match model.kinds[i] {
        JointKind::Revolute => x_tree.mul_rot_z(data.sin_q[i - 1], data.cos_q[i - 1]),
        JointKind::Prismatic => x_tree.mul_trans_z(q[i - 1]),
    }
}

/// [`joint_placement_of`] in the padded layout.
#[inline(always)]
pub(crate) fn joint_placement_padded(model: &Model, data: &Data, i: usize, q: &[f64]) -> PaddedSe3 {
    let x_tree = PaddedSe3::from(&model.joint_placements[i]);
    match model.kinds[i] {
        JointKind::Revolute => x_tree.mul_rot_z(data.sin_q[i - 1], data.cos_q[i - 1]),
        JointKind::Prismatic => x_tree.mul_trans_z(q[i - 1]),
    }
}

/// `m + S q̇` for a z-axis joint (padded).
#[inline(always)]
pub(crate) fn plus_joint_motion(kind: JointKind, mut m: PaddedMotion, qd: f64) -> PaddedMotion {
    match kind {
        JointKind::Revolute => m.ang[2] += qd,
        JointKind::Prismatic => m.lin[2] += qd,
    }
    m
}

/// `v × S` for a z-axis joint (padded; times q̇ it is the velocity-product acceleration).
#[inline(always)]
pub(crate) fn cross_joint_axis(kind: JointKind, v: &PaddedMotion) -> PaddedMotion {
    match kind {
        JointKind::Revolute => v.cross_rot_z(),
        JointKind::Prismatic => v.cross_trans_z(),
    }
}

/// The world-frame axis `oS_i = oX_i S_i` of joint i from its world placement `o` (of link i).
#[inline(always)]
pub(crate) fn world_axis(kind: JointKind, o: &PaddedSe3) -> PaddedMotion {
    match kind {
        JointKind::Revolute => o.rot_z_axis(),
        JointKind::Prismatic => o.trans_z_axis(),
    }
}

/// The joint motion `S q̇` of a z-axis joint.
#[inline(always)]
pub(crate) fn joint_motion(kind: JointKind, qd: f64) -> Motion {
    match kind {
        JointKind::Revolute => Motion::new(Vec3::zeros(), Vec3::new(0.0, 0.0, qd)),
        JointKind::Prismatic => Motion::new(Vec3::new(0.0, 0.0, qd), Vec3::zeros()),
    }
}

/// `v × S q̇` for a z-axis joint (the velocity-product acceleration of the joint).
#[inline(always)]
pub(crate) fn cross_joint_motion(kind: JointKind, v: &Motion, qd: f64) -> Motion {
    match kind {
        JointKind::Revolute => v.cross_rot_z() * qd,
        JointKind::Prismatic => v.cross_trans_z() * qd,
    }
}

/// World placements of all links, `data.o_m_i = oM(λ) · (X_tree · X_J(q))`.
/// (`data.li_m_i` is left as it was: the dynamics passes compute what they need.)
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    check("q", q, model.nv)?;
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

/// Placements (`li_m_i`, `o_m_i`) and spatial velocities `v_i = iX_λ v_λ + S_i q̇_i` (in link
/// frames).
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check("q", q, model.nv)?;
    check("qd", qd, model.nv)?;
    joint_sin_cos(data, q);
    for i in 1..=model.nv {
        let p = model.parents[i];
        let li = joint_placement_of(model, data, i, q);
        data.o_m_i[i] = data.o_m_i[p] * li;
        data.li_m_i[i] = li;
        let vp = data.v[p];
        data.v[i] = li.inv_act_motion(&vp) + joint_motion(model.kinds[i], qd[i - 1]);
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
