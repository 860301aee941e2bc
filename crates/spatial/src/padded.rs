//! Spatial quantities in a SIMD-friendly layout for the hot loops of the algorithms.
//!
//! Every 3-vector is four lanes `[x, y, z, 0]`, 32-byte aligned, so a product `R v` is three
//! broadcast-and-FMA steps on whole registers, and a value one step of a recursion stores is
//! reloaded by the next with the same width (no store-forwarding stalls). The interface types
//! stay [`Se3`], [`Inertia`], [`Motion`] and [`Force`]; convert with `From`.
use crate::{Inertia, Mat3, Se3, Vec3};
use std::ops::AddAssign;

/// A 3-vector padded to four lanes (the last lane is zero).
pub type Lanes = [f64; 4];

#[inline(always)]
fn lanes(v: &Vec3) -> Lanes {
    [v.x, v.y, v.z, 0.0]
}
#[inline(always)]
fn cross(a: &Lanes, b: &Lanes) -> Lanes {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
        0.0,
    ]
}
#[inline(always)]
fn dot(a: &Lanes, b: &Lanes) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `Σ_k cols[k] · v[k] + w`: a 3×3 matrix given by its columns times v, plus w.
#[inline(always)]
fn mat_vec(cols: &[Lanes; 3], v: &[f64; 3], w: &Lanes) -> Lanes {
    std::array::from_fn(|l| {
        cols[2][l].mul_add(
            v[2],
            cols[1][l].mul_add(v[1], cols[0][l].mul_add(v[0], w[l])),
        )
    })
}

/// The rigid transform `[R | t]` as four padded columns (`R`'s three, then `t`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct PaddedSe3 {
    pub rot: [Lanes; 3],
    pub trans: Lanes,
}

/// A motion vector `(v, ω)`, padded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedMotion {
    pub lin: Lanes,
    pub ang: Lanes,
}

/// A force vector `(f, n)`, padded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedForce {
    pub lin: Lanes,
    pub ang: Lanes,
}

/// A spatial inertia `(m, h = m c, I_o)` (see [`Inertia`]), padded; `rot` holds the columns of
/// the symmetric `I_o`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedInertia {
    pub rot: [Lanes; 3],
    pub h: Lanes,
    pub mass: f64,
}

impl Default for PaddedSe3 {
    fn default() -> Self {
        Self::from(&Se3::identity())
    }
}

impl PaddedSe3 {
    /// `self · x`: column j is `R_self x_j`, the translation `R_self t_x + t_self`.
    #[inline(always)]
    pub fn mul_se3(&self, x: &Se3) -> PaddedSe3 {
        let col = |j: usize| [x.rot[(0, j)], x.rot[(1, j)], x.rot[(2, j)]];
        PaddedSe3 {
            rot: [
                mat_vec(&self.rot, &col(0), &[0.0; 4]),
                mat_vec(&self.rot, &col(1), &[0.0; 4]),
                mat_vec(&self.rot, &col(2), &[0.0; 4]),
            ],
            trans: mat_vec(&self.rot, &x.trans.into(), &self.trans),
        }
    }
    /// The unit rotation about the local z axis, in parent coordinates: `(t × R e_z, R e_z)`.
    #[inline(always)]
    pub fn rot_z_axis(&self) -> PaddedMotion {
        PaddedMotion {
            lin: cross(&self.trans, &self.rot[2]),
            ang: self.rot[2],
        }
    }
    /// The unit translation along the local z axis, in parent coordinates: `(R e_z, 0)`.
    #[inline(always)]
    pub fn trans_z_axis(&self) -> PaddedMotion {
        PaddedMotion {
            lin: self.rot[2],
            ang: [0.0; 4],
        }
    }
    /// An inertia given in the local frame, in parent coordinates (`X* I X⁻¹`; the formula of
    /// [`Inertia::transformed`]): with `h_r = R h`, `h' = h_r + m t`,
    /// `I' = R I Rᵀ − t h'ᵀ − h_r tᵀ + (h_r·t + h'·t) 1`.
    #[inline(always)]
    pub fn act_inertia(&self, y: &Inertia) -> PaddedInertia {
        let (r, t, m) = (&self.rot, &self.trans, y.mass);
        let hr = mat_vec(r, &y.h.into(), &[0.0; 4]);
        let h: Lanes = std::array::from_fn(|l| t[l].mul_add(m, hr[l]));
        let diag = dot(&hr, t) + dot(&h, t);
        // R I: columns R · I_k; then (R I) Rᵀ: column k is Σ_j (R I)_j R_kj.
        let ri = [0, 1, 2].map(|k| mat_vec(r, &y.rot.column(k).into(), &[0.0; 4]));
        let rot = [0, 1, 2].map(|k| {
            let rirt = mat_vec(&ri, &[r[0][k], r[1][k], r[2][k]], &[0.0; 4]);
            let mut col: Lanes =
                std::array::from_fn(|l| rirt[l] - t[l].mul_add(h[k], hr[l] * t[k]));
            col[k] += diag;
            col
        });
        PaddedInertia { rot, h, mass: m }
    }
}

impl PaddedInertia {
    /// Momentum `I v`: `f = m v − h × ω`, `n = I_o ω + h × v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &PaddedMotion) -> PaddedForce {
        let hw = cross(&self.h, &v.ang);
        let hv = cross(&self.h, &v.lin);
        PaddedForce {
            lin: std::array::from_fn(|l| v.lin[l].mul_add(self.mass, -hw[l])),
            ang: mat_vec(&self.rot, &[v.ang[0], v.ang[1], v.ang[2]], &hv),
        }
    }
}

impl PaddedMotion {
    /// The scalar pairing ⟨m, f⟩ = v·f + ω·n.
    #[inline(always)]
    pub fn dot(&self, f: &PaddedForce) -> f64 {
        let p: Lanes =
            std::array::from_fn(|l| self.lin[l].mul_add(f.lin[l], self.ang[l] * f.ang[l]));
        (p[0] + p[1]) + (p[2] + p[3])
    }
}

impl AddAssign for PaddedInertia {
    #[inline(always)]
    fn add_assign(&mut self, o: PaddedInertia) {
        for k in 0..3 {
            for l in 0..4 {
                self.rot[k][l] += o.rot[k][l];
            }
        }
        for l in 0..4 {
            self.h[l] += o.h[l];
        }
        self.mass += o.mass;
    }
}

impl From<&Se3> for PaddedSe3 {
    #[inline(always)]
    fn from(x: &Se3) -> Self {
        let c = |j: usize| lanes(&x.rot.column(j).into_owned());
        PaddedSe3 {
            rot: [c(0), c(1), c(2)],
            trans: lanes(&x.trans),
        }
    }
}

impl From<&PaddedSe3> for Se3 {
    #[inline(always)]
    fn from(x: &PaddedSe3) -> Self {
        let [c0, c1, c2] = &x.rot;
        let t = &x.trans;
        Se3 {
            rot: Mat3::new(
                c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2],
            ),
            trans: Vec3::new(t[0], t[1], t[2]),
        }
    }
}

impl From<&PaddedInertia> for Inertia {
    fn from(y: &PaddedInertia) -> Self {
        let [c0, c1, c2] = &y.rot;
        Inertia {
            mass: y.mass,
            h: Vec3::new(y.h[0], y.h[1], y.h[2]),
            rot: Mat3::new(
                c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2],
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{axis_angle, Force, Motion};
    use approx::assert_relative_eq;

    fn sample(axis: [f64; 3], angle: f64, t: [f64; 3]) -> Se3 {
        Se3::new(axis_angle(&Vec3::from(axis), angle), Vec3::from(t))
    }

    #[test]
    fn product_matches_se3() {
        let a = sample([0.3, -1.0, 0.4], 0.9, [0.2, -0.5, 1.1]);
        let b = sample([-0.7, 0.2, 1.0], -2.1, [-0.4, 0.3, 0.8]);
        let ab = Se3::from(&PaddedSe3::from(&a).mul_se3(&b));
        let expected = a * b;
        assert_relative_eq!(ab.rot, expected.rot, epsilon = 1e-15);
        assert_relative_eq!(ab.trans, expected.trans, epsilon = 1e-15);
        assert_eq!(Se3::from(&PaddedSe3::from(&a)), a);
    }

    #[test]
    fn inertia_axes_and_pairing_match_the_interface_types() {
        let x = sample([1.0, 0.5, -0.3], 1.2, [-0.4, 0.9, 0.2]);
        let ic = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25);
        let y = Inertia::from_com(2.5, Vec3::new(0.1, -0.2, 0.3), ic);
        let px = PaddedSe3::from(&x);
        let yw = px.act_inertia(&y);
        let expected = y.transformed(&x);
        let got = Inertia::from(&yw);
        assert_relative_eq!(got.rot, expected.rot, epsilon = 1e-14);
        assert_relative_eq!(got.h, expected.h, epsilon = 1e-14);
        assert_eq!(got.mass, expected.mass);

        let s = px.rot_z_axis();
        let s_ref = x.act_motion(&Motion::new(Vec3::zeros(), Vec3::z()));
        assert_relative_eq!(
            Vec3::new(s.lin[0], s.lin[1], s.lin[2]),
            s_ref.lin,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            Vec3::new(s.ang[0], s.ang[1], s.ang[2]),
            s_ref.ang,
            epsilon = 1e-15
        );
        let p = px.trans_z_axis();
        assert_relative_eq!(
            Vec3::new(p.lin[0], p.lin[1], p.lin[2]),
            x.rot.column(2).into_owned(),
            epsilon = 0.0
        );

        let f = yw.mul_motion(&s);
        let f_ref: Force = expected.mul_motion(&s_ref);
        assert_relative_eq!(
            Vec3::new(f.lin[0], f.lin[1], f.lin[2]),
            f_ref.lin,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            Vec3::new(f.ang[0], f.ang[1], f.ang[2]),
            f_ref.ang,
            epsilon = 1e-14
        );
        assert_relative_eq!(s.dot(&f), s_ref.dot(&f_ref), epsilon = 1e-14);
    }
}
