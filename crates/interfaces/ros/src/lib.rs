//! The ROS 1 layer of ambf-force: AMBF 2.0's messages, CRTK's and the standard ones, typed in
//! Rust, for talking to AMBF and to dVRK arms over CRTK through native ROS 1 (TCPROS): the
//! AMBF plant and `serve` (AMBF's topics), the CRTK plant and `serve_crtk` (CRTK's).
//!
//! This first slice holds the message types and AMBF's topic names. The types are generated
//! at build time by roslibrust's codegen from the `.msg` files in this crate's `msg/` folder
//! (one folder per ROS package), each with the ROS 1 MD5 sum and full definition a ROS 1
//! peer checks when it connects; `tests/md5_genmsg.rs` checks those sums against ROS's own
//! generator (genmsg), and `tests/rospy_roundtrip.rs` talks to rospy through a real master.
//!
//! A node, a publisher and a subscriber come from [`roslibrust::ros1::NodeHandle`] (see this
//! crate's README):
//!
//! ```no_run
//! use ambf_force_ros::{ambf_msgs, topics};
//! # async fn run() -> Result<(), Box<dyn std::error::Error>> {
//! let nh = ambf_force_ros::roslibrust::ros1::NodeHandle::new("http://127.0.0.1:11311", "ambf_force").await?;
//! let mut state = nh
//!     .subscribe::<ambf_msgs::RigidBodyState>(&topics::state("/ambf/env/", "base"), 1)
//!     .await?;
//! let command = nh
//!     .advertise::<ambf_msgs::RigidBodyCmd>(&topics::command("/ambf/env/", "base"), 1, false)
//!     .await?;
//! if let Some(Ok(s)) = state.next().await {
//!     let cmd = ambf_msgs::RigidBodyCmd {
//!         joint_cmds: vec![0.0; s.joint_names.len()],
//!         joint_cmds_types: vec![ambf_msgs::RigidBodyCmd::TYPE_FORCE; s.joint_names.len()],
//!         ..Default::default()
//!     };
//!     command.publish(&cmd).await?;
//! }
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

mod ambf_plant;
pub mod crtk;
mod crtk_plant;
mod crtk_serve;
mod error;
mod link;
mod node;
mod serve;
mod stats;

pub use ambf_plant::{check_gravity, AmbfOptions, AmbfPlant, AMBF_PHYSICS_STEP};
pub use crtk_plant::{CrtkOptions, CrtkPlant};
pub use crtk_serve::{serve_crtk, CrtkServeOptions, CrtkServeReport};
pub use error::BridgeError;
pub use link::LinkReport;
pub use node::{master_uri_from_env, Ros};
pub use serve::{serve, ServeOptions, ServeReport};
pub use stats::LatencyHistogram;

/// The re-exported roslibrust, so that users of this crate name the same version's node,
/// traits and time types as the generated messages.
pub use roslibrust;

/// The generated message types: one module per ROS package under `msg/`.
///
/// Each struct implements [`roslibrust::RosMessageType`]; its `DESCRIPTION` holds the ROS
/// type name (`ambf_msgs/RigidBodyCmd`), the ROS 1 MD5 sum and the full definition.
/// A message's constants (`RigidBodyCmd::TYPE_FORCE`, …) are associated constants.
#[allow(missing_docs, unused_imports, clippy::all)]
pub mod msg {
    include!(concat!(env!("OUT_DIR"), "/messages.rs"));
}

pub use msg::{ambf_msgs, crtk_msgs, geometry_msgs, sensor_msgs, std_msgs, MESSAGE_REGISTRY};

/// AMBF 2.0's topic names: an object `NAME` under namespace `NS` (AMBF's default is
/// `/ambf/env/`) publishes its state on `NS NAME /State` and reads commands from
/// `NS NAME /Command`.
pub mod topics {
    /// AMBF's default namespace for the objects of an ADF file.
    pub const DEFAULT_NAMESPACE: &str = "/ambf/env/";

    fn join(namespace: &str, name: &str, leaf: &str) -> String {
        let namespace = namespace.trim_end_matches('/');
        let name = name.trim_matches('/');
        format!("{namespace}/{name}/{leaf}")
    }

    /// The topic on which AMBF publishes the state of object `name` (a `RigidBodyState`,
    /// `ObjectState` or, for `World`, `WorldState`).
    pub fn state(namespace: &str, name: &str) -> String {
        join(namespace, name, "State")
    }

    /// The topic from which AMBF reads the commands of object `name` (a `RigidBodyCmd`,
    /// `ObjectCmd` or, for `World`, `WorldCmd`).
    pub fn command(namespace: &str, name: &str) -> String {
        join(namespace, name, "Command")
    }
}

#[cfg(test)]
mod tests {
    use super::topics;

    #[test]
    fn topic_names_follow_ambf() {
        assert_eq!(
            topics::state(topics::DEFAULT_NAMESPACE, "World"),
            "/ambf/env/World/State"
        );
        assert_eq!(
            topics::command("/ambf/env", "/psm/baselink"),
            "/ambf/env/psm/baselink/Command"
        );
    }
}
