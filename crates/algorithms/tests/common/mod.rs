//! Test fixtures: random tree models and states from a small deterministic generator.
#![allow(dead_code)]
use ambf_model::{JointKind, LinkSpec, Model};
use ambf_spatial::{axis_angle, Inertia, Mat3, Se3, Vec3};

/// xorshift64*: deterministic, dependency-free.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn vec3(&mut self, s: f64) -> Vec3 {
        Vec3::new(
            self.uniform(-s, s),
            self.uniform(-s, s),
            self.uniform(-s, s),
        )
    }
    pub fn vec(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-s, s)).collect()
    }
    pub fn rotation(&mut self) -> Mat3 {
        let axis = self.vec3(1.0);
        let angle = self.uniform(-3.0, 3.0);
        axis_angle(&axis, angle)
    }
    /// A physically valid inertia: positive principal moments satisfying the triangle
    /// inequality, rotated, with an offset COM.
    pub fn inertia(&mut self) -> Inertia {
        let m = self.uniform(0.2, 3.0);
        let (a, b, c) = (
            self.uniform(0.02, 0.3),
            self.uniform(0.02, 0.3),
            self.uniform(0.02, 0.3),
        );
        let d = Mat3::from_diagonal(&Vec3::new(b * b + c * c, a * a + c * c, a * a + b * b))
            * (m / 12.0);
        let r = self.rotation();
        Inertia::from_com(m, self.vec3(0.2), r * d * r.transpose())
    }
}

/// A random tree of `n` links: branching (parent drawn among earlier links), revolute and
/// prismatic joints, random placements and inertias.
pub fn random_tree(n: usize, seed: u64, with_prismatic: bool) -> Model {
    random_model(n, seed, with_prismatic, true)
}

/// A random serial chain of `n` links.
pub fn random_chain(n: usize, seed: u64, with_prismatic: bool) -> Model {
    random_model(n, seed, with_prismatic, false)
}

fn random_model(n: usize, seed: u64, with_prismatic: bool, branching: bool) -> Model {
    let mut rng = Rng::new(seed);
    let links: Vec<LinkSpec> = (0..n)
        .map(|k| {
            let parent = if k == 0 || !branching {
                k
            } else {
                (rng.next_u64() % (k as u64 + 1)) as usize
            };
            let kind = if with_prismatic && rng.uniform(0.0, 1.0) < 0.25 {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            LinkSpec {
                name: format!("L{}", k + 1),
                parent,
                kind,
                joint_placement: Se3::new(rng.rotation(), rng.vec3(0.4)),
                inertia: rng.inertia(),
                limits: (-3.0, 3.0),
            }
        })
        .collect();
    Model::from_links(&links, Vec3::new(0.3, -0.2, -9.81)).expect("valid tree")
}

pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs())),
        "{what}: {a} vs {b} (tol {tol})"
    );
}

/// A shipped AMBF robot (`models/blender-<name>.yaml`), with gravity (0, 0, −9.81).
pub fn shipped_model(name: &str) -> Model {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(format!("blender-{name}.yaml"));
    let opts = ambf_description::LoadOptions {
        gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
        ..Default::default()
    };
    Model::from_adf(&path, &opts).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The five shipped robots.
pub const SHIPPED: [&str; 5] = ["kuka", "kuka-lbr-med", "mtm", "psm", "ecm"];
