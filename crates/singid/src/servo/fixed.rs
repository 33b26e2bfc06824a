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
//!   no heap allocation in the band either, but for the one-time plan of a self-motion.
//!
//! The screen's `σ_min` carries the Gram matrix's rounding error `ε σ_1²/σ_min`, at most
//! `100 ε σ_1` outside the band (`σ_min > 1e-2 σ_1`), far inside [`SCREEN_MARGIN`]; inside it
//! `σ_min = ‖J_tᵀ u‖` is accurate to `ε σ_1²/σ_{m−1}`. Within [`SCREEN_MARGIN`] of the band's
//! edge, at corank ≥ 2, for a one-row task and where the fixed-size chain declines a
//! configuration (entries past [`MAX_MAGNITUDE`](crate::second_order::MAX_MAGNITUDE)), the
//! servo's general path (a full SVD) decides.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::fmt;
use std::sync::Arc;

use crate::analysis::ROUNDING_RTOL;
use crate::batch::{back_transform, theta_and_scale, Extremes, FixedChain, Mat, Twists, MAX, ZERO};
use crate::model::Robot;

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
    /// The general path decides.
    General,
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

/// The stack step of one robot and task.
pub(super) trait FixedStep: Send + Sync {
    /// At `q` (finite, length n), for the task twist `twist` (length m) and the band of
    /// relative width `band`: writes the exact rate into `qdot` (length n) outside the band
    /// ([`Fixed::Regular`]), or returns the corank-1 band's terms, or leaves it to the general
    /// path.
    fn step(&self, q: &[f64], twist: &[f64], band: f64, qdot: &mut [f64]) -> Fixed;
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
    pub(super) fn step(&self, q: &[f64], twist: &[f64], band: f64, qdot: &mut [f64]) -> Fixed {
        self.0
            .as_ref()
            .map_or(Fixed::General, |s| s.step(q, twist, band, qdot))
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
    fn step(&self, q: &[f64], twist: &[f64], band: f64, qdot: &mut [f64]) -> Fixed {
        let m = self.m;
        let jac = self.chain.jacobian(q);
        // ρ = ROUNDING_RTOL · ‖J₆‖_F, the floor of the band (`rounding_level`); NaN where the
        // chain declined the configuration.
        let rounding = ROUNDING_RTOL * jac.norm();
        let mut jt: Mat = ZERO;
        for i in 0..m {
            for j in 0..N {
                jt[i][j] = jac[(self.rows[i], j)];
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
        let width = |sigma1: f64| (band * sigma1).max(rounding);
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
        // One lost direction: σ_{m−1} clearly outside the band.
        let outer = band * (1.0 + SCREEN_MARGIN);
        if m < 2 || extremes.count_below(outer * outer / trace) != 1 {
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

impl<const N: usize> TaskChain<N> {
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
        // A = Qᵀ Θ_sym Q.
        let mut tq: Mat = ZERO;
        for i in 0..N {
            for c in 0..null_dim {
                tq[i][c] = (0..N)
                    .map(|j| 0.5 * (theta[i][j] + theta[j][i]) * null_basis[j][c])
                    .sum();
            }
        }
        let mut form: Mat = ZERO;
        for a in 0..null_dim {
            for b in 0..null_dim {
                form[a][b] = (0..N).map(|i| null_basis[i][a] * tq[i][b]).sum();
            }
        }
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

/// The Householder QR `Jᵀ = H_0 ⋯ H_{m−1} [R; 0]` of an m × n matrix `J` (`m ≤ n ≤ 7`) of
/// full row rank, that is the LQ factorisation `J = [Rᵀ 0] Qᵀ`: the minimum-norm solutions of
/// `J x = v` and the null space of `J`, backward stable (relative error `ε κ(J)`, where the
/// normal equations' is `ε κ(J)²`).
struct Lq {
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
    fn new(j: &Mat, m: usize, n: usize) -> Option<Self> {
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

    /// `H_0 ⋯ H_{m−1} x`, the last reflector first.
    fn apply(&self, x: &mut [f64; MAX]) {
        for c in (0..self.m).rev() {
            let f: f64 = (c..self.n).map(|i| self.w[c][i] * x[i]).sum();
            for i in c..self.n {
                x[i] -= f * self.w[c][i];
            }
        }
    }

    /// The minimum-norm `x` (n entries) of `J x = v` (`v` of length m): `H [R⁻ᵀ v; 0]`; `None`
    /// where it is not finite.
    fn solve(&self, v: &[f64]) -> Option<[f64; MAX]> {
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
    fn null_basis(&self) -> (Mat, usize) {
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
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn random() -> impl FnMut() -> f64 {
        super::super::tests::uniform(12345_u64)
    }

    /// The LQ's minimum-norm solution against `Jᵀ (J Jᵀ)⁻¹ v` by nalgebra's LU, and its null
    /// basis against `J` (orthonormal, annihilated), on random full-rank matrices of every shape.
    #[test]
    fn lq_solves_and_spans_the_null_space() {
        let mut next = random();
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
                let vm = DVector::from_column_slice(&v);
                let expected = jm.transpose() * (&jm * jm.transpose()).lu().solve(&vm).unwrap();
                let got = DVector::from_column_slice(&x[..n]);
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
