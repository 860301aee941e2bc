//! What every controller class shares: the law as a value (spec, reference, loop
//! treatment), the running controller built from it by `ControllerSpec::build`, the update
//! path, and the accessors of the safety layer and of the joints that receive efforts.
use crate::convert::{check_scalar, out_vec, read_vec, vec6_of, vec_of};
use ambf_control::trajectory::Reference;
use ambf_control::{ControlError, ControlStatus, Controller, ControllerSpec, Loops, RobotState};
use ambf_model::Model;
use ambf_spatial::Force;
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex, MutexGuard};

pub(crate) fn ctl_err(e: ControlError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub(crate) fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock()
        .map_err(|_| PyRuntimeError::new_err("controller state poisoned by an earlier error"))
}

/// Per-joint values: an array of nv, or one scalar for all.
pub(crate) fn gains_of(model: &Model, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(x) = obj.extract::<f64>() {
        check_scalar(name, x)?;
        return Ok(vec![x; model.nv]);
    }
    vec_of(obj, name, model.nv, true)
}

/// A controller: the law as a value and the controller built from it, with the buffers and
/// the status of the last update.
pub(crate) struct Law {
    pub model: Arc<Model>,
    pub loops: Loops,
    pub spec: ControllerSpec,
    pub reference: Reference,
    pub ctrl: Box<dyn Controller>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    status: ControlStatus,
}

impl Law {
    /// Builds the law (the library's one builder; errors become ValueError).
    pub fn new(
        model: Arc<Model>,
        loops: Loops,
        spec: ControllerSpec,
        reference: Reference,
    ) -> PyResult<Self> {
        let ctrl = spec
            .build(Arc::clone(&model), loops, &reference, None)
            .map_err(ctl_err)?;
        Ok(Self::with_controller(model, loops, spec, reference, ctrl))
    }

    /// Wraps a controller built otherwise (its spec and reference describe it).
    pub fn with_controller(
        model: Arc<Model>,
        loops: Loops,
        spec: ControllerSpec,
        reference: Reference,
        ctrl: Box<dyn Controller>,
    ) -> Self {
        let n = model.nv;
        Self {
            model,
            loops,
            spec,
            reference,
            ctrl,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            status: ControlStatus::default(),
        }
    }

    /// Changes the spec or the reference and rebuilds the controller with the same safety
    /// layer; on an error nothing changes.
    pub fn modify(
        &mut self,
        f: impl FnOnce(&mut ControllerSpec, &mut Reference) -> PyResult<()>,
    ) -> PyResult<()> {
        let (mut spec, mut reference) = (self.spec.clone(), self.reference.clone());
        f(&mut spec, &mut reference)?;
        let ctrl = spec
            .build(
                Arc::clone(&self.model),
                self.loops,
                &reference,
                Some(self.ctrl.safety()),
            )
            .map_err(ctl_err)?;
        (self.spec, self.reference, self.ctrl) = (spec, reference, ctrl);
        Ok(())
    }

    /// One update. Non-finite q / qd are passed on: the safety layer answers them with its
    /// safe output (flagged in `status`) — a control loop must not stop on one bad sample.
    pub fn update<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        t: f64,
        wrench: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        read_vec(q, "q", &mut self.q, false)?;
        read_vec(qd, "qd", &mut self.qd, false)?;
        check_scalar("t", t)?;
        let wrench_ext = match wrench {
            Some(w) if !w.is_none() => Some(Force::from_vec6(&vec6_of(w, "wrench")?)),
            _ => None,
        };
        let state = RobotState {
            t,
            q: &self.q,
            qd: &self.qd,
            wrench_ext,
        };
        self.status = self.ctrl.update(&state, &mut self.tau).map_err(ctl_err)?;
        out_vec(py, out, &self.tau)
    }

    /// The status of the last update as a dict.
    pub fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let joint = match self.status.safe {
            Some(ambf_control::SafeReason::OutsideJointLimits { joint }) => Some(joint),
            _ => None,
        };
        d.set_item("safe", self.status.safe.map(|r| r.name()))?;
        d.set_item("joint", joint)?;
        d.set_item("saturated", self.status.saturated)?;
        Ok(d)
    }

    /// Sets the effort limits: an array of nv or a scalar for every joint.
    pub fn set_effort_limit(&mut self, obj: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = if let Ok(x) = obj.extract::<f64>() {
            vec![x; self.model.nv]
        } else {
            vec_of(obj, "effort_limit", self.model.nv, false)?
        };
        self.ctrl
            .safety_mut()
            .set_effort_limits(&v)
            .map_err(ctl_err)
    }

    /// The names of the joints that receive efforts.
    pub fn actuated_names(&self) -> Vec<String> {
        self.ctrl
            .coordinates()
            .iter()
            .map(|&k| self.model.joints[k + 1].name.clone())
            .collect()
    }
}

/// The methods every controller class has: update, status, effort_limit, limit_margin,
/// name (its field `inner: Mutex<Law>`).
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
            ) -> PyResult<Bound<'py, numpy::PyUntypedArray>> {
                $crate::control::law::lock(&self.inner)?.update(py, q, qd, t, wrench, out)
            }
            /// What happened in the last update: {"safe": None | "non_finite_state" |
            /// "outside_joint_limits" | "non_finite_output", "joint": index or None,
            /// "saturated": bool}.
            #[getter]
            fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
                $crate::control::law::lock(&self.inner)?.status(py)
            }
            /// Per-joint effort limits |τ_i| ≤ effort_limit[i] (N·m or N; inf = none). A
            /// scalar sets every joint.
            #[getter]
            fn get_effort_limit<'py>(
                &self,
                py: Python<'py>,
            ) -> PyResult<Bound<'py, numpy::PyUntypedArray>> {
                let g = $crate::control::law::lock(&self.inner)?;
                $crate::convert::out_vec(py, None, &g.ctrl.safety().effort_limit)
            }
            #[setter]
            fn set_effort_limit(&self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                $crate::control::law::lock(&self.inner)?.set_effort_limit(v)
            }
            /// How far (rad or m) beyond a joint limit the state may be before the safe
            /// output replaces the control law.
            #[getter]
            fn get_limit_margin(&self) -> PyResult<f64> {
                Ok($crate::control::law::lock(&self.inner)?
                    .ctrl
                    .safety()
                    .limit_margin)
            }
            #[setter]
            fn set_limit_margin(&self, m: f64) -> PyResult<()> {
                $crate::control::law::lock(&self.inner)?
                    .ctrl
                    .safety_mut()
                    .set_limit_margin(m)
                    .map_err($crate::control::law::ctl_err)
            }
            #[getter]
            fn name(&self) -> PyResult<String> {
                Ok($crate::control::law::lock(&self.inner)?
                    .ctrl
                    .name()
                    .to_string())
            }
            /// Model-order indices of the joints that receive efforts (every joint with
            /// loops="cut").
            #[getter]
            fn actuated_indices(&self) -> PyResult<Vec<usize>> {
                Ok($crate::control::law::lock(&self.inner)?
                    .ctrl
                    .coordinates()
                    .to_vec())
            }
            /// Names of the joints that receive efforts.
            #[getter]
            fn actuated(&self) -> PyResult<Vec<String>> {
                Ok($crate::control::law::lock(&self.inner)?.actuated_names())
            }
        }
    };
}
pub(crate) use controller_common;

/// The `loops` getter of the classes with a `loops=` keyword.
macro_rules! loops_getter {
    ($ty:ty) => {
        #[pymethods]
        impl $ty {
            /// "cut" (the spanning tree: every joint driven) or "closed" (the actuated joints
            /// of the closed-loop mechanism, zero effort on the passive ones).
            #[getter]
            fn loops(&self) -> PyResult<&'static str> {
                Ok($crate::control::law::lock(&self.inner)?.loops.name())
            }
        }
    };
}
pub(crate) use loops_getter;
