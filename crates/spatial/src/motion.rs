//! Spatial motion vectors (twists, accelerations, joint axes).
use crate::{Force, Vec3, Vec6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A spatial motion vector: linear velocity of the point at the frame origin and angular velocity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Linear velocity v of the point at the frame origin (m/s, or m/s² for an acceleration).
    pub lin: Vec3,
    /// Angular velocity ω (rad/s, or rad/s²).
    pub ang: Vec3,
}

impl Motion {
    /// From the linear and angular parts.
    #[inline(always)]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }
    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self {
            lin: Vec3::zeros(),
            ang: Vec3::zeros(),
        }
    }
    /// As a 6-vector `[v; ω]`.
    #[inline(always)]
    pub fn to_vec6(&self) -> Vec6 {
        Vec6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
    /// From a 6-vector, linear part first (the inverse of `to_vec6`).
    #[inline(always)]
    pub fn from_vec6(v: &Vec6) -> Self {
        Self {
            lin: Vec3::new(v[0], v[1], v[2]),
            ang: Vec3::new(v[3], v[4], v[5]),
        }
    }
    /// Motion cross product `self × m` (Featherstone's `crm(self) * m`).
    #[inline(always)]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }
    /// Force cross product `self ×* f` (Featherstone's `crf(self) * f`).
    #[inline(always)]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }
    /// `self × (0, e_z)`: the motion cross product with a unit rotation about z.
    #[inline(always)]
    pub fn cross_rot_z(&self) -> Motion {
        Motion {
            lin: Vec3::new(self.lin.y, -self.lin.x, 0.0),
            ang: Vec3::new(self.ang.y, -self.ang.x, 0.0),
        }
    }
    /// `self × (e_z, 0)`: the motion cross product with a unit translation along z.
    #[inline(always)]
    pub fn cross_trans_z(&self) -> Motion {
        Motion {
            lin: Vec3::new(self.ang.y, -self.ang.x, 0.0),
            ang: Vec3::zeros(),
        }
    }
    /// The scalar pairing ⟨m, f⟩ = v·f + ω·n (power).
    #[inline(always)]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline(always)]
    fn add(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}
impl Sub for Motion {
    type Output = Motion;
    #[inline(always)]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}
impl AddAssign for Motion {
    #[inline(always)]
    fn add_assign(&mut self, o: Motion) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}
impl Neg for Motion {
    type Output = Motion;
    #[inline(always)]
    fn neg(self) -> Motion {
        Motion {
            lin: -self.lin,
            ang: -self.ang,
        }
    }
}
impl Mul<f64> for Motion {
    type Output = Motion;
    #[inline(always)]
    fn mul(self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }
}
