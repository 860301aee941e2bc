//! The servo commands of a robot arm as CRTK names them (the Collaborative Robotics Toolkit,
//! the dVRK's convention): the arm keeps the latest setpoint of one kind and turns it into
//! joint efforts at every control step, over a [`DynamicsView`] (the tree, or a closed arm's
//! actuated joints in actuated coordinates, Featherstone 2008 §8.3):
//!
//! - `servo_jf`, joint efforts: `u = τ_d (+ g(q))`;
//! - `servo_jp`, joint positions: `u = K_p (q_d − q) + K_d (q̇_d − q̇) + g(q)`, the joint PD
//!   law ([`crate::JointPd`]'s);
//! - `servo_cp`, a tool pose: Cartesian impedance about it, `u = J_aᵀ F + h_a` with
//!   `F = −Λ J̇_a q̇_a − D ė − K e` ([`crate::CartesianImpedance`]'s law, M_d = Λ), plus the
//!   null-space posture;
//! - `servo_cf`, a tool wrench: `u = J_aᵀ F (+ g(q))`, F = `[f; n]` in world axes at the tool
//!   origin (a wrench in the tool's own axes, CRTK's `body/servo_cf`, is rotated there:
//!   `f = R f_b`, `n = R n_b`);
//! - off: `u = 0` (a disabled arm).
//!
//! The `(+ g(q))` of the effort and wrench commands is CRTK's `use_gravity_compensation`
//! (off by default, as on a dVRK arm): the arm adds its own gravity compensation to what the
//! client commands.
//! A closed arm's gravity term is `Gᵀ g`, which holds the loop links as well. Setting a
//! setpoint copies it into buffers sized at construction: nothing allocates per step.
use crate::cartesian_impedance::{impedance_law, CartesianImpedanceGains, TaskMode};
use crate::closed_view::ClosedView;
use crate::controller::{check_io, Controller, RobotState};
use crate::error::{check_len, ControlError};
use crate::joint_law::{check_gains, JointFeedback, JointSetpoint, Pd};
use crate::safety::Safety;
use crate::status::ControlStatus;
use crate::trajectory::CartesianSample;
use crate::view::{guarded, guarded_accessors, DynamicsView, TreeView};
use crate::wrench_estimate::{PlantStep, WrenchEstimator};
use crate::ToolFrame;
use ambf_algorithms::LoopError;
use ambf_model::Model;
use ambf_spatial::{Mat6, Motion, Se3, Vec6};
use nalgebra::DVector;
use std::sync::Arc;

/// Which setpoint the arm servos to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServoMode {
    /// No effort at all (a disabled arm).
    Off,
    /// `servo_jf`: joint efforts.
    JointEffort,
    /// `servo_jp`: joint positions (and velocities).
    JointPosition,
    /// `servo_cp`: a tool pose.
    Pose,
    /// `servo_cf`: a tool wrench.
    Wrench,
}

impl ServoMode {
    /// The CRTK command that selects the mode (`off` for [`ServoMode::Off`]).
    pub fn crtk_name(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::JointEffort => "servo_jf",
            Self::JointPosition => "servo_jp",
            Self::Pose => "servo_cp",
            Self::Wrench => "servo_cf",
        }
    }
}

/// The axes a `servo_cf` wrench is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrenchFrame {
    /// World (base) axes: CRTK's `spatial/servo_cf`.
    Spatial,
    /// The tool's own axes: CRTK's `body/servo_cf`.
    Body,
}

/// The gains of the position servos.
#[derive(Clone, Debug)]
pub struct ServoGains {
    /// `servo_jp`'s position gain per joint, model order (N·m/rad or N/m).
    pub kp: Vec<f64>,
    /// `servo_jp`'s velocity gain per joint, model order (N·m·s/rad or N·s/m).
    pub kd: Vec<f64>,
    /// `servo_cp`'s target dynamics and null-space posture.
    pub cartesian: CartesianImpedanceGains,
}

impl ServoGains {
    /// Gains of bandwidth `hz`, critically damped, at the configuration `q` of `view`:
    /// per joint `K_p = ω² m_k`, `K_d = 2 ω m_k` with m_k = 1 / (M⁻¹)_kk the effective
    /// inertia of the view's coordinate k (M_a on a closed arm); per task axis `K = ω² Λ_ii`
    /// (ζ = 1, M_d = Λ), with a null-space damping `2 ω m_k` toward no posture.
    pub fn with_bandwidth<V: DynamicsView>(
        view: &mut V,
        tool: &ToolFrame,
        q: &[f64],
        hz: f64,
    ) -> Result<Self, ControlError> {
        if !(hz.is_finite() && hz > 0.0) {
            return Err(ControlError::Config(format!(
                "the servo bandwidth {hz} Hz must be positive"
            )));
        }
        let n = view.model().nv;
        check_len("q", q, n)?;
        let w = 2.0 * std::f64::consts::PI * hz;
        let fail = |e: LoopError| ControlError::Config(format!("servo gains at q: {e}"));
        view.set_state(q, &vec![0.0; n]).map_err(fail)?;
        let coords = view.coordinates().to_vec();
        let terms = view.task(tool, false).map_err(fail)?;
        // The effective inertia of each coordinate with the others free, 1 / (M⁻¹)_cc (at
        // most M_cc): gains relative to it keep the explicit damping of the discrete loop
        // stable (dt λ_max(M⁻¹ K_d) ≤ dt Σ_c 2ω = 2ω m dt).
        let m = coords.len();
        let mut e = DVector::zeros(m);
        let m_diag: Vec<f64> = (0..m)
            .map(|c| {
                e.fill(0.0);
                e[c] = 1.0;
                ambf_algorithms::linalg::cholesky_solve(terms.chol, &mut e);
                1.0 / e[c]
            })
            .collect();
        let lambda = ambf_algorithms::linalg::damped_inverse(&terms.lambda_inv, 1e-3).diagonal();
        let (mut kp, mut kd) = (vec![0.0; n], vec![0.0; n]);
        for (c, &k) in coords.iter().enumerate() {
            let m = m_diag[c].max(1e-6);
            kp[k] = w * w * m;
            kd[k] = 2.0 * w * m;
        }
        let mut cartesian =
            CartesianImpedanceGains::new(view.model(), lambda.map(|l| w * w * l.max(1e-6)));
        cartesian.posture = Some(q.to_vec());
        cartesian.posture_damping = kd.clone();
        Ok(Self { kp, kd, cartesian })
    }
}

impl ServoGains {
    /// [`ServoGains::with_bandwidth`] on the view `loops` selects: a closed arm's actuated
    /// joints for `Loops::Closed` on a model with loops, else the tree.
    pub fn for_loops(
        model: &Arc<Model>,
        loops: crate::Loops,
        tool: &ToolFrame,
        q: &[f64],
        hz: f64,
    ) -> Result<Self, ControlError> {
        if loops == crate::Loops::Closed && !model.loops.is_empty() {
            let mut view = ClosedView::new(model.clone())?;
            Self::with_bandwidth(&mut view, tool, q, hz)
        } else {
            Self::with_bandwidth(&mut TreeView::new(model.clone()), tool, q, hz)
        }
    }
}

/// The servo of `model` on the view `loops` selects (as [`ServoGains::for_loops`]), starting
/// off.
pub fn servo_for(
    model: Arc<Model>,
    loops: crate::Loops,
    tool: ToolFrame,
    gains: ServoGains,
) -> Result<Box<dyn ServoCommands>, ControlError> {
    Ok(
        if loops == crate::Loops::Closed && !model.loops.is_empty() {
            Box::new(Servo::closed(model, tool, gains)?)
        } else {
            Box::new(Servo::new(model, tool, gains)?)
        },
    )
}

/// An arm's servo commands over a [`DynamicsView`] (see the module documentation).
pub struct Servo<V: DynamicsView = TreeView> {
    view: V,
    tool: ToolFrame,
    gains: ServoGains,
    mode: ServoMode,
    /// Add the arm's gravity compensation to `servo_jf` and `servo_cf` (CRTK's
    /// `use_gravity_compensation`; the position servos always include it).
    pub gravity_compensation: bool,
    /// The safety layer every output goes through.
    pub safety: Safety,
    effort: Vec<f64>,
    q_d: Vec<f64>,
    qd_d: Vec<f64>,
    qdd_d: Vec<f64>,
    pose: Se3,
    wrench: Vec6,
    u: Vec<f64>,
    acc: Vec<f64>,
    tmp: DVector<f64>,
    tau0: DVector<f64>,
    estimator: WrenchEstimator,
}

impl Servo {
    /// On every joint of the tree.
    pub fn new(
        model: Arc<Model>,
        tool: ToolFrame,
        gains: ServoGains,
    ) -> Result<Self, ControlError> {
        Self::with_view(TreeView::new(model), tool, gains)
    }
}

impl Servo<ClosedView> {
    /// On the actuated joints of a closed-loop model (the passive entries of every per-joint
    /// value are ignored). Fails when the loops do not close.
    pub fn closed(
        model: Arc<Model>,
        tool: ToolFrame,
        gains: ServoGains,
    ) -> Result<Self, ControlError> {
        Self::with_view(ClosedView::new(model)?, tool, gains)
    }
}

impl<V: DynamicsView> Servo<V> {
    /// Over any view, starting off. Fails on a tool that is not on a moving link and on
    /// gains that are negative, not finite or not of length nv.
    pub fn with_view(view: V, tool: ToolFrame, gains: ServoGains) -> Result<Self, ControlError> {
        let model = view.model();
        let n = model.nv;
        if tool.link == 0 || tool.link > n {
            return Err(ControlError::Config(format!(
                "tool link {} is not a moving link of the model",
                tool.link
            )));
        }
        check_gains(model, "kp", &gains.kp)?;
        check_gains(model, "kd", &gains.kd)?;
        check_gains(
            model,
            "posture_stiffness",
            &gains.cartesian.posture_stiffness,
        )?;
        check_gains(model, "posture_damping", &gains.cartesian.posture_damping)?;
        if let Some(p) = &gains.cartesian.posture {
            check_len("posture", p, n)?;
        }
        if let Some(k) = gains
            .cartesian
            .stiffness
            .iter()
            .position(|x| !x.is_finite() || *x < 0.0)
        {
            return Err(ControlError::Config(format!(
                "Cartesian stiffness[{k}] must be finite and non-negative"
            )));
        }
        let m = view.coordinates().len();
        Ok(Self {
            safety: Safety::new(model),
            effort: vec![0.0; n],
            q_d: model.neutral(),
            qd_d: vec![0.0; n],
            qdd_d: vec![0.0; n],
            pose: Se3::identity(),
            wrench: Vec6::zeros(),
            u: vec![0.0; m],
            acc: vec![0.0; m],
            tmp: DVector::zeros(m),
            tau0: DVector::zeros(m),
            estimator: WrenchEstimator::new(view.model().nv, m),
            mode: ServoMode::Off,
            gravity_compensation: false,
            view,
            tool,
            gains,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &ServoGains {
        &self.gains
    }
    /// The dynamics view.
    pub fn view(&self) -> &V {
        &self.view
    }
}

/// The servo commands of an arm, whatever its view: what [`crate::ServoArm`] and the
/// interfaces hold (`Box<dyn ServoCommands>`, built by [`ServoArm::new`](crate::ServoArm::new)).
pub trait ServoCommands: Controller {
    /// The setpoint kind in force.
    fn mode(&self) -> ServoMode;
    /// The servoed tool frame.
    fn tool(&self) -> ToolFrame;
    /// No effort (a disabled arm).
    fn off(&mut self);
    /// CRTK's `use_gravity_compensation`: whether `servo_jf` and `servo_cf` get the arm's
    /// gravity compensation added (the position servos always include it).
    fn set_gravity_compensation(&mut self, on: bool);
    /// Whether gravity compensation is added to `servo_jf` and `servo_cf`.
    fn gravity_compensation(&self) -> bool;
    /// `servo_jf`: joint efforts, model order (length nv; the passive entries of a closed
    /// arm are ignored). Fails on another length or a non-finite effort.
    fn servo_jf(&mut self, tau: &[f64]) -> Result<(), ControlError>;
    /// `servo_jp`: joint positions and, optionally, velocities (model order, length nv).
    fn servo_jp(&mut self, q: &[f64], qd: Option<&[f64]>) -> Result<(), ControlError>;
    /// `servo_cp`: the tool pose in the world (base) frame.
    fn servo_cp(&mut self, pose: Se3) -> Result<(), ControlError>;
    /// `servo_cf`: the tool wrench `[f; n]` (N, N·m) at the tool origin, in the axes of
    /// `frame`; a body-frame wrench is rotated into world axes at the tool's pose at `q`.
    fn servo_cf(&mut self, wrench: Vec6, frame: WrenchFrame, q: &[f64])
        -> Result<(), ControlError>;
    /// The tool's world pose at the tree configuration `q` (on a closed arm the passive
    /// entries are closed from the actuated ones).
    fn tool_pose(&mut self, q: &[f64]) -> Result<Se3, ControlError>;
    /// The tool's world pose and twist `[v; ω] = J q̇` at the tree state (q, q̇) (on a
    /// closed arm the passive entries follow from the closure).
    fn tool_state(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<crate::teleoperation::ToolState, ControlError>;
    /// The tool's inverse task inertia Λ⁻¹ = J M⁻¹ Jᵀ at the tree state (q, q̇), through the
    /// servo's own view (a closed arm's actuated coordinates: the mobility the loops leave).
    fn tool_mobility(&mut self, q: &[f64], qd: &[f64]) -> Result<Mat6, ControlError>;
    /// The wrench the environment applies at the tool (`[f; n]`, world axes, about the tool
    /// origin), estimated from the joint commands `tau` that acted over the last period
    /// (model order) at the tree state (q, q̇): [`crate::WrenchEstimator`] through the servo's
    /// own view (the closed arm's actuated coordinates on a closed arm); `step` takes the
    /// inertial term from the last call's velocities, `None` is quasi-static.
    fn estimate_tool_wrench(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        step: Option<PlantStep>,
    ) -> Result<Vec6, ControlError>;
    /// The joint positions `servo_jp` holds (model order).
    fn joint_setpoint(&self) -> &[f64];
    /// The joint efforts `servo_jf` commands (model order).
    fn effort_setpoint(&self) -> &[f64];
}

impl<V: DynamicsView> ServoCommands for Servo<V> {
    /// The setpoint kind in force.
    fn mode(&self) -> ServoMode {
        self.mode
    }
    fn tool(&self) -> ToolFrame {
        self.tool
    }
    fn set_gravity_compensation(&mut self, on: bool) {
        self.gravity_compensation = on;
    }
    fn gravity_compensation(&self) -> bool {
        self.gravity_compensation
    }
    fn joint_setpoint(&self) -> &[f64] {
        &self.q_d
    }
    fn effort_setpoint(&self) -> &[f64] {
        &self.effort
    }
    /// No effort (a disabled arm).
    fn off(&mut self) {
        self.mode = ServoMode::Off;
    }

    /// `servo_jf`: joint efforts, model order (length nv; the passive entries of a closed
    /// arm are ignored). Fails on another length or a non-finite effort.
    fn servo_jf(&mut self, tau: &[f64]) -> Result<(), ControlError> {
        check_len("servo_jf", tau, self.effort.len())?;
        finite("servo_jf", tau)?;
        self.effort.copy_from_slice(tau);
        self.mode = ServoMode::JointEffort;
        Ok(())
    }

    /// `servo_jp`: joint positions and, optionally, velocities (model order, length nv).
    fn servo_jp(&mut self, q: &[f64], qd: Option<&[f64]>) -> Result<(), ControlError> {
        check_len("servo_jp", q, self.q_d.len())?;
        finite("servo_jp", q)?;
        if let Some(v) = qd {
            check_len("servo_jp velocity", v, self.qd_d.len())?;
            finite("servo_jp velocity", v)?;
        }
        self.q_d.copy_from_slice(q);
        match qd {
            Some(v) => self.qd_d.copy_from_slice(v),
            None => self.qd_d.fill(0.0),
        }
        self.mode = ServoMode::JointPosition;
        Ok(())
    }

    /// `servo_cp`: the tool pose in the world (base) frame.
    fn servo_cp(&mut self, pose: Se3) -> Result<(), ControlError> {
        let finite_pose = pose
            .trans
            .iter()
            .chain(pose.rot.iter())
            .all(|x| x.is_finite());
        let orthonormal =
            (pose.rot * pose.rot.transpose() - ambf_spatial::Mat3::identity()).amax() < 1e-6;
        if !(finite_pose && orthonormal) {
            return Err(ControlError::Config(
                "servo_cp: the pose must be finite with an orthonormal rotation".into(),
            ));
        }
        self.pose = pose;
        self.mode = ServoMode::Pose;
        Ok(())
    }

    /// `servo_cf`: the tool wrench `[f; n]` (N, N·m) at the tool origin, in the axes of
    /// `frame`; a body-frame wrench is rotated into world axes at the tool's pose at `q`.
    fn servo_cf(
        &mut self,
        wrench: Vec6,
        frame: WrenchFrame,
        q: &[f64],
    ) -> Result<(), ControlError> {
        finite("servo_cf", wrench.as_slice())?;
        self.wrench = match frame {
            WrenchFrame::Spatial => wrench,
            WrenchFrame::Body => {
                let r = self.tool_pose(q)?.rot;
                let f = r * wrench.fixed_rows::<3>(0);
                let n = r * wrench.fixed_rows::<3>(3);
                Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)
            }
        };
        self.mode = ServoMode::Wrench;
        Ok(())
    }

    fn tool_state(
        &mut self,
        q: &[f64],
        qd: &[f64],
    ) -> Result<crate::teleoperation::ToolState, ControlError> {
        check_len("q", q, self.effort.len())?;
        check_len("qd", qd, self.effort.len())?;
        let tool = self.tool;
        crate::teleoperation::tool_state(&mut self.view, &tool, q, qd)
            .map_err(|e| ControlError::Config(format!("the tool state at (q, qd): {e}")))
    }

    fn tool_mobility(&mut self, q: &[f64], qd: &[f64]) -> Result<Mat6, ControlError> {
        check_len("q", q, self.effort.len())?;
        check_len("qd", qd, self.effort.len())?;
        let tool = self.tool;
        self.view
            .set_state(q, qd)
            .and_then(|()| crate::teleoperation::tool_mobility(&mut self.view, &tool))
            .map_err(|e| ControlError::Config(format!("the tool's mobility at (q, qd): {e}")))
    }

    fn estimate_tool_wrench(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        step: Option<PlantStep>,
    ) -> Result<Vec6, ControlError> {
        let n = self.effort.len();
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        check_len("tau", tau, n)?;
        let tool = self.tool;
        self.estimator
            .estimate(&mut self.view, &tool, q, qd, tau, step)
            .map_err(|e| ControlError::Config(format!("the tool wrench estimate: {e}")))
    }

    /// The tool's world pose at the tree configuration `q` (passive joints closed on a closed
    /// arm from the actuated entries).
    fn tool_pose(&mut self, q: &[f64]) -> Result<Se3, ControlError> {
        check_len("q", q, self.effort.len())?;
        let fail = |e: LoopError| ControlError::Config(format!("the tool pose at q: {e}"));
        // At rest (q̈_d is always zero, length nv).
        self.view.set_state(q, &self.qdd_d).map_err(fail)?;
        let tool = self.tool;
        Ok(self.view.task(&tool, false).map_err(fail)?.pose)
    }
}

fn finite(what: &str, v: &[f64]) -> Result<(), ControlError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(k) => Err(ControlError::Config(format!(
            "{what}[{k}] = {} is not finite",
            v[k]
        ))),
        None => Ok(()),
    }
}

impl<V: DynamicsView> Controller for Servo<V> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        check_io(s, tau, self.view.model().nv)?;
        if self.mode == ServoMode::Off {
            tau.fill(0.0);
            return Ok(ControlStatus::default());
        }
        let (mode, tool, gc) = (self.mode, self.tool, self.gravity_compensation);
        let (effort, wrench, pose) = (&self.effort, self.wrench, self.pose);
        let target = JointSetpoint {
            q: &self.q_d,
            qd: &self.qd_d,
            qdd: &self.qdd_d,
        };
        let gains = &self.gains;
        let (acc, tmp, tau0) = (&mut self.acc, &mut self.tmp, &mut self.tau0);
        Ok(guarded(
            &mut self.view,
            &self.safety,
            s,
            &mut self.u,
            tau,
            |v, u| -> Result<(), LoopError> {
                match mode {
                    ServoMode::Off => u.fill(0.0),
                    ServoMode::JointEffort => {
                        if gc {
                            u.copy_from_slice(v.gravity()?.as_slice());
                        } else {
                            u.fill(0.0);
                        }
                        for (c, &k) in v.coordinates().iter().enumerate() {
                            u[c] += effort[k];
                        }
                    }
                    ServoMode::JointPosition => {
                        Pd::efforts(v, &target, &gains.kp, &gains.kd, acc, u)?;
                    }
                    ServoMode::Pose => {
                        let sample = CartesianSample {
                            pose,
                            vel: Motion::zero(),
                            acc: Motion::zero(),
                        };
                        let g = &gains.cartesian;
                        let t = v.task(&tool, g.compensate_coriolis)?;
                        let coords = t.coordinates;
                        impedance_law(t, coords, g, TaskMode::Pose, &sample, None, u, tmp, tau0);
                    }
                    ServoMode::Wrench => {
                        // u = Jᵀ F (+ g): the kinematics alone, no mass matrix.
                        if gc {
                            u.copy_from_slice(v.gravity()?.as_slice());
                        } else {
                            u.fill(0.0);
                        }
                        let (_, j, _) = v.tool_jacobian(&tool)?;
                        for (c, uc) in u.iter_mut().enumerate() {
                            *uc += j.column(c).dot(&wrench);
                        }
                    }
                }
                Ok(())
            },
        ))
    }
    fn name(&self) -> &str {
        "servo"
    }
    guarded_accessors!();
}
