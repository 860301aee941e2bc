//! `ambf_force.Simulator`: the built-in fixed-step simulator (AMBF/Bullet stepping semantics).
use crate::convert::{out_vec, read_vec, vec6_of};
use crate::model::{resolve_frame, PyModel};
use ambf_simulation::{Disturbance, Integrator, LoopMode, SimError, SimOptions, Simulator};
use ambf_spatial::Force;
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyArithmeticError, PyValueError};
use pyo3::prelude::*;
use std::sync::Arc;

fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Diverged { .. } => PyArithmeticError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A reduced-coordinate simulation of a model with AMBF 2.0 / Bullet's stepping: body
/// damping of each body's COM twist, semi-implicit Euler (or RK4), `latency_steps` steps of
/// command latency (1 as over ROS), hinge/slider limits as inelastic stops. Starts at the
/// neutral pose (q = 0 clamped into the limits), at rest, t = 0.
#[pyclass(name = "Simulator", module = "ambf_force")]
pub struct PySimulator {
    sim: Simulator,
    model: Arc<ambf_model::Model>,
    tau: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

#[pymethods]
impl PySimulator {
    /// `dt`: step (s); `integrator`: "euler" (semi-implicit, as Bullet) or "rk4";
    /// `body_damping`: AMBF's per-body damping; `latency_steps`: steps between `step(tau)`
    /// and tau acting; `joint_limits`: clamp at the limits. `ideal=True` turns damping,
    /// latency and limits off. `loops` (models with loop closures): "cut" (the spanning tree
    /// alone), "exact" (rigid closure: the actuated joints integrated, the passive ones solved)
    /// or "soft" (AMBF's Baumgarte closure, ERP 0.1, p2p CFM 0.1). `q0`, `qd0`: initial state.
    #[new]
    #[pyo3(signature = (model, dt=0.001, *, integrator="euler", body_damping=true,
        latency_steps=1, joint_limits=true, ideal=false, loops="cut", q0=None, qd0=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: PyRef<'_, PyModel>,
        dt: f64,
        integrator: &str,
        body_damping: bool,
        latency_steps: usize,
        joint_limits: bool,
        ideal: bool,
        loops: &str,
        q0: Option<&Bound<'_, PyAny>>,
        qd0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt must be positive and finite, got {dt}"
            )));
        }
        let integrator: Integrator = integrator.parse().map_err(PyValueError::new_err)?;
        let loops: LoopMode = loops.parse().map_err(PyValueError::new_err)?;
        let opts = if ideal {
            SimOptions {
                dt,
                loops,
                ..SimOptions::ideal(integrator)
            }
        } else {
            SimOptions {
                dt,
                integrator,
                body_damping,
                latency_steps,
                joint_limits,
                loops,
            }
        };
        opts.check()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let m = model.model.clone();
        let n = m.nv;
        let mut s = Self {
            sim: Simulator::new((*m).clone(), opts),
            model: m,
            tau: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
        };
        if q0.is_some() || qd0.is_some() {
            s.reset(q0, qd0)?;
        }
        Ok(s)
    }

    /// Sets the state (default: neutral pose, at rest), t = 0, clears pending commands.
    #[pyo3(signature = (q=None, qd=None))]
    fn reset(
        &mut self,
        q: Option<&Bound<'_, PyAny>>,
        qd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        match q {
            Some(q) if !q.is_none() => read_vec(q, "q", &mut self.q, true)?,
            _ => self.q.copy_from_slice(&self.model.neutral()),
        }
        match qd {
            Some(v) if !v.is_none() => read_vec(v, "qd", &mut self.qd, true)?,
            _ => self.qd.fill(0.0),
        }
        self.sim.reset(&self.q, &self.qd).map_err(sim_err)
    }

    /// Advances one step of dt with the joint-effort command tau (N·m or N, model order).
    /// Raises ArithmeticError (state kept) if the step diverges.
    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        self.sim.step(&self.tau).map(|_| ()).map_err(sim_err)
    }

    /// Primes the command latency with `tau`, the command the robot was receiving at rest
    /// before t = 0 (as a controller streaming to AMBF does): the first `latency_steps`
    /// steps apply it instead of zero.
    fn hold_command(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        self.sim.hold_command(&self.tau).map_err(sim_err)
    }

    /// Advances `n` steps holding the same command (Ctrl-C interrupts it).
    fn run(&mut self, py: Python<'_>, tau: &Bound<'_, PyAny>, n: usize) -> PyResult<()> {
        read_vec(tau, "tau", &mut self.tau, true)?;
        for k in 0..n {
            self.sim.step(&self.tau).map_err(sim_err)?;
            if k % 10_000 == 9_999 {
                py.check_signals()?;
            }
        }
        Ok(())
    }

    /// Joint positions (rad or m), model order (a copy).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, self.sim.q())
    }
    /// Joint velocities (rad/s or m/s), model order (a copy).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, self.sim.qd())
    }
    /// Simulated time (s) since the last reset.
    #[getter]
    fn t(&self) -> f64 {
        self.sim.t()
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.options().dt
    }
    /// The effort that acted during the last step (after latency).
    #[getter]
    fn applied_tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, self.sim.applied_tau())
    }
    /// Joints stopped at a limit in the last step.
    #[getter]
    fn limits_hit(&self) -> Vec<bool> {
        self.sim.limits_hit().to_vec()
    }
    /// The model-order coordinates the integrator advances: every joint, or with
    /// loops="exact" the actuated ones (the passive ones are solved by the closure).
    #[getter]
    fn independent(&self) -> Vec<usize> {
        self.sim.independent().to_vec()
    }
    /// Largest pivot residual of the loop closures at the current state (m); 0 without
    /// loops or with loops="cut".
    fn closure_residual(&mut self) -> f64 {
        self.sim.closure_residual()
    }
    /// Mechanical energy T + V (J).
    fn energy(&mut self) -> f64 {
        self.sim.energy()
    }
    /// Applies the wrench `[f; n]` (N, N·m; world axes) at a body's frame (offset by
    /// `point`, m) for t_start ≤ t < t_end (s).
    #[pyo3(signature = (body, wrench, t_start=0.0, t_end=f64::INFINITY, point=None))]
    fn add_disturbance(
        &mut self,
        body: &Bound<'_, PyAny>,
        wrench: &Bound<'_, PyAny>,
        t_start: f64,
        t_end: f64,
        point: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (link, placement) = resolve_frame(&self.model, body, point)?;
        let w = vec6_of(wrench, "wrench")?;
        self.sim
            .add_disturbance(Disturbance {
                link,
                point: placement.trans,
                wrench: Force::from_vec6(&w),
                t_start,
                t_end,
            })
            .map_err(sim_err)
    }
    /// Removes all disturbances.
    fn clear_disturbances(&mut self) {
        self.sim.clear_disturbances();
    }
    fn __repr__(&self) -> String {
        format!(
            "<ambf_force.Simulator t={:.3} s, dt={} s, {} joints>",
            self.sim.t(),
            self.sim.options().dt,
            self.model.nv
        )
    }
}
