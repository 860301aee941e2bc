//! `ambf_force.Model`: the immutable model plus a private `Data` workspace that every
//! algorithm method reuses (no allocation per call besides the returned arrays).
use crate::convert::{
    check_scalar, out_dmat, out_mat, out_se3, out_se3_stack, out_vec, read_vec, vec3_of,
};
use ambf_algorithms::model_summary as inspect_text;
use ambf_algorithms::{
    aba, coriolis_matrix, crba, forward_kinematics, frame_acceleration_bias,
    frame_jacobian_from_kinematics, gravity, joint_torque_regressor, kinetic_energy,
    model_parameters, nonlinear_effects, potential_energy, rnea, task_space_inertia, ActuationMap,
    Data, DynamicsError, ReferenceFrame,
};
use ambf_description::{InertiaMode, LoadOptions};
use ambf_model::{ClosureKind, Model, UrdfOptions};
use ambf_spatial::Se3;
use numpy::PyUntypedArray;
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyString};
use std::path::PathBuf;
use std::sync::Arc;

pub fn dyn_err(e: DynamicsError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

pub fn parse_frame(frame: &str) -> PyResult<ReferenceFrame> {
    match frame {
        "local" | "LOCAL" => Ok(ReferenceFrame::Local),
        "world" | "WORLD" => Ok(ReferenceFrame::World),
        "local_world_aligned" | "LOCAL_WORLD_ALIGNED" | "lwa" => {
            Ok(ReferenceFrame::LocalWorldAligned)
        }
        _ => Err(PyValueError::new_err(format!(
            "unknown frame {frame:?}; expected 'local', 'world' or 'local_world_aligned'"
        ))),
    }
}

/// A frame on a link: an ADF body's mesh frame (by AMBF name or YAML identifier), a link
/// (by link name or index) — optionally offset by `point` (m, in that frame's axes).
pub fn resolve_frame(
    model: &Model,
    body: &Bound<'_, PyAny>,
    point: Option<&Bound<'_, PyAny>>,
) -> PyResult<(usize, Se3)> {
    let (link, placement) = if let Ok(s) = body.cast::<PyString>() {
        let name = s.to_str()?;
        let squeezed: String = name.chars().filter(|c| *c != ' ').collect();
        if let Some(b) = model.body_index(name) {
            let b = &model.bodies[b];
            (b.link, b.body_placement)
        } else if let Some(l) = model
            .link_index(name)
            .or_else(|| model.link_index(&squeezed))
        {
            (l, Se3::identity())
        } else {
            let names: Vec<&str> = model.bodies.iter().map(|b| b.name.as_str()).collect();
            return Err(PyValueError::new_err(format!(
                "unknown body {name:?}; the model's bodies are: {}",
                names.join(", ")
            )));
        }
    } else if body.is_instance_of::<PyInt>() {
        let l: i64 = body.extract()?;
        if l < 0 || l as usize > model.nv {
            return Err(PyValueError::new_err(format!(
                "link index {l} is out of range 0..={}",
                model.nv
            )));
        }
        (l as usize, Se3::identity())
    } else {
        return Err(PyTypeError::new_err(format!(
            "body must be a body name (str) or a link index (int), got {}",
            body.get_type().name()?
        )));
    };
    let placement = match point {
        Some(p) if !p.is_none() => placement * Se3::from_translation(vec3_of(p, "point")?),
        _ => placement,
    };
    Ok((link, placement))
}

/// Which reader a loader call asks for.
#[derive(Clone, Copy, PartialEq)]
pub enum Format {
    /// By the file's extension ([`Model::from_file`]).
    ByExtension,
    /// The ADF reader.
    Adf,
    /// The URDF reader.
    Urdf,
}

/// A model file read by the library's loaders. FileNotFoundError for a missing file,
/// ValueError naming the file, line and object for a bad one.
pub fn load_model(
    path: &Bound<'_, PyAny>,
    gravity: Option<&Bound<'_, PyAny>>,
    inertia: &str,
    format: Format,
) -> PyResult<Model> {
    let p: PathBuf = path.extract().map_err(|_| {
        PyTypeError::new_err("path must be a str or os.PathLike naming a model file")
    })?;
    let gravity = match gravity {
        Some(g) if !g.is_none() => Some(vec3_of(g, "gravity")?),
        _ => None,
    };
    let inertia: InertiaMode = inertia.parse().map_err(PyValueError::new_err)?;
    if !p.exists() {
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: no such model file",
            p.display()
        )));
    }
    let opts = LoadOptions { inertia, gravity };
    let model = match format {
        Format::ByExtension => Model::from_file(&p, &opts),
        Format::Urdf => Model::from_urdf(&p, &UrdfOptions { gravity }),
        Format::Adf => Model::from_adf(&p, &opts),
    };
    model.map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A rigid-body model of an AMBF robot (spanning tree of 1-DOF joints, loops cut) with its
/// own workspace. Units: SI (m, kg, s, rad, N, N·m). Joint arrays are in model order
/// (`joint_names`); use `to_ambf_order` / `from_ambf_order` for AMBF's active-joint order.
#[pyclass(name = "Model", module = "ambf_force")]
pub struct PyModel {
    pub model: Arc<Model>,
    data: Data,
    q: Vec<f64>,
    qd: Vec<f64>,
    x: Vec<f64>,
}

impl PyModel {
    pub fn from_model(model: Model) -> Self {
        let n = model.nv;
        Self {
            data: Data::new(&model),
            model: Arc::new(model),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            x: vec![0.0; n],
        }
    }
    fn read_q(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(q, "q", &mut self.q, true)
    }
    fn read_qd(&mut self, qd: &Bound<'_, PyAny>) -> PyResult<()> {
        read_vec(qd, "qd", &mut self.qd, true)
    }
    fn read_x(&mut self, x: &Bound<'_, PyAny>, name: &str) -> PyResult<()> {
        read_vec(x, name, &mut self.x, true)
    }
    /// AMBF's active-joint order of the model.
    fn ambf_map(&self) -> PyResult<ambf_model::JointMap> {
        ambf_model::JointMap::ambf(&self.model).map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// `model` with a parameter file's link inertias, if one is given.
fn with_params(model: Model, params: Option<std::path::PathBuf>) -> PyResult<Model> {
    match params {
        Some(p) => ambf_scenario::apply_parameter_file(&model, &p)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string())),
        None => Ok(model),
    }
}

#[pymethods]
impl PyModel {
    /// Loads an AMBF ADF (YAML) file. `gravity`: (gx, gy, gz) m/s² overriding the file's
    /// (the shipped files set zero); `inertia`: "ambf" (AMBF's AABB-box estimate, what AMBF
    /// simulates) or "mesh" (volume integral of the collision mesh); `params`: a parameter
    /// file (`identify(..., out=...)`, `ambf-force identify --out`) whose link masses, COMs
    /// and inertias replace the file's.
    #[staticmethod]
    #[pyo3(signature = (path, gravity=None, inertia="ambf", params=None))]
    fn from_adf(
        path: &Bound<'_, PyAny>,
        gravity: Option<&Bound<'_, PyAny>>,
        inertia: &str,
        params: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let model = load_model(path, gravity, inertia, Format::Adf)?;
        Ok(Self::from_model(with_params(model, params)?))
    }

    /// Loads a URDF file as a fixed-base model (the root link welded to the world):
    /// revolute and continuous joints (continuous: no limits) rotate, prismatic joints slide,
    /// fixed joints merge their child link into the parent; joint and link names are the
    /// file's. Units: m, kg, kg·m², rad. `gravity`: (gx, gy, gz) in m/s², default
    /// (0, 0, -9.81). Raises FileNotFoundError for a missing file and ValueError naming the
    /// file, line and link/joint for a bad one.
    #[staticmethod]
    #[pyo3(signature = (path, gravity=None))]
    fn from_urdf(path: &Bound<'_, PyAny>, gravity: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self::from_model(load_model(
            path,
            gravity,
            "ambf",
            Format::Urdf,
        )?))
    }

    /// Loads a model file of either format, told by its extension (`.urdf`: URDF; anything
    /// else: ADF), as the CLI and scenario files do. Arguments as `from_adf` (`inertia` applies
    /// to ADF files; "mesh" on a URDF file is a ValueError).
    #[staticmethod]
    #[pyo3(signature = (path, gravity=None, inertia="ambf", params=None))]
    fn load(
        path: &Bound<'_, PyAny>,
        gravity: Option<&Bound<'_, PyAny>>,
        inertia: &str,
        params: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let model = load_model(path, gravity, inertia, Format::ByExtension)?;
        Ok(Self::from_model(with_params(model, params)?))
    }

    /// Number of joint coordinates (= moving links).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }
    /// Tree joint names (AMBF names) in model order: the order of q, qd, tau.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().map(String::from).collect()
    }
    /// "revolute" or "prismatic" per joint, model order.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        (1..=self.model.nv)
            .map(|i| self.model.kinds[i].name())
            .collect()
    }
    /// Link names (index 0: "world"), one per link; link i is moved by joint i − 1.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.link_names.clone()
    }
    /// Every ADF body of the model (AMBF names), static ones included.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.bodies.iter().map(|b| b.name.clone()).collect()
    }
    /// Parent link index of every link (entry 0: 0).
    #[getter]
    fn parents(&self) -> Vec<usize> {
        self.model.parents.clone()
    }
    /// AMBF's active joints of the root body, in the order AMBF publishes joint states and
    /// accepts joint commands (tree and loop-closure joints alike).
    #[getter]
    fn ambf_active_joints(&self) -> Vec<String> {
        self.model.ambf_active_joints.clone()
    }
    /// Lower joint limits (rad or m; -inf when none), model order.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &self.model.lower)
    }
    /// Upper joint limits (rad or m; +inf when none), model order.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &self.model.upper)
    }
    /// Uniform gravity (m/s²), world frame.
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, self.model.gravity.as_slice())
    }
    #[getter]
    fn namespace(&self) -> String {
        self.model.namespace.clone()
    }
    #[getter]
    fn source(&self) -> String {
        self.model.source.display().to_string()
    }
    /// The kind of file the model was built from: "ADF", "URDF" or "links".
    #[getter]
    fn source_format(&self) -> &'static str {
        self.model.source_format.name()
    }
    /// Total mass (kg) of the moving links.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
    /// The loop-closing joints left out of the tree: dicts with name, kind ("revolute",
    /// "prismatic", "fixed", "p2p"), parent_link, child_link (link names).
    #[getter]
    fn loops<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.model
            .loops
            .iter()
            .map(|l| {
                let d = PyDict::new(py);
                d.set_item("name", &l.name)?;
                d.set_item(
                    "kind",
                    match l.kind {
                        ClosureKind::Revolute => "revolute",
                        ClosureKind::Prismatic => "prismatic",
                        ClosureKind::Fixed => "fixed",
                        ClosureKind::Point => "p2p",
                    },
                )?;
                d.set_item("parent_link", &self.model.link_names[l.parent_link])?;
                d.set_item("child_link", &self.model.link_names[l.child_link])?;
                d.set_item("passive", l.passive)?;
                Ok(d)
            })
            .collect()
    }
    /// The loader's and model builder's warnings (contradictions in the file).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.iter().map(|w| w.to_string()).collect()
    }
    /// Index in model order of a joint, by AMBF name, name with spaces or YAML identifier.
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        self.model.joint_index(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown joint {name:?}; the model's joints are: {}",
                self.joint_names().join(", ")
            ))
        })
    }
    /// q = 0 clamped into the joint limits.
    fn neutral<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &self.model.neutral())
    }

    /// Reorders a model-order joint array (length nv) into AMBF's active-joint order
    /// (length len(ambf_active_joints)); active joints that are not tree joints (loop
    /// closures) get `fill`.
    #[pyo3(signature = (x, fill=0.0))]
    #[allow(clippy::wrong_self_convention)]
    fn to_ambf_order<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        fill: f64,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let mut v = vec![0.0; self.model.nv];
        read_vec(x, "x", &mut v, false)?;
        let out: Vec<f64> = self
            .ambf_map()?
            .gather(&v)
            .map(|x| x.unwrap_or(fill))
            .collect();
        out_vec(py, None, &out)
    }

    /// Reorders an array in AMBF's active-joint order (length len(ambf_active_joints)) into
    /// model order (length nv); tree joints AMBF does not list (passive) get `fill`.
    #[pyo3(signature = (x, fill=0.0))]
    #[allow(clippy::wrong_self_convention)]
    fn from_ambf_order<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        fill: f64,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let na = self.model.ambf_active_joints.len();
        let mut y = vec![0.0; na];
        read_vec(x, "x", &mut y, false)?;
        let mut out = vec![fill; self.model.nv];
        self.ambf_map()?.to_model(&y, &mut out);
        out_vec(py, None, &out)
    }

    /// A human-readable summary: bodies (mass, inertia and its source, COM), joints (type,
    /// axis, limits, role), loop closures, AMBF's active-joint order and the warnings.
    fn inspect(&self) -> String {
        inspect_text(&self.model)
    }
    /// The spanning tree as URDF (loops cut; one `<body>__body` frame per ADF body).
    #[pyo3(signature = (name=None))]
    fn to_urdf(&self, name: Option<&str>) -> String {
        ambf_model::to_urdf(&self.model, name.unwrap_or(&self.default_name()))
    }
    /// The spanning tree as MuJoCo MJCF (hinge/slide joints, full inertias, gravity, 1 ms
    /// step, no contacts; loop closures as equality constraints).
    #[pyo3(signature = (name=None))]
    fn to_mjcf(&self, name: Option<&str>) -> String {
        ambf_model::to_mjcf(&self.model, name.unwrap_or(&self.default_name()))
    }

    /// Link placements oMi (world ← link i) as an (nv+1, 4, 4) array; entry 0 is the world.
    #[pyo3(signature = (q, *, out=None))]
    fn fk<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        forward_kinematics(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        out_se3_stack(py, out, &self.data.o_m_i)
    }

    /// World placement (4×4) of a body's mesh frame (what AMBF publishes as the body pose),
    /// or of a link frame, optionally offset by `point` (m, in that frame).
    #[pyo3(signature = (q, body, point=None))]
    fn body_placement<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let (link, placement) = resolve_frame(&self.model, body, point)?;
        self.read_q(q)?;
        forward_kinematics(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        out_se3(py, &(self.data.o_m_i[link] * placement))
    }

    /// World placements (4×4) of every ADF body's mesh frame, as a dict by body name.
    fn body_placements<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.read_q(q)?;
        forward_kinematics(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        let d = PyDict::new(py);
        for b in &self.model.bodies {
            d.set_item(
                &b.name,
                out_se3(py, &(self.data.o_m_i[b.link] * b.body_placement))?,
            )?;
        }
        Ok(d)
    }

    /// Frame Jacobian (6 × nv; rows: linear xyz, then angular xyz) of a body's mesh frame
    /// (or a link frame), offset by `point` (m, in that frame). `frame`: "local" (the frame's
    /// own axes), "world" (spatial velocity at the world origin, world axes) or
    /// "local_world_aligned" (velocity of the frame origin, world axes).
    #[pyo3(signature = (q, body, point=None, frame="local", *, out=None))]
    fn frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        frame: &str,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let rf = parse_frame(frame)?;
        let (link, placement) = resolve_frame(&self.model, body, point)?;
        self.read_q(q)?;
        forward_kinematics(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        let j = frame_jacobian_from_kinematics(&self.model, &mut self.data, link, &placement, rf)
            .map_err(dyn_err)?;
        out_mat(py, out, 6, j.ncols(), |r, c| j[(r, c)])
    }

    /// The velocity-product acceleration J̇q̇ (6; linear then angular) of the same frame:
    /// the frame's acceleration at q̈ = 0. "local" and "world" give the spatial acceleration
    /// in that frame; "local_world_aligned" the classical acceleration of the frame origin
    /// (world axes), so that ẍ = J q̈ + J̇q̇ with J in the same frame.
    #[pyo3(signature = (q, qd, body, point=None, frame="local"))]
    fn jdot_qd<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let rf = parse_frame(frame)?;
        let (link, placement) = resolve_frame(&self.model, body, point)?;
        self.read_q(q)?;
        self.read_qd(qd)?;
        let a = frame_acceleration_bias(
            &self.model,
            &mut self.data,
            &self.q,
            &self.qd,
            link,
            &placement,
            rf,
        )
        .map_err(dyn_err)?;
        out_vec(py, None, a.to_vec6().as_slice())
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (N·m or N), by RNEA.
    #[pyo3(signature = (q, qd, qdd, *, out=None))]
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        self.read_x(qdd, "qdd")?;
        let tau = rnea(&self.model, &mut self.data, &self.q, &self.qd, &self.x).map_err(dyn_err)?;
        out_vec(py, out, tau.as_slice())
    }

    /// Joint-space inertia matrix M(q) (nv × nv, symmetric), by CRBA.
    #[pyo3(signature = (q, *, out=None))]
    fn crba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let m = crba(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        out_dmat(py, out, m)
    }

    /// The joint-torque regressor Y(q, q̇, q̈) (nv × 10 nv): τ = Y π, linear in the ten
    /// inertial parameters of every link (`parameters`).
    #[pyo3(signature = (q, qd, qdd, *, out=None))]
    fn joint_torque_regressor<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        self.read_x(qdd, "qdd")?;
        let y = joint_torque_regressor(&self.model, &mut self.data, &self.q, &self.qd, &self.x)
            .map_err(dyn_err)?;
        out_dmat(py, out, y)
    }

    /// The inertial parameters π (10 nv): per link, in its frame, `[m, m c_x, m c_y, m c_z,
    /// I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` with I about the link origin (Pinocchio's order).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyUntypedArray>> {
        out_vec(py, None, &model_parameters(&self.model))
    }

    /// The actuation map B(q) (nv × nv): the generalized forces of effort commands u are
    /// τ = B u. The identity except on AMBF's sliders, whose effort is a pair of central
    /// forces at the two bodies' centres of mass (a couple on the joints that carry both).
    #[pyo3(signature = (q, *, out=None))]
    fn actuation_map<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let map = ActuationMap::at(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        out_dmat(py, out, &map.matrix(self.model.nv))
    }

    /// The effort commands u = B(q)⁻¹ τ whose generalized forces are τ (N·m or N): what to
    /// send AMBF so that it applies τ (e.g. τ = gravity(q)).
    #[pyo3(signature = (q, tau, *, out=None))]
    fn commands_for<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_x(tau, "tau")?;
        let map = ActuationMap::at(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        let mut u = vec![0.0; self.model.nv];
        map.solve(&self.x, &mut u).map_err(dyn_err)?;
        out_vec(py, out, &u)
    }

    /// Forward dynamics q̈ = M⁻¹(τ − C q̇ − g) (rad/s² or m/s²), by ABA.
    #[pyo3(signature = (q, qd, tau, *, out=None))]
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        self.read_x(tau, "tau")?;
        let qdd = aba(&self.model, &mut self.data, &self.q, &self.qd, &self.x).map_err(dyn_err)?;
        out_vec(py, out, qdd.as_slice())
    }

    /// Generalized gravity g(q) (N·m or N): the effort that holds the robot still at q.
    #[pyo3(signature = (q, *, out=None))]
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        let g = gravity(&self.model, &mut self.data, &self.q).map_err(dyn_err)?;
        out_vec(py, out, g.as_slice())
    }

    /// Nonlinear effects h(q, q̇) = C(q, q̇) q̇ + g(q) (N·m or N).
    #[pyo3(signature = (q, qd, *, out=None))]
    fn nle<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        let h =
            nonlinear_effects(&self.model, &mut self.data, &self.q, &self.qd).map_err(dyn_err)?;
        out_vec(py, out, h.as_slice())
    }

    /// A Coriolis matrix C(q, q̇) (nv × nv): C q̇ = h − g and Ṁ = C + Cᵀ (Ṁ − 2C skew).
    #[pyo3(signature = (q, qd, *, out=None))]
    fn coriolis<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        let c = coriolis_matrix(&self.model, &mut self.data, &self.q, &self.qd).map_err(dyn_err)?;
        out_dmat(py, out, c)
    }

    /// Task-space (operational-space) inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (6 × 6) of a frame, with J
    /// in `frame` (default "local_world_aligned"); `damping` > 0 regularizes the inverse
    /// near singularities (damped least squares).
    #[pyo3(signature = (q, body, point=None, frame="local_world_aligned", damping=0.0))]
    fn task_space_inertia<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
        frame: &str,
        damping: f64,
    ) -> PyResult<Bound<'py, PyUntypedArray>> {
        let rf = parse_frame(frame)?;
        check_scalar("damping", damping)?;
        if damping < 0.0 {
            return Err(PyValueError::new_err("damping must be non-negative"));
        }
        let (link, placement) = resolve_frame(&self.model, body, point)?;
        self.read_q(q)?;
        let l = task_space_inertia(
            &self.model,
            &mut self.data,
            &self.q,
            link,
            &placement,
            rf,
            damping,
        )
        .map_err(dyn_err)?;
        out_mat(py, None, 6, 6, |r, c| l[(r, c)])
    }

    /// Kinetic energy ½ q̇ᵀ M q̇ (J).
    fn kinetic_energy(&mut self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.read_q(q)?;
        self.read_qd(qd)?;
        kinetic_energy(&self.model, &mut self.data, &self.q, &self.qd).map_err(dyn_err)
    }
    /// Potential energy of gravity (J), zero at the world origin.
    fn potential_energy(&mut self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        self.read_q(q)?;
        potential_energy(&self.model, &mut self.data, &self.q).map_err(dyn_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "<ambf_force.Model {:?}: {} joints, {} loop closures, {:.3} kg>",
            self.model.source.display().to_string(),
            self.model.nv,
            self.model.loops.len(),
            self.model.total_mass()
        )
    }
}

impl PyModel {
    fn default_name(&self) -> String {
        self.model
            .source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "robot".into())
    }
}
