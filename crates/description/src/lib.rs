//! The description layer: an AMBF Description Format (ADF) file read exactly as AMBF 2.0
//! reads it (see `docs/adf.md`), turned into typed bodies and joints whose frames are
//! the ones AMBF hands to Bullet. Nothing here knows about dynamics.
//!
//! Entry points: [`load_adf`] and [`load_adf_str`]; URDF files: [`load_urdf`] and
//! [`load_urdf_str`].
#![warn(missing_docs)]

mod types;
pub use types::*;

mod body;
pub mod frames;
pub mod inertia;
pub mod input_file;
mod joint;
mod load;
pub mod mesh;
pub mod paths;
mod urdf_parse;
mod yaml;

pub use load::{load_adf, load_adf_str};
pub use urdf_parse::{
    load_urdf, load_urdf_str, UrdfDynamics, UrdfError, UrdfInertial, UrdfJoint, UrdfJointType,
    UrdfLimit, UrdfLink, UrdfMimic, UrdfOrigin, UrdfRobot,
};
