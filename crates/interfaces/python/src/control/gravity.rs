//! Gravity compensation, on the tree or on the closed mechanism.
use super::law::{controller_common, gains_of, loops_getter, Law};
use crate::model::PyModel;
use ambf_control::trajectory::{JointHold, Reference};
use ambf_control::{ClosedGravityCompensation, ControllerSpec, Friction, Loops};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// The reference of a law that tracks none (gravity compensation): hold the neutral pose.
fn no_reference(model: &ambf_model::Model) -> Reference {
    Reference::JointHold(JointHold { q: model.neutral() })
}

/// τ = g(q) (q̇ = 0 in the model), plus an optional friction feed-forward
/// `viscous·q̇ + coulomb·tanh(q̇/epsilon)` per joint (N·m·s/rad or N·s/m; N·m or N; rad/s or
/// m/s). `loops="closed"`: on the actuated joints of a closed-loop model, u = Gᵀ g(q) at the
/// configuration closed from the measured actuated joints, zero on the passive ones; the
/// friction arrays stay per joint in model order (passive entries ignored). Unlike
/// `ClosedGravityCompensation`, raises ValueError when the loops do not close at q = 0.
/// `ambf_solver_iterations=N`: compensate gravity as AMBF's Bullet solver needs it with N
/// iterations per step (AMBF's default: 10) — the efforts that hold the arm still in AMBF's
/// world at the measured pose, instead of the exact g(q), with which an arm creeps in AMBF
/// (docs/stepping.md §9).
#[pyclass(name = "GravityCompensation", module = "ambf_force")]
pub struct PyGravityCompensation {
    inner: Mutex<Law>,
}

#[pymethods]
impl PyGravityCompensation {
    #[new]
    #[pyo3(signature = (
        model, viscous=None, coulomb=None, epsilon=0.01, *, loops="cut",
        ambf_solver_iterations=None
    ))]
    fn new(
        model: PyRef<'_, PyModel>,
        viscous: Option<&Bound<'_, PyAny>>,
        coulomb: Option<&Bound<'_, PyAny>>,
        epsilon: f64,
        loops: &str,
        ambf_solver_iterations: Option<usize>,
    ) -> PyResult<Self> {
        let m = model.model.clone();
        let loops: Loops = loops.parse().map_err(PyValueError::new_err)?;
        let friction = if viscous.is_some() || coulomb.is_some() {
            let per_joint = |v: Option<&Bound<'_, PyAny>>, name: &str| match v {
                Some(v) => gains_of(&m, v, name),
                None => Ok(vec![0.0; m.nv]),
            };
            Some(Friction {
                viscous: per_joint(viscous, "viscous")?,
                coulomb: per_joint(coulomb, "coulomb")?,
                epsilon,
            })
        } else {
            None
        };
        let reference = no_reference(&m);
        let law = Law::new(
            m,
            loops,
            ControllerSpec::GravityCompensation {
                friction,
                ambf_solver_iterations,
            },
            reference,
        )?;
        Ok(Self {
            inner: Mutex::new(law),
        })
    }
}
controller_common!(PyGravityCompensation);
loops_getter!(PyGravityCompensation);

/// Gravity compensation of a closed-loop mechanism (the full MTM, PSM, ECM): each update
/// closes the loops from the measured q (the actuated entries are measured, the passive ones
/// are the closure's starting guess — AMBF does not publish them) and returns the actuated
/// efforts u = Gᵀ g(q) in model order (N·m or N), zero on the passive joints: they hold
/// every link, the loop links included. If the loops cannot be closed from q the safe
/// output is returned (status "non_finite_output"). Actuated joints: the ADF's non-passive
/// tree joints (as `ClosedLoops(model)`).
#[pyclass(name = "ClosedGravityCompensation", module = "ambf_force")]
pub struct PyClosedGravityCompensation {
    inner: Mutex<Law>,
}

#[pymethods]
impl PyClosedGravityCompensation {
    #[new]
    fn new(model: PyRef<'_, PyModel>) -> PyResult<Self> {
        let m = model.model.clone();
        let ctrl = Box::new(ClosedGravityCompensation::new(m.clone()));
        let reference = no_reference(&m);
        let law = Law::with_controller(
            m,
            Loops::Closed,
            ControllerSpec::GravityCompensation {
                friction: None,
                ambf_solver_iterations: None,
            },
            reference,
            ctrl,
        );
        Ok(Self {
            inner: Mutex::new(law),
        })
    }
}
controller_common!(PyClosedGravityCompensation);
