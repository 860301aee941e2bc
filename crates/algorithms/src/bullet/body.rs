//! A Bullet rigid body (`btRigidBody`, Bullet 2.88 as AMBF 2.0 builds it): the pose of its
//! centre-of-mass frame, whose axes are the principal axes of its diagonal local inertia, its
//! twist at the COM, and the forces applied to it during the current step.
use ambf_spatial::{Mat3, Vec3};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion};

/// Bullet's bound on the rotation per step: `ANGULAR_MOTION_THRESHOLD = π/4` rad.
const ANGULAR_MOTION_THRESHOLD: f64 = 0.25 * std::f64::consts::PI;

/// One body. A body of zero mass is static: it never moves and takes no impulse.
#[derive(Clone, Debug)]
pub(crate) struct RigidBody {
    /// Orientation of the COM frame in the world.
    pub rot: Mat3,
    /// Position of the COM in the world (m).
    pub pos: Vec3,
    /// Linear velocity of the COM (m/s).
    pub v: Vec3,
    /// Angular velocity (rad/s, world axes).
    pub w: Vec3,
    /// 1/m, 0 for a static body.
    pub inv_mass: f64,
    /// The principal moments (kg m²), about the COM frame's axes.
    pub inertia_local: Vec3,
    /// Their inverses (0 where a moment is 0, as `btRigidBody::setMassProps`).
    pub inv_inertia_local: Vec3,
    /// `R · diag(inv_inertia_local) · Rᵀ`, refreshed whenever the pose changes.
    pub inv_inertia_world: Mat3,
    /// `(1 − d_lin)` and `(1 − d_ang)`: the per-second velocity factors of body damping.
    pub damping_base: (f64, f64),
    /// `m·g`: the body's weight (N), added at the start of every step.
    pub weight: Vec3,
    /// Force (N) and torque (N·m) applied for the coming step (`m_totalForce`, `m_totalTorque`).
    pub force: Vec3,
    /// See `force`.
    pub torque: Vec3,
}

impl RigidBody {
    /// A body at rest at `(rot, pos)` with the given mass, principal moments, gravity and
    /// damping factors `d ∈ [0, 1]`.
    pub fn new(
        rot: Mat3,
        pos: Vec3,
        mass: f64,
        moments: Vec3,
        gravity: Vec3,
        damping: (f64, f64),
    ) -> Self {
        let inv = |x: f64| if x != 0.0 { 1.0 / x } else { 0.0 };
        let inv_mass = inv(mass);
        let mut body = RigidBody {
            rot,
            pos,
            v: Vec3::zeros(),
            w: Vec3::zeros(),
            inv_mass,
            inertia_local: moments,
            inv_inertia_local: moments.map(inv),
            inv_inertia_world: Mat3::zeros(),
            damping_base: (
                1.0 - damping.0.clamp(0.0, 1.0),
                1.0 - damping.1.clamp(0.0, 1.0),
            ),
            weight: gravity * mass,
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
        };
        body.update_inertia_tensor();
        body
    }

    /// `true` for a body of zero mass.
    pub fn is_static(&self) -> bool {
        self.inv_mass == 0.0
    }

    /// `I⁻¹_world = R · diag(I⁻¹_local) · Rᵀ` (`btRigidBody::updateInertiaTensor`).
    pub fn update_inertia_tensor(&mut self) {
        self.inv_inertia_world =
            self.rot * Mat3::from_diagonal(&self.inv_inertia_local) * self.rot.transpose();
    }

    /// `v ← v·(1 − d_lin)^dt`, `ω ← ω·(1 − d_ang)^dt` (`btRigidBody::applyDamping`).
    pub fn apply_damping(&mut self, dt: f64) {
        self.v *= self.damping_base.0.powf(dt);
        self.w *= self.damping_base.1.powf(dt);
    }

    /// The change of ω over one step from the gyroscopic term, by one implicit Newton step in
    /// body axes on `I·(ω⁺ − ω)/dt + ω⁺ × I·ω⁺ = 0`
    /// (`btRigidBody::computeGyroscopicImpulseImplicit_Body`, Bullet's default).
    pub fn gyroscopic_delta_omega(&self, dt: f64) -> Vec3 {
        let wb = self.rot.transpose() * self.w;
        let ib = Mat3::from_diagonal(&self.inertia_local);
        let ibw = ib * wb;
        let residual = dt * wb.cross(&ibw);
        let jacobian = ib + (wb.cross_matrix() * ib - ibw.cross_matrix()) * dt;
        let step = solve33(&jacobian, &residual);
        self.rot * (wb - step) - self.w
    }

    /// `x ← x + v·dt`, `R ← exp(ω·dt)·R` with Bullet's bound on the angle per step
    /// (`btTransformUtil::integrateTransform`, exponential map), then the world inertia.
    pub fn integrate_transform(&mut self, dt: f64) {
        self.pos += self.v * dt;
        let angle2 = self.w.norm_squared();
        let mut angle = if angle2 > f64::EPSILON {
            angle2.sqrt()
        } else {
            0.0
        };
        if angle * dt > ANGULAR_MOTION_THRESHOLD {
            angle = ANGULAR_MOTION_THRESHOLD / dt;
        }
        let axis = if angle < 0.001 {
            // sin(a·dt/2)/a by its Taylor series
            self.w * (0.5 * dt - dt * dt * dt * 0.020833333333 * angle * angle)
        } else {
            self.w * ((0.5 * angle * dt).sin() / angle)
        };
        let dq = Quaternion::new((0.5 * angle * dt).cos(), axis.x, axis.y, axis.z);
        let q0 = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rot));
        let q = dq * q0.into_inner();
        if q.norm_squared() > f64::EPSILON {
            self.rot = UnitQuaternion::from_quaternion(q)
                .to_rotation_matrix()
                .into_inner();
        }
        self.update_inertia_tensor();
    }
}

/// `A x = b` by Cramer's rule (`btMatrix3x3::solve33`); zero if A is singular.
fn solve33(a: &Mat3, b: &Vec3) -> Vec3 {
    let c0 = a.column(0).into_owned();
    let c1 = a.column(1).into_owned();
    let c2 = a.column(2).into_owned();
    let det = c0.dot(&c1.cross(&c2));
    if det.abs() <= f64::EPSILON {
        return Vec3::zeros();
    }
    let inv = 1.0 / det;
    Vec3::new(
        inv * b.dot(&c1.cross(&c2)),
        inv * c0.dot(&b.cross(&c2)),
        inv * c0.dot(&c1.cross(b)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cramer_solves_a_general_system() {
        let a = Mat3::new(2.0, 0.3, -0.1, 0.2, 1.5, 0.4, -0.3, 0.1, 3.0);
        let b = Vec3::new(0.5, -1.0, 2.0);
        let x = solve33(&a, &b);
        assert!((a * x - b).norm() < 1e-14);
    }

    /// A free body spinning about a principal axis keeps ω (no gyroscopic change) and turns
    /// by |ω|·dt per step.
    #[test]
    fn a_principal_spin_turns_at_its_rate() {
        let mut b = RigidBody::new(
            Mat3::identity(),
            Vec3::zeros(),
            1.0,
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::zeros(),
            (0.0, 0.0),
        );
        b.w = Vec3::new(0.0, 0.0, 2.0);
        assert!(b.gyroscopic_delta_omega(1e-3).norm() < 1e-15);
        for _ in 0..100 {
            b.integrate_transform(1e-3);
        }
        let angle = b.rot[(1, 0)].atan2(b.rot[(0, 0)]);
        assert!((angle - 0.2).abs() < 1e-12, "{angle}");
    }
}
