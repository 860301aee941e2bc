//! AMBF's joint-frame math (docs/adf.md §4.3): `getRotBetweenVectors` with its literal
//! branches and frames A and B exactly as `afJoint::createFromAttribs` builds them.
use ambf_spatial::{axis_angle, Mat3, Se3, Vec3};

/// chai3d `cAngle`: the angle between two vectors; 0 if either is (nearly) zero.
pub fn c_angle(a: &Vec3, b: &Vec3) -> f64 {
    let n = a.norm() * b.norm();
    if n.abs() < 1e-9 {
        return 0.0;
    }
    (a.dot(b) / n).clamp(-1.0, 1.0).acos()
}

/// AMBF's literal near-π threshold (3.14, not π).
#[allow(clippy::approx_constant)]
const NEAR_PI: f64 = 3.14;

/// `afUtils::getRotBetweenVectors`: the rotation taking `v1` onto `v2`, with AMBF's literal
/// special cases (a small angle rotates about world z; a near-π angle picks `v1 × x̂` or
/// `v2 × ŷ` as the axis).
pub fn rot_between(v1: &Vec3, v2: &Vec3) -> Mat3 {
    let angle = c_angle(v1, v2);
    if angle.abs() < 0.001 {
        return axis_angle(&Vec3::z(), angle);
    }
    if angle.abs() > NEAR_PI {
        let t = c_angle(v1, &Vec3::x());
        if 0.001 < t.abs() && t.abs() < NEAR_PI {
            return axis_angle(&v1.cross(&Vec3::x()), angle);
        }
        return axis_angle(&v2.cross(&Vec3::y()), angle);
    }
    axis_angle(&v1.cross(v2), angle)
}

/// The inputs of the frame construction, already in the COM frames.
pub struct JointGeometry {
    /// Parent pivot (m) in the parent COM frame.
    pub p_a: Vec3,
    /// Parent unit axis in the parent COM frame.
    pub a_a: Vec3,
    /// Child pivot (m) in the child COM frame.
    pub p_b: Vec3,
    /// Child unit axis in the child COM frame.
    pub a_b: Vec3,
    /// The type's default axis: x for prismatic, z otherwise.
    pub default_axis: Vec3,
    /// `joint offset` (rad): turns frames A and B together about the axis.
    pub joint_offset: f64,
    /// `offset` / `child offset` (rad): turns frame B alone (docs/adf.md §4.3–4.4).
    pub child_offset: f64,
}

/// Moves a body-frame pivot (already scaled) and a unit axis into the COM frame `t_ib`.
pub fn to_com_frame(t_ib: &Se3, pivot: &Vec3, unit_axis: &Vec3) -> (Vec3, Vec3) {
    (t_ib.inv_act_point(pivot), t_ib.rot.transpose() * unit_axis)
}

/// Frames A (in the parent COM frame) and B (in the child COM frame).
pub fn joint_frames(g: &JointGeometry) -> (Se3, Se3) {
    let q_j_in_p = rot_between(&g.default_axis, &g.a_a);
    let q_j_off = axis_angle(&g.a_a, g.joint_offset);
    let j = q_j_off * q_j_in_p;
    let q_c_in_p = rot_between(&g.a_b, &g.a_a);
    let q_c_off = axis_angle(&g.a_a, g.child_offset);
    let r_b = q_c_in_p.transpose() * q_c_off.transpose() * j;
    (Se3::new(j, g.p_a), Se3::new(r_b, g.p_b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rot_between_normal_branch_maps_v1_onto_v2() {
        let v1 = Vec3::new(0.3, -0.2, 0.9).normalize();
        let v2 = Vec3::new(-0.5, 0.7, 0.1).normalize();
        assert_relative_eq!(rot_between(&v1, &v2) * v1, v2, epsilon = 1e-12);
    }

    #[test]
    fn rot_between_small_angle_is_about_world_z() {
        let v1 = Vec3::x();
        let v2 = Vec3::new(1.0, 0.0, 0.0005).normalize();
        let r = rot_between(&v1, &v2);
        // About z, so x is rotated within the xy plane, not onto v2.
        assert_relative_eq!(r * Vec3::z(), Vec3::z(), epsilon = 1e-15);
        assert!((r * v1 - v2).norm() > 1e-4);
    }

    #[test]
    fn rot_between_antiparallel_branches() {
        // v1 not along x: axis v1 × x.
        let v1 = Vec3::z();
        let r = rot_between(&v1, &(-Vec3::z()));
        assert_relative_eq!(r * v1, -Vec3::z(), epsilon = 1e-12);
        assert_relative_eq!(
            r,
            axis_angle(&Vec3::y(), std::f64::consts::PI),
            epsilon = 1e-12
        );
        // v1 along x: axis v2 × y.
        let r = rot_between(&Vec3::x(), &(-Vec3::x()));
        assert_relative_eq!(
            r,
            axis_angle(&(-Vec3::z()), std::f64::consts::PI),
            epsilon = 1e-12
        );
    }

    #[test]
    fn joint_offset_cancels_in_the_relative_frame() {
        let g = |jo| JointGeometry {
            p_a: Vec3::new(0.1, 0.2, 0.3),
            a_a: Vec3::new(0.0, 1.0, 1.0).normalize(),
            p_b: Vec3::zeros(),
            a_b: Vec3::z(),
            default_axis: Vec3::z(),
            joint_offset: jo,
            child_offset: 0.4,
        };
        let (a0, b0) = joint_frames(&g(0.0));
        let (a1, b1) = joint_frames(&g(0.7));
        assert_relative_eq!(
            a0.rot * b0.rot.transpose(),
            a1.rot * b1.rot.transpose(),
            epsilon = 1e-12
        );
    }
}
