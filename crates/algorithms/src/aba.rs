//! Articulated-body algorithm for forward dynamics (Featherstone 2008, §7.3; `spatial_v2`
//! `FDab.m`).
use crate::error::{check, DynamicsError};
use crate::kinematics::{joint_placement_of, joint_sin_cos};
use crate::linalg::inertia_to_parent;
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Force, Motion, Vec3, Vec6};
use nalgebra::DVector;

/// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) into `data.qdd`, in three passes:
/// velocities and bias forces `p_i = v_i ×* I_i v_i`; articulated inertias
/// `U = I^A S`, `D = Sᵀ U`, `u = τ − Sᵀ p^A`, `I^A_λ += X*(I^A − U D⁻¹ Uᵀ)X`,
/// `p^A_λ += X*(p^A + I^a c + U D⁻¹ u)`; accelerations `q̈ = D⁻¹(u − Uᵀ a')`.
/// Also writes `data.li_m_i`, the link-frame velocities `data.v` and accelerations `data.a`
/// (with gravity as the base acceleration, `data.a[0] = (−g, 0)`).
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    check("tau", tau, model.nv)?;
    joint_sin_cos(data, q);
    for i in 1..=model.nv {
        let (p, kind) = (model.parents[i], model.kinds[i]);
        let li = joint_placement_of(model, data, i, q);
        data.li_m_i[i] = li;
        let qd_i = qd[model.idx_v[i]];
        let v = kind.plus_joint_motion(li.inv_act_motion(&data.v[p]), qd_i);
        data.a[i] = kind.cross_joint_axis(&v) * qd_i; // c_i, the velocity-product term
        let inertia = &model.inertias[i];
        data.ia[i] = inertia.to_matrix();
        data.pa[i] = v.cross_force(&inertia.mul_motion(&v)).to_vec6();
        data.v[i] = v;
    }
    for i in (1..=model.nv).rev() {
        let k = model.kinds[i].axis_index();
        let u_col = data.ia[i].column(k).into_owned();
        let d_inv = 1.0 / u_col[k];
        let u = tau[model.idx_v[i]] - data.pa[i][k];
        data.u_col[i] = u_col;
        data.d_inv[i] = d_inv;
        data.u[i] = u;
        let p = model.parents[i];
        if p > 0 {
            let ia = data.ia[i] - u_col * u_col.transpose() * d_inv;
            let c = data.a[i].to_vec6();
            let pa = data.pa[i] + ia * c + u_col * (u * d_inv);
            let x = data.li_m_i[i];
            data.ia[p] += inertia_to_parent(&x, &ia);
            let fp = x.act_force(&Force::from_vec6(&pa)).to_vec6();
            data.pa[p] += fp;
        }
    }
    data.a[0] = Motion::new(-model.gravity, Vec3::zeros());
    for i in 1..=model.nv {
        let a = data.li_m_i[i].inv_act_motion(&data.a[model.parents[i]]) + data.a[i];
        let qdd = (data.u[i] - data.u_col[i].dot(&a.to_vec6())) * data.d_inv[i];
        data.qdd[model.idx_v[i]] = qdd;
        data.a[i] = model.kinds[i].plus_joint_motion(a, qdd);
    }
    Ok(&data.qdd)
}

/// ABA with all quantities in world coordinates (as Pinocchio's `aba` with
/// `Convention::WORLD`): no 6×6 transforms in the backward pass. Same result as [`aba`].
/// Writes `data.qdd` and the world placements `data.o_m_i` (its world-frame velocities and
/// accelerations are scratch).
pub fn aba_world<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    check("tau", tau, model.nv)?;
    aba_world_passes(model, data, q, Some(qd), tau, -model.gravity);
    Ok(&data.qdd)
}

/// `x = M(q)⁻¹ b` in O(n), into `data.qdd`: ABA (in world coordinates, as [`aba_world`]) at
/// q̇ = 0 and without gravity, where `q̈ = M⁻¹ (τ − C q̇ − g)` is `M⁻¹ τ`. The articulated
/// inertias factor M without forming it (Featherstone 2008, §7.3). Writes `data.qdd` and
/// `data.o_m_i`, as [`aba_world`].
pub fn solve_mass_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    b: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    check("b", b, model.nv)?;
    aba_world_passes(model, data, q, None, b, Vec3::zeros());
    Ok(&data.qdd)
}

/// The three passes of the world-frame ABA into `data.qdd`, for the linear base acceleration
/// `a0` (world axes; `−g` puts gravity in) and the velocities `qd` (`None`: at rest, no
/// velocity-product or bias terms): forward `oX_i`, `s_i = oS_i`, `v_i = v_λ + s_i q̇_i`,
/// `c_i = v_i × s_i q̇_i`, `I_i = oI_i`, `p_i = v_i ×* I_i v_i`; backward `U = I^A s`,
/// `D = sᵀ U`, `u = τ − sᵀ p^A`, `I^A_λ += I^A − U D⁻¹ Uᵀ`, `p^A_λ += p^A + I^a c + U D⁻¹ u`;
/// forward `a' = a_λ + c`, `q̈ = D⁻¹ (u − Uᵀ a')`, `a_i = a' + s q̈`.
#[inline(always)]
fn aba_world_passes(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    tau: &[f64],
    a0: Vec3,
) {
    joint_sin_cos(data, q);
    for i in 1..=model.nv {
        let (p, kind) = (model.parents[i], model.kinds[i]);
        let li = joint_placement_of(model, data, i, q);
        let o = data.o_m_i[p] * li;
        data.o_m_i[i] = o;
        let s = kind.world_axis(&o);
        let inertia = model.inertias[i].transformed(&o);
        data.ia[i] = inertia.to_matrix();
        data.axis[i] = s.to_vec6();
        match qd {
            Some(qd) => {
                let qd_i = qd[model.idx_v[i]];
                let v = data.o_v[p] + s * qd_i;
                data.o_a[i] = v.cross(&s) * qd_i; // c_i
                data.pa[i] = v.cross_force(&inertia.mul_motion(&v)).to_vec6();
                data.o_v[i] = v;
            }
            None => {
                data.o_a[i] = Motion::zero();
                data.pa[i] = Vec6::zeros();
            }
        }
    }
    for i in (1..=model.nv).rev() {
        let s = data.axis[i];
        let u_col = data.ia[i] * s;
        let d_inv = 1.0 / s.dot(&u_col);
        let u = tau[model.idx_v[i]] - s.dot(&data.pa[i]);
        data.u_col[i] = u_col;
        data.d_inv[i] = d_inv;
        data.u[i] = u;
        let p = model.parents[i];
        if p > 0 {
            let ia = data.ia[i] - u_col * u_col.transpose() * d_inv;
            let pa = data.pa[i] + ia * data.o_a[i].to_vec6() + u_col * (u * d_inv);
            data.ia[p] += ia;
            data.pa[p] += pa;
        }
    }
    data.o_a[0] = Motion::new(a0, Vec3::zeros());
    for i in 1..=model.nv {
        let a = data.o_a[model.parents[i]] + data.o_a[i];
        let qdd = (data.u[i] - data.u_col[i].dot(&a.to_vec6())) * data.d_inv[i];
        data.qdd[model.idx_v[i]] = qdd;
        data.o_a[i] = a + Motion::from_vec6(&data.axis[i]) * qdd;
    }
}
