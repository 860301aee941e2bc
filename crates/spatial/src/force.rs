//! Spatial force vectors (wrenches, momenta).
use crate::{Vec3, Vec6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A spatial force vector: linear force and moment about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// Linear force f (N).
    pub lin: Vec3,
    /// Moment n about the frame origin (N m).
    pub ang: Vec3,
}

impl Force {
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
    /// As a 6-vector `[f; n]`.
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
}

impl Add for Force {
    type Output = Force;
    #[inline(always)]
    fn add(self, o: Force) -> Force {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}
impl Sub for Force {
    type Output = Force;
    #[inline(always)]
    fn sub(self, o: Force) -> Force {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}
impl AddAssign for Force {
    #[inline(always)]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}
impl SubAssign for Force {
    #[inline(always)]
    fn sub_assign(&mut self, o: Force) {
        self.lin -= o.lin;
        self.ang -= o.ang;
    }
}
impl Neg for Force {
    type Output = Force;
    #[inline(always)]
    fn neg(self) -> Force {
        Force {
            lin: -self.lin,
            ang: -self.ang,
        }
    }
}
impl Mul<f64> for Force {
    type Output = Force;
    #[inline(always)]
    fn mul(self, s: f64) -> Force {
        Force {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }
}
