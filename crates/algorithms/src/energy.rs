//! Kinetic and potential energy, for energy-balance checks.
use crate::error::DynamicsError;
use crate::kinematics::{forward_kinematics, forward_kinematics_velocity};
use crate::Data;
use ambf_model::Model;

/// T = Σ ½ v_iᵀ I_i v_i.
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> Result<f64, DynamicsError> {
    forward_kinematics_velocity(model, data, q, qd)?;
    Ok((1..=model.nv)
        .map(|i| model.inertias[i].kinetic_energy(&data.v[i]))
        .sum())
}

/// V = −Σ m_i g · c_i, with c_i the world position of link i's centre of mass.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64, DynamicsError> {
    forward_kinematics(model, data, q)?;
    Ok((1..=model.nv)
        .map(|i| {
            let inertia = &model.inertias[i];
            let c = data.o_m_i[i].act_point(&inertia.com());
            -inertia.mass * model.gravity.dot(&c)
        })
        .sum())
}
