//! Generalised gravity g(q): RNEA with q̇ = q̈ = 0, in world coordinates, where every link
//! acceleration is the same `a₀ = (−g, 0)`.
use crate::error::{check, DynamicsError};
use crate::kinematics::world_placements_padded;
use crate::rnea::{base_acceleration, world_backward_pass};
use crate::Data;
use ambf_model::Model;
use nalgebra::DVector;

/// g(q) = ∂V/∂q, into `data.g`. With `a_i = a₀` the world-frame link force is
/// `f_i = oI_i a₀ = (m_i a₀, h_i × a₀)`, `h_i = oR_i h_i + m_i ot_i` the world first moment;
/// backward `g_i = oS_iᵀ f_i`, `f_λ += f_i`.
/// Of `Data`'s public fields, writes only `data.g`.
pub fn gravity<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, DynamicsError> {
    check("q", q, model.nq)?;
    world_placements_padded(model, data, q);
    let a0 = base_acceleration(model).lin;
    for i in 1..=model.nv {
        let o = &data.o_m_i_padded[i];
        data.o_axis[i] = model.kinds[i].world_axis_padded(o);
        data.of[i] = o.act_inertia_on_linear(&model.inertias[i], &a0);
    }
    world_backward_pass(model, &data.o_axis, &mut data.of, &mut data.g);
    Ok(&data.g)
}
