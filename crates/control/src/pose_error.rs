//! Orientation error by the logarithm map of SO(3), and the 6-D pose error.
use ambf_spatial::{rotation_angle, vee_antisymmetric, Mat3, Se3, Vec3, Vec6};

/// `log(R)`: the rotation vector θ·u with `R = exp([θ u]×)`, θ ∈ [0, π]; accurate near 0
/// (series) and near π (from the symmetric part).
pub fn log_so3(r: &Mat3) -> Vec3 {
    let vee = vee_antisymmetric(r);
    let theta = rotation_angle(r);
    if theta < 1e-6 {
        // θ/sin θ ≈ 1 + θ²/6
        return vee * (0.5 * (1.0 + theta * theta / 6.0));
    }
    if std::f64::consts::PI - theta > 1e-4 {
        return vee * (0.5 * theta / theta.sin());
    }
    // Near π: R ≈ 2uuᵀ − 1; take the largest diagonal entry for u, and its sign from vee.
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let b = (r + r.transpose()) * 0.5 - Mat3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut u = b.column(k).into_owned() / b[(k, k)].max(1e-300).sqrt();
    u /= u.norm().max(1e-300);
    if u.dot(&vee) < 0.0 {
        u = -u;
    }
    u * theta
}

/// The pose error of `x` relative to the desired `xd`, world axes:
/// `[p − p_d; log(R R_dᵀ)]` (position error, then the rotation vector that takes the desired
/// orientation to the actual one).
pub fn pose_error(x: &Se3, xd: &Se3) -> Vec6 {
    let dp = x.trans - xd.trans;
    let dr = log_so3(&(x.rot * xd.rot.transpose()));
    Vec6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::axis_angle;
    use approx::assert_relative_eq;

    #[test]
    fn log_inverts_exp_everywhere() {
        let axes = [
            Vec3::new(1.0, 2.0, -0.5),
            Vec3::x(),
            Vec3::new(-0.3, 0.1, 0.9),
        ];
        for axis in axes {
            let u = axis.normalize();
            for theta in [
                0.0,
                1e-9,
                1e-5,
                0.3,
                1.5,
                3.0,
                std::f64::consts::PI - 1e-6,
                std::f64::consts::PI - 1e-9,
            ] {
                let w = log_so3(&axis_angle(&u, theta));
                assert_relative_eq!(w, u * theta, epsilon = 1e-7);
            }
        }
    }
}
