//! The model layer: an immutable rigid-body model built from an AMBF description.
//!
//! A spanning tree grown from the static bodies (the world) along the file's joints, in the
//! style of Pinocchio's `Model`: link 0 is the world, links `1..=n` each have one 1-DOF joint
//! whose motion is a rotation about (revolute) or a translation along (prismatic) the local
//! z axis of the link frame; fixed joints are merged into their parent link; the joints left
//! out of the tree are loop closures. Joint coordinates follow AMBF's sign and zero.
//! URDF files build the same kind of model ([`Model::from_urdf`]).
#![warn(missing_docs)]

pub mod active;
mod actuation;
mod body_damping;
mod build_adf;
mod build_urdf;
mod error;
mod export_mjcf;
mod export_urdf;
mod frame;
mod joint;
mod joint_map;
mod load;
mod loops;
mod model;

pub use actuation::{EffortApplication, LinkPoint};
pub use body_damping::damping_factor;
pub use build_adf::{build_model, BuildOptions};
pub use build_urdf::{build_from_urdf, UrdfOptions};
pub use error::ModelError;
pub use export_mjcf::{to_mjcf, to_mjcf_closed, MJCF_MAX_CLOSURE_GAP};
pub use export_urdf::to_urdf;
pub use frame::{BodyFrame, FrameId};
pub use joint::{JointInfo, JointKind};
pub use joint_map::{JointMap, JointMapError};
pub use load::is_urdf;
pub use loops::{ClosureKind, LoopClosure};
pub use model::{LinkSpec, Model, SourceFormat};
