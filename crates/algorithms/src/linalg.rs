//! Small dense helpers that allocate nothing: the articulated-inertia congruence, an
//! in-place Cholesky factorisation and an in-place LU factorisation with partial pivoting.
use ambf_spatial::{skew, Mat3, Mat6, Se3};
use nalgebra::{DMatrix, DVectorViewMut};

/// `X* I Xᵀ*`: a 6×6 inertia (acting on `[v; ω]`) expressed in the parent frame of `x`, by
/// 3×3 blocks. With `I = [[A, B], [Bᵀ, C]]`, `T = [t]×` and tildes for `R (·) Rᵀ`:
/// `A' = Ã`, `B' = B̃ − Ã T`, `C' = C̃ + T B̃ + (T B̃)ᵀ − T Ã T`.
pub(crate) fn inertia_to_parent(x: &Se3, i: &Mat6) -> Mat6 {
    let r = &x.rot;
    let rt = r.transpose();
    let a: Mat3 = r * i.fixed_view::<3, 3>(0, 0) * rt;
    let b: Mat3 = r * i.fixed_view::<3, 3>(0, 3) * rt;
    let c: Mat3 = r * i.fixed_view::<3, 3>(3, 3) * rt;
    let t = skew(&x.trans);
    let at = a * t;
    let b2 = b - at;
    let tb = t * b;
    let c2 = c + tb + tb.transpose() - t * at;
    let mut out = Mat6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b2);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b2.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c2);
    out
}

/// In-place Cholesky `A = L Lᵀ` of the symmetric matrix in `l` (lower triangle written; the
/// upper triangle is zeroed). Returns false if A is not positive definite.
pub fn cholesky_in_place(l: &mut DMatrix<f64>) -> bool {
    let n = l.nrows();
    for j in 0..n {
        let mut d = l[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return false;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = l[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / d;
        }
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    true
}

/// Solves `L y = b` in place (forward substitution) for a lower-triangular L.
pub fn forward_substitute(l: &DMatrix<f64>, mut b: DVectorViewMut<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Solves `Lᵀ x = y` in place (back substitution) for a lower-triangular L.
pub fn backward_substitute(l: &DMatrix<f64>, mut y: DVectorViewMut<f64>) {
    let n = l.nrows();
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * y[k];
        }
        y[i] = s / l[(i, i)];
    }
}

/// Solves `L Lᵀ x = b` in place, with L from [`cholesky_in_place`].
pub fn cholesky_solve(l: &DMatrix<f64>, b: &mut nalgebra::DVector<f64>) {
    forward_substitute(l, b.column_mut(0));
    backward_substitute(l, b.column_mut(0));
}

/// In-place LU factorisation with partial pivoting, `P A = L U` (Golub & Van Loan, Alg.
/// 3.4.1): `a` is overwritten by L (unit lower triangle, below the diagonal) and U, `perm[i]`
/// is the row of A that ended in row i. Returns false if a pivot is zero (A singular).
pub fn lu_in_place(a: &mut DMatrix<f64>, perm: &mut [usize]) -> bool {
    let n = a.nrows();
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    for k in 0..n {
        let (mut best, mut pivot) = (k, a[(k, k)].abs());
        for r in k + 1..n {
            if a[(r, k)].abs() > pivot {
                best = r;
                pivot = a[(r, k)].abs();
            }
        }
        if pivot == 0.0 || !pivot.is_finite() {
            return false;
        }
        if best != k {
            a.swap_rows(k, best);
            perm.swap(k, best);
        }
        let d = a[(k, k)];
        for r in k + 1..n {
            let f = a[(r, k)] / d;
            a[(r, k)] = f;
            for c in k + 1..n {
                let u = a[(k, c)];
                a[(r, c)] -= f * u;
            }
        }
    }
    true
}

/// Solves `A x = b` in place (`b` becomes x) from [`lu_in_place`]'s factors; `work` has
/// A's size.
pub fn lu_solve(
    lu: &DMatrix<f64>,
    perm: &[usize],
    b: &mut nalgebra::DVector<f64>,
    work: &mut nalgebra::DVector<f64>,
) {
    let n = lu.nrows();
    for i in 0..n {
        work[i] = b[perm[i]];
    }
    for i in 0..n {
        let mut s = work[i];
        for j in 0..i {
            s -= lu[(i, j)] * work[j];
        }
        work[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = work[i];
        for j in i + 1..n {
            s -= lu[(i, j)] * work[j];
        }
        work[i] = s / lu[(i, i)];
    }
    b.copy_from(work);
}

/// Inverse of a symmetric positive semi-definite 6×6 matrix that stays bounded at
/// singularities: `(A + μ² 1)⁻¹` (damped least squares, ‖·‖ ≤ 1/μ²) by Cholesky; when that
/// fails (μ = 0 and A singular), the pseudo-inverse from the eigen-decomposition, dropping
/// eigenvalues below 1e-12 σ_max.
pub fn damped_inverse(a: &Mat6, damping: f64) -> Mat6 {
    let b = a + Mat6::identity() * (damping * damping);
    if let Some(chol) = b.cholesky() {
        let inv = chol.inverse();
        if inv.iter().all(|x| x.is_finite()) {
            return inv;
        }
    }
    let eig = nalgebra::SymmetricEigen::new(b);
    let smax = eig.eigenvalues.max().max(0.0);
    let mut inv = Mat6::zeros();
    for k in 0..6 {
        let s = eig.eigenvalues[k];
        if s > 1e-12 * smax && s > 0.0 {
            let v = eig.eigenvectors.column(k);
            inv += v * v.transpose() * (1.0 / s);
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;
    use ambf_spatial::{axis_angle, Vec3};
    use approx::assert_relative_eq;

    #[test]
    fn congruence_matches_dense() {
        let x = Se3::new(
            axis_angle(&Vec3::new(0.2, 1.0, -0.4), 0.8),
            Vec3::new(0.3, -0.7, 0.5),
        );
        let mut i = Mat6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 5) as f64 * 0.1 + if r == c { 2.0 } else { 0.0 }
        });
        i = i + i.transpose();
        let xf = x.to_force_matrix();
        assert_relative_eq!(
            inertia_to_parent(&x, &i),
            xf * i * xf.transpose(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn cholesky_solves() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        assert_relative_eq!(&l * l.transpose(), a, epsilon = 1e-13);
        let b = nalgebra::DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut x = b.clone();
        cholesky_solve(&l, &mut x);
        assert_relative_eq!(&a * x, b, epsilon = 1e-13);
        let mut not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut not_pd));
    }
}

#[cfg(test)]
mod lu_tests {
    use super::{lu_in_place, lu_solve};
    use nalgebra::{DMatrix, DVector};

    /// A matrix that needs pivoting (a zero leading entry) is solved to round-off; a singular
    /// one is refused.
    #[test]
    fn lu_with_pivoting_solves_and_refuses_a_singular_matrix() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, -1.0, 3.0, 4.0, 0.5, -2.0]);
        let x = DVector::from_vec(vec![0.3, -1.2, 2.5]);
        let mut b = &a * &x;
        let (mut lu, mut perm, mut work) = (a.clone(), vec![0; 3], DVector::zeros(3));
        assert!(lu_in_place(&mut lu, &mut perm));
        lu_solve(&lu, &perm, &mut b, &mut work);
        assert!((b - x).amax() < 1e-14);
        let mut singular = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        assert!(!lu_in_place(&mut singular, &mut [0; 2]));
    }
}
