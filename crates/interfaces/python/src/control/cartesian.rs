//! Cartesian impedance of a tool frame, on the tree or on the closed mechanism.
use super::law::{controller_common, gains_of, lock, loops_getter, Law};
use super::trajectories::{cartesian_reference_of, sample};
use crate::convert::{check_scalar, out_se3, out_vec, vec6_of, vec_of};
use crate::model::{resolve_frame, PyModel};
use ambf_control::{CartesianImpedanceGains, ControllerSpec, Loops, TaskMode, ToolFrame};
use ambf_spatial::Vec6;
use numpy::PyUntypedArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// Cartesian impedance of a tool frame: target dynamics M_d ë + D_d ė + K_d e = F_ext in
/// world axes at the tool origin (e: position error in m, orientation error in rad).
/// stiffness K_d: 6 values (N/m ×3, N·m/rad ×3); damping D_d: 6 values or None (from
/// `damping_ratio` ζ); inertia M_d: 6 values (kg, kg·m²) or None (M_d = Λ, no force sensor
/// needed); `mode`: "pose" or "position"; optional null-space `posture` with per-joint
/// stiffness/damping.
///
/// `loops="closed"`: the same law on the actuated joints of a closed-loop model (the full
/// MTM, PSM, ECM), every term in actuated coordinates: J_a = J G, J̇_a q̇_a = J̇ q̇ + J c,
/// M_a = Gᵀ M G, h_a, Λ_a = (J_a M_a⁻¹ J_aᵀ)⁻¹, τ_a = J_aᵀ F + h_a plus the posture torque
/// projected by N_aᵀ. Each update closes the loops from the measured actuated joints; the
/// result is in model order with zero on the passive joints. The tool may be on any link, a
/// loop link included; posture and posture gains stay per joint in model order (passive
/// entries ignored). Raises ValueError if the loops do not close at q = 0.
#[pyclass(name = "CartesianImpedance", module = "ambf_force")]
pub struct PyCartesianImpedance {
    inner: Mutex<Law>,
}

fn opt_vec6(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vec6>> {
    match obj {
        Some(o) if !o.is_none() => Ok(Some(vec6_of(o, name)?)),
        _ => Ok(None),
    }
}

fn vec6_or_scalar(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec6> {
    if let Ok(x) = obj.extract::<f64>() {
        check_scalar(name, x)?;
        return Ok(Vec6::repeat(x));
    }
    vec6_of(obj, name)
}

/// The law's gains, tool and mode.
fn parts(law: &Law) -> PyResult<(&CartesianImpedanceGains, ToolFrame)> {
    match &law.spec {
        ControllerSpec::CartesianImpedance { gains, tool, .. } => Ok((gains, *tool)),
        _ => Err(PyValueError::new_err("not a Cartesian impedance")),
    }
}

impl PyCartesianImpedance {
    /// Changes the gains and rebuilds (validated; on an error nothing changes).
    fn modify_gains(&self, f: impl FnOnce(&mut CartesianImpedanceGains)) -> PyResult<()> {
        lock(&self.inner)?.modify(|spec, _| {
            if let ControllerSpec::CartesianImpedance { gains, .. } = spec {
                f(gains);
            }
            Ok(())
        })
    }
}

#[pymethods]
impl PyCartesianImpedance {
    #[new]
    #[pyo3(signature = (model, body, target, stiffness, *, point=None, mode="pose",
        damping=None, damping_ratio=1.0, inertia=None, compensate_coriolis=true,
        singularity_damping=1e-3, posture=None, posture_stiffness=None, posture_damping=None,
        loops="cut"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: PyRef<'_, PyModel>,
        body: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        stiffness: &Bound<'_, PyAny>,
        point: Option<&Bound<'_, PyAny>>,
        mode: &str,
        damping: Option<&Bound<'_, PyAny>>,
        damping_ratio: f64,
        inertia: Option<&Bound<'_, PyAny>>,
        compensate_coriolis: bool,
        singularity_damping: f64,
        posture: Option<&Bound<'_, PyAny>>,
        posture_stiffness: Option<&Bound<'_, PyAny>>,
        posture_damping: Option<&Bound<'_, PyAny>>,
        loops: &str,
    ) -> PyResult<Self> {
        let m = model.model.clone();
        let loops: Loops = loops.parse().map_err(PyValueError::new_err)?;
        let (link, placement) = resolve_frame(&m, body, point)?;
        let mode: TaskMode = mode.parse().map_err(PyValueError::new_err)?;
        let mut gains = CartesianImpedanceGains::new(&m, vec6_or_scalar(stiffness, "stiffness")?);
        gains.damping = opt_vec6(damping, "damping")?;
        gains.damping_ratio = damping_ratio;
        gains.inertia = opt_vec6(inertia, "inertia")?;
        gains.compensate_coriolis = compensate_coriolis;
        check_scalar("singularity_damping", singularity_damping)?;
        gains.singularity_damping = singularity_damping;
        if let Some(p) = posture.filter(|p| !p.is_none()) {
            gains.posture = Some(vec_of(p, "posture", m.nv, true)?);
        }
        if let Some(p) = posture_stiffness.filter(|p| !p.is_none()) {
            gains.posture_stiffness = gains_of(&m, p, "posture_stiffness")?;
        }
        if let Some(p) = posture_damping.filter(|p| !p.is_none()) {
            gains.posture_damping = gains_of(&m, p, "posture_damping")?;
        }
        let spec = ControllerSpec::CartesianImpedance {
            tool: ToolFrame { link, placement },
            mode,
            gains: Box::new(gains),
        };
        let reference = cartesian_reference_of(target)?;
        Ok(Self {
            inner: Mutex::new(Law::new(m, loops, spec, reference)?),
        })
    }

    /// K_d (6: N/m ×3, N·m/rad ×3).
    #[getter]
    fn get_stiffness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        let law = lock(&self.inner)?;
        out_vec(py, None, parts(&law)?.0.stiffness.as_slice())
    }
    #[setter]
    fn set_stiffness(&self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let k = vec6_or_scalar(v, "stiffness")?;
        self.modify_gains(|g| g.stiffness = k)
    }
    /// D_d (6: N·s/m ×3, N·m·s/rad ×3) or None (from damping_ratio).
    #[getter]
    fn get_damping<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let d = parts(&*lock(&self.inner)?)?.0.damping;
        d.map(|d| out_vec(py, None, d.as_slice())).transpose()
    }
    #[setter]
    fn set_damping(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let d = opt_vec6(v, "damping")?;
        self.modify_gains(|g| g.damping = d)
    }
    #[getter]
    fn get_damping_ratio(&self) -> PyResult<f64> {
        Ok(parts(&*lock(&self.inner)?)?.0.damping_ratio)
    }
    #[setter]
    fn set_damping_ratio(&self, z: f64) -> PyResult<()> {
        self.modify_gains(|g| g.damping_ratio = z)
    }
    /// M_d (6: kg ×3, kg·m² ×3) or None (M_d = Λ).
    #[getter]
    fn get_inertia<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let d = parts(&*lock(&self.inner)?)?.0.inertia;
        d.map(|d| out_vec(py, None, d.as_slice())).transpose()
    }
    #[setter]
    fn set_inertia(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let d = opt_vec6(v, "inertia")?;
        self.modify_gains(|g| g.inertia = d)
    }
    /// Null-space posture (model order) or None.
    #[getter]
    fn get_posture<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
        let p = parts(&*lock(&self.inner)?)?.0.posture.clone();
        p.map(|p| out_vec(py, None, &p)).transpose()
    }
    #[setter]
    fn set_posture(&self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let n = lock(&self.inner)?.model.nv;
        let p = match v {
            Some(v) if !v.is_none() => Some(vec_of(v, "posture", n, true)?),
            _ => None,
        };
        self.modify_gains(|g| g.posture = p)
    }
    /// Sets the null-space posture gains (per joint arrays or scalars).
    fn set_posture_gains(
        &self,
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let model = lock(&self.inner)?.model.clone();
        let k = gains_of(&model, stiffness, "posture_stiffness")?;
        let d = gains_of(&model, damping, "posture_damping")?;
        self.modify_gains(|g| {
            g.posture_stiffness = k;
            g.posture_damping = d;
        })
    }
    /// Replaces the target: a CartesianHold, CartesianLine, MinimumJerk or a 4×4 pose.
    fn set_target(&self, target: &Bound<'_, PyAny>) -> PyResult<()> {
        let r = cartesian_reference_of(target)?;
        lock(&self.inner)?.modify(|_, reference| {
            *reference = r;
            Ok(())
        })
    }
    /// The desired (pose 4×4, velocity 6, acceleration 6) at time t (world axes).
    fn target<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        sample(py, &lock(&self.inner)?.reference, t)
    }
    /// The tool frame: (link index, 4×4 placement in the link frame).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> PyResult<(usize, Bound<'py, PyUntypedArray>)> {
        let t = parts(&*lock(&self.inner)?)?.1;
        Ok((t.link, out_se3(py, &t.placement)?))
    }
    /// The task wrench F (6) commanded in the last update (world axes, tool origin).
    #[getter]
    fn last_force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        let f = lock(&self.inner)?
            .ctrl
            .task_wrench()
            .unwrap_or_else(Vec6::zeros);
        out_vec(py, None, f.as_slice())
    }
    /// The pose error e = x − x_0 (6: m, rad) of the last update.
    #[getter]
    fn last_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        let e = lock(&self.inner)?
            .ctrl
            .task_error()
            .unwrap_or_else(Vec6::zeros);
        out_vec(py, None, e.as_slice())
    }
}
controller_common!(PyCartesianImpedance);
loops_getter!(PyCartesianImpedance);
