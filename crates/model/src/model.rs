//! The immutable model.
use crate::{BodyFrame, EffortApplication, FrameId, JointInfo, JointKind, LoopClosure};
use ambf_description::Warning;
use ambf_spatial::{Inertia, Se3, Vec3};
use std::path::PathBuf;

/// The kind of description a [`Model`] was built from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceFormat {
    /// An AMBF Description Format (YAML) file.
    Adf,
    /// A URDF file.
    Urdf,
    /// Explicit links ([`Model::from_links`]).
    Links,
}

impl SourceFormat {
    /// A short name for messages (`ADF`, `URDF`, `links`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Adf => "ADF",
            Self::Urdf => "URDF",
            Self::Links => "links",
        }
    }
}

/// A rigid-body tree with loop closures (Pinocchio's `Model`): index 0 is the world; link
/// `i ≥ 1` hangs from `parents[i] < i` through joint i (`kinds[i]`). Arrays indexed by link
/// have length `n + 1` (entry 0 unused for joint data).
///
/// Coordinates, as Pinocchio's `idx_q`/`idx_v`: joint i's position coordinates are
/// `q[idx_q[i] .. idx_q[i] + kinds[i].nq()]` and its velocity coordinates (entries of q̇, q̈,
/// τ, rows and columns of M, columns of a Jacobian) `v[idx_v[i] .. idx_v[i] + kinds[i].nv()]`,
/// in link order; `q` has `nq = Σ nq_i` entries and `v` has `nv = Σ nv_i`. Algorithms reach a
/// joint's coordinates only through `idx_q`/`idx_v`. Every joint has one coordinate today, so
/// `idx_q[i] = idx_v[i] = i − 1` and `nq = nv = n`; loops over links still run `1..=nv`.
#[derive(Clone, Debug)]
pub struct Model {
    /// The file the model was built from.
    pub source: PathBuf,
    /// The kind of that file.
    pub source_format: SourceFormat,
    /// The ADF namespace (e.g. `/ambf/env/mtm/`).
    pub namespace: String,
    /// Number of position coordinates (the length of q).
    pub nq: usize,
    /// Number of velocity coordinates (the length of q̇, q̈, τ); = number of moving links.
    pub nv: usize,
    /// Per link, its parent link (`parents[i] < i`; entry 0, the world, is 0).
    pub parents: Vec<usize>,
    /// Per link, the type of the joint that moves it (entry 0 unused).
    pub kinds: Vec<JointKind>,
    /// Per link, the first index of its joint's coordinates in q (entry 0 unused).
    pub idx_q: Vec<usize>,
    /// Per link, the first index of its joint's coordinates in v = q̇ (entry 0 unused).
    pub idx_v: Vec<usize>,
    /// Placement of link i's joint frame (at q = 0) in the parent link frame.
    pub joint_placements: Vec<Se3>,
    /// Spatial inertia of link i in its own frame (all bodies merged onto it).
    pub inertias: Vec<Inertia>,
    /// Tree joints, one per link (entry 0 is a placeholder for the world).
    pub joints: Vec<JointInfo>,
    /// Link names: the AMBF name of the body the joint moves (entry 0: "world").
    pub link_names: Vec<String>,
    /// Lower joint limits (rad or m; −∞ when the file gives none), per position coordinate
    /// (length nq).
    pub lower: Vec<f64>,
    /// Upper joint limits (rad or m; +∞ when the file gives none), length nq.
    pub upper: Vec<f64>,
    /// Uniform gravity (m/s²) in the world frame.
    pub gravity: Vec3,
    /// Every ADF body of the model with its placement on a link.
    pub bodies: Vec<BodyFrame>,
    /// Loop-closing joints (not part of the tree dynamics).
    pub loops: Vec<LoopClosure>,
    /// AMBF names of the bodies left out because no joint reaches them.
    pub unreached_bodies: Vec<String>,
    /// AMBF's active-joint order of the root body (what it publishes and accepts commands
    /// for), as AMBF joint names; tree and closure joints alike.
    pub ambf_active_joints: Vec<String>,
    /// The AMBF name of the root body that reports and takes those joints (its topics are
    /// `NAMESPACE ROOT /State` and `/Command`); empty when the model has none.
    pub ambf_root: String,
    /// The loader's and the builder's warnings about the file.
    pub warnings: Vec<Warning>,
    /// Per coordinate, how its effort command acts on the bodies (AMBF's sliders push at the
    /// two bodies' COMs; see [`EffortApplication`]).
    pub effort_application: Vec<EffortApplication>,
}

impl Model {
    /// Joint (coordinate) names in model order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().skip(1).map(|j| j.name.as_str())
    }
    /// Coordinate index of a joint, by AMBF name (`baselink-yawlink`), by the name as written
    /// in the file with its spaces (`base link-yaw link`), or by YAML identifier
    /// (`JOINT base link-yaw link`).
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        let squeezed: String = name.chars().filter(|c| *c != ' ').collect();
        self.joints
            .iter()
            .skip(1)
            .position(|j| j.name == name || j.id == name || j.name == squeezed)
    }
    /// Index of an ADF body by AMBF name (`toollink`), by the name as written in the file with
    /// its spaces (`tool link`), or by YAML identifier (`BODY tool link`) — the spellings
    /// [`Model::joint_index`] accepts.
    pub fn body_index(&self, name: &str) -> Option<FrameId> {
        let squeezed: String = name.chars().filter(|c| *c != ' ').collect();
        self.bodies
            .iter()
            .position(|b| b.name == name || b.id == name)
            .or_else(|| self.bodies.iter().position(|b| b.name == squeezed))
    }
    /// The body a tool frame is on unless one is named: the last link's own body (the one
    /// its joint moves and that gives the link its name), else any body on the last link.
    pub fn default_tool_body(&self) -> FrameId {
        let link = self.nv;
        self.bodies
            .iter()
            .position(|b| b.link == link && self.link_names.get(link) == Some(&b.name))
            .or_else(|| self.bodies.iter().position(|b| b.link == link))
            .unwrap_or(0)
    }
    /// Link index of a link name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.link_names.iter().position(|n| n == name)
    }
    /// The same model with every link's mass, first moment and rotational inertia scaled by
    /// `scale` (COMs unchanged): a controller's model with a mass error, for robustness
    /// experiments.
    pub fn with_mass_scale(&self, scale: f64) -> Model {
        let mut m = self.clone();
        for i in m.inertias.iter_mut().skip(1) {
            i.mass *= scale;
            i.h *= scale;
            i.rot *= scale;
        }
        m
    }
    /// Total mass of the moving links.
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().skip(1).map(|i| i.mass).sum()
    }
    /// `true` when link `a` is `b` or one of its ancestors.
    pub fn supports(&self, a: usize, b: usize) -> bool {
        let mut j = b;
        loop {
            if j == a {
                return true;
            }
            if j == 0 {
                return false;
            }
            j = self.parents[j];
        }
    }
    /// The first joint (coordinate index) whose value in `q` lies outside its limits by more
    /// than 1e-12 (slack for values read back from text), if any.
    pub fn limit_violation(&self, q: &[f64]) -> Option<usize> {
        (0..self.nv.min(q.len()))
            .find(|&k| q[k] < self.lower[k] - 1e-12 || q[k] > self.upper[k] + 1e-12)
    }
    /// The q = 0 configuration clamped into the joint limits.
    pub fn neutral(&self) -> Vec<f64> {
        (0..self.nq)
            .map(|i| 0.0_f64.clamp(self.lower[i], self.upper[i]))
            .collect()
    }
}

/// The coordinate offsets of a tree's joints ([`Model::idx_q`], [`Model::idx_v`]) and their
/// totals.
pub(crate) struct CoordinateOffsets {
    pub idx_q: Vec<usize>,
    pub idx_v: Vec<usize>,
    pub nq: usize,
    pub nv: usize,
}

impl CoordinateOffsets {
    /// Offsets of the joints `kinds[1..]` in link order (`kinds[0]` is the world's entry):
    /// `idx_q[i] = Σ_{k<i} nq_k`, `idx_v[i] = Σ_{k<i} nv_k`.
    pub fn of(kinds: &[JointKind]) -> Self {
        let (mut idx_q, mut idx_v) = (vec![0], vec![0]);
        let (mut nq, mut nv) = (0, 0);
        for kind in kinds.iter().skip(1) {
            idx_q.push(nq);
            idx_v.push(nv);
            nq += kind.nq();
            nv += kind.nv();
        }
        Self {
            idx_q,
            idx_v,
            nq,
            nv,
        }
    }
}

/// A link to add to a programmatically built tree ([`Model::from_links`]).
#[derive(Clone, Debug)]
pub struct LinkSpec {
    /// The link's name; its joint is named `joint_{name}`.
    pub name: String,
    /// Parent link index (0 = world); must be smaller than this link's own index.
    pub parent: usize,
    /// The type of the joint that moves the link.
    pub kind: JointKind,
    /// The joint frame at q = 0 in the parent link frame.
    pub joint_placement: Se3,
    /// The link's inertia in its own frame.
    pub inertia: Inertia,
    /// The joint's `(lower, upper)` limits (rad or m).
    pub limits: (f64, f64),
}

impl Model {
    /// A tree model from explicit links (for tests, benchmarks and hand-made mechanisms).
    /// Link k of `links` becomes link k + 1; each link carries one body frame at its origin.
    pub fn from_links(links: &[LinkSpec], gravity: Vec3) -> Result<Model, String> {
        let n = links.len();
        let mut m = Model {
            source: PathBuf::new(),
            source_format: SourceFormat::Links,
            namespace: String::new(),
            nq: 0,
            nv: 0,
            parents: vec![0],
            kinds: vec![JointKind::Revolute],
            idx_q: vec![0],
            idx_v: vec![0],
            joint_placements: vec![Se3::identity()],
            inertias: vec![Inertia::zero()],
            joints: vec![JointInfo::placeholder("universe")],
            link_names: vec!["world".into()],
            lower: Vec::with_capacity(n),
            upper: Vec::with_capacity(n),
            gravity,
            bodies: Vec::with_capacity(n),
            loops: Vec::new(),
            unreached_bodies: Vec::new(),
            ambf_active_joints: links.iter().map(|l| format!("joint_{}", l.name)).collect(),
            ambf_root: "world".into(),
            warnings: Vec::new(),
            effort_application: vec![EffortApplication::Generalized; n],
        };
        for (k, l) in links.iter().enumerate() {
            if l.parent > k {
                return Err(format!(
                    "link '{}' (index {}) names parent {} that comes after it",
                    l.name,
                    k + 1,
                    l.parent
                ));
            }
            m.parents.push(l.parent);
            m.kinds.push(l.kind);
            m.joint_placements.push(l.joint_placement);
            m.inertias.push(l.inertia);
            let mut j = JointInfo::placeholder(&format!("joint_{}", l.name));
            j.parent_body = m.link_names[l.parent].clone();
            j.child_body = l.name.clone();
            j.passive = false;
            m.joints.push(j);
            m.link_names.push(l.name.clone());
            m.lower.push(l.limits.0);
            m.upper.push(l.limits.1);
            m.bodies.push(BodyFrame {
                name: l.name.clone(),
                id: l.name.clone(),
                adf_index: k,
                link: k + 1,
                body_placement: Se3::identity(),
                com_placement: Se3::from_translation(l.inertia.com()),
                mass: l.inertia.mass,
                inertia: l.inertia.inertia_at_com(),
                inertia_source: ambf_description::InertiaSource::Given,
                com_source: ambf_description::ComSource::Given,
                damping_linear: 0.0,
                damping_angular: 0.0,
                passive: false,
            });
        }
        let offsets = CoordinateOffsets::of(&m.kinds);
        (m.idx_q, m.idx_v, m.nq, m.nv) = (offsets.idx_q, offsets.idx_v, offsets.nq, offsets.nv);
        Ok(m)
    }
}

impl Model {
    /// Loads an ADF file and builds its model (see [`ambf_description::load_adf`] and
    /// [`crate::build_model`]).
    pub fn from_adf(
        path: &std::path::Path,
        opts: &ambf_description::LoadOptions,
    ) -> Result<Model, crate::ModelError> {
        let adf = ambf_description::load_adf(path, opts)?;
        crate::build_model(&adf, &crate::BuildOptions::default())
    }
}
