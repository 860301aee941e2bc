//! Frame Jacobians and the Jacobian-derivative bias J̇ q̇ (Pinocchio's `getFrameJacobian` and
//! `getFrameClassicalAcceleration`).
use crate::error::{check, DynamicsError};
use crate::kinematics::{forward_kinematics, joint_placement_of, joint_sin_cos};
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Motion, Se3, Vec3};
use nalgebra::Matrix6xX;

/// The frame a Jacobian (or a velocity) is expressed in, as in Pinocchio.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Velocity of the frame origin in the frame's own axes (the body Jacobian).
    Local,
    /// Spatial velocity in world axes, at the point that coincides with the world origin
    /// (the spatial Jacobian).
    World,
    /// Velocity of the frame origin in world axes.
    LocalWorldAligned,
}

/// The 6 × n Jacobian of a frame fixed on `link` at `placement` (rows: linear, angular), into
/// `data.j`; runs forward kinematics first (and so writes `data.o_m_i`).
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Result<&'d Matrix6xX<f64>, DynamicsError> {
    forward_kinematics(model, data, q)?;
    frame_jacobian_from_kinematics(model, data, link, placement, rf)
}

/// As [`frame_jacobian`], using the placements already in `data.o_m_i`; writes only `data.j`.
/// Column j of a revolute joint in world axes is `(z_j × (p − p_j), z_j)` and of a prismatic
/// joint `(z_j, 0)`, for the joints supporting `link`; the others are zero.
pub fn frame_jacobian_from_kinematics<'d>(
    model: &Model,
    data: &'d mut Data,
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Result<&'d Matrix6xX<f64>, DynamicsError> {
    if link > model.nv {
        return Err(DynamicsError::UnknownLink(link));
    }
    let o_f = data.o_m_i[link] * *placement;
    let point = match rf {
        ReferenceFrame::World => Vec3::zeros(),
        _ => o_f.trans,
    };
    // Column-major 6 × n: column j − 1 is the contiguous slice [6(j − 1), 6j).
    let cols = data.j.as_mut_slice();
    cols.fill(0.0);
    let mut j = link;
    while j > 0 {
        let Motion { lin, ang } = model.kinds[j].world_axis_at(&data.o_m_i[j], &point);
        let (lin, ang) = match rf {
            ReferenceFrame::Local => (o_f.rot.tr_mul(&lin), o_f.rot.tr_mul(&ang)),
            _ => (lin, ang),
        };
        let c0 = 6 * model.idx_v[j];
        let c = &mut cols[c0..c0 + 6];
        c[..3].copy_from_slice(lin.as_slice());
        c[3..].copy_from_slice(ang.as_slice());
        j = model.parents[j];
    }
    Ok(&data.j)
}

/// J̇(q, q̇) q̇ of a frame: its acceleration at q̈ = 0 without gravity. `Local` gives the
/// spatial acceleration in frame axes, `World` the spatial acceleration in world axes, and
/// `LocalWorldAligned` the classical acceleration of the frame origin (`a + ω × v`) in world
/// axes — each the time derivative of the matching `J q̇`. Writes the link placements
/// (`data.li_m_i`, `data.o_m_i`), velocities (`data.v`) and biases J̇ q̇ (`data.a`, with
/// `data.a[0] = 0`) of every link.
pub fn frame_acceleration_bias(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    link: usize,
    placement: &Se3,
    rf: ReferenceFrame,
) -> Result<Motion, DynamicsError> {
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    if link > model.nv {
        return Err(DynamicsError::UnknownLink(link));
    }
    data.a[0] = Motion::zero(); // no gravity here (ABA leaves a₀ = −g)
    joint_sin_cos(data, q);
    for i in 1..=model.nv {
        let (p, kind) = (model.parents[i], model.kinds[i]);
        let li = joint_placement_of(model, data, i, q);
        data.o_m_i[i] = data.o_m_i[p] * li;
        data.li_m_i[i] = li;
        let qd_i = qd[model.idx_v[i]];
        let v = kind.plus_joint_motion(li.inv_act_motion(&data.v[p]), qd_i);
        data.a[i] = li.inv_act_motion(&data.a[p]) + kind.cross_joint_axis(&v) * qd_i;
        data.v[i] = v;
    }
    let v = placement.inv_act_motion(&data.v[link]);
    let a = placement.inv_act_motion(&data.a[link]);
    let o_f = data.o_m_i[link] * *placement;
    Ok(match rf {
        ReferenceFrame::Local => a,
        ReferenceFrame::World => o_f.act_motion(&a),
        ReferenceFrame::LocalWorldAligned => {
            Motion::new(o_f.rot * (a.lin + v.ang.cross(&v.lin)), o_f.rot * a.ang)
        }
    })
}
