//! The trajectory classes, and the conversion of a Python target into an
//! `ambf_control::trajectory::Reference`.
use crate::convert::{check_scalar, out_se3, out_vec, se3_of, vec3_of, vec_of};
use ambf_control::trajectory::{
    CartesianHold, CartesianLine, CartesianTrajectory, JointHold, JointQuintic, JointTrajectory,
    MinimumJerk, Reference,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

fn positive(name: &str, x: f64) -> PyResult<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be positive and finite, got {x}"
        )))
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
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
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
        positive("duration", duration)?;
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
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
        sample_joint(py, &self.inner, t)
    }
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }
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
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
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
        positive("speed", speed)?;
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
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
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
        positive("duration", duration)?;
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
    fn sample<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyTuple>> {
        sample_cart(py, &self.inner, t)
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
) -> PyResult<Bound<'py, PyTuple>> {
    check_scalar("t", t)?;
    let n = tr.dim();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    tr.sample(t, &mut q, &mut qd, &mut qdd);
    PyTuple::new(
        py,
        [
            out_vec(py, None, &q)?,
            out_vec(py, None, &qd)?,
            out_vec(py, None, &qdd)?,
        ],
    )
}

fn sample_cart<'py>(
    py: Python<'py>,
    tr: &dyn CartesianTrajectory,
    t: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    check_scalar("t", t)?;
    let s = tr.sample(t);
    PyTuple::new(
        py,
        [
            out_se3(py, &s.pose)?,
            out_vec(py, None, s.vel.to_vec6().as_slice())?,
            out_vec(py, None, s.acc.to_vec6().as_slice())?,
        ],
    )
}

/// The desired motion of `reference` at time t: (q, qd, qdd) for a joint reference, (pose,
/// velocity, acceleration) for a Cartesian one.
pub(crate) fn sample<'py>(
    py: Python<'py>,
    reference: &Reference,
    t: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    match (reference.joint(), reference.cartesian()) {
        (Some(j), _) => sample_joint(py, j.as_ref(), t),
        (None, Some(c)) => sample_cart(py, c.as_ref(), t),
        (None, None) => Err(PyValueError::new_err("the controller has no reference")),
    }
}

/// A joint target: a JointHold / JointQuintic, or a posture array (held), of `n` joints.
pub(crate) fn joint_reference_of(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Reference> {
    let r = if let Ok(h) = obj.cast::<PyJointHold>() {
        Reference::JointHold(h.borrow().inner.clone())
    } else if let Ok(h) = obj.cast::<PyJointQuintic>() {
        Reference::JointQuintic(h.borrow().inner.clone())
    } else {
        Reference::JointHold(JointHold {
            q: vec_of(obj, "target", n, true)?,
        })
    };
    let dim = r.joint().map_or(0, |j| j.dim());
    if dim != n {
        return Err(PyValueError::new_err(format!(
            "the target trajectory has {dim} joints, the model has {n}"
        )));
    }
    Ok(r)
}

/// A Cartesian target: a CartesianHold, CartesianLine, MinimumJerk or a 4×4 pose (held).
pub(crate) fn cartesian_reference_of(obj: &Bound<'_, PyAny>) -> PyResult<Reference> {
    if let Ok(h) = obj.cast::<PyCartesianHold>() {
        Ok(Reference::CartesianHold(h.borrow().inner))
    } else if let Ok(h) = obj.cast::<PyCartesianLine>() {
        Ok(Reference::Line(h.borrow().inner))
    } else if let Ok(h) = obj.cast::<PyMinimumJerk>() {
        Ok(Reference::MinimumJerk(h.borrow().inner))
    } else {
        Ok(Reference::CartesianHold(CartesianHold {
            pose: se3_of(obj, "target").map_err(|e| {
                PyTypeError::new_err(format!(
                    "target must be a CartesianHold, CartesianLine, MinimumJerk or a 4x4 pose: {e}"
                ))
            })?,
        }))
    }
}
