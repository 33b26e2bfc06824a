//! The servo's step on the stack, for chains of up to 7 joints: the batch loop's fixed-size
//! Jacobian ([`FixedChain`]) and Gram-matrix screen of `σ_min` ([`Extremes`]), then
//!
//! - outside the band, the minimum-norm rate by a Householder QR of `J_tᵀ` ([`Lq`]): no heap
//!   allocation;
//! - inside it with one lost direction (`σ_{m−1}` outside the band), the terms the servo's
//!   law needs ([`LineTerms`]): `u` by inverse iteration on the screen's tridiagonal form (as the
//!   batch loop finds it), the regular rate `K⁺ Wᵀ v` and the null space of `K = Wᵀ J_t` (`W` a
//!   basis of `u⊥`, which spans what the SVD's `U_r` spans) from one QR of `Kᵀ`, and
//!   `Θ = uᵀ ∂J/∂q` from the Jacobian's columns. The servo's corank-1 law runs on these arrays
//!   as they are (borrowed, the form's eigen-decomposition by Jacobi rotations on the stack):
//!   no heap allocation in the band either. Where `A` vanishes, the cubic coefficient `κ`
//!   ([`FixedStep::cubic`]) and the plan of a self-motion's reconfiguration (its walk,
//!   [`FixedStep::self_motion_sense`]) run on the same chain;
//! - inside it with two or more lost directions, the reachable cone's inputs ([`ConeTerms`]):
//!   the SVD of `J_t` on the stack ([`SmallSvd`], the general path's SVD) and the forms
//!   `A_k = Qᵀ Θ_sym(u_k) Q` from the Jacobian's columns, each Hessian column formed once for
//!   every `u_k` ([`FixedStep::cone_forms`]). The cone's law then runs on heap matrices.
//!
//! The screen's `σ_min` carries the Gram matrix's rounding error `ε σ_1²/σ_min`, at most
//! `100 ε σ_1` outside the band (`σ_min > 1e-2 σ_1`), far inside [`SCREEN_MARGIN`]; inside it
//! `σ_min = ‖J_tᵀ u‖` is accurate to `ε σ_1²/σ_{m−1}`. Within [`SCREEN_MARGIN`] of the band's
//! edge (the screen's, or at corank ≥ 2 the SVD's), for a one-row task and where the
//! fixed-size chain declines a configuration (entries past
//! [`MAX_MAGNITUDE`](crate::second_order::MAX_MAGNITUDE)), the servo's general path (a full
//! SVD) decides.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::fmt;
use std::sync::Arc;

use nalgebra::{DMatrix, SMatrix};

use super::cusp::Cubic;
use crate::analysis::{rounding_level, Tolerances};
use crate::batch::{
    back_transform, cubic_coefficient, theta_and_scale, thetas_with, Extremes, FixedChain, Lq, Mat, Twists,
    MAX, ZERO,
};
use crate::fibre::OnStack;
use crate::model::Robot;
use crate::svd::SmallSvd;

/// Relative margin around the band's edge inside which the general path decides: the stack
/// path's own error there is under `1e-10` of the band.
const SCREEN_MARGIN: f64 = 1e-6;

/// Under this trace of `J_t J_tᵀ` (`‖J_t‖_F²`) the Gram matrix's products underflow past its
/// rounding: the general path decides (as in the batch loop).
const TRACE_FLOOR: f64 = f64::MIN_POSITIVE / f64::EPSILON;

/// Smallest pivot of the inverse iteration for `u` (the batch loop's).
const INVERSE_ITERATION_FLOOR: f64 = f64::EPSILON * 1e-3;

/// What the stack step found at one configuration.
// Returned by value once a step and never stored: the large variant stays on the stack.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub(super) enum Fixed {
    /// Outside the band: the exact rate was written.
    Regular,
    /// Inside the band with one lost direction.
    Line(LineTerms),
    /// Inside the band with two or more lost directions: the reachable cone's inputs.
    Cone(ConeTerms),
    /// The general path decides.
    General,
}

/// Which of [`Fixed`]'s cases a step found, without its terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Found {
    /// [`Fixed::Regular`].
    Regular,
    /// [`Fixed::Line`].
    Line,
    /// [`Fixed::Cone`].
    Cone,
    /// [`Fixed::General`].
    General,
}

impl Fixed {
    /// The case, without its terms.
    pub(super) fn found(&self) -> Found {
        match self {
            Self::Regular => Found::Regular,
            Self::Line(_) => Found::Line,
            Self::Cone(_) => Found::Cone,
            Self::General => Found::General,
        }
    }
}

/// A corank-1 band's terms at one configuration (n joints, m task rows), every vector in the
/// leading entries of its array.
#[derive(Debug, Clone, Copy)]
pub(super) struct LineTerms {
    /// The lost direction `u` (unit, m entries).
    pub u: [f64; 6],
    /// `σ_min = ‖J_tᵀ u‖`.
    pub sigma_min: f64,
    /// `σ_1`.
    pub sigma_max: f64,
    /// The band's absolute width `b = max(band·σ_1, ρ)`.
    pub band: f64,
    /// The exact rate of the command's regular part, `K⁺ Wᵀ v = Σ_{i<m} v_i u_iᵀ v / σ_i`.
    pub regular: [f64; MAX],
    /// `J_tᵀ u = σ_min v_m` (n entries).
    pub lost_rate: [f64; MAX],
    /// Orthonormal basis of the null space of `K` (the null motions), `null_basis[i][c]`: n × p.
    pub null_basis: Mat,
    /// `p = n − m + 1`.
    pub null_dim: usize,
    /// `A = Qᵀ Θ_sym Q` on that basis (p × p).
    pub form: Mat,
    /// The Hessian's scale (largest task-row Frobenius norm of `∂J/∂q_k`).
    pub hessian_scale: f64,
    /// `Θ q̇_r` (n entries, `Θ[k][j] = u₆ · ∂J_j/∂q_k`, `q̇_r` = `regular`).
    pub turning: [f64; MAX],
}

/// A band of corank ≥ 2 at one configuration (n joints, m task rows): the task Jacobian's SVD
/// on the stack and the Jacobian, from which [`FixedStep::cone_forms`] builds the cone's forms.
#[derive(Debug, Clone, Copy)]
pub(super) struct ConeTerms {
    /// The SVD of the task Jacobian (m × n).
    pub svd: SmallSvd,
    /// The band's absolute width `b = max(band·σ_1, ρ)`.
    pub band: f64,
    /// The number of singular values in the band (at least 2), none within a relative `1e-6`
    /// of its edge.
    pub lost: usize,
    /// The full six-row Jacobian, `jacobian[row][joint]`.
    jacobian: [[f64; MAX]; 6],
}

/// The stack step of one robot and task.
pub(super) trait FixedStep: Send + Sync {
    /// At `q` (finite, length n), for the task twist `twist` (length m) and the band of
    /// relative width `band`: writes the exact rate into `qdot` (length n) outside the band
    /// ([`Fixed::Regular`]), or returns the band's terms (corank 1 or more), or leaves it to
    /// the general path. With `cone_first` (the last step found a band of corank ≥ 2) the SVD
    /// runs before the Gram-matrix screen and decides where it finds such a band (two or more
    /// singular values in it, none within a relative `1e-6` of its edge); elsewhere the screen
    /// decides as without it.
    fn step(&self, q: &[f64], twist: &[f64], band: f64, cone_first: bool, qdot: &mut [f64]) -> Fixed;

    /// The sense (`±1`) of the null direction `start` (length n) in which the walk along the
    /// self-motion through `q` reaches the unit task direction `target` (length m) the shorter
    /// way inside `within` ([`crate::fibre::follow_self_motion`]), on the stack.
    fn self_motion_sense(
        &self,
        q: &[f64],
        start: &[f64],
        target: &[f64],
        tol: &Tolerances,
        within: &dyn Fn(&[f64]) -> bool,
    ) -> OnStack<f64>;

    /// The cubic coefficient `κ` at `q` (finite, length n) along the null direction `dir`
    /// (length n, normalised here) for the lost direction of the SVD at `q`
    /// ([`super::cusp::start`]'s reading, on the stack); `None` where a factorisation fails or
    /// the chain declines `q`, and the general path reads it.
    fn cubic(&self, q: &[f64], dir: &[f64]) -> Option<Cubic>;

    /// The forms `A_k = Qᵀ Θ_sym(u_k) Q` (p × p, `p = n − m + lost`) of a corank ≥ 2 band, one
    /// per lost direction `u_k` (the SVD's columns `m − lost … m − 1`, its signs), on the null
    /// basis `Q = [v_{m−lost+1} … v_n]`, written into `out` (`lost` matrices, p × p); returns the
    /// Hessian's scale.
    fn cone_forms(&self, terms: &ConeTerms, out: &mut [DMatrix<f64>]) -> f64;
}

/// A shared [`FixedStep`] (the servo is `Clone`); `None` for chains of more than 7 joints.
#[derive(Clone)]
pub(super) struct Stack(Option<Arc<dyn FixedStep>>);

impl fmt::Debug for Stack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "Stack(fixed)"
        } else {
            "Stack(none)"
        })
    }
}

impl Stack {
    /// The stack step of `robot` with the task `rows` (`m ≤ n`), if `n ≤ 7`.
    pub(super) fn new(robot: &Robot, rows: &[usize]) -> Self {
        fn make<const N: usize>(robot: &Robot, rows: &[usize]) -> Arc<dyn FixedStep> {
            let mut task = [0; 6];
            task[..rows.len()].copy_from_slice(rows);
            let mut in_task = [0.0; 6];
            for &r in rows {
                in_task[r] = 1.0;
            }
            Arc::new(TaskChain::<N> {
                chain: FixedChain::new(robot),
                rows: task,
                in_task,
                m: rows.len(),
            })
        }
        Self(match robot.dof() {
            1 => Some(make::<1>(robot, rows)),
            2 => Some(make::<2>(robot, rows)),
            3 => Some(make::<3>(robot, rows)),
            4 => Some(make::<4>(robot, rows)),
            5 => Some(make::<5>(robot, rows)),
            6 => Some(make::<6>(robot, rows)),
            7 => Some(make::<7>(robot, rows)),
            _ => None,
        })
    }

    /// No stack step: every configuration to the general path (for tests against it).
    #[cfg(test)]
    pub(super) fn general_only() -> Self {
        Self(None)
    }

    /// [`FixedStep::step`]; [`Fixed::General`] where there is no stack step.
    pub(super) fn step(
        &self,
        q: &[f64],
        twist: &[f64],
        band: f64,
        cone_first: bool,
        qdot: &mut [f64],
    ) -> Fixed {
        self.0
            .as_ref()
            .map_or(Fixed::General, |s| s.step(q, twist, band, cone_first, qdot))
    }

    /// [`FixedStep::cone_forms`] of terms this stack step returned.
    pub(super) fn cone_forms(&self, terms: &ConeTerms, out: &mut [DMatrix<f64>]) -> f64 {
        self.0
            .as_ref()
            .expect("cone terms come from a stack step")
            .cone_forms(terms, out)
    }

    /// [`FixedStep::cubic`]; `None` where there is no stack step.
    pub(super) fn cubic(&self, q: &[f64], dir: &[f64]) -> Option<Cubic> {
        self.0.as_ref().and_then(|s| s.cubic(q, dir))
    }

    /// [`FixedStep::self_motion_sense`]; [`OnStack::Declined`] where there is no stack step.
    pub(super) fn self_motion_sense(
        &self,
        q: &[f64],
        start: &[f64],
        target: &[f64],
        tol: &Tolerances,
        within: &dyn Fn(&[f64]) -> bool,
    ) -> OnStack<f64> {
        self.0.as_ref().map_or(OnStack::Declined, |s| {
            s.self_motion_sense(q, start, target, tol, within)
        })
    }
}

/// The stack step of a chain of `N` joints.
struct TaskChain<const N: usize> {
    chain: FixedChain<N>,
    /// The task rows of `[v; ω]`, the first `m` entries used.
    rows: [usize; 6],
    /// 1 for the rows of the task, 0 for the others.
    in_task: [f64; 6],
    m: usize,
}

impl<const N: usize> FixedStep for TaskChain<N> {
    fn cubic(&self, q: &[f64], dir: &[f64]) -> Option<Cubic> {
        let (m, r) = (self.m, self.m.checked_sub(1)?);
        let jac = self.chain.jacobian(q);
        if jac[(0, 0)].is_nan() || r == 0 {
            return None;
        }
        let svd = SmallSvd::new(|i, j| jac[(self.rows[i], j)], m, N)?;
        let mut u = [0.0; MAX];
        u[..m].copy_from_slice(svd.u_column(m - 1));
        // K = Wᵀ J_t in the Householder basis W of u⊥ (as in `line`), and its LQ.
        let mut h = u;
        h[m - 1] += if u[m - 1] >= 0.0 { 1.0 } else { -1.0 };
        let hh: f64 = h[..m].iter().map(|x| x * x).sum();
        let mut k: Mat = ZERO;
        for j in 0..N {
            let f = 2.0 * (0..m).map(|i| h[i] * jac[(self.rows[i], j)]).sum::<f64>() / hh;
            for c in 0..r {
                k[c][j] = jac[(self.rows[c], j)] - f * h[c];
            }
        }
        let lq = Lq::new(&k, r, N)?;
        let mut u6 = [0.0; 6];
        for i in 0..m {
            u6[self.rows[i]] = u[i];
        }
        let tw = Twists::from_jacobian(&jac);
        let (theta, _) = theta_and_scale(&tw, &u6, &self.in_task);
        let length = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut n = [0.0; MAX];
        for (x, d) in n.iter_mut().zip(dir) {
            *x = d / length;
        }
        let r_entry = |i, c| lq.r_entry(i, c);
        let (kappa, w0) = cubic_coefficient(
            m,
            &self.rows[..m],
            &tw,
            &theta,
            (lq.reflectors(), r_entry),
            &u,
            &n,
        );
        let w0_norm = w0[..N].iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut lost = [0.0; 6];
        lost[..m].copy_from_slice(&u[..m]);
        (kappa.is_finite() && w0_norm.is_finite()).then_some(Cubic { kappa, w0_norm, lost })
    }

    fn cone_forms(&self, terms: &ConeTerms, out: &mut [DMatrix<f64>]) -> f64 {
        let (m, lost) = (self.m, terms.lost);
        let jac = SMatrix::<f64, 6, N>::from_fn(|r, c| terms.jacobian[r][c]);
        let tw = Twists::from_jacobian(&jac);
        let mut u6s = [[0.0; 6]; 6];
        for (l, u6) in u6s.iter_mut().take(lost).enumerate() {
            for i in 0..m {
                u6[self.rows[i]] = terms.svd.u(i, m - lost + l);
            }
        }
        let mut thetas = [ZERO; 6];
        let scale = thetas_with(
            N,
            |j| (tw.v[j], tw.w[j]),
            &u6s[..lost],
            &self.in_task,
            |l, k, j, x| thetas[l][k][j] = x,
        );
        let p = N - m + lost;
        for (theta, out) in thetas[..lost].iter().zip(out) {
            let form = null_form::<N>(theta, |i, c| terms.svd.v(i, m - lost + c), p);
            for b in 0..p {
                for a in 0..p {
                    out[(a, b)] = form[a][b];
                }
            }
        }
        scale
    }

    fn self_motion_sense(
        &self,
        q: &[f64],
        start: &[f64],
        target: &[f64],
        tol: &Tolerances,
        within: &dyn Fn(&[f64]) -> bool,
    ) -> OnStack<f64> {
        crate::fibre::self_motion_sense(&self.chain, &self.rows[..self.m], q, (start, target), tol, within)
    }

    fn step(&self, q: &[f64], twist: &[f64], band: f64, cone_first: bool, qdot: &mut [f64]) -> Fixed {
        let m = self.m;
        let (_, jac, extent) = self.chain.pose_jacobian_and_extent(q);
        // ρ, the floor of the band; NaN where the chain declined the configuration.
        let rounding = rounding_level(jac.norm(), extent);
        let mut jt: Mat = ZERO;
        for i in 0..m {
            for j in 0..N {
                jt[i][j] = jac[(self.rows[i], j)];
            }
        }
        let width = |sigma1: f64| (band * sigma1).max(rounding);
        if cone_first && m >= 2 && rounding.is_finite() {
            // The trace as the screen sums it below, for the same floor.
            let trace: f64 = (0..m)
                .map(|i| (0..N).map(|j| jt[i][j] * jt[i][j]).sum::<f64>())
                .sum();
            if trace >= TRACE_FLOOR {
                if let Some(terms) = self.cone(&jac, &jt, width) {
                    return Fixed::Cone(terms);
                }
            }
        }
        // G = J_t J_tᵀ / trace, as the batch loop screens it.
        let mut g: Mat = ZERO;
        let mut trace = 0.0;
        for i in 0..m {
            for k in 0..=i {
                let s: f64 = (0..N).map(|j| jt[i][j] * jt[k][j]).sum();
                g[i][k] = s;
                g[k][i] = s;
            }
            trace += g[i][i];
        }
        if !(rounding.is_finite() && trace >= TRACE_FLOOR) {
            return Fixed::General;
        }
        for row in g.iter_mut().take(m) {
            for x in row.iter_mut().take(m) {
                *x /= trace;
            }
        }
        // A certificate first, the common case's whole screen: `G/trace − s I` positive definite
        // for the band at `‖J_t‖_F = √trace ≥ σ_1` (the band grows with σ_1, so that is the
        // cautious side). Its Cholesky costs a tenth of the eigenvalue screen below.
        let certified = width(trace.sqrt()) * (1.0 + SCREEN_MARGIN);
        if positive_definite_above(&g, m, certified * certified / trace) {
            return regular(&jt, m, N, twist, qdot);
        }
        let extremes = Extremes::new(&mut g, m);
        let lo = extremes.smallest_of_gram();
        let screened = (lo.max(0.0) * trace).sqrt();
        // First at Gershgorin's upper bound of σ_1 (the band grows with σ_1, so that is the
        // cautious side), then at σ_1 itself.
        let bound = (extremes.upper_bound().min(1.0) * trace).sqrt();
        if screened > width(bound) * (1.0 + SCREEN_MARGIN) {
            return regular(&jt, m, N, twist, qdot);
        }
        let sigma_max = (extremes.largest() * trace).sqrt();
        let band = width(sigma_max);
        if screened > band * (1.0 + SCREEN_MARGIN) {
            return regular(&jt, m, N, twist, qdot);
        }
        // One lost direction: σ_{m−1} clearly outside the band; two or more: the cone.
        let outer = band * (1.0 + SCREEN_MARGIN);
        let below = extremes.count_below(outer * outer / trace);
        if m >= 2 && below >= 2 {
            return self.cone(&jac, &jt, width).map_or(Fixed::General, Fixed::Cone);
        }
        if m < 2 || below != 1 {
            return Fixed::General;
        }
        let Some(x) = extremes.eigenvector(lo, INVERSE_ITERATION_FLOOR, 3) else {
            return Fixed::General;
        };
        let mut u = back_transform(|i, j| g[i][j], m, &x);
        let norm = u[..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in &mut u[..m] {
            *x /= norm;
        }
        let mut lost_rate = [0.0; MAX];
        for j in 0..N {
            lost_rate[j] = (0..m).map(|i| u[i] * jt[i][j]).sum();
        }
        let sigma_min = lost_rate[..N].iter().map(|x| x * x).sum::<f64>().sqrt();
        if sigma_min.is_nan() || sigma_min >= band * (1.0 - SCREEN_MARGIN) {
            return Fixed::General;
        }
        self.line(&jac, &jt, &u, twist, sigma_min, sigma_max, band, lost_rate)
            .map_or(Fixed::General, Fixed::Line)
    }
}

/// Whether the symmetric `g` (size m) minus `shift·I` is positive definite, by its Cholesky
/// factorisation: every pivot positive. Backward stable, so a success certifies that the
/// smallest eigenvalue exceeds `shift` to within `(m + 1) ε` of the largest.
fn positive_definite_above(g: &Mat, m: usize, shift: f64) -> bool {
    let mut l: Mat = ZERO;
    for j in 0..m {
        let pivot = g[j][j] - shift - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if pivot.is_nan() || pivot <= 0.0 {
            return false;
        }
        let d = pivot.sqrt();
        l[j][j] = d;
        for i in j + 1..m {
            l[i][j] = (g[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / d;
        }
    }
    true
}

/// [`Fixed::Regular`] with the exact rate in `qdot`, or [`Fixed::General`] where the QR fails.
fn regular(jt: &Mat, m: usize, n: usize, twist: &[f64], qdot: &mut [f64]) -> Fixed {
    match Lq::new(jt, m, n).and_then(|lq| lq.solve(twist)) {
        Some(x) => {
            qdot.copy_from_slice(&x[..n]);
            Fixed::Regular
        }
        None => Fixed::General,
    }
}

/// `A = Qᵀ Θ_sym Q` (p × p) for `Θ` (N × N) and the null basis `Q` (N × p, entry `(i, c)` at
/// `basis(i, c)`).
#[inline]
fn null_form<const N: usize>(theta: &Mat, basis: impl Fn(usize, usize) -> f64, p: usize) -> Mat {
    let mut tq: Mat = ZERO;
    for i in 0..N {
        for c in 0..p {
            tq[i][c] = (0..N)
                .map(|j| 0.5 * (theta[i][j] + theta[j][i]) * basis(j, c))
                .sum();
        }
    }
    let mut form: Mat = ZERO;
    for a in 0..p {
        for b in 0..p {
            form[a][b] = (0..N).map(|i| basis(i, a) * tq[i][b]).sum();
        }
    }
    form
}

impl<const N: usize> TaskChain<N> {
    /// The corank ≥ 2 terms from the Jacobian `jac` and its task rows `jt`, the band's width
    /// `width(σ_1)`: the SVD of `jt`, with the lost count by the SVD's singular values as the
    /// general path counts them; `None` where the SVD fails, fewer than two lie in the band, or
    /// one lies within [`SCREEN_MARGIN`] of its edge.
    fn cone(&self, jac: &SMatrix<f64, 6, N>, jt: &Mat, width: impl Fn(f64) -> f64) -> Option<ConeTerms> {
        let m = self.m;
        let svd = SmallSvd::new(|i, j| jt[i][j], m, N)?;
        let band = width(svd.sigma[0]);
        let sigma = &svd.sigma[..m];
        if sigma.iter().any(|s| (s - band).abs() <= SCREEN_MARGIN * band) {
            return None;
        }
        let lost = sigma.iter().filter(|&&s| s <= band).count();
        if lost < 2 {
            return None;
        }
        let mut jacobian = [[0.0; MAX]; 6];
        for (r, row) in jacobian.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate().take(N) {
                *x = jac[(r, c)];
            }
        }
        Some(ConeTerms {
            svd,
            band,
            lost,
            jacobian,
        })
    }

    /// The corank-1 terms from the Jacobian `jac`, its task rows `jt`, the lost direction `u`
    /// and `J_tᵀ u` (`lost_rate`); `None` where a factorisation fails.
    #[allow(clippy::too_many_arguments)]
    fn line(
        &self,
        jac: &nalgebra::SMatrix<f64, 6, N>,
        jt: &Mat,
        u: &[f64; MAX],
        twist: &[f64],
        sigma_min: f64,
        sigma_max: f64,
        band: f64,
        lost_rate: [f64; MAX],
    ) -> Option<LineTerms> {
        let (m, r) = (self.m, self.m - 1);
        // Householder basis W of u⊥: H = I − 2 h hᵀ/(hᵀh), h = u + sign(u_last) e_last, W its
        // first m − 1 columns; K = Wᵀ J_t, and Wᵀ v.
        let mut h = *u;
        h[m - 1] += if u[m - 1] >= 0.0 { 1.0 } else { -1.0 };
        let hh: f64 = h[..m].iter().map(|x| x * x).sum();
        let reflect = |column: &dyn Fn(usize) -> f64, c: usize| {
            let f = 2.0 * (0..m).map(|i| h[i] * column(i)).sum::<f64>() / hh;
            column(c) - f * h[c]
        };
        let mut k: Mat = ZERO;
        for j in 0..N {
            for c in 0..r {
                k[c][j] = reflect(&|i| jt[i][j], c);
            }
        }
        let mut projected = [0.0; 6];
        for c in 0..r {
            projected[c] = reflect(&|i| twist[i], c);
        }
        let lq = Lq::new(&k, r, N)?;
        let regular = lq.solve(&projected[..r])?;
        let (null_basis, null_dim) = lq.null_basis();
        // Θ[k][j] = u₆ · ∂J_j/∂q_k, and the Hessian's scale.
        let mut u6 = [0.0; 6];
        for i in 0..m {
            u6[self.rows[i]] = u[i];
        }
        let (theta, hessian_scale) = theta_and_scale(&Twists::from_jacobian(jac), &u6, &self.in_task);
        let form = null_form::<N>(&theta, |i, c| null_basis[i][c], null_dim);
        let mut turning = [0.0; MAX];
        for kk in 0..N {
            turning[kk] = (0..N).map(|j| theta[kk][j] * regular[j]).sum();
        }
        let mut unit = [0.0; 6];
        unit[..m].copy_from_slice(&u[..m]);
        Some(LineTerms {
            u: unit,
            sigma_min,
            sigma_max,
            band,
            regular,
            lost_rate,
            null_basis,
            null_dim,
            form,
            hessian_scale,
            turning,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random() -> impl FnMut() -> f64 {
        super::super::tests::uniform(12345_u64)
    }

    /// The stack step's cubic coefficient (`κ` by the twists' directional derivatives, `w₀` by
    /// the LQ of `K = Wᵀ J_t`) against the dynamic reading (`ThirdOrder`: the Hessian, the
    /// SVD's `U_r` and the partition's `M`), along the last right singular vector, at the
    /// UR5's elbow and wrist singularities, the Puma's wrist and random configurations of the
    /// UR5 and the Panda.
    #[test]
    fn the_stack_cubic_agrees_with_the_third_order_terms() {
        use crate::catalog;
        let mut next = random();
        let mut cases = vec![
            (catalog::ur5(), vec![0.3, -1.0, 0.0, 0.4, 1.1, 0.2]),
            (catalog::ur5(), vec![0.3, -1.0, 0.7, 0.4, 0.0, 0.2]),
            (catalog::puma560(), vec![0.3, -0.5, 0.7, 0.4, 0.0, 0.2]),
        ];
        for _ in 0..10 {
            cases.push((catalog::ur5(), (0..6).map(|_| 4.0 * next()).collect()));
            cases.push((catalog::panda(), (0..7).map(|_| 3.0 * next()).collect()));
        }
        for (robot, q) in &cases {
            let rows: Vec<usize> = (0..6).collect();
            let stack = Stack::new(robot, &rows);
            let jac = robot.jacobian(q, crate::Frame::Base).unwrap();
            let svd = crate::Svd::new(&DMatrix::from_fn(6, q.len(), |i, j| jac[(i, j)])).unwrap();
            let dir: Vec<f64> = svd.v.column(q.len() - 1).iter().copied().collect();
            let fixed = stack.cubic(q, &dir).expect("a stack reading");
            let (dynamic, _) = super::super::cusp::dynamic_cubic(robot, &rows, q, &dir).unwrap();
            let sign: f64 = (0..6)
                .map(|i| fixed.lost[i] * dynamic.lost[i])
                .sum::<f64>()
                .signum();
            let scale = 1.0 + dynamic.kappa.abs();
            assert!(
                (fixed.kappa - sign * dynamic.kappa).abs() <= 1e-9 * scale,
                "{} at {q:?}: κ {} against {}",
                robot.name(),
                fixed.kappa,
                dynamic.kappa
            );
            assert!(
                (fixed.w0_norm - dynamic.w0_norm).abs() <= 1e-9 * (1.0 + dynamic.w0_norm),
                "{} at {q:?}: |w₀| {} against {}",
                robot.name(),
                fixed.w0_norm,
                dynamic.w0_norm
            );
        }
    }

    /// The Cholesky certificate against nalgebra's smallest eigenvalue, on random Gram matrices
    /// shifted just below and just above it.
    #[test]
    fn the_certificate_agrees_with_the_smallest_eigenvalue() {
        let mut next = random();
        for m in 1..=6 {
            for _ in 0..20 {
                let b = DMatrix::from_fn(m, MAX, |_, _| next());
                let gram = &b * b.transpose();
                let lo = gram.clone().symmetric_eigen().eigenvalues.min();
                let mut g: Mat = ZERO;
                for i in 0..m {
                    for j in 0..m {
                        g[i][j] = gram[(i, j)];
                    }
                }
                assert!(positive_definite_above(&g, m, lo * (1.0 - 1e-6)), "m {m}");
                assert!(!positive_definite_above(&g, m, lo * (1.0 + 1e-6)), "m {m}");
            }
        }
    }
}
