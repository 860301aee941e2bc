//! Spatial quantities in a SIMD-friendly layout for the hot loops of the algorithms.
//!
//! Every 3-vector is four lanes `[x, y, z, 0]`, 32-byte aligned, so a product `R v` is three
//! broadcast-and-FMA steps on whole registers, and a value one step of a recursion stores is
//! reloaded by the next with the same width (no store-forwarding stalls). The interface types
//! stay [`Se3`], [`Inertia`], [`Motion`] and [`Force`]; convert with `From`.
use crate::{Force, Inertia, Mat3, Motion, Se3, Vec3};
use std::ops::{Add, AddAssign, Mul, Sub};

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
#[inline(always)]
fn add(a: &Lanes, b: &Lanes) -> Lanes {
    std::array::from_fn(|l| a[l] + b[l])
}
#[inline(always)]
fn sub(a: &Lanes, b: &Lanes) -> Lanes {
    std::array::from_fn(|l| a[l] - b[l])
}
/// `s a` (written out: `[T; N]::map` is not always inlined, and the call costs more than the
/// arithmetic in these hot paths).
#[inline(always)]
fn scale(a: &Lanes, s: f64) -> Lanes {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s]
}

/// `a · s + b`.
#[inline(always)]
fn scale_add(a: &Lanes, s: f64, b: &Lanes) -> Lanes {
    std::array::from_fn(|l| a[l].mul_add(s, b[l]))
}
#[inline(always)]
fn xyz(v: &Lanes) -> [f64; 3] {
    [v[0], v[1], v[2]]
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

/// Four f64 lanes as one value, for kernels whose lane shuffles the autovectorizer splits
/// into scalar code: an AVX register where the build has AVX2 and FMA, else an array. Both
/// do the same IEEE operations in the same order, so they give the same bits.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx2",
    target_feature = "fma"
))]
mod f4 {
    use super::Lanes;
    use std::arch::x86_64::*;

    // SAFETY (every `unsafe` below without its own note): the intrinsics need AVX, AVX2 or
    // FMA, which this module is compiled only with (the `cfg` above): calling them is sound.

    #[derive(Clone, Copy)]
    pub(super) struct F4(__m256d);

    impl F4 {
        #[inline(always)]
        pub(super) fn load(a: &Lanes) -> F4 {
            // SAFETY: `a` is four initialised f64; the load has no alignment requirement.
            F4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        pub(super) fn get(self) -> Lanes {
            let mut a = [0.0; 4];
            // SAFETY: `a` is four f64 that we may write; no alignment requirement.
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        pub(super) fn splat(x: f64) -> F4 {
            F4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        pub(super) fn sub(self, b: F4) -> F4 {
            F4(unsafe { _mm256_sub_pd(self.0, b.0) })
        }
        #[inline(always)]
        pub(super) fn mul(self, b: F4) -> F4 {
            F4(unsafe { _mm256_mul_pd(self.0, b.0) })
        }
        /// `self · b + c`, one rounding.
        #[inline(always)]
        pub(super) fn mul_add(self, b: F4, c: F4) -> F4 {
            F4(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
        }
        /// `self · b − c`, one rounding.
        #[inline(always)]
        pub(super) fn mul_sub(self, b: F4, c: F4) -> F4 {
            F4(unsafe { _mm256_fmsub_pd(self.0, b.0, c.0) })
        }
        /// `(y, z, x, w)` from `(x, y, z, w)`.
        #[inline(always)]
        pub(super) fn yzx(self) -> F4 {
            F4(unsafe { _mm256_permute4x64_pd::<0b11_00_10_01>(self.0) })
        }
        /// `(z, x, y, w)` from `(x, y, z, w)`.
        #[inline(always)]
        pub(super) fn zxy(self) -> F4 {
            F4(unsafe { _mm256_permute4x64_pd::<0b11_01_00_10>(self.0) })
        }
        /// Lane `l` of `self + x`, the other lanes of `self` (l in 0 … 2).
        #[inline(always)]
        pub(super) fn add_at(self, l: usize, x: f64) -> F4 {
            F4(unsafe {
                let s = _mm256_add_pd(self.0, _mm256_set1_pd(x));
                match l {
                    0 => _mm256_blend_pd::<0b0001>(self.0, s),
                    1 => _mm256_blend_pd::<0b0010>(self.0, s),
                    _ => _mm256_blend_pd::<0b0100>(self.0, s),
                }
            })
        }
        /// `(x + y) + (z + w)`.
        #[inline(always)]
        pub(super) fn sum(self) -> f64 {
            unsafe {
                let (lo, hi) = (
                    _mm256_castpd256_pd128(self.0),
                    _mm256_extractf128_pd::<1>(self.0),
                );
                let s = _mm_add_pd(_mm_unpacklo_pd(lo, hi), _mm_unpackhi_pd(lo, hi));
                _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
            }
        }
    }
}

#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx2",
    target_feature = "fma"
)))]
mod f4 {
    use super::Lanes;

    #[derive(Clone, Copy)]
    pub(super) struct F4(Lanes);

    impl F4 {
        #[inline(always)]
        pub(super) fn load(a: &Lanes) -> F4 {
            F4(*a)
        }
        #[inline(always)]
        pub(super) fn get(self) -> Lanes {
            self.0
        }
        #[inline(always)]
        pub(super) fn splat(x: f64) -> F4 {
            F4([x; 4])
        }
        #[inline(always)]
        fn map2(self, b: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
            F4(std::array::from_fn(|l| f(self.0[l], b.0[l])))
        }
        #[inline(always)]
        pub(super) fn sub(self, b: F4) -> F4 {
            self.map2(b, |x, y| x - y)
        }
        #[inline(always)]
        pub(super) fn mul(self, b: F4) -> F4 {
            self.map2(b, |x, y| x * y)
        }
        #[inline(always)]
        pub(super) fn mul_add(self, b: F4, c: F4) -> F4 {
            F4(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], c.0[l])))
        }
        #[inline(always)]
        pub(super) fn mul_sub(self, b: F4, c: F4) -> F4 {
            F4(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], -c.0[l])))
        }
        #[inline(always)]
        pub(super) fn yzx(self) -> F4 {
            let a = self.0;
            F4([a[1], a[2], a[0], a[3]])
        }
        #[inline(always)]
        pub(super) fn zxy(self) -> F4 {
            let a = self.0;
            F4([a[2], a[0], a[1], a[3]])
        }
        #[inline(always)]
        pub(super) fn add_at(mut self, l: usize, x: f64) -> F4 {
            self.0[l] += x;
            self
        }
        #[inline(always)]
        pub(super) fn sum(self) -> f64 {
            let a = self.0;
            (a[0] + a[1]) + (a[2] + a[3])
        }
    }
}

use f4::F4;

/// [`mat_vec`] on [`F4`]: `Σ_k cols[k] · v[k] + w`, the same roundings.
#[inline(always)]
fn mat_vec4(cols: &[F4; 3], v: [f64; 3], w: F4) -> F4 {
    cols[2].mul_add(
        F4::splat(v[2]),
        cols[1].mul_add(F4::splat(v[1]), cols[0].mul_add(F4::splat(v[0]), w)),
    )
}
/// [`cross`] on [`F4`]: `a.yzx∘b.zxy − a.zxy∘b.yzx`, the same roundings (lane 3 stays zero).
#[inline(always)]
fn cross4(a: F4, b: F4) -> F4 {
    a.yzx().mul(b.zxy()).sub(a.zxy().mul(b.yzx()))
}

/// The rigid transform `[R | t]` as four padded columns (`R`'s three, then `t`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct PaddedSe3 {
    /// The columns of R, padded.
    pub rot: [Lanes; 3],
    /// The translation t, padded.
    pub trans: Lanes,
}

/// A motion vector `(v, ω)`, padded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedMotion {
    /// Linear part v, padded.
    pub lin: Lanes,
    /// Angular part ω, padded.
    pub ang: Lanes,
}

/// A force vector `(f, n)`, padded.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedForce {
    /// Linear part f, padded.
    pub lin: Lanes,
    /// Moment n, padded.
    pub ang: Lanes,
}

/// A spatial inertia `(m, h = m c, I_o)` (see [`Inertia`]), padded; `rot` holds the columns of
/// the symmetric `I_o`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct PaddedInertia {
    /// The columns of I_o, padded.
    pub rot: [Lanes; 3],
    /// The first moment h = m c, padded.
    pub h: Lanes,
    /// The mass m.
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
    /// `self · Rz(q)` given `(sin q, cos q)`: only the first two columns change.
    #[inline(always)]
    pub fn mul_rot_z(&self, s: f64, c: f64) -> PaddedSe3 {
        let [c0, c1, c2] = &self.rot;
        PaddedSe3 {
            rot: [
                std::array::from_fn(|l| c0[l].mul_add(c, c1[l] * s)),
                std::array::from_fn(|l| c1[l].mul_add(c, -c0[l] * s)),
                *c2,
            ],
            trans: self.trans,
        }
    }
    /// `self · Tz(d)`: a translation by d along the local z axis.
    #[inline(always)]
    pub fn mul_trans_z(&self, d: f64) -> PaddedSe3 {
        PaddedSe3 {
            rot: self.rot,
            trans: scale_add(&self.rot[2], d, &self.trans),
        }
    }
    /// `Rᵀ x`: the three column dot products.
    #[inline(always)]
    fn rot_tr_mul(&self, x: &Lanes) -> Lanes {
        [
            dot(&self.rot[0], x),
            dot(&self.rot[1], x),
            dot(&self.rot[2], x),
            0.0,
        ]
    }
    /// Motion vector from parent to local coordinates: `ω' = Rᵀω`, `v' = Rᵀ(v − t × ω)`.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &PaddedMotion) -> PaddedMotion {
        PaddedMotion {
            lin: self.rot_tr_mul(&sub(&m.lin, &cross(&self.trans, &m.ang))),
            ang: self.rot_tr_mul(&m.ang),
        }
    }
    /// Force vector from local to parent coordinates: `f' = Rf`, `n' = Rn + t × Rf`.
    #[inline(always)]
    pub fn act_force(&self, f: &PaddedForce) -> PaddedForce {
        let lin = mat_vec(&self.rot, &xyz(&f.lin), &[0.0; 4]);
        PaddedForce {
            lin,
            ang: mat_vec(&self.rot, &xyz(&f.ang), &cross(&self.trans, &lin)),
        }
    }
    /// The unit rotation about the local z axis, in parent coordinates: `(t × R e_z, R e_z)`.
    #[inline(always)]
    pub fn rot_z_axis(&self) -> PaddedMotion {
        PaddedMotion {
            lin: cross4(F4::load(&self.trans), F4::load(&self.rot[2])).get(),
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
    /// `(X* I X⁻¹) (a, 0) = (m a, h' × a)` with `h' = R h + m t`: an inertia given in the local
    /// frame, in parent coordinates, times a pure linear acceleration `a` (parent coordinates);
    /// the part of [`act_inertia`](Self::act_inertia) that gravity needs.
    #[inline(always)]
    pub fn act_inertia_on_linear(&self, y: &Inertia, a: &Lanes) -> PaddedForce {
        let mt = scale(&self.trans, y.mass);
        let h = mat_vec(&self.rot, &y.h.into(), &mt);
        PaddedForce {
            lin: scale(a, y.mass),
            ang: cross(&h, a),
        }
    }
    /// An inertia given in the local frame, in parent coordinates (`X* I X⁻¹`; the formula of
    /// [`Inertia::transformed`]): with `h_r = R h`, `h' = h_r + m t`,
    /// `I' = R I Rᵀ − t h'ᵀ − h_r tᵀ + (h_r·t + h'·t) 1`.
    #[inline(always)]
    pub fn act_inertia(&self, y: &Inertia) -> PaddedInertia {
        let r = [0, 1, 2].map(|k| F4::load(&self.rot[k]));
        let t = F4::load(&self.trans);
        let zero = F4::splat(0.0);
        let hr = mat_vec4(&r, y.h.into(), zero);
        let h = t.mul_add(F4::splat(y.mass), hr);
        let (p, q) = (hr.mul(t).get(), h.mul(t).get());
        let diag = ((p[0] + p[1]) + p[2]) + ((q[0] + q[1]) + q[2]);
        // R I: columns R · I_k; then (R I) Rᵀ: column k is Σ_j (R I)_j R_kj.
        let ri = [0, 1, 2].map(|k| mat_vec4(&r, y.rot.column(k).into(), zero));
        let hl = h.get();
        let col = |k: usize| {
            let [r0, r1, r2] = &self.rot;
            let rirt = mat_vec4(&ri, [r0[k], r1[k], r2[k]], zero);
            let shift = t.mul_add(F4::splat(hl[k]), hr.mul(F4::splat(self.trans[k])));
            rirt.sub(shift).add_at(k, diag).get()
        };
        PaddedInertia {
            rot: [col(0), col(1), col(2)],
            h: hl,
            mass: y.mass,
        }
    }
}

impl PaddedInertia {
    /// Momentum `I v`: `f = m v − h × ω`, `n = I_o ω + h × v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &PaddedMotion) -> PaddedForce {
        let (h, lin) = (F4::load(&self.h), F4::load(&v.lin));
        let hw = cross4(h, F4::load(&v.ang));
        let hv = cross4(h, lin);
        let cols = [0, 1, 2].map(|k| F4::load(&self.rot[k]));
        PaddedForce {
            lin: lin.mul_sub(F4::splat(self.mass), hw).get(),
            ang: mat_vec4(&cols, [v.ang[0], v.ang[1], v.ang[2]], hv).get(),
        }
    }
}

impl PaddedInertia {
    /// The rate of change `İ = v ×* I − I v×` of this inertia (given in a fixed frame) when its
    /// body moves with the spatial velocity `v = (v_o, ω)` in that frame. It is again of the
    /// `(m, h, I_o)` form: `ṁ = 0`, `ḣ = m v_o + ω × h`,
    /// `İ_o = ω× I_o − I_o ω× − h v_oᵀ − v_o hᵀ + 2 (v_o·h) 1`.
    #[inline(always)]
    pub fn variation(&self, v: &PaddedMotion) -> PaddedInertia {
        let (w, vo, h) = (&v.ang, &v.lin, &self.h);
        let io = &self.rot;
        // I_o ω×: column k is I_o (ω × e_k).
        let io_w = [
            scale_add(&io[1], w[2], &scale(&io[2], -w[1])),
            scale_add(&io[2], w[0], &scale(&io[0], -w[2])),
            scale_add(&io[0], w[1], &scale(&io[1], -w[0])),
        ];
        let diag = 2.0 * dot(vo, h);
        let col = |k: usize| {
            let wi = sub(&cross(w, &io[k]), &io_w[k]);
            let mut col: Lanes = std::array::from_fn(|l| wi[l] - h[l].mul_add(vo[k], vo[l] * h[k]));
            col[k] += diag;
            col
        };
        let rot = [col(0), col(1), col(2)];
        PaddedInertia {
            rot,
            h: scale_add(vo, self.mass, &cross(w, h)),
            mass: 0.0,
        }
    }
}

impl PaddedMotion {
    /// The scalar pairing ⟨m, f⟩ = v·f + ω·n.
    #[inline(always)]
    pub fn dot(&self, f: &PaddedForce) -> f64 {
        // p_l = v_l f_l + ω_l n_l (one rounding), then (p_0 + p_1) + (p_2 + p_3).
        let ang = F4::load(&self.ang).mul(F4::load(&f.ang));
        F4::load(&self.lin).mul_add(F4::load(&f.lin), ang).sum()
    }
    /// `self · s + m`.
    #[inline(always)]
    pub fn scale_add(&self, s: f64, m: &PaddedMotion) -> PaddedMotion {
        PaddedMotion {
            lin: scale_add(&self.lin, s, &m.lin),
            ang: scale_add(&self.ang, s, &m.ang),
        }
    }
    /// `self × (0, e_z)`: the motion cross product with a unit rotation about z.
    #[inline(always)]
    pub fn cross_rot_z(&self) -> PaddedMotion {
        PaddedMotion {
            lin: [self.lin[1], -self.lin[0], 0.0, 0.0],
            ang: [self.ang[1], -self.ang[0], 0.0, 0.0],
        }
    }
    /// `self × (e_z, 0)`: the motion cross product with a unit translation along z.
    #[inline(always)]
    pub fn cross_trans_z(&self) -> PaddedMotion {
        PaddedMotion {
            lin: [self.ang[1], -self.ang[0], 0.0, 0.0],
            ang: [0.0; 4],
        }
    }
    /// Motion cross product `self × m`: `(ω × v_m + v × ω_m, ω × ω_m)`.
    #[inline(always)]
    pub fn cross(&self, m: &PaddedMotion) -> PaddedMotion {
        PaddedMotion {
            lin: add(&cross(&self.ang, &m.lin), &cross(&self.lin, &m.ang)),
            ang: cross(&self.ang, &m.ang),
        }
    }
    /// Force cross product `self ×* f`: `(ω × f, ω × n + v × f)`.
    #[inline(always)]
    pub fn cross_force(&self, f: &PaddedForce) -> PaddedForce {
        PaddedForce {
            lin: cross(&self.ang, &f.lin),
            ang: add(&cross(&self.ang, &f.ang), &cross(&self.lin, &f.lin)),
        }
    }
}

impl Add for PaddedMotion {
    type Output = PaddedMotion;
    #[inline(always)]
    fn add(self, o: PaddedMotion) -> PaddedMotion {
        PaddedMotion {
            lin: add(&self.lin, &o.lin),
            ang: add(&self.ang, &o.ang),
        }
    }
}

impl Add for PaddedForce {
    type Output = PaddedForce;
    #[inline(always)]
    fn add(self, o: PaddedForce) -> PaddedForce {
        PaddedForce {
            lin: add(&self.lin, &o.lin),
            ang: add(&self.ang, &o.ang),
        }
    }
}

impl Sub for PaddedForce {
    type Output = PaddedForce;
    #[inline(always)]
    fn sub(self, o: PaddedForce) -> PaddedForce {
        PaddedForce {
            lin: sub(&self.lin, &o.lin),
            ang: sub(&self.ang, &o.ang),
        }
    }
}

impl Mul<f64> for PaddedForce {
    type Output = PaddedForce;
    #[inline(always)]
    fn mul(self, s: f64) -> PaddedForce {
        PaddedForce {
            lin: scale(&self.lin, s),
            ang: scale(&self.ang, s),
        }
    }
}

impl AddAssign for PaddedForce {
    #[inline(always)]
    fn add_assign(&mut self, o: PaddedForce) {
        *self = *self + o;
    }
}

impl From<&Motion> for PaddedMotion {
    #[inline(always)]
    fn from(m: &Motion) -> Self {
        PaddedMotion {
            lin: lanes(&m.lin),
            ang: lanes(&m.ang),
        }
    }
}

impl From<&PaddedMotion> for Motion {
    #[inline(always)]
    fn from(m: &PaddedMotion) -> Self {
        Motion::new(Vec3::from(xyz(&m.lin)), Vec3::from(xyz(&m.ang)))
    }
}

impl From<&Force> for PaddedForce {
    #[inline(always)]
    fn from(f: &Force) -> Self {
        PaddedForce {
            lin: lanes(&f.lin),
            ang: lanes(&f.ang),
        }
    }
}

impl From<&PaddedForce> for Force {
    #[inline(always)]
    fn from(f: &PaddedForce) -> Self {
        Force::new(Vec3::from(xyz(&f.lin)), Vec3::from(xyz(&f.ang)))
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

impl From<&Inertia> for PaddedInertia {
    #[inline(always)]
    fn from(y: &Inertia) -> Self {
        let c = |j: usize| lanes(&y.rot.column(j).into_owned());
        PaddedInertia {
            rot: [c(0), c(1), c(2)],
            h: lanes(&y.h),
            mass: y.mass,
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

    fn motion(v: [f64; 6]) -> Motion {
        Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
    }

    #[test]
    fn cross_products_and_variation_match_the_matrices() {
        let x = sample([0.2, 1.0, -0.6], -0.7, [0.5, 0.1, -0.3]);
        let ic = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25);
        let y = Inertia::from_com(1.7, Vec3::new(-0.1, 0.25, 0.05), ic);
        let yw = PaddedSe3::from(&x).act_inertia(&y);
        let v = motion([0.4, -1.1, 0.3, 0.9, 0.2, -0.7]);
        let m = motion([-0.2, 0.5, 1.3, -0.4, 0.8, 0.6]);
        let f = Force::new(Vec3::new(0.3, 0.7, -0.2), Vec3::new(1.1, -0.5, 0.4));
        let (pv, pm, pf) = (
            PaddedMotion::from(&v),
            PaddedMotion::from(&m),
            PaddedForce::from(&f),
        );
        assert_relative_eq!(
            Motion::from(&pv.cross(&pm)).to_vec6(),
            v.cross(&m).to_vec6(),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            Force::from(&pv.cross_force(&pf)).to_vec6(),
            v.cross_force(&f).to_vec6(),
            epsilon = 1e-15
        );
        let px = PaddedSe3::from(&x);
        assert_relative_eq!(
            Motion::from(&px.inv_act_motion(&pv)).to_vec6(),
            x.inv_act_motion(&v).to_vec6(),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            Force::from(&px.act_force(&pf)).to_vec6(),
            x.act_force(&f).to_vec6(),
            epsilon = 1e-15
        );
        let (sq, cq) = 0.7f64.sin_cos();
        assert_relative_eq!(
            Se3::from(&px.mul_rot_z(sq, cq)).rot,
            x.mul_rot_z(sq, cq).rot,
            epsilon = 1e-15
        );
        assert_relative_eq!(
            Se3::from(&px.mul_trans_z(0.3)).trans,
            x.mul_trans_z(0.3).trans,
            epsilon = 1e-15
        );
        assert_eq!(Motion::from(&pv.cross_rot_z()), v.cross_rot_z(),);
        assert_eq!(Motion::from(&pv.cross_trans_z()), v.cross_trans_z(),);
        assert_eq!(Inertia::from(&PaddedInertia::from(&y)), y);
        // İ = v×* I − I v×, as 6×6 matrices (columns: the unit motions).
        let yi = Inertia::from(&yw);
        let dy = Inertia::from(&yw.variation(&pv));
        assert_eq!(dy.mass, 0.0);
        for k in 0..6 {
            let mut e = [0.0; 6];
            e[k] = 1.0;
            let e = motion(e);
            let expected = v.cross_force(&yi.mul_motion(&e)) - yi.mul_motion(&v.cross(&e));
            assert_relative_eq!(
                dy.mul_motion(&e).to_vec6(),
                expected.to_vec6(),
                epsilon = 1e-14
            );
        }
        let a = [0.3, -0.2, -9.8, 0.0];
        let g = Force::from(&PaddedSe3::from(&x).act_inertia_on_linear(&y, &a));
        let expected = yi.mul_motion(&Motion::new(Vec3::from(xyz(&a)), Vec3::zeros()));
        assert_relative_eq!(g.to_vec6(), expected.to_vec6(), epsilon = 1e-14);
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
