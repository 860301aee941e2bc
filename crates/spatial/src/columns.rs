//! A rigid transform in a SIMD-friendly layout, for the hot loops of the algorithms.
use crate::{Mat3, Se3, Vec3};

/// The rigid transform `[R | t]` as four columns of four lanes (`R`'s three columns, then
/// `t`; the fourth lane is zero), aligned to 32 bytes. Composing `self · X` is then one
/// broadcast-and-FMA sequence per column on whole registers, and a transform stored by one
/// step of a kinematic chain is reloaded by the next without being split. [`Se3`] stays the
/// interface type; convert with `From`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Se3Columns {
    pub cols: [[f64; 4]; 4],
}

impl Default for Se3Columns {
    fn default() -> Self {
        Self::from(&Se3::identity())
    }
}

impl Se3Columns {
    /// `self · x`: column j is `R_self x_j` (plus `t_self` for the translation column).
    #[inline(always)]
    pub fn mul_se3(&self, x: &Se3) -> Se3Columns {
        let [a0, a1, a2, a3] = &self.cols;
        let r = &x.rot;
        // R_self · v + w, lane by lane.
        let rotate = |v: [f64; 3], w: [f64; 4]| -> [f64; 4] {
            std::array::from_fn(|l| {
                a2[l].mul_add(v[2], a1[l].mul_add(v[1], a0[l].mul_add(v[0], w[l])))
            })
        };
        Se3Columns {
            cols: [
                rotate(r.column(0).into(), [0.0; 4]),
                rotate(r.column(1).into(), [0.0; 4]),
                rotate(r.column(2).into(), [0.0; 4]),
                rotate(x.trans.into(), *a3),
            ],
        }
    }
}

impl From<&Se3> for Se3Columns {
    #[inline(always)]
    fn from(x: &Se3) -> Self {
        let col = |v: [f64; 3]| [v[0], v[1], v[2], 0.0];
        let r = &x.rot;
        Se3Columns {
            cols: [
                col(r.column(0).into()),
                col(r.column(1).into()),
                col(r.column(2).into()),
                col(x.trans.into()),
            ],
        }
    }
}

impl From<&Se3Columns> for Se3 {
    #[inline(always)]
    fn from(x: &Se3Columns) -> Self {
        let [c0, c1, c2, t] = &x.cols;
        Se3 {
            rot: Mat3::new(
                c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2],
            ),
            trans: Vec3::new(t[0], t[1], t[2]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axis_angle;
    use approx::assert_relative_eq;

    #[test]
    fn product_matches_se3() {
        let a = Se3::new(
            axis_angle(&Vec3::new(0.3, -1.0, 0.4), 0.9),
            Vec3::new(0.2, -0.5, 1.1),
        );
        let b = Se3::new(
            axis_angle(&Vec3::new(-0.7, 0.2, 1.0), -2.1),
            Vec3::new(-0.4, 0.3, 0.8),
        );
        let ab = Se3::from(&Se3Columns::from(&a).mul_se3(&b));
        let expected = a * b;
        assert_relative_eq!(ab.rot, expected.rot, epsilon = 1e-15);
        assert_relative_eq!(ab.trans, expected.trans, epsilon = 1e-15);
        assert_eq!(Se3::from(&Se3Columns::from(&a)), a);
    }
}
