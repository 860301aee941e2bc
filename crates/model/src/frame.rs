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
    pub adf_index: usize,
    /// The link carrying this body (0 = world for static bodies).
    pub link: usize,
    /// The body (mesh) frame in the link frame: what AMBF publishes as the body pose.
    pub body_placement: Se3,
    /// The COM frame (Bullet's rigid-body frame) in the link frame.
    pub com_placement: Se3,
    pub mass: f64,
    /// Rotational inertia about the COM in COM-frame axes.
    pub inertia: Mat3,
    pub inertia_source: InertiaSource,
    pub com_source: ComSource,
    /// Bullet damping factors (per second, clamped to [0, 1]).
    pub damping_linear: f64,
    pub damping_angular: f64,
}
