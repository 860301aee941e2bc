//! AMBF/Bullet body damping in reduced coordinates.
//!
//! Bullet scales every body's COM twist once per step (`btRigidBody::applyDamping`):
//! `v_c ← (1 − d_lin)^dt v_c`, `ω ← (1 − d_ang)^dt ω`, i.e. `v_i ← D_i v_i` with
//! `D_i = diag(s_lin 1₃, s_ang 1₃)`. The constraint solver then projects the damped twists back
//! onto the joint manifold in the mass metric:
//!
//! `q̇⁺ = argmin Σ_i ‖J_i q̇' − D_i J_i q̇‖²_{I_i} = M⁻¹ Σ_i J_iᵀ I_i D_i J_i q̇`,
//!
//! with `J_i` the COM Jacobian of body i and `I_i = diag(m_i 1₃, I_c,i)` its spatial inertia at
//! the COM. The right-hand side is a generalised momentum: a forward pass gives the twists,
//! [`link_wrench_torques`] maps the damped momenta `f_i = I_i D_i v_i` to `Σ_i J_iᵀ f_i`, and
//! [`solve_mass_matrix`] applies M⁻¹ — O(n) in all.
use crate::error::{check_len, SimError};
use ambf_algorithms::{forward_kinematics_velocity, link_wrench_torques, solve_mass_matrix, Data};
use ambf_model::Model;
use ambf_spatial::{Force, Mat3, Se3};

/// One dynamic body (on a moving link) with its per-step damping factors.
#[derive(Clone, Debug)]
struct DampedBody {
    link: usize,
    /// COM frame in the link frame.
    com: Se3,
    mass: f64,
    /// Rotational inertia about the COM, COM axes.
    inertia: Mat3,
    s_lin: f64,
    s_ang: f64,
}

/// The per-step damping operator q̇ ↦ q̇⁺ of a model at a fixed step.
#[derive(Clone, Debug)]
pub struct BodyDamping {
    bodies: Vec<DampedBody>,
    uniform: Option<f64>,
    f: Vec<Force>,
    momentum: Vec<f64>,
}

pub use ambf_model::damping_factor;

impl BodyDamping {
    /// The operator for `model`'s bodies and their `damping_linear`/`damping_angular`.
    pub fn new(model: &Model, dt: f64) -> Self {
        let bodies: Vec<DampedBody> = model
            .bodies
            .iter()
            .filter(|b| b.link >= 1 && b.link <= model.nv)
            .filter(|b| b.mass > 0.0 || b.inertia.norm() > 0.0)
            .map(|b| DampedBody {
                link: b.link,
                com: b.com_placement,
                mass: b.mass,
                inertia: b.inertia,
                s_lin: damping_factor(b.damping_linear, dt),
                s_ang: damping_factor(b.damping_angular, dt),
            })
            .collect();
        Self::from_bodies(model, bodies)
    }

    /// As [`BodyDamping::new`] with the same `(d_lin, d_ang)` for every body (to study the
    /// mechanism on models whose files give other values).
    pub fn with_factors(model: &Model, dt: f64, d_lin: f64, d_ang: f64) -> Self {
        let mut s = Self::new(model, dt);
        for b in &mut s.bodies {
            b.s_lin = damping_factor(d_lin, dt);
            b.s_ang = damping_factor(d_ang, dt);
        }
        let bodies = std::mem::take(&mut s.bodies);
        Self::from_bodies(model, bodies)
    }

    fn from_bodies(model: &Model, bodies: Vec<DampedBody>) -> Self {
        // Fast path: when every dynamic body has s_lin = s_ang = s, Σ J_iᵀ I_i D_i J_i = s M,
        // so q̇⁺ = s q̇ exactly.
        let uniform = match bodies.first() {
            None => Some(1.0),
            Some(b0) => {
                let s = b0.s_lin;
                bodies
                    .iter()
                    .all(|b| b.s_lin == s && b.s_ang == s)
                    .then_some(s)
            }
        };
        let nl = model.nv + 1;
        Self {
            bodies,
            uniform,
            f: vec![Force::zero(); nl],
            momentum: vec![0.0; model.nv],
        }
    }

    /// `Some(s)` when the operator is the scalar `q̇⁺ = s q̇` (all factors equal).
    pub fn uniform_factor(&self) -> Option<f64> {
        self.uniform
    }

    /// q̇⁺ into `out`: the scalar fast path when it applies, else [`Self::apply_general`].
    pub fn apply(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        match self.uniform {
            Some(s) => {
                check_len("qd", qd, model.nv)?;
                if out.len() != model.nv {
                    return Err(dim("out", model.nv, out.len()));
                }
                for (o, v) in out.iter_mut().zip(qd) {
                    *o = s * v;
                }
                Ok(())
            }
            None => self.apply_general(model, data, q, qd, out),
        }
    }

    /// The damped generalised momentum `p = Σ_i J_iᵀ I_i D_i J_i q̇` into `out` (O(n)), the
    /// right-hand side of the projection; a constrained mechanism projects it with its own
    /// inertia (`q̇_a⁺ = M_a⁻¹ Gᵀ p`).
    pub fn momentum(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        check_len("q", q, model.nv)?;
        check_len("qd", qd, model.nv)?;
        if out.len() != model.nv {
            return Err(dim("out", model.nv, out.len()));
        }
        forward_kinematics_velocity(model, data, q, qd)?;
        self.f.fill(Force::zero());
        for b in &self.bodies {
            // COM twist in COM axes, damped, times the COM inertia: f = I_c D v_c.
            let vc = b.com.inv_act_motion(&data.v[b.link]);
            let h = Force::new(vc.lin * (b.mass * b.s_lin), b.inertia * vc.ang * b.s_ang);
            self.f[b.link] += b.com.act_force(&h);
        }
        out.copy_from_slice(link_wrench_torques(model, data, q, &self.f)?.as_slice());
        Ok(())
    }

    /// The general projection `q̇⁺ = M⁻¹ Σ_i J_iᵀ I_i D_i J_i q̇` in O(n), whatever the factors.
    pub fn apply_general(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<(), SimError> {
        if out.len() != model.nv {
            return Err(dim("out", model.nv, out.len()));
        }
        let mut momentum = std::mem::take(&mut self.momentum);
        let r = self.momentum(model, data, q, qd, &mut momentum);
        self.momentum = momentum;
        r?;
        let x = solve_mass_matrix(model, data, q, &self.momentum)?;
        out.copy_from_slice(x.as_slice());
        Ok(())
    }
}

fn dim(what: &'static str, expected: usize, got: usize) -> SimError {
    SimError::Dimension {
        what,
        expected,
        got,
    }
}
