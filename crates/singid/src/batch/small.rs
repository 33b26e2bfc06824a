//! Dense linear algebra on small matrices held in stack arrays (at most 7 × 7): symmetric
//! eigenvalue extremes and the smallest one's eigenvector, Jacobi eigen-decomposition, the LQ
//! factorisation of a wide matrix (minimum-norm solutions, null spaces). No heap
//! allocation.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

use super::lanes::{self, LaneMat};

/// Largest dimension handled here.
pub const MAX: usize = 7;

/// A small square or rectangular matrix in a stack array; only the leading block is used.
pub type Mat = [[f64; MAX]; MAX];

/// The zero matrix.
pub const ZERO: Mat = [[0.0; MAX]; MAX];

/// `Q x` for the `Q` of a reduction `T = Qᵀ A Q` whose Householder vectors `reduced(i, col)`
/// ([`lanes::tridiagonalize`] leaves them in place) reflect
/// `H_col = I − 2 v vᵀ/(vᵀv)`, `Q = H_0 H_1 ⋯ H_{k−3}`: eigenvectors of `A` from those of `T`.
#[inline(always)]
pub fn back_transform(reduced: impl Fn(usize, usize) -> f64, k: usize, x: &[f64; MAX]) -> [f64; MAX] {
    let mut u = *x;
    for col in (0..k.saturating_sub(2)).rev() {
        let (mut vv, mut vu) = (0.0, 0.0);
        for i in (col + 1)..k {
            let v = reduced(i, col);
            vv += v * v;
            vu += v * u[i];
        }
        if vv == 0.0 {
            continue;
        }
        let f = 2.0 * vu / vv;
        for i in (col + 1)..k {
            u[i] -= f * reduced(i, col);
        }
    }
    u
}

/// The volume `√det(A Aᵀ)` spanned by the first `m` rows of `a` (each of `n` entries): the
/// product of the diagonal of `R` in the QR factorisation of `Aᵀ`, by modified Gram–Schmidt,
/// whose `R` is backward stable (each `|R_ii|` with the absolute error `ε ‖A‖`, however close the
/// rows are to dependent).
#[must_use]
pub fn row_volume(a: &Mat, m: usize, n: usize) -> f64 {
    let mut rows = *a;
    let mut volume = 1.0;
    for i in 0..m {
        let norm = rows[i][..n].iter().map(|x| x * x).sum::<f64>().sqrt();
        volume *= norm;
        if norm == 0.0 {
            return 0.0;
        }
        for x in &mut rows[i][..n] {
            *x /= norm;
        }
        for k in i + 1..m {
            let dot: f64 = (0..n).map(|j| rows[i][j] * rows[k][j]).sum();
            for j in 0..n {
                rows[k][j] -= dot * rows[i][j];
            }
        }
    }
    volume
}

/// Where Laguerre's iteration for the smallest eigenvalue of a positive semi-definite matrix
/// starts, from its Gershgorin bound `lower` and magnitude bound `scale`
/// ([`Extremes::smallest_of_gram`]).
#[inline(always)]
pub fn gram_start(lower: f64, scale: f64) -> f64 {
    (lower - 1e-12 * scale).max(-1e-12 * scale)
}

/// Where Laguerre's iteration for the largest eigenvalue starts, from the Gershgorin bound
/// `upper` and magnitude bound `scale` ([`Extremes::largest`]).
#[inline(always)]
pub fn top_start(upper: f64, scale: f64) -> f64 {
    upper + 1e-12 * scale
}

/// The extreme eigenvalues of a symmetric matrix, from its tridiagonal form: the smallest or
/// the largest on request, each by [`lanes::laguerre`] from its Gershgorin bound.
pub struct Extremes {
    d: [f64; MAX],
    e: [f64; MAX],
    k: usize,
    /// Gershgorin bounds: every eigenvalue lies in `[lower, upper]`.
    lower: f64,
    upper: f64,
    /// Bound on the eigenvalues' magnitude.
    scale: f64,
}

impl Extremes {
    /// Reduces the symmetric `a` (size k ≥ 1), which is overwritten.
    #[inline(always)]
    pub fn new(a: &mut Mat, k: usize) -> Self {
        if k == 1 {
            let mut d = [0.0; MAX];
            d[0] = a[0][0];
            return Self::from_tridiagonal(d, [0.0; MAX], k);
        }
        // The one-lane instance of the batch loop's reduction.
        let mut lane: LaneMat<1> = [[[0.0]; MAX]; MAX];
        for i in 0..k {
            for j in 0..k {
                lane[i][j][0] = a[i][j];
            }
        }
        let (mut d, mut e) = ([[0.0]; MAX], [[0.0]; MAX]);
        lanes::tridiagonalize(&mut lane, k, &mut d, &mut e);
        for i in 0..k {
            for j in 0..k {
                a[i][j] = lane[i][j][0];
            }
        }
        Self::from_tridiagonal(lanes::lane(&d, 0), lanes::lane(&e, 0), k)
    }

    /// The tridiagonal matrix with diagonal `d` and sub-diagonal `e` (size k ≥ 1).
    #[inline(always)]
    pub fn from_tridiagonal(d: [f64; MAX], e: [f64; MAX], k: usize) -> Self {
        let [lower, upper, scale] = lanes::gershgorin(&d.map(|x| [x]), &e.map(|x| [x]), k);
        Self::from_parts(d, e, k, [lower[0], upper[0], scale[0]])
    }

    /// The tridiagonal matrix `(d, e)` (size k ≥ 1) whose [`lanes::gershgorin`] bounds are
    /// `[lower, upper, scale]`.
    #[inline(always)]
    pub fn from_parts(d: [f64; MAX], e: [f64; MAX], k: usize, [lower, upper, scale]: [f64; 3]) -> Self {
        Self {
            d,
            e,
            k,
            lower,
            upper,
            scale,
        }
    }

    /// An upper bound on the largest eigenvalue (Gershgorin's, of the tridiagonal form).
    #[inline(always)]
    pub fn upper_bound(&self) -> f64 {
        self.upper
    }

    /// The smallest eigenvalue.
    #[cfg(test)]
    fn smallest(&self) -> f64 {
        self.laguerre_from(self.lower - 1e-12 * self.scale)
    }

    /// Laguerre's iteration from `start` (left or right of every eigenvalue); the eigenvalue
    /// itself for k = 1.
    #[inline(always)]
    fn laguerre_from(&self, start: f64) -> f64 {
        if self.k == 1 {
            return self.d[0];
        }
        lanes::laguerre(
            &self.d.map(|x| [x]),
            &self.e.map(|x| [x]),
            self.k,
            [[start]],
            [self.scale],
        )[0][0]
    }

    /// The smallest eigenvalue of a positive semi-definite matrix (a Gram matrix): Laguerre's
    /// iteration starts at `−1e-12·scale` where Gershgorin's bound lies below, which is still
    /// left of every eigenvalue (rounding moves them by a few `ε·scale`) and much closer.
    #[inline(always)]
    pub fn smallest_of_gram(&self) -> f64 {
        self.laguerre_from(self.gram_start())
    }

    /// Where [`Self::smallest_of_gram`] starts Laguerre's iteration.
    #[inline(always)]
    pub fn gram_start(&self) -> f64 {
        gram_start(self.lower, self.scale)
    }

    /// The diagonal, sub-diagonal and magnitude bound, for [`super::lanes::laguerre`].
    #[cfg(test)]
    #[inline(always)]
    pub fn parts(&self) -> (&[f64; MAX], &[f64; MAX], f64) {
        (&self.d, &self.e, self.scale)
    }

    /// The number of eigenvalues under `x` (Sturm count of the tridiagonal form's `LDLᵀ`).
    #[inline(always)]
    pub fn count_below(&self, x: f64) -> usize {
        let mut count = 0;
        let mut q = 1.0;
        for i in 0..self.k {
            let coupling = if i > 0 {
                self.e[i - 1] * self.e[i - 1] / q
            } else {
                0.0
            };
            q = self.d[i] - x - coupling;
            if q == 0.0 {
                q = -f64::EPSILON * self.scale;
            }
            count += usize::from(q < 0.0);
        }
        count
    }

    /// The largest eigenvalue.
    #[inline(always)]
    pub fn largest(&self) -> f64 {
        self.laguerre_from(self.top_start())
    }

    /// Where [`Self::largest`] starts Laguerre's iteration: right of every eigenvalue.
    #[inline(always)]
    pub fn top_start(&self) -> f64 {
        top_start(self.upper, self.scale)
    }

    /// A unit eigenvector of the tridiagonal form for its eigenvalue `shift` (known to within
    /// rounding): `iterations` steps of inverse iteration on `T − shift·I` from `(1, 1.1, 1.2,
    /// …)`, factored once by Gaussian elimination with partial pivoting (LAPACK's `dgttrf`;
    /// pivots under `floor` in magnitude become `±floor`). `None` where an iterate is not finite.
    #[inline(always)]
    pub fn eigenvector(&self, shift: f64, floor: f64, iterations: usize) -> Option<[f64; MAX]> {
        let k = self.k;
        let floored = |x: f64| {
            if x.abs() >= floor {
                x
            } else if x < 0.0 {
                -floor
            } else {
                floor
            }
        };
        // U has the diagonal `diag` and two super-diagonals `up`, `up2`; L the multipliers
        // `mult`, after exchanging rows i and i + 1 where `swapped[i]`.
        let mut diag = [0.0; MAX];
        for i in 0..k {
            diag[i] = self.d[i] - shift;
        }
        let mut up = self.e;
        let mut up2 = [0.0; MAX];
        let mut mult = [0.0; MAX];
        let mut swapped = [false; MAX];
        for i in 0..k - 1 {
            let low = self.e[i];
            if diag[i].abs() >= low.abs() {
                diag[i] = floored(diag[i]);
                mult[i] = low / diag[i];
                diag[i + 1] -= mult[i] * up[i];
            } else {
                swapped[i] = true;
                mult[i] = diag[i] / low;
                diag[i] = low;
                let below = diag[i + 1];
                diag[i + 1] = up[i] - mult[i] * below;
                if i + 2 < k {
                    up2[i] = up[i + 1];
                    up[i + 1] *= -mult[i];
                }
                up[i] = below;
            }
        }
        diag[k - 1] = floored(diag[k - 1]);
        let mut x = [0.0; MAX];
        for (i, xi) in x.iter_mut().enumerate().take(k) {
            *xi = 1.0 + 0.1 * i as f64;
        }
        for _ in 0..iterations {
            // L y = P x, then U x = y.
            for i in 0..k - 1 {
                if swapped[i] {
                    (x[i], x[i + 1]) = (x[i + 1], x[i] - mult[i] * x[i + 1]);
                } else {
                    x[i + 1] -= mult[i] * x[i];
                }
            }
            for i in (0..k).rev() {
                let mut s = x[i];
                if i + 1 < k {
                    s -= up[i] * x[i + 1];
                }
                if i + 2 < k {
                    s -= up2[i] * x[i + 2];
                }
                x[i] = s / diag[i];
            }
            let norm = x[..k].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return None;
            }
            for v in &mut x[..k] {
                *v /= norm;
            }
        }
        Some(x)
    }
}

/// Smallest and largest eigenvalue of the symmetric `a` (size k ≥ 1). `a` is overwritten.
#[cfg(test)]
fn eigen_extremes(a: &mut Mat, k: usize) -> (f64, f64) {
    let extremes = Extremes::new(a, k);
    (extremes.smallest(), extremes.largest())
}

/// Eigen-decomposition of the symmetric `a` (size k) by cyclic Jacobi: eigenvalues ascending
/// and the matching unit eigenvectors as columns of the returned matrix.
#[inline(always)]
pub fn jacobi_eigen(a: &Mat, k: usize) -> ([f64; MAX], Mat) {
    let mut a = *a;
    let mut v = ZERO;
    for (i, row) in v.iter_mut().enumerate().take(k) {
        row[i] = 1.0;
    }
    for _ in 0..50 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..k {
            diag += a[i][i] * a[i][i];
            for j in (i + 1)..k {
                off += a[i][j] * a[i][j];
            }
        }
        if off <= f64::EPSILON * f64::EPSILON * diag || off == 0.0 {
            break;
        }
        for p in 0..k {
            for q in (p + 1)..k {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for r in 0..k {
                    let (arp, arq) = (a[r][p], a[r][q]);
                    a[r][p] = c * arp - s * arq;
                    a[r][q] = s * arp + c * arq;
                }
                for r in 0..k {
                    let (apr, aqr) = (a[p][r], a[q][r]);
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
                for row in v.iter_mut().take(k) {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    // Sort ascending.
    let mut order = [0usize; MAX];
    for (i, o) in order.iter_mut().enumerate() {
        *o = i;
    }
    order[..k].sort_by(|&x, &y| a[x][x].total_cmp(&a[y][y]));
    let mut values = [0.0; MAX];
    let mut vectors = ZERO;
    for (new, &old) in order[..k].iter().enumerate() {
        values[new] = a[old][old];
        for r in 0..k {
            vectors[r][new] = v[r][old];
        }
    }
    (values, vectors)
}

/// The Householder QR `Jᵀ = H_0 ⋯ H_{m−1} [R; 0]` of an m × n matrix `J` (`m ≤ n ≤ 7`) of
/// full row rank, that is the LQ factorisation `J = [Rᵀ 0] Qᵀ`: the minimum-norm solutions of
/// `J x = v` and the null space of `J`, backward stable (relative error `ε κ(J)`, where the
/// normal equations' is `ε κ(J)²`).
pub(crate) struct Lq {
    m: usize,
    n: usize,
    /// `r[c]`: column c of R in its first c + 1 entries.
    r: Mat,
    /// Unit-scaled reflectors: `H_c = I − w_c w_cᵀ`, `w_c` zero before entry c.
    w: Mat,
}

impl Lq {
    /// Factors the first `m` rows (first `n` entries each) of `j`; `None` where a pivot
    /// vanishes or is not finite.
    pub(crate) fn new(j: &Mat, m: usize, n: usize) -> Option<Self> {
        // a[c] = column c of Jᵀ = row c of J, reduced in place to R's columns.
        let mut a = *j;
        let mut w: Mat = ZERO;
        for c in 0..m {
            let alpha = a[c][c..n].iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut h = [0.0; MAX];
            h[c..n].copy_from_slice(&a[c][c..n]);
            let pivot = if h[c] >= 0.0 { -alpha } else { alpha };
            h[c] -= pivot;
            let hh: f64 = h[c..n].iter().map(|x| x * x).sum();
            if !(hh.is_finite() && hh > 0.0 && pivot != 0.0) {
                return None;
            }
            let scale = (2.0 / hh).sqrt();
            for i in c..n {
                w[c][i] = h[i] * scale;
            }
            a[c][c] = pivot;
            for i in c + 1..n {
                a[c][i] = 0.0;
            }
            for col in &mut a[c + 1..m] {
                let f: f64 = (c..n).map(|i| w[c][i] * col[i]).sum();
                for i in c..n {
                    col[i] -= f * w[c][i];
                }
            }
        }
        Some(Self { m, n, r: a, w })
    }

    /// `R[i][c]` (`i ≤ c < m`).
    pub(crate) fn r_entry(&self, i: usize, c: usize) -> f64 {
        self.r[c][i]
    }

    /// The unit-scaled reflectors, `H_c = I − w_c w_cᵀ` in row c.
    pub(crate) fn reflectors(&self) -> &Mat {
        &self.w
    }

    /// `H_0 ⋯ H_{m−1} x`, the last reflector first.
    pub(crate) fn apply(&self, x: &mut [f64; MAX]) {
        for c in (0..self.m).rev() {
            let f: f64 = (c..self.n).map(|i| self.w[c][i] * x[i]).sum();
            for i in c..self.n {
                x[i] -= f * self.w[c][i];
            }
        }
    }

    /// The minimum-norm `x` (n entries) of `J x = v` (`v` of length m): `H [R⁻ᵀ v; 0]`; `None`
    /// where it is not finite.
    pub(crate) fn solve(&self, v: &[f64]) -> Option<[f64; MAX]> {
        // Rᵀ y = v, forward: R[k][i] (row k, column i ≥ k) is r[i][k].
        let mut y = [0.0; MAX];
        for i in 0..self.m {
            let s: f64 = (0..i).map(|k| self.r[i][k] * y[k]).sum();
            y[i] = (v[i] - s) / self.r[i][i];
        }
        self.apply(&mut y);
        y[..self.n].iter().all(|x| x.is_finite()).then_some(y)
    }

    /// Orthonormal basis of the null space of `J`, as the columns of an n × (n − m) block:
    /// `H [0; I]`.
    pub(crate) fn null_basis(&self) -> (Mat, usize) {
        let p = self.n - self.m;
        let mut basis: Mat = ZERO;
        for s in 0..p {
            let mut col = [0.0; MAX];
            col[self.m + s] = 1.0;
            self.apply(&mut col);
            for i in 0..self.n {
                basis[i][s] = col[i];
            }
        }
        (basis, p)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn random_spd(k: usize, seed: u64) -> Mat {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut b = ZERO;
        for row in b.iter_mut().take(k) {
            for x in row.iter_mut().take(k) {
                *x = next();
            }
        }
        let mut a = ZERO;
        for i in 0..k {
            for j in 0..k {
                a[i][j] = (0..k).map(|l| b[i][l] * b[j][l]).sum();
            }
        }
        a
    }

    fn reference(a: &Mat, k: usize) -> Vec<f64> {
        let m = DMatrix::from_fn(k, k, |i, j| a[i][j]);
        let mut e: Vec<f64> = m.symmetric_eigen().eigenvalues.iter().copied().collect();
        e.sort_by(f64::total_cmp);
        e
    }

    #[test]
    fn extremes_match_nalgebra() {
        for k in 1..=7 {
            for seed in 0..20 {
                let a = random_spd(k, seed * 31 + k as u64);
                let expected = reference(&a, k);
                let mut work = a;
                let (lo, hi) = eigen_extremes(&mut work, k);
                assert!(
                    (lo - expected[0]).abs() < 1e-13,
                    "k={k} lo {lo} vs {}",
                    expected[0]
                );
                assert!(
                    (hi - expected[k - 1]).abs() < 1e-13,
                    "k={k} hi {hi} vs {} {:?}",
                    expected[k - 1],
                    &a[..k].iter().map(|r| r[..k].to_vec()).collect::<Vec<_>>()
                );
            }
        }
    }

    /// The tridiagonal form's Gershgorin bounds contain nalgebra's eigenvalues of the matrix it
    /// reduces, and its determinant is their product.
    #[test]
    fn bounds_and_determinant_of_the_tridiagonal_form() {
        for k in 1..=MAX {
            for seed in 0..20 {
                let a = random_spd(k, seed * 17 + 5 * k as u64);
                let expected = reference(&a, k);
                // The reduction `Extremes::new` runs, as one lane.
                let mut work = a;
                let reduced = Extremes::new(&mut work, k);
                let (d, e, _) = reduced.parts();
                let (d, e) = (d.map(|x| [x]), e.map(|x| [x]));
                let [lower, upper, scale] = lanes::gershgorin(&d, &e, k);
                let slack = 1e-14 * scale[0];
                assert!(
                    lower[0] <= expected[0] + slack,
                    "k={k} lower {} vs {}",
                    lower[0],
                    expected[0]
                );
                assert!(
                    upper[0] >= expected[k - 1] - slack,
                    "k={k} upper {} vs {}",
                    upper[0],
                    expected[k - 1]
                );
                assert!(scale[0] >= expected[k - 1].abs().max(expected[0].abs()));
                let product: f64 = expected.iter().product();
                let det = lanes::determinant(&d, &e, k)[0];
                // Each eigenvalue to ε·scale: the product to Σ ε·scale/|λ_i| relative.
                let bound: f64 = expected.iter().map(|x| 1e-13 * scale[0] / x.abs()).sum();
                assert!(
                    (det - product).abs() <= bound * product.abs(),
                    "k={k} det {det} vs {product}"
                );
            }
        }
    }

    #[test]
    fn jacobi_matches_nalgebra() {
        for k in 1..=7 {
            let a = random_spd(k, 99 + k as u64);
            let (values, vectors) = jacobi_eigen(&a, k);
            let expected = reference(&a, k);
            for i in 0..k {
                assert!((values[i] - expected[i]).abs() < 1e-13);
                // A v = λ v
                for r in 0..k {
                    let av: f64 = (0..k).map(|c| a[r][c] * vectors[c][i]).sum();
                    assert!((av - values[i] * vectors[r][i]).abs() < 1e-12);
                }
            }
        }
    }

    /// Random `k × k` Gram matrices `B Bᵀ` of `cols` columns: rank `min(k, cols)`.
    pub(in crate::batch) fn random_gram(k: usize, cols: usize, seed: u64) -> Mat {
        let b = random_spd(k.max(cols), seed);
        let mut a = ZERO;
        for i in 0..k {
            for j in 0..k {
                a[i][j] = (0..cols).map(|l| b[i][l] * b[j][l]).sum();
            }
        }
        a
    }

    #[test]
    fn smallest_eigenvector_from_the_tridiagonal_form() {
        let mut aligned = 0;
        for k in 1..=MAX {
            for seed in 0..60_u64 {
                // Full rank, and rank k − 1 (a singular configuration's J Jᵀ).
                let cols = if seed % 2 == 0 { k } else { k - 1 };
                let a = random_gram(k, cols, seed * 7 + k as u64);
                let mut reduced = a;
                let extremes = Extremes::new(&mut reduced, k);
                let lo = extremes.smallest_of_gram();
                let x = extremes.eigenvector(lo, f64::EPSILON * 1e-3, 3).unwrap();
                let mut u = back_transform(|i, j| reduced[i][j], k, &x);
                let norm = u[..k].iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((norm - 1.0).abs() < 1e-14, "k {k} seed {seed}: |u| = {norm}");
                for v in &mut u[..k] {
                    *v /= norm;
                }
                // Residual against the original matrix: backward stable whatever the gap.
                let m = DMatrix::from_fn(k, k, |i, j| a[i][j]);
                let eig = m.clone().symmetric_eigen();
                let top = eig.eigenvalues.amax();
                let uv = nalgebra::DVector::from_column_slice(&u[..k]);
                let residual = (&m * &uv - &uv * lo).norm();
                assert!(
                    residual <= 1e-13 * top,
                    "k {k} seed {seed}: residual {residual:e}"
                );
                // Alignment with nalgebra's eigenvector where the gap makes it well defined.
                let mut order: Vec<usize> = (0..k).collect();
                order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
                if k == 1 || eig.eigenvalues[order[1]] - eig.eigenvalues[order[0]] > 1e-3 * top {
                    let cos = uv.dot(&eig.eigenvectors.column(order[0])).abs();
                    assert!(cos > 1.0 - 1e-10, "k {k} seed {seed}: cos {cos}");
                    aligned += 1;
                }
            }
        }
        assert!(aligned > 300, "{aligned}");
    }

    /// Uniform numbers in [-0.5, 0.5) from a seeded LCG.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        }
    }

    /// The LQ's minimum-norm solution against `Jᵀ (J Jᵀ)⁻¹ v` by nalgebra's LU, and its null
    /// basis against `J` (orthonormal, annihilated), on random full-rank matrices of every shape.
    #[test]
    fn lq_solves_and_spans_the_null_space() {
        let mut next = uniform(12345);
        for n in 1..=MAX {
            for m in 1..=n.min(6) {
                let mut j: Mat = ZERO;
                for row in j.iter_mut().take(m) {
                    for x in row.iter_mut().take(n) {
                        *x = next();
                    }
                }
                let v: Vec<f64> = (0..m).map(|_| next()).collect();
                let lq = Lq::new(&j, m, n).unwrap();
                let x = lq.solve(&v).unwrap();
                let jm = DMatrix::from_fn(m, n, |r, c| j[r][c]);
                let vm = nalgebra::DVector::from_column_slice(&v);
                let expected = jm.transpose() * (&jm * jm.transpose()).lu().solve(&vm).unwrap();
                let got = nalgebra::DVector::from_column_slice(&x[..n]);
                let err = (&got - &expected).norm() / expected.norm();
                assert!(err < 1e-12, "m {m} n {n}: {err:e}");
                let (basis, p) = lq.null_basis();
                assert_eq!(p, n - m);
                let q = DMatrix::from_fn(n, p, |r, c| basis[r][c]);
                assert!((q.transpose() * &q - DMatrix::identity(p, p)).amax() < 1e-14);
                assert!((&jm * &q).amax() < 1e-14, "m {m} n {n}");
            }
        }
    }

    #[test]
    fn a_vanishing_pivot_is_refused() {
        let mut j: Mat = ZERO;
        j[0][..3].copy_from_slice(&[1.0, 2.0, 3.0]);
        assert!(Lq::new(&ZERO, 1, 3).is_none());
        // An exactly dependent second row: its pivot is zero after the first reflection.
        j[1][..3].copy_from_slice(&[0.0, 0.0, 0.0]);
        assert!(Lq::new(&j, 2, 3).is_none());
    }
}
