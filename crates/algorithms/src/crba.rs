//! Composite-rigid-body algorithm for the joint-space inertia M(q) (Featherstone 2008, §6.2;
//! `spatial_v2` `HandC.m`), with every quantity in world coordinates.
use crate::error::{check, DynamicsError};
use crate::kinematics::world_placements_padded;
use crate::Data;
use ambf_model::Model;
use nalgebra::DMatrix;

/// M(q) into `data.m` (full symmetric). In world coordinates the composite inertias are plain
/// sums and the joint axes come straight from the placements, so no force vector is carried
/// from frame to frame:
/// `oY_i = oX_i* Y_i oX_i⁻¹`, `oS_i = oX_i S_i`; backward `oYc_λ += oYc_i`,
/// `F_i = oYc_i oS_i`, `M_ji = M_ij = oS_jᵀ F_i` for j in the support of i (i and its ancestors).
/// Of `Data`'s public fields, writes only `data.m`.
pub fn crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    world_placements_padded(model, data, q);
    for i in 1..=model.nv {
        let o = &data.o_m_i_padded[i];
        data.oycrb[i] = o.act_inertia(&model.inertias[i]);
        data.o_axis[i] = model.kinds[i].world_axis_padded(o);
    }
    let n = model.nv;
    let (m, axes, parents) = (data.m.as_mut_slice(), &data.o_axis, &model.parents[..]);
    // As long as `parents` (one bounds check covers both in the support walk).
    let idx_v = &model.idx_v[..parents.len()];
    for i in (1..=n).rev() {
        let f = data.oycrb[i].mul_motion(&axes[i]);
        let (mut j, iv) = (i, idx_v[i]);
        while j > 0 {
            let (next, jv) = (parents[j], idx_v[j]);
            // Column-major n × n: entry (r, c) at r + n c.
            let mji = axes[j].dot(&f);
            m[jv + n * iv] = mji;
            m[iv + n * jv] = mji;
            j = next;
        }
        let p = model.parents[i];
        if p > 0 {
            let yc = data.oycrb[i];
            data.oycrb[p] += yc;
        }
    }
    Ok(&data.m)
}
