//! The joint-space laws — PD + gravity, impedance, computed torque — one class each, one
//! implementation (`ambf_control::JointLaw` through `ControllerSpec::Joint`).
use super::law::{controller_common, gains_of, lock, loops_getter, Law};
use super::trajectories::{joint_reference_of, sample};
use crate::convert::out_vec;
use crate::model::PyModel;
use ambf_control::{ControllerSpec, JointLawKind, Loops};
use numpy::PyUntypedArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// The gains of a joint law's spec.
fn gains(law: &Law) -> (Vec<f64>, Vec<f64>) {
    match &law.spec {
        ControllerSpec::Joint { kp, kd, .. } => (kp.clone(), kd.clone()),
        _ => (Vec::new(), Vec::new()),
    }
}

macro_rules! joint_controller {
    ($py:ident, $pyname:literal, $kind:expr, $g1:ident, $g2:ident, $doc:literal) => {
        #[doc = $doc]
        #[doc = ""]
        #[doc = "`target`: a JointHold, a JointQuintic or a posture array (held); gains per joint \
                 in model order (array of nv) or one scalar for all. `loops=\"cut\"` (default): \
                 the law on the spanning tree, every joint driven. `loops=\"closed\"`: the same \
                 law in the actuated coordinates of a closed-loop model (the full MTM, PSM, ECM): \
                 each update closes the loops from the measured actuated joints (the passive \
                 entries of q are only the closure's starting guess), uses the constrained \
                 dynamics M_a = GᵀMG, h_a, g_a = Gᵀg, and returns the actuated efforts in model \
                 order with zero on the passive joints. Targets and gains stay per joint in \
                 model order; their passive entries are ignored. Raises ValueError if the loops \
                 do not close at q = 0; on a model without loops \"closed\" is the tree law."]
        #[pyclass(name = $pyname, module = "ambf_force")]
        pub struct $py {
            inner: Mutex<Law>,
        }

        #[pymethods]
        impl $py {
            #[new]
            #[pyo3(signature = (model, target, $g1, $g2, *, loops="cut"))]
            fn new(
                model: PyRef<'_, PyModel>,
                target: &Bound<'_, PyAny>,
                $g1: &Bound<'_, PyAny>,
                $g2: &Bound<'_, PyAny>,
                loops: &str,
            ) -> PyResult<Self> {
                let m = model.model.clone();
                let loops: Loops = loops.parse().map_err(PyValueError::new_err)?;
                let reference = joint_reference_of(target, m.nv)?;
                let spec = ControllerSpec::Joint {
                    law: $kind,
                    kp: gains_of(&m, $g1, stringify!($g1))?,
                    kd: gains_of(&m, $g2, stringify!($g2))?,
                };
                Ok(Self {
                    inner: Mutex::new(Law::new(m, loops, spec, reference)?),
                })
            }
            #[getter]
            fn $g1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &gains(&*lock(&self.inner)?).0)
            }
            #[getter]
            fn $g2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
                out_vec(py, None, &gains(&*lock(&self.inner)?).1)
            }
            /// Sets both gains at once (validated; each an array of nv or a scalar).
            fn set_gains(&self, $g1: &Bound<'_, PyAny>, $g2: &Bound<'_, PyAny>) -> PyResult<()> {
                let mut law = lock(&self.inner)?;
                let a = gains_of(&law.model, $g1, stringify!($g1))?;
                let b = gains_of(&law.model, $g2, stringify!($g2))?;
                law.modify(|spec, _| {
                    if let ControllerSpec::Joint { kp, kd, .. } = spec {
                        (*kp, *kd) = (a, b);
                    }
                    Ok(())
                })
            }
            /// Replaces the target (JointHold, JointQuintic or a posture array).
            fn set_target(&self, target: &Bound<'_, PyAny>) -> PyResult<()> {
                let mut law = lock(&self.inner)?;
                let r = joint_reference_of(target, law.model.nv)?;
                law.modify(|_, reference| {
                    *reference = r;
                    Ok(())
                })
            }
            /// The desired (q, qd, qdd) at time t.
            fn target<'py>(
                &self,
                py: Python<'py>,
                t: f64,
            ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
                sample(py, &lock(&self.inner)?.reference, t)
            }
        }
        controller_common!($py);
        loops_getter!($py);
    };
}

joint_controller!(
    PyJointPd,
    "JointPd",
    JointLawKind::Pd,
    kp,
    kd,
    "Joint PD with gravity compensation: τ = kp (q_d − q) + kd (q̇_d − q̇) + g(q); kp in N·m/rad \
     (N/m), kd in N·m·s/rad (N·s/m). loops=\"closed\": τ_a = kp (q_d,a − q_a) + kd (q̇_d,a − \
     q̇_a) + Gᵀ g(q), which holds a closed-loop arm exactly at its set-point."
);
joint_controller!(
    PyJointImpedance,
    "JointImpedance",
    JointLawKind::Impedance,
    stiffness,
    damping,
    "Joint impedance: τ = K (q_d − q) + D (q̇_d − q̇) + RNEA(q, q̇, q̈_d); K in N·m/rad (N/m), \
     D in N·m·s/rad (N·s/m). loops=\"closed\": the feed-forward is the closed inverse dynamics \
     M_a q̈_d,a + h_a."
);
joint_controller!(
    PyComputedTorque,
    "ComputedTorque",
    JointLawKind::ComputedTorque,
    kp,
    kd,
    "Computed torque: τ = M(q)(q̈_d + kd ė + kp e) + C q̇ + g, e = q_d − q; kp in 1/s², kd in \
     1/s (critical damping at ω: kp = ω², kd = 2ω). loops=\"closed\": τ_a = M_a (q̈_d,a + kd ė_a \
     + kp e_a) + h_a by the closed inverse dynamics Gᵀ RNEA(q, G q̇_a, G q̈_a + c)."
);
