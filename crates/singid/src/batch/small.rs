//! Dense linear algebra on small matrices held in stack arrays (at most 7 × 7): symmetric
//! eigenvalue extremes, Jacobi eigen-decomposition, LU solves. No heap allocation.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

/// Largest dimension handled here.
pub const MAX: usize = 7;

/// A small square or rectangular matrix in a stack array; only the leading block is used.
pub type Mat = [[f64; MAX]; MAX];

/// The zero matrix.
pub const ZERO: Mat = [[0.0; MAX]; MAX];

/// Householder reduction of the symmetric `a` (size k) to tridiagonal form: returns the
/// diagonal `d` and the sub-diagonal `e` (`e[i]` couples `i` and `i + 1`). `a` is overwritten.
#[inline(always)]
fn tridiagonalize(a: &mut Mat, k: usize) -> ([f64; MAX], [f64; MAX]) {
    let mut d = [0.0; MAX];
    let mut e = [0.0; MAX];
    for col in 0..k.saturating_sub(2) {
        // Householder vector for a[col+1.., col].
        let mut alpha = 0.0;
        for i in (col + 1)..k {
            alpha += a[i][col] * a[i][col];
        }
        let alpha_norm = alpha.sqrt();
        if alpha_norm == 0.0 {
            continue;
        }
        let x0 = a[col + 1][col];
        let beta = if x0 >= 0.0 { -alpha_norm } else { alpha_norm };
        let mut v = [0.0; MAX];
        v[col + 1] = x0 - beta;
        for i in (col + 2)..k {
            v[i] = a[i][col];
        }
        let mut vnorm2 = 0.0;
        for i in (col + 1)..k {
            vnorm2 += v[i] * v[i];
        }
        if vnorm2 == 0.0 {
            continue;
        }
        // A ← H A H with H = I − 2 v vᵀ / (vᵀv), applied to the trailing block.
        let tau = 2.0 / vnorm2;
        // Only the trailing block changes beyond row and column `col`, which are set below;
        // update its lower triangle and mirror it.
        let mut p = [0.0; MAX];
        for i in (col + 1)..k {
            let mut av = 0.0;
            for j in (col + 1)..k {
                av += a[i][j] * v[j];
            }
            p[i] = tau * av;
        }
        let mut vp = 0.0;
        for i in (col + 1)..k {
            vp += v[i] * p[i];
        }
        let kappa = 0.5 * tau * vp;
        let mut w = [0.0; MAX];
        for i in (col + 1)..k {
            w[i] = p[i] - kappa * v[i];
        }
        for i in (col + 1)..k {
            for j in (col + 1)..=i {
                let x = a[i][j] - (v[i] * w[j] + w[i] * v[j]);
                a[i][j] = x;
                a[j][i] = x;
            }
        }
        a[col + 1][col] = beta;
        a[col][col + 1] = beta;
        for i in (col + 2)..k {
            a[i][col] = 0.0;
            a[col][i] = 0.0;
        }
    }
    for i in 0..k {
        d[i] = a[i][i];
        if i + 1 < k {
            e[i] = a[i + 1][i];
        }
    }
    (d, e)
}

/// `p(x) = det(T − xI)` of the tridiagonal `(d, e)` of size k, with `p'` and `p''`.
#[inline(always)]
fn char_poly(d: &[f64; MAX], e: &[f64; MAX], k: usize, x: f64) -> (f64, f64, f64) {
    let (mut p0, mut p1) = (1.0, d[0] - x);
    let (mut d0, mut d1) = (0.0, -1.0);
    let (mut s0, mut s1) = (0.0, 0.0);
    for i in 1..k {
        let diag = d[i] - x;
        let e2 = e[i - 1] * e[i - 1];
        let p2 = diag * p1 - e2 * p0;
        let dd2 = -p1 + diag * d1 - e2 * d0;
        let s2 = -2.0 * d1 + diag * s1 - e2 * s0;
        (p0, p1) = (p1, p2);
        (d0, d1) = (d1, dd2);
        (s0, s1) = (s1, s2);
    }
    (p1, d1, s1)
}

/// Laguerre's iteration from `x0`, which lies left (right) of every eigenvalue of the
/// tridiagonal matrix: it converges to the smallest (largest) one, cubically once close. The
/// denominator takes the sign of `p'/p`, which is the direction toward the nearest root and stays
/// stable when rounding flips the sign of `p` at convergence. It stops once a step is under
/// `4ε·scale` (`scale` bounds the eigenvalues' magnitude: below that, rounding in `p` decides
/// the step) or stops shrinking.
#[inline(always)]
fn laguerre(d: &[f64; MAX], e: &[f64; MAX], k: usize, x0: f64, scale: f64) -> f64 {
    let kf = k as f64;
    let mut x = x0;
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        let (p, dp, ddp) = char_poly(d, e, k, x);
        if p == 0.0 {
            return x;
        }
        let g = dp / p;
        let h = g * g - ddp / p;
        let root = ((kf - 1.0) * (kf * h - g * g)).max(0.0).sqrt();
        let denom = if g >= 0.0 { g + root } else { g - root };
        if denom == 0.0 {
            return x;
        }
        let step = kf / denom;
        if step.abs() >= last {
            return x;
        }
        x -= step;
        if step.abs() <= 4.0 * f64::EPSILON * scale {
            return x;
        }
        last = step.abs();
    }
    x
}

/// The extreme eigenvalues of a symmetric matrix, from its tridiagonal form: the smallest or
/// the largest on request, each by [`laguerre`] from its Gershgorin bound.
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
        let (d, e) = if k == 1 {
            let mut d = [0.0; MAX];
            d[0] = a[0][0];
            (d, [0.0; MAX])
        } else {
            tridiagonalize(a, k)
        };
        Self::from_tridiagonal(d, e, k)
    }

    /// The tridiagonal matrix with diagonal `d` and sub-diagonal `e` (size k ≥ 1).
    #[inline(always)]
    pub fn from_tridiagonal(d: [f64; MAX], e: [f64; MAX], k: usize) -> Self {
        let mut lower = f64::INFINITY;
        let mut upper = f64::NEG_INFINITY;
        for i in 0..k {
            let radius = if i > 0 { e[i - 1].abs() } else { 0.0 } + if i + 1 < k { e[i].abs() } else { 0.0 };
            lower = lower.min(d[i] - radius);
            upper = upper.max(d[i] + radius);
        }
        let scale = lower.abs().max(upper.abs()).max(f64::MIN_POSITIVE);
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
        laguerre(&self.d, &self.e, self.k, start, self.scale)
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
        (self.lower - 1e-12 * self.scale).max(-1e-12 * self.scale)
    }

    /// The diagonal, sub-diagonal and magnitude bound, for [`super::lanes::laguerre`].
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
        self.laguerre_from(self.upper + 1e-12 * self.scale)
    }
}

/// Smallest and largest eigenvalue of the symmetric `a` (size k ≥ 1). `a` is overwritten.
#[cfg(test)]
fn eigen_extremes(a: &mut Mat, k: usize) -> (f64, f64) {
    let extremes = Extremes::new(a, k);
    (extremes.smallest(), extremes.largest())
}

/// LU with partial pivoting of the leading k × k block, in place; returns the permutation.
/// Pivots of magnitude under `floor` are replaced by `floor` (used for inverse iteration).
#[inline(always)]
pub fn lu_in_place(a: &mut Mat, k: usize, floor: f64) -> [usize; MAX] {
    let mut perm = [0; MAX];
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    for col in 0..k {
        let mut best = col;
        for row in (col + 1)..k {
            if a[row][col].abs() > a[best][col].abs() {
                best = row;
            }
        }
        a.swap(col, best);
        perm.swap(col, best);
        if a[col][col].abs() < floor {
            a[col][col] = if a[col][col] < 0.0 { -floor } else { floor };
        }
        let pivot = a[col][col];
        for row in (col + 1)..k {
            let f = a[row][col] / pivot;
            a[row][col] = f;
            for c in (col + 1)..k {
                a[row][c] -= f * a[col][c];
            }
        }
    }
    perm
}

/// Solves `A x = b` with the factors of [`lu_in_place`].
#[inline(always)]
pub fn lu_solve(lu: &Mat, perm: &[usize; MAX], k: usize, b: &[f64; MAX]) -> [f64; MAX] {
    let mut x = [0.0; MAX];
    for i in 0..k {
        x[i] = b[perm[i]];
        for j in 0..i {
            x[i] -= lu[i][j] * x[j];
        }
    }
    for i in (0..k).rev() {
        for j in (i + 1)..k {
            x[i] -= lu[i][j] * x[j];
        }
        x[i] /= lu[i][i];
    }
    x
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

#[cfg(test)]
mod tests {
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

    #[test]
    fn lu_solves() {
        let a = random_spd(5, 7);
        let mut lu = a;
        let perm = lu_in_place(&mut lu, 5, 0.0);
        let b = [1.0, -2.0, 0.5, 3.0, 0.25, 0.0, 0.0];
        let x = lu_solve(&lu, &perm, 5, &b);
        for r in 0..5 {
            let ax: f64 = (0..5).map(|c| a[r][c] * x[c]).sum();
            assert!((ax - b[r]).abs() < 1e-10);
        }
    }
}
