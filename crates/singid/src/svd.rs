//! Full singular value decomposition of a task Jacobian, rank and singular directions.
//!
//! [`Svd`] is faer's bidiagonal SVD. One-sided Jacobi (`Hestenes`, crate-private) serves the
//! singularity search, which needs `J v_i` for the right singular vectors and `σ_min` to `ε σ₁`.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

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
    /// Computes the full SVD with faer.
    ///
    /// # Errors
    /// [`Error::NonFinite`] when `j` has a non-finite entry, [`Error::InvalidParameter`] when
    /// the SVD does not converge.
    pub fn new(j: &DMatrix<f64>) -> Result<Self> {
        crate::error::check_finite("Jacobian", j.as_slice())?;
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
    /// Sweeps run, the last one without a rotation unless [`Hestenes::MAX_SWEEPS`] ran out.
    #[cfg_attr(not(test), allow(dead_code))]
    sweeps: usize,
}

impl Hestenes {
    const MAX_SWEEPS: usize = 60;

    /// Decomposes the column-major `b` (`rows × cols`).
    pub(crate) fn new(mut b: Vec<f64>, rows: usize, cols: usize) -> Self {
        let mut v = vec![0.0; cols * cols];
        for i in 0..cols {
            v[i * cols + i] = 1.0;
        }
        let column_norm2 =
            |b: &[f64], i: usize| b[i * rows..(i + 1) * rows].iter().map(|x| x * x).sum::<f64>();
        // A computed dot product of `rows` terms carries an error up to `rows ε ‖b_p‖ ‖b_q‖`: a
        // tighter test rotates a rounding-level column against the others forever.
        let tolerance = rows.max(1) as f64 * f64::EPSILON;
        let mut sweeps = 0;
        while sweeps < Self::MAX_SWEEPS {
            sweeps += 1;
            let mut rotated = false;
            for p in 0..cols {
                for q in p + 1..cols {
                    let (alpha, beta) = (column_norm2(&b, p), column_norm2(&b, q));
                    let (bp, bq) = (&b[p * rows..(p + 1) * rows], &b[q * rows..(q + 1) * rows]);
                    let gamma: f64 = bp.iter().zip(bq).map(|(x, y)| x * y).sum();
                    // A column whose squared norm underflows is zero for every purpose here.
                    if alpha == 0.0 || beta == 0.0 || gamma.abs() <= tolerance * alpha.sqrt() * beta.sqrt() {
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
                    rotate(&mut b, rows, p, q, c, s);
                    rotate(&mut v, cols, p, q, c, s);
                }
            }
            if !rotated {
                break;
            }
        }
        let raw: Vec<f64> = (0..cols).map(|i| column_norm2(&b, i).sqrt()).collect();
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

/// Columns p, q of a column-major matrix with `len` rows ← `(c x − s y, s x + c y)`.
fn rotate(m: &mut [f64], len: usize, p: usize, q: usize, c: f64, s: f64) {
    for i in 0..len {
        let (x, y) = (m[p * len + i], m[q * len + i]);
        m[p * len + i] = c * x - s * y;
        m[q * len + i] = s * x + c * y;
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
            assert!(h.sweeps < Hestenes::MAX_SWEEPS, "{} sweeps", h.sweeps);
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
        assert!(h.sweeps < Hestenes::MAX_SWEEPS, "{} sweeps", h.sweeps);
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
