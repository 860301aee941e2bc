//! Inverse kinematics of a frame.
use crate::convert::{check_scalar, out_vec, se3_of, vec_of};
use crate::model::{resolve_frame, PyModel};
use ambf_control::ToolFrame;
use ambf_spatial::Se3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
    let mode: ambf_control::IkMode = mode.parse().map_err(PyValueError::new_err)?;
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
