//! Cartesian impedance control with the target dynamics `M_d ë + D_d ė + K_d e = F_ext`
//! (Hogan 1985; the operational-space form of Khatib 1987), e = x − x_0 the 6-D pose error.
//!
//! With the task-space dynamics `Λ ẍ + Λ J̇ q̇ − Λ J M⁻¹ h = F + F_ext` under `τ = Jᵀ F + h`
//! (h = C q̇ + g), the command that yields the target dynamics exactly is
//!
//! `F = (Λ M_d⁻¹ − I) F_ext + Λ (ẍ_0 − J̇ q̇) − Λ M_d⁻¹ (D_d ė + K_d e)`,
//!
//! the poster's law plus the `Λ J̇ q̇` term. Without a force sensor the inertia is left as is
//! (M_d = Λ), and the law needs no F_ext: `F = Λ (ẍ_0 − J̇ q̇) − D_d ė − K_d e`.
//! Redundant arms add a posture torque through the dynamically consistent null-space
//! projector `Nᵀ = I − Jᵀ J̄ᵀ`, `J̄ = M⁻¹ Jᵀ Λ`, which leaves the task dynamics untouched.
use crate::controller::{check_io, check_len, ControlError, ControlStatus, Controller, RobotState};
use crate::joint_pd::check_gains;
use crate::pose_error::pose_error;
use crate::safety::Safety;
use crate::trajectory::CartesianTrajectory;
use crate::ToolFrame;
use ambf_algorithms::linalg::{cholesky_solve, damped_inverse};
use ambf_algorithms::{
    frame_acceleration_bias, nonlinear_effects, task_space_inverse_inertia_from_kinematics, Data,
    DynamicsError, ReferenceFrame,
};
use ambf_model::Model;
use ambf_spatial::{Mat6, Vec6};
use nalgebra::DVector;
use std::sync::Arc;

/// Which task-space directions are controlled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskMode {
    /// Position and orientation (6-D).
    Pose,
    /// Position only (3-D); the orientation is left free.
    Position,
}

/// Gains of the target dynamics, per task axis (x, y, z, rx, ry, rz; world axes).
#[derive(Clone, Debug)]
pub struct CartesianImpedanceGains {
    /// K_d (N/m, N·m/rad).
    pub stiffness: Vec6,
    /// D_d (N·s/m, N·m·s/rad). `None`: from `damping_ratio` ζ as D_i = 2ζ√(K_i m_i), with m_i
    /// the desired inertia (or Λ_ii when M_d = Λ) at the current configuration.
    pub damping: Option<Vec6>,
    pub damping_ratio: f64,
    /// M_d (kg, kg·m²). `None`: M_d = Λ, no force sensor needed.
    pub inertia: Option<Vec6>,
    /// Compensate C(q, q̇) q̇ as well as g(q) in joint space.
    pub compensate_coriolis: bool,
    /// Damped-least-squares factor μ for Λ near singularities (0: truncated pseudo-inverse).
    pub singularity_damping: f64,
    /// Null-space posture: stiffness and damping (per joint) about `posture`.
    pub posture: Option<Vec<f64>>,
    pub posture_stiffness: Vec<f64>,
    pub posture_damping: Vec<f64>,
}

impl CartesianImpedanceGains {
    /// Stiffness only, critically damped (ζ = 1), M_d = Λ, Coriolis compensated.
    pub fn new(model: &Model, stiffness: Vec6) -> Self {
        Self {
            stiffness,
            damping: None,
            damping_ratio: 1.0,
            inertia: None,
            compensate_coriolis: true,
            singularity_damping: 1e-3,
            posture: None,
            posture_stiffness: vec![0.0; model.nv],
            posture_damping: vec![0.0; model.nv],
        }
    }
}

pub struct CartesianImpedance {
    model: Arc<Model>,
    data: Data,
    tool: ToolFrame,
    mode: TaskMode,
    traj: Box<dyn CartesianTrajectory>,
    pub gains: CartesianImpedanceGains,
    pub safety: Safety,
    // buffers
    h: DVector<f64>,
    tmp: DVector<f64>,
    tau0: DVector<f64>,
    /// The last commanded task wrench F and pose error e (for logs).
    pub last_force: Vec6,
    pub last_error: Vec6,
}

fn check_vec6(what: &str, v: &Vec6) -> Result<(), ControlError> {
    if let Some(k) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(ControlError::Config(format!(
            "{what}[{k}] = {} must be finite and non-negative",
            v[k]
        )));
    }
    Ok(())
}

impl CartesianImpedance {
    pub fn new(
        model: Arc<Model>,
        tool: ToolFrame,
        mode: TaskMode,
        traj: Box<dyn CartesianTrajectory>,
        gains: CartesianImpedanceGains,
    ) -> Result<Self, ControlError> {
        if tool.link == 0 || tool.link > model.nv {
            return Err(ControlError::Config(format!(
                "tool link {} is not a moving link of the model",
                tool.link
            )));
        }
        check_vec6("stiffness", &gains.stiffness)?;
        if let Some(d) = &gains.damping {
            check_vec6("damping", d)?;
        }
        if let Some(m) = &gains.inertia {
            check_vec6("inertia", m)?;
            if m.iter().any(|x| *x == 0.0) {
                return Err(ControlError::Config(
                    "desired inertia must be positive on every axis".into(),
                ));
            }
        }
        if !gains.damping_ratio.is_finite() || gains.damping_ratio < 0.0 {
            return Err(ControlError::Config(
                "damping ratio must be finite and non-negative".into(),
            ));
        }
        check_gains(&model, "posture_stiffness", &gains.posture_stiffness)?;
        check_gains(&model, "posture_damping", &gains.posture_damping)?;
        if let Some(p) = &gains.posture {
            check_len("posture", p, model.nv)?;
        }
        let n = model.nv;
        Ok(Self {
            data: Data::new(&model),
            safety: Safety::new(&model),
            h: DVector::zeros(n),
            tmp: DVector::zeros(n),
            tau0: DVector::zeros(n),
            last_force: Vec6::zeros(),
            last_error: Vec6::zeros(),
            model,
            tool,
            mode,
            traj,
            gains,
        })
    }

    pub fn tool(&self) -> ToolFrame {
        self.tool
    }

    /// The control law; efforts into `tau`.
    fn law(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<(), DynamicsError> {
        let (model, d, tool, g) = (&*self.model, &mut self.data, self.tool, &self.gains);
        let n = model.nv;
        let target = self.traj.sample(s.t);
        let bias = frame_acceleration_bias(
            model,
            d,
            s.q,
            s.qd,
            tool.link,
            &tool.placement,
            ReferenceFrame::LocalWorldAligned,
        )?
        .to_vec6();
        self.h.copy_from(nonlinear_effects(model, d, s.q, s.qd)?);
        if !g.compensate_coriolis {
            let gq = ambf_algorithms::gravity(model, d, s.q)?;
            self.h.copy_from(gq);
        }
        // frame_acceleration_bias left the world placements at q; CRBA adds M.
        ambf_algorithms::crba(model, d, s.q)?;
        let a = *task_space_inverse_inertia_from_kinematics(
            model,
            d,
            tool.link,
            &tool.placement,
            ReferenceFrame::LocalWorldAligned,
        )?;
        let (lambda, mask) = match self.mode {
            TaskMode::Pose => (damped_inverse(&a, g.singularity_damping), Vec6::repeat(1.0)),
            TaskMode::Position => {
                let mut a3 = Mat6::identity();
                a3.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&a.fixed_view::<3, 3>(0, 0));
                let mut l = damped_inverse(&a3, g.singularity_damping);
                l.fixed_view_mut::<3, 3>(0, 3).fill(0.0);
                l.fixed_view_mut::<3, 3>(3, 0).fill(0.0);
                l.fixed_view_mut::<3, 3>(3, 3).fill(0.0);
                (l, Vec6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0))
            }
        };
        let x = d.o_m_i[tool.link] * tool.placement;
        let e = pose_error(&x, &target.pose).component_mul(&mask);
        let mut xd = Vec6::zeros();
        for k in 0..n {
            xd += d.j.column(k) * s.qd[k];
        }
        let ed = (xd - target.vel.to_vec6()).component_mul(&mask);
        let acc = target.acc.to_vec6().component_mul(&mask);
        let inertia_diag = g.inertia.unwrap_or_else(|| lambda.diagonal());
        let damping = g.damping.unwrap_or_else(|| {
            Vec6::from_fn(|i, _| {
                2.0 * g.damping_ratio * (g.stiffness[i] * inertia_diag[i].max(0.0)).sqrt()
            })
        });
        let spring_damper = damping.component_mul(&ed) + g.stiffness.component_mul(&e);
        let mut f = lambda * (acc - bias.component_mul(&mask));
        match (g.inertia, s.wrench_ext) {
            (Some(md), Some(w)) => {
                let md_inv = Mat6::from_diagonal(&md.map(|m| 1.0 / m));
                let w = w.to_vec6().component_mul(&mask);
                f += (lambda * md_inv - Mat6::identity()) * w - lambda * md_inv * spring_damper;
            }
            (Some(md), None) => {
                // No measurement: the F_ext terms are dropped (F_ext taken as 0).
                let md_inv = Mat6::from_diagonal(&md.map(|m| 1.0 / m));
                f -= lambda * md_inv * spring_damper;
            }
            (None, _) => f -= spring_damper,
        }
        self.last_force = f;
        self.last_error = e;
        // τ = Jᵀ F + h
        for k in 0..n {
            tau[k] = d.j.column(k).dot(&f) + self.h[k];
        }
        // Null-space posture: τ₀ − Jᵀ Λ J M⁻¹ τ₀.
        if let Some(p) = &g.posture {
            for k in 0..n {
                self.tau0[k] =
                    g.posture_stiffness[k] * (p[k] - s.q[k]) - g.posture_damping[k] * s.qd[k];
            }
            self.tmp.copy_from(&self.tau0);
            cholesky_solve(&d.chol, &mut self.tmp);
            let mut jm = Vec6::zeros();
            for k in 0..n {
                jm += d.j.column(k) * self.tmp[k];
            }
            let w = lambda * jm;
            for k in 0..n {
                tau[k] += self.tau0[k] - d.j.column(k).dot(&w);
            }
        }
        Ok(())
    }
}

impl Controller for CartesianImpedance {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let n = self.model.nv;
        check_io(s, tau, n)?;
        if let Some(reason) = self.safety.check_state(&self.model, s.q, s.qd) {
            return Ok(self
                .safety
                .safe_output(&self.model, &mut self.data, s.q, tau, reason));
        }
        let ok = self.law(s, tau).is_ok() && tau.iter().all(|x| x.is_finite());
        if !ok {
            return Ok(self.safety.safe_output(
                &self.model,
                &mut self.data,
                s.q,
                tau,
                crate::SafeReason::NonFiniteOutput,
            ));
        }
        Ok(ControlStatus {
            safe: None,
            saturated: self.safety.clamp(tau),
        })
    }
    fn name(&self) -> &str {
        "Cartesian impedance"
    }
}
