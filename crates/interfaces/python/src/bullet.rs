//! `ambf_force.BulletPlant`: AMBF's own step restated (docs/stepping.md §9), driven as AMBF is
//! in lock-step.
use crate::convert::{out_vec, read_vec};
use crate::model::PyModel;
use ambf_simulation::{BulletPlant, Plant};
use numpy::PyUntypedArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The model's robot file as AMBF 2.0's Bullet world holds it (a rigid body per ADF body, a
/// constraint per joint, Bullet's sequential-impulse solver with `solver_iterations`
/// iterations: AMBF's default 10), stepped at 1 ms as AMBF steps it and driven as AMBF is in
/// lock-step: `step(tau)` sends joint efforts (model order; zero on passive joints) that act
/// from the next step, `q` and `qd` are what AMBF publishes (float32; `qd` its backward
/// difference). It starts at the file's pose, at rest, as after AMBF's reset.
#[pyclass(name = "BulletPlant", module = "ambf_force")]
pub struct PyBulletPlant {
    plant: BulletPlant,
    tau: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    t: f64,
}

impl PyBulletPlant {
    fn read(&mut self) -> PyResult<()> {
        let m = self
            .plant
            .measure()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.q.copy_from_slice(m.q);
        self.qd.copy_from_slice(m.qd);
        self.t = m.t;
        Ok(())
    }
}

#[pymethods]
impl PyBulletPlant {
    #[new]
    #[pyo3(signature = (model, *, solver_iterations=10))]
    fn new(model: PyRef<'_, PyModel>, solver_iterations: usize) -> PyResult<Self> {
        let m = (*model.model).clone();
        let n = m.nv;
        let plant = BulletPlant::new(m, solver_iterations)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut p = Self {
            plant,
            tau: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            t: 0.0,
        };
        p.read()?;
        Ok(p)
    }

    /// Sends `tau` (model order) and advances one step: the previous command acts over it.
    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        self.plant
            .step(&self.tau)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.read()
    }

    /// The command the robot has been receiving before the first step (it acts over it).
    fn hold(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        self.plant
            .hold(&self.tau)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.read()
    }

    /// Joint positions as AMBF publishes them (model order; rad or m).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &self.q)
    }

    /// Joint velocities as AMBF publishes them: the backward difference (model order).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &self.qd)
    }

    /// Time since the start (s).
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }
}
