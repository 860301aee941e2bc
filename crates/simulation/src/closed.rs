//! Simulation of closed-loop mechanisms (the MTM, PSM and ECM with their loops closed) by
//! coordinate partitioning: the actuated coordinates are integrated with the constrained
//! dynamics `q̈_a = M_a⁻¹ (τ_a − h_a)` (ambf-algorithms' closed dynamics, virtual work
//! `τ_a = Gᵀ τ` of the tree efforts), and at every stage the passive coordinates are solved
//! from the closure, so the loops never drift apart. No body damping and no command latency
//! yet: this is the exact (rigid-closure) plant.
use crate::error::SimError;
use crate::options::Integrator;
use ambf_algorithms::{
    closed_forward_dynamics, closed_motion, kinetic_energy, potential_energy, solve_closure, Data,
    LoopData,
};
use ambf_model::Model;

pub struct ClosedLoopSimulator {
    model: Model,
    data: Data,
    loops: LoopData,
    q: Vec<f64>,
    qd_a: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
    dt: f64,
    integrator: Integrator,
    tau_a: Vec<f64>,
}

fn err(e: impl std::fmt::Display) -> SimError {
    SimError::Closure(e.to_string())
}

impl ClosedLoopSimulator {
    /// Starts at the neutral configuration with its loops closed, at rest.
    pub fn new(model: Model, dt: f64, integrator: Integrator) -> Result<Self, SimError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::Invalid {
                what: "time step",
                why: "must be positive and finite",
            });
        }
        let loops = LoopData::new(&model);
        let na = loops.actuated.len();
        let mut s = Self {
            data: Data::new(&model),
            q: model.neutral(),
            qd: vec![0.0; model.nv],
            qd_a: vec![0.0; na],
            tau_a: vec![0.0; na],
            t: 0.0,
            dt,
            integrator,
            loops,
            model,
        };
        let q0 = s.q.clone();
        s.reset(&q0, &vec![0.0; na])?;
        Ok(s)
    }

    /// Sets the state: the actuated entries of `q` (its passive entries are the closure's
    /// starting guess) and the actuated velocities.
    pub fn reset(&mut self, q: &[f64], qd_a: &[f64]) -> Result<(), SimError> {
        let (n, na) = (self.model.nv, self.loops.actuated.len());
        if q.len() != n {
            return Err(SimError::Dimension {
                what: "q",
                expected: n,
                got: q.len(),
            });
        }
        if qd_a.len() != na {
            return Err(SimError::Dimension {
                what: "qd_a",
                expected: na,
                got: qd_a.len(),
            });
        }
        let mut qn = q.to_vec();
        solve_closure(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &mut qn,
            1e-12,
            50,
        )
        .map_err(err)?;
        self.q = qn;
        self.qd_a.copy_from_slice(qd_a);
        self.t = 0.0;
        self.update_velocity()
    }

    fn update_velocity(&mut self) -> Result<(), SimError> {
        let (qd, _) = closed_motion(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &self.q,
            &self.qd_a,
        )
        .map_err(err)?;
        self.qd.copy_from_slice(qd.as_slice());
        Ok(())
    }

    /// q̈_a at (actuated q_a, q̇_a): closes the loops at `q_a` first (warm start `self.q`).
    fn accel(&mut self, qa: &[f64], qd_a: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SimError> {
        let mut q = self.q.clone();
        for (c, &k) in self.loops.actuated.iter().enumerate() {
            q[k] = qa[c];
        }
        solve_closure(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &mut q,
            1e-12,
            50,
        )
        .map_err(err)?;
        let a = closed_forward_dynamics(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &q,
            qd_a,
            &self.tau_a,
        )
        .map_err(err)?;
        Ok((q, a.iter().copied().collect()))
    }

    /// One step under the tree efforts `tau` (length nv; on the actuated joints in practice),
    /// mapped to the actuated coordinates by virtual work, `τ_a = Gᵀ τ`.
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        let n = self.model.nv;
        if tau.len() != n {
            return Err(SimError::Dimension {
                what: "tau",
                expected: n,
                got: tau.len(),
            });
        }
        if let Some(index) = tau.iter().position(|x| !x.is_finite()) {
            return Err(SimError::NotFinite { what: "tau", index });
        }
        // G at the current configuration maps tree efforts to actuated ones.
        closed_motion(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &self.q,
            &self.qd_a,
        )
        .map_err(err)?;
        let ta = self.loops.g_map.transpose() * nalgebra::DVector::from_column_slice(tau);
        self.tau_a.copy_from_slice(ta.as_slice());
        let qa: Vec<f64> = self.loops.actuated.iter().map(|&k| self.q[k]).collect();
        let va = self.qd_a.clone();
        let dt = self.dt;
        let add = |x: &[f64], y: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(y).map(|(a, b)| a + s * b).collect()
        };
        let (new_qa, new_va) = match self.integrator {
            Integrator::SemiImplicitEuler => {
                let (_, a) = self.accel(&qa, &va)?;
                let v1 = add(&va, &a, dt);
                (add(&qa, &v1, dt), v1)
            }
            Integrator::Rk4 => {
                let (_, a1) = self.accel(&qa, &va)?;
                let (q2, v2) = (add(&qa, &va, 0.5 * dt), add(&va, &a1, 0.5 * dt));
                let (_, a2) = self.accel(&q2, &v2)?;
                let (q3, v3) = (add(&qa, &v2, 0.5 * dt), add(&va, &a2, 0.5 * dt));
                let (_, a3) = self.accel(&q3, &v3)?;
                let (q4, v4) = (add(&qa, &v3, dt), add(&va, &a3, dt));
                let (_, a4) = self.accel(&q4, &v4)?;
                let qn: Vec<f64> = (0..qa.len())
                    .map(|c| qa[c] + dt / 6.0 * (va[c] + 2.0 * v2[c] + 2.0 * v3[c] + v4[c]))
                    .collect();
                let vn: Vec<f64> = (0..qa.len())
                    .map(|c| va[c] + dt / 6.0 * (a1[c] + 2.0 * a2[c] + 2.0 * a3[c] + a4[c]))
                    .collect();
                (qn, vn)
            }
        };
        if new_qa.iter().chain(&new_va).any(|x| !x.is_finite()) {
            return Err(SimError::Diverged { t: self.t });
        }
        for (c, &k) in self.loops.actuated.iter().enumerate() {
            self.q[k] = new_qa[c];
        }
        let mut q = self.q.clone();
        solve_closure(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &mut q,
            1e-12,
            50,
        )
        .map_err(err)?;
        self.q = q;
        self.qd_a = new_va;
        self.t += dt;
        self.update_velocity()
    }

    /// Tree coordinates (closed) and tree velocities `G q̇_a`.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }
    pub fn qd_actuated(&self) -> &[f64] {
        &self.qd_a
    }
    pub fn actuated(&self) -> &[usize] {
        &self.loops.actuated
    }
    pub fn t(&self) -> f64 {
        self.t
    }
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Largest pivot residual of the loops at the current configuration (m).
    pub fn closure_residual(&mut self) -> f64 {
        let _ = ambf_algorithms::loop_constraints(
            &self.model,
            &mut self.data,
            &mut self.loops,
            &self.q,
        );
        self.loops
            .phi_pos
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()))
    }
    /// T + V.
    pub fn energy(&mut self) -> f64 {
        let t = kinetic_energy(&self.model, &mut self.data, &self.q, &self.qd).unwrap_or(f64::NAN);
        t + potential_energy(&self.model, &mut self.data, &self.q).unwrap_or(f64::NAN)
    }
}
