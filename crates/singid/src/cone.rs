//! The cone of lost directions reachable at second order at a corank ≥ 2 singularity
//! (THEORY.md §7).
//!
//! With `k` lost directions `U_l = [u_1 … u_k]` (zero singular values, so any rotation of them
//! is an equally valid SVD) and an orthonormal null basis `Q`, the regular rows held, the tool
//! starts along `U_l Q(x)`, `Q(x) = (xᵀ A_1 x, …, xᵀ A_k x)`, `A_i = Qᵀ Θ_sym(u_i) Q`. The
//! image of `Q` is a cone that does not depend on the basis of the lost subspace: it is what
//! is reported, never a verdict per basis vector.

mod separation;

pub(crate) use separation::{Certify, Separate};

use nalgebra::{DMatrix, DVector, DVectorView};

use crate::analysis::symmetric_eigen;

/// Starts of the local searches, and their iterations.
const STARTS: usize = 48;
const ITERATIONS: usize = 400;

/// The ascent's smallest damping, relative to the scale of its system: Newton's step.
const MIN_DAMPING: f64 = 1e-12;

/// Starts of the search for the zeros of `Q` ([`ReachableCone::beside_zeros`]).
const ZERO_STARTS: usize = 8;

/// Cosine over which a direction counts as inside the cone, and under which outside; between
/// the two it is on the boundary (undecided at second order).
const INSIDE_COSINE: f64 = 1.0 - 1e-9;
const OUTSIDE_COSINE: f64 = 1.0 - 1e-5;

/// Distance between two unit null coordinates under which the refinement counts them as one
/// start.
const SAME_POINT: f64 = 1e-6;

/// Whether the unit null coordinates `a` and `b` are one point to the refinement: within
/// [`SAME_POINT`] of each other up to sign (`±x` have one image).
fn same_point(a: &[f64], b: &[f64]) -> bool {
    let (mut minus, mut plus) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        minus += (x - y) * (x - y);
        plus += (x + y) * (x + y);
    }
    minus.min(plus) <= SAME_POINT * SAME_POINT
}

/// `$cone.$method::<K, P>(args)` for the `K` forms of `$cone` on `$p` null coordinates: the
/// instances of constant sizes (2–3 forms on 2–4 coordinates), or the general `<0, 0>`. The
/// one list of the sizes that the ascent and the refinement are compiled for.
macro_rules! by_size {
    ($cone:expr, $p:expr, $method:ident($($arg:expr),*)) => {
        match ($cone.forms.len(), $p) {
            (2, 2) => $cone.$method::<2, 2>($($arg),*),
            (2, 3) => $cone.$method::<2, 3>($($arg),*),
            (3, 3) => $cone.$method::<3, 3>($($arg),*),
            (3, 4) => $cone.$method::<3, 4>($($arg),*),
            _ => $cone.$method::<0, 0>($($arg),*),
        }
    };
}

/// Smallest `|Q(x)|`, relative to the forms' scale ([`ReachableCone::scale`]), of a unit null
/// rate that counts as reaching a direction.
///
/// Where `Q` has a real zero `x₀` on the unit sphere, `Q(x₀ + εt) = 2ε [tᵀA_i x₀]_i + O(ε²)`:
/// the image tends to the rays `±[tᵀA_i x₀]_i` only as `|Q| → 0`, so those rays lie on the
/// cone's boundary although the cosine tends to 1 along them, and a direction at an angle `δ`
/// from one is reached at `|Q(x)| = O(δ)·scale` only. Counted as inside, such a direction asks
/// for a null rate `√(magnitude/|Q|)` so large that the neglected third-order terms dominate
/// the motion (measured: a ray of the paper's robot at θ₃ = π/2, θ₄ = θ₅ = 0, met at
/// `|Q| ≈ 1e-7·scale`, joint rates of 6000 rad/s, the integrated motion against the direction).
/// Under this floor a direction counts as on the boundary: within about 1e-3 rad of such a ray,
/// comparable to the angular band between [`INSIDE_COSINE`] and [`OUTSIDE_COSINE`].
const IMAGE_FLOOR: f64 = 1e-3;

/// `|Q(x)|`, relative to the forms' scale, at or under which an image is rounding: its direction
/// is not the image's, and the ascent does not count it.
const IMAGE_ROUNDING: f64 = 1e-12;

/// The reachable cone of one corank ≥ 2 configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachableCone {
    /// The lost directions `U_l` (m × k), canonical signs: the basis the coordinates of `forms`
    /// refer to.
    pub lost_directions: DMatrix<f64>,
    /// The orthonormal null basis `Q` (n × p) that null rates `x` are coordinates in.
    pub null_basis: DMatrix<f64>,
    /// `A_i = Qᵀ Θ_sym(u_i) Q` (p × p each, k of them).
    pub forms: Vec<DMatrix<f64>>,
    /// The zero tolerance of `A` at this configuration: a cone whose forms all lie under it is
    /// `{0}` to second order.
    pub zero_tolerance: f64,
}

/// The half-space that best contains the cone: computed on request
/// ([`ReachableCone::half_space`]), since it costs eigen-decompositions of p × p matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfSpace {
    /// `max over unit v of λ_min(Σ v_i A_i)`: positive when the cone lies strictly inside the
    /// half-space `{y : axisᵀ y > 0}` (units of `A`).
    pub margin: f64,
    /// The task-space direction `U_l v` of that best `v` (length m).
    pub axis: DVector<f64>,
}

/// Where a requested lost direction stands against the cone.
#[derive(Debug, Clone, PartialEq)]
pub enum ConeReach {
    /// Inside: the null rate `N x` (length n, unit `x`) starts the tool along it, with
    /// `d̈ = cosine·|Q(x)|` along the direction.
    Inside {
        /// The joint rate `Q x` (unit norm).
        null_rate: DVector<f64>,
        /// `|Q(x)|`, the second-order rate along the direction per unit null rate.
        curvature: f64,
    },
    /// Outside: no null rate starts the tool along it; the best reaches this cosine.
    Outside {
        /// Largest cosine between `Q(x)` and the direction.
        best_cosine: f64,
    },
    /// On the boundary within the search's resolution (including the rays that the image
    /// tends to at a zero of `Q`, reached only by null rates whose image is under 1e-3 of
    /// [`ReachableCone::scale`]), or a cone that is `{0}` at second order: not decided.
    Undecided,
}

/// A tiny deterministic generator (SplitMix64) for the searches' starts.
struct Draws(u64);

impl Draws {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn unit(&mut self, len: usize) -> DVector<f64> {
        let mut v = DVector::zeros(len);
        self.unit_into(v.as_mut_slice());
        v
    }

    /// A unit vector of the draws into `out`: uniform in the cube, kept where its norm is in
    /// `(1e-3, 1]`, normalised.
    fn unit_into(&mut self, out: &mut [f64]) {
        loop {
            for o in out.iter_mut() {
                *o = self.next();
            }
            let norm = norm_of(out);
            if norm > 1e-3 && norm <= 1.0 {
                for o in out.iter_mut() {
                    *o /= norm;
                }
                return;
            }
        }
    }
}

impl ReachableCone {
    /// The cone of the forms `forms` (p × p, symmetric) over the lost directions
    /// `lost_directions` and the null basis `null_basis`.
    #[must_use]
    pub fn new(
        lost_directions: DMatrix<f64>,
        null_basis: DMatrix<f64>,
        forms: Vec<DMatrix<f64>>,
        zero_tolerance: f64,
    ) -> Self {
        Self {
            lost_directions,
            null_basis,
            forms,
            zero_tolerance,
        }
    }

    /// The half-space that best contains the cone (THEORY.md §7).
    #[must_use]
    pub fn half_space(&self) -> HalfSpace {
        let (margin, v) = best_margin(&self.forms);
        HalfSpace {
            margin,
            axis: &self.lost_directions * v,
        }
    }

    /// The scale of the forms, `(Σ_i ‖A_i‖_F²)^{1/2}`: unchanged by a rotation of the lost basis
    /// (`A'_j = Σ_i R_ij A_i`) and of the null basis (`A_i ↦ Sᵀ A_i S`), unlike the largest
    /// entry, so that thresholds relative to it do not depend on the SVD's basis.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.forms.iter().map(DMatrix::norm_squared).sum::<f64>().sqrt()
    }

    /// Whether the image `Q(x)` of a unit null rate is large enough for `x` to reach a direction
    /// ([`IMAGE_FLOOR`]).
    fn substantial(&self, image_norm: f64) -> bool {
        image_norm >= IMAGE_FLOOR * self.scale()
    }

    /// Number of lost directions `k`.
    #[must_use]
    pub fn corank(&self) -> usize {
        self.forms.len()
    }

    /// `Q(x)` in lost-basis coordinates (length k) for the null coordinates `x` (length p).
    #[must_use]
    pub fn image(&self, x: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(self.forms.len(), self.forms.iter().map(|a| x.dot(&(a * x))))
    }

    /// Whether the forms vanish to second order (then the cone is `{0}` and nothing is decided).
    #[must_use]
    pub fn is_degenerate(&self) -> bool {
        self.forms.iter().all(|a| a.amax() <= self.zero_tolerance)
    }

    /// Whether the tool can start along the task-space direction `direction` (length m; only
    /// its component in the lost subspace counts) with the regular rows held.
    #[must_use]
    pub fn reach(&self, direction: &DVector<f64>) -> ConeReach {
        let mut work = Search::default();
        match self.reach_in(direction, &mut work) {
            Reach::Inside { curvature } => ConeReach::Inside {
                null_rate: &self.null_basis * work.x(),
                curvature,
            },
            Reach::Outside { best_cosine } => ConeReach::Outside { best_cosine },
            Reach::Undecided => ConeReach::Undecided,
        }
    }

    /// [`ReachableCone::reach`] in the vectors of `work`, which allocate only where they grow
    /// (and where the search looks beside the zeros of `Q`, [`ReachableCone::beside_zeros`]);
    /// inside, the unit null coordinates `x` of the null rate `N x` are in [`Search::x`].
    pub(crate) fn reach_in(&self, direction: &DVector<f64>, work: &mut Search) -> Reach {
        let p = self.null_basis.ncols();
        work.fit(self, p);
        self.lost_directions.tr_mul_to(direction, &mut work.y);
        let norm = work.y.norm();
        if norm == 0.0 || !norm.is_finite() || self.is_degenerate() {
            return Reach::Undecided;
        }
        work.y /= norm;
        let best = self.best_cosine_in(work);
        match best.reaching {
            Some(cosine) if cosine >= INSIDE_COSINE => Reach::Inside {
                curvature: self.image_norm(&work.best, &mut work.image),
            },
            // Against the cosine of every null rate tried, however small its image: a boundary
            // ray reached only as |Q| → 0 is not outside.
            _ if best.cosine < OUTSIDE_COSINE => Reach::Outside {
                best_cosine: best.cosine,
            },
            _ => Reach::Undecided,
        }
    }

    /// [`ReachableCone::reach`], first trying Gauss–Newton from the null coordinates `start`
    /// (length p, for example the previous cycle's), which is cheap where it lands.
    #[must_use]
    pub fn reach_from(&self, direction: &DVector<f64>, start: Option<&DVector<f64>>) -> ConeReach {
        if let Some(x0) = start {
            let mut work = Search::default();
            if let Some(curvature) = self.reach_warm(direction, x0, &mut work) {
                return ConeReach::Inside {
                    null_rate: &self.null_basis * work.x(),
                    curvature,
                };
            }
        }
        self.reach(direction)
    }

    /// The warm start of [`ReachableCone::reach_from`] in the vectors of `work`: Gauss–Newton
    /// toward the lost part of `direction` (length m) from the null coordinates `start`
    /// (length p, not zero). Where it lands on a substantial image along the direction,
    /// `|Q(x)|` (the curvature of [`ConeReach::Inside`]), with the unit `x` in [`Search::x`];
    /// `None` otherwise, which decides nothing.
    pub(crate) fn reach_warm(
        &self,
        direction: &DVector<f64>,
        start: &DVector<f64>,
        work: &mut Search,
    ) -> Option<f64> {
        let (p, size) = (self.null_basis.ncols(), start.norm());
        if start.len() != p || size.is_nan() || size <= 0.0 || self.is_degenerate() {
            return None;
        }
        work.fit(self, p);
        self.lost_directions.tr_mul_to(direction, &mut work.y);
        let norm = work.y.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        work.y /= norm;
        work.x.copy_from_slice(start.as_slice());
        let length = norm_of(&work.x);
        for x in &mut work.x {
            *x /= length;
        }
        if !by_size!(
            self,
            p,
            gauss_newton(work.y.as_slice(), &work.x, &work.forms, &mut work.refine)
        ) {
            return None;
        }
        work.best.copy_from_slice(&work.refine.x[..p]);
        let norm = self.image_norm(&work.best, &mut work.image);
        (self.substantial(norm) && dot(&work.image, work.y.as_slice()) > 0.0).then_some(norm)
    }

    /// The fraction of lost directions (uniform on the unit sphere of the lost subspace) that are
    /// inside the cone, from `samples` deterministic draws.
    #[must_use]
    pub fn coverage(&self, samples: usize) -> f64 {
        if self.is_degenerate() || samples == 0 {
            return 0.0;
        }
        let mut draws = Draws(0x5EED);
        let mut work = Search::default();
        work.fit(self, self.null_basis.ncols());
        let inside = (0..samples)
            .filter(|_| {
                draws.unit_into(work.y.as_mut_slice());
                self.best_cosine_in(&mut work)
                    .reaching
                    .is_some_and(|cosine| cosine >= INSIDE_COSINE)
            })
            .count();
        inside as f64 / samples as f64
    }

    /// The largest cosine between `Q(x)` and the unit lost coordinates `y` over the unit `x`
    /// tried, and the largest over those whose image is substantial ([`IMAGE_FLOOR`]) with its
    /// `x`: Gauss–Newton on `Wᵀ Q(x) = 0` (`W` an orthonormal basis of `y⊥`) on the sphere,
    /// which converges quadratically onto an exact solution, from the points that a damped
    /// Newton ascent of the cosine ([`ReachableCone::ascend`]) reaches from the top eigenvector
    /// of `Σ y_i A_i` and deterministic random starts: once from each point (the ascents of
    /// many starts end on one maximum), and not from a local maximum of the cosine under
    /// [`OUTSIDE_COSINE`], where no solution is near; then, where none of those reached `y` and
    /// `Σ y_i A_i` is not definite, from beside the zeros of `Q`
    /// ([`ReachableCone::beside_zeros`]).
    fn best_cosine_in(&self, work: &mut Search) -> BestCosine {
        let (k, p) = (self.forms.len(), self.null_basis.ncols());
        let Search {
            y,
            eigen,
            eigenvectors,
            x,
            best,
            refined_from,
            image,
            ascent,
            refine,
            forms,
        } = work;
        let y = y.as_slice();
        // Σ y_i A_i and its top eigenvector, the first start.
        eigen.fill(0.0);
        for (a, &w) in self.forms.iter().zip(y) {
            for (c, e) in eigen.iter_mut().zip(a.iter()) {
                *c += e * w;
            }
        }
        crate::eigen::symmetric_eigen_in_place(eigen, eigenvectors, p);
        let eigenvalues = (0..p).map(|i| eigen[i * p + i]);
        let top = eigenvalues
            .clone()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |(t, m), (i, v)| if v > m { (i, v) } else { (t, m) },
            )
            .0;
        let (lowest, highest) = eigenvalues.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        let cosine = |x: &[f64], image: &mut [f64]| {
            let norm = self.image_norm(x, image);
            if norm == 0.0 {
                -1.0
            } else {
                dot(image, y) / norm
            }
        };
        let mut result = BestCosine {
            cosine: -2.0,
            reaching: None,
        };
        let mut draws = Draws(0xC0DE);
        refined_from.clear();
        for start in 0..=STARTS {
            if start == 0 {
                x.copy_from_slice(&eigenvectors[top * p..(top + 1) * p]);
            } else {
                draws.unit_into(x);
            }
            let (mut value, stationary) = self.ascend(y, x, forms, ascent);
            result.cosine = result.cosine.max(value);
            // The ascent may end near a zero of Q (the cosine tends to 1 along a boundary ray),
            // where the image is not substantial; an exact solution from there may be. A local
            // maximum of the cosine under OUTSIDE_COSINE has none near it: the refinement, a
            // local method, is not run from there.
            let mut substantial = self.substantial(self.image_norm(x, image));
            let local_maximum = stationary && value < OUTSIDE_COSINE && substantial;
            // Nor again from a point it already ran from.
            let repeated = refined_from.chunks_exact(p).any(|r| same_point(r, x));
            let refine_here = !(local_maximum || repeated);
            if refine_here {
                refined_from.extend_from_slice(x);
                if by_size!(self, p, gauss_newton(y, x, forms, refine))
                    && self.substantial(self.image_norm(&refine.x[..p], image))
                {
                    let v = cosine(&refine.x[..p], image);
                    result.cosine = result.cosine.max(v);
                    if v > value || !substantial {
                        x.copy_from_slice(&refine.x[..p]);
                        (value, substantial) = (v, true);
                    }
                }
            }
            if substantial && result.reaching.is_none_or(|c| value > c) {
                result.reaching = Some(value);
                best.copy_from_slice(x);
            }
            if result.reaching.is_some_and(|c| c >= 1.0 - 1e-14) {
                break;
            }
        }
        // Where Q has zeros on the sphere (generic when k < p), the images near a zero x₀ fan
        // out over every direction at small |Q|, and the directions reached there only just
        // above the floor lie in a narrow region that the ascents seldom enter: Gauss–Newton
        // toward y from points beside each zero.
        // (None where Σ y_i A_i is definite: then yᵀQ(x) keeps its sign and Q has no zero.)
        let definite = lowest > 0.0 || highest < 0.0;
        if k < p && !definite && result.reaching.is_none_or(|c| c < INSIDE_COSINE) {
            for start in self.beside_zeros(&DVector::from_column_slice(y)) {
                if !by_size!(self, p, gauss_newton(y, start.as_slice(), forms, refine)) {
                    continue;
                }
                if self.substantial(self.image_norm(&refine.x[..p], image)) {
                    let v = cosine(&refine.x[..p], image);
                    result.cosine = result.cosine.max(v);
                    if result.reaching.is_none_or(|c| v > c) {
                        result.reaching = Some(v);
                        best.copy_from_slice(&refine.x[..p]);
                    }
                }
            }
        }
        result
    }

    /// `|Q(x)|` for the null coordinates `x` (length p), `Q(x)` written into `image` (length k).
    fn image_norm(&self, x: &[f64], image: &mut [f64]) -> f64 {
        for (o, a) in image.iter_mut().zip(&self.forms) {
            *o = quadratic(a.as_slice(), x);
        }
        norm_of(image)
    }

    /// Unit null coordinates beside the zeros of `Q` on the unit sphere, toward the unit lost
    /// coordinates `y`: the zeros `x₀` that Gauss–Newton on `Q(x) = 0` (minimum-norm steps in the
    /// sphere's tangent space, given up where `|Q|` stops falling by a tenth a step) reaches from
    /// [`ZERO_STARTS`] deterministic starts, where there are fewer forms than null coordinates
    /// (otherwise none are looked for), and from each the points `x₀ + ε t` (normalised), `t`
    /// the minimum-norm tangent solution of `D t = y` (`D = 2[A_i x₀]ᵀ` on the tangent space, so
    /// that `Q(x₀ + ε t) = ε y + O(ε²)`), with `ε` 2, 8 and 32 times the floor [`IMAGE_FLOOR`] of
    /// the forms' scale.
    #[inline(never)]
    fn beside_zeros(&self, y: &DVector<f64>) -> Vec<DVector<f64>> {
        let (k, p) = (self.forms.len(), self.null_basis.ncols());
        if k >= p {
            return Vec::new();
        }
        let scale = self.scale();
        // D on the tangent space at x: rows 2 (A_i x)ᵀ, projected.
        let tangent_jacobian = |x: &DVector<f64>| {
            let projector = DMatrix::identity(p, p) - x * x.transpose();
            let mut d = DMatrix::zeros(k, p);
            for (i, a) in self.forms.iter().enumerate() {
                d.row_mut(i).tr_copy_from(&((a * x) * 2.0));
            }
            d * projector
        };
        let mut draws = Draws(0x2E20);
        let mut zeros: Vec<DVector<f64>> = Vec::new();
        for _ in 0..ZERO_STARTS {
            let mut x = draws.unit(p);
            let mut previous = f64::INFINITY;
            for _ in 0..30 {
                let image = self.image(&x);
                let size = image.norm();
                // Where Q has no zero nearby the steps stall on a minimum of |Q|.
                if size > 0.9 * previous {
                    break;
                }
                previous = size;
                if size <= 1e-13 * scale {
                    if !zeros.iter().any(|z| same_point(z.as_slice(), x.as_slice())) {
                        zeros.push(x);
                    }
                    break;
                }
                let Ok(step) = tangent_jacobian(&x).svd(true, true).solve(&image, 0.0) else {
                    break;
                };
                x = (&x - step).normalize();
                if !x.iter().all(|v| v.is_finite()) {
                    break;
                }
            }
        }
        let mut beside = Vec::new();
        for x0 in zeros {
            let Ok(t) = tangent_jacobian(&x0).svd(true, true).solve(y, 0.0) else {
                continue;
            };
            let length = t.norm();
            if !(length > 0.0 && length.is_finite()) {
                continue;
            }
            for times in [2.0, 8.0, 32.0] {
                // |Q(x₀ + ε t)| ≈ ε |y| = ε: ε = times · floor.
                let epsilon = times * IMAGE_FLOOR * scale;
                beside.push((&x0 + &t * epsilon).normalize());
            }
        }
        beside
    }

    /// The largest cosine between `Q(x)` and the unit lost coordinates `y` near the unit start
    /// `x` on the unit sphere: Newton's method on `f(x) = yᵀQ(x)/|Q(x)|` (homogeneous of degree
    /// 0, so its gradient lies in the sphere's tangent space and its Hessian there is the
    /// projected Euclidean one): each iteration tries Newton's step (`μ` at [`MIN_DAMPING`]),
    /// then damps toward a gradient step (`(μ I − H) δ = ∇f`, `μ` kept between iterations) until
    /// a step raises `f`, at most [`ITERATIONS`] iterations. The point reached is left in `x`;
    /// returns its cosine and whether the ascent stopped at a stationary point (the gradient,
    /// or the step's predicted gain, at rounding) rather than at a step that failed to raise
    /// the cosine or at its iteration limit.
    fn ascend(&self, y: &[f64], x: &mut [f64], forms: &[f64], work: &mut Ascent) -> (f64, bool) {
        let p = x.len();
        by_size!(self, p, ascend_of(y, x, forms, work))
    }

    /// [`ReachableCone::ascend`] for `K` forms on `P` null coordinates, or any sizes where
    /// `K = 0`, on the forms `forms` (column-major p × p each, one after the other): the same
    /// operations with lengths the compiler knows.
    #[inline]
    fn ascend_of<const K: usize, const P: usize>(
        &self,
        y: &[f64],
        x: &mut [f64],
        forms: &[f64],
        work: &mut Ascent,
    ) -> (f64, bool) {
        let (k, p) = if K == 0 {
            (self.forms.len(), x.len())
        } else {
            (K, P)
        };
        let (forms, y) = (&forms[..k * p * p], &y[..k]);
        // The vectors at their lengths, which are constants in the sized instances.
        let Ascent {
            image,
            products,
            combined,
            grad_a,
            grad_b,
            grad,
            normal,
            factor,
            rhs,
            delta,
            trial,
        } = work;
        let (image, products, combined) = (&mut image[..k], &mut products[..k * p], &mut combined[..p * p]);
        let (grad_a, grad_b, grad) = (&mut grad_a[..p], &mut grad_b[..p], &mut grad[..p]);
        let (normal, factor, rhs) = (&mut normal[..p * p], &mut factor[..p * p], &mut rhs[..p]);
        let (delta, trial) = (&mut delta[..p], &mut trial[..p]);
        let xs = &mut x[..p];
        // Images at the rounding level of the forms point anywhere: they do not count.
        let floor = IMAGE_ROUNDING * self.scale();
        let mut value = cosine_of(forms, p, xs, y, floor, image);
        // C = Σ y_i A_i, the Hessian of yᵀQ(x) over 2.
        combined.fill(0.0);
        for (a, &yi) in forms.chunks_exact(p * p).zip(y) {
            for (c, e) in combined.iter_mut().zip(a) {
                *c += yi * e;
            }
        }
        let mut damping = 1e-3;
        let mut stationary = false;
        for _ in 0..ITERATIONS {
            // Q_i = xᵀA_i x and A_i x.
            for (i, a) in forms.chunks_exact(p * p).enumerate() {
                form_times(a, xs, &mut products[i * p..(i + 1) * p]);
                image[i] = dot(&products[i * p..(i + 1) * p], xs);
            }
            let b = dot(image, image);
            if !(b > 0.0 && b.is_finite()) {
                break;
            }
            let s = b.sqrt();
            let num = dot(image, y);
            // ∇a = 2 C x, ∇b = 4 Σ Q_i A_i x.
            form_times_slice(combined, xs, grad_a);
            for g in grad_a.iter_mut() {
                *g *= 2.0;
            }
            grad_b.fill(0.0);
            for i in 0..k {
                for j in 0..p {
                    grad_b[j] += 4.0 * image[i] * products[i * p + j];
                }
            }
            // ∇f = ∇a/s − a ∇b/(2 s³); H = ∇²f, with ∇²a = 2C, ∇²b = Σ 8 (A_i x)(A_i x)ᵀ + 4 Q_i A_i.
            let s3 = s * b;
            for j in 0..p {
                grad[j] = grad_a[j] / s - num * grad_b[j] / (2.0 * s3);
            }
            for r in 0..p {
                for c in 0..p {
                    let mut hb = 0.0;
                    for (i, a) in forms.chunks_exact(p * p).enumerate() {
                        let (vr, vc) = (products[i * p + r], products[i * p + c]);
                        hb += 8.0 * vr * vc + 4.0 * image[i] * a[c * p + r];
                    }
                    let h = 2.0 * combined[c * p + r] / s
                        - (grad_a[r] * grad_b[c] + grad_b[r] * grad_a[c]) / (2.0 * s3)
                        - num * hb / (2.0 * s3)
                        + 3.0 * num * grad_b[r] * grad_b[c] / (4.0 * s3 * b);
                    // The system's matrix is −H, projected below.
                    normal[r * p + c] = -h;
                }
            }
            // Project onto the tangent space: P (−H) P and P ∇f, P = I − x xᵀ.
            project(normal, xs, p, rhs);
            let along = dot(grad, xs);
            for (g, xi) in grad.iter_mut().zip(xs.iter()) {
                *g -= along * xi;
            }
            if norm_of(grad) < 1e-15 {
                stationary = true;
                break;
            }
            let scale = (0..p)
                .map(|a| normal[a * p + a].abs())
                .sum::<f64>()
                .max(norm_of(grad))
                / p as f64;
            if !(scale > 0.0 && scale.is_finite()) {
                break;
            }
            let mut improved = false;
            let mut converged = false;
            // Newton's step first (the damping at its floor), which converges fastest where −H
            // is definite on the tangent space; where its factorisation fails or the step does
            // not raise f, the damped steps, the damping kept between iterations.
            for attempt in 0..=16 {
                let newton = attempt == 0;
                let lambda = if newton { MIN_DAMPING } else { damping };
                if !solve_damped(normal, grad, lambda * scale, p, factor, delta) {
                    if !newton {
                        damping = (damping * 4.0).max(1e-6);
                    }
                    continue;
                }
                // The step's predicted gain under the rounding of f: converged.
                if dot(grad, delta) <= 4.0 * f64::EPSILON {
                    converged = true;
                    break;
                }
                for ((t, xi), d) in trial.iter_mut().zip(xs.iter()).zip(delta.iter()) {
                    *t = xi + d;
                }
                let length = norm_of(trial);
                for t in trial.iter_mut() {
                    *t /= length;
                }
                let v = cosine_of(forms, p, trial, y, floor, image);
                if v > value {
                    let gain = v - value;
                    xs.copy_from_slice(trial);
                    value = v;
                    if !newton {
                        damping = (damping / 3.0).max(MIN_DAMPING);
                    }
                    improved = gain > 1e-16;
                    break;
                }
                if !newton {
                    damping = (damping * 4.0).max(1e-6);
                }
            }
            if converged || !improved || value >= 1.0 - 1e-15 {
                stationary = converged;
                break;
            }
        }
        (value, stationary)
    }

    /// The forms column-major, p × p each, one after the other.
    #[cfg(test)]
    fn flat_forms(&self) -> Vec<f64> {
        self.forms.iter().flat_map(|a| a.iter().copied()).collect()
    }

    /// Gauss–Newton from the unit `start` on `Wᵀ Q(x) = 0`, `|x| = 1` (`W` an orthonormal
    /// basis of `y⊥`; minimum-norm steps in the sphere's tangent space) on the forms `forms`
    /// (column-major, one after the other), in the vectors of `work`, for `K` forms on `P` null
    /// coordinates, or any sizes where `K = 0` (the same operations; [`by_size`] picks the
    /// instance): whether it converged, the unit `x` then in `work.x`.
    #[inline]
    fn gauss_newton<const K: usize, const P: usize>(
        &self,
        y: &[f64],
        start: &[f64],
        forms: &[f64],
        work: &mut Refine,
    ) -> bool {
        let (k, p) = if K == 0 {
            (self.forms.len(), start.len())
        } else {
            (K, P)
        };
        let w = k.saturating_sub(1);
        work.orthogonal_complement(&y[..k]);
        let Refine {
            scale,
            frame,
            x,
            image,
            products,
            residual,
            jacobian,
            normal,
            solution,
        } = work;
        let (forms, frame, x, image) = (&forms[..k * p * p], &frame[..k * w], &mut x[..p], &mut image[..k]);
        let (products, residual) = (&mut products[..k * p], &mut residual[..w]);
        let (jacobian, normal, solution) = (&mut jacobian[..w * p], &mut normal[..w * w], &mut solution[..w]);
        x.copy_from_slice(&start[..p]);
        for _ in 0..60 {
            // A_i x and Q_i(x) = xᵀ A_i x.
            for i in 0..k {
                let a = &forms[i * p * p..(i + 1) * p * p];
                let mut q = 0.0;
                for r in 0..p {
                    let mut s = 0.0;
                    for c in 0..p {
                        s += a[c * p + r] * x[c];
                    }
                    products[i * p + r] = s;
                    q += s * x[r];
                }
                image[i] = q;
            }
            // f = Wᵀ Q(x).
            for j in 0..w {
                residual[j] = (0..k).map(|i| frame[j * k + i] * image[i]).sum();
            }
            if residual.iter().fold(0.0_f64, |m, f| m.max(f.abs())) <= 1e-14 * *scale {
                return true;
            }
            // D = Wᵀ · 2[A_i x]ᵀ · (I − x xᵀ); since [A_i x]ᵀ x = Q(x), the projection
            // subtracts 2 f xᵀ.
            for c in 0..p {
                for j in 0..w {
                    let g: f64 = (0..k).map(|i| frame[j * k + i] * products[i * p + c]).sum();
                    jacobian[c * w + j] = 2.0 * (g - residual[j] * x[c]);
                }
            }
            // (D Dᵀ) z = f, then the step Dᵀ z.
            for r in 0..w {
                for c in 0..w {
                    normal[r * w + c] = (0..p).map(|l| jacobian[l * w + r] * jacobian[l * w + c]).sum();
                }
            }
            if !solve_pivoted(normal, residual, w, solution) {
                return false;
            }
            let mut length = 0.0;
            for c in 0..p {
                let step: f64 = (0..w).map(|j| jacobian[c * w + j] * solution[j]).sum();
                x[c] -= step;
                length += x[c] * x[c];
            }
            let length = length.sqrt();
            for xc in x.iter_mut() {
                *xc /= length;
            }
            if !x.iter().all(|v| v.is_finite()) {
                return false;
            }
        }
        false
    }
}

/// The vectors of [`ReachableCone::gauss_newton`] for k forms on p null coordinates.
#[derive(Debug, Clone, Default)]
struct Refine {
    /// The largest magnitude of an entry of the forms: the residual's scale.
    scale: f64,
    /// `W`: an orthonormal basis of `y⊥` (k × (k − 1), column-major).
    frame: Vec<f64>,
    /// The iterate (length p).
    x: Vec<f64>,
    /// `Q(x)` (length k).
    image: Vec<f64>,
    /// `A_i x`, k of length p.
    products: Vec<f64>,
    /// `Wᵀ Q(x)` (length k − 1).
    residual: Vec<f64>,
    /// The tangent Jacobian `D` of `Wᵀ Q` ((k − 1) × p, column-major).
    jacobian: Vec<f64>,
    /// `D Dᵀ` ((k − 1) × (k − 1)), then its elimination.
    normal: Vec<f64>,
    /// `(D Dᵀ)⁻¹ Wᵀ Q(x)` (length k − 1).
    solution: Vec<f64>,
}

impl Refine {
    /// The vectors for the forms of `cone` on p null coordinates.
    #[cfg(test)]
    fn new(cone: &ReachableCone, p: usize) -> Self {
        let mut refine = Self::default();
        refine.fit(cone, p);
        refine
    }

    /// Sizes the vectors for the forms of `cone` on p null coordinates (allocating only where
    /// they grow) and takes the forms' scale.
    fn fit(&mut self, cone: &ReachableCone, p: usize) {
        self.size(cone.forms.len(), p);
        self.scale = cone.forms.iter().map(DMatrix::amax).fold(0.0, f64::max);
    }

    /// Sizes the vectors for k forms on p null coordinates.
    fn size(&mut self, k: usize, p: usize) {
        let w = k.saturating_sub(1);
        for (v, len) in [
            (&mut self.frame, k * w),
            (&mut self.x, p),
            (&mut self.image, k),
            (&mut self.products, k * p),
            (&mut self.residual, w),
            (&mut self.jacobian, w * p),
            (&mut self.normal, w * w),
            (&mut self.solution, w),
        ] {
            v.resize(len, 0.0);
        }
    }

    /// `W`: columns 2 … k of the Householder reflection `I − 2 h hᵀ/(hᵀh)`, `h = y + sign(y₁) e₁`,
    /// which maps `e₁` to `−sign(y₁) y`; its other columns are orthonormal and orthogonal to the
    /// unit `y` (length k).
    fn orthogonal_complement(&mut self, y: &[f64]) {
        let k = y.len();
        let sign = if y[0] < 0.0 { -1.0 } else { 1.0 };
        let h0 = y[0] + sign;
        let hh = h0 * h0 + y[1..].iter().map(|v| v * v).sum::<f64>();
        let h = |i: usize| if i == 0 { h0 } else { y[i] };
        for j in 1..k {
            for i in 0..k {
                let identity = if i == j { 1.0 } else { 0.0 };
                self.frame[(j - 1) * k + i] = identity - 2.0 * h(i) * h(j) / hh;
            }
        }
    }
}

/// Solves `a z = b` (`a` w × w row-major, overwritten) by Gaussian elimination with partial
/// pivoting into `z`; `false` where a pivot is zero or a result not finite. Inlined into each
/// size of [`ReachableCone::gauss_newton`], whose `w` is then a constant (an outlined call took a
/// fifth of a corank-3 search).
#[allow(clippy::inline_always)]
#[inline(always)]
fn solve_pivoted(a: &mut [f64], b: &[f64], w: usize, z: &mut [f64]) -> bool {
    z[..w].copy_from_slice(&b[..w]);
    for col in 0..w {
        let pivot = (col..w)
            .max_by(|&r, &s| a[r * w + col].abs().total_cmp(&a[s * w + col].abs()))
            .unwrap_or(col);
        if a[pivot * w + col] == 0.0 {
            return false;
        }
        if pivot != col {
            for c in 0..w {
                a.swap(pivot * w + c, col * w + c);
            }
            z.swap(pivot, col);
        }
        for r in col + 1..w {
            let factor = a[r * w + col] / a[col * w + col];
            for c in col..w {
                a[r * w + c] -= factor * a[col * w + c];
            }
            z[r] -= factor * z[col];
        }
    }
    for col in (0..w).rev() {
        let s: f64 = z[col] - (col + 1..w).map(|c| a[col * w + c] * z[c]).sum::<f64>();
        z[col] = s / a[col * w + col];
    }
    z[..w].iter().all(|v| v.is_finite())
}

/// The vectors of [`ReachableCone::ascend`].
#[derive(Debug, Clone, Default)]
struct Ascent {
    /// `Q(x)` (length k).
    image: Vec<f64>,
    /// `A_i x`, k of length p.
    products: Vec<f64>,
    /// `C = Σ y_i A_i` (p × p, column-major).
    combined: Vec<f64>,
    grad_a: Vec<f64>,
    grad_b: Vec<f64>,
    grad: Vec<f64>,
    /// `−∇²f`, projected (p × p).
    normal: Vec<f64>,
    factor: Vec<f64>,
    rhs: Vec<f64>,
    delta: Vec<f64>,
    trial: Vec<f64>,
}

impl Ascent {
    /// The vectors for k forms on p null coordinates.
    #[cfg(test)]
    fn new(k: usize, p: usize) -> Self {
        let mut ascent = Self::default();
        ascent.size(k, p);
        ascent
    }

    /// Sizes the vectors for k forms on p null coordinates (allocating only where they grow).
    fn size(&mut self, k: usize, p: usize) {
        for (v, len) in [
            (&mut self.image, k),
            (&mut self.products, k * p),
            (&mut self.combined, p * p),
            (&mut self.grad_a, p),
            (&mut self.grad_b, p),
            (&mut self.grad, p),
            (&mut self.normal, p * p),
            (&mut self.factor, p * p),
            (&mut self.rhs, p),
            (&mut self.delta, p),
            (&mut self.trial, p),
        ] {
            v.resize(len, 0.0);
        }
    }
}

/// `M ← P M P` for the symmetric p × p `m` and `P = I − x xᵀ` (`x` unit); `scratch` length p.
/// Inlined into each size of [`ReachableCone::ascend_of`], whose `p` is then a constant.
#[allow(clippy::inline_always)]
#[inline(always)]
fn project(m: &mut [f64], x: &[f64], p: usize, scratch: &mut [f64]) {
    // M x, then M − (M x) xᵀ − x (M x)ᵀ + (xᵀM x) x xᵀ.
    for r in 0..p {
        scratch[r] = (0..p).map(|c| m[r * p + c] * x[c]).sum();
    }
    let xmx = dot(x, &scratch[..p]);
    for r in 0..p {
        for c in 0..p {
            m[r * p + c] += -scratch[r] * x[c] - x[r] * scratch[c] + xmx * x[r] * x[c];
        }
    }
}

/// `A x` into `out` for the column-major p × p `a` and `x` (length p).
fn form_times_slice(a: &[f64], x: &[f64], out: &mut [f64]) {
    let p = x.len();
    for (r, o) in out.iter_mut().enumerate() {
        *o = (0..p).map(|j| a[j * p + r] * x[j]).sum();
    }
}

/// Solves `(N + λ I) δ = b` (`N` p × p symmetric positive semidefinite, row-major) by Cholesky
/// into `delta`, `factor` scratch; `false` where a pivot is not positive. Inlined into each
/// size of [`ReachableCone::ascend_of`], whose `p` is then a constant.
#[allow(clippy::inline_always)]
#[inline(always)]
fn solve_damped(
    normal: &[f64],
    b: &[f64],
    lambda: f64,
    p: usize,
    factor: &mut [f64],
    delta: &mut [f64],
) -> bool {
    for i in 0..p {
        for j in 0..=i {
            let mut s = normal[i * p + j] + if i == j { lambda } else { 0.0 };
            for l in 0..j {
                s -= factor[i * p + l] * factor[j * p + l];
            }
            if i == j {
                // A pivot that is not positive (or NaN).
                if s.is_nan() || s <= 0.0 {
                    return false;
                }
                factor[i * p + i] = s.sqrt();
            } else {
                factor[i * p + j] = s / factor[j * p + j];
            }
        }
    }
    for i in 0..p {
        let s: f64 = b[i] - (0..i).map(|l| factor[i * p + l] * delta[l]).sum::<f64>();
        delta[i] = s / factor[i * p + i];
    }
    for i in (0..p).rev() {
        let s: f64 = delta[i] - (i + 1..p).map(|l| factor[l * p + i] * delta[l]).sum::<f64>();
        delta[i] = s / factor[i * p + i];
    }
    delta.iter().all(|d| d.is_finite())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm_of(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `A x` into `out` for the column-major p × p `a` and `x` (length p), summed over the columns
/// in order.
#[inline]
fn form_times(a: &[f64], x: &[f64], out: &mut [f64]) {
    let p = x.len();
    for (r, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            s += a[j * p + r] * xj;
        }
        *o = s;
    }
}

/// `xᵀ A x` for the column-major p × p `a` and `x` (length p).
#[inline]
fn quadratic(a: &[f64], x: &[f64]) -> f64 {
    let p = x.len();
    let mut total = 0.0;
    for (r, xr) in x.iter().enumerate() {
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            s += a[j * p + r] * xj;
        }
        total += xr * s;
    }
    total
}

/// The cosine between `Q(x)` and the unit `y` for the forms `forms` (column-major p × p each,
/// one after the other), −1 where `|Q(x)| ≤ floor`; `image` is scratch (length k).
#[inline]
fn cosine_of(forms: &[f64], p: usize, x: &[f64], y: &[f64], floor: f64, image: &mut [f64]) -> f64 {
    for (o, a) in image.iter_mut().zip(forms.chunks_exact(p * p)) {
        *o = quadratic(a, x);
    }
    let norm = norm_of(image);
    if norm <= floor {
        -1.0
    } else {
        dot(image, y) / norm
    }
}

/// What [`ReachableCone::best_cosine_in`] finds.
struct BestCosine {
    /// The largest cosine between `Q(x)` and the direction over the unit `x` tried.
    cosine: f64,
    /// The largest over the `x` with a substantial image (that `x` in [`Search::best`]).
    reaching: Option<f64>,
}

/// [`ConeReach`] with the null coordinates of an inside verdict left in the search's vectors
/// ([`Search::x`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Reach {
    /// Inside: `|Q(x)|` at the unit `x` that reaches the direction.
    Inside { curvature: f64 },
    /// Outside, with the best cosine.
    Outside { best_cosine: f64 },
    /// Not decided.
    Undecided,
}

/// The vectors of a search of the cone ([`ReachableCone::reach_in`]) for k forms on p null
/// coordinates, kept between searches: a cone of the same sizes reuses them.
#[derive(Debug, Clone)]
pub(crate) struct Search {
    /// The unit lost coordinates `y` of the direction (length k).
    y: DVector<f64>,
    /// `Σ y_i A_i`, then diagonalised (p × p, column-major).
    eigen: Vec<f64>,
    /// Its eigenvectors (p × p, column-major).
    eigenvectors: Vec<f64>,
    /// The current point (length p).
    x: Vec<f64>,
    /// The best reaching point (length p).
    best: Vec<f64>,
    /// The points refined from, one after the other (length p each).
    refined_from: Vec<f64>,
    /// `Q(x)` (length k).
    image: Vec<f64>,
    ascent: Ascent,
    refine: Refine,
    /// The forms column-major, one after the other ([`ReachableCone::flat_forms`]).
    forms: Vec<f64>,
}

impl Default for Search {
    fn default() -> Self {
        Self {
            y: DVector::zeros(0),
            eigen: Vec::new(),
            eigenvectors: Vec::new(),
            x: Vec::new(),
            best: Vec::new(),
            refined_from: Vec::new(),
            image: Vec::new(),
            ascent: Ascent::default(),
            refine: Refine::default(),
            forms: Vec::new(),
        }
    }
}

impl Search {
    /// The vectors for k forms on p null coordinates, allocated now.
    pub(crate) fn sized(k: usize, p: usize) -> Self {
        let mut work = Self::default();
        work.size(k, p);
        work.forms.reserve_exact(k * p * p);
        work
    }

    /// The unit null coordinates of the last inside verdict (length p).
    pub(crate) fn x(&self) -> DVectorView<'_, f64> {
        DVectorView::from_slice(&self.best, self.best.len())
    }

    /// Sizes the vectors for the forms of `cone` on p null coordinates and copies the forms.
    fn fit(&mut self, cone: &ReachableCone, p: usize) {
        self.refine.fit(cone, p);
        self.forms.clear();
        for a in &cone.forms {
            self.forms.extend_from_slice(a.as_slice());
        }
        self.size(cone.forms.len(), p);
    }

    /// Sizes the vectors for k forms on p null coordinates.
    fn size(&mut self, k: usize, p: usize) {
        self.refine.size(k, p);
        self.ascent.size(k, p);
        if self.y.len() != k {
            self.y = DVector::zeros(k);
        }
        for (v, len) in [
            (&mut self.eigen, p * p),
            (&mut self.eigenvectors, p * p),
            (&mut self.x, p),
            (&mut self.best, p),
            (&mut self.image, k),
        ] {
            v.resize(len, 0.0);
        }
        self.refined_from.clear();
        self.refined_from.reserve((STARTS + 1) * p);
    }
}

/// `max over unit v of λ_min(Σ v_i A_i)` and the `v` reaching it, by projected supergradient
/// ascent (`λ_min` of a linear matrix function is concave; its supergradient at `v` is `Q(x)`
/// for the eigenvector `x` of `λ_min`), from the unit vectors and deterministic starts.
fn best_margin(forms: &[DMatrix<f64>]) -> (f64, DVector<f64>) {
    let k = forms.len();
    let p = forms.first().map_or(0, DMatrix::nrows);
    let lambda_min = |v: &DVector<f64>| -> (f64, DVector<f64>) {
        let combined = forms
            .iter()
            .zip(v.iter())
            .fold(DMatrix::zeros(p, p), |acc, (a, &w)| acc + a * w);
        let eig = symmetric_eigen(&combined);
        let i = eig.eigenvalues.imin();
        (eig.eigenvalues[i], eig.eigenvectors.column(i).into_owned())
    };
    let mut draws = Draws(0xA11CE);
    let mut starts: Vec<DVector<f64>> = (0..k)
        .flat_map(|i| {
            let e = DVector::from_fn(k, |j, _| if i == j { 1.0 } else { 0.0 });
            [e.clone(), -e]
        })
        .collect();
    starts.extend((0..16).map(|_| draws.unit(k)));
    let scale = forms
        .iter()
        .map(DMatrix::amax)
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut best = (f64::NEG_INFINITY, DVector::zeros(k));
    for start in starts {
        let mut v = start;
        for t in 0..ITERATIONS {
            let (value, x) = lambda_min(&v);
            if value > best.0 {
                best = (value, v.clone());
            }
            let g = DVector::from_iterator(k, forms.iter().map(|a| x.dot(&(a * &x))));
            let step = 0.5 / scale / (1.0 + t as f64).sqrt();
            v = (&v + g * step).normalize();
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cone(forms: Vec<DMatrix<f64>>) -> ReachableCone {
        let k = forms.len();
        let p = forms[0].nrows();
        ReachableCone::new(DMatrix::identity(k, k), DMatrix::identity(p, p), forms, 1e-12)
    }

    /// Two forms on R²: Q(x) = (x₁² − x₂², 2x₁x₂) covers the whole plane.
    #[test]
    fn the_squaring_map_covers_the_plane() {
        let c = cone(vec![
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
        ]);
        assert!(c.half_space().margin < 0.0);
        for angle in [0.1, 1.7, 3.0, 4.4, 6.0] {
            let y = DVector::from_vec(vec![f64::cos(angle), f64::sin(angle)]);
            assert!(matches!(c.reach(&y), ConeReach::Inside { .. }), "angle {angle}");
        }
        assert!((c.coverage(64) - 1.0).abs() < 1e-12);
    }

    /// The instances with constant sizes of the ascent and of Gauss–Newton do what the general
    /// one does, bit for bit, and Gauss–Newton's solutions are exact: `Q(x)` along `±y`.
    #[test]
    fn size_instances_equal_the_general_search() {
        let mut draws = Draws(0x5151);
        for (k, p) in [(2, 2), (2, 3), (3, 3), (3, 4)] {
            let forms = (0..k)
                .map(|_| {
                    let m = DMatrix::from_fn(p, p, |_, _| draws.next());
                    (&m + m.transpose()) * 0.5
                })
                .collect();
            let c = cone(forms);
            let flat = c.flat_forms();
            let mut solved = 0;
            for _ in 0..20 {
                let (y, start) = (draws.unit(k), draws.unit(p));
                let ascent = || Ascent::new(k, p);
                let (mut x_instance, mut x_general) = (start.clone(), start.clone());
                let (instance, general) = (
                    c.ascend(y.as_slice(), x_instance.as_mut_slice(), &flat, &mut ascent()),
                    c.ascend_of::<0, 0>(y.as_slice(), x_general.as_mut_slice(), &flat, &mut ascent()),
                );
                assert_eq!(instance.0.to_bits(), general.0.to_bits(), "ascent, k {k}, p {p}");
                assert_eq!(x_instance, x_general, "ascent, k {k}, p {p}");
                assert_eq!(instance.1, general.1, "ascent, k {k}, p {p}");
                let solve = |sized: bool| {
                    let mut work = Refine::new(&c, p);
                    let converged = if sized {
                        by_size!(
                            c,
                            p,
                            gauss_newton(y.as_slice(), start.as_slice(), &flat, &mut work)
                        )
                    } else {
                        c.gauss_newton::<0, 0>(y.as_slice(), start.as_slice(), &flat, &mut work)
                    };
                    converged.then(|| DVector::from_column_slice(&work.x[..p]))
                };
                let instance = solve(true);
                assert_eq!(instance, solve(false), "Gauss-Newton, k {k}, p {p}");
                if let Some(x) = instance {
                    solved += 1;
                    let image = c.image(&x);
                    let along = image.dot(&y);
                    assert!((x.norm() - 1.0).abs() < 1e-14);
                    assert!(
                        (&image - &y * along).amax() <= 1e-13,
                        "k {k}, p {p}: {image} against {y}"
                    );
                }
            }
            assert!(solved > 0, "k {k}, p {p}: Gauss-Newton never converged");
        }
    }

    /// Q(x) = (x₁², x₂²) covers the closed first quadrant: a quarter of the directions.
    #[test]
    fn two_squares_cover_a_quadrant() {
        let c = cone(vec![
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
            DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]),
        ]);
        assert!(c.half_space().margin > 0.0);
        let inside = DVector::from_vec(vec![0.6, 0.8]);
        let outside = DVector::from_vec(vec![-0.6, 0.8]);
        assert!(matches!(c.reach(&inside), ConeReach::Inside { .. }));
        assert!(matches!(c.reach(&outside), ConeReach::Outside { .. }));
        assert!((c.coverage(400) - 0.25).abs() < 0.06, "{}", c.coverage(400));
    }
}
