//! The joint-torque regressor: `τ = Y(q, q̇, q̈) π`, linear in the ten inertial parameters of
//! every link (Atkeson, An & Hollerbach 1986; Pinocchio's `computeJointTorqueRegressor`).
//!
//! Link i's parameters, in its own frame and in Pinocchio's order, are
//! `π_i = [m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` with `h = m c` the first
//! moment and `I` the rotational inertia about the link origin (the "rbi" form of
//! [`ambf_spatial::Inertia`]); `π = [π_1; …; π_n]`, so Y is `nv × 10 nv`.
//!
//! With the link's velocity `v_i = (v, ω)` and spatial acceleration `a_i = (a, α)` of RNEA's
//! forward pass (gravity as the base acceleration), the link force `f_i = I_i a_i + v_i ×* I_i
//! v_i` is `Y_i π_i` with `w = a + ω × v` (the origin's classical acceleration):
//!
//! `f = m w + ([α]× + [ω]×[ω]×) h`, `n = −[w]× h + (L(α) + [ω]× L(ω)) θ_I`,
//!
//! where `L(x) θ_I = I x` for `θ_I = (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz)`. The backward pass
//! carries each `Y_i` to the joints that support link i, `Y[j, π_i] = S_jᵀ (jX_i* Y_i)`,
//! computed in world coordinates as `(oX_j S_j)ᵀ (oX_i* Y_i)`: one transform per column.
use crate::error::{check, DynamicsError};
use crate::kinematics::forward_kinematics_velocity;
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Force, Inertia, Mat3, Motion, Vec3};
use nalgebra::DMatrix;

/// The number of inertial parameters of a link.
pub const LINK_PARAMETERS: usize = 10;

/// Link inertia → its ten parameters `[m, h, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`.
pub fn inertia_parameters(i: &Inertia) -> [f64; LINK_PARAMETERS] {
    let (h, r) = (i.h, i.rot);
    [
        i.mass,
        h.x,
        h.y,
        h.z,
        r[(0, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]
}

/// The ten parameters → the link inertia (any values: a parameter vector need not be a
/// physical body).
pub fn inertia_from_parameters(p: &[f64; LINK_PARAMETERS]) -> Inertia {
    Inertia {
        mass: p[0],
        h: Vec3::new(p[1], p[2], p[3]),
        rot: Mat3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
    }
}

/// The model's parameter vector π (length 10 nv, link by link).
pub fn model_parameters(model: &Model) -> Vec<f64> {
    model
        .inertias
        .iter()
        .skip(1)
        .flat_map(inertia_parameters)
        .collect()
}

/// The columns of `Y_i` (the link force per unit parameter), link frame.
fn link_regressor(v: &Motion, a: &Motion) -> [Force; LINK_PARAMETERS] {
    let (vl, w_ang) = (v.lin, v.ang);
    let w = a.lin + w_ang.cross(&vl);
    let alpha = a.ang;
    let mut cols = [Force::zero(); LINK_PARAMETERS];
    cols[0] = Force::new(w, Vec3::zeros());
    for (k, e) in [Vec3::x(), Vec3::y(), Vec3::z()].iter().enumerate() {
        // ∂f/∂h_k = α × e + ω × (ω × e), ∂n/∂h_k = −w × e = e × w.
        let lin = alpha.cross(e) + w_ang.cross(&w_ang.cross(e));
        cols[1 + k] = Force::new(lin, e.cross(&w));
    }
    // ∂n/∂θ_I: L(α) + [ω]× L(ω), column by column (I x for the unit inertia of each entry).
    let l = |x: &Vec3| -> [Vec3; 6] {
        [
            Vec3::new(x.x, 0.0, 0.0),
            Vec3::new(x.y, x.x, 0.0),
            Vec3::new(0.0, x.y, 0.0),
            Vec3::new(x.z, 0.0, x.x),
            Vec3::new(0.0, x.z, x.y),
            Vec3::new(0.0, 0.0, x.z),
        ]
    };
    let (la, lw) = (l(&alpha), l(&w_ang));
    for k in 0..6 {
        cols[4 + k] = Force::new(Vec3::zeros(), la[k] + w_ang.cross(&lw[k]));
    }
    cols
}

/// The joint-torque regressor Y (nv × 10 nv) at (q, q̇, q̈), into `data.regressor`: `Y π`
/// is `rnea(q, q̇, q̈)` for the model's π ([`model_parameters`]) and for any other π.
/// Writes `li_m_i`, `o_m_i`, `v`, `a` (with `a[0] = (−g, 0)`) and `regressor`.
pub fn joint_torque_regressor<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check("qdd", qdd, model.nv)?;
    forward_kinematics_velocity(model, data, q, qd)?;
    data.a[0] = Motion::new(-model.gravity, Vec3::zeros());
    for i in 1..=model.nv {
        let (p, kind, iv) = (model.parents[i], model.kinds[i], model.idx_v[i]);
        let li = data.li_m_i[i];
        let a = li.inv_act_motion(&data.a[p])
            + kind.joint_motion(qdd[iv])
            + data.v[i].cross(&kind.joint_motion(qd[iv]));
        data.a[i] = a;
    }
    // The joint axes in world coordinates, oS_j = oX_j S_j: a link's columns are carried to
    // the world once, and each supporting joint takes oS_jᵀ of them.
    for j in 1..=model.nv {
        data.o_s[j] = data.o_m_i[j].act_motion(&model.kinds[j].joint_motion(1.0));
    }
    data.regressor.fill(0.0);
    for i in 1..=model.nv {
        let cols = link_regressor(&data.v[i], &data.a[i]);
        let o = data.o_m_i[i];
        let c0 = LINK_PARAMETERS * (i - 1);
        for (k, f) in cols.iter().enumerate() {
            let of = o.act_force(f);
            let mut j = i;
            while j > 0 {
                data.regressor[(model.idx_v[j], c0 + k)] = data.o_s[j].dot(&of);
                j = model.parents[j];
            }
        }
    }
    Ok(&data.regressor)
}
