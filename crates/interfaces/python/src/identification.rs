//! `identify` and `excite`: the identification workflow of `ambf-force identify` and
//! `ambf-force excite` (crates/identification), returned to Python as dicts.
use crate::model::PyModel;
use ambf_identification::{
    design_excitation, identify_files, inconsistent_links, parameter_file, ExcitationOptions,
    IdentifySettings, MotionLog,
};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

fn closed_of(loops: &str) -> PyResult<bool> {
    let loops: ambf_control::Loops = loops.parse().map_err(PyValueError::new_err)?;
    Ok(loops == ambf_control::Loops::Closed)
}

/// The base parameters of `model` identified from motion logs (CSV files with `t`, `q[JOINT]`
/// or `q_JOINT`, `tau[JOINT]` or `tau_JOINT`), as `ambf-force identify` does (see
/// docs/identification.md): `friction` is `none`, `all` or a comma list of viscous, coulomb,
/// offset, spring; `method` `ols`, `wls` or `consistent` (every link a rigid body); `cutoff` (Hz) low-passes q; `effort_delay` rows
/// between a command and the step it acts in (1 for `run` logs, 0 for AMBF recordings);
/// `body_damping` takes the model's uniform damping as the plant's. Returns a dict:
/// `samples`, `joints`, `condition`, `residual_rms`, `joint_residual_rms`,
/// `joint_effort_rms`, `file_joint_residual_rms`, `joint_sigma` (WLS), `base_parameters`
/// (dicts with `combination`, `value`, `std`, `file`), `theta` (the full estimate nearest the
/// file's), `inconsistent_links`, and with `holdout` (a log) its per-joint `effort_rms` and
/// `error_rms`. `out` writes the parameter file. Bad logs raise ValueError naming the file,
/// line and column.
#[pyfunction]
#[pyo3(signature = (model, logs, *, loops="closed", friction="none", method="ols", cutoff=None,
    effort_delay=1, trim=0, body_damping=true, holdout=None, out=None))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    logs: Vec<PathBuf>,
    loops: &str,
    friction: &str,
    method: &str,
    cutoff: Option<f64>,
    effort_delay: usize,
    trim: usize,
    body_damping: bool,
    holdout: Option<PathBuf>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let err = |e: String| PyValueError::new_err(e);
    let settings = IdentifySettings {
        terms: friction.parse().map_err(err)?,
        closed: closed_of(loops)?,
        method: method.parse().map_err(err)?,
        cutoff_hz: cutoff,
        effort_delay,
        trim,
        body_damping,
    };
    let m = (*model.borrow().model).clone();
    let (mut ident, opts, _) = py
        .detach(|| identify_files(m, &logs, &settings))
        .map_err(err)?;
    let d = PyDict::new(py);
    let e = &ident.estimate;
    let model_ref = ident.model.model();
    let joints: Vec<String> = ident
        .model
        .driven()
        .iter()
        .map(|&k| model_ref.joints[k + 1].name.clone())
        .collect();
    d.set_item("samples", ident.samples)?;
    d.set_item("joints", joints)?;
    d.set_item("condition", e.condition)?;
    d.set_item("residual_rms", e.residual_rms)?;
    d.set_item("joint_residual_rms", e.joint_residual_rms.clone())?;
    d.set_item("joint_effort_rms", e.joint_effort_rms.clone())?;
    d.set_item("file_joint_residual_rms", ident.prior_residual_rms.clone())?;
    d.set_item("joint_sigma", e.joint_sigma.clone())?;
    let file = ident.base.of(&ident.prior);
    let base = PyList::empty(py);
    for (i, file_value) in file.iter().enumerate() {
        let p = PyDict::new(py);
        p.set_item(
            "combination",
            ident
                .base
                .describe_with(i, |c| ident.model.parameter_name(c)),
        )?;
        p.set_item("value", e.beta[i])?;
        p.set_item("std", e.std[i])?;
        p.set_item("file", *file_value)?;
        base.append(p)?;
    }
    d.set_item("base_parameters", base)?;
    d.set_item("theta", PyArray1::from_slice(py, &ident.theta))?;
    let bad = PyList::empty(py);
    for (link, why) in inconsistent_links(&ident) {
        let p = PyDict::new(py);
        p.set_item("link", link)?;
        p.set_item("why", why)?;
        bad.append(p)?;
    }
    d.set_item("inconsistent_links", bad)?;
    if let Some(h) = holdout {
        let log = MotionLog::read(&h).map_err(|e| err(e.to_string()))?;
        let (fits, _) = ident.predict(&log, &opts.preprocessing).map_err(err)?;
        let list = PyList::empty(py);
        for f in fits {
            let p = PyDict::new(py);
            p.set_item("effort_rms", f.effort_rms)?;
            p.set_item("error_rms", f.error_rms)?;
            list.append(p)?;
        }
        d.set_item("holdout", list)?;
    }
    if let Some(path) = out {
        let names: Vec<String> = logs.iter().map(|p| p.display().to_string()).collect();
        ambf_scenario::output_file::write_whole(
            &path,
            parameter_file(&ident, &opts, &names).as_bytes(),
        )
        .map_err(err)?;
    }
    Ok(d)
}

/// An identification excitation for `model`, as `ambf-force excite` designs it: a Fourier
/// series per driven joint (rest to rest) optimised for the base regressor's condition number.
/// Returns a dict: `scenario` (the YAML text of a scenario that runs it; written to `out` if
/// given), `condition`, `initial_condition` (of the seeded start), `base` (the number of base
/// parameters), `joints`, `q0`, `a`, `b` (per joint the coefficients).
#[pyfunction]
#[pyo3(signature = (model, *, loops="closed", base_hz=0.2, harmonics=5, periods=2.0, margin=0.1,
    max_velocity=1.5, iterations=300, seed=1, friction="none", out=None))]
#[allow(clippy::too_many_arguments)]
pub fn excite<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    loops: &str,
    base_hz: f64,
    harmonics: usize,
    periods: f64,
    margin: f64,
    max_velocity: f64,
    iterations: usize,
    seed: u64,
    friction: &str,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let err = |e: String| PyValueError::new_err(e);
    if !(periods > 0.0 && periods.is_finite()) {
        return Err(err(format!("periods {periods} must be positive")));
    }
    let closed = closed_of(loops)?;
    let terms = friction.parse().map_err(err)?;
    let opts = ExcitationOptions {
        base_hz,
        harmonics,
        margin,
        max_velocity,
        iterations: iterations.max(1),
        seed,
        ..ExcitationOptions::default()
    };
    let m = model.borrow().model.clone();
    let ex = py
        .detach(|| design_excitation(&m, terms, closed, &opts))
        .map_err(err)?;
    let text = ex.scenario(&m, closed, periods, out.as_deref().and_then(|p| p.parent()));
    if let Some(p) = &out {
        ambf_scenario::output_file::write_whole(p, text.as_bytes()).map_err(err)?;
    }
    let d = PyDict::new(py);
    d.set_item("scenario", text)?;
    d.set_item("condition", ex.condition)?;
    d.set_item("initial_condition", ex.initial_condition)?;
    d.set_item("base", ex.base)?;
    let joints: Vec<String> = ex
        .driven
        .iter()
        .map(|&k| m.joints[k + 1].name.clone())
        .collect();
    d.set_item("joints", joints)?;
    d.set_item(
        "q0",
        ex.driven
            .iter()
            .map(|&k| ex.trajectory.q0[k])
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "a",
        ex.driven
            .iter()
            .map(|&k| ex.trajectory.a[k].clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "b",
        ex.driven
            .iter()
            .map(|&k| ex.trajectory.b[k].clone())
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}
