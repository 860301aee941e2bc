//! The Coriolis matrix C(q, q̇) with Ṁ − 2C skew-symmetric (Echeandia & Wensing 2021,
//! "Numerical methods to compute the Coriolis matrix and Christoffel symbols for rigid-body
//! systems"), from the body-level factorisation `C = Σ_i J_iᵀ (I_i J̇_i + (v_i ×*) I_i J_i)`.
use crate::error::DynamicsError;
use crate::kinematics::forward_kinematics_velocity;
use crate::Data;
use ambf_model::{JointKind, Model};
use ambf_spatial::{skew, Mat6, Motion, Vec3, Vec6};
use nalgebra::DMatrix;

/// The 6×6 force cross-product matrix `v ×*` on `[f; n]`: `[[ω×, 0], [v×, ω×]]`.
fn cross_force_matrix(v: &Motion) -> Mat6 {
    let mut m = Mat6::zeros();
    let w = skew(&v.ang);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&v.lin));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// C(q, q̇) into `data.c`. In world coordinates, with joint axes `s_j`, `ṡ_j = v_j × s_j`,
/// composite inertias `I^c_i` and composite `B^c_i = Σ (v_k ×*) I_k` over the subtree of i:
/// `C_kj = s_kᵀ (I^c_d ṡ_j + B^c_d s_j)`, d the deeper of k and j (zero off the support).
pub fn coriolis_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    forward_kinematics_velocity(model, data, q, qd)?;
    for i in 1..=model.nv {
        let o = data.o_m_i[i];
        let v = o.act_motion(&data.v[i]);
        let z = o.rot.column(2).into_owned();
        let s = match model.kinds[i] {
            JointKind::Revolute => Motion::new(o.trans.cross(&z), z),
            JointKind::Prismatic => Motion::new(z, Vec3::zeros()),
        };
        data.axis[i] = s.to_vec6();
        data.axis_dot[i] = v.cross(&s).to_vec6();
        let inertia = model.inertias[i].transformed(&o).to_matrix();
        data.mat6_b[i] = cross_force_matrix(&v) * inertia;
        data.mat6[i] = inertia;
    }
    for i in (1..=model.nv).rev() {
        let p = model.parents[i];
        if p > 0 {
            let (ic, bc) = (data.mat6[i], data.mat6_b[i]);
            data.mat6[p] += ic;
            data.mat6_b[p] += bc;
        }
    }
    data.c.fill(0.0);
    for i in 1..=model.nv {
        let (ic, bc) = (&data.mat6[i], &data.mat6_b[i]);
        let si: Vec6 = data.axis[i];
        let fi: Vec6 = ic * data.axis_dot[i] + bc * si;
        let mut a = i;
        while a > 0 {
            let sa = data.axis[a];
            data.c[(i - 1, a - 1)] = si.dot(&(ic * data.axis_dot[a] + bc * sa));
            data.c[(a - 1, i - 1)] = sa.dot(&fi);
            a = model.parents[a];
        }
    }
    Ok(&data.c)
}
