//! What can go wrong between us and a ROS 1 peer.
use ambf_simulation::PlantError;

/// A bridge error: the master, a topic, a peer's messages or its timing.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The ROS master could not be reached or refused us.
    #[error("ROS master {uri}: {message}")]
    Master {
        /// The master's URI.
        uri: String,
        /// What failed.
        message: String,
    },
    /// A publisher or subscriber could not be set up.
    #[error("topic {topic}: {message}")]
    Topic {
        /// The topic.
        topic: String,
        /// What failed.
        message: String,
    },
    /// The peer did not answer in time.
    #[error("{0}")]
    Timeout(String),
    /// The peer's messages do not fit the model.
    #[error("{0}")]
    Mismatch(String),
    /// Options no bridge can run with.
    #[error("{0}")]
    Invalid(String),
    /// The built-in simulator behind `serve` failed.
    #[error("{0}")]
    Simulation(#[from] ambf_simulation::SimError),
    /// The plant behind a CRTK arm failed.
    #[error("{0}")]
    Plant(#[from] PlantError),
}

impl From<BridgeError> for PlantError {
    fn from(e: BridgeError) -> Self {
        match e {
            BridgeError::Simulation(s) => PlantError::Simulation(s),
            BridgeError::Plant(p) => p,
            other => PlantError::Link(other.to_string()),
        }
    }
}
