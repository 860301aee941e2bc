//! `ambf_force.ClosedLoops`: the closed-loop (actuated-coordinate) algorithms of a model with
//! loop closures (the full MTM, PSM, ECM), over a private `Data` + `LoopData` workspace that
//! every method reuses (no allocation per call besides the returned arrays).
//!
//! Coordinates: `q` is always the full tree configuration (model order, length nv); the
//! actuated quantities (`qd_a`, `qdd_a`, `tau_a`, the results) have one entry per actuated
//! coordinate, in the order of `actuated`.
use crate::convert::{out_dmat, out_mat, out_vec, out_vec_fn, read_vec};
use crate::model::{dyn_err, PyModel};
use ambf_algorithms::{
    actuated_gravity, closed_forward_dynamics, closed_inverse_dynamics, closed_mass_matrix,
    closed_motion, constraint_rank, loop_constraints, solve_closure, velocity_map, ActuationMap,
    ClosureReport, Data, LoopData, LoopError,
};
use ambf_model::Model;
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyInt, PyString, PyTuple};
use std::sync::Arc;

fn loop_err(e: LoopError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Model-order indices of the `actuated` argument: None (the ADF's non-passive tree
/// joints), or a sequence of joint names and/or indices.
fn actuated_indices(model: &Model, actuated: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    let Some(obj) = actuated.filter(|a| !a.is_none()) else {
        return Ok(LoopData::new(model).actuated);
    };
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(PyTypeError::new_err(
            "actuated must be a sequence of joint names or indices (not a single string)",
        ));
    }
    let items = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "actuated must be a sequence of joint names or indices, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let n = model.nv;
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        let k = if let Ok(s) = item.cast::<PyString>() {
            let name = s.to_str()?;
            model.joint_index(name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "actuated: unknown joint {name:?}; the model's joints are: {}",
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ))
            })?
        } else if item.is_instance_of::<PyInt>() {
            let k: i64 = item.extract()?;
            if k < 0 || k as usize >= n {
                return Err(PyValueError::new_err(format!(
                    "actuated: joint index {k} is out of range 0..{n}"
                )));
            }
            k as usize
        } else {
            return Err(PyTypeError::new_err(format!(
                "actuated entries must be joint names (str) or indices (int), got {}",
                item.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            )));
        };
        if out.contains(&k) {
            return Err(PyValueError::new_err(format!(
                "actuated: joint {:?} is listed twice",
                model.joints[k + 1].name
            )));
        }
        out.push(k);
    }
    Ok(out)
}

/// The closed-loop view of a model: its loop closures as constraints on the tree
/// coordinates, with the actuated coordinates q_a (default: the ADF's non-passive tree
/// joints) independent and the passive ones q_p solved from them. Methods take the full tree
/// configuration `q` (model order, rad or m) — a closed one, from `close` — and actuated
/// velocities, accelerations and efforts (order of `actuated`). Units: SI.
#[pyclass(name = "ClosedLoops", module = "ambf_force")]
pub struct PyClosedLoops {
    model_obj: Py<PyModel>,
    model: Arc<Model>,
    data: Data,
    ld: LoopData,
    q: Vec<f64>,
    qa: Vec<f64>,
    xa: Vec<f64>,
    last: Option<(bool, ClosureReport)>,
}

impl PyClosedLoops {
    fn read_q(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(q, "q", &mut self.q, true)
    }
    fn read_a(&mut self, x: &Bound<'_, PyAny>, name: &str, second: bool) -> PyResult<()> {
        let buf = if second { &mut self.xa } else { &mut self.qa };
        read_vec(x, name, buf, true)
    }
    fn names(&self, idx: &[usize]) -> Vec<String> {
        idx.iter()
            .map(|&k| self.model.joints[k + 1].name.clone())
            .collect()
    }
}

#[pymethods]
impl PyClosedLoops {
    /// `actuated`: joint names or model-order indices of the independent coordinates
    /// (default: the ADF's non-passive tree joints). Every other (passive) coordinate must be
    /// constrained by a loop closure. A model without loops is allowed: with every joint
    /// actuated the methods reduce to the tree algorithms (G = identity, no constraint rows).
    #[new]
    #[pyo3(signature = (model, actuated=None))]
    fn new(model: &Bound<'_, PyModel>, actuated: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let m = model.borrow().model.clone();
        let idx = actuated_indices(&m, actuated)?;
        let ld = LoopData::with_constrained_actuation(&m, &idx).map_err(loop_err)?;
        let (n, na) = (m.nv, ld.actuated.len());
        Ok(Self {
            model_obj: model.clone().unbind(),
            data: Data::new(&m),
            model: m,
            ld,
            q: vec![0.0; n],
            qa: vec![0.0; na],
            xa: vec![0.0; na],
            last: None,
        })
    }

    /// The Model this view was built from.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<PyModel> {
        self.model_obj.clone_ref(py)
    }
    /// Number of tree coordinates (length of q).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }
    /// Number of actuated coordinates (length of qd_a, qdd_a, tau_a).
    #[getter]
    fn na(&self) -> usize {
        self.ld.actuated.len()
    }
    /// Actuated joints (names), in the order of every actuated array.
    #[getter]
    fn actuated(&self) -> Vec<String> {
        self.names(&self.ld.actuated)
    }
    /// Model-order indices of the actuated joints: `q[actuated_indices]` is q_a.
    #[getter]
    fn actuated_indices(&self) -> Vec<usize> {
        self.ld.actuated.clone()
    }
    /// Passive joints (names): solved by the closure, no effort.
    #[getter]
    fn passive(&self) -> Vec<String> {
        self.names(&self.ld.passive)
    }
    #[getter]
    fn passive_indices(&self) -> Vec<usize> {
        self.ld.passive.clone()
    }
    /// Names of the loop-closing joints.
    #[getter]
    fn loops(&self) -> Vec<String> {
        self.model.loops.iter().map(|l| l.name.clone()).collect()
    }
    /// (primary, secondary) number of constraint rows (see `constraints`).
    #[getter]
    fn rows(&self) -> (usize, usize) {
        self.ld.rows()
    }
    /// The outcome of the last `close`: {"converged", "iterations", "pivot_residual" (m),
    /// "secondary_residual" (m or rad; NaN when not converged)}, or None before any.
    #[getter]
    fn last_report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some((ok, r)) = self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("converged", ok)?;
        d.set_item("iterations", r.iterations)?;
        d.set_item("pivot_residual", r.pivot_residual)?;
        d.set_item("secondary_residual", r.secondary_residual)?;
        Ok(Some(d))
    }

    /// Closes the loops: returns q with the actuated entries kept and the passive ones solved
    /// (the given passive values are Newton's starting guess) until the pivot residual is
    /// below `tol` (m). Raises ValueError when it cannot close within `max_iter` iterations
    /// (start too far, or the actuated pose is outside the mechanism's workspace);
    /// `last_report` then says how far it got.
    #[pyo3(signature = (q, tol=1e-12, max_iter=50, *, out=None))]
    fn close<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tol: f64,
        max_iter: usize,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(PyValueError::new_err(format!(
                "tol must be positive and finite, got {tol}"
            )));
        }
        self.read_q(q)?;
        match solve_closure(
            &self.model,
            &mut self.data,
            &mut self.ld,
            &mut self.q,
            tol,
            max_iter,
        ) {
            Ok(r) => {
                self.last = Some((true, r));
                out_vec(py, out, &self.q)
            }
            Err(e) => {
                if let LoopError::NotClosed {
                    iterations,
                    pivot_residual,
                } = e
                {
                    self.last = Some((
                        false,
                        ClosureReport {
                            iterations,
                            pivot_residual,
                            secondary_residual: f64::NAN,
                        },
                    ));
                }
                Err(PyValueError::new_err(format!("close(q): {e}")))
            }
        }
    }

    /// Largest primary (pivot) residual of the closures at q (m): ~0 at a closed q.
    fn residual(&mut self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.read_q(q)?;
        loop_constraints(&self.model, &mut self.data, &mut self.ld, &self.q).map_err(dyn_err)?;
        Ok(self.ld.phi_pos.iter().fold(0.0, |m, x| m.max(x.abs())))
    }

    /// The closure constraints at q: (φ, K) with φ (m₁ + m₂,) the residuals (m or rad) and
    /// K = ∂φ/∂q (m₁ + m₂, nv); the first m₁ = `rows[0]` rows are the primary ones (pivot
    /// coincidence across each joint axis, world-frame distances), the rest secondary (axis
    /// alignment, p2p pivots; enforced in the primary rows' null space).
    fn constraints<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.read_q(q)?;
        loop_constraints(&self.model, &mut self.data, &mut self.ld, &self.q).map_err(dyn_err)?;
        let ld = &self.ld;
        let (m1, m2) = ld.rows();
        let phi = out_vec_fn(py, None, m1 + m2, |r| {
            if r < m1 {
                ld.phi_pos[r]
            } else {
                ld.phi_rot[r - m1]
            }
        })?;
        let k = out_mat(py, None, m1 + m2, self.model.nv, |r, c| {
            if r < m1 {
                ld.k_pos[(r, c)]
            } else {
                ld.k_rot[(r - m1, c)]
            }
        })?;
        PyTuple::new(py, [phi, k])
    }

    /// The number of independent constraints the closure enforces at q; the mechanism has
    /// nv − rank degrees of freedom (= na for a proper choice of actuated joints).
    fn rank(&mut self, q: &Bound<'_, PyAny>) -> PyResult<usize> {
        self.read_q(q)?;
        constraint_rank(&self.model, &mut self.data, &mut self.ld, &self.q).map_err(dyn_err)
    }

    /// The velocity map G (nv × na): q̇ = G q̇_a keeps the loops closed (K G = 0 on the
    /// primary rows); rows in model order, identity on the actuated rows. Dimensionless
    /// (rad/rad, m/rad, …).
    #[pyo3(signature = (q, *, out=None))]
    fn velocity_map<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let g =
            velocity_map(&self.model, &mut self.data, &mut self.ld, &self.q).map_err(dyn_err)?;
        out_dmat(py, out, g)
    }

    /// Actuated gravity torques u_g = Gᵀ g(q) (na; N·m or N): the actuated efforts that hold
    /// the whole closed mechanism still at q (= ∂V/∂q_a along the loops).
    #[pyo3(signature = (q, *, out=None))]
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let g = actuated_gravity(&self.model, &mut self.data, &mut self.ld, &self.q)
            .map_err(dyn_err)?;
        out_vec(py, out, g.as_slice())
    }

    /// The actuated effort commands u_a whose actuated generalized forces are τ_a
    /// (Gᵀ B(q) S_a u_a = τ_a; na; N·m or N): what to send AMBF so that the closed mechanism
    /// receives τ_a (e.g. τ_a = gravity(q)), AMBF's sliders pushing at their bodies' centres
    /// of mass. τ_a itself where every effort is its joint's generalized force.
    #[pyo3(signature = (q, tau_a, *, out=None))]
    fn commands_for<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tau_a: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_a(tau_a, "tau_a", true)?;
        let mut map = ActuationMap::at(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        velocity_map(&self.model, &mut self.data, &mut self.ld, &self.q).map_err(dyn_err)?;
        let mut u = vec![0.0; self.ld.actuated.len()];
        map.solve_closed(&self.ld.g_map, &self.ld.actuated, &self.xa, &mut u)
            .map_err(dyn_err)?;
        out_vec(py, out, &u)
    }

    /// Inertia in actuated coordinates M_a = Gᵀ M(q) G (na × na, symmetric positive
    /// definite; kg·m², kg·m or kg).
    #[pyo3(signature = (q, *, out=None))]
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let m = closed_mass_matrix(&self.model, &mut self.data, &mut self.ld, &self.q)
            .map_err(dyn_err)?;
        out_dmat(py, out, m)
    }

    /// The closed motion at q with actuated velocities qd_a (rad/s or m/s): (qd, c), the tree
    /// velocities qd = G qd_a (nv) and the acceleration offset c (nv) with
    /// q̈ = G q̈_a + c (c: rad/s² or m/s², zero on the actuated rows).
    fn motion<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd_a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.read_q(q)?;
        self.read_a(qd_a, "qd_a", false)?;
        let (qd, c) = closed_motion(&self.model, &mut self.data, &mut self.ld, &self.q, &self.qa)
            .map_err(dyn_err)?;
        PyTuple::new(
            py,
            [
                out_vec(py, None, qd.as_slice())?,
                out_vec(py, None, c.as_slice())?,
            ],
        )
    }

    /// Inverse dynamics in actuated coordinates: the actuated efforts τ_a (na; N·m or N) that
    /// produce the closed motion (qd_a, qdd_a) with the loops in equilibrium,
    /// τ_a = Gᵀ RNEA(q, G qd_a, G qdd_a + c).
    #[pyo3(signature = (q, qd_a, qdd_a, *, out=None))]
    fn inverse_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd_a: &Bound<'py, PyAny>,
        qdd_a: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_a(qd_a, "qd_a", false)?;
        self.read_a(qdd_a, "qdd_a", true)?;
        let tau = closed_inverse_dynamics(
            &self.model,
            &mut self.data,
            &mut self.ld,
            &self.q,
            &self.qa,
            &self.xa,
        )
        .map_err(dyn_err)?;
        out_vec(py, out, tau.as_slice())
    }

    /// Forward dynamics in actuated coordinates: q̈_a = M_a⁻¹ (τ_a − Gᵀ RNEA(q, G qd_a, c))
    /// (na; rad/s² or m/s²) for actuated efforts tau_a (N·m or N).
    #[pyo3(signature = (q, qd_a, tau_a, *, out=None))]
    fn forward_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd_a: &Bound<'py, PyAny>,
        tau_a: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_a(qd_a, "qd_a", false)?;
        self.read_a(tau_a, "tau_a", true)?;
        let qdd = closed_forward_dynamics(
            &self.model,
            &mut self.data,
            &mut self.ld,
            &self.q,
            &self.qa,
            &self.xa,
        )
        .map_err(dyn_err)?;
        out_vec(py, out, qdd.as_slice())
    }

    /// The actuated entries (na) of a model-order array x (nv): x[actuated_indices].
    #[pyo3(signature = (x, *, out=None))]
    #[allow(clippy::wrong_self_convention)]
    fn to_actuated<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        read_vec(x, "x", &mut self.q, false)?;
        let (q, idx) = (&self.q, &self.ld.actuated);
        out_vec_fn(py, out, idx.len(), |c| q[idx[c]])
    }

    /// A model-order array (nv) from an actuated one (na): the passive entries get `fill`
    /// (e.g. tau for `Simulator.step` from tau_a).
    #[pyo3(signature = (x_a, fill=0.0, *, out=None))]
    #[allow(clippy::wrong_self_convention)]
    fn from_actuated<'py>(
        &mut self,
        py: Python<'py>,
        x_a: &Bound<'py, PyAny>,
        fill: f64,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        read_vec(x_a, "x_a", &mut self.qa, false)?;
        self.q.fill(fill);
        for (c, &k) in self.ld.actuated.iter().enumerate() {
            self.q[k] = self.qa[c];
        }
        out_vec(py, out, &self.q)
    }

    fn __repr__(&self) -> String {
        format!(
            "<ambf_force.ClosedLoops {:?}: {} loops, {} actuated of {} joints>",
            self.model.source.display().to_string(),
            self.model.loops.len(),
            self.ld.actuated.len(),
            self.model.nv
        )
    }
}
