//! `run_scenario`: a shipped or user scenario file run by the Rust runner (the same as
//! `ambf-force run`), its summary and log returned to Python.
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Runs the scenario file `path` (YAML, see scenarios/README.md) in the built-in simulator and
/// returns a dict: `name`, `summary` (drift and tracking errors in rad/m, forces in N, the
/// steady-state checks of force windows, counts of safe/saturated steps), `columns` (the log
/// header) and `log` (a float64 array, one row per step: time in s, then the columns), and
/// `elapsed_s` (wall time of the stepping loop). `overrides` replaces keys as the CLI's
/// `--sweep key=value` does (e.g. `{"controller.stiffness_scale": 0.3}`); `duration` (s)
/// shortens the run. With `out` (a folder) the log CSV, the summary and the scenario's plots
/// are written there too, and their paths are listed under `files`. Bad files raise
/// ValueError naming the file, line and key.
#[pyfunction]
#[pyo3(signature = (path, overrides=None, *, duration=None, out=None))]
pub fn run_scenario<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
    duration: Option<f64>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let (kv, opts) = overrides_and_options(overrides, duration)?;
    let err = |e: ambf_scenario::ScenarioError| PyValueError::new_err(e.to_string());
    let (result, files) = py
        .detach(|| match &out {
            Some(dir) => {
                ambf_scenario::execute(&path, &kv, dir, &opts).map(|o| (o.result, o.files))
            }
            None => ambf_scenario::Scenario::load_with(&path, &kv)
                .and_then(|s| ambf_scenario::run_scenario(s, &opts))
                .map(|r| (r, Vec::new())),
        })
        .map_err(err)?;
    let s = &result.summary;
    let summary = PyDict::new(py);
    summary.set_item("controller", &s.controller)?;
    summary.set_item("plant", &s.plant)?;
    summary.set_item("steps", s.steps)?;
    summary.set_item("duration", s.duration)?;
    summary.set_item("joint_rms", s.joint_rms)?;
    summary.set_item("joint_max", s.joint_max)?;
    summary.set_item("cartesian_rms", s.cartesian_rms)?;
    summary.set_item("cartesian_max", s.cartesian_max)?;
    summary.set_item("orientation_max", s.orientation_max)?;
    summary.set_item("drift", s.drift)?;
    summary.set_item("drift_per_joint", s.drift_per_joint.clone())?;
    summary.set_item("hold", s.hold)?;
    summary.set_item("settling_time", s.settling_time)?;
    summary.set_item("peak_contact_force", s.peak_contact_force)?;
    summary.set_item("final_contact_force", s.final_contact_force)?;
    summary.set_item("peak_external_force", s.peak_external_force)?;
    summary.set_item("peak_task_force", s.peak_task_force)?;
    summary.set_item("peak_sensor_force", s.peak_sensor_force)?;
    summary.set_item("safe_steps", s.safe_steps)?;
    summary.set_item("saturated_steps", s.saturated_steps)?;
    summary.set_item("warnings", s.warnings.clone())?;
    let steady = PyList::empty(py);
    for st in &s.steady {
        let d = PyDict::new(py);
        d.set_item("disturbance", st.disturbance)?;
        d.set_item("axis", ["x", "y", "z"][st.axis.min(2)])?;
        d.set_item("force", st.force)?;
        d.set_item("stiffness", st.stiffness)?;
        d.set_item("predicted", st.predicted)?;
        d.set_item("measured", st.measured)?;
        d.set_item("error_percent", st.error_percent)?;
        steady.append(d)?;
    }
    summary.set_item("steady", steady)?;
    summary.set_item("latency_steps", s.latency_steps)?;
    summary.set_item("latency_compensation", s.latency_compensation.clone())?;
    let margin = |m: &ambf_simulation::LatencyMargin| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("max_stable", m.max_stable)?;
        d.set_item("capped", m.capped)?;
        d.set_item("spectral_radius", m.spectral_radius.clone())?;
        d.set_item("text", m.to_string())?;
        if let Some(c) = &m.critical {
            let cm = PyDict::new(py);
            cm.set_item("label", c.label())?;
            cm.set_item("latency_steps", c.latency_steps)?;
            cm.set_item("modulus", c.modulus)?;
            cm.set_item("frequency_hz", c.frequency_hz)?;
            cm.set_item("translation", c.translation)?;
            cm.set_item("rotation", c.rotation)?;
            cm.set_item("null_space", c.null_space)?;
            cm.set_item("dominant_joint", c.dominant_joint.0.clone())?;
            cm.set_item("dominant_share", c.dominant_joint.1)?;
            d.set_item("critical", cm)?;
        }
        Ok(d)
    };
    match &s.latency_margin {
        Some(m) => summary.set_item("latency_margin", margin(m)?)?,
        None => summary.set_item("latency_margin", py.None())?,
    }
    match &s.latency_margin_final {
        Some((t, m)) => {
            let d = margin(m)?;
            d.set_item("t", *t)?;
            summary.set_item("latency_margin_final", d)?
        }
        None => summary.set_item("latency_margin_final", py.None())?,
    }
    let d = log_dict(py, &result.log)?;
    d.set_item("name", &s.name)?;
    d.set_item("summary", summary)?;
    d.set_item("elapsed_s", result.elapsed.as_secs_f64())?;
    d.set_item(
        "files",
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}

/// A robot's log as a dict: `columns` and `log` (float64 array, one row per step).
fn log_dict<'py>(py: Python<'py>, log: &ambf_scenario::Log) -> PyResult<Bound<'py, PyDict>> {
    let (rows, width) = (log.rows(), log.header.len());
    let mut flat = Vec::with_capacity(rows * width);
    for r in 0..rows {
        flat.extend_from_slice(log.row(r));
    }
    let d = PyDict::new(py);
    d.set_item("columns", log.header.clone())?;
    d.set_item("log", PyArray1::from_vec(py, flat).reshape([rows, width])?)?;
    Ok(d)
}

/// Runs the teleoperation scenario file `path` (two robots, see docs/teleoperation.md) in the
/// built-in simulator, as `ambf-force run` does, and returns a dict: `name`, `summary`
/// (tracking RMS and max in m, slave travel in m, contact and felt force in N and their
/// ratio, the wrench estimated from the slave's efforts in N when the file estimates it, worst
/// net energy output and energy exchanged in J, late swing in m), `columns` and `pair` (the
/// pair's log: time, tracking error, felt, contact and estimated force in the camera frame,
/// commanded forces, port energies, tank levels), `master` and `slave` (each robot's
/// `columns` and `log`), `elapsed_s`, and with `out` the `files` written there.
/// `overrides` and `duration` as for [`run_scenario`]. Bad files raise ValueError naming the
/// file, line and key.
#[pyfunction]
#[pyo3(signature = (path, overrides=None, *, duration=None, out=None))]
pub fn run_teleoperation<'py>(
    py: Python<'py>,
    path: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
    duration: Option<f64>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let (kv, opts) = overrides_and_options(overrides, duration)?;
    let err = |e: ambf_scenario::ScenarioError| PyValueError::new_err(e.to_string());
    let (result, files) = py
        .detach(|| match &out {
            Some(dir) => ambf_scenario::execute_teleoperation(&path, &kv, dir, &opts)
                .map(|o| (o.result, o.files)),
            None => ambf_scenario::TeleopScenario::load_with(&path, &kv)
                .and_then(|s| ambf_scenario::run_teleoperation(&s, &opts))
                .map(|r| (r, Vec::new())),
        })
        .map_err(err)?;
    let s = &result.summary;
    let summary = PyDict::new(py);
    summary.set_item("setup", &s.setup)?;
    summary.set_item("steps", s.steps)?;
    summary.set_item("duration", s.duration)?;
    summary.set_item("tracking_rms", s.tracking_rms)?;
    summary.set_item("tracking_max", s.tracking_max)?;
    summary.set_item("slave_travel", s.slave_travel)?;
    summary.set_item("contact_force", s.contact_force)?;
    summary.set_item("felt_force", s.felt_force)?;
    summary.set_item("force_ratio", s.force_ratio)?;
    summary.set_item("contact_measured", s.contact_measured)?;
    summary.set_item("estimated_force", s.estimated_force)?;
    summary.set_item("worst_net_output", s.worst_net_output)?;
    summary.set_item("exchanged", s.exchanged)?;
    summary.set_item("late_swing", s.late_swing)?;
    summary.set_item("dissipated", s.dissipated)?;
    summary.set_item("withheld", s.withheld)?;
    summary.set_item("warnings", s.warnings.clone())?;
    summary.set_item("text", s.to_string())?;
    let pair = &result.pair;
    let width = pair.header.len();
    let mut flat = Vec::with_capacity(pair.rows() * width);
    for r in 0..pair.rows() {
        for c in &pair.header {
            flat.push(pair.get(r, c).unwrap_or(f64::NAN));
        }
    }
    let d = PyDict::new(py);
    d.set_item("name", &s.name)?;
    d.set_item("summary", summary)?;
    d.set_item("columns", pair.header.clone())?;
    d.set_item(
        "pair",
        PyArray1::from_vec(py, flat).reshape([pair.rows(), width])?,
    )?;
    d.set_item("master", log_dict(py, &result.master_log)?)?;
    d.set_item("slave", log_dict(py, &result.slave_log)?)?;
    d.set_item("elapsed_s", result.elapsed.as_secs_f64())?;
    d.set_item(
        "files",
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}

/// The `overrides` dict as `(dotted.key, YAML value)` pairs and the run options of `duration`
/// (positive and finite when given).
fn overrides_and_options(
    overrides: Option<&Bound<'_, PyDict>>,
    duration: Option<f64>,
) -> PyResult<(Vec<(String, String)>, ambf_scenario::RunOptions)> {
    let mut kv: Vec<(String, String)> = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyValueError::new_err(
                    "overrides: keys must be strings like \"controller.stiffness_scale\"",
                )
            })?;
            kv.push((key, v.str()?.to_string()));
        }
    }
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(PyValueError::new_err(format!(
                "duration must be positive and finite, got {d}"
            )));
        }
    }
    let opts = ambf_scenario::RunOptions {
        duration,
        ..Default::default()
    };
    Ok((kv, opts))
}
