//! The description layer: an AMBF Description Format (ADF) file read exactly as AMBF 2.0
//! reads it (see `docs/adf_format.md`), turned into typed bodies and joints whose frames are
//! the ones AMBF hands to Bullet. Nothing here knows about dynamics.
//!
//! Entry point: [`load_adf`].

mod types;
pub use types::*;

// Implementation modules (YAML reading with source positions, AMBF frame math, meshes,
// inertia estimates) are added next to this file, one concept per file.
