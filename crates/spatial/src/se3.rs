//! Rigid transforms SE(3) and their action on motion and force vectors.
use crate::{skew, Force, Mat3, Mat6, Motion, Vec3};
use nalgebra::Matrix4;
use std::ops::Mul;

/// A rigid transform `X = (R, t)` that maps coordinates in a local frame to its parent:
/// `p_parent = R · p_local + t` (Pinocchio's `aMb`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation R: the local frame's axes in parent coordinates.
    pub rot: Mat3,
    /// Translation t: the local frame's origin in parent coordinates (m).
    pub trans: Vec3,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// From a rotation R and a translation t.
    #[inline(always)]
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Self { rot, trans }
    }
    /// The identity transform.
    #[inline(always)]
    pub fn identity() -> Self {
        Self {
            rot: Mat3::identity(),
            trans: Vec3::zeros(),
        }
    }
    /// A pure translation `(1, t)`.
    #[inline(always)]
    pub fn from_translation(trans: Vec3) -> Self {
        Self {
            rot: Mat3::identity(),
            trans,
        }
    }
    /// A pure rotation `(R, 0)`.
    #[inline(always)]
    pub fn from_rotation(rot: Mat3) -> Self {
        Self {
            rot,
            trans: Vec3::zeros(),
        }
    }
    /// `X⁻¹ = (Rᵀ, −Rᵀ t)`.
    #[inline(always)]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }
    /// `self⁻¹ · other` without forming the inverse.
    #[inline(always)]
    pub fn inv_mul(&self, other: &Se3) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt * other.rot,
            trans: rt * (other.trans - self.trans),
        }
    }
    /// A point of the local frame, in the parent frame.
    #[inline(always)]
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.trans
    }
    /// A point of the parent frame, in the local frame.
    #[inline(always)]
    pub fn inv_act_point(&self, p: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(p - self.trans))
    }
    /// Motion vector from local to parent coordinates: `ω' = Rω`, `v' = Rv + t × Rω`.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&ang),
            ang,
        }
    }
    /// Motion vector from parent to local coordinates: `ω' = Rᵀω`, `v' = Rᵀ(v − t × ω)`.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }
    /// Force vector from local to parent coordinates: `f' = Rf`, `n' = Rn + t × Rf`.
    #[inline(always)]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force {
            lin,
            ang: self.rot * f.ang + self.trans.cross(&lin),
        }
    }
    /// Force vector from parent to local coordinates: `f' = Rᵀf`, `n' = Rᵀ(n − t × f)`.
    #[inline(always)]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            lin: self.rot.tr_mul(&f.lin),
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
        }
    }
    /// `self · Rz(q)` given `(sin q, cos q)`: only the first two columns of R change.
    #[inline(always)]
    pub fn mul_rot_z(&self, s: f64, c: f64) -> Se3 {
        let c0 = self.rot.column(0).into_owned();
        let c1 = self.rot.column(1).into_owned();
        let mut rot = self.rot;
        rot.set_column(0, &(c0 * c + c1 * s));
        rot.set_column(1, &(c1 * c - c0 * s));
        Se3 {
            rot,
            trans: self.trans,
        }
    }
    /// `self · Tz(d)`: a translation by d along the local z axis.
    #[inline(always)]
    pub fn mul_trans_z(&self, d: f64) -> Se3 {
        Se3 {
            rot: self.rot,
            trans: self.trans + self.rot.column(2) * d,
        }
    }
    /// The 6×6 matrix acting on motion vectors `[v; ω]`: `[[R, [t]×R], [0, R]]`.
    pub fn to_motion_matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        let tr = skew(&self.trans) * self.rot;
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        m
    }
    /// The 6×6 matrix acting on force vectors `[f; n]`: `[[R, 0], [[t]×R, R]]`.
    pub fn to_force_matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        let tr = skew(&self.trans) * self.rot;
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        m
    }
    /// The 4×4 homogeneous matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.trans);
        m
    }
    /// From a 4×4 homogeneous matrix (the rotation block is taken as is).
    pub fn from_homogeneous(m: &Matrix4<f64>) -> Se3 {
        Se3 {
            rot: m.fixed_view::<3, 3>(0, 0).into_owned(),
            trans: m.fixed_view::<3, 1>(0, 3).into_owned(),
        }
    }
}

impl Mul for Se3 {
    type Output = Se3;
    #[inline(always)]
    fn mul(self, o: Se3) -> Se3 {
        Se3 {
            rot: self.rot * o.rot,
            trans: self.rot * o.trans + self.trans,
        }
    }
}

impl Mul<&Se3> for &Se3 {
    type Output = Se3;
    #[inline(always)]
    fn mul(self, o: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * o.rot,
            trans: self.rot * o.trans + self.trans,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{axis_angle, Vec6};
    use approx::assert_relative_eq;

    fn sample() -> Se3 {
        Se3::new(
            axis_angle(&Vec3::new(0.3, -1.0, 0.4), 0.9),
            Vec3::new(0.2, -0.5, 1.1),
        )
    }

    #[test]
    fn actions_match_matrices() {
        let x = sample();
        let m = Motion::new(Vec3::new(1.0, 2.0, -0.5), Vec3::new(-0.3, 0.8, 0.1));
        let f = Force::new(Vec3::new(0.4, -1.2, 2.0), Vec3::new(0.7, 0.1, -0.9));
        assert_relative_eq!(
            x.act_motion(&m).to_vec6(),
            x.to_motion_matrix() * m.to_vec6(),
            epsilon = 1e-14
        );
        assert_relative_eq!(
            x.act_force(&f).to_vec6(),
            x.to_force_matrix() * f.to_vec6(),
            epsilon = 1e-14
        );
        assert_relative_eq!(
            x.inv_act_motion(&x.act_motion(&m)).to_vec6(),
            m.to_vec6(),
            epsilon = 1e-14
        );
        assert_relative_eq!(
            x.inv_act_force(&x.act_force(&f)).to_vec6(),
            f.to_vec6(),
            epsilon = 1e-14
        );
        // Power is frame independent.
        assert_relative_eq!(
            x.act_motion(&m).dot(&x.act_force(&f)),
            m.dot(&f),
            epsilon = 1e-14
        );
        let _: Vec6 = m.to_vec6();
    }

    #[test]
    fn rot_z_and_trans_z_shortcuts() {
        let x = sample();
        let q: f64 = 0.77;
        let rz = Se3::from_rotation(axis_angle(&Vec3::z(), q));
        assert_relative_eq!(
            x.mul_rot_z(q.sin(), q.cos()).rot,
            (x * rz).rot,
            epsilon = 1e-14
        );
        let tz = Se3::from_translation(Vec3::new(0.0, 0.0, q));
        assert_relative_eq!(x.mul_trans_z(q).trans, (x * tz).trans, epsilon = 1e-14);
        assert_relative_eq!(
            x.inv_mul(&x).to_homogeneous(),
            Matrix4::identity(),
            epsilon = 1e-14
        );
    }
}
