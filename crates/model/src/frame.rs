//! Body frames: where each ADF body (its mesh frame and its COM frame) sits on a link.
use ambf_description::{ComSource, InertiaSource};
use ambf_spatial::{Mat3, Se3};

/// Index into [`crate::Model::bodies`].
pub type FrameId = usize;

/// An ADF body as placed on the model: the link that carries it and the constant placements
/// of its body (mesh) frame and its COM (inertial) frame in that link frame.
#[derive(Clone, Debug)]
pub struct BodyFrame {
    /// AMBF's name (spaces removed).
    pub name: String,
    /// The YAML identifier.
    pub id: String,
    /// Index into the description's body list ([`ambf_description::AdfModel::bodies`]).
    pub adf_index: usize,
    /// The link carrying this body (0 = world for static bodies).
    pub link: usize,
    /// The body (mesh) frame in the link frame: what AMBF publishes as the body pose.
    pub body_placement: Se3,
    /// The COM frame (Bullet's rigid-body frame) in the link frame.
    pub com_placement: Se3,
    /// Mass (kg; 0 for a static body).
    pub mass: f64,
    /// Rotational inertia about the COM in COM-frame axes (kg m²).
    pub inertia: Mat3,
    /// Where the inertia came from.
    pub inertia_source: InertiaSource,
    /// Where the COM frame came from.
    pub com_source: ComSource,
    /// Bullet's linear damping factor (per second, clamped to [0, 1]): the COM velocity
    /// becomes `v·(1 − d)^dt` each step (docs/stepping.md §3).
    pub damping_linear: f64,
    /// Bullet's angular damping factor (per second, clamped to [0, 1]), as `damping_linear`
    /// for the angular velocity.
    pub damping_angular: f64,
    /// ADF `passive: true`: AMBF gives the body no ROS topics (physics unchanged).
    pub passive: bool,
}
