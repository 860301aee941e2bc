//! `ambf_force.AmbfPlant`: a robot in AMBF 2.0 (or in `ambf-force serve`) over ROS 1, for a
//! control loop written in Python: measure, compute, step.
use crate::convert::{out_vec, read_vec};
use crate::model::PyModel;
use ambf_control::VelocityFilter;
use ambf_force_ros::{AmbfOptions, AmbfPlant, Ros};
use ambf_simulation::{Freshness, Plant, PlantError};
use pyo3::exceptions::{PyConnectionError, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Duration;

fn plant_err(e: PlantError) -> PyErr {
    match e {
        PlantError::Interrupted(why) => PyKeyboardInterrupt::new_err(why),
        e => PyConnectionError::new_err(e.to_string()),
    }
}

/// The robot of `model` in a running AMBF, over ROS 1 (see docs/ros_bridge.md): the root
/// body's State in, its Command out, joints matched by name (AMBF's order is not the
/// model's); arrays are in model order. `master`: the ROS master's URI (default
/// `$ROS_MASTER_URI`, else http://localhost:11311); `ns`: the robot's namespace (default
/// the file's); `lockstep`: one AMBF step per `step()` (deterministic), else free-running at
/// `period`; `reset`: lock-step, reset AMBF's world first; `velocity_filter`: "raw" or
/// "lowpass:HZ". Python keeps its own Ctrl-C: the KeyboardInterrupt it raises unwinds the
/// loop, and `close()` (or the object's deletion) sends zero efforts and releases the
/// throttle — use `try/finally`, as examples/python/ros_gravity_hold.py does.
#[pyclass(name = "AmbfPlant", module = "ambf_force", unsendable)]
pub struct PyAmbfPlant {
    plant: Option<AmbfPlant>,
    nv: usize,
    tau: Vec<f64>,
}

impl PyAmbfPlant {
    fn plant(&mut self) -> PyResult<&mut AmbfPlant> {
        self.plant
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("the AmbfPlant is closed"))
    }
}

#[pymethods]
impl PyAmbfPlant {
    #[new]
    #[pyo3(signature = (model, *, master=None, ns=None, lockstep=false, reset=false,
        period=0.001, velocity_filter="raw", connect_timeout=10.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: PyRef<'_, PyModel>,
        master: Option<String>,
        ns: Option<String>,
        lockstep: bool,
        reset: bool,
        period: f64,
        velocity_filter: &str,
        connect_timeout: f64,
    ) -> PyResult<Self> {
        let velocity_filter =
            VelocityFilter::parse(velocity_filter).map_err(PyValueError::new_err)?;
        if !(connect_timeout.is_finite() && connect_timeout > 0.0) {
            return Err(PyValueError::new_err(format!(
                "connect_timeout must be a positive number of seconds, got {connect_timeout}"
            )));
        }
        let m = (*model.model).clone();
        let nv = m.nv;
        let master = master.unwrap_or_else(ambf_force_ros::master_uri_from_env);
        let opts = AmbfOptions {
            namespace: ns,
            lockstep,
            reset,
            period,
            velocity_filter,
            connect_timeout: Duration::from_secs_f64(connect_timeout),
            ..AmbfOptions::default()
        };
        let plant = py
            .detach(|| {
                let ros = Ros::connect(&master, "ambf_force_python")?;
                AmbfPlant::connect(ros, m, opts)
            })
            .map_err(|e| PyConnectionError::new_err(e.to_string()))?;
        Ok(PyAmbfPlant {
            plant: Some(plant),
            nv,
            tau: vec![0.0; nv],
        })
    }

    /// The latest measurement: a dict with `t` (s from the start), `q`, `qd` (model order;
    /// the joints AMBF does not publish, a closed arm's passive ones, hold 0 — complete them
    /// with `ClosedLoops.close`), `unmeasured` (their model indices), and `freshness`
    /// ("fresh", "stale" with `age` in s, or "missing").
    fn measure<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.plant()?.measure().map_err(plant_err)?;
        let d = PyDict::new(py);
        d.set_item("t", m.t)?;
        d.set_item("q", out_vec(py, None, m.q)?)?;
        d.set_item("qd", out_vec(py, None, m.qd)?)?;
        d.set_item("unmeasured", m.unmeasured.to_vec())?;
        let (name, age) = match m.freshness {
            Freshness::Fresh => ("fresh", 0.0),
            Freshness::Stale { age } => ("stale", age),
            Freshness::Missing => ("missing", f64::INFINITY),
        };
        d.set_item("freshness", name)?;
        d.set_item("age", age)?;
        Ok(d)
    }

    /// Sends the efforts `tau` (length nv, model order; joints without a motor get 0) and
    /// advances one period (lock-step) or waits for it (free-running).
    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        let tau = self.tau.clone();
        self.plant()?.step(&tau).map_err(plant_err)
    }

    /// Sends `tau` as the command the robot receives until the first `step` (in lock-step
    /// after a reset: restarts the robot at its reset pose with `tau` acting).
    fn hold(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        let tau = self.tau.clone();
        self.plant()?.hold(&tau).map_err(plant_err)
    }

    /// AMBF's joint names, in its order.
    #[getter]
    fn ambf_joints(&mut self) -> PyResult<Vec<String>> {
        Ok(self.plant()?.ambf_joints().to_vec())
    }

    /// The number of joints (model order).
    #[getter]
    fn nv(&self) -> usize {
        self.nv
    }

    /// What the link did: periods, missed states, latencies, faults.
    fn report(&mut self) -> PyResult<String> {
        Ok(self.plant()?.report().unwrap_or_default())
    }

    /// Sends zero efforts, releases AMBF's step throttle, and disconnects.
    fn close(&mut self) {
        self.plant = None;
    }

    fn __repr__(&mut self) -> String {
        match &self.plant {
            Some(p) => format!("AmbfPlant({})", p.describe()),
            None => "AmbfPlant(closed)".to_string(),
        }
    }
}
