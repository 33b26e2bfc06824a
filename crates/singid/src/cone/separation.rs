//! Certificates that a lost direction lies outside the reachable cone (THEORY.md §7).
//!
//! A functional `λ` of the lost coordinates with `S = Σ λ_i A_i ⪰ 0` holds every image in the
//! half-space `λᵀz ≥ 0`, since `λᵀQ(x) = xᵀ S x`. A unit direction `y` with `λᵀy ≤ −s|λ|` then
//! makes a cosine of at most `√(1 − s²)` with every image: with `s` at [`SEPARATION`], under the
//! outside cosine of [`ReachableCone::reach`], so a certified direction is one that the search
//! calls outside, decided by one Cholesky factorisation of a p × p matrix instead of a search.
//! Where the image is not convex (three or more forms) a direction outside the cone but inside
//! its convex hull has no certificate; the search decides it.

use nalgebra::{DMatrix, DVector};

use super::{ReachableCone, OUTSIDE_COSINE};
use crate::analysis::symmetric_eigen;

/// The separation `s` a certificate needs: `√(1 − s²) = 1 − 1.25e-5`, under the outside cosine.
const SEPARATION: f64 = 5e-3;
const _: () = assert!(1.0 - SEPARATION * SEPARATION / 2.0 < OUTSIDE_COSINE);

/// The definiteness asked of `S`, relative to `p |λ|` times the forms' scale: `S − τ I` must
/// factor, `τ` far over the rounding of the sum and of the factorisation (`k ε` and `p ε`).
const SLACK: f64 = 1e-12;

/// Cuts of the ellipsoid method that searches for a functional, and the length of the
/// ellipsoid's axes (in `t`, where `|λ| ≥ 1`) under which it stops.
const MAX_CUTS: usize = 400;
const MIN_AXIS: f64 = 1e-4;

/// `Σ λ_i A_i` (p × p), summed in order from zero.
fn combination(forms: &[DMatrix<f64>], lambda: &DVector<f64>) -> DMatrix<f64> {
    let p = forms.first().map_or(0, DMatrix::nrows);
    let mut sum = DMatrix::zeros(p, p);
    combination_into(forms, lambda, &mut sum);
    sum
}

/// [`combination`] into `sum` (p × p, overwritten).
fn combination_into(forms: &[DMatrix<f64>], lambda: &DVector<f64>, sum: &mut DMatrix<f64>) {
    sum.fill(0.0);
    for (a, &l) in forms.iter().zip(lambda.iter()) {
        for (s, x) in sum.iter_mut().zip(a.iter()) {
            *s += x * l;
        }
    }
}

/// The vectors of [`ReachableCone::certifies_outside_in`], kept between calls: a cone of the
/// same sizes reuses them without allocating (but after a check that fails, whose factorisation
/// keeps its matrix).
#[derive(Debug, Clone)]
pub(crate) struct Certify {
    /// `λ = U_lᵀ functional` (length k).
    lambda: DVector<f64>,
    /// `U_lᵀ direction` (length k).
    y: DVector<f64>,
    /// `Σ λ_i A_i − τ I` (p × p), then its Cholesky factor.
    shifted: DMatrix<f64>,
}

impl Default for Certify {
    fn default() -> Self {
        Self::sized(0, 0)
    }
}

impl Certify {
    /// The vectors for k forms on p null coordinates, allocated now.
    pub(crate) fn sized(k: usize, p: usize) -> Self {
        Self {
            lambda: DVector::zeros(k),
            y: DVector::zeros(k),
            shifted: DMatrix::zeros(p, p),
        }
    }
}

/// An orthonormal basis of the complement of the unit `y` (k × (k − 1)): the columns 2…k of
/// the Householder reflection that maps `y` to `∓e₁`.
fn orthogonal_complement(y: &DVector<f64>) -> DMatrix<f64> {
    let k = y.len();
    let mut h = y.clone();
    h[0] += if y[0] < 0.0 { -1.0 } else { 1.0 };
    let hh = h.norm_squared();
    DMatrix::from_fn(k, k - 1, |i, j| {
        let identity = if i == j + 1 { 1.0 } else { 0.0 };
        identity - 2.0 * h[i] * h[j + 1] / hh
    })
}

impl ReachableCone {
    /// Whether the functional `functional` (task space, length m; its lost coordinates
    /// `λ = U_lᵀ functional` count) certifies that `direction` (task space, length m; its lost
    /// component counts) lies outside the cone: `λᵀŷ ≤ −5e-3 |λ|` and `Σ λ_i A_i − τ I`
    /// positive definite by Cholesky (`τ = 1e-12 p |λ|` times [`ReachableCone::scale`]). Then
    /// [`ReachableCone::reach`] says [`super::ConeReach::Outside`]. False for a degenerate cone
    /// or a direction without a lost component, which `reach` leaves undecided.
    #[must_use]
    pub fn certifies_outside(&self, functional: &DVector<f64>, direction: &DVector<f64>) -> bool {
        self.certifies_outside_in(functional, direction, &mut Certify::default())
    }

    /// [`ReachableCone::certifies_outside`] in the vectors of `work`.
    pub(crate) fn certifies_outside_in(
        &self,
        functional: &DVector<f64>,
        direction: &DVector<f64>,
        work: &mut Certify,
    ) -> bool {
        let (k, p) = (self.forms.len(), self.null_basis.ncols());
        if work.lambda.len() != k {
            (work.lambda, work.y) = (DVector::zeros(k), DVector::zeros(k));
        }
        self.lost_directions.tr_mul_to(functional, &mut work.lambda);
        self.lost_directions.tr_mul_to(direction, &mut work.y);
        if work.shifted.shape() != (p, p) {
            work.shifted = DMatrix::zeros(p, p);
        }
        let Certify { lambda, y, shifted } = work;
        self.certifies(lambda, y, shifted)
    }

    /// [`ReachableCone::certifies_outside`] in lost coordinates (`lambda`, `y`: length k), with
    /// `shifted` (p × p) for `Σ λ_i A_i − τ I`; a failed factorisation leaves it empty.
    fn certifies(&self, lambda: &DVector<f64>, y: &DVector<f64>, shifted: &mut DMatrix<f64>) -> bool {
        let (size, length) = (lambda.norm(), y.norm());
        let finite = size > 0.0 && size.is_finite() && length > 0.0 && length.is_finite();
        if !finite || self.is_degenerate() || lambda.dot(y) > -SEPARATION * size * length {
            return false;
        }
        let p = self.null_basis.ncols();
        let tau = SLACK * p as f64 * size * self.scale();
        combination_into(&self.forms, lambda, shifted);
        for i in 0..p {
            shifted[(i, i)] -= tau;
        }
        // The factorisation takes the matrix and, where it succeeds, gives it back.
        match std::mem::replace(shifted, DMatrix::zeros(0, 0)).cholesky() {
            Some(factor) => {
                *shifted = factor.unpack_dirty();
                true
            }
            None => false,
        }
    }

    /// A functional (task space, length m) that certifies `direction` outside the cone
    /// ([`ReachableCone::certifies_outside`]), where one exists with some room: on
    /// `λ = −ŷ + W t` (`W` an orthonormal basis of `ŷ⊥`, so that `λᵀŷ = −1`), `λ_min(Σ λ_i A_i)`
    /// is concave in `t`, with the supergradient `Wᵀ Q(x)` at the eigenvector `x` of its
    /// smallest eigenvalue; the ellipsoid method (bisection for two lost directions) keeps the
    /// side of each supergradient, from the ball `|t| ≤ 1/(5e-3)` beyond which `λ` no longer
    /// separates enough, until a centre certifies or the ellipsoid's axes fall under 1e-4.
    /// `None` where it finds none (inside the cone, on its boundary, within its convex hull, or
    /// certified only by a region of `t` narrower than that).
    #[must_use]
    pub fn separating_functional(&self, direction: &DVector<f64>) -> Option<DVector<f64>> {
        let y = self.lost_directions.transpose() * direction;
        let length = y.norm();
        if !(length > 0.0 && length.is_finite()) || self.is_degenerate() {
            return None;
        }
        let y = y / length;
        let (d, p) = (y.len() - 1, self.null_basis.ncols());
        let w = orthogonal_complement(&y);
        let radius = 1.0 / SEPARATION;
        // The ellipsoid {t : (t − c)ᵀ P⁻¹ (t − c) ≤ 1}.
        let mut centre = DVector::zeros(d);
        let mut shape = DMatrix::identity(d, d) * (radius * radius);
        let n = d as f64;
        for _ in 0..MAX_CUTS {
            if shape.trace() < MIN_AXIS * MIN_AXIS {
                return None;
            }
            // Outside the ball the cut is toward its centre; inside, along the supergradient.
            let cut = if centre.norm() > radius {
                -&centre
            } else {
                let lambda = &w * &centre - &y;
                if self.certifies(&lambda, &y, &mut DMatrix::zeros(p, p)) {
                    return Some(&self.lost_directions * lambda);
                }
                let eig = symmetric_eigen(&combination(&self.forms, &lambda));
                let x = eig.eigenvectors.column(eig.eigenvalues.imin()).into_owned();
                w.transpose() * self.image(&x)
            };
            let pg = &shape * &cut;
            let gpg = cut.dot(&pg);
            if !(gpg > 0.0 && gpg.is_finite()) {
                return None;
            }
            let step = pg / gpg.sqrt();
            if d == 1 {
                // The half of the interval on the supergradient's side.
                centre += &step * 0.5;
                shape *= 0.25;
            } else {
                centre += &step / (n + 1.0);
                shape = (shape - &step * step.transpose() * (2.0 / (n + 1.0))) * (n * n / (n * n - 1.0));
            }
        }
        None
    }
}
