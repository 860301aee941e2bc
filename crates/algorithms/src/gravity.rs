//! Generalised gravity g(q): RNEA with q̇ = q̈ = 0, where every link acceleration is the pure
//! linear `a_i = −ⁱR₀ g` and the link force is `f_i = I_i a_i`.
use crate::error::{check, DynamicsError};
use crate::kinematics::joint_placement;
use crate::rnea::joint_force;
use crate::Data;
use ambf_model::Model;
use ambf_spatial::{Force, Motion, Vec3};
use nalgebra::DVector;

/// g(q) = ∂V/∂q, into `data.g` (also updates `data.li_m_i`).
pub fn gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nv)?;
    data.a[0] = Motion::new(-model.gravity, Vec3::zeros());
    for i in 1..=model.nv {
        let p = model.parents[i];
        let li = joint_placement(model.kinds[i], &model.joint_placements[i], q[i - 1]);
        data.li_m_i[i] = li;
        // Only the linear part is non-zero: a_i = Rᵀ a_λ.
        let a = li.rot.tr_mul(&data.a[p].lin);
        data.a[i] = Motion::new(a, Vec3::zeros());
        let inertia = &model.inertias[i];
        data.f[i] = Force::new(a * inertia.mass, inertia.h.cross(&a));
    }
    for i in (1..=model.nv).rev() {
        data.g[i - 1] = joint_force(model.kinds[i], &data.f[i]);
        let p = model.parents[i];
        if p > 0 {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
    Ok(&data.g)
}
