//! The per-configuration classification loop for chains of `N ≤ 7` joints.
//!
//! It follows [`Robot::analyze`](crate::Robot::analyze) step by step on stack arrays, with two shortcuts that keep it
//! exact where it answers and hand the configuration to `analyze` where it could not be:
//!
//! - Screening: the smallest eigenvalue of `G = J Jᵀ` gives `σ_min`. Where
//!   `σ_min ≥ 1e-3 σ_1` the Gram matrix's rounding error (`ε σ_1² / σ_min`) is at most
//!   `2.2e-13 σ_1`, so this `σ_min` decides regular and near-singular configurations and nothing
//!   else is computed. A configuration above the near-singular threshold taken at an upper
//!   bound of `σ_1` (Gershgorin's, of the tridiagonal form) is regular before `σ_1` itself is
//!   computed; the thresholds grow with `σ_1`, so the bound can only be more cautious.
//! - Singular side: `u` comes from inverse iteration on the screen's tridiagonal form of `G`,
//!   turned back by its Householder reflectors; `σ_min = ‖uᵀJ‖`, which is accurate
//!   to `ε σ_1²/σ_2` whatever σ_min is; `K` is J in a Householder basis of `u⊥`, which has the
//!   same null space as the SVD's `U_rᵀ J`. `A_unit` is `Θ_sym` on an orthonormal basis of that
//!   null space (a QR of `Kᵀ`): its eigenvalues, the class and the feasible direction do not
//!   depend on the partition, so none is chosen.
//!
//! - `A = 0` (a line of null space): `κ = T₀ + 3cᵀw₀` decides a cusp; where it vanishes too, the
//!   fibre of the held rows is traced on stack arrays (`batch::self_motion`, the code
//!   `analyze` runs for these chains) to tell a self-motion from a degenerate point.
//!
//! Whatever lies within a relative `1e-6` of a decision threshold, or within the rounding error
//! of the inverse iteration (`ε σ_1²/σ_2` for `σ_min`, `ε (σ_1/σ_2)²` times the Hessian scale
//! for `A`, `c` and `T₀`, each with a factor of ten), corank ≥ 2 (or `σ_2` under
//! `1e-3 σ_1`), a third-order decision in a null space of two or more dimensions (where the
//! kernel directions of `A` depend on the basis or on `A`'s eigenvalue gaps), a forced
//! partition, Gram matrices whose trace underflows, and Jacobians with an entry above a third of
//! [`MAX_MAGNITUDE`] (where the Hessian, at most three times larger, could exceed what `analyze`
//! takes) go to `analyze` (the *fallback*), so classes and errors agree with it exactly.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::SMatrix;

use super::chain::FixedChain;
use super::lanes::{self, LaneDiag, LaneMat, Level, LANES};
use super::self_motion::FibreProblem;
use super::small::{self, back_transform, jacobi_eigen, row_volume, Extremes, Mat, MAX, ZERO};
use super::theta::{theta_and_scale, Twists};
use super::{ConfigResult, Measures};
use crate::analysis::{condition_number, rounding_level, Tolerances};
use crate::classification::{beyond, definiteness, ClassCode, Definiteness};
use crate::directional;
use crate::fibre::FibreVerdict;
use crate::second_order::{kappa_tolerance, MAX_MAGNITUDE};
use crate::svd::canonical_sign;

/// Margin around thresholds inside which the fallback decides.
const MARGIN: f64 = 1e-6;

/// Factor on the first-order rounding bounds of the inverse iteration (see `classify_one`).
const UNCERTAINTY: f64 = 10.0;

/// Under `σ_2 < SEPARATION · σ_1` (or `σ_min` there, for the screening) the fast path hands over.
const SEPARATION: f64 = 1e-3;

/// Under this trace of `J_t J_tᵀ` (`‖J_t‖_F² < 2^-970`, about `1e-292`) the products in the Gram
/// matrix underflow past its rounding and `1/trace` may overflow: the fallback decides.
const TRACE_FLOOR: f64 = f64::MIN_POSITIVE / f64::EPSILON;

/// Smallest pivot of the inverse iteration on `T − λ_min I` (T's eigenvalues are at most 1).
const INVERSE_ITERATION_FLOOR: f64 = f64::EPSILON * 1e-3;

/// The self-motion test's readings count as decided here only outside a factor of this around
/// each threshold; inside, `analyze` decides (its Newton runs in another basis of `u⊥`).
const FIBRE_BAND: f64 = 4.0;

/// What the fibre test needs beyond the Jacobian: the configuration, `(σ_min, σ_1)` and `ρ`.
struct FibreInput<'a> {
    q: &'a [f64],
    sigma: (f64, f64),
    rounding: f64,
}

/// What the screen knows of one configuration's `G = J_t J_tᵀ / trace`.
#[derive(Debug, Clone, Copy, Default)]
struct Screen {
    /// `trace(J_t J_tᵀ)`.
    trace: f64,
    /// `ρ` of [`Tolerances`] ([`rounding_level`]).
    rounding: f64,
    /// The smallest and the largest eigenvalue of `G`.
    lo: f64,
    hi: f64,
    /// `σ_min` and `σ_1` from them.
    sigma_est: f64,
    sigma1: f64,
    /// Manipulability (from the determinant of `G`'s tridiagonal form) and condition number
    /// where `σ_min` is `sigma_est`.
    measures: Measures,
}

/// What the fast path found.
#[derive(Debug, Clone, Copy)]
pub enum Outcome {
    /// Decided here.
    Done(ConfigResult),
    /// Needs the general analysis.
    Fallback,
}

/// Classifies one configuration; implemented by [`Kernel`] for every supported `(M, N)`.
pub trait Classify: Send + Sync {
    /// Classifies one finite configuration of the robot's length.
    fn classify(&self, q: &[f64]) -> Outcome;

    /// Classifies `out.len() = level.lanes()` finite configurations stored one after the other,
    /// side by side in code compiled for `level`; each outcome equals that of
    /// [`Classify::classify`] bit for bit, at every level.
    fn classify_group(&self, level: Level, qs: &[f64], out: &mut [Outcome]);
}

/// The per-configuration classifier for one robot (`N` joints), task (`M` rows) and
/// tolerances. Both sizes are compile-time constants, so every small loop unrolls.
pub struct Kernel<const M: usize, const N: usize> {
    chain: FixedChain<N>,
    rows: [usize; M],
    /// 1 for the rows of the task, 0 for the others.
    in_task: [f64; 6],
    tol: Tolerances,
}

impl<const M: usize, const N: usize> Classify for Kernel<M, N> {
    fn classify(&self, q: &[f64]) -> Outcome {
        self.classify_one(q)
    }

    fn classify_group(&self, level: Level, qs: &[f64], out: &mut [Outcome]) {
        let done = <&mut [Outcome; LANES]>::try_from(&mut *out).ok().and_then(|out| {
            let group = Group {
                kernel: self,
                qs,
                out,
            };
            match level {
                Level::V4 => Level::run_v4(group),
                Level::V3 => Level::run_v3(group),
                Level::Baseline => {
                    Level::run_baseline(group);
                    Some(())
                }
            }
        });
        if done.is_none() {
            for (l, o) in out.iter_mut().enumerate() {
                *o = self.classify_one(&qs[l * N..(l + 1) * N]);
            }
        }
    }
}

/// One group of `L` configurations for a level's entry point ([`Level::run_v4`], …):
/// `with_simd` is inlined into code compiled for the level's instruction set, and the kernel's
/// steps, all `#[inline(always)]`, with it.
struct Group<'a, const M: usize, const N: usize, const L: usize> {
    kernel: &'a Kernel<M, N>,
    qs: &'a [f64],
    out: &'a mut [Outcome; L],
}

impl<const M: usize, const N: usize, const L: usize> pulp::WithSimd for Group<'_, M, N, L> {
    type Output = ();

    #[inline(always)]
    #[allow(clippy::inline_always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.kernel.classify_lanes(self.qs, self.out);
    }
}

impl<const M: usize, const N: usize> Kernel<M, N> {
    /// A kernel for `chain` and the task `rows` (exactly `M` of them, `M ≤ min(6, N)`).
    #[must_use]
    pub fn new(chain: FixedChain<N>, rows: &[usize], tol: Tolerances) -> Self {
        let mut r = [0; M];
        r.copy_from_slice(rows);
        let mut in_task = [0.0; 6];
        for &row in rows {
            in_task[row] = 1.0;
        }
        Self {
            chain,
            rows: r,
            in_task,
            tol,
        }
    }

    /// `G = J_t J_tᵀ / trace` of the task rows `J_t` of each lane's Jacobian `columns`
    /// ([`super::chain::LaneChain::columns`]), and the trace.
    #[inline(always)]
    #[allow(clippy::inline_always)]
    fn gram<const L: usize>(&self, columns: &[[[f64; L]; 6]; N]) -> (LaneMat<L>, [f64; L]) {
        // Read in place (a copy of the task rows first would zero a block of L·M·N entries).
        let rows = &self.rows;
        let mut raw = [[[0.0; L]; M]; M];
        let mut trace = [0.0; L];
        for i in 0..M {
            for k in 0..=i {
                // `Iterator::sum`'s order and start (−0).
                let mut s = [-0.0; L];
                for column in columns {
                    let (a, b) = (&column[rows[i]], &column[rows[k]]);
                    for l in 0..L {
                        s[l] += a[l] * b[l];
                    }
                }
                raw[i][k] = s;
                raw[k][i] = s;
            }
            for l in 0..L {
                trace[l] += raw[i][i][l];
            }
        }
        let scale = trace.map(|t| 1.0 / t);
        let mut g: LaneMat<L> = [[[0.0; L]; MAX]; MAX];
        for i in 0..M {
            for k in 0..M {
                for l in 0..L {
                    g[i][k][l] = raw[i][k][l] * scale[l];
                }
            }
        }
        (g, trace)
    }

    /// Classifies one configuration (finite, length N): the one-lane instance of
    /// [`Self::classify_lanes`].
    fn classify_one(&self, q: &[f64]) -> Outcome {
        let mut out = [Outcome::Fallback];
        self.classify_lanes(q, &mut out);
        out[0]
    }

    /// Classifies `L` configurations (`qs` holds them one after the other), running the chains,
    /// the Gram matrices, the tridiagonalisation and Laguerre's iterations of all of them side
    /// by side; each lane's arithmetic is the one-lane instance's, so the outcome of each
    /// equals `classify_one`'s bit for bit. A group with a lane the fallback decides before
    /// the screen (an entry past a third of [`MAX_MAGNITUDE`], a trace under [`TRACE_FLOOR`] or
    /// NaN) goes one configuration at a time.
    #[inline(always)]
    #[allow(clippy::inline_always)]
    fn classify_lanes<const L: usize>(&self, qs: &[f64], out: &mut [Outcome; L]) {
        let mut angles = [[0.0; L]; N];
        for l in 0..L {
            for j in 0..N {
                angles[j][l] = qs[l * N + j];
            }
        }
        let chain = self.chain.lanes(&angles);
        let columns = &chain.columns;
        // Bounded entries (NaN fails), and ‖J‖_F in nalgebra's order (column by column, from +0).
        let mut ok = chain.bounded;
        let mut norm2 = [0.0; L];
        for column in columns {
            let mut c = [0.0; L];
            for row in column {
                for l in 0..L {
                    ok[l] &= row[l].abs() <= MAX_MAGNITUDE / 3.0;
                    c[l] += row[l] * row[l];
                }
            }
            for l in 0..L {
                norm2[l] += c[l];
            }
        }
        let (mut soa, traces) = self.gram(columns);
        for l in 0..L {
            ok[l] &= !(traces[l].is_nan() || traces[l] < TRACE_FLOOR);
        }
        if !ok.iter().all(|&x| x) {
            for (l, o) in out.iter_mut().enumerate() {
                *o = if L == 1 {
                    Outcome::Fallback
                } else {
                    self.classify_one(&qs[l * N..(l + 1) * N])
                };
            }
            return;
        }
        let mut d: LaneDiag<L> = [[0.0; L]; MAX];
        let mut e: LaneDiag<L> = [[0.0; L]; MAX];
        lanes::tridiagonalize(&mut soa, M, &mut d, &mut e);
        let [lower, upper, scale] = lanes::gershgorin(&d, &e, M);
        let determinant = lanes::determinant(&d, &e, M);
        // Both extremes of each lane; a 1 × 1 matrix is its own eigenvalue.
        let (lo, hi) = if M == 1 {
            (d[0], d[0])
        } else {
            let start = std::array::from_fn(|l| small::gram_start(lower[l], scale[l]));
            let top = std::array::from_fn(|l| small::top_start(upper[l], scale[l]));
            let [lo, hi] = lanes::laguerre(&d, &e, M, [start, top], scale);
            (lo, hi)
        };
        // The screen's first decision, side by side: regular where σ_min clears the
        // near-singular threshold taken at an upper bound of σ_1 (the eigenvalues of G/trace are
        // at most 1): the thresholds grow with σ_1, so a σ_min above them at the bound is above
        // them at σ_1.
        let mut screens = [Screen::default(); L];
        let mut regular = [false; L];
        let extent = chain.extent();
        for l in 0..L {
            let trace = traces[l];
            // ρ of `Tolerances`.
            let rounding = rounding_level(norm2[l].sqrt(), extent[l]);
            let sigma_est = (lo[l].max(0.0) * trace).sqrt();
            let hi_bound = upper[l].min(1.0);
            let near_bound = self
                .tol
                .near_singular_threshold((hi_bound * trace).sqrt(), rounding);
            let sigma1 = (hi[l] * trace).sqrt();
            // The measures where σ_min comes from the screen (`lo ≥ SEPARATION² hi`): the
            // determinant of the tridiagonal form to a relative `ε/lo ≤ 1e6 ε`, so w to `1e-10`.
            let root = trace.sqrt();
            let mut power = 1.0;
            for _ in 0..M {
                power *= root;
            }
            let measures = Measures {
                manipulability: determinant[l].max(0.0).sqrt() * power,
                condition_number: condition_number(sigma1, sigma_est),
            };
            regular[l] =
                sigma_est > near_bound * (1.0 + MARGIN) && lo[l] >= SEPARATION * SEPARATION * hi_bound;
            screens[l] = Screen {
                trace,
                rounding,
                lo: lo[l],
                hi: hi[l],
                sigma_est,
                sigma1,
                measures,
            };
        }
        for l in 0..L {
            let screen = screens[l];
            if regular[l] {
                out[l] = Outcome::Done(ConfigResult::regular(screen.sigma_est, screen.measures));
                continue;
            }
            let jacobian = || SMatrix::<f64, 6, N>::from_fn(|r, j| columns[j][r][l]);
            let extremes = || {
                let bounds = [lower[l], upper[l], scale[l]];
                Extremes::from_parts(lanes::lane(&d, l), lanes::lane(&e, l), M, bounds)
            };
            out[l] = self.decide(&qs[l * N..(l + 1) * N], jacobian, screen, extremes, |i, j| {
                soa[i][j][l]
            });
        }
    }

    /// Everything after the screen's first decision, for a configuration it did not find
    /// regular: given the `screen` of `G/trace`, whose reduction `extremes` forms and whose
    /// reduced matrix, with the Householder vectors, is `reduced(i, j)`, the screen's second
    /// decision, then the singular side, which alone forms the Jacobian (`jacobian`).
    #[inline(always)]
    #[allow(clippy::inline_always)]
    fn decide(
        &self,
        q: &[f64],
        jacobian: impl FnOnce() -> SMatrix<f64, 6, N>,
        screen: Screen,
        extremes: impl FnOnce() -> Extremes,
        reduced: impl Fn(usize, usize) -> f64,
    ) -> Outcome {
        let m = M;
        let Screen {
            trace,
            rounding,
            lo,
            hi,
            sigma_est,
            sigma1,
            measures,
        } = screen;
        let extremes = extremes();
        let near = self.tol.near_singular_threshold(sigma1, rounding);
        let rank_tol = self.tol.rank_tolerance(sigma1, rounding);
        let near_border = |x: f64, t: f64| (x - t).abs() <= MARGIN * t;
        let separated = lo >= SEPARATION * SEPARATION * hi;
        if separated
            && sigma_est > rank_tol
            && !near_border(sigma_est, rank_tol)
            && !near_border(sigma_est, near)
        {
            return Outcome::Done(if sigma_est <= near {
                ConfigResult::near_singular(sigma_est, measures)
            } else {
                ConfigResult::regular(sigma_est, measures)
            });
        }
        // σ_2 (the second eigenvalue of G): under SEPARATION · σ_1, or near the rank tolerance,
        // the fallback decides (corank ≥ 2, or too small a gap for the inverse iteration).
        // Past this, `lambda2 ≤ σ_2²/trace < 2 lambda2`, by bisecting the Sturm count between
        // that floor and λ_1: the error bounds of the inverse iteration use it.
        let mut lambda2 = hi;
        if m > 1 {
            let floor = (SEPARATION * SEPARATION * hi).max((rank_tol * (1.0 + MARGIN)).powi(2) / trace);
            let (mut lower, mut upper) = (floor * (1.0 + MARGIN), hi);
            if extremes.count_below(lower) >= 2 {
                return Outcome::Fallback;
            }
            while upper > 2.0 * lower {
                let mid = (lower * upper).sqrt();
                if extremes.count_below(mid) >= 2 {
                    upper = mid;
                } else {
                    lower = mid;
                }
            }
            lambda2 = lower;
        }
        // u: inverse iteration on T − lo·I for the screen's tridiagonal form T = Qᵀ (G/trace) Q,
        // then u = Q x with the reflectors the reduction left in `reduced`.
        let Some(x) = extremes.eigenvector(lo, INVERSE_ITERATION_FLOOR, 3) else {
            return Outcome::Fallback;
        };
        let mut u = back_transform(reduced, m, &x);
        let norm = u[..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut u[..m] {
            *x /= norm;
        }
        canonical_sign(&mut u[..m]);
        let jac = &jacobian();
        let mut jt: Mat = ZERO;
        for i in 0..m {
            for j in 0..N {
                jt[i][j] = jac[(self.rows[i], j)];
            }
        }
        let mut l = [0.0; MAX];
        for (j, lj) in l.iter_mut().enumerate().take(N) {
            *lj = (0..m).map(|i| u[i] * jt[i][j]).sum();
        }
        let sigma_min = l[..N].iter().map(|x| x * x).sum::<f64>().sqrt();
        // Close to singular the Gram determinant loses its digits (its error ε σ_1^{2m} is
        // then as large as itself): w is the volume of the rows of J_t, from a QR, accurate to
        // `ε σ_1^m` as the SVD's product is.
        let measures = Measures {
            manipulability: row_volume(&jt, m, N),
            condition_number: condition_number(sigma1, sigma_min),
        };
        // Inverse iteration finds u to an angle of ε (σ_1/σ_2)², so σ_min = ‖uᵀJ‖ to
        // ε σ_1²/σ_2: the decision band around each threshold is at least that wide.
        let sigma_band = UNCERTAINTY * f64::EPSILON * sigma1 * sigma1 / (lambda2 * trace).sqrt();
        let near_border = |x: f64, t: f64| (x - t).abs() <= (MARGIN * t).max(sigma_band);
        if near_border(sigma_min, rank_tol) || near_border(sigma_min, near) {
            return Outcome::Fallback;
        }
        if sigma_min > rank_tol {
            return Outcome::Done(if sigma_min <= near {
                ConfigResult::near_singular(sigma_min, measures)
            } else {
                ConfigResult::regular(sigma_min, measures)
            });
        }
        // Householder basis W of u⊥: H = I − 2 v vᵀ/(vᵀv), v = u + sign(u_last) e_last.
        let last = m - 1;
        let mut v = u;
        v[last] += if u[last] >= 0.0 { 1.0 } else { -1.0 };
        let vv: f64 = v[..m].iter().map(|x| x * x).sum();
        let r = m - 1;
        // K = Wᵀ J_t, W = columns 0..r of H: K = J_t[..r] − 2 v[..r] (vᵀ J_t) / vᵀv.
        let mut vj = [0.0; MAX];
        for j in 0..N {
            vj[j] = 2.0 * (0..m).map(|i| v[i] * jt[i][j]).sum::<f64>() / vv;
        }
        let mut k: Mat = ZERO;
        for c in 0..r {
            for j in 0..N {
                k[c][j] = jt[c][j] - v[c] * vj[j];
            }
        }
        // An upper bound on σ_1/σ_2, within a factor of √2 of it.
        let ratio = (hi / lambda2).sqrt();
        // Θ = uᵀH moves with u, by ε (σ_1/σ_2)² times the Hessian scale, and the zero tolerance
        // with σ_min (its `10 σ_min/σ_1` term), by ten times ε σ_1/σ_2: `A`, `c` and `T₀` are
        // compared with the zero tolerance outside that band (in units of the Hessian scale),
        // which also covers the error of `analyze` (ε σ_1/σ_2 in u).
        let zero_band = UNCERTAINTY * f64::EPSILON * (ratio * ratio + 11.0 * ratio);
        let zero_tolerance = |hscale| {
            let tol = self.tol.zero_tolerance(hscale, sigma_min, sigma1, rounding);
            (tol, (MARGIN * tol).max(zero_band * hscale))
        };
        let fibre = FibreInput {
            q,
            sigma: (sigma_min, sigma1),
            rounding,
        };
        self.singular(jac, &k, &u, &fibre, measures, zero_tolerance)
    }

    /// Corank-1 analysis: null space, Θ, A, classification (THEORY.md §3–§6) from `K` (J in a
    /// basis of `u⊥`, `M − 1` rows) and `u`; `zero_tolerance`
    /// maps the Hessian scale to the zero tolerance of `A`, `c` and `T₀` and the half-width of
    /// the band around it inside which the fallback decides; `measures` go into the result.
    fn singular(
        &self,
        jac: &SMatrix<f64, 6, N>,
        k: &Mat,
        u: &[f64; MAX],
        fibre: &FibreInput<'_>,
        measures: Measures,
        zero_tolerance: impl Fn(f64) -> (f64, f64),
    ) -> Outcome {
        let (m, r) = (M, M - 1);
        let sigma_min = fibre.sigma.0;
        // u over the 6 rows.
        let mut u6 = [0.0; 6];
        for i in 0..m {
            u6[self.rows[i]] = u[i];
        }
        let tw = Twists::from_jacobian(jac);
        // Θ[k][j] = u₆ · ∂J_j/∂q_k, and the Hessian scale (largest task-row Frobenius norm).
        let (theta, hscale) = theta_and_scale(&tw, &u6, &self.in_task);
        // Orthonormal basis Q of the null space of K (span N for any partition, so A_unit's
        // eigenvalues do not depend on it): the last N − r columns of the orthogonal factor
        // of Kᵀ = H_0 ⋯ H_{r−1} [R; 0].
        let ns = N - r;
        let mut kt = [[0.0; MAX]; MAX]; // kt[c] = column c of Kᵀ
        for c in 0..r {
            kt[c][..N].copy_from_slice(&k[c][..N]);
        }
        let mut reflectors = [[0.0; MAX]; MAX];
        for c in 0..r {
            // H_c = I − 2 v vᵀ/(vᵀv) maps kt[c][c..] onto a multiple of e_c.
            let alpha = kt[c][c..N].iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut v = [0.0; MAX];
            v[c..N].copy_from_slice(&kt[c][c..N]);
            v[c] += if v[c] >= 0.0 { alpha } else { -alpha };
            let vv: f64 = v[c..N].iter().map(|x| x * x).sum();
            if !(vv.is_finite() && vv > 0.0) {
                return Outcome::Fallback;
            }
            for col in &mut kt[c + 1..r] {
                let f = 2.0 * (c..N).map(|i| v[i] * col[i]).sum::<f64>() / vv;
                for i in c..N {
                    col[i] -= f * v[i];
                }
            }
            let scale = (2.0 / vv).sqrt();
            for i in c..N {
                reflectors[c][i] = v[i] * scale;
            }
        }
        // Q = H_0 ⋯ H_{r−1} [0; I], applying the unit-scaled reflectors w (H = I − w wᵀ) last
        // to first.
        let mut qb: Mat = ZERO;
        for s in 0..ns {
            let mut col = [0.0; MAX];
            col[r + s] = 1.0;
            for w in reflectors[..r].iter().rev() {
                let f: f64 = (0..N).map(|i| w[i] * col[i]).sum();
                for i in 0..N {
                    col[i] -= f * w[i];
                }
            }
            for i in 0..N {
                qb[i][s] = col[i];
            }
        }
        // A_unit = Qᵀ Θ_sym Q.
        let mut tq: Mat = ZERO; // Θ_sym Q
        for i in 0..N {
            for c in 0..ns {
                tq[i][c] = (0..N).map(|j| 0.5 * (theta[i][j] + theta[j][i]) * qb[j][c]).sum();
            }
        }
        let mut a_unit: Mat = ZERO;
        for a in 0..ns {
            for b in 0..ns {
                a_unit[a][b] = (0..N).map(|i| qb[i][a] * tq[i][b]).sum();
            }
        }
        let (eig, vecs) = jacobi_eigen(&a_unit, ns);
        let (zero_tol, band) = zero_tolerance(hscale);
        let mut weakest = eig[0];
        for &e in &eig[..ns] {
            if e.abs() < weakest.abs() {
                weakest = e;
            }
        }
        let Some(decided) = definiteness(&eig[..ns], zero_tol, band) else {
            return Outcome::Fallback;
        };
        // The result for a class, the feasible direction zero unless a fold's.
        let done = |class: ClassCode, direction: [f64; 6]| {
            Outcome::Done(ConfigResult::singular(
                class as u8,
                sigma_min,
                direction,
                weakest,
                measures,
            ))
        };
        match decided {
            Definiteness::Positive | Definiteness::Negative => {
                let sign = if decided == Definiteness::Positive {
                    1.0
                } else {
                    -1.0
                };
                let mut direction = [0.0; 6];
                for i in 0..m {
                    direction[i] = sign * u[i];
                }
                return done(ClassCode::Fold, direction);
            }
            Definiteness::Indefinite => return done(ClassCode::TwoSided, [0.0; 6]),
            Definiteness::Semidefinite => {}
        }
        // A vanishes along its kernel: third order along each kernel direction. In a null space
        // of two or more dimensions those directions are eigenvectors of A: where the kernel has
        // two or more dimensions their choice depends on the basis (which differs from
        // `analyze`'s) and `analyze` decides; a kernel line is decided here where its error,
        // A's rounding over the gap to its other eigenvalues, leaves κ's side certain.
        if ns > 1 {
            let line = KernelLine {
                eig: &eig,
                vecs: &vecs,
                basis: &qb,
                ns,
                zero_tol,
                band,
            };
            return match line.decide(|n| self.cubic_coefficient(&tw, &theta, k, &reflectors, u, n)) {
                Some(class) => done(class, [0.0; 6]),
                None => Outcome::Fallback,
            };
        }
        // A vanishes (n = m here: the null space is a line). κ = T₀ + 3cᵀw₀ on the fibre of
        // the regular rows (THEORY.md §6) decides a cusp; where κ vanishes too, the traced
        // fibre tells a self-motion from a degenerate point.
        let mut n = [0.0; MAX];
        for i in 0..N {
            n[i] = qb[i][0] * vecs[0][0];
        }
        let (kappa, w0) = self.cubic_coefficient(&tw, &theta, k, &reflectors, u, &n);
        match kappa_beyond(kappa, &w0, zero_tol, band) {
            None => return Outcome::Fallback,
            Some(true) => return done(ClassCode::TwoSided, [0.0; 6]),
            Some(false) => {}
        }
        // κ vanishes too: trace the fibre of the held rows, here in the Householder basis of u⊥
        // that K is written in (it spans what analyze's U_r spans).
        let last = m - 1;
        let mut v = *u;
        v[last] += if u[last] >= 0.0 { 1.0 } else { -1.0 };
        let vv: f64 = v[..m].iter().map(|x| x * x).sum();
        let mut held = [[0.0; MAX]; MAX];
        for (c, row) in held.iter_mut().enumerate().take(r) {
            for i in 0..m {
                row[i] = f64::from(u8::from(i == c)) - 2.0 * v[i] * v[c] / vv;
            }
        }
        let mut q0 = [0.0; N];
        q0.copy_from_slice(fibre.q);
        let mut dir = [0.0; N];
        dir.copy_from_slice(&n[..N]);
        let mut curvature = [0.0; N];
        curvature.copy_from_slice(&w0[..N]);
        let problem = FibreProblem {
            chain: &self.chain,
            rows: &self.rows,
            q0,
            u: *u,
            held: &held[..r],
            coordinates: &[dir],
            sigma: fibre.sigma,
            zero_tolerance: zero_tol,
            rounding: fibre.rounding,
        };
        match problem.verdict(&dir, &curvature, FIBRE_BAND) {
            FibreVerdict::SelfMotion => done(ClassCode::SelfMotion, [0.0; 6]),
            FibreVerdict::NotSelfMotion => done(ClassCode::Degenerate, [0.0; 6]),
            FibreVerdict::Uncertain => Outcome::Fallback,
        }
    }

    /// [`cubic_coefficient`] with the kernel's factorisation of `Kᵀ`: `R`'s entries from the
    /// reflectors and K's rows.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn cubic_coefficient(
        &self,
        tw: &Twists<N>,
        theta: &Mat,
        k: &Mat,
        reflectors: &Mat,
        u: &[f64; MAX],
        n: &[f64; MAX],
    ) -> (f64, [f64; MAX]) {
        let r_entry = |i, c| Self::r_entry(reflectors, k, i, c);
        cubic_coefficient(M, &self.rows, tw, theta, (reflectors, r_entry), u, n)
    }

    /// `R[i][c]` of `Kᵀ = H [R; 0]`: the i-th column of `H = H_0 ⋯ H_{r−1}` dotted with row `c`
    /// of `K`.
    fn r_entry(reflectors: &Mat, k: &Mat, i: usize, c: usize) -> f64 {
        let r = M - 1;
        let mut col = [0.0; MAX];
        col[i] = 1.0;
        for w in reflectors[..r].iter().rev() {
            let f: f64 = (0..N).map(|x| w[x] * col[x]).sum();
            for x in 0..N {
                col[x] -= f * w[x];
            }
        }
        (0..N).map(|j| col[j] * k[c][j]).sum()
    }
}

/// `κ = T₀ + 3 cᵀw₀` and `w₀` (first N entries) along the unit null direction `n` (see
/// [`crate::ThirdOrder`]) for the lost direction `u` (first m entries) of the task `rows`:
/// `c = Θ_sym n`, `T₀` of the task map (from the Jacobian's twists `tw`), and the
/// minimum-norm `w₀ = −K⁺ Y_NN` from the QR `Kᵀ = H [R; 0]` given as `(reflectors, r_entry)`
/// (`H`'s unit-scaled reflectors, `H_c = I − w_c w_cᵀ` in row c; `R[i][c]` as `r_entry(i, c)`),
/// `Y_NN = Wᵀ D²f(n, n)` in the Householder basis `W` of `u⊥` that `K = Wᵀ J_t` is written in
/// (`W`: the first m − 1 columns of `I − 2 h hᵀ/(hᵀh)`, `h = u + sign(u_last) e_last`).
/// The batch kernel and the servo's stack step both read it.
#[inline]
pub(crate) fn cubic_coefficient<const N: usize>(
    m: usize,
    rows: &[usize],
    tw: &Twists<N>,
    theta: &Mat,
    (reflectors, r_entry): (&Mat, impl Fn(usize, usize) -> f64),
    u: &[f64; MAX],
    n: &[f64; MAX],
) -> (f64, [f64; MAX]) {
    let r = m - 1;
    let mut u6 = [0.0; 6];
    for i in 0..m {
        u6[rows[i]] = u[i];
    }
    let (uv, uw) = ([u6[0], u6[1], u6[2]], [u6[3], u6[4], u6[5]]);
    // D²f(n, n) and T₀ = u₆ · D³f(n, n, n) of the map, from the twists in O(N).
    let column = |j: usize| (tw.v[j], tw.w[j]);
    let acc = directional::second(N, column, &n[..N]);
    let mut rate = Twists::<N> {
        v: [[0.0; 3]; N],
        w: [[0.0; 3]; N],
    };
    directional::jacobian_rate(N, column, &n[..N], |j, (v, w)| {
        rate.v[j] = v;
        rate.w[j] = w;
    });
    let third = directional::map_third(N, column, |j| (rate.v[j], rate.w[j]), &n[..N]);
    let t0 = directional::dot6(&uv, &uw, &third);
    // Y_NN = Wᵀ y with W the first r columns of H = I − 2 v vᵀ/(vᵀv), v = u ± e_last.
    let mut y = [0.0; MAX];
    for i in 0..m {
        y[i] = acc[rows[i]];
    }
    let last = m - 1;
    let mut v = *u;
    v[last] += if u[last] >= 0.0 { 1.0 } else { -1.0 };
    let vv: f64 = v[..m].iter().map(|x| x * x).sum();
    let vy: f64 = (0..m).map(|i| v[i] * y[i]).sum();
    // Rᵀ z = −Y_NN by forward substitution.
    let mut z = [0.0; MAX];
    for c in 0..r {
        let rhs = -(y[c] - v[c] * 2.0 * vy / vv);
        let mut s = rhs;
        for i in 0..c {
            s -= r_entry(i, c) * z[i];
        }
        z[c] = s / r_entry(c, c);
    }
    // w₀ = H [z; 0], the reflectors applied last to first.
    let mut w0 = [0.0; MAX];
    w0[..r].copy_from_slice(&z[..r]);
    for w in reflectors[..r].iter().rev() {
        let f: f64 = (0..N).map(|i| w[i] * w0[i]).sum();
        for i in 0..N {
            w0[i] -= f * w[i];
        }
    }
    // c = Θ_sym n; κ = T₀ + 3 cᵀw₀.
    let mut cw = 0.0;
    for i in 0..N {
        let ci: f64 = (0..N).map(|j| 0.5 * (theta[i][j] + theta[j][i]) * n[j]).sum();
        cw += ci * w0[i];
    }
    (t0 + 3.0 * cw, w0)
}

/// Whether `|κ|` lies beyond its tolerance ([`kappa_tolerance`] of the zero tolerance and `|w₀|`),
/// `None` within the band of `10 band` carried the same way ([`beyond`]).
fn kappa_beyond(kappa: f64, w0: &[f64; MAX], zero_tol: f64, band: f64) -> Option<bool> {
    let w0_norm = w0.iter().map(|x| x * x).sum::<f64>().sqrt();
    beyond(
        kappa.abs(),
        kappa_tolerance(zero_tol, w0_norm),
        kappa_tolerance(10.0 * band, w0_norm),
    )
}

/// Where `A` is semidefinite on a null space of `ns ≥ 2` dimensions (a redundant arm), the
/// verdict along A's kernel when it is one line: `κ` decides a cusp (two-sided) or a degenerate
/// point, as in `analyze` (which traces no fibre there: `A` does not vanish on the whole null
/// space).
struct KernelLine<'a> {
    /// `A_unit`'s eigenvalues, ascending, outside the zero tolerance's band.
    eig: &'a [f64; MAX],
    /// Its unit eigenvectors, as columns (`vecs[i][k]`: entry i of eigenvector k).
    vecs: &'a Mat,
    /// The orthonormal null basis `Q` that `A_unit` is written in, as columns.
    basis: &'a Mat,
    /// The null space's dimension.
    ns: usize,
    /// The zero tolerance of `A`, `c` and `T₀`, and the half-width of its band (a bound on
    /// the error of `A`).
    zero_tol: f64,
    band: f64,
}

/// The kernel line is decided only where A's other eigenvalues lie at least this many bands
/// from the kernel's: its direction is then known to `band/gap ≤ 1/KERNEL_GAP` (Davis–Kahan).
const KERNEL_GAP: f64 = 1e4;

impl KernelLine<'_> {
    /// The class, or `None` where the fallback decides: a kernel of two or more dimensions, a
    /// gap under [`KERNEL_GAP`] bands, a reading of `κ` that is not finite, or readings on both
    /// sides of its tolerance or inside its band. `κ` is read along the kernel direction and along it tilted toward each
    /// other eigenvector, both ways, by twice its error (the distance to `analyze`'s own
    /// direction) times `√(ns − 1)`; `cubic(n)` gives `(κ, w₀)` along the unit null direction
    /// `n`.
    fn decide(&self, cubic: impl Fn(&[f64; MAX]) -> (f64, [f64; MAX])) -> Option<ClassCode> {
        let ns = self.ns;
        let mut zeros = (0..ns).filter(|&i| self.eig[i].abs() <= self.zero_tol);
        let (Some(line), None) = (zeros.next(), zeros.next()) else {
            return None;
        };
        let gap = (0..ns)
            .filter(|&i| i != line)
            .map(|i| (self.eig[i] - self.eig[line]).abs())
            .fold(f64::INFINITY, f64::min);
        if !(self.band > 0.0 && gap >= KERNEL_GAP * self.band) {
            return None;
        }
        // Readings tilted along each axis bound the error's first-order effect on κ over a
        // disc of √(ns − 1) times that radius, which holds the tilt in any direction.
        let tilt = 2.0 * self.band / gap * ((ns - 1) as f64).sqrt();
        let mut verdict = None;
        for (other, sign) in (0..ns)
            .filter(|&i| i != line)
            .flat_map(|i| [(Some(i), 1.0), (Some(i), -1.0)])
            .chain([(None, 0.0)])
        {
            // The coordinates in Q of the (tilted) direction, then the direction itself.
            let mut coords = [0.0; MAX];
            for c in 0..ns {
                coords[c] = self.vecs[c][line] + other.map_or(0.0, |o| sign * tilt * self.vecs[c][o]);
            }
            let length = coords[..ns].iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut n = [0.0; MAX];
            for (i, ni) in n.iter_mut().enumerate() {
                *ni = (0..ns).map(|c| self.basis[i][c] * coords[c]).sum::<f64>() / length;
            }
            let (kappa, w0) = cubic(&n);
            if !(kappa.is_finite() && w0.iter().all(|x| x.is_finite())) {
                return None;
            }
            let cusp = kappa_beyond(kappa, &w0, self.zero_tol, self.band)?;
            if verdict.is_some_and(|v| v != cusp) {
                return None;
            }
            verdict = Some(cusp);
        }
        Some(if verdict? {
            ClassCode::TwoSided
        } else {
            ClassCode::Degenerate
        })
    }
}
