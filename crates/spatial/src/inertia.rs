//! Rigid-body spatial inertia in the "rbi" form of Featherstone's `spatial_v2`:
//! mass m, first moment h = m·c and rotational inertia about the frame origin.
use crate::{skew, Force, Mat3, Mat6, Motion, Se3, Vec3};
use std::ops::{Add, AddAssign};

/// Spatial inertia `(m, h = m c, I_o)`, with `I_o` the rotational inertia about the frame
/// origin. In this form composite inertias add element by element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass m (kg).
    pub mass: f64,
    /// First moment h = m c about the frame origin (kg m).
    pub h: Vec3,
    /// Rotational inertia I_o about the frame origin (kg m²).
    pub rot: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of nothing (a massless body).
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vec3::zeros(),
            rot: Mat3::zeros(),
        }
    }
    /// From the mass, the centre of mass `c` and the rotational inertia `I_c` about the COM:
    /// `I_o = I_c + m (|c|² 1 − c cᵀ)` (parallel-axis theorem).
    pub fn from_com(mass: f64, com: Vec3, inertia_com: Mat3) -> Self {
        let rot =
            inertia_com + (Mat3::identity() * com.norm_squared() - com * com.transpose()) * mass;
        Self {
            mass,
            h: com * mass,
            rot,
        }
    }
    /// Centre of mass (origin if massless).
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vec3::zeros()
        }
    }
    /// Rotational inertia about the centre of mass.
    pub fn inertia_at_com(&self) -> Mat3 {
        let c = self.com();
        self.rot - (Mat3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
    }
    /// Momentum `I v`: `f = m v − h × ω`, `n = I_o ω + h × v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.mass - self.h.cross(&v.ang),
            ang: self.rot * v.ang + self.h.cross(&v.lin),
        }
    }
    /// The same inertia expressed in the parent frame of `x` (`X* I X⁻¹`):
    /// `h' = R h + m t`, `I' = R I Rᵀ − (t h_rᵀ + h_r tᵀ) + 2 (h_r·t) 1 − m (t tᵀ − |t|² 1)`.
    #[inline(always)]
    pub fn transformed(&self, x: &Se3) -> Inertia {
        let t = x.trans;
        let hr = x.rot * self.h;
        let rir = sym_congruence(&x.rot, &self.rot);
        let th = t * hr.transpose();
        let rot = rir - th - th.transpose()
            + Mat3::identity() * (2.0 * hr.dot(&t) + self.mass * t.norm_squared())
            - t * t.transpose() * self.mass;
        Inertia {
            mass: self.mass,
            h: hr + t * self.mass,
            rot,
        }
    }
    /// The 6×6 matrix acting on `[v; ω]`: `[[m 1, −[h]×], [[h]×, I_o]]`.
    pub fn to_matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        let hx = skew(&self.h);
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Mat3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        m
    }
    /// Kinetic energy ½ vᵀ I v.
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

/// `R S Rᵀ` for a symmetric S, computing the 6 distinct entries only.
#[inline(always)]
fn sym_congruence(r: &Mat3, s: &Mat3) -> Mat3 {
    let a = r * s;
    let (r0, r1, r2) = (r.row(0), r.row(1), r.row(2));
    let (a0, a1, a2) = (a.row(0), a.row(1), a.row(2));
    let (m00, m01, m02) = (a0.dot(&r0), a0.dot(&r1), a0.dot(&r2));
    let (m11, m12, m22) = (a1.dot(&r1), a1.dot(&r2), a2.dot(&r2));
    Mat3::new(m00, m01, m02, m01, m11, m12, m02, m12, m22)
}

impl Add for Inertia {
    type Output = Inertia;
    #[inline(always)]
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            rot: self.rot + o.rot,
        }
    }
}
impl AddAssign for Inertia {
    #[inline(always)]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.rot += o.rot;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axis_angle;
    use approx::assert_relative_eq;

    fn sample() -> Inertia {
        let ic = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25);
        Inertia::from_com(2.5, Vec3::new(0.1, -0.2, 0.3), ic)
    }

    #[test]
    fn transform_matches_matrix_congruence() {
        let i = sample();
        let x = Se3::new(
            axis_angle(&Vec3::new(1.0, 0.5, -0.3), 1.2),
            Vec3::new(-0.4, 0.9, 0.2),
        );
        // X* I X⁻¹ with X* the force transform and X⁻¹ = (X*)ᵀ.
        let xf = x.to_force_matrix();
        let expected = xf * i.to_matrix() * xf.transpose();
        assert_relative_eq!(i.transformed(&x).to_matrix(), expected, epsilon = 1e-13);
        assert_relative_eq!(
            i.transformed(&x).inertia_at_com(),
            x.rot * i.inertia_at_com() * x.rot.transpose(),
            epsilon = 1e-13
        );
    }

    #[test]
    fn momentum_matches_matrix() {
        let i = sample();
        let v = Motion::new(Vec3::new(0.3, -0.1, 0.7), Vec3::new(1.0, 0.2, -0.5));
        assert_relative_eq!(
            i.mul_motion(&v).to_vec6(),
            i.to_matrix() * v.to_vec6(),
            epsilon = 1e-14
        );
    }
}

/// What the principal moments of a rotational inertia about the COM say of the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrincipalMoments {
    /// Nonnegative, each at most the sum of the other two: a rigid body can have them.
    Physical(Vec3),
    /// A moment is negative.
    Negative(Vec3),
    /// Nonnegative, but one exceeds the sum of the other two (the triangle inequality
    /// `I_x + I_y ≥ I_z` and its permutations): no mass distribution has them.
    BreaksTriangle(Vec3),
}

/// The principal moments of `inertia_com` and whether a rigid body can have them, each
/// comparison within `rel_tol` of the moments' absolute sum.
pub fn principal_moments(inertia_com: &Mat3, rel_tol: f64) -> PrincipalMoments {
    let d = inertia_com.symmetric_eigenvalues();
    let tol = rel_tol * d.iter().map(|x| x.abs()).sum::<f64>();
    if d.iter().any(|&x| x < -tol) {
        PrincipalMoments::Negative(d)
    } else if d.x + d.y < d.z - tol || d.y + d.z < d.x - tol || d.z + d.x < d.y - tol {
        PrincipalMoments::BreaksTriangle(d)
    } else {
        PrincipalMoments::Physical(d)
    }
}
