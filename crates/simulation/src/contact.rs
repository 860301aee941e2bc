//! Obstacles as compliant (penalty) contacts on probe points.
//!
//! A probe point at depth `δ > 0` inside an obstacle with outward normal `n` and velocity
//! `v` gets `F = max(0, k δ − c v·n) n − μ (v − (v·n) n)`: a spring-damper that never pulls,
//! plus an optional viscous tangential friction μ.
use ambf_spatial::{Se3, Vec3};

/// A point fixed on a link that can touch an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// The link carrying the point (1..=nv).
    pub link: usize,
    /// In link-frame coordinates.
    pub point: Vec3,
}

/// A static obstacle with its contact parameters and the probes that can touch it.
#[derive(Clone, Debug, PartialEq)]
pub enum Obstacle {
    /// The half-space behind the plane through `point` with outward `normal` (world).
    Plane {
        /// A point of the plane (m, world frame).
        point: Vec3,
        /// The outward normal (world axes; normalised when used).
        normal: Vec3,
        /// N/m.
        stiffness: f64,
        /// N·s/m.
        damping: f64,
        /// Viscous tangential friction, N·s/m (0: frictionless).
        friction: f64,
        /// The probe points that can touch it.
        probes: Vec<Probe>,
    },
    /// A solid box: `pose` maps box coordinates to world, half sizes along its axes.
    Box {
        /// The box frame (centre and axes) in the world frame.
        pose: Se3,
        /// Half sizes along the box axes (m).
        half_extents: Vec3,
        /// N/m.
        stiffness: f64,
        /// N·s/m.
        damping: f64,
        /// Viscous tangential friction, N·s/m (0: frictionless).
        friction: f64,
        /// The probe points that can touch it.
        probes: Vec<Probe>,
    },
}

/// What an obstacle did during the last step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactReport {
    /// Total force the obstacle exerts on the robot (world), N.
    pub force: Vec3,
    /// Deepest penetration of any probe (0 when none touches), m.
    pub max_depth: f64,
    /// Probes in contact.
    pub active_probes: usize,
}

impl Obstacle {
    /// A frictionless plane without probes (add them with [`Obstacle::with_probe`]).
    pub fn plane(point: Vec3, normal: Vec3, stiffness: f64, damping: f64) -> Self {
        Obstacle::Plane {
            point,
            normal,
            stiffness,
            damping,
            friction: 0.0,
            probes: Vec::new(),
        }
    }
    /// A frictionless box without probes.
    pub fn cuboid(pose: Se3, half_extents: Vec3, stiffness: f64, damping: f64) -> Self {
        Obstacle::Box {
            pose,
            half_extents,
            stiffness,
            damping,
            friction: 0.0,
            probes: Vec::new(),
        }
    }
    /// Adds a probe point (link-frame coordinates).
    pub fn with_probe(mut self, link: usize, point: Vec3) -> Self {
        self.probes_mut().push(Probe { link, point });
        self
    }
    /// Sets the viscous tangential friction coefficient.
    pub fn with_friction(mut self, mu: f64) -> Self {
        match &mut self {
            Obstacle::Plane { friction, .. } | Obstacle::Box { friction, .. } => *friction = mu,
        }
        self
    }
    /// The probe points that can touch the obstacle.
    pub fn probes(&self) -> &[Probe] {
        match self {
            Obstacle::Plane { probes, .. } | Obstacle::Box { probes, .. } => probes,
        }
    }
    fn probes_mut(&mut self) -> &mut Vec<Probe> {
        match self {
            Obstacle::Plane { probes, .. } | Obstacle::Box { probes, .. } => probes,
        }
    }
    /// (stiffness, damping, friction).
    pub fn parameters(&self) -> (f64, f64, f64) {
        match self {
            Obstacle::Plane {
                stiffness,
                damping,
                friction,
                ..
            }
            | Obstacle::Box {
                stiffness,
                damping,
                friction,
                ..
            } => (*stiffness, *damping, *friction),
        }
    }

    /// Depth and outward unit normal (world) of a world point inside the obstacle.
    /// Plane: `δ = (p₀ − p)·n`. Box: the face nearest to the point, `δ = h_j − |p_j|`.
    pub fn penetration(&self, p: &Vec3) -> Option<(f64, Vec3)> {
        match self {
            Obstacle::Plane { point, normal, .. } => {
                let n = normal.normalize();
                let depth = (point - p).dot(&n);
                (depth > 0.0).then_some((depth, n))
            }
            Obstacle::Box {
                pose, half_extents, ..
            } => {
                let pb = pose.inv_act_point(p);
                let mut best = (f64::INFINITY, 0);
                for j in 0..3 {
                    let d = half_extents[j] - pb[j].abs();
                    if d <= 0.0 {
                        return None;
                    }
                    if d < best.0 {
                        best = (d, j);
                    }
                }
                let mut n = Vec3::zeros();
                n[best.1] = if pb[best.1] >= 0.0 { 1.0 } else { -1.0 };
                Some((best.0, pose.rot * n))
            }
        }
    }

    /// The contact force on a probe at world point `p` moving at `v` (zero when not inside).
    pub fn contact_force(&self, p: &Vec3, v: &Vec3) -> Option<(Vec3, f64)> {
        let (depth, n) = self.penetration(p)?;
        let (k, c, mu) = self.parameters();
        let vn = v.dot(&n);
        let fn_ = (k * depth - c * vn).max(0.0);
        let vt = v - n * vn;
        Some((n * fn_ - vt * mu, depth))
    }

    pub(crate) fn validate(&self) -> Result<(), &'static str> {
        let (k, c, mu) = self.parameters();
        if !(k.is_finite() && c.is_finite() && mu.is_finite()) || k < 0.0 || c < 0.0 || mu < 0.0 {
            return Err("stiffness, damping and friction must be finite and non-negative");
        }
        match self {
            Obstacle::Plane { point, normal, .. } => {
                let len = normal.norm();
                if !point.iter().all(|x| x.is_finite()) || !len.is_finite() || len == 0.0 {
                    return Err("the plane needs a finite point and a non-zero finite normal");
                }
            }
            Obstacle::Box {
                pose, half_extents, ..
            } => {
                let finite = pose
                    .rot
                    .iter()
                    .chain(pose.trans.iter())
                    .all(|x| x.is_finite());
                if !finite || !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
                    return Err("the box needs a finite pose and positive finite half extents");
                }
            }
        }
        if self
            .probes()
            .iter()
            .any(|p| !p.point.iter().all(|x| x.is_finite()))
        {
            return Err("probe points must be finite");
        }
        Ok(())
    }
}
