//! The typed result of loading an ADF file. These are the *interpreted* values, i.e. what AMBF
//! builds (COM frames, frames A and B in COM coordinates, the inertia it uses), plus the raw
//! values a user may want to see.
use ambf_spatial::{Mat3, Se3, Vec3};
use std::fmt;
use std::path::PathBuf;

/// Where something came from: file, 1-based line and column.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct SourceLoc {
    /// The file as given to the loader.
    pub file: PathBuf,
    /// 1-based line (0 for the whole file).
    pub line: usize,
    /// 1-based column (0 for the whole file).
    pub column: usize,
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)
    }
}

/// How the inertia of bodies without an `inertia` key is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InertiaMode {
    /// AMBF's own estimate: a solid box of the collision AABB in the COM frame (docs/adf.md §3.5).
    #[default]
    Ambf,
    /// Volume integration of the closed collision mesh at the given mass (physical, unlike AMBF's).
    Mesh,
}

impl InertiaMode {
    /// Every spelling [`InertiaMode::from_str`](std::str::FromStr) accepts.
    pub const NAMES: [&'static str; 2] = ["ambf", "mesh"];
}

impl std::str::FromStr for InertiaMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ambf" => Ok(Self::Ambf),
            "mesh" => Ok(Self::Mesh),
            _ => Err(format!("inertia must be 'ambf' or 'mesh', got {s:?}")),
        }
    }
}

/// Options for [`load_adf`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// How bodies without an `inertia` key get one.
    pub inertia: InertiaMode,
    /// User gravity override: replaces the world, model and body gravity of every body.
    pub gravity: Option<Vec3>,
}

/// Where the inertia of a body came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InertiaSource {
    /// The file's `inertia` key.
    Given,
    /// AMBF's AABB-box estimate (what AMBF itself uses).
    AmbfEstimate,
    /// Volume integration of the collision mesh ([`InertiaMode::Mesh`]).
    MeshVolume,
    /// A static body (mass 0): no inertia.
    Static,
}

/// Where the inertial offset (COM frame) of a body came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComSource {
    /// The file's `inertial offset` key.
    Given,
    /// AMBF's estimate: the plain mean of the de-duplicated collision-mesh vertices.
    VertexMean,
    /// No offset given and no mesh: identity.
    Identity,
    /// The centroid from volume integration ([`InertiaMode::Mesh`], when no offset is given).
    MeshVolume,
}

/// `collision mesh type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CollisionMeshType {
    /// `CONCAVE_MESH` / `TRIMESH` (the default): a GImpact triangle mesh.
    #[default]
    ConcaveMesh,
    /// `CONVEX_HULL`: its AABB carries Bullet's 0.04 m hull margin (docs/adf.md §3.5).
    ConvexHull,
    /// `CONVEX_MESH`.
    ConvexMesh,
    /// `POINT_CLOUD`.
    PointCloud,
}

/// A rigid body as AMBF builds it.
#[derive(Clone, Debug)]
pub struct Body {
    /// The YAML identifier, e.g. `BODY OutPitch Shoulder`.
    pub id: String,
    /// AMBF's name: the `name` value with all spaces removed, e.g. `OutPitchShoulder`.
    pub name: String,
    /// Where the body's mapping starts in the file.
    pub loc: SourceLoc,
    /// Mass in kg (`mass: 0` = static).
    pub mass: f64,
    /// World pose of the body (mesh) frame at load time (`location`).
    pub location: Se3,
    /// `T_ib`: the inertial (COM) frame in the body frame (`inertial offset`, or estimated).
    pub inertial_offset: Se3,
    /// Where `inertial_offset` came from.
    pub com_source: ComSource,
    /// Rotational inertia about the COM, in the inertial (COM) frame axes (kg m²). Diagonal for
    /// given and AMBF-estimated inertias (the file's `ix, iy, iz`); a full tensor for
    /// [`InertiaMode::Mesh`].
    pub inertia: Mat3,
    /// Where `inertia` came from.
    pub inertia_source: InertiaSource,
    /// `scale` (default 1): multiplies the collision mesh and the joint pivots, not the
    /// inertial offset (docs/adf.md §3.6).
    pub scale: f64,
    /// The gravity this body feels (world default −9.81 z, model and body overrides, user override).
    pub gravity: Vec3,
    /// Bullet's linear damping factor (`damping.linear`, default 0.04), clamped to [0, 1].
    pub damping_linear: f64,
    /// Bullet's angular damping factor (`damping.angular`, default 0.1), clamped to [0, 1].
    pub damping_angular: f64,
    /// The resolved collision mesh file, if the body has one.
    pub collision_mesh: Option<PathBuf>,
    /// `collision mesh type`.
    pub collision_mesh_type: CollisionMeshType,
    /// `collision margin` (m, default 0.001): widens the AABB of AMBF's inertia estimate.
    pub collision_margin: f64,
    /// ADF `passive` (communication only).
    pub passive: bool,
}

impl Body {
    /// `true` for a static body (`mass: 0`).
    pub fn is_static(&self) -> bool {
        self.mass == 0.0
    }
    /// World pose of the COM (Bullet) frame at load time: `T_b · T_ib`.
    pub fn com_pose(&self) -> Se3 {
        self.location * self.inertial_offset
    }
}

/// The joint types this project supports. (Springs, cone twist and six-dof joints are rejected
/// at load time with a "not supported yet" error naming the joint.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// `revolute`, `hinge`, `continuous`: rotation about the z axis of frame A.
    Revolute,
    /// `prismatic`, `slider`: translation along the x axis of frame A.
    Prismatic,
    /// `fixed`.
    Fixed,
    /// `p2p`: a ball joint through the pivots; axes and offsets ignored.
    P2p,
}

/// A joint PID block (`controller {P, I, D}`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid {
    /// Proportional gain (`P`).
    pub p: f64,
    /// Integral gain (`I`).
    pub i: f64,
    /// Derivative gain (`D`).
    pub d: f64,
}

/// A joint as AMBF builds it.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The YAML identifier, e.g. `JOINT OutPitch Shoulder-ArmParallel`.
    pub id: String,
    /// AMBF's name (the `name` with spaces removed).
    pub name: String,
    /// Where the joint's mapping starts in the file.
    pub loc: SourceLoc,
    /// The parent body: an index into [`AdfModel::bodies`].
    pub parent: usize,
    /// The child body: an index into [`AdfModel::bodies`].
    pub child: usize,
    /// The joint's type.
    pub joint_type: JointType,
    /// Frame A in the parent's COM frame, exactly as `afJoint::createFromAttribs` builds it.
    pub frame_a: Se3,
    /// Frame B in the child's COM frame.
    pub frame_b: Se3,
    /// The parent pivot (m, scaled by the parent's `scale`) in the parent's COM frame
    /// (docs/adf.md §4.2).
    pub parent_pivot: Vec3,
    /// The parent axis (unit) in the parent's COM frame.
    pub parent_axis: Vec3,
    /// The child pivot (m, scaled by the child's `scale`) in the child's COM frame.
    pub child_pivot: Vec3,
    /// The child axis (unit) in the child's COM frame.
    pub child_axis: Vec3,
    /// `offset` / `child offset` (rad): turns the child about the joint axis at q = 0
    /// (docs/adf.md §4.4).
    pub child_offset: f64,
    /// `joint offset` (rad): turns frames A and B together, so it cancels for these types.
    pub joint_offset: f64,
    /// `(low, high)`, only when both are given.
    pub limits: Option<(f64, f64)>,
    /// ADF `passive` (communication only: not in the root's active joint list).
    pub passive: bool,
    /// `damping` (ignored by AMBF 2.0 for revolute and prismatic joints; kept for display).
    pub damping: f64,
    /// `max motor impulse` (default 0.1): AMBF's motor bound per 1 ms step; kept, unused
    /// (joints are driven by effort only).
    pub max_motor_impulse: f64,
    /// The `controller {P, I, D}` block, if given; kept, unused.
    pub controller: Option<Pid>,
    /// `joint erp` (default 0.1): the constraint's Baumgarte parameter; read, but the soft
    /// loop closure uses one set for all closures (docs/adf.md §4.8).
    pub erp: f64,
    /// `joint cfm` (default 0.1): the constraint's force mixing; read, unused like `erp`.
    pub cfm: f64,
}

/// A warning about the file (it loads, but something is off).
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// Where in the file.
    pub loc: SourceLoc,
    /// The object (`BODY x` / `JOINT y`), or empty for the file.
    pub object: String,
    /// What is off.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.object.is_empty() {
            write!(f, "{}: warning: {}", self.loc, self.message)
        } else {
            write!(
                f,
                "{}: warning: {}: {}",
                self.loc, self.object, self.message
            )
        }
    }
}

/// A loaded ADF model file.
#[derive(Clone, Debug)]
pub struct AdfModel {
    /// The file it was loaded from.
    pub path: PathBuf,
    /// The file's `namespace`, or empty.
    pub namespace: String,
    /// Bodies in the order of the file's `bodies` list.
    pub bodies: Vec<Body>,
    /// Joints in the order of the file's `joints` list.
    pub joints: Vec<Joint>,
    /// What the loader found off in the file (it loaded anyway).
    pub warnings: Vec<Warning>,
}

/// An error while loading, naming the file, the line and the object. `Display` is
/// `file:line:column: object: message` (the object left out when empty).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct AdfError {
    /// Where in the file (line and column 0 for the whole file).
    pub loc: SourceLoc,
    /// The object (`BODY x` / `JOINT y`), or empty.
    pub object: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for AdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.object.is_empty() {
            write!(f, "{}: {}", self.loc, self.message)
        } else {
            write!(f, "{}: {}: {}", self.loc, self.object, self.message)
        }
    }
}
