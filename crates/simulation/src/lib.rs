//! Fixed-step simulation of AMBF robots in reduced coordinates, with AMBF 2.0 / Bullet's
//! stepping semantics (docs/stepping.md): a 1 ms step, body damping `v ← v·(1 − d)^dt` of each
//! body's COM twist with the acceleration at the undamped velocity, semi-implicit Euler, one step of
//! command latency, hinge/slider limits as inelastic stops; plus external wrenches, compliant
//! obstacles with probe points and simulated force/torque sensors. Loop mechanisms (the
//! MTM, PSM, ECM) run with their loops cut, rigidly closed ([`LoopMode::Exact`]: coordinate
//! partitioning on the actuated joints) or closed as AMBF does ([`LoopMode::Soft`]: a
//! Baumgarte/CFM impulse per step), with every other feature unchanged.
//!
//! Against AMBF's own recordings of the KUKA (tests/data) the default options stay within
//! 9.5e-4 rad of its free fall under gravity up to its first joint limit (0.539 s) and
//! 1.1e-4 rad of an effort step (to 0.278 s), both recorded with Bullet's solver converged (200
//! iterations); against AMBF's default 10 iterations the error is the solver's (1.5e-4 rad
//! in the first 0.1 s, 2.1e-3 by the limit: the 10-iteration PGS solver reaches the exact
//! joint-space acceleration only after ~50 steps, `examples/ambf_variants.rs`). That solver
//! is restated in [`BulletPlant`] (`ambf_algorithms::bullet`): AMBF's own maximal-coordinate
//! step, which follows the recordings of either solver to 4e-7 rad.
//!
//! ```no_run
//! # use ambf_simulation::{Simulator, SimOptions};
//! # fn demo(model: ambf_model::Model) -> Result<(), ambf_simulation::SimError> {
//! let n = model.nv;
//! let mut sim = Simulator::new(model, SimOptions::default());
//! for _ in 0..1000 {
//!     sim.step(&vec![0.0; n])?;
//! }
//! let e = sim.energy(); // T + V (uses the simulator's workspace, hence &mut)
//! println!("q(1 s) = {:?}, E = {e}", sim.q());
//! # Ok(()) }
//! ```
#![warn(missing_docs)]

mod bullet_plant;
mod closed;
mod closure;
mod contact;
pub mod damping;
mod disturbance;
mod dynamics;
mod error;
mod external;
mod hand;
mod latency_compensator;
mod latency_margin;
mod limits;
mod options;
mod plant;
mod report;
mod simulator;

pub use ambf_algorithms::SoftClosure;
pub use bullet_plant::BulletPlant;
pub use closed::ClosedLoopSimulator;
pub use contact::{ContactReport, Obstacle, Probe};
pub use damping::BodyDamping;
pub use disturbance::Disturbance;
pub use error::SimError;
pub use hand::Hand;
pub use latency_compensator::{
    LatencyCompensation, LatencyCompensator, PredictorOptions, DEFAULT_OBSERVER_HZ,
    GAIN_SCALING_MARGIN,
};
pub use latency_margin::{
    eigenvalues_of, linearise, CriticalMode, LatencyMargin, LinearLoop, DEFAULT_MAX_LATENCY,
    NEUTRAL_TOLERANCE,
};
pub use options::{Integrator, LoopMode, SimOptions, MAX_DT, MAX_LATENCY_STEPS};
pub use plant::{Freshness, Measurement, Paced, Plant, PlantError, PlantForces};
pub use report::{Seconds, StepReport};
pub use simulator::{check_start, Simulator};

pub use ambf_model::Model;
pub use ambf_spatial::{Force, Se3, Vec3};
