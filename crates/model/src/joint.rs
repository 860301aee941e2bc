//! Tree joints: 1-DOF motions about / along the local z axis of the child link frame.
use ambf_description::{JointType, Pid};

/// The motion of a tree joint, always along the z axis of the child link frame
/// (the model chooses link frames so that this holds for every 1-DOF joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about z: motion subspace S = (0, e_z).
    Revolute,
    /// Translation along z: motion subspace S = (e_z, 0).
    Prismatic,
}

/// What the model keeps of an ADF joint that became a tree joint.
#[derive(Clone, Debug)]
pub struct JointInfo {
    /// AMBF's joint name (spaces removed).
    pub name: String,
    /// The YAML identifier.
    pub id: String,
    /// Index into the description's joint list.
    pub adf_index: usize,
    pub adf_type: JointType,
    /// AMBF names of the parent and child bodies.
    pub parent_body: String,
    pub child_body: String,
    /// ADF `passive` (communication only).
    pub passive: bool,
    pub damping: f64,
    pub max_motor_impulse: f64,
    pub controller: Option<Pid>,
}

impl JointInfo {
    /// A joint record with only a name (for the world entry and programmatic models).
    pub fn placeholder(name: &str) -> Self {
        Self {
            name: name.to_string(),
            id: name.to_string(),
            adf_index: usize::MAX,
            adf_type: JointType::Revolute,
            parent_body: String::new(),
            child_body: String::new(),
            passive: true,
            damping: 0.0,
            max_motor_impulse: 0.0,
            controller: None,
        }
    }
}
