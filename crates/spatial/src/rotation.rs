//! Rotation helpers: AMBF's roll-pitch-yaw convention and Rodrigues' formula.
use crate::{Mat3, Vec3};

/// `afMatrix3d::setRPY`: R = Rz(y) · Ry(p) · Rx(r) (fixed axes X, Y, Z; the URDF convention).
pub fn rpy_to_matrix(r: f64, p: f64, y: f64) -> Mat3 {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Inverse of [`rpy_to_matrix`], well conditioned away from |p| = π/2 (where only r ∓ y is
/// determined and r is set to 0).
pub fn matrix_to_rpy(m: &Mat3) -> Vec3 {
    let cp = m[(0, 0)].hypot(m[(1, 0)]);
    let p = (-m[(2, 0)]).atan2(cp);
    if cp > 1e-10 {
        Vec3::new(m[(2, 1)].atan2(m[(2, 2)]), p, m[(1, 0)].atan2(m[(0, 0)]))
    } else {
        Vec3::new(0.0, p, (-m[(0, 1)]).atan2(m[(1, 1)]))
    }
}

/// Rodrigues: rotation by `angle` about `axis` (normalised here; a zero axis gives identity).
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let n = axis.norm();
    if n < 1e-12 {
        return Mat3::identity();
    }
    let k = skew(&(axis / n));
    Mat3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

/// `(R − Rᵀ)∨`, the vector of R's antisymmetric part doubled: `2 sin θ · u` for
/// `R = exp([θ u]×)`.
pub fn vee_antisymmetric(r: &Mat3) -> Vec3 {
    Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

/// The angle θ ∈ [0, π] of the rotation R, `atan2(|(R − Rᵀ)∨|/2, (tr R − 1)/2)`: accurate
/// near 0, where `acos` of the trace loses half the digits.
pub fn rotation_angle(r: &Mat3) -> f64 {
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    (0.5 * vee_antisymmetric(r).norm()).atan2(c)
}

/// The angle between two vectors, `atan2(|a × b|, a · b)` ∈ [0, π]: accurate near 0 and π.
pub fn angle_between(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The cross-product matrix: `skew(a) * b == a × b`.
#[inline(always)]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rpy_is_rz_ry_rx() {
        let (r, p, y) = (0.3, -0.7, 1.9);
        let ex = Vec3::x();
        let ey = Vec3::y();
        let ez = Vec3::z();
        let expected = axis_angle(&ez, y) * axis_angle(&ey, p) * axis_angle(&ex, r);
        assert_relative_eq!(rpy_to_matrix(r, p, y), expected, epsilon = 1e-14);
        assert_relative_eq!(
            matrix_to_rpy(&expected),
            Vec3::new(r, p, y),
            epsilon = 1e-12
        );
    }

    #[test]
    fn skew_is_cross() {
        let a = Vec3::new(1.0, -2.0, 0.5);
        let b = Vec3::new(0.3, 0.1, -4.0);
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
    }
}
