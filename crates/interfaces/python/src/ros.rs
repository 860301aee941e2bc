//! `ambf_force.AmbfPlant` (a robot in AMBF 2.0, or in `ambf-force serve`) and
//! `ambf_force.CrtkPlant` (any CRTK arm) over ROS 1, for a control loop written in Python:
//! measure, compute, step.
use crate::convert::{out_vec, read_vec};
use crate::model::PyModel;
use ambf_control::VelocityFilter;
use ambf_force_ros::{AmbfOptions, AmbfPlant, CrtkOptions, CrtkPlant, Ros};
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

/// What both ROS plants hold: the plant behind the link, its joint list, a buffer.
struct LinkPlant {
    plant: Option<Box<dyn Plant>>,
    nv: usize,
    tau: Vec<f64>,
    joints: Vec<String>,
    kind: &'static str,
}

impl LinkPlant {
    fn new<P: Plant + 'static>(plant: P, joints: Vec<String>, kind: &'static str) -> Self {
        let nv = plant.model().nv;
        Self {
            plant: Some(Box::new(plant)),
            nv,
            tau: vec![0.0; nv],
            joints,
            kind,
        }
    }

    fn plant(&mut self) -> PyResult<&mut Box<dyn Plant>> {
        let kind = self.kind;
        self.plant
            .as_mut()
            .ok_or_else(|| PyValueError::new_err(format!("the {kind} is closed")))
    }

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

    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        let tau = self.tau.clone();
        self.plant()?.step(&tau).map_err(plant_err)
    }

    fn hold(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        let tau = self.tau.clone();
        self.plant()?.hold(&tau).map_err(plant_err)
    }

    fn report(&mut self) -> PyResult<String> {
        Ok(self.plant()?.report().unwrap_or_default())
    }

    fn repr(&self) -> String {
        match &self.plant {
            Some(p) => format!("{}({})", self.kind, p.describe()),
            None => format!("{}(closed)", self.kind),
        }
    }
}

fn positive_seconds(what: &str, s: f64) -> PyResult<Duration> {
    if s.is_finite() && s > 0.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be a positive number of seconds, got {s}"
        )))
    }
}

/// The methods both ROS plants share (a plant a Python loop steps: measure, compute, step).
macro_rules! link_plant_methods {
    ($t:ty) => {
        #[pymethods]
        impl $t {
            /// The latest measurement: a dict with `t` (s from the start), `q`, `qd` (model
            /// order; the joints the peer does not publish, a closed arm's passive ones, hold
            /// 0 — complete them with `ClosedLoops.close`), `unmeasured` (their model
            /// indices), and `freshness` ("fresh", "stale" with `age` in s, or "missing").
            fn measure<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                self.link.measure(py)
            }

            /// Sends the efforts `tau` (length nv, model order; joints without a motor get 0)
            /// and advances one period (lock-step) or waits for it (free-running).
            fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
                self.link.step(tau)
            }

            /// Sends `tau` as the command the robot receives until the first `step`.
            fn hold(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
                self.link.hold(tau)
            }

            /// The number of joints (model order).
            #[getter]
            fn nv(&self) -> usize {
                self.link.nv
            }

            /// What the link did: periods, missed states, latencies, faults.
            fn report(&mut self) -> PyResult<String> {
                self.link.report()
            }

            /// Leaves the robot safe and disconnects.
            fn close(&mut self) {
                self.link.plant = None;
            }

            fn __repr__(&self) -> String {
                self.link.repr()
            }
        }
    };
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
    link: LinkPlant,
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
        let connect_timeout = positive_seconds("connect_timeout", connect_timeout)?;
        let m = (*model.model).clone();
        let master = master.unwrap_or_else(ambf_force_ros::master_uri_from_env);
        let opts = AmbfOptions {
            namespace: ns,
            lockstep,
            reset,
            period,
            velocity_filter,
            connect_timeout,
            ..AmbfOptions::default()
        };
        let plant = py
            .detach(|| {
                let ros = Ros::connect(&master, "ambf_force_python")?;
                AmbfPlant::connect(ros, m, opts)
            })
            .map_err(|e| PyConnectionError::new_err(e.to_string()))?;
        let joints = plant.ambf_joints().to_vec();
        Ok(PyAmbfPlant {
            link: LinkPlant::new(plant, joints, "AmbfPlant"),
        })
    }

    /// AMBF's joint names, in its order.
    #[getter]
    fn ambf_joints(&self) -> Vec<String> {
        self.link.joints.clone()
    }
}

link_plant_methods!(PyAmbfPlant);

/// Any CRTK arm over ROS 1 (a dVRK arm, or `ambf-force serve MODEL --crtk NS`): its
/// `measured_js` in, `servo_jf` out, joints matched by name; arrays in model order. At
/// connection the arm's own gravity compensation is turned off (the Python law computes the
/// whole effort) and the arm is enabled, homed and waited for at rest. `ns`: its namespace
/// (e.g. "/MTMR"); `period`: the control period (s, free-running). `close()` (or the
/// object's deletion) leaves the arm holding its position (servo_jp).
#[pyclass(name = "CrtkPlant", module = "ambf_force", unsendable)]
pub struct PyCrtkPlant {
    link: LinkPlant,
}

#[pymethods]
impl PyCrtkPlant {
    #[new]
    #[pyo3(signature = (model, ns, *, master=None, period=0.001, connect_timeout=10.0))]
    fn new(
        py: Python<'_>,
        model: PyRef<'_, PyModel>,
        ns: String,
        master: Option<String>,
        period: f64,
        connect_timeout: f64,
    ) -> PyResult<Self> {
        let connect_timeout = positive_seconds("connect_timeout", connect_timeout)?;
        let m = (*model.model).clone();
        let master = master.unwrap_or_else(ambf_force_ros::master_uri_from_env);
        let opts = CrtkOptions {
            namespace: ns,
            period,
            connect_timeout,
            ..CrtkOptions::default()
        };
        let plant = py
            .detach(|| {
                let ros = Ros::connect(&master, "ambf_force_python_crtk")?;
                CrtkPlant::connect(ros, m, opts)
            })
            .map_err(|e| PyConnectionError::new_err(e.to_string()))?;
        let joints = plant.joints().to_vec();
        Ok(PyCrtkPlant {
            link: LinkPlant::new(plant, joints, "CrtkPlant"),
        })
    }

    /// The arm's joint names, in its order (measured_js's).
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.link.joints.clone()
    }
}

link_plant_methods!(PyCrtkPlant);
