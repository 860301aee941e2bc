//! Rank-revealing least squares for the loop constraints, allocation-free after construction:
//! Householder QR with column pivoting (Golub & Van Loan 2013, §5.4.2), the minimum-norm
//! least-squares solution through the QR of Aᵀ (a complete orthogonal decomposition), and the
//! two-level prioritised solve of the loop closure.
//!
//! Rank decisions drop the pivots `|R_kk| ≤ 1e-9 · scale` (the same relative tolerance the
//! closure has always used), so that a block that is zero up to round-off stays zero instead of
//! having its round-off inverted.
// Index loops read like the textbook algorithms here.
#![allow(clippy::needless_range_loop)]

/// Relative tolerance of the rank decisions.
pub(crate) const RANK_TOL: f64 = 1e-9;

/// `A P = Q R` of an m × n matrix (column-major, in place), Q = H₀ H₁ … H_{r−1} as Householder
/// reflectors `H_k = 1 − τ_k v_k v_kᵀ` (v_k stored below the diagonal, implicit unit head),
/// stopped at the numerical rank r.
#[derive(Clone, Debug)]
pub(crate) struct PivotedQr {
    m: usize,
    n: usize,
    a: Vec<f64>,
    tau: Vec<f64>,
    /// Column k of `A P` is column `perm[k]` of A.
    perm: Vec<usize>,
    pub rank: usize,
}

impl PivotedQr {
    pub fn with_capacity(m: usize, n: usize) -> Self {
        Self {
            m: 0,
            n: 0,
            a: vec![0.0; m * n],
            tau: vec![0.0; m.min(n)],
            perm: vec![0; n],
            rank: 0,
        }
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i + j * self.m]
    }

    /// R's entry (i, j) of the factorisation (zero below the diagonal, where the reflectors
    /// are stored).
    #[inline]
    pub fn r(&self, i: usize, j: usize) -> f64 {
        if i > j {
            0.0
        } else {
            self.at(i, j)
        }
    }

    /// Factors the m × n matrix with entries `get(i, j)`. With `pivot`, the column of largest
    /// remaining norm goes first and the factorisation stops at the first pivot below `tol`;
    /// without, all min(m, n) steps run (for a matrix known to have full column rank).
    pub fn factor(
        &mut self,
        m: usize,
        n: usize,
        get: impl Fn(usize, usize) -> f64,
        pivot: bool,
        tol: f64,
    ) {
        debug_assert!(m * n <= self.a.len() && n <= self.perm.len());
        self.m = m;
        self.n = n;
        for j in 0..n {
            for i in 0..m {
                self.a[i + j * m] = get(i, j);
            }
            self.perm[j] = j;
        }
        self.rank = 0;
        for k in 0..m.min(n) {
            if pivot {
                let norm2 = |s: &Self, j: usize| (k..m).map(|i| s.at(i, j).powi(2)).sum::<f64>();
                let (mut best, mut best_norm) = (k, norm2(self, k));
                for j in k + 1..n {
                    let nj = norm2(self, j);
                    if nj > best_norm {
                        (best, best_norm) = (j, nj);
                    }
                }
                if best_norm.sqrt().partial_cmp(&tol) != Some(std::cmp::Ordering::Greater) {
                    break;
                }
                if best != k {
                    for i in 0..m {
                        self.a.swap(i + k * m, i + best * m);
                    }
                    self.perm.swap(k, best);
                }
            }
            // Reflector that maps a[k.., k] onto β e₁, β = −sign(x₀) ‖x‖.
            let x0 = self.at(k, k);
            let norm = (k..m).map(|i| self.at(i, k).powi(2)).sum::<f64>().sqrt();
            let beta = if x0 >= 0.0 { -norm } else { norm };
            if norm == 0.0 {
                self.tau[k] = 0.0;
            } else {
                self.tau[k] = (beta - x0) / beta;
                let scale = 1.0 / (x0 - beta);
                for i in k + 1..m {
                    self.a[i + k * m] *= scale;
                }
                self.a[k + k * m] = beta;
                for j in k + 1..n {
                    let mut s = self.at(k, j);
                    for i in k + 1..m {
                        s += self.at(i, k) * self.at(i, j);
                    }
                    s *= self.tau[k];
                    self.a[k + j * m] -= s;
                    for i in k + 1..m {
                        self.a[i + j * m] -= s * self.at(i, k);
                    }
                }
            }
            self.rank = k + 1;
        }
    }

    fn reflect(&self, k: usize, v: &mut [f64]) {
        let mut s = v[k];
        for i in k + 1..self.m {
            s += self.at(i, k) * v[i];
        }
        s *= self.tau[k];
        v[k] -= s;
        for i in k + 1..self.m {
            v[i] -= s * self.at(i, k);
        }
    }

    /// `v ← Qᵀ v` (length m).
    pub fn apply_qt(&self, v: &mut [f64]) {
        for k in 0..self.rank {
            self.reflect(k, v);
        }
    }

    /// `v ← Q v` (length m).
    pub fn apply_q(&self, v: &mut [f64]) {
        for k in (0..self.rank).rev() {
            self.reflect(k, v);
        }
    }
}

/// Minimum-norm least squares `x = A⁺ b` of an m × n matrix A by the pivoted QR of Aᵀ:
/// `Aᵀ P = Q [R₁₁ R₁₂; 0 0]`, so `A x = b` reads `T y = Pᵀ b` with `T = [R₁₁ R₁₂]ᵀ` (m × r,
/// full column rank), `x = Q [y; 0]`; T is square triangular when the rows are independent
/// and otherwise solved by its own QR. The columns r… of Q span the null space of A.
#[derive(Clone, Debug)]
pub(crate) struct MinNormLsq {
    at: PivotedQr,
    t: PivotedQr,
    m: usize,
    n: usize,
    c: Vec<f64>,
}

impl MinNormLsq {
    pub fn with_capacity(m: usize, n: usize) -> Self {
        Self {
            at: PivotedQr::with_capacity(n, m),
            t: PivotedQr::with_capacity(m, m),
            m: 0,
            n: 0,
            c: vec![0.0; m.max(n)],
        }
    }

    pub fn rank(&self) -> usize {
        self.at.rank
    }

    /// Factors the m × n matrix `get(i, j)`; pivots below `tol` count as zero.
    pub fn factor(&mut self, m: usize, n: usize, get: impl Fn(usize, usize) -> f64, tol: f64) {
        self.m = m;
        self.n = n;
        self.at.factor(n, m, |i, j| get(j, i), true, tol);
        let r = self.at.rank;
        if r < m {
            let at = &self.at;
            self.t.factor(m, r, |i, k| at.r(k, i), false, 0.0);
        }
    }

    /// `x = A⁺ b` (b: m entries, x: n entries).
    pub fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        let (m, n, r) = (self.m, self.n, self.at.rank);
        for (i, ci) in self.c[..m].iter_mut().enumerate() {
            *ci = b[self.at.perm[i]];
        }
        if r < m {
            // y = R₂⁻¹ (Q₂ᵀ c)[..r] with T = Q₂ R₂.
            self.t.apply_qt(&mut self.c[..m]);
            for i in (0..r).rev() {
                let mut s = self.c[i];
                for k in i + 1..r {
                    s -= self.t.r(i, k) * x[k];
                }
                x[i] = s / self.t.r(i, i);
            }
        } else {
            // T = R₁₁ᵀ is lower triangular: forward substitution.
            for i in 0..r {
                let mut s = self.c[i];
                for k in 0..i {
                    s -= self.at.r(k, i) * x[k];
                }
                x[i] = s / self.at.r(i, i);
            }
        }
        x[r..n].fill(0.0);
        self.at.apply_q(&mut x[..n]);
    }

    /// `y = (A⁺)ᵀ v` (v: n entries, y: m entries): with `A⁺ = Q₁ T⁺ Pᵀ` (Q₁ the first r
    /// columns of Q), `(A⁺)ᵀ v = P (T⁺)ᵀ Q₁ᵀ v`; `(T⁺)ᵀ = R₁₁⁻¹` when T is square, else
    /// `Q₂ [R₂⁻ᵀ ·; 0]`. Overwrites `v`.
    pub fn solve_transpose(&mut self, v: &mut [f64], y: &mut [f64]) {
        let (m, r) = (self.m, self.at.rank);
        self.at.apply_qt(&mut v[..self.n]);
        let w = &mut self.c[..m];
        if r < m {
            // w = Q₂ [R₂⁻ᵀ z; 0] (forward substitution with R₂ᵀ).
            for i in 0..r {
                let mut s = v[i];
                for k in 0..i {
                    s -= self.t.r(k, i) * w[k];
                }
                w[i] = s / self.t.r(i, i);
            }
            w[r..m].fill(0.0);
            self.t.apply_q(w);
        } else {
            // w = R₁₁⁻¹ z (back substitution).
            for i in (0..r).rev() {
                let mut s = v[i];
                for k in i + 1..r {
                    s -= self.at.r(i, k) * w[k];
                }
                w[i] = s / self.at.r(i, i);
            }
        }
        for i in 0..m {
            y[self.at.perm[i]] = w[i];
        }
    }

    /// `v ← Qᵀ v` (n entries): coordinates in the (row space, null space) basis.
    pub fn coordinates_to_basis(&self, v: &mut [f64]) {
        self.at.apply_qt(&mut v[..self.n]);
    }

    /// `v ← Q v` (n entries).
    pub fn basis_to_coordinates(&self, v: &mut [f64]) {
        self.at.apply_q(&mut v[..self.n]);
    }
}

/// The prioritised least-squares solve of `K₁ x = r₁` first and `K₂ x = r₂` in the null space
/// of the first: `x₁ = K₁⁺ r₁`, `x = x₁ + Z₁ (K₂ Z₁)⁺ (r₂ − K₂ x₁)` with Z₁ an orthonormal
/// basis of null(K₁) — the same solution as `x₁ + N₁ (K₂ N₁)⁺ (r₂ − K₂ x₁)`,
/// `N₁ = 1 − K₁⁺ K₁ = Z₁ Z₁ᵀ`.
#[derive(Clone, Debug)]
pub(crate) struct PrioritySolver {
    level1: MinNormLsq,
    level2: MinNormLsq,
    /// K₂ Q₁ (m₂ × n, column-major; its columns r₁… are K₂ Z₁) and K₂ itself.
    k2q: Vec<f64>,
    k2: Vec<f64>,
    m2: usize,
    n: usize,
    row: Vec<f64>,
    w: Vec<f64>,
}

impl PrioritySolver {
    pub fn with_capacity(m1: usize, m2: usize, n: usize) -> Self {
        Self {
            level1: MinNormLsq::with_capacity(m1, n),
            level2: MinNormLsq::with_capacity(m2, n),
            k2q: vec![0.0; m2 * n],
            k2: vec![0.0; m2 * n],
            m2: 0,
            n: 0,
            row: vec![0.0; n],
            w: vec![0.0; n.max(m2)],
        }
    }

    /// Ranks of the two levels (the second within the null space of the first).
    pub fn ranks(&self) -> (usize, usize) {
        (self.level1.rank(), self.level2.rank())
    }

    /// Factors K₁ (m₁ × n) and K₂ (m₂ × n), column-major slices; each level's pivots below
    /// `RANK_TOL` times the largest row norm of its own matrix count as zero.
    pub fn factor(&mut self, m1: usize, m2: usize, n: usize, k1: &[f64], k2: &[f64]) {
        let row_norm = |m: usize, k: &[f64]| {
            (0..m)
                .map(|i| (0..n).map(|j| k[i + j * m].powi(2)).sum::<f64>().sqrt())
                .fold(0.0, f64::max)
        };
        let tol1 = RANK_TOL * row_norm(m1, k1).max(1e-300);
        let tol2 = RANK_TOL * row_norm(m2, k2).max(1e-300);
        self.level1.factor(m1, n, |i, j| k1[i + j * m1], tol1);
        let r1 = self.level1.rank();
        self.m2 = m2;
        self.n = n;
        self.k2[..m2 * n].copy_from_slice(&k2[..m2 * n]);
        for i in 0..m2 {
            for j in 0..n {
                self.row[j] = k2[i + j * m2];
            }
            self.level1.coordinates_to_basis(&mut self.row);
            for j in 0..n {
                self.k2q[i + j * m2] = self.row[j];
            }
        }
        let k2q = &self.k2q;
        self.level2
            .factor(m2, n - r1, |i, j| k2q[i + (j + r1) * m2], tol2);
    }

    /// The transpose of the solve, `(λ₁, λ₂) = Xᵀ v` for `x = X (r₁, r₂)`:
    /// `λ₂ = ((K₂ Z₁)⁺)ᵀ Z₁ᵀ v`, `λ₁ = (K₁⁺)ᵀ (v − K₂ᵀ λ₂)` — the multipliers whose forces
    /// `K₁ᵀ λ₁ + K₂ᵀ λ₂` balance v in the prioritised sense. Overwrites `v`.
    pub fn solve_transpose(&mut self, v: &mut [f64], l1: &mut [f64], l2: &mut [f64]) {
        let (m2, n, rank1) = (self.m2, self.n, self.level1.rank());
        self.row[..n].copy_from_slice(&v[..n]);
        self.level1.coordinates_to_basis(&mut self.row);
        self.level2.solve_transpose(&mut self.row[rank1..n], l2);
        for j in 0..n {
            v[j] -= (0..m2).map(|i| self.k2[i + j * m2] * l2[i]).sum::<f64>();
        }
        self.level1.solve_transpose(v, l1);
    }

    /// x (n) from the right-hand sides r₁ (m₁) and r₂ (m₂).
    pub fn solve(&mut self, r1: &[f64], r2: &[f64], x: &mut [f64]) {
        let (m2, n, rank1) = (self.m2, self.n, self.level1.rank());
        self.level1.solve(r1, x);
        for i in 0..m2 {
            let k2x: f64 = (0..n).map(|j| self.k2[i + j * m2] * x[j]).sum();
            self.w[i] = r2[i] - k2x;
        }
        // w ← (K₂ Z₁)⁺ (r₂ − K₂ x₁), then x += Q₁ [0; w].
        let (w, row) = (&self.w, &mut self.row);
        self.level2.solve(&w[..m2], &mut row[rank1..n]);
        row[..rank1].fill(0.0);
        self.level1.basis_to_coordinates(row);
        for j in 0..n {
            x[j] += self.row[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// Against nalgebra's SVD pseudo-inverse (an independent algorithm), on full-rank,
    /// rank-deficient, wide and tall matrices with inconsistent right-hand sides.
    #[test]
    fn min_norm_least_squares_equals_the_svd_pseudo_inverse() {
        let mut seed = 7;
        for &(m, n, rank) in &[
            (2, 2, 2),
            (3, 5, 3),
            (5, 3, 3),
            (5, 4, 2),
            (4, 6, 1),
            (6, 6, 4),
        ] {
            let u = DMatrix::from_fn(m, rank, |_, _| lcg(&mut seed));
            let v = DMatrix::from_fn(rank, n, |_, _| lcg(&mut seed));
            let a = &u * &v;
            let b: Vec<f64> = (0..m).map(|_| lcg(&mut seed)).collect();
            let mut lsq = MinNormLsq::with_capacity(m, n);
            lsq.factor(m, n, |i, j| a[(i, j)], 1e-9);
            assert_eq!(lsq.rank(), rank, "{m}x{n} rank {rank}");
            let mut x = vec![0.0; n];
            lsq.solve(&b, &mut x);
            let reference = a.clone().svd(true, true).pseudo_inverse(1e-9).unwrap()
                * nalgebra::DVector::from_column_slice(&b);
            for j in 0..n {
                assert!(
                    (x[j] - reference[j]).abs() < 1e-9,
                    "{m}x{n}: {x:?} vs {reference}"
                );
            }
        }
    }

    /// `(A⁺)ᵀ` against the SVD pseudo-inverse, transposed.
    #[test]
    fn transpose_solve_equals_the_transposed_pseudo_inverse() {
        let mut seed = 5;
        for &(m, n, rank) in &[(2, 2, 2), (3, 5, 3), (5, 3, 3), (5, 4, 2), (6, 6, 4)] {
            let a = DMatrix::from_fn(m, rank, |_, _| lcg(&mut seed))
                * DMatrix::from_fn(rank, n, |_, _| lcg(&mut seed));
            let v: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
            let mut lsq = MinNormLsq::with_capacity(m, n);
            lsq.factor(m, n, |i, j| a[(i, j)], 1e-9);
            let mut y = vec![0.0; m];
            lsq.solve_transpose(&mut v.clone(), &mut y);
            let reference = a
                .clone()
                .svd(true, true)
                .pseudo_inverse(1e-9)
                .unwrap()
                .transpose()
                * nalgebra::DVector::from_column_slice(&v);
            for i in 0..m {
                assert!(
                    (y[i] - reference[i]).abs() < 1e-9,
                    "{m}x{n}: {y:?} vs {reference}"
                );
            }
        }
    }

    #[test]
    fn prioritised_solve_equals_the_projector_formula() {
        let mut seed = 11;
        for &(m1, m2, n, rank1) in &[(2, 3, 4, 2), (3, 3, 5, 2), (2, 4, 3, 2), (0, 3, 4, 0)] {
            let k1 = if m1 == 0 {
                DMatrix::zeros(0, n)
            } else {
                DMatrix::from_fn(m1, rank1, |_, _| lcg(&mut seed))
                    * DMatrix::from_fn(rank1, n, |_, _| lcg(&mut seed))
            };
            let k2 = DMatrix::from_fn(m2, n, |_, _| lcg(&mut seed));
            let r1: Vec<f64> = (0..m1).map(|_| lcg(&mut seed)).collect();
            let r2: Vec<f64> = (0..m2).map(|_| lcg(&mut seed)).collect();
            let pinv = |a: &DMatrix<f64>| {
                if a.nrows() == 0 {
                    return DMatrix::zeros(a.ncols(), 0);
                }
                a.clone().svd(true, true).pseudo_inverse(1e-9).unwrap()
            };
            let k1p = pinv(&k1);
            let x1 = &k1p * nalgebra::DVector::from_column_slice(&r1);
            let n1 = DMatrix::identity(n, n) - &k1p * &k1;
            let reference = &x1
                + &n1
                    * pinv(&(&k2 * &n1))
                    * (nalgebra::DVector::from_column_slice(&r2) - &k2 * &x1);
            let mut s = PrioritySolver::with_capacity(m1, m2, n);
            s.factor(m1, m2, n, k1.as_slice(), k2.as_slice());
            let mut x = vec![0.0; n];
            s.solve(&r1, &r2, &mut x);
            for j in 0..n {
                assert!((x[j] - reference[j]).abs() < 1e-9, "{x:?} vs {reference}");
            }
            // The transpose: vᵀ X r = (Xᵀ v)ᵀ r for the solve's linear map X.
            let v: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
            let (mut l1, mut l2) = (vec![0.0; m1], vec![0.0; m2]);
            s.solve_transpose(&mut v.clone(), &mut l1, &mut l2);
            let lhs: f64 = v.iter().zip(&x).map(|(a, b)| a * b).sum();
            let rhs: f64 = l1.iter().zip(&r1).map(|(a, b)| a * b).sum::<f64>()
                + l2.iter().zip(&r2).map(|(a, b)| a * b).sum::<f64>();
            assert!(
                (lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()),
                "{lhs} vs {rhs}"
            );
        }
    }
}
