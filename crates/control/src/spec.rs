//! A controller as a value: the law, its gains and its task frame, resolved and independent of
//! where they were read (a scenario file, the CLI, Python), and the one builder that turns it
//! into a running [`Controller`] on the tree or on the closed mechanism.
use crate::cartesian_impedance::{CartesianImpedance, CartesianImpedanceGains, TaskMode};
use crate::controller::Controller;
use crate::error::ControlError;
use crate::gravity_compensation::{Friction, GravityCompensation};
use crate::joint_law::{
    ComputedTorque, Impedance, InverseDynamics, JointFeedback, JointImpedance, JointPd, Pd,
};
use crate::loops::Loops;
use crate::safety::Safety;
use crate::trajectory::{JointTrajectory, Reference};
use crate::{ClosedView, SolverView, ToolFrame, TreeView};
use ambf_model::Model;
use std::sync::Arc;

/// The three joint-space laws, which share their gains and differ in the feed-forward (see
/// [`crate::JointLaw`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointLawKind {
    /// `τ = K_p e + K_d ė + g(q)` ([`crate::JointPd`]).
    Pd,
    /// `τ = K e + D ė + RNEA(q, q̇, q̈_d)` ([`crate::JointImpedance`]).
    Impedance,
    /// `τ = M(q)(q̈_d + K_d ė + K_p e) + C q̇ + g` ([`crate::ComputedTorque`]).
    ComputedTorque,
}

impl JointLawKind {
    /// The law's name as scenario files spell it.
    pub fn type_name(self) -> &'static str {
        match self {
            Self::Pd => "joint_pd",
            Self::Impedance => "joint_impedance",
            Self::ComputedTorque => "computed_torque",
        }
    }
    /// The names of its position and velocity gains (`kp`/`kd`, or `stiffness`/`damping`).
    pub fn gain_names(self) -> (&'static str, &'static str) {
        match self {
            Self::Pd => Pd::GAINS,
            Self::Impedance => Impedance::GAINS,
            Self::ComputedTorque => InverseDynamics::GAINS,
        }
    }
}

/// A control law with its parameters (per-joint values in model order, length nv).
#[derive(Clone, Debug)]
pub enum ControllerSpec {
    /// `τ = g(q)` plus an optional friction feed-forward.
    GravityCompensation {
        /// Viscous and smoothed Coulomb friction per joint.
        friction: Option<Friction>,
        /// Compensate gravity as AMBF's Bullet solver needs it with this many iterations per
        /// step ([`crate::SolverView`]) instead of the exact `g(q)`.
        ambf_solver_iterations: Option<usize>,
    },
    /// A joint-space law: PD + gravity, impedance, or computed torque (see [`JointLawKind`]).
    Joint {
        /// Which joint-space law.
        law: JointLawKind,
        /// The position gain per joint (N·m/rad or N/m; computed torque: 1/s²).
        kp: Vec<f64>,
        /// The velocity gain per joint (N·m·s/rad or N·s/m; computed torque: 1/s).
        kd: Vec<f64>,
    },
    /// Cartesian impedance of a tool frame.
    CartesianImpedance {
        /// The controlled frame.
        tool: ToolFrame,
        /// Pose or position task.
        mode: TaskMode,
        /// Target dynamics and null-space posture.
        gains: Box<CartesianImpedanceGains>,
    },
}

fn with_friction<V: crate::DynamicsView>(
    c: GravityCompensation<V>,
    friction: &Option<Friction>,
) -> Result<GravityCompensation<V>, ControlError> {
    match friction {
        Some(f) => c.with_friction(f.clone()),
        None => Ok(c),
    }
}

/// Gravity compensation over `inner` with the gravity AMBF's solver needs at `iterations`.
fn solver_gravity<V: crate::DynamicsView + 'static>(
    inner: V,
    iterations: usize,
    friction: &Option<Friction>,
) -> Result<Box<dyn Controller>, ControlError> {
    let view = SolverView::new(inner, iterations)?;
    Ok(Box::new(with_friction(
        GravityCompensation::with_view(view),
        friction,
    )?))
}

impl ControllerSpec {
    /// The law names, as scenario files and the bindings spell them.
    pub const TYPES: [&'static str; 5] = [
        "gravity_compensation",
        "joint_pd",
        "joint_impedance",
        "computed_torque",
        "cartesian_impedance",
    ];

    /// The law's name (one of [`ControllerSpec::TYPES`]).
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::GravityCompensation { .. } => "gravity_compensation",
            Self::Joint { law, .. } => law.type_name(),
            Self::CartesianImpedance { .. } => "cartesian_impedance",
        }
    }

    /// Whether the law tracks a Cartesian (tool-frame) reference.
    pub fn is_cartesian(&self) -> bool {
        matches!(self, Self::CartesianImpedance { .. })
    }

    /// Whether the law tracks a reference at all (gravity compensation does not).
    pub fn needs_reference(&self) -> bool {
        !matches!(self, Self::GravityCompensation { .. })
    }

    /// The law on `model`: on the tree (`Loops::Cut`) or in the closed mechanism's actuated
    /// coordinates (`Loops::Closed`), tracking `reference` (joint-space for the joint laws,
    /// Cartesian for Cartesian impedance; ignored by gravity compensation), behind `safety`
    /// (the default layer when `None`). Errors name what does not fit.
    pub fn build(
        &self,
        model: Arc<Model>,
        loops: Loops,
        reference: &Reference,
        safety: Option<&Safety>,
    ) -> Result<Box<dyn Controller>, ControlError> {
        let closed = loops == Loops::Closed;
        let joint = || -> Result<Box<dyn JointTrajectory>, ControlError> {
            reference.joint().ok_or_else(|| {
                ControlError::Config(format!(
                    "{} needs a joint-space trajectory",
                    self.type_name()
                ))
            })
        };
        let mut c: Box<dyn Controller> = match self {
            Self::GravityCompensation {
                friction,
                ambf_solver_iterations: Some(n),
            } => {
                if closed {
                    solver_gravity(ClosedView::new(model)?, *n, friction)?
                } else {
                    solver_gravity(TreeView::new(model), *n, friction)?
                }
            }
            Self::GravityCompensation { friction, .. } if closed => Box::new(with_friction(
                GravityCompensation::closed(model)?,
                friction,
            )?),
            Self::GravityCompensation { friction, .. } => {
                Box::new(with_friction(GravityCompensation::new(model), friction)?)
            }
            Self::Joint { law, kp, kd } => {
                let (traj, kp, kd) = (joint()?, kp.clone(), kd.clone());
                match (law, closed) {
                    (JointLawKind::Pd, false) => Box::new(JointPd::new(model, traj, kp, kd)?),
                    (JointLawKind::Pd, true) => Box::new(JointPd::closed(model, traj, kp, kd)?),
                    (JointLawKind::Impedance, false) => {
                        Box::new(JointImpedance::new(model, traj, kp, kd)?)
                    }
                    (JointLawKind::Impedance, true) => {
                        Box::new(JointImpedance::closed(model, traj, kp, kd)?)
                    }
                    (JointLawKind::ComputedTorque, false) => {
                        Box::new(ComputedTorque::new(model, traj, kp, kd)?)
                    }
                    (JointLawKind::ComputedTorque, true) => {
                        Box::new(ComputedTorque::closed(model, traj, kp, kd)?)
                    }
                }
            }
            Self::CartesianImpedance { tool, mode, gains } => {
                let traj = reference.cartesian().ok_or_else(|| {
                    ControlError::Config(
                        "cartesian_impedance needs a Cartesian trajectory".to_string(),
                    )
                })?;
                let gains = (**gains).clone();
                if closed {
                    Box::new(CartesianImpedance::closed(
                        model, *tool, *mode, traj, gains,
                    )?)
                } else {
                    Box::new(CartesianImpedance::new(model, *tool, *mode, traj, gains)?)
                }
            }
        };
        if let Some(s) = safety {
            let n = c.safety().effort_limit.len();
            if s.effort_limit.len() != n {
                return Err(ControlError::Dimension {
                    what: "effort_limit",
                    expected: n,
                    got: s.effort_limit.len(),
                });
            }
            let layer = c.safety_mut();
            layer.set_effort_limits(&s.effort_limit)?;
            layer.set_limit_margin(s.limit_margin)?;
        }
        Ok(c)
    }
}
