//! Shared fixtures: the KUKA LWR, a slider, a pendulum and a deterministic generator.
#![allow(dead_code)]
use ambf_description::LoadOptions;
use ambf_model::{JointKind, LinkSpec, Model};
use ambf_spatial::{Inertia, Mat3, Se3, Vec3};
use std::path::PathBuf;

pub fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `models/blender-kuka.yaml` with gravity (0, 0, −9.81) (the file sets it to zero).
pub fn kuka() -> Model {
    Model::from_adf(
        &manifest().join("../../models/blender-kuka.yaml"),
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .expect("KUKA model")
}

/// `models/blender-{name}.yaml` (mtm, psm, ecm...) with gravity (0, 0, −9.81).
pub fn arm(name: &str) -> Model {
    Model::from_adf(
        &manifest().join(format!("../../models/blender-{name}.yaml")),
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .expect("arm model")
}

/// One body of mass m on a vertical (world z) prismatic joint; no limits.
pub fn slider(m: f64, gravity: Vec3) -> Model {
    let inertia = Inertia::from_com(m, Vec3::new(0.02, -0.01, 0.03), Mat3::identity() * 0.01);
    Model::from_links(
        &[LinkSpec {
            name: "slider".into(),
            parent: 0,
            kind: JointKind::Prismatic,
            joint_placement: Se3::identity(),
            inertia,
            limits: (f64::NEG_INFINITY, f64::INFINITY),
        }],
        gravity,
    )
    .unwrap()
}

/// A pendulum about world y: joint frame rotated so that its z axis is world y, COM at
/// distance l along the link's x axis; limits as given.
pub fn pendulum(m: f64, l: f64, limits: (f64, f64)) -> Model {
    let rot = ambf_spatial::axis_angle(&Vec3::x(), -std::f64::consts::FRAC_PI_2);
    Model::from_links(
        &[LinkSpec {
            name: "arm".into(),
            parent: 0,
            kind: JointKind::Revolute,
            joint_placement: Se3::new(rot, Vec3::zeros()),
            inertia: Inertia::from_com(m, Vec3::new(l, 0.0, 0.0), Mat3::identity() * 1e-3),
            limits,
        }],
        Vec3::new(0.0, 0.0, -9.81),
    )
    .unwrap()
}

/// The AMBF recording: per row (after step k), q in model order.
pub fn ambf_recording(nv: usize) -> Vec<Vec<f64>> {
    ambf_recording_file("kuka_gravity_free_fall_nofloor.csv", nv)
}

/// The joint positions (first `nv` columns after t) of a recording in tests/data.
pub fn ambf_recording_file(name: &str, nv: usize) -> Vec<Vec<f64>> {
    let csv = std::fs::read_to_string(manifest().join("tests/data").join(name))
        .unwrap_or_else(|e| panic!("the recording {name}: {e}"));
    csv.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .skip(1)
                .take(nv)
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect()
}

/// xorshift64*.
pub struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        let u = (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vec(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-s, s)).collect()
    }
}
