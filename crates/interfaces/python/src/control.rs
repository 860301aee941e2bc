//! Controllers and trajectories: `update(q, qd, t, wrench=None) -> tau` objects over the
//! controllers of `ambf-control`, each with its own workspace.
//!
//! A controller keeps what it was built from (trajectory, gains); setting a gain or a target
//! rebuilds the Rust controller, which re-validates everything (not a per-step operation).
use crate::convert::{check_scalar, out_se3, out_vec, read_vec, se3_of, vec3_of, vec6_of, vec_of};
use crate::model::{resolve_frame, PyModel};
use ambf_control::trajectory::{
    CartesianHold, CartesianLine, CartesianTrajectory, JointHold, JointQuintic, JointTrajectory,
    MinimumJerk,
};
use ambf_control::{
    CartesianImpedance, CartesianImpedanceGains, ClosedGravityCompensation, ComputedTorque,
    ControlError, ControlStatus, Controller, Friction, GravityCompensation, JointImpedance,
    JointPd, RobotState, SafeReason, Safety, TaskMode, ToolFrame,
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
                out_vec(py, None, &g.ctrl.safety.effort_limit)
            }
            #[setter]
            fn set_effort_limit(&self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let mut g = lock(&self.inner)?;
                let g = &mut *g;
                set_effort_limit(&self.model, &mut g.ctrl.safety, v)
            }
            /// How far (rad or m) beyond a joint limit the state may be before the safe
            /// output replaces the control law.
            #[getter]
            fn get_limit_margin(&self) -> PyResult<f64> {
                Ok(lock(&self.inner)?.ctrl.safety.limit_margin)
            }
            #[setter]
            fn set_limit_margin(&self, m: f64) -> PyResult<()> {
                set_margin(&mut lock(&self.inner)?.ctrl.safety, m)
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

// ------------------------------------------------------------------------------------------
// Gravity compensation
// ------------------------------------------------------------------------------------------

/// τ = g(q) (q̇ = 0 in the model), plus an optional friction feed-forward
/// `viscous·q̇ + coulomb·tanh(q̇/epsilon)` per joint.
#[pyclass(name = "GravityCompensation", module = "ambf_force")]
pub struct PyGravityCompensation {
    model: Arc<Model>,
    inner: Mutex<Inner<GravityCompensation>>,
}

#[pymethods]
impl PyGravityCompensation {
    #[new]
    #[pyo3(signature = (model, viscous=None, coulomb=None, epsilon=0.01))]
    fn new(
        model: PyRef<'_, PyModel>,
        viscous: Option<&Bound<'_, PyAny>>,
        coulomb: Option<&Bound<'_, PyAny>>,
        epsilon: f64,
    ) -> PyResult<Self> {
        let m = model.model.clone();
        let mut ctrl = GravityCompensation::new(m.clone());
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
            ctrl = ctrl.with_friction(friction).map_err(ctl_err)?;
        }
        Ok(Self {
            inner: Mutex::new(Inner {
                ctrl,
                io: Io::new(m.nv),
            }),
            model: m,
        })
    }
}
controller_common!(PyGravityCompensation);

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
    ($py:ident, $pyname:literal, $rust:ty, $g1:ident, $g2:ident, $doc:literal) => {
        #[doc = $doc]
        #[pyclass(name = $pyname, module = "ambf_force")]
        pub struct $py {
            model: Arc<Model>,
            traj: Mutex<JointTraj>,
            inner: Mutex<Inner<$rust>>,
        }

        impl $py {
            fn rebuild(&self, traj: JointTraj, g1: Vec<f64>, g2: Vec<f64>) -> PyResult<()> {
                let mut ctrl =
                    <$rust>::new(self.model.clone(), traj.boxed(), g1, g2).map_err(ctl_err)?;
                let mut g = lock(&self.inner)?;
                ctrl.safety = g.ctrl.safety.clone();
                g.ctrl = ctrl;
                *lock(&self.traj)? = traj;
                Ok(())
            }
        }

        #[pymethods]
        impl $py {
            /// `target`: a JointHold, a JointQuintic or a posture array (held); gains per
            /// joint (array of nv) or one scalar for all.
            #[new]
            fn new(
                model: PyRef<'_, PyModel>,
                target: &Bound<'_, PyAny>,
                $g1: &Bound<'_, PyAny>,
                $g2: &Bound<'_, PyAny>,
            ) -> PyResult<Self> {
                let m = model.model.clone();
                let traj = joint_traj_of(target, m.nv)?;
                let ctrl = <$rust>::new(
                    m.clone(),
                    traj.boxed(),
                    gains_of(&m, $g1, stringify!($g1))?,
                    gains_of(&m, $g2, stringify!($g2))?,
                )
                .map_err(ctl_err)?;
                Ok(Self {
                    inner: Mutex::new(Inner {
                        ctrl,
                        io: Io::new(m.nv),
                    }),
                    traj: Mutex::new(traj),
                    model: m,
                })
            }
            #[getter]
            fn $g1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &lock(&self.inner)?.ctrl.$g1)
            }
            #[getter]
            fn $g2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &lock(&self.inner)?.ctrl.$g2)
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
                let (a, b) = {
                    let g = lock(&self.inner)?;
                    (g.ctrl.$g1.clone(), g.ctrl.$g2.clone())
                };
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
    };
}

joint_controller!(
    PyJointPd,
    "JointPd",
    JointPd,
    kp,
    kd,
    "Joint PD with gravity compensation: τ = kp (q_d − q) + kd (q̇_d − q̇) + g(q); kp in N·m/rad \
     (N/m), kd in N·m·s/rad (N·s/m)."
);
joint_controller!(
    PyJointImpedance,
    "JointImpedance",
    JointImpedance,
    stiffness,
    damping,
    "Joint impedance: τ = K (q_d − q) + D (q̇_d − q̇) + RNEA(q, q̇, q̈_d)."
);
joint_controller!(
    PyComputedTorque,
    "ComputedTorque",
    ComputedTorque,
    kp,
    kd,
    "Computed torque: τ = M(q)(q̈_d + kd ė + kp e) + C q̇ + g, e = q_d − q; kp in 1/s², kd in \
     1/s (critical damping at ω: kp = ω², kd = 2ω)."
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
#[pyclass(name = "CartesianImpedance", module = "ambf_force")]
pub struct PyCartesianImpedance {
    model: Arc<Model>,
    spec: Mutex<CartSpec>,
    inner: Mutex<Inner<CartesianImpedance>>,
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
    fn build(model: &Arc<Model>, spec: &CartSpec) -> PyResult<CartesianImpedance> {
        CartesianImpedance::new(
            model.clone(),
            spec.tool,
            spec.mode,
            spec.traj.boxed(),
            spec.gains.clone(),
        )
        .map_err(ctl_err)
    }
    fn modify(&self, f: impl FnOnce(&mut CartSpec) -> PyResult<()>) -> PyResult<()> {
        let mut spec = lock(&self.spec)?.clone();
        f(&mut spec)?;
        let mut ctrl = Self::build(&self.model, &spec)?;
        let mut g = lock(&self.inner)?;
        ctrl.safety = g.ctrl.safety.clone();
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
        singularity_damping=1e-3, posture=None, posture_stiffness=None, posture_damping=None))]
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
    ) -> PyResult<Self> {
        let m = model.model.clone();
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
        let ctrl = Self::build(&m, &spec)?;
        Ok(Self {
            inner: Mutex::new(Inner {
                ctrl,
                io: Io::new(m.nv),
            }),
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
        out_vec(py, None, lock(&self.inner)?.ctrl.last_force.as_slice())
    }
    /// The pose error e = x − x_0 (6: m, rad) of the last update.
    #[getter]
    fn last_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, lock(&self.inner)?.ctrl.last_error.as_slice())
    }
}
controller_common!(PyCartesianImpedance);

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
