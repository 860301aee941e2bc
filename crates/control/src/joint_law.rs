//! The joint-space laws, written once: a position gain and a velocity gain about a desired
//! joint motion (q_d, q̇_d, q̈_d), over a [`DynamicsView`] — every joint of a tree, or the
//! actuated joints of a closed-loop mechanism in actuated coordinates (g_a = Gᵀ g,
//! `M_a q̈_a + h_a`; Featherstone 2008, §8.3). With e = q_d − q, ė = q̇_d − q̇:
//!
//! - [`JointPd`]: `τ = K_p e + K_d ė + g(q)`;
//! - [`JointImpedance`]: `τ = K e + D ė + M(q) q̈_d + C(q, q̇) q̇ + g(q)`, a spring–damper about
//!   the desired motion on top of the inverse-dynamics feed-forward `RNEA(q, q̇, q̈_d)`;
//! - [`ComputedTorque`]: `τ = M(q)(q̈_d + K_d ė + K_p e) + C(q, q̇) q̇ + g(q)`, one inverse
//!   dynamics pass at the commanded acceleration; with the exact model the error obeys
//!   `ë + K_d ė + K_p e = 0` (on a closed mechanism by `Gᵀ RNEA(q, G q̇_a, G q̈_a + c)`).
//!
//! Gains and trajectories are per joint in model order (length nv) on both views; a
//! closed-loop law reads the entries of the actuated joints and ignores the passive ones
//! (their motion follows from the closure).
use crate::closed_view::ClosedView;
use crate::controller::{check_io, Controller, RobotState};
use crate::error::{check_len, ControlError};
use crate::safety::Safety;
use crate::status::ControlStatus;
use crate::trajectory::JointTrajectory;
use crate::view::{guarded, guarded_accessors, DynamicsView, TreeView};
use ambf_algorithms::LoopError;
use ambf_model::Model;
use std::marker::PhantomData;
use std::sync::Arc;

/// Desired joint state buffers filled from a trajectory.
pub(crate) struct JointTarget {
    pub traj: Box<dyn JointTrajectory>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

impl JointTarget {
    pub fn new(model: &Model, traj: Box<dyn JointTrajectory>) -> Result<Self, ControlError> {
        if traj.dim() != model.nv {
            return Err(ControlError::Dimension {
                what: "joint trajectory",
                expected: model.nv,
                got: traj.dim(),
            });
        }
        let n = model.nv;
        Ok(Self {
            traj,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        })
    }
    pub fn sample(&mut self, t: f64) {
        self.traj
            .sample(t, &mut self.q, &mut self.qd, &mut self.qdd);
    }
}

/// Per-joint gains: finite, non-negative, one per joint (model order).
pub(crate) fn check_gains(
    model: &Model,
    what: &'static str,
    g: &[f64],
) -> Result<(), ControlError> {
    check_len(what, g, model.nv)?;
    if let Some(k) = g.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(ControlError::Config(format!(
            "{what}[{k}] = {} must be finite and non-negative",
            g[k]
        )));
    }
    Ok(())
}

/// The desired joint motion at one instant, per joint in model order (rad, rad/s, rad/s²; or
/// m, m/s, m/s²).
#[derive(Clone, Copy, Debug)]
pub struct JointSetpoint<'a> {
    /// Desired positions q_d.
    pub q: &'a [f64],
    /// Desired velocities q̇_d.
    pub qd: &'a [f64],
    /// Desired accelerations q̈_d.
    pub qdd: &'a [f64],
}

/// What distinguishes one joint-space law from another: the generalised efforts it computes
/// from the view (evaluated at the measured state), the desired motion and the two gains.
pub trait JointFeedback: Send + 'static {
    /// The law's name in logs.
    const NAME: &'static str;
    /// The names of the position and velocity gains (for messages and bindings).
    const GAINS: (&'static str, &'static str);
    /// Writes the generalised efforts (one per view coordinate) into `u`; `acc` is scratch of
    /// the same length.
    fn efforts<V: DynamicsView>(
        view: &mut V,
        target: &JointSetpoint,
        kp: &[f64],
        kd: &[f64],
        acc: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), LoopError>;
}

/// A joint-space law `F` over a view `V` (see the module documentation).
pub struct JointLaw<F: JointFeedback, V: DynamicsView = TreeView> {
    view: V,
    target: JointTarget,
    u: Vec<f64>,
    acc: Vec<f64>,
    /// The position gain per joint, model order: N·m/rad or N/m (PD, impedance), 1/s²
    /// (computed torque).
    pub kp: Vec<f64>,
    /// The velocity gain per joint, model order: N·m·s/rad or N·s/m (PD, impedance), 1/s
    /// (computed torque).
    pub kd: Vec<f64>,
    /// The safety layer.
    pub safety: Safety,
    law: PhantomData<F>,
}

impl<F: JointFeedback> JointLaw<F> {
    /// On every joint of the tree; `kp`, `kd` per joint (length nv), `traj` of dimension nv.
    pub fn new(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), traj, kp, kd)
    }
}

impl<F: JointFeedback> JointLaw<F, ClosedView> {
    /// On the actuated joints of a closed-loop model; the same arguments as
    /// [`JointLaw::new`] (the passive entries are ignored). Fails when the loops do not close
    /// at q = 0.
    pub fn closed(
        model: Arc<Model>,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, traj, kp, kd)
    }
}

impl<F: JointFeedback, V: DynamicsView> JointLaw<F, V> {
    /// The law over any view.
    pub fn with_view(
        view: V,
        traj: Box<dyn JointTrajectory>,
        kp: Vec<f64>,
        kd: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let model = view.model();
        check_gains(model, F::GAINS.0, &kp)?;
        check_gains(model, F::GAINS.1, &kd)?;
        let m = view.coordinates().len();
        Ok(Self {
            target: JointTarget::new(model, traj)?,
            safety: Safety::new(model),
            u: vec![0.0; m],
            acc: vec![0.0; m],
            kp,
            kd,
            view,
            law: PhantomData,
        })
    }
    /// The dynamics view the law is evaluated in.
    pub fn view(&self) -> &V {
        &self.view
    }
}

impl<F: JointFeedback, V: DynamicsView + Send> Controller for JointLaw<F, V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        self.target.sample(s.t);
        let (target, kp, kd, acc) = (&self.target, &self.kp, &self.kd, &mut self.acc);
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| {
                let set = JointSetpoint {
                    q: &target.q,
                    qd: &target.qd,
                    qdd: &target.qdd,
                };
                F::efforts(v, &set, kp, kd, acc, u)
            },
        ))
    }
    fn name(&self) -> &str {
        F::NAME
    }
    guarded_accessors!();
}

/// `u = K_p e + K_d ė + g` (see [`JointPd`]).
pub struct Pd;
/// `u = K e + D ė + ID(q̈_d)` (see [`JointImpedance`]).
pub struct Impedance;
/// `u = ID(q̈_d + K_d ė + K_p e)` (see [`ComputedTorque`]).
pub struct InverseDynamics;

/// `u[c] += kp (q_d − q) + kd (q̇_d − q̇)` over the view's coordinates.
fn add_spring_damper<V: DynamicsView>(
    v: &V,
    target: &JointSetpoint,
    kp: &[f64],
    kd: &[f64],
    u: &mut [f64],
) {
    let (q, qd) = (v.q(), v.qd());
    for (c, &k) in v.coordinates().iter().enumerate() {
        u[c] += kp[k] * (target.q[k] - q[c]) + kd[k] * (target.qd[k] - qd[c]);
    }
}

impl JointFeedback for Pd {
    const NAME: &'static str = "joint PD + gravity";
    const GAINS: (&'static str, &'static str) = ("kp", "kd");
    fn efforts<V: DynamicsView>(
        v: &mut V,
        target: &JointSetpoint,
        kp: &[f64],
        kd: &[f64],
        _acc: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), LoopError> {
        u.copy_from_slice(v.gravity()?.as_slice());
        add_spring_damper(v, target, kp, kd, u);
        Ok(())
    }
}

impl JointFeedback for Impedance {
    const NAME: &'static str = "joint impedance";
    const GAINS: (&'static str, &'static str) = ("stiffness", "damping");
    fn efforts<V: DynamicsView>(
        v: &mut V,
        target: &JointSetpoint,
        kp: &[f64],
        kd: &[f64],
        acc: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), LoopError> {
        for (c, &k) in v.coordinates().iter().enumerate() {
            acc[c] = target.qdd[k];
        }
        u.copy_from_slice(v.inverse_dynamics(acc)?.as_slice());
        add_spring_damper(v, target, kp, kd, u);
        Ok(())
    }
}

impl JointFeedback for InverseDynamics {
    const NAME: &'static str = "computed torque";
    const GAINS: (&'static str, &'static str) = ("kp", "kd");
    fn efforts<V: DynamicsView>(
        v: &mut V,
        t: &JointSetpoint,
        kp: &[f64],
        kd: &[f64],
        acc: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), LoopError> {
        let (q, qd) = (v.q(), v.qd());
        for (c, &k) in v.coordinates().iter().enumerate() {
            acc[c] = t.qdd[k] + kd[k] * (t.qd[k] - qd[c]) + kp[k] * (t.q[k] - q[c]);
        }
        u.copy_from_slice(v.inverse_dynamics(acc)?.as_slice());
        Ok(())
    }
}

/// Joint PD with gravity compensation, `τ = K_p (q_d − q) + K_d (q̇_d − q̇) + g(q)`; on a
/// closed-loop mechanism `τ_a = K_p (q_d,a − q_a) + K_d (q̇_d,a − q̇_a) + Gᵀ g(q)`.
pub type JointPd<V = TreeView> = JointLaw<Pd, V>;
/// Joint impedance, `τ = K (q_d − q) + D (q̇_d − q̇) + RNEA(q, q̇, q̈_d)` (`kp` = K, `kd` = D);
/// on a closed-loop mechanism the feed-forward is the closed inverse dynamics `M_a q̈_d,a + h_a`.
pub type JointImpedance<V = TreeView> = JointLaw<Impedance, V>;
/// Computed torque, `τ = M(q)(q̈_d + K_d ė + K_p e) + C q̇ + g` with outer-loop gains in 1/s²
/// and 1/s (critical damping at ω: kp = ω², kd = 2ω).
pub type ComputedTorque<V = TreeView> = JointLaw<InverseDynamics, V>;
