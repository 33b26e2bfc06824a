//! Full singular value decomposition of a task Jacobian, rank and singular directions.
//!
//! [`Svd`] is one-sided Jacobi preconditioned by a pivoted QR for task Jacobians of up to
//! 6 × 8, faer's bidiagonal SVD beyond. One-sided Jacobi alone (`Hestenes`, crate-private) serves
//! the singularity search, which needs `J v_i` for the right singular vectors and `σ_min` to `ε σ₁`.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// Most rows of the stack SVD ([`Svd::preconditioned_jacobi`]): a full task.
const SMALL_ROWS: usize = 6;
/// Most columns of the stack SVD.
const SMALL_COLS: usize = 8;

/// `J = U Σ Vᵀ` with full factors: `U` is m × m, `V` is n × n, and `sigma` holds the
/// `min(m, n)` singular values in non-increasing order, followed by zeros up to length m when
/// `n < m` (a task with more rows than joints always loses `m − n` directions).
#[derive(Debug, Clone, PartialEq)]
pub struct Svd {
    /// Left singular vectors, columns `u_1 … u_m` (task space).
    pub u: DMatrix<f64>,
    /// Singular values `σ_1 ≥ … ≥ σ_m`, length m.
    pub sigma: DVector<f64>,
    /// Right singular vectors, columns `v_1 … v_n` (joint space).
    pub v: DMatrix<f64>,
}

impl Svd {
    /// Computes the full SVD: for `m ≤ 6` rows and `m ≤ n ≤ 8` columns (the task Jacobians of
    /// the chains the stack paths serve) by one-sided Jacobi preconditioned by a pivoted QR
    /// (see `preconditioned_jacobi`), otherwise, or should that not converge, with faer.
    ///
    /// # Errors
    /// [`Error::NonFinite`] when `j` has a non-finite entry, [`Error::InvalidParameter`] when
    /// the SVD does not converge.
    pub fn new(j: &DMatrix<f64>) -> Result<Self> {
        crate::error::check_finite("Jacobian", j.as_slice())?;
        let (m, n) = j.shape();
        if (1..=SMALL_ROWS).contains(&m) && (m..=SMALL_COLS).contains(&n) {
            if let Some(svd) = Self::preconditioned_jacobi(j) {
                return Ok(svd);
            }
        }
        Self::faer(j)
    }

    /// faer's bidiagonal SVD.
    fn faer(j: &DMatrix<f64>) -> Result<Self> {
        let (m, n) = j.shape();
        let mat = faer::Mat::<f64>::from_fn(m, n, |r, c| j[(r, c)]);
        let svd = mat.svd().map_err(|e| Error::InvalidParameter {
            name: "Jacobian".into(),
            reason: format!("SVD did not converge: {e:?}"),
        })?;
        let (fu, fv) = (svd.U(), svd.V());
        let s = svd.S().column_vector();
        let u = DMatrix::from_fn(m, m, |r, c| fu[(r, c)]);
        let v = DMatrix::from_fn(n, n, |r, c| fv[(r, c)]);
        let k = m.min(n);
        let sigma = DVector::from_fn(m, |i, _| if i < k { s[i] } else { 0.0 });
        Ok(Self { u, sigma, v })
    }

    /// [`SmallSvd::new`] as a full-factor [`Svd`] (the same bits).
    fn preconditioned_jacobi(j: &DMatrix<f64>) -> Option<Self> {
        let (m, n) = j.shape();
        let small = SmallSvd::new(|r, c| j[(r, c)], m, n)?;
        let u = DMatrix::from_fn(m, m, |r, c| small.u(r, c));
        let sigma = DVector::from_column_slice(&small.sigma[..m]);
        let v = DMatrix::from_fn(n, n, |r, c| small.v(r, c));
        Some(Self { u, sigma, v })
    }

    /// Largest singular value `σ_1` (the scale of the problem).
    #[must_use]
    pub fn sigma_max(&self) -> f64 {
        self.sigma[0]
    }

    /// Smallest singular value `σ_m`.
    #[must_use]
    pub fn sigma_min(&self) -> f64 {
        self.sigma[self.sigma.len() - 1]
    }

    /// Number of singular values above `tolerance`.
    #[must_use]
    pub fn rank(&self, tolerance: f64) -> usize {
        self.sigma.iter().filter(|&&s| s > tolerance).count()
    }
}

/// The SVD of a task Jacobian of up to 6 × 8 in stack arrays: `U` (m × m) and `V` (n × n)
/// column-major in the leading entries, `σ` non-increasing. No heap allocation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SmallSvd {
    m: usize,
    n: usize,
    u: [f64; SMALL_ROWS * SMALL_ROWS],
    /// `σ_1 ≥ … ≥ σ_m` in the first m entries.
    pub(crate) sigma: [f64; SMALL_ROWS],
    v: [f64; SMALL_COLS * SMALL_COLS],
}

impl SmallSvd {
    /// The SVD of a finite `j` (m × n, `1 ≤ m ≤ 6`, `m ≤ n ≤ 8`) on the stack, after
    /// Drmač and Veselić's preconditioned one-sided Jacobi:
    ///
    /// 1. `j` is scaled by a power of two (exactly) to a largest entry in `[1, 2)`;
    /// 2. Householder QR with column pivoting of `Jᵀ`: `Jᵀ P = Q R` (Q n × n, R m × m upper
    ///    triangular, rows of decreasing weight);
    /// 3. one-sided Jacobi on `X = Rᵀ`: `X W = B`, the columns of B orthogonal to working
    ///    precision: `R Rᵀ` is closer to diagonal than `J Jᵀ`, so it takes fewer sweeps (four
    ///    or five on the UR5's Jacobians, the last rotating nothing, against seven for plain
    ///    Jacobi on J);
    /// 4. `J = P Rᵀ Q₁ᵀ = (P B Σ⁻¹) Σ (Q₁ W)ᵀ`: `U = P B Σ⁻¹`, `V = [Q₁ W, Q₂]`.
    ///
    /// The rotations keep `B`'s columns orthogonal *relative* to their norms, so `u_i = b_i/σ_i`
    /// is orthonormal to `ε` however small `σ_i` is, and the lost directions are accurate to
    /// `ε σ_1/σ_r` as the problem allows; a column of B that is exactly zero (or whose square
    /// underflows) is completed by Gram–Schmidt. `Q₂` spans the null space of the row space
    /// exactly. `None` where the sweeps do not converge or a result is not finite.
    ///
    /// `j(r, c)` reads entry `(r, c)` of the m × n matrix.
    pub(crate) fn new(j: impl Fn(usize, usize) -> f64, m: usize, n: usize) -> Option<Self> {
        if !((1..=SMALL_ROWS).contains(&m) && (m..=SMALL_COLS).contains(&n)) {
            return None;
        }
        match (m, n) {
            (6, 6) => Self::of::<6, 6>(&j, m, n),
            (6, 7) => Self::of::<6, 7>(&j, m, n),
            _ => Self::of::<0, 0>(&j, m, n),
        }
    }

    /// [`SmallSvd::new`] for `j` of shape `M × N`, or of any shape where `M = 0`: the same
    /// operations in the same order, with lengths the compiler knows.
    #[inline]
    fn of<const M: usize, const N: usize>(
        j: &impl Fn(usize, usize) -> f64,
        m: usize,
        n: usize,
    ) -> Option<Self> {
        let (m, n) = if M == 0 { (m, n) } else { (M, N) };
        let mut amax = 0.0_f64;
        for c in 0..n {
            for r in 0..m {
                amax = amax.max(j(r, c).abs());
            }
        }
        let mut out = Self {
            m,
            n,
            u: [0.0; SMALL_ROWS * SMALL_ROWS],
            sigma: [0.0; SMALL_ROWS],
            v: [0.0; SMALL_COLS * SMALL_COLS],
        };
        if amax == 0.0 {
            for i in 0..m {
                out.u[i * m + i] = 1.0;
            }
            for i in 0..n {
                out.v[i * n + i] = 1.0;
            }
            return Some(out);
        }
        let qr = PivotedQr::new(j, m, n, amax);
        let (scale, perm) = (qr.scale, qr.perm);
        let q = qr.q();
        let mut x = qr.r_transpose();
        let mut w = [0.0; SMALL_ROWS * SMALL_ROWS];
        for i in 0..m {
            w[i * m + i] = 1.0;
        }
        let mut norm2 = [0.0; SMALL_ROWS];
        if jacobi_sweeps(&mut x[..m * m], m, m, &mut w[..m * m], &mut norm2) >= MAX_SWEEPS {
            return None;
        }
        // Decreasing σ (insertion sort, stable).
        let mut order = [0usize; SMALL_ROWS];
        for i in 0..m {
            let mut at = i;
            while at > 0 && norm2[order[at - 1]] < norm2[i] {
                order[at] = order[at - 1];
                at -= 1;
            }
            order[at] = i;
        }
        let mut completed = 0;
        for (i, &o) in order.iter().take(m).enumerate() {
            let s = norm2[o].sqrt();
            out.sigma[i] = s / scale;
            if norm2[o] > 0.0 {
                for k in 0..m {
                    out.u[i * m + perm[k]] = x[o * m + k] / s;
                }
            } else {
                completed += 1;
            }
            for r in 0..n {
                out.v[i * n + r] = (0..m).map(|k| q[k * n + r] * w[o * m + k]).sum();
            }
        }
        for c in m..n {
            for r in 0..n {
                out.v[c * n + r] = q[c * n + r];
            }
        }
        if completed > 0 {
            complete_orthonormal(&mut out.u[..m * m], m, m - completed);
        }
        let finite = out.u[..m * m]
            .iter()
            .chain(&out.v[..n * n])
            .chain(&out.sigma[..m])
            .all(|e| e.is_finite());
        finite.then_some(out)
    }

    /// Entry `(r, c)` of `U`.
    pub(crate) fn u(&self, r: usize, c: usize) -> f64 {
        self.u[c * self.m + r]
    }

    /// Column c of `U` (length m).
    pub(crate) fn u_column(&self, c: usize) -> &[f64] {
        &self.u[c * self.m..(c + 1) * self.m]
    }

    /// Entry `(r, c)` of `V`.
    pub(crate) fn v(&self, r: usize, c: usize) -> f64 {
        self.v[c * self.n + r]
    }

    /// Column c of `V` (length n).
    pub(crate) fn v_column(&self, c: usize) -> &[f64] {
        &self.v[c * self.n..(c + 1) * self.n]
    }

    /// `U` (m × m), column-major.
    pub(crate) fn u_matrix(&self) -> &[f64] {
        &self.u[..self.m * self.m]
    }

    /// `V` (n × n), column-major.
    pub(crate) fn v_matrix(&self) -> &[f64] {
        &self.v[..self.n * self.n]
    }
}

/// One-sided Jacobi (Hestenes) SVD of a small column-major matrix `a` (`rows × cols`): plane
/// rotations of column pairs until every pair is orthogonal to working precision, so that
/// `a V = B` with orthogonal columns `b_i`, `σ_i = ‖b_i‖` accurate to `ε‖a‖`, and V orthogonal
/// to `ε`. Columns are sorted by decreasing norm. A pair counts as orthogonal when
/// `|b_pᵀb_q| ≤ rows·ε ‖b_p‖ ‖b_q‖` (the rounding of the dot product itself) or when a column's
/// squared norm underflows; a tighter test rotated rounding-level columns (a wrist's repeated
/// axis, subnormal entries) for every sweep allowed.
///
/// Applied to `Jᵀ` it gives the left singular vectors `u_i` (columns of V) and `Jᵀu_i`;
/// applied to `J`, the right singular vectors `v_i`.
pub(crate) struct Hestenes {
    cols: usize,
    rows: usize,
    /// `V`, column-major `cols × cols`.
    pub(crate) v: Vec<f64>,
    /// `B = a V`, column-major `rows × cols`.
    pub(crate) b: Vec<f64>,
    /// `‖b_i‖`, decreasing.
    pub(crate) norms: Vec<f64>,
    /// Sweeps run, the last one without a rotation unless [`MAX_SWEEPS`] ran out.
    #[cfg_attr(not(test), allow(dead_code))]
    sweeps: usize,
}

impl Hestenes {
    /// Decomposes the column-major `b` (`rows × cols`).
    pub(crate) fn new(mut b: Vec<f64>, rows: usize, cols: usize) -> Self {
        let mut v = vec![0.0; cols * cols];
        for i in 0..cols {
            v[i * cols + i] = 1.0;
        }
        let sweeps = jacobi_sweeps(&mut b, rows, cols, &mut v, &mut vec![0.0; cols]);
        let raw: Vec<f64> = (0..cols).map(|i| column_norm2(&b, rows, i).sqrt()).collect();
        let mut order: Vec<usize> = (0..cols).collect();
        order.sort_by(|&i, &j| raw[j].total_cmp(&raw[i]));
        let pick = |m: &[f64], len: usize| -> Vec<f64> {
            order
                .iter()
                .flat_map(|&i| m[i * len..(i + 1) * len].iter().copied())
                .collect()
        };
        Self {
            v: pick(&v, cols),
            b: pick(&b, rows),
            norms: order.iter().map(|&i| raw[i]).collect(),
            sweeps,
            cols,
            rows,
        }
    }

    /// Column i of V.
    pub(crate) fn vector(&self, i: usize) -> &[f64] {
        &self.v[i * self.cols..(i + 1) * self.cols]
    }

    /// Column i of `B = a V`.
    pub(crate) fn image(&self, i: usize) -> &[f64] {
        &self.b[i * self.rows..(i + 1) * self.rows]
    }
}

/// Most sweeps of [`jacobi_sweeps`]; one that runs out has not converged.
const MAX_SWEEPS: usize = 60;

/// `‖b_i‖²` of column i of the column-major `b` with `rows` rows.
#[inline]
fn column_norm2(b: &[f64], rows: usize, i: usize) -> f64 {
    b[i * rows..(i + 1) * rows].iter().map(|x| x * x).sum()
}

/// One-sided Jacobi sweeps on the column-major `b` (`rows × cols`): plane rotations of column
/// pairs, accumulated into the column-major `v` (`cols × cols`; empty: not accumulated), until a
/// sweep rotates nothing (every pair orthogonal to working precision, see [`Hestenes`]) or
/// [`MAX_SWEEPS`] ran. `norm2` (length `cols`) is scratch for the squared column norms,
/// computed anew at each sweep's start and updated by each rotation (`α − tγ`, `β + tγ`); after
/// convergence it holds the exact squared norms the last sweep, which rotated nothing, started
/// from. Returns the sweeps run.
///
/// The square shapes of the stack SVD run as instances whose lengths are constants (the same
/// operations in the same order, so the same bits), which lets the compiler unroll them.
fn jacobi_sweeps(b: &mut [f64], rows: usize, cols: usize, v: &mut [f64], norm2: &mut [f64]) -> usize {
    match (rows, cols) {
        (3, 3) => sweeps_of::<3>(b, rows, cols, v, norm2),
        (4, 4) => sweeps_of::<4>(b, rows, cols, v, norm2),
        (5, 5) => sweeps_of::<5>(b, rows, cols, v, norm2),
        (6, 6) => sweeps_of::<6>(b, rows, cols, v, norm2),
        _ => sweeps_of::<0>(b, rows, cols, v, norm2),
    }
}

/// [`jacobi_sweeps`] for `rows = cols = SIZE`, or for any shape where `SIZE = 0`.
#[inline]
fn sweeps_of<const SIZE: usize>(
    b: &mut [f64],
    rows: usize,
    cols: usize,
    v: &mut [f64],
    norm2: &mut [f64],
) -> usize {
    let (rows, cols) = if SIZE == 0 { (rows, cols) } else { (SIZE, SIZE) };
    // At their lengths, which are constants in the sized instances.
    let (b, norm2) = (&mut b[..rows * cols], &mut norm2[..cols]);
    let v = if v.is_empty() { v } else { &mut v[..cols * cols] };
    // A computed dot product of `rows` terms carries an error up to `rows ε ‖b_p‖ ‖b_q‖`: a
    // tighter test rotates a rounding-level column against the others forever.
    let tolerance = rows.max(1) as f64 * f64::EPSILON;
    let mut sweeps = 0;
    while sweeps < MAX_SWEEPS {
        sweeps += 1;
        for (i, n2) in norm2.iter_mut().enumerate().take(cols) {
            *n2 = column_norm2(b, rows, i);
        }
        let mut rotated = false;
        for p in 0..cols {
            for q in p + 1..cols {
                let (alpha, beta) = (norm2[p], norm2[q]);
                // A column whose squared norm underflows is zero for every purpose here.
                if alpha == 0.0 || beta == 0.0 {
                    continue;
                }
                let (bp, bq) = (&b[p * rows..(p + 1) * rows], &b[q * rows..(q + 1) * rows]);
                let gamma: f64 = bp.iter().zip(bq).map(|(x, y)| x * y).sum();
                if gamma.abs() <= tolerance * alpha.sqrt() * beta.sqrt() {
                    continue;
                }
                let zeta = (beta - alpha) / (2.0 * gamma);
                // The smaller root of t² + 2ζt − 1 = 0 (1/(2ζ) where ζ² would overflow).
                let t = if zeta.abs() < 1e150 {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                } else {
                    0.5 / zeta
                };
                if t == 0.0 {
                    continue;
                }
                rotated = true;
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(b, rows, p, q, c, s);
                if !v.is_empty() {
                    rotate(v, cols, p, q, c, s);
                }
                // Cancellation may leave a shrinking column's update off by ε α (even below 0):
                // it only steers this sweep; the next starts from exact norms, and the last,
                // which rotates nothing, judges convergence on them.
                norm2[p] = (alpha - t * gamma).max(0.0);
                norm2[q] = (beta + t * gamma).max(0.0);
            }
        }
        if !rotated {
            break;
        }
    }
    sweeps
}

/// The power of two `2^-e` that scales a matrix whose largest magnitude is `amax > 0` to a
/// largest entry in `[1, 2)`: the scaling and its undoing are exact.
fn power_of_two_scale(amax: f64) -> f64 {
    let exponent = (amax.log2().floor() as i32).clamp(-1000, 1000);
    2f64.powi(-exponent)
}

/// `Jᵀ P = Q R` for a finite, non-zero `j` (m × n, `m ≤ 6`, `m ≤ n ≤ 8`) scaled by a power
/// of two (exactly) to a largest entry in `[1, 2)`: Householder QR with column pivoting (the
/// column of largest remaining norm first), on the stack.
struct PivotedQr {
    m: usize,
    n: usize,
    /// The power of two `j` was scaled by.
    scale: f64,
    /// `P`: column k of `Jᵀ P` is row `perm[k]` of J.
    perm: [usize; SMALL_ROWS],
    /// R in the upper triangle of the reduced `A = Jᵀ P` (n × m, column-major).
    a: [f64; SMALL_ROWS * SMALL_COLS],
    /// Householder vectors, column k holding `v_k` in rows `k..n`.
    reflectors: [f64; SMALL_ROWS * SMALL_COLS],
    /// `β_k` of `H_k = I − β_k v_k v_kᵀ` (0: no reflection).
    betas: [f64; SMALL_ROWS],
}

impl PivotedQr {
    /// The factorisation of `j`, whose largest magnitude is `amax > 0`; the common shapes run
    /// as instances whose lengths are constants (the same bits), as in [`jacobi_sweeps`].
    /// `j(r, c)` reads entry `(r, c)` of the m × n matrix.
    fn new(j: &impl Fn(usize, usize) -> f64, m: usize, n: usize, amax: f64) -> Self {
        match (m, n) {
            (5, 5) => Self::new_of::<5, 5>(j, m, n, amax),
            (6, 6) => Self::new_of::<6, 6>(j, m, n, amax),
            (6, 7) => Self::new_of::<6, 7>(j, m, n, amax),
            _ => Self::new_of::<0, 0>(j, m, n, amax),
        }
    }

    /// [`PivotedQr::new`] for `j` of shape `M × N`, or of any shape where `M = 0`.
    #[inline]
    fn new_of<const M: usize, const N: usize>(
        j: &impl Fn(usize, usize) -> f64,
        m: usize,
        n: usize,
        amax: f64,
    ) -> Self {
        let (m, n) = if M == 0 { (m, n) } else { (M, N) };
        let scale = power_of_two_scale(amax);
        // A = Jᵀ (n × m), column-major: column c is row c of J.
        let mut a = [0.0; SMALL_ROWS * SMALL_COLS];
        for c in 0..m {
            for r in 0..n {
                a[c * n + r] = j(c, r) * scale;
            }
        }
        let mut perm = [0usize; SMALL_ROWS];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        // Householder vectors, column k holding v_k in rows k..n, and their β_k.
        let mut reflectors = [0.0; SMALL_ROWS * SMALL_COLS];
        let mut betas = [0.0; SMALL_ROWS];
        for k in 0..m {
            let tail_norm2 =
                |a: &[f64], c: usize| a[c * n + k..(c + 1) * n].iter().map(|x| x * x).sum::<f64>();
            let (mut best, mut best_norm2) = (k, tail_norm2(&a, k));
            for c in k + 1..m {
                let norm2 = tail_norm2(&a, c);
                if norm2 > best_norm2 {
                    (best, best_norm2) = (c, norm2);
                }
            }
            if best != k {
                for r in 0..n {
                    a.swap(k * n + r, best * n + r);
                }
                perm.swap(k, best);
            }
            let norm = best_norm2.sqrt();
            if norm == 0.0 {
                continue;
            }
            let x0 = a[k * n + k];
            let alpha = if x0 >= 0.0 { -norm } else { norm };
            // H = I − β v vᵀ with v = x − α e₁, vᵀv = 2‖x‖(‖x‖ + |x₀|).
            let beta = 1.0 / (norm * (norm + x0.abs()));
            reflectors[k * n + k] = x0 - alpha;
            for r in k + 1..n {
                reflectors[k * n + r] = a[k * n + r];
                a[k * n + r] = 0.0;
            }
            a[k * n + k] = alpha;
            betas[k] = beta;
            let v = &reflectors[k * n + k..(k + 1) * n];
            for c in k + 1..m {
                let column = &mut a[c * n + k..(c + 1) * n];
                let s = beta * v.iter().zip(column.iter()).map(|(x, y)| x * y).sum::<f64>();
                for (y, x) in column.iter_mut().zip(v) {
                    *y -= s * x;
                }
            }
        }
        Self {
            m,
            n,
            scale,
            perm,
            a,
            reflectors,
            betas,
        }
    }

    /// `Q = H₀ H₁ ⋯ H_{m−1}` (n × n, column-major), accumulated backwards (columns < k are still
    /// e_j under H_k).
    fn q(&self) -> [f64; SMALL_COLS * SMALL_COLS] {
        match (self.m, self.n) {
            (6, 6) => self.q_of::<6, 6>(),
            (6, 7) => self.q_of::<6, 7>(),
            _ => self.q_of::<0, 0>(),
        }
    }

    /// [`PivotedQr::q`] for the shape `M × N`, or any shape where `M = 0`.
    #[inline]
    fn q_of<const M: usize, const N: usize>(&self) -> [f64; SMALL_COLS * SMALL_COLS] {
        let (m, n) = if M == 0 { (self.m, self.n) } else { (M, N) };
        let mut q = [0.0; SMALL_COLS * SMALL_COLS];
        for i in 0..n {
            q[i * n + i] = 1.0;
        }
        for k in (0..m).rev() {
            if self.betas[k] == 0.0 {
                continue;
            }
            let v = &self.reflectors[k * n + k..(k + 1) * n];
            for c in k..n {
                let column = &mut q[c * n + k..(c + 1) * n];
                let s = self.betas[k] * v.iter().zip(column.iter()).map(|(x, y)| x * y).sum::<f64>();
                for (y, x) in column.iter_mut().zip(v) {
                    *y -= s * x;
                }
            }
        }
        q
    }

    /// `X = Rᵀ` (m × m, column-major): column c is row c of R.
    fn r_transpose(&self) -> [f64; SMALL_ROWS * SMALL_ROWS] {
        let (m, n) = (self.m, self.n);
        let mut x = [0.0; SMALL_ROWS * SMALL_ROWS];
        for c in 0..m {
            for r in c..m {
                x[c * m + r] = self.a[r * n + c];
            }
        }
        x
    }
}

/// Columns p, q of a column-major matrix with `len` rows ← `(c x − s y, s x + c y)`.
/// Requires `p < q`.
#[inline]
fn rotate(m: &mut [f64], len: usize, p: usize, q: usize, c: f64, s: f64) {
    let (head, tail) = m.split_at_mut(q * len);
    let xs = &mut head[p * len..(p + 1) * len];
    for (x, y) in xs.iter_mut().zip(&mut tail[..len]) {
        let (a, b) = (*x, *y);
        *x = c * a - s * b;
        *y = s * a + c * b;
    }
}

/// The largest and smallest singular values of the upper triangular `r` (k × k, column-major),
/// from a pivoted QR `A P = Q R` of the matrix `A` whose range is wanted: one-sided
/// Jacobi without vectors on `Rᵀ`, as in [`Svd::new`]'s step 3, accurate to `ε ‖r‖`. The entries
/// are scaled by a power of two first (exactly), so that squares neither overflow nor underflow.
/// `None` for a non-finite `r` or should the sweeps not converge.
pub(crate) fn triangular_singular_value_range(r: &[f64], k: usize) -> Option<(f64, f64)> {
    let r = &r[..k * k];
    if !r.iter().all(|x| x.is_finite()) {
        return None;
    }
    let amax = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if amax == 0.0 {
        return Some((0.0, 0.0));
    }
    let scale = power_of_two_scale(amax);
    // X = Rᵀ (column c holding row c of R) and the squared norms, on the stack up to 6 × 6.
    let mut stack = [0.0; SMALL_ROWS * SMALL_ROWS + SMALL_ROWS];
    let mut heap = Vec::new();
    let buffer = if k <= SMALL_ROWS {
        &mut stack[..k * k + k]
    } else {
        heap.resize(k * k + k, 0.0);
        &mut heap[..]
    };
    let (x, norm2) = buffer.split_at_mut(k * k);
    for c in 0..k {
        for row in c..k {
            x[c * k + row] = r[row * k + c] * scale;
        }
    }
    if jacobi_sweeps(x, k, k, &mut [], norm2) >= MAX_SWEEPS {
        return None;
    }
    let mut range: (f64, f64) = (0.0, f64::INFINITY);
    for &n2 in norm2.iter() {
        let s = n2.sqrt() / scale;
        if !s.is_finite() {
            return None;
        }
        range = (range.0.max(s), range.1.min(s));
    }
    Some(range)
}

/// Fills columns `from..` of the square `u` (m × m, column-major), whose first `from` columns
/// are orthonormal, with
/// an orthonormal completion: each the unit vector `e_t` with the largest component orthogonal
/// to the columns before it, orthogonalised twice (classical Gram–Schmidt).
fn complete_orthonormal(u: &mut [f64], m: usize, from: usize) {
    for i in from..m {
        let mut best = ([0.0; SMALL_ROWS], -1.0);
        for t in 0..m {
            let mut y = [0.0; SMALL_ROWS];
            y[t] = 1.0;
            for _ in 0..2 {
                for k in 0..i {
                    let column = &u[k * m..(k + 1) * m];
                    let proj: f64 = column.iter().zip(&y).map(|(a, b)| a * b).sum();
                    for (yi, ci) in y.iter_mut().zip(column) {
                        *yi -= proj * ci;
                    }
                }
            }
            let norm = y[..m].iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > best.1 {
                best = (y, norm);
            }
        }
        for r in 0..m {
            u[i * m + r] = best.0[r] / best.1;
        }
    }
}

/// Flips `v` so that its entry of largest magnitude is positive (the first such entry on ties).
///
/// Singular vectors are defined up to sign; singid reports them in this canonical orientation,
/// so that printed directions are reproducible. Results that matter (feasible directions) do not
/// depend on the choice.
pub fn canonical_sign(v: &mut [f64]) {
    let mut best = 0.0_f64;
    let mut sign = 1.0;
    for &x in v.iter() {
        if x.abs() > best * (1.0 + 1e-12) {
            best = x.abs();
            sign = x.signum();
        }
    }
    if sign < 0.0 {
        for x in v.iter_mut() {
            *x = -*x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn one_sided_jacobi_is_an_svd() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for (rows, cols) in [(4, 6), (6, 4), (6, 6)] {
            let mut a: Vec<f64> = (0..rows * cols).map(|_| rng.random::<f64>() - 0.5).collect();
            // A rank deficiency: the last column is a combination of the first two.
            for i in 0..rows {
                a[(cols - 1) * rows + i] = a[i] - 2.0 * a[rows + i];
            }
            let h = Hestenes::new(a.clone(), rows, cols);
            let matrix = DMatrix::from_column_slice(rows, cols, &a);
            let v = DMatrix::from_column_slice(cols, cols, &h.v);
            let b = DMatrix::from_column_slice(rows, cols, &h.b);
            assert!((v.transpose() * &v - DMatrix::identity(cols, cols)).norm() < 1e-14);
            assert!((&matrix * &v - &b).norm() < 1e-14);
            let gram = b.transpose() * &b;
            for i in 0..cols {
                for j in 0..cols {
                    if i != j {
                        assert!(gram[(i, j)].abs() < 1e-14, "{gram}");
                    }
                }
            }
            let mut expected: Vec<f64> = matrix.singular_values().iter().copied().collect();
            expected.sort_by(|x, y| y.total_cmp(x));
            expected.resize(cols, 0.0);
            for (got, want) in h.norms.iter().zip(&expected) {
                assert!((got - want).abs() < 1e-14, "{:?} against {expected:?}", h.norms);
            }
            assert!(h.norms.windows(2).all(|w| w[0] >= w[1]));
            assert!(h.norms[cols - 1] < 1e-15);
            assert!(h.sweeps < MAX_SWEEPS, "{} sweeps", h.sweeps);
        }
    }

    /// The stack SVD against its definition and nalgebra's singular values, on full-rank and
    /// rank-deficient matrices, exactly zero rows, and entries near both ends of the range.
    #[test]
    fn preconditioned_jacobi_is_an_svd() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(8);
        for (m, n) in [(1, 1), (1, 4), (3, 3), (3, 6), (5, 7), (6, 6), (6, 7), (6, 8)] {
            for case in 0..6 {
                let mut j = DMatrix::from_fn(m, n, |_, _| rng.random::<f64>() - 0.5);
                if case >= 1 && n >= 2 {
                    // Rank deficiency: one row a combination of the others (or zero for m = 1).
                    let row = if m == 1 {
                        j.row(0) * 0.0
                    } else {
                        j.row(0) * 0.3 - j.row(m - 2) * 1.7
                    };
                    j.set_row(m - 1, &row);
                }
                if case >= 2 && m >= 3 {
                    j.row_mut(1).fill(0.0);
                }
                let scale = [1.0, 1.0, 1.0, 1e-200, 1e140, 3.7][case];
                j *= scale;
                let svd = Svd::preconditioned_jacobi(&j).expect("converges");
                // ‖J‖_F bounds, without the squares that underflow at 1e-200.
                let norm = j.amax() * ((m * n) as f64).sqrt();
                assert!((svd.u.transpose() * &svd.u - DMatrix::identity(m, m)).norm() < 1e-14);
                assert!((svd.v.transpose() * &svd.v - DMatrix::identity(n, n)).norm() < 1e-14);
                let mut s = DMatrix::zeros(m, n);
                for i in 0..m {
                    s[(i, i)] = svd.sigma[i];
                }
                let rebuilt = &svd.u * s * svd.v.transpose();
                assert!((rebuilt - &j).norm() <= 1e-14 * norm, "{m}×{n} case {case}");
                let mut expected: Vec<f64> = j.singular_values().iter().copied().collect();
                expected.sort_by(|x, y| y.total_cmp(x));
                for (got, want) in svd.sigma.iter().zip(&expected) {
                    assert!(
                        (got - want).abs() <= 1e-14 * norm,
                        "{:?} against {expected:?}",
                        svd.sigma
                    );
                }
                assert!(svd.sigma.as_slice().windows(2).all(|w| w[0] >= w[1]));
                // The null space: the last n − m columns of V and those of vanishing σ.
                for i in 0..n {
                    if i >= m || svd.sigma[i] < 1e-14 * norm {
                        assert!((&j * svd.v.column(i)).norm() <= 1e-14 * norm);
                    }
                }
            }
        }
    }

    #[test]
    fn triangular_singular_value_range_is_nalgebras() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        for size in 1..=9 {
            let mut a = DMatrix::from_fn(
                size,
                size,
                |r, c| {
                    if r <= c {
                        rng.random::<f64>() - 0.5
                    } else {
                        0.0
                    }
                },
            );
            if size > 2 {
                // A small diagonal entry: σ_min near 1e-9 σ_max.
                a[(2, 2)] *= 1e-9;
            }
            let (max, min) = triangular_singular_value_range(a.as_slice(), size).expect("converges");
            let s = a.singular_values();
            assert!(
                (max - s.max()).abs() < 1e-14 && (min - s.min()).abs() < 1e-14,
                "{size}: {max} {min} {s}"
            );
        }
    }

    /// The constant-length instances do what the general one does, bit for bit.
    #[test]
    #[allow(clippy::float_cmp)]
    fn sweep_instances_equal_the_general_sweeps() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(10);
        for size in 3..=6 {
            let b0: Vec<f64> = (0..size * size).map(|_| rng.random::<f64>() - 0.5).collect();
            let run = |general: bool| {
                let (mut b, mut v, mut norm2) = (b0.clone(), vec![0.0; size * size], vec![0.0; size]);
                for i in 0..size {
                    v[i * size + i] = 1.0;
                }
                let sweeps = if general {
                    sweeps_of::<0>(&mut b, size, size, &mut v, &mut norm2)
                } else {
                    jacobi_sweeps(&mut b, size, size, &mut v, &mut norm2)
                };
                (b, v, sweeps)
            };
            assert_eq!(run(true), run(false), "size {size}");
        }
    }

    /// Columns at rounding level settle: two equal columns (a wrist's repeated axis at
    /// `θ₅ = 0`) and one of subnormal entries, whose squared norm underflows.
    #[test]
    fn rounding_level_columns_settle() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(6);
        let (rows, cols) = (6, 7);
        let mut a: Vec<f64> = (0..rows * cols).map(|_| rng.random::<f64>() - 0.5).collect();
        for i in 0..rows {
            a[6 * rows + i] = a[4 * rows + i];
            a[5 * rows + i] = 1e-310 * (a[i] + 0.25);
        }
        let h = Hestenes::new(a.clone(), rows, cols);
        assert!(h.sweeps < MAX_SWEEPS, "{} sweeps", h.sweeps);
        let matrix = DMatrix::from_column_slice(rows, cols, &a);
        let v = DMatrix::from_column_slice(cols, cols, &h.v);
        assert!((v.transpose() * &v - DMatrix::identity(cols, cols)).norm() < 1e-14);
        let mut expected: Vec<f64> = matrix.singular_values().iter().copied().collect();
        expected.sort_by(|x, y| y.total_cmp(x));
        for (got, want) in h.norms.iter().zip(&expected) {
            assert!((got - want).abs() < 1e-14, "{:?} against {expected:?}", h.norms);
        }
    }
}
