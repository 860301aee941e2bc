//! The Coriolis matrix C(q, q̇) with Ṁ − 2C skew-symmetric (Echeandia & Wensing 2021,
//! "Numerical methods to compute the Coriolis matrix and Christoffel symbols for rigid-body
//! systems"), from the body-level factorisation `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)`.
//!
//! Any `B_i` with `B_i + B_iᵀ = İ_i` (Ṁ − 2C skew) and `B_i v_i = v_i ×* I_i v_i` (C q̇ = h − g)
//! will do. We take `B_i = ½ (İ_i + (I_i v_i) ×̄)`, where `f ×̄` is the skew matrix with
//! `(f ×̄) m = m ×* f`: both terms are linear in per-body quantities, so the subtree sums
//! (composites) are again an inertia rate `İ^c` and a momentum `h^c`, and no 6×6 matrix is
//! ever formed.
use crate::error::{check, DynamicsError};
use crate::kinematics::world_placements_padded;
use crate::Data;
use ambf_model::Model;
use ambf_spatial::PaddedMotion;
use nalgebra::DMatrix;

/// C(q, q̇) into `data.c`, in world coordinates. Forward: joint axes `s_i = oS_i`, velocities
/// `v_i = v_λ + s_i q̇_i`, axis rates `ṡ_i = v_i × s_i`, inertias `I_i = oI_i`, their rates
/// `İ_i = v_i ×* I_i − I_i v_i×` and momenta `h_i = I_i v_i`; backward: the subtree sums
/// `I^c`, `İ^c`, `h^c`. With `B^c = ½ (İ^c + h^c ×̄)`, for k in the support of i (k = i too):
/// `C_ik = s_iᵀ (I^c_i ṡ_k + B^c_i s_k) = ṡ_k · (I^c_i s_i) + s_k · ½ (İ^c_i s_i − s_i ×* h^c_i)`,
/// `C_ki = s_kᵀ (I^c_i ṡ_i + B^c_i s_i) = s_k · (I^c_i ṡ_i + ½ (İ^c_i s_i + s_i ×* h^c_i))`,
/// and zero off the support. Of `Data`'s public fields, writes only `data.c`.
pub fn coriolis_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<&'d DMatrix<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    check("qd", qd, model.nv)?;
    world_placements_padded(model, data, q);
    data.ov[0] = PaddedMotion::default();
    for i in 1..=model.nv {
        let o = &data.o_m_i_padded[i];
        let s = model.kinds[i].world_axis_padded(o);
        let v = s.scale_add(qd[model.idx_v[i]], &data.ov[model.parents[i]]);
        let y = o.act_inertia(&model.inertias[i]);
        data.o_axis[i] = s;
        data.o_axis_dot[i] = v.cross(&s);
        data.doycrb[i] = y.variation(&v);
        data.of[i] = y.mul_motion(&v);
        data.oycrb[i] = y;
        data.ov[i] = v;
    }
    for i in (1..=model.nv).rev() {
        let p = model.parents[i];
        if p > 0 {
            let (y, dy, h) = (data.oycrb[i], data.doycrb[i], data.of[i]);
            data.oycrb[p] += y;
            data.doycrb[p] += dy;
            data.of[p] += h;
        }
    }
    data.c.fill(0.0);
    let parents = &model.parents[..];
    // As long as `parents` (one bounds check covers both in the support walk).
    let idx_v = &model.idx_v[..parents.len()];
    for i in 1..=model.nv {
        let (s, s_dot) = (&data.o_axis[i], &data.o_axis_dot[i]);
        let (yc, half_dyc_s) = (&data.oycrb[i], data.doycrb[i].mul_motion(s) * 0.5);
        let half_s_hc = s.cross_force(&data.of[i]) * 0.5;
        let row = yc.mul_motion(s);
        let row_b = half_dyc_s - half_s_hc;
        let col = yc.mul_motion(s_dot) + half_dyc_s + half_s_hc;
        let (mut k, iv) = (i, idx_v[i]);
        while k > 0 {
            let (next, kv) = (parents[k], idx_v[k]);
            let (sk, sk_dot) = (&data.o_axis[k], &data.o_axis_dot[k]);
            data.c[(iv, kv)] = sk_dot.dot(&row) + sk.dot(&row_b);
            data.c[(kv, iv)] = sk.dot(&col);
            k = next;
        }
    }
    Ok(&data.c)
}
