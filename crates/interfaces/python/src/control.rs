//! Controllers and trajectories: `update(q, qd, t, wrench=None) -> tau` objects over the
//! controllers of `ambf-control`, each with its own workspace.
//!
//! A controller keeps what it was built from (trajectory, gains); setting a gain or a target
//! rebuilds the Rust controller, which re-validates everything (not a per-step operation).
use crate::convert::{check_scalar, out_se3, out_vec, read_vec, se3_of, vec3_of, vec6_of, vec_of};
use crate::model::{resolve_frame, PyModel};
use ambf_algorithms::LoopData;
use ambf_control::trajectory::{
    CartesianHold, CartesianLine, CartesianTrajectory, JointHold, JointQuintic, JointTrajectory,
    MinimumJerk,
};
use ambf_control::{
    CartesianImpedance, CartesianImpedanceGains, ClosedGravityCompensation, ClosedView,
    ComputedTorque, ControlError, ControlStatus, Controller, DynamicsView, Friction,
    GravityCompensation, JointImpedance, JointPd, RobotState, SafeReason, Safety, TaskMode,
    ToolFrame,
};
use ambf_model::Model;
use ambf_spatial::{Force, Se3, Vec6};
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex, MutexGuard};

fn ctl_err(e: ControlError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock()
        .map_err(|_| PyRuntimeError::new_err("controller state poisoned by an earlier error"))
}

// ------------------------------------------------------------------------------------------
// Trajectories
// ------------------------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum JointTraj {
    Hold(JointHold),
    Quintic(JointQuintic),
}

impl JointTraj {
    fn boxed(&self) -> Box<dyn JointTrajectory> {
        match self {
            Self::Hold(t) => Box::new(t.clone()),
            Self::Quintic(t) => Box::new(t.clone()),
        }
    }
    fn as_dyn(&self) -> &dyn JointTrajectory {
        match self {
            Self::Hold(t) => t,
            Self::Quintic(t) => t,
        }
    }
}

/// Hold the joint posture `q` (rad or m, model order).
#[pyclass(name = "JointHold", module = "ambf_force")]
#[derive(Clone)]
pub struct PyJointHold {
    inner: JointHold,
}

#[pymethods]
impl PyJointHold {
    #[new]
    fn new(q: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: JointHold {
                q: crate::convert::vec_any(q, "q")?,
            },
        })
    }
    /// (q, qd, qdd) at time t (s).
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample_joint(py, &self.inner, t)
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
}

/// Rest-to-rest quintic (minimum-jerk) from `q0` at `t0` to `q1` at `t0 + duration` (s):
/// zero velocity and acceleration at both ends; holds `q0` before and `q1` after.
#[pyclass(name = "JointQuintic", module = "ambf_force")]
#[derive(Clone)]
pub struct PyJointQuintic {
    inner: JointQuintic,
}

#[pymethods]
impl PyJointQuintic {
    #[new]
    #[pyo3(signature = (q0, q1, duration, t0=0.0))]
    fn new(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, duration: f64, t0: f64) -> PyResult<Self> {
        let q0 = crate::convert::vec_any(q0, "q0")?;
        let q1 = vec_of(q1, "q1", q0.len(), true)?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PyValueError::new_err(format!(
                "duration must be positive and finite, got {duration}"
            )));
        }
        check_scalar("t0", t0)?;
        Ok(Self {
            inner: JointQuintic {
                q0,
                q1,
                t0,
                duration,
            },
        })
    }
    /// (q, qd, qdd) at time t (s).
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample_joint(py, &self.inner, t)
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
}

fn sample_joint<'py>(
    py: Python<'py>,
    tr: &dyn JointTrajectory,
    t: f64,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    check_scalar("t", t)?;
    let n = tr.dim();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    tr.sample(t, &mut q, &mut qd, &mut qdd);
    pyo3::types::PyTuple::new(
        py,
        [
            out_vec(py, None, &q)?,
            out_vec(py, None, &qd)?,
            out_vec(py, None, &qdd)?,
        ],
    )
}

/// A joint target: a JointHold / JointQuintic, or a posture array (held).
fn joint_traj_of(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<JointTraj> {
    let tr = if let Ok(h) = obj.cast::<PyJointHold>() {
        JointTraj::Hold(h.borrow().inner.clone())
    } else if let Ok(h) = obj.cast::<PyJointQuintic>() {
        JointTraj::Quintic(h.borrow().inner.clone())
    } else {
        JointTraj::Hold(JointHold {
            q: vec_of(obj, "target", n, true)?,
        })
    };
    if tr.as_dyn().dim() != n {
        return Err(PyValueError::new_err(format!(
            "the target trajectory has {} joints, the model has {n}",
            tr.as_dyn().dim()
        )));
    }
    Ok(tr)
}

#[derive(Clone, Copy, Debug)]
enum CartTraj {
    Hold(CartesianHold),
    Line(CartesianLine),
    MinJerk(MinimumJerk),
}

impl CartTraj {
    fn boxed(&self) -> Box<dyn CartesianTrajectory> {
        match *self {
            Self::Hold(t) => Box::new(t),
            Self::Line(t) => Box::new(t),
            Self::MinJerk(t) => Box::new(t),
        }
    }
    fn as_dyn(&self) -> &dyn CartesianTrajectory {
        match self {
            Self::Hold(t) => t,
            Self::Line(t) => t,
            Self::MinJerk(t) => t,
        }
    }
}

fn sample_cart<'py>(
    py: Python<'py>,
    tr: &dyn CartesianTrajectory,
    t: f64,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    check_scalar("t", t)?;
    let s = tr.sample(t);
    pyo3::types::PyTuple::new(
        py,
        [
            out_se3(py, &s.pose)?,
            out_vec(py, None, s.vel.to_vec6().as_slice())?,
            out_vec(py, None, s.acc.to_vec6().as_slice())?,
        ],
    )
}

/// Hold a tool pose (4×4, world frame).
#[pyclass(name = "CartesianHold", module = "ambf_force")]
#[derive(Clone)]
pub struct PyCartesianHold {
    inner: CartesianHold,
}

#[pymethods]
impl PyCartesianHold {
    #[new]
    fn new(pose: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: CartesianHold {
                pose: se3_of(pose, "pose")?,
            },
        })
    }
    /// (pose 4×4, velocity [v; ω] (m/s, rad/s), acceleration) at time t (s); world axes.
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample_cart(py, &self.inner, t)
    }
}

/// A straight line of the tool origin from `start`'s origin to `end` (m, world) at constant
/// `speed` (m/s) from `t0` (s), orientation held.
#[pyclass(name = "CartesianLine", module = "ambf_force")]
#[derive(Clone)]
pub struct PyCartesianLine {
    inner: CartesianLine,
}

#[pymethods]
impl PyCartesianLine {
    #[new]
    #[pyo3(signature = (start, end, speed, t0=0.0))]
    fn new(
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        speed: f64,
        t0: f64,
    ) -> PyResult<Self> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(PyValueError::new_err(format!(
                "speed must be positive and finite, got {speed}"
            )));
        }
        check_scalar("t0", t0)?;
        Ok(Self {
            inner: CartesianLine {
                start: se3_of(start, "start")?,
                end: vec3_of(end, "end")?,
                speed,
                t0,
            },
        })
    }
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample_cart(py, &self.inner, t)
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
}

/// Minimum-jerk motion from pose `start` to pose `end` (4×4, world) over `duration` s from
/// `t0`: position along the line, orientation about the fixed relative axis.
#[pyclass(name = "MinimumJerk", module = "ambf_force")]
#[derive(Clone)]
pub struct PyMinimumJerk {
    inner: MinimumJerk,
}

#[pymethods]
impl PyMinimumJerk {
    #[new]
    #[pyo3(signature = (start, end, duration, t0=0.0))]
    fn new(
        start: &Bound<'_, PyAny>,
        end: &Bound<'_, PyAny>,
        duration: f64,
        t0: f64,
    ) -> PyResult<Self> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PyValueError::new_err(format!(
                "duration must be positive and finite, got {duration}"
            )));
        }
        check_scalar("t0", t0)?;
        Ok(Self {
            inner: MinimumJerk {
                start: se3_of(start, "start")?,
                end: se3_of(end, "end")?,
                t0,
                duration,
            },
        })
    }
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample_cart(py, &self.inner, t)
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
}

fn cart_traj_of(obj: &Bound<'_, PyAny>) -> PyResult<CartTraj> {
    if let Ok(h) = obj.cast::<PyCartesianHold>() {
        Ok(CartTraj::Hold(h.borrow().inner))
    } else if let Ok(h) = obj.cast::<PyCartesianLine>() {
        Ok(CartTraj::Line(h.borrow().inner))
    } else if let Ok(h) = obj.cast::<PyMinimumJerk>() {
        Ok(CartTraj::MinJerk(h.borrow().inner))
    } else {
        Ok(CartTraj::Hold(CartesianHold {
            pose: se3_of(obj, "target").map_err(|e| {
                PyTypeError::new_err(format!(
                    "target must be a CartesianHold, CartesianLine, MinimumJerk or a 4x4 pose: {e}"
                ))
            })?,
        }))
    }
}

// ------------------------------------------------------------------------------------------
// Loops: the tree law or the closed-loop law behind one Python class
// ------------------------------------------------------------------------------------------

/// The dynamics a law uses on a model with kinematic loops: `loops="cut"` (the spanning tree,
/// every joint a coordinate) or `loops="closed"` (the actuated joints, the loops closed from
/// the measured state at every update).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Loops {
    Cut,
    Closed,
}

impl Loops {
    fn parse(s: &str) -> PyResult<Self> {
        match s {
            "cut" => Ok(Self::Cut),
            "closed" => Ok(Self::Closed),
            _ => Err(PyValueError::new_err(format!(
                "loops must be 'cut' or 'closed', got {s:?}"
            ))),
        }
    }
    fn name(self) -> &'static str {
        match self {
            Self::Cut => "cut",
            Self::Closed => "closed",
        }
    }
    /// The model indices of the joints that receive efforts: every joint, or the actuated
    /// ones (the ADF's non-passive tree joints, as `ClosedView::new` and `ClosedLoops`).
    fn coordinates(self, model: &Model) -> Vec<usize> {
        match self {
            Self::Cut => (0..model.nv).collect(),
            Self::Closed => LoopData::new(model).actuated,
        }
    }
}

/// A law over the tree (`Cut`) or over the closed-loop view (`Closed`).
enum Law<T, C> {
    Cut(T),
    Closed(C),
}

/// `$body` with `$c` bound to whichever law `$law` holds (the arms have different types).
macro_rules! on_law {
    ($law:expr, $c:ident => $body:expr) => {
        match $law {
            Law::Cut($c) => $body,
            Law::Closed($c) => $body,
        }
    };
}

impl<T: Controller, C: Controller> Controller for Law<T, C> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        on_law!(self, c => c.update(s, tau))
    }
    fn name(&self) -> &str {
        on_law!(self, c => c.name())
    }
}

/// The safety layer of a controller (a public field of every law of `ambf-control`).
trait Guarded: Controller {
    fn safety(&self) -> &Safety;
    fn safety_mut(&mut self) -> &mut Safety;
}

macro_rules! guarded_law {
    ($($law:ident),*) => {
        $(impl<V: DynamicsView> Guarded for $law<V> {
            fn safety(&self) -> &Safety {
                &self.safety
            }
            fn safety_mut(&mut self) -> &mut Safety {
                &mut self.safety
            }
        })*
    };
}
guarded_law!(
    JointPd,
    JointImpedance,
    ComputedTorque,
    CartesianImpedance,
    GravityCompensation
);

impl Guarded for ClosedGravityCompensation {
    fn safety(&self) -> &Safety {
        &self.safety
    }
    fn safety_mut(&mut self) -> &mut Safety {
        &mut self.safety
    }
}

impl<T: Guarded, C: Guarded> Guarded for Law<T, C> {
    fn safety(&self) -> &Safety {
        on_law!(self, c => c.safety())
    }
    fn safety_mut(&mut self) -> &mut Safety {
        on_law!(self, c => c.safety_mut())
    }
}

/// The names of the joints `coords` (model indices).
fn joint_names_of(model: &Model, coords: &[usize]) -> Vec<String> {
    coords
        .iter()
        .map(|&k| model.joints[k + 1].name.clone())
        .collect()
}

// ------------------------------------------------------------------------------------------
// The shared update path
// ------------------------------------------------------------------------------------------

/// The buffers and last status of a controller.
struct Io {
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    status: ControlStatus,
}

impl Io {
    fn new(n: usize) -> Self {
        Self {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            status: ControlStatus::default(),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_update<'py>(
    py: Python<'py>,
    ctrl: &mut dyn Controller,
    io: &mut Io,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    t: f64,
    wrench: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    // Non-finite q / qd are passed on: the safety layer answers them with its safe output
    // (flagged in `status`) — a control loop must not stop on one bad sample.
    read_vec(q, "q", &mut io.q, false)?;
    read_vec(qd, "qd", &mut io.qd, false)?;
    check_scalar("t", t)?;
    let wrench_ext = match wrench {
        Some(w) if !w.is_none() => Some(Force::from_vec6(&vec6_of(w, "wrench")?)),
        _ => None,
    };
    let state = RobotState {
        t,
        q: &io.q,
        qd: &io.qd,
        wrench_ext,
    };
    io.status = ctrl.update(&state, &mut io.tau).map_err(ctl_err)?;
    out_vec(py, out, &io.tau)
}

fn status_dict<'py>(py: Python<'py>, s: &ControlStatus) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (safe, joint): (Option<&str>, Option<usize>) = match s.safe {
        None => (None, None),
        Some(SafeReason::NonFiniteState) => (Some("non_finite_state"), None),
        Some(SafeReason::OutsideJointLimits { joint }) => {
            (Some("outside_joint_limits"), Some(joint))
        }
        Some(SafeReason::NonFiniteOutput) => (Some("non_finite_output"), None),
    };
    d.set_item("safe", safe)?;
    d.set_item("joint", joint)?;
    d.set_item("saturated", s.saturated)?;
    Ok(d)
}

fn gains_of(model: &Model, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    // A scalar applies to every joint.
    if let Ok(x) = obj.extract::<f64>() {
        check_scalar(name, x)?;
        return Ok(vec![x; model.nv]);
    }
    vec_of(obj, name, model.nv, true)
}

fn set_effort_limit(model: &Model, safety: &mut Safety, obj: &Bound<'_, PyAny>) -> PyResult<()> {
    let v = if let Ok(x) = obj.extract::<f64>() {
        vec![x; model.nv]
    } else {
        vec_of(obj, "effort_limit", model.nv, false)?
    };
    if let Some(k) = v.iter().position(|x| x.is_nan() || *x <= 0.0) {
        return Err(PyValueError::new_err(format!(
            "effort_limit[{k}] = {} must be positive (inf: no limit)",
            v[k]
        )));
    }
    safety.effort_limit = v;
    Ok(())
}

fn set_margin(safety: &mut Safety, m: f64) -> PyResult<()> {
    if m.is_nan() || m < 0.0 {
        return Err(PyValueError::new_err(
            "limit_margin must be non-negative (inf: never)",
        ));
    }
    safety.limit_margin = m;
    Ok(())
}

/// Getters and setters every controller has: status, effort_limit, limit_margin, update.
macro_rules! controller_common {
    ($ty:ty) => {
        #[pymethods]
        impl $ty {
            /// Joint efforts τ (N·m or N, model order) for the measured state: q (rad or m),
            /// qd (rad/s or m/s), t (s) and optionally the measured external wrench on the
            /// tool `[f; n]` (N, N·m; world axes, at the tool origin). A non-finite or
            /// out-of-limits state gives the safe output (g(q), or zero) — see `status`.
            #[pyo3(signature = (q, qd, t, wrench=None, *, out=None))]
            fn update<'py>(
                &self,
                py: Python<'py>,
                q: &Bound<'py, PyAny>,
                qd: &Bound<'py, PyAny>,
                t: f64,
                wrench: Option<&Bound<'py, PyAny>>,
                out: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, PyUntypedArray>> {
                let mut g = lock(&self.inner)?;
                let g = &mut *g;
                run_update(py, &mut g.ctrl, &mut g.io, q, qd, t, wrench, out)
            }
            /// What happened in the last update: {"safe": None | "non_finite_state" |
            /// "outside_joint_limits" | "non_finite_output", "joint": index or None,
            /// "saturated": bool}.
            #[getter]
            fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let g = lock(&self.inner)?;
                status_dict(py, &g.io.status)
            }
            /// Per-joint effort limits |τ_i| ≤ effort_limit[i] (N·m or N; inf = none). A
            /// scalar sets every joint.
            #[getter]
            fn get_effort_limit<'py>(
                &self,
                py: Python<'py>,
            ) -> PyResult<Bound<'py, PyUntypedArray>> {
                let g = lock(&self.inner)?;
                out_vec(py, None, &g.ctrl.safety().effort_limit)
            }
            #[setter]
            fn set_effort_limit(&self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let mut g = lock(&self.inner)?;
                let g = &mut *g;
                set_effort_limit(&self.model, g.ctrl.safety_mut(), v)
            }
            /// How far (rad or m) beyond a joint limit the state may be before the safe
            /// output replaces the control law.
            #[getter]
            fn get_limit_margin(&self) -> PyResult<f64> {
                Ok(lock(&self.inner)?.ctrl.safety().limit_margin)
            }
            #[setter]
            fn set_limit_margin(&self, m: f64) -> PyResult<()> {
                set_margin(lock(&self.inner)?.ctrl.safety_mut(), m)
            }
            #[getter]
            fn name(&self) -> PyResult<String> {
                Ok(lock(&self.inner)?.ctrl.name().to_string())
            }
        }
    };
}

struct Inner<C> {
    ctrl: C,
    io: Io,
}

/// The getters of the classes with a `loops=` keyword (fields `loops`, `coords`, `model`).
macro_rules! loops_common {
    ($ty:ty) => {
        #[pymethods]
        impl $ty {
            /// "cut" (the spanning tree: every joint driven) or "closed" (the actuated joints
            /// of the closed-loop mechanism, zero effort on the passive ones).
            #[getter]
            fn loops(&self) -> &'static str {
                self.loops.name()
            }
            /// Model-order indices of the joints that receive efforts (every joint with
            /// loops="cut").
            #[getter]
            fn actuated_indices(&self) -> Vec<usize> {
                self.coords.clone()
            }
            /// Names of the joints that receive efforts.
            #[getter]
            fn actuated(&self) -> Vec<String> {
                joint_names_of(&self.model, &self.coords)
            }
        }
    };
}

// ------------------------------------------------------------------------------------------
// Gravity compensation
// ------------------------------------------------------------------------------------------

/// τ = g(q) (q̇ = 0 in the model), plus an optional friction feed-forward
/// `viscous·q̇ + coulomb·tanh(q̇/epsilon)` per joint (N·m·s/rad or N·s/m; N·m or N; rad/s or
/// m/s). `loops="closed"`: on the actuated joints of a closed-loop model, u = Gᵀ g(q) at the
/// configuration closed from the measured actuated joints, zero on the passive ones; the
/// friction arrays stay per joint in model order (passive entries ignored). Unlike
/// `ClosedGravityCompensation`, raises ValueError when the loops do not close at q = 0.
#[pyclass(name = "GravityCompensation", module = "ambf_force")]
pub struct PyGravityCompensation {
    model: Arc<Model>,
    loops: Loops,
    coords: Vec<usize>,
    inner: Mutex<Inner<Law<GravityCompensation, GravityCompensation<ClosedView>>>>,
}

#[pymethods]
impl PyGravityCompensation {
    #[new]
    #[pyo3(signature = (model, viscous=None, coulomb=None, epsilon=0.01, *, loops="cut"))]
    fn new(
        model: PyRef<'_, PyModel>,
        viscous: Option<&Bound<'_, PyAny>>,
        coulomb: Option<&Bound<'_, PyAny>>,
        epsilon: f64,
        loops: &str,
    ) -> PyResult<Self> {
        let m = model.model.clone();
        let loops = Loops::parse(loops)?;
        let mut ctrl = match loops {
            Loops::Cut => Law::Cut(GravityCompensation::new(m.clone())),
            Loops::Closed => Law::Closed(GravityCompensation::closed(m.clone()).map_err(ctl_err)?),
        };
        if viscous.is_some() || coulomb.is_some() {
            let zero = vec![0.0; m.nv];
            let friction = Friction {
                viscous: match viscous {
                    Some(v) => gains_of(&m, v, "viscous")?,
                    None => zero.clone(),
                },
                coulomb: match coulomb {
                    Some(v) => gains_of(&m, v, "coulomb")?,
                    None => zero,
                },
                epsilon,
            };
            ctrl = match ctrl {
                Law::Cut(c) => Law::Cut(c.with_friction(friction).map_err(ctl_err)?),
                Law::Closed(c) => Law::Closed(c.with_friction(friction).map_err(ctl_err)?),
            };
        }
        Ok(Self {
            inner: Mutex::new(Inner {
                ctrl,
                io: Io::new(m.nv),
            }),
            coords: loops.coordinates(&m),
            loops,
            model: m,
        })
    }
}
controller_common!(PyGravityCompensation);
loops_common!(PyGravityCompensation);

/// Gravity compensation of a closed-loop mechanism (the full MTM, PSM, ECM): each update
/// closes the loops from the measured q (the actuated entries are measured, the passive ones
/// are the closure's starting guess — AMBF does not publish them) and returns the actuated
/// efforts u = Gᵀ g(q) in model order (N·m or N), zero on the passive joints: they hold
/// every link, the loop links included. If the loops cannot be closed from q the safe
/// output is returned (status "non_finite_output"). Actuated joints: the ADF's non-passive
/// tree joints (as `ClosedLoops(model)`).
#[pyclass(name = "ClosedGravityCompensation", module = "ambf_force")]
pub struct PyClosedGravityCompensation {
    model: Arc<Model>,
    inner: Mutex<Inner<ClosedGravityCompensation>>,
}

#[pymethods]
impl PyClosedGravityCompensation {
    #[new]
    fn new(model: PyRef<'_, PyModel>) -> PyResult<Self> {
        let m = model.model.clone();
        Ok(Self {
            inner: Mutex::new(Inner {
                ctrl: ClosedGravityCompensation::new(m.clone()),
                io: Io::new(m.nv),
            }),
            model: m,
        })
    }
    /// Model-order indices of the joints that receive efforts.
    #[getter]
    fn actuated_indices(&self) -> PyResult<Vec<usize>> {
        Ok(lock(&self.inner)?.ctrl.actuated().to_vec())
    }
    /// Names of the joints that receive efforts.
    #[getter]
    fn actuated(&self) -> PyResult<Vec<String>> {
        let g = lock(&self.inner)?;
        Ok(g.ctrl
            .actuated()
            .iter()
            .map(|&k| self.model.joints[k + 1].name.clone())
            .collect())
    }
}
controller_common!(PyClosedGravityCompensation);

// ------------------------------------------------------------------------------------------
// Joint-space controllers: JointPd, JointImpedance, ComputedTorque
// ------------------------------------------------------------------------------------------

macro_rules! joint_controller {
    ($py:ident, $pyname:literal, $law:ident, $g1:ident, $g2:ident, $doc:literal) => {
        #[doc = $doc]
        #[doc = ""]
        #[doc = "`target`: a JointHold, a JointQuintic or a posture array (held); gains per joint \
                 in model order (array of nv) or one scalar for all. `loops=\"cut\"` (default): \
                 the law on the spanning tree, every joint driven. `loops=\"closed\"`: the same \
                 law in the actuated coordinates of a closed-loop model (the full MTM, PSM, ECM): \
                 each update closes the loops from the measured actuated joints (the passive \
                 entries of q are only the closure's starting guess), uses the constrained \
                 dynamics M_a = GᵀMG, h_a, g_a = Gᵀg, and returns the actuated efforts in model \
                 order with zero on the passive joints. Targets and gains stay per joint in \
                 model order; their passive entries are ignored. Raises ValueError if the loops \
                 do not close at q = 0; on a model without loops \"closed\" is the tree law."]
        #[pyclass(name = $pyname, module = "ambf_force")]
        pub struct $py {
            model: Arc<Model>,
            loops: Loops,
            coords: Vec<usize>,
            traj: Mutex<JointTraj>,
            inner: Mutex<Inner<Law<$law, $law<ClosedView>>>>,
        }

        impl $py {
            fn build(
                model: &Arc<Model>,
                loops: Loops,
                traj: &JointTraj,
                g1: Vec<f64>,
                g2: Vec<f64>,
            ) -> PyResult<Law<$law, $law<ClosedView>>> {
                let m = model.clone();
                match loops {
                    Loops::Cut => $law::new(m, traj.boxed(), g1, g2).map(Law::Cut),
                    Loops::Closed => $law::closed(m, traj.boxed(), g1, g2).map(Law::Closed),
                }
                .map_err(ctl_err)
            }
            fn rebuild(&self, traj: JointTraj, g1: Vec<f64>, g2: Vec<f64>) -> PyResult<()> {
                let mut ctrl = Self::build(&self.model, self.loops, &traj, g1, g2)?;
                let mut g = lock(&self.inner)?;
                *ctrl.safety_mut() = g.ctrl.safety().clone();
                g.ctrl = ctrl;
                *lock(&self.traj)? = traj;
                Ok(())
            }
            fn gains(&self) -> PyResult<(Vec<f64>, Vec<f64>)> {
                let g = lock(&self.inner)?;
                Ok(on_law!(&g.ctrl, c => (c.$g1.clone(), c.$g2.clone())))
            }
        }

        #[pymethods]
        impl $py {
            #[new]
            #[pyo3(signature = (model, target, $g1, $g2, *, loops="cut"))]
            fn new(
                model: PyRef<'_, PyModel>,
                target: &Bound<'_, PyAny>,
                $g1: &Bound<'_, PyAny>,
                $g2: &Bound<'_, PyAny>,
                loops: &str,
            ) -> PyResult<Self> {
                let m = model.model.clone();
                let loops = Loops::parse(loops)?;
                let traj = joint_traj_of(target, m.nv)?;
                let ctrl = Self::build(
                    &m,
                    loops,
                    &traj,
                    gains_of(&m, $g1, stringify!($g1))?,
                    gains_of(&m, $g2, stringify!($g2))?,
                )?;
                Ok(Self {
                    inner: Mutex::new(Inner {
                        ctrl,
                        io: Io::new(m.nv),
                    }),
                    traj: Mutex::new(traj),
                    coords: loops.coordinates(&m),
                    loops,
                    model: m,
                })
            }
            #[getter]
            fn $g1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &self.gains()?.0)
            }
            #[getter]
            fn $g2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &self.gains()?.1)
            }
            /// Sets both gains at once (validated; each an array of nv or a scalar).
            fn set_gains(&self, $g1: &Bound<'_, PyAny>, $g2: &Bound<'_, PyAny>) -> PyResult<()> {
                let a = gains_of(&self.model, $g1, stringify!($g1))?;
                let b = gains_of(&self.model, $g2, stringify!($g2))?;
                let traj = lock(&self.traj)?.clone();
                self.rebuild(traj, a, b)
            }
            /// Replaces the target (JointHold, JointQuintic or a posture array).
            fn set_target(&self, target: &Bound<'_, PyAny>) -> PyResult<()> {
                let traj = joint_traj_of(target, self.model.nv)?;
                let (a, b) = self.gains()?;
                self.rebuild(traj, a, b)
            }
            /// The desired (q, qd, qdd) at time t.
            fn target<'py>(
                &self,
                py: Python<'py>,
                t: f64,
            ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                sample_joint(py, lock(&self.traj)?.as_dyn(), t)
            }
        }
        controller_common!($py);
        loops_common!($py);
    };
}

joint_controller!(
    PyJointPd,
    "JointPd",
    JointPd,
    kp,
    kd,
    "Joint PD with gravity compensation: τ = kp (q_d − q) + kd (q̇_d − q̇) + g(q); kp in N·m/rad \
     (N/m), kd in N·m·s/rad (N·s/m). loops=\"closed\": τ_a = kp (q_d,a − q_a) + kd (q̇_d,a − \
     q̇_a) + Gᵀ g(q), which holds a closed-loop arm exactly at its set-point."
);
joint_controller!(
    PyJointImpedance,
    "JointImpedance",
    JointImpedance,
    stiffness,
    damping,
    "Joint impedance: τ = K (q_d − q) + D (q̇_d − q̇) + RNEA(q, q̇, q̈_d); K in N·m/rad (N/m), \
     D in N·m·s/rad (N·s/m). loops=\"closed\": the feed-forward is the closed inverse dynamics \
     M_a q̈_d,a + h_a."
);
joint_controller!(
    PyComputedTorque,
    "ComputedTorque",
    ComputedTorque,
    kp,
    kd,
    "Computed torque: τ = M(q)(q̈_d + kd ė + kp e) + C q̇ + g, e = q_d − q; kp in 1/s², kd in \
     1/s (critical damping at ω: kp = ω², kd = 2ω). loops=\"closed\": τ_a = M_a (q̈_d,a + kd ė_a \
     + kp e_a) + h_a by the closed inverse dynamics Gᵀ RNEA(q, G q̇_a, G q̈_a + c)."
);

// ------------------------------------------------------------------------------------------
// Cartesian impedance
// ------------------------------------------------------------------------------------------

#[derive(Clone)]
struct CartSpec {
    tool: ToolFrame,
    mode: TaskMode,
    traj: CartTraj,
    gains: CartesianImpedanceGains,
}

/// Cartesian impedance of a tool frame: target dynamics M_d ë + D_d ė + K_d e = F_ext in
/// world axes at the tool origin (e: position error in m, orientation error in rad).
/// stiffness K_d: 6 values (N/m ×3, N·m/rad ×3); damping D_d: 6 values or None (from
/// `damping_ratio` ζ); inertia M_d: 6 values (kg, kg·m²) or None (M_d = Λ, no force sensor
/// needed); `mode`: "pose" or "position"; optional null-space `posture` with per-joint
/// stiffness/damping.
///
/// `loops="closed"`: the same law on the actuated joints of a closed-loop model (the full
/// MTM, PSM, ECM), every term in actuated coordinates: J_a = J G, J̇_a q̇_a = J̇ q̇ + J c,
/// M_a = Gᵀ M G, h_a, Λ_a = (J_a M_a⁻¹ J_aᵀ)⁻¹, τ_a = J_aᵀ F + h_a plus the posture torque
/// projected by N_aᵀ. Each update closes the loops from the measured actuated joints; the
/// result is in model order with zero on the passive joints. The tool may be on any link, a
/// loop link included; posture and posture gains stay per joint in model order (passive
/// entries ignored). Raises ValueError if the loops do not close at q = 0.
#[pyclass(name = "CartesianImpedance", module = "ambf_force")]
pub struct PyCartesianImpedance {
    model: Arc<Model>,
    loops: Loops,
    coords: Vec<usize>,
    spec: Mutex<CartSpec>,
    inner: Mutex<Inner<Law<CartesianImpedance, CartesianImpedance<ClosedView>>>>,
}

fn opt_vec6(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vec6>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(vec6_of(o, name)?)),
        _ => Ok(None),
    }
}

fn vec6_or_scalar(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec6> {
    if let Ok(x) = obj.extract::<f64>() {
        check_scalar(name, x)?;
        return Ok(Vec6::repeat(x));
    }
    vec6_of(obj, name)
}

impl PyCartesianImpedance {
    fn build(
        model: &Arc<Model>,
        loops: Loops,
        spec: &CartSpec,
    ) -> PyResult<Law<CartesianImpedance, CartesianImpedance<ClosedView>>> {
        let (m, tool, mode, gains) = (model.clone(), spec.tool, spec.mode, spec.gains.clone());
        let traj = spec.traj.boxed();
        match loops {
            Loops::Cut => CartesianImpedance::new(m, tool, mode, traj, gains).map(Law::Cut),
            Loops::Closed => {
                CartesianImpedance::closed(m, tool, mode, traj, gains).map(Law::Closed)
            }
        }
        .map_err(ctl_err)
    }
    fn modify(&self, f: impl FnOnce(&mut CartSpec) -> PyResult<()>) -> PyResult<()> {
        let mut spec = lock(&self.spec)?.clone();
        f(&mut spec)?;
        let mut ctrl = Self::build(&self.model, self.loops, &spec)?;
        let mut g = lock(&self.inner)?;
        *ctrl.safety_mut() = g.ctrl.safety().clone();
        g.ctrl = ctrl;
        *lock(&self.spec)? = spec;
        Ok(())
    }
}

#[pymethods]
impl PyCartesianImpedance {
    #[new]
    #[pyo3(signature = (model, body, target, stiffness, *, point=None, mode="pose",
        damping=None, damping_ratio=1.0, inertia=None, compensate_coriolis=true,
        singularity_damping=1e-3, posture=None, posture_stiffness=None, posture_damping=None,
        loops="cut"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: PyRef<'_, PyModel>,
        body: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        stiffness: &Bound<'_, PyAny>,
        point: Option<&Bound<'_, PyAny>>,
        mode: &str,
        damping: Option<&Bound<'_, PyAny>>,
        damping_ratio: f64,
        inertia: Option<&Bound<'_, PyAny>>,
        compensate_coriolis: bool,
        singularity_damping: f64,
        posture: Option<&Bound<'_, PyAny>>,
        posture_stiffness: Option<&Bound<'_, PyAny>>,
        posture_damping: Option<&Bound<'_, PyAny>>,
        loops: &str,
    ) -> PyResult<Self> {
        let m = model.model.clone();
        let loops = Loops::parse(loops)?;
        let (link, placement) = resolve_frame(&m, body, point)?;
        let mode = match mode {
            "pose" => TaskMode::Pose,
            "position" => TaskMode::Position,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "mode must be 'pose' or 'position', got {mode:?}"
                )))
            }
        };
        let mut gains = CartesianImpedanceGains::new(&m, vec6_or_scalar(stiffness, "stiffness")?);
        gains.damping = opt_vec6(damping, "damping")?;
        gains.damping_ratio = damping_ratio;
        gains.inertia = opt_vec6(inertia, "inertia")?;
        gains.compensate_coriolis = compensate_coriolis;
        check_scalar("singularity_damping", singularity_damping)?;
        gains.singularity_damping = singularity_damping;
        if let Some(p) = posture.filter(|p| !p.is_none()) {
            gains.posture = Some(vec_of(p, "posture", m.nv, true)?);
        }
        if let Some(p) = posture_stiffness.filter(|p| !p.is_none()) {
            gains.posture_stiffness = gains_of(&m, p, "posture_stiffness")?;
        }
        if let Some(p) = posture_damping.filter(|p| !p.is_none()) {
            gains.posture_damping = gains_of(&m, p, "posture_damping")?;
        }
        let spec = CartSpec {
            tool: ToolFrame { link, placement },
            mode,
            traj: cart_traj_of(target)?,
            gains,
        };
        let ctrl = Self::build(&m, loops, &spec)?;
        Ok(Self {
            inner: Mutex::new(Inner {
                ctrl,
                io: Io::new(m.nv),
            }),
            coords: loops.coordinates(&m),
            loops,
            spec: Mutex::new(spec),
            model: m,
        })
    }

    /// K_d (6: N/m ×3, N·m/rad ×3).
    #[getter]
    fn get_stiffness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, lock(&self.spec)?.gains.stiffness.as_slice())
    }
    #[setter]
    fn set_stiffness(&self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let k = vec6_or_scalar(v, "stiffness")?;
        self.modify(|s| {
            s.gains.stiffness = k;
            Ok(())
        })
    }
    /// D_d (6: N·s/m ×3, N·m·s/rad ×3) or None (from damping_ratio).
    #[getter]
    fn get_damping<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let d = lock(&self.spec)?.gains.damping;
        d.map(|d| out_vec(py, None, d.as_slice())).transpose()
    }
    #[setter]
    fn set_damping(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let d = opt_vec6(v, "damping")?;
        self.modify(|s| {
            s.gains.damping = d;
            Ok(())
        })
    }
    #[getter]
    fn get_damping_ratio(&self) -> PyResult<f64> {
        Ok(lock(&self.spec)?.gains.damping_ratio)
    }
    #[setter]
    fn set_damping_ratio(&self, z: f64) -> PyResult<()> {
        self.modify(|s| {
            s.gains.damping_ratio = z;
            Ok(())
        })
    }
    /// M_d (6: kg ×3, kg·m² ×3) or None (M_d = Λ).
    #[getter]
    fn get_inertia<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let d = lock(&self.spec)?.gains.inertia;
        d.map(|d| out_vec(py, None, d.as_slice())).transpose()
    }
    #[setter]
    fn set_inertia(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let d = opt_vec6(v, "inertia")?;
        self.modify(|s| {
            s.gains.inertia = d;
            Ok(())
        })
    }
    /// Null-space posture (model order) or None.
    #[getter]
    fn get_posture<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let p = lock(&self.spec)?.gains.posture.clone();
        p.map(|p| out_vec(py, None, &p)).transpose()
    }
    #[setter]
    fn set_posture(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let n = self.model.nv;
        let p = match v {
            Some(v) if !v.is_none() => Some(vec_of(v, "posture", n, true)?),
            _ => None,
        };
        self.modify(|s| {
            s.gains.posture = p;
            Ok(())
        })
    }
    /// Sets the null-space posture gains (per joint arrays or scalars).
    fn set_posture_gains(
        &self,
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let k = gains_of(&self.model, stiffness, "posture_stiffness")?;
        let d = gains_of(&self.model, damping, "posture_damping")?;
        self.modify(|s| {
            s.gains.posture_stiffness = k;
            s.gains.posture_damping = d;
            Ok(())
        })
    }
    /// Replaces the target: a CartesianHold, CartesianLine, MinimumJerk or a 4×4 pose.
    fn set_target(&self, target: &Bound<'_, PyAny>) -> PyResult<()> {
        let tr = cart_traj_of(target)?;
        self.modify(|s| {
            s.traj = tr;
            Ok(())
        })
    }
    /// The desired (pose 4×4, velocity 6, acceleration 6) at time t (world axes).
    fn target<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let tr = lock(&self.spec)?.traj;
        sample_cart(py, tr.as_dyn(), t)
    }
    /// The tool frame: (link index, 4×4 placement in the link frame).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> PyResult<(usize, Bound<'py, PyUntypedArray>)> {
        let t = lock(&self.spec)?.tool;
        Ok((t.link, out_se3(py, &t.placement)?))
    }
    /// The task wrench F (6) commanded in the last update (world axes, tool origin).
    #[getter]
    fn last_force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        let g = lock(&self.inner)?;
        out_vec(py, None, on_law!(&g.ctrl, c => c.last_force).as_slice())
    }
    /// The pose error e = x − x_0 (6: m, rad) of the last update.
    #[getter]
    fn last_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        let g = lock(&self.inner)?;
        out_vec(py, None, on_law!(&g.ctrl, c => c.last_error).as_slice())
    }
}
controller_common!(PyCartesianImpedance);
loops_common!(PyCartesianImpedance);

// ------------------------------------------------------------------------------------------
// Inverse kinematics
// ------------------------------------------------------------------------------------------

/// Inverse kinematics of a frame by damped least squares within the joint limits. Returns a
/// dict {q, converged, iterations, position_error (m), orientation_error (rad)}.
#[pyfunction]
#[pyo3(signature = (model, body, target, q0, *, point=None, mode="pose", max_iterations=500,
    tolerance=1e-9, posture=None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_ik<'py>(
    py: Python<'py>,
    model: PyRef<'py, PyModel>,
    body: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    q0: &Bound<'py, PyAny>,
    point: Option<&Bound<'py, PyAny>>,
    mode: &str,
    max_iterations: usize,
    tolerance: f64,
    posture: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model.model.clone();
    let (link, placement) = resolve_frame(&m, body, point)?;
    let target: Se3 = se3_of(target, "target")?;
    let q0 = vec_of(q0, "q0", m.nv, true)?;
    let mode = match mode {
        "pose" => ambf_control::IkMode::Pose,
        "position" => ambf_control::IkMode::Position,
        _ => {
            return Err(PyValueError::new_err(format!(
                "mode must be 'pose' or 'position', got {mode:?}"
            )))
        }
    };
    check_scalar("tolerance", tolerance)?;
    let opts = ambf_control::IkOptions {
        max_iterations,
        tolerance,
        posture: match posture {
            Some(p) if !p.is_none() => Some(vec_of(p, "posture", m.nv, true)?),
            _ => None,
        },
        ..Default::default()
    };
    let mut data = ambf_algorithms::Data::new(&m);
    let r = ambf_control::solve_ik(
        &m,
        &mut data,
        ToolFrame { link, placement },
        &target,
        mode,
        &q0,
        &opts,
    )
    .map_err(PyValueError::new_err)?;
    let d = PyDict::new(py);
    d.set_item("q", out_vec(py, None, &r.q)?)?;
    d.set_item("converged", r.converged)?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("position_error", r.position_error)?;
    d.set_item("orientation_error", r.orientation_error)?;
    Ok(d)
}
