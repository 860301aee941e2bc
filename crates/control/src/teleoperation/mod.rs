//! Bilateral teleoperation: a master arm (the MTM) drives a slave arm (the PSM), and what the
//! slave touches comes back to the operator's hand.
//!
//! - [`mapping`]: the dVRK's mapping of master motion onto the slave through the camera
//!   frame, with motion and force scales, and the clutch.
//! - [`bilateral`]: the coupling of the two tools over the channel, position–position or
//!   force-reflecting, with the passivity layer.
//! - [`delay`]: the communication channel of fixed delay between the two sides.
//! - [`passivity`]: the time-domain passivity observer and controller that keep the delayed
//!   two-port from generating energy.
pub mod bilateral;
pub mod delay;
pub mod mapping;
pub mod passivity;

pub use bilateral::{
    tool_mobility, tool_state, Architecture, Bilateral, BilateralOutput, BilateralSettings,
    Coupling, TankSettings, ToolState,
};
pub use delay::DelayLine;
pub use mapping::{Clutch, EngageRefused, TeleopMapping};
pub use passivity::{EnergyTank, PortEnergy, PortEnergyMeter};
