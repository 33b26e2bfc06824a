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

/// `Σ λ_i A_i` into `sum` (p × p, overwritten), summed in order from zero.
fn combination_into(forms: &[DMatrix<f64>], lambda: &DVector<f64>, sum: &mut DMatrix<f64>) {
    sum.fill(0.0);
    for (a, &l) in forms.iter().zip(lambda.iter()) {
        for (s, x) in sum.iter_mut().zip(a.iter()) {
            *s += x * l;
        }
    }
}

/// The vectors of [`ReachableCone::certifies_outside_in`], kept between calls: a cone of the
/// same sizes reuses them without allocating.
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

/// The vectors of [`ReachableCone::separating_functional_in`] for k forms on p null
/// coordinates (`d = k − 1`), kept between calls: a cone of the same sizes reuses them.
#[derive(Debug, Clone)]
pub(crate) struct Separate {
    /// The unit lost coordinates `ŷ` (length k).
    y: DVector<f64>,
    /// `W`, an orthonormal basis of `ŷ⊥` (k × d).
    complement: DMatrix<f64>,
    /// The ellipsoid's centre `c` (length d) and shape `P` (d × d).
    centre: DVector<f64>,
    shape: DMatrix<f64>,
    /// `λ = W c − ŷ` (length k).
    lambda: DVector<f64>,
    /// The cut `g` (length d), and `P g`, then the step (length d).
    cut: DVector<f64>,
    pg: DVector<f64>,
    /// `Σ λ_i A_i` and its factorisation (p × p).
    shifted: DMatrix<f64>,
    /// `Σ λ_i A_i` diagonalised, and its eigenvectors (p × p, column-major).
    eigen: Vec<f64>,
    eigenvectors: Vec<f64>,
    /// `Q(x)` (length k).
    image: DVector<f64>,
}

impl Default for Separate {
    fn default() -> Self {
        Self::sized(0, 0)
    }
}

impl Separate {
    /// The vectors for k forms on p null coordinates, allocated now.
    pub(crate) fn sized(k: usize, p: usize) -> Self {
        let d = k.saturating_sub(1);
        Self {
            y: DVector::zeros(k),
            complement: DMatrix::zeros(k, d),
            centre: DVector::zeros(d),
            shape: DMatrix::zeros(d, d),
            lambda: DVector::zeros(k),
            cut: DVector::zeros(d),
            pg: DVector::zeros(d),
            shifted: DMatrix::zeros(p, p),
            eigen: vec![0.0; p * p],
            eigenvectors: vec![0.0; p * p],
            image: DVector::zeros(k),
        }
    }

    /// Sizes the vectors for k forms on p null coordinates (allocating only where they differ).
    fn size(&mut self, k: usize, p: usize) {
        if self.y.len() != k || self.shifted.nrows() != p {
            *self = Self::sized(k, p);
        }
    }
}

/// An orthonormal basis of the complement of the unit `y` (k × (k − 1)) into `w`: the columns
/// 2…k of the Householder reflection that maps `y` to `∓e₁`.
fn orthogonal_complement_into(y: &DVector<f64>, w: &mut DMatrix<f64>) {
    let k = y.len();
    let h0 = y[0] + if y[0] < 0.0 { -1.0 } else { 1.0 };
    let h = |i: usize| if i == 0 { h0 } else { y[i] };
    let hh = (0..k).map(|i| h(i) * h(i)).sum::<f64>();
    for j in 0..k - 1 {
        for i in 0..k {
            let identity = if i == j + 1 { 1.0 } else { 0.0 };
            w[(i, j)] = identity - 2.0 * h(i) * h(j + 1) / hh;
        }
    }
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
    /// `shifted` (p × p) for `Σ λ_i A_i − τ I` and its factorisation.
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
        cholesky_in_place(shifted)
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
        let mut functional = DVector::zeros(self.lost_directions.nrows());
        self.separating_functional_in(direction, &mut Separate::default(), &mut functional)
            .then_some(functional)
    }

    /// [`ReachableCone::separating_functional`] in the vectors of `work`, the functional (length
    /// m) written into `functional`; whether one was found.
    pub(crate) fn separating_functional_in(
        &self,
        direction: &DVector<f64>,
        work: &mut Separate,
        functional: &mut DVector<f64>,
    ) -> bool {
        let (k, p) = (self.forms.len(), self.null_basis.ncols());
        if k == 0 || self.is_degenerate() {
            return false;
        }
        work.size(k, p);
        let Separate {
            y,
            complement: w,
            centre,
            shape,
            lambda,
            cut,
            pg,
            shifted,
            eigen,
            eigenvectors,
            image,
        } = work;
        self.lost_directions.tr_mul_to(direction, y);
        let length = y.norm();
        if !(length > 0.0 && length.is_finite()) {
            return false;
        }
        *y /= length;
        let d = k - 1;
        orthogonal_complement_into(y, w);
        let radius = 1.0 / SEPARATION;
        // The ellipsoid {t : (t − c)ᵀ P⁻¹ (t − c) ≤ 1}.
        centre.fill(0.0);
        shape.fill_with_identity();
        *shape *= radius * radius;
        let n = d as f64;
        for _ in 0..MAX_CUTS {
            if shape.trace() < MIN_AXIS * MIN_AXIS {
                return false;
            }
            // Outside the ball the cut is toward its centre; inside, along the supergradient.
            if centre.norm() > radius {
                cut.copy_from(centre);
                cut.neg_mut();
            } else {
                w.mul_to(centre, lambda);
                *lambda -= &*y;
                if self.certifies(lambda, y, shifted) {
                    self.lost_directions.mul_to(lambda, functional);
                    return true;
                }
                combination_into(&self.forms, lambda, shifted);
                eigen.copy_from_slice(shifted.as_slice());
                crate::eigen::symmetric_eigen_in_place(eigen, eigenvectors, p);
                let lowest = (0..p)
                    .fold((0, f64::INFINITY), |(l, m), i| {
                        if eigen[i * p + i] < m {
                            (i, eigen[i * p + i])
                        } else {
                            (l, m)
                        }
                    })
                    .0;
                let x = &eigenvectors[lowest * p..(lowest + 1) * p];
                self.image_norm(x, image.as_mut_slice());
                w.tr_mul_to(image, cut);
            }
            shape.mul_to(cut, pg);
            let gpg = cut.dot(pg);
            if !(gpg > 0.0 && gpg.is_finite()) {
                return false;
            }
            // The step pg/√(gᵀPg), in pg.
            *pg /= gpg.sqrt();
            let step = &*pg;
            if d == 1 {
                // The half of the interval on the supergradient's side.
                centre.axpy(0.5, step, 1.0);
                *shape *= 0.25;
            } else {
                centre.axpy(1.0 / (n + 1.0), step, 1.0);
                let (shrink, grow) = (2.0 / (n + 1.0), n * n / (n * n - 1.0));
                for c in 0..d {
                    for r in 0..d {
                        shape[(r, c)] = (shape[(r, c)] - step[r] * step[c] * shrink) * grow;
                    }
                }
            }
        }
        false
    }
}

/// Cholesky's factorisation `a = L Lᵀ` of the symmetric `a` in place (its lower triangle, read
/// and overwritten); whether every pivot was positive (false for NaN).
fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let p = a.nrows();
    for j in 0..p {
        let mut pivot = a[(j, j)];
        for l in 0..j {
            pivot -= a[(j, l)] * a[(j, l)];
        }
        // Not positive, or NaN.
        if pivot.is_nan() || pivot <= 0.0 {
            return false;
        }
        let root = pivot.sqrt();
        a[(j, j)] = root;
        for i in j + 1..p {
            let mut s = a[(i, j)];
            for l in 0..j {
                s -= a[(i, l)] * a[(j, l)];
            }
            a[(i, j)] = s / root;
        }
    }
    true
}
