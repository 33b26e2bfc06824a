//! Full singular value decomposition of a task Jacobian, rank and singular directions.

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
