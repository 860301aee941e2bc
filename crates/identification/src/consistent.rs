//! A physically consistent estimate: every link's parameters those of a rigid body, by the
//! log-Cholesky parametrisation of the pseudo-inertia (Rucker & Wensing 2022; Wensing,
//! Kim & Slotine 2017).
//!
//! A link's pseudo-inertia `J = [[Σ, h], [hᵀ, m]]` (Σ = ½ tr(Ī)·1 − Ī, Ī the inertia about the
//! link origin, h = m·c) is positive definite exactly when the link is a physical body with
//! positive mass. Writing `J = U Uᵀ` with
//! `U = e^α [[e^{d₁}, s₁₂, s₁₃, t₁], [0, e^{d₂}, s₂₃, t₂], [0, 0, e^{d₃}, t₃], [0, 0, 0, 1]]`
//! maps any ten real numbers φ = (α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃) to a consistent
//! link, and every consistent link (positive definite J) to one φ. The joint terms stay free.
//!
//! The estimate minimises the least-squares cost of the base parameters in its square-root
//! form, `|W_b β − τ|² = |R β − z|² + const` (R, z from the thin QR of the stacked rows, or
//! from the normal equations' Cholesky factor) with β = K θ(φ), plus `μ |P (θ(φ) − θ₀)|²` with P the
//! projection onto the null space of K (what no torque sees; μ = 1e-12 of the scale of N):
//! among the parameters with the same torques it picks the ones nearest the file's, without
//! pulling on β. Levenberg–Marquardt from the file's own (consistent) parameters, on the
//! residual `R β − z` with the analytic Jacobian of θ(φ).
use ambf_algorithms::{BaseParameters, LINK_PARAMETERS};
use nalgebra::{DMatrix, DVector, Matrix4};

/// θ of one link from its pseudo-inertia J (linear in J): m = J₄₄, h = J₁:₃,₄,
/// Ī = tr(Σ)·1 − Σ with Σ = J₁:₃,₁:₃.
fn theta_from_pseudo(j: &Matrix4<f64>) -> [f64; LINK_PARAMETERS] {
    let sigma = j.fixed_view::<3, 3>(0, 0);
    let tr = sigma.trace();
    let i = |r: usize, c: usize| {
        if r == c {
            tr - sigma[(r, c)]
        } else {
            -sigma[(r, c)]
        }
    };
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        i(0, 0),
        i(0, 1),
        i(1, 1),
        i(0, 2),
        i(1, 2),
        i(2, 2),
    ]
}

/// U of the log-Cholesky parameters φ = (α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃).
fn u_of(p: &[f64; LINK_PARAMETERS]) -> Matrix4<f64> {
    let [alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3] = *p;
    Matrix4::new(
        d1.exp(),
        s12,
        s13,
        t1,
        0.0,
        d2.exp(),
        s23,
        t2,
        0.0,
        0.0,
        d3.exp(),
        t3,
        0.0,
        0.0,
        0.0,
        1.0,
    ) * alpha.exp()
}

/// θ of one link (`[m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` about the link
/// origin) from its log-Cholesky parameters.
pub fn link_parameters_from_log_cholesky(p: &[f64; LINK_PARAMETERS]) -> [f64; LINK_PARAMETERS] {
    let u = u_of(p);
    theta_from_pseudo(&(u * u.transpose()))
}

/// ∂θ/∂φ of one link (10 × 10, column i for φ_i): `∂J = ∂U Uᵀ + U ∂Uᵀ` through the linear map.
fn link_jacobian(p: &[f64; LINK_PARAMETERS]) -> [[f64; LINK_PARAMETERS]; LINK_PARAMETERS] {
    let u = u_of(p);
    let e = p[0].exp();
    let unit = |r: usize, c: usize, v: f64| {
        let mut m = Matrix4::zeros();
        m[(r, c)] = v;
        m
    };
    let du = [
        u,
        unit(0, 0, e * p[1].exp()),
        unit(1, 1, e * p[2].exp()),
        unit(2, 2, e * p[3].exp()),
        unit(0, 1, e),
        unit(1, 2, e),
        unit(0, 2, e),
        unit(0, 3, e),
        unit(1, 3, e),
        unit(2, 3, e),
    ];
    du.map(|d| theta_from_pseudo(&(d * u.transpose() + u * d.transpose())))
}

/// The log-Cholesky parameters of a link whose pseudo-inertia is positive definite (`None`
/// otherwise: a massless or flat link).
pub fn log_cholesky_of(theta: &[f64; LINK_PARAMETERS]) -> Option<[f64; LINK_PARAMETERS]> {
    let [m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz] = *theta;
    let tr_i = ixx + iyy + izz;
    let sig = |a: f64| 0.5 * tr_i - a;
    let j = Matrix4::new(
        sig(ixx),
        -ixy,
        -ixz,
        hx,
        -ixy,
        sig(iyy),
        -iyz,
        hy,
        -ixz,
        -iyz,
        sig(izz),
        hz,
        hx,
        hy,
        hz,
        m,
    );
    // J = U Uᵀ with U upper triangular: the Cholesky factor of J with rows and columns
    // reversed (P J P = L Lᵀ → U = P L P).
    let p = Matrix4::from_fn(|r, c| if r + c == 3 { 1.0 } else { 0.0 });
    let l = (p * j * p).cholesky()?.l();
    let u = p * l * p;
    let alpha = u[(3, 3)].ln();
    let e = alpha.exp();
    let v = |r: usize, c: usize| u[(r, c)] / e;
    Some([
        alpha,
        v(0, 0).ln(),
        v(1, 1).ln(),
        v(2, 2).ln(),
        v(0, 1),
        v(1, 2),
        v(0, 2),
        v(0, 3),
        v(1, 3),
        v(2, 3),
    ])
}

/// The most Levenberg–Marquardt iterations.
const MAX_ITERATIONS: usize = 3000;

/// The consistent estimate's result.
#[derive(Clone, Debug)]
pub struct ConsistentEstimate {
    /// θ̂: every link physical (the joint terms as estimated).
    pub theta: Vec<f64>,
    /// β̂ = K θ̂.
    pub beta: Vec<f64>,
    /// `|R β̂ − z|²`: the cost above the unconstrained optimum's.
    pub excess_cost: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// The consistent estimate from the square-root form `(R, z)` of the base rows' cost, the
/// base parameters and the file's θ₀ (links first, then the joint terms). `links`: the
/// number of links. Links whose θ₀ is not positive definite (massless) keep θ₀.
pub fn consistent_estimate(
    rf: &DMatrix<f64>,
    z: &DVector<f64>,
    base: &BaseParameters,
    theta0: &[f64],
    links: usize,
) -> Option<ConsistentEstimate> {
    let r = base.len();
    let p = theta0.len();
    let k = &base.combination;
    // Variables: φ of every link with a positive definite θ₀, then every joint term.
    let mut fixed = vec![false; links];
    let mut x = Vec::new();
    for (l, f) in fixed.iter_mut().enumerate() {
        let t: [f64; LINK_PARAMETERS] = theta0[l * LINK_PARAMETERS..(l + 1) * LINK_PARAMETERS]
            .try_into()
            .ok()?;
        match log_cholesky_of(&t) {
            Some(phi) => x.extend(phi),
            None => *f = true,
        }
    }
    let rigid = links * LINK_PARAMETERS;
    x.extend(&theta0[rigid..]);
    let theta_of = |x: &[f64]| -> Vec<f64> {
        let mut th = theta0.to_vec();
        let mut c = 0;
        for (l, &f) in fixed.iter().enumerate() {
            if f {
                continue;
            }
            let phi: [f64; LINK_PARAMETERS] = x[c..c + LINK_PARAMETERS].try_into().unwrap();
            th[l * LINK_PARAMETERS..(l + 1) * LINK_PARAMETERS]
                .copy_from_slice(&link_parameters_from_log_cholesky(&phi));
            c += LINK_PARAMETERS;
        }
        th[rigid..].copy_from_slice(&x[c..]);
        th
    };
    let mu = 1e-12
        * rf.column_iter()
            .map(|c| c.norm_squared())
            .fold(0.0, f64::max);
    // P = I − Kᵀ(K Kᵀ)⁻¹ K: the directions of θ no torque sees.
    let kkt = (k * k.transpose()).cholesky()?;
    let null = DMatrix::identity(p, p) - k.transpose() * kkt.solve(k);
    // e(x) = A θ(x) − c with A = [R K; √μ P], c = [z; √μ P θ₀].
    let mut a = DMatrix::zeros(r + p, p);
    a.rows_mut(0, r).copy_from(&(rf * k));
    a.rows_mut(r, p).copy_from(&(&null * mu.sqrt()));
    let theta0v = DVector::from_column_slice(theta0);
    let mut c = DVector::zeros(r + p);
    c.rows_mut(0, r).copy_from(z);
    c.rows_mut(r, p).copy_from(&(&null * &theta0v * mu.sqrt()));
    let residual = |x: &[f64]| -> DVector<f64> { &a * DVector::from_vec(theta_of(x)) - &c };
    // ∂θ/∂x (p × nx): the links' analytic blocks, the identity on the joint terms.
    let dtheta = |x: &[f64]| -> DMatrix<f64> {
        let mut d = DMatrix::zeros(p, x.len());
        let mut col = 0;
        for (link, &f) in fixed.iter().enumerate() {
            if f {
                continue;
            }
            let phi: [f64; LINK_PARAMETERS] = x[col..col + LINK_PARAMETERS].try_into().unwrap();
            for (i, column) in link_jacobian(&phi).iter().enumerate() {
                for (r_, v) in column.iter().enumerate() {
                    d[(link * LINK_PARAMETERS + r_, col + i)] = *v;
                }
            }
            col += LINK_PARAMETERS;
        }
        for (i, row) in (rigid..p).enumerate() {
            d[(row, col + i)] = 1.0;
        }
        d
    };
    let nx = x.len();
    let mut e = residual(&x);
    let mut cost = e.norm_squared();
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for _ in 0..MAX_ITERATIONS {
        iterations += 1;
        let jac = &a * dtheta(&x);
        let jtj = jac.transpose() * &jac;
        let jte = jac.transpose() * &e;
        let top = (0..nx).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
        let mut improved = false;
        for _ in 0..30 {
            let mut m = jtj.clone();
            for i in 0..nx {
                m[(i, i)] += lambda * jtj[(i, i)].max(1e-12 * top);
            }
            let Some(step) = m.cholesky().map(|ch| ch.solve(&(-&jte))) else {
                lambda *= 10.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
            let en = residual(&xn);
            let cn = en.norm_squared();
            if cn.is_finite() && cn < cost {
                let done = (cost - cn) <= 1e-15 * cost.max(1e-300);
                x = xn;
                e = en;
                cost = cn;
                lambda = (lambda / 5.0).max(1e-15);
                improved = !done;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let theta = theta_of(&x);
    let beta: Vec<f64> = (k * DVector::from_column_slice(&theta))
        .iter()
        .copied()
        .collect();
    let excess = (rf * DVector::from_column_slice(&beta) - z).norm_squared();
    Some(ConsistentEstimate {
        theta,
        beta,
        excess_cost: excess,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_algorithms::{inertia_from_parameters, inertia_parameters};
    use ambf_spatial::{Inertia, Mat3, Vec3};

    #[test]
    fn log_cholesky_round_trips_physical_links_and_maps_anything_to_one() {
        let mut rng = crate::rng::Lcg(7);
        let mut u = || rng.u() - 0.5;
        for _ in 0..100 {
            // A physical link: a box's principal moments rotated, at an offset COM.
            let (a, b, c) = (0.05 + u().abs(), 0.05 + u().abs(), 0.05 + u().abs());
            let d = Mat3::from_diagonal(&Vec3::new(b * b + c * c, a * a + c * c, a * a + b * b));
            let r = nalgebra::Rotation3::from_euler_angles(u() * 6.0, u() * 6.0, u() * 6.0)
                .into_inner();
            let mass = 0.1 + 3.0 * u().abs();
            let inertia = Inertia::from_com(
                mass,
                Vec3::new(u(), u(), u()) * 0.3,
                r * d * r.transpose() * (mass / 12.0),
            );
            let theta = inertia_parameters(&inertia);
            let phi = log_cholesky_of(&theta).expect("a physical link has a log-Cholesky form");
            let back = link_parameters_from_log_cholesky(&phi);
            for (x, y) in theta.iter().zip(&back) {
                assert!((x - y).abs() < 1e-12 * (1.0 + x.abs()), "{x} vs {y}");
            }
            // Any φ is a physical link: positive mass, PSD inertia about the COM, triangle.
            let any: [f64; LINK_PARAMETERS] = std::array::from_fn(|_| 3.0 * u());
            let t = link_parameters_from_log_cholesky(&any);
            assert!(t[0] > 0.0);
            let ic = inertia_from_parameters(&t).inertia_at_com();
            let moments = ambf_spatial::principal_moments(&ic, 1e-9);
            assert!(
                matches!(moments, ambf_spatial::PrincipalMoments::Physical(_)),
                "{moments:?}"
            );
        }
        // A massless link has none.
        assert!(log_cholesky_of(&[0.0; LINK_PARAMETERS]).is_none());
    }
}
