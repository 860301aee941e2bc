//! `ambf_force`: the Python package of ambf-force — AMBF robot models, rigid-body dynamics,
//! controllers, trajectories and the simulator, at native speed (PyO3 + numpy).
//!
//! Every entry point returns a Python exception instead of panicking: wrong types and
//! dtypes raise `TypeError`; wrong shapes, NaN/inf and unknown names raise `ValueError`.
// PyO3's generated glue triggers this lint on `#[pymethods]` returning PyResult.
#![allow(clippy::useless_conversion)]

mod bullet;
mod control;
mod convert;
mod identification;
mod loops;
mod model;
mod ros;
mod scenario;
mod sim;

use pyo3::prelude::*;

#[pymodule]
fn ambf_force(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<loops::PyClosedLoops>()?;
    m.add_class::<control::PyGravityCompensation>()?;
    m.add_class::<control::PyClosedGravityCompensation>()?;
    m.add_class::<control::PyJointPd>()?;
    m.add_class::<control::PyJointImpedance>()?;
    m.add_class::<control::PyComputedTorque>()?;
    m.add_class::<control::PyCartesianImpedance>()?;
    m.add_class::<control::PyJointHold>()?;
    m.add_class::<control::PyJointQuintic>()?;
    m.add_class::<control::PyCartesianHold>()?;
    m.add_class::<control::PyCartesianLine>()?;
    m.add_class::<control::PyMinimumJerk>()?;
    m.add_class::<sim::PySimulator>()?;
    m.add_class::<bullet::PyBulletPlant>()?;
    m.add_class::<ros::PyAmbfPlant>()?;
    m.add_class::<ros::PyCrtkPlant>()?;
    m.add_function(wrap_pyfunction!(control::solve_ik, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::run_teleoperation, m)?)?;
    m.add_function(wrap_pyfunction!(identification::identify, m)?)?;
    m.add_function(wrap_pyfunction!(identification::excite, m)?)?;
    Ok(())
}

// Refuses to start, with a message instead of an illegal-instruction crash, on a CPU that
// lacks an extension this build was compiled for (see ambf_spatial::cpu_features).
ambf_spatial::refuse_unsupported_cpu!("the ambf_force Python module");
