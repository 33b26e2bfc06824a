//! The self-motion test of THEORY.md §6 on stack arrays, for chains of up to 7 joints: the fibre
//! of the held regular rows traced by Newton's method at
//! [`SELF_MOTION_OFFSETS`](crate::fibre::SELF_MOTION_OFFSETS), with `d = uᵀ f` and `σ_min` read
//! at each point. [`Robot::analyze`](crate::Robot::analyze) and the batch loop both call it; the
//! general-size [`crate::fibre`] code decides only for longer chains and where this one is
//! uncertain.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SMatrix, UnitQuaternion, Vector3};

use super::chain::{ChainPose, FixedChain};
use super::small::{back_transform, Extremes, Mat, MAX, ZERO};
use crate::fibre::{inverse_left_jacobian, NEWTON_RTOL, NEWTON_STEPS, SELF_MOTION_OFFSETS};
use crate::model::Robot;

/// What the fibre does along one null direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FibreVerdict {
    /// `d` and `σ_min` stayed at zero at every offset: a self-motion.
    SelfMotion,
    /// They did not (or Newton's method did not converge): not a self-motion.
    NotSelfMotion,
    /// A reading fell inside the decision band: the general code decides.
    Uncertain,
}

/// The singular configuration whose fibre is traced, in the frame of one task.
#[derive(Debug, Clone, Copy)]
pub struct FibreProblem<'a, const N: usize> {
    /// The robot's chain.
    pub chain: &'a FixedChain<N>,
    /// Task rows of `[v; ω]` (m of them).
    pub rows: &'a [usize],
    /// The singular configuration `q₀`.
    pub q0: [f64; N],
    /// The lost direction `u` (first m entries, unit).
    pub u: [f64; MAX],
    /// The held regular directions: r orthonormal rows of length m spanning `u⊥`.
    pub held: &'a [[f64; MAX]],
    /// An orthonormal basis of the null space of `K`: `n − r` columns of length N.
    pub coordinates: &'a [[f64; N]],
    /// `σ_min` and `σ_1` of the task Jacobian at `q₀`.
    pub sigma: (f64, f64),
    /// The zero tolerance of `A`, `c` and `T₀`.
    pub zero_tolerance: f64,
    /// The rounding level `ρ` of the kinematics.
    pub rounding: f64,
}

/// `f(q)` over all six rows for the pose `pose`, relative to `reference`: the tool point's
/// displacement and the rotation vector of `R R₀ᵀ`.
pub(crate) fn task_map(pose: &ChainPose, reference: &ChainPose) -> ([f64; 6], Vector3<f64>) {
    let (r, r0) = (&pose.rotation, &reference.rotation);
    // (R R₀ᵀ)[i][j] = Σ_k R[i][k] R₀[j][k], with `rotation[k]` column k.
    let m = Matrix3::from_fn(|i, j| (0..3).map(|k| r[k][i] * r0[k][j]).sum());
    let phi = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m)).scaled_axis();
    let p = pose.position;
    let p0 = reference.position;
    (
        [p[0] - p0[0], p[1] - p0[1], p[2] - p0[2], phi.x, phi.y, phi.z],
        phi,
    )
}

/// `Df(q)` over all six rows (rows of the result) from the geometric Jacobian `jac` at `q` and
/// the rotation vector `φ` of [`task_map`] there: the Jacobian's rows, the angular ones turned
/// by `J_l⁻¹(φ)`.
#[inline]
pub(crate) fn map_jacobian<const N: usize>(jac: &SMatrix<f64, 6, N>, phi: &Vector3<f64>) -> [[f64; N]; 6] {
    let turn = inverse_left_jacobian(phi);
    let mut df = [[0.0; N]; 6];
    for j in 0..N {
        let w = Vector3::new(jac[(3, j)], jac[(4, j)], jac[(5, j)]);
        let t = turn * w;
        for i in 0..3 {
            df[i][j] = jac[(i, j)];
            df[i + 3][j] = t[i];
        }
    }
    df
}

/// Solves `a x = b` (size `K ≤ MAX`, a constant so that the loops unroll) by Gaussian
/// elimination with partial pivoting; `None` for a zero pivot or a non-finite solution.
fn solve<const K: usize>(mut a: Mat, mut b: [f64; MAX]) -> Option<[f64; MAX]> {
    let k = K;
    for col in 0..k {
        let pivot = (col..k).fold(col, |best, i| {
            if a[i][col].abs() > a[best][col].abs() {
                i
            } else {
                best
            }
        });
        if a[pivot][col] == 0.0 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for i in (col + 1)..k {
            let f = a[i][col] / a[col][col];
            for j in col..k {
                a[i][j] -= f * a[col][j];
            }
            b[i] -= f * b[col];
        }
    }
    let mut x = [0.0; MAX];
    for i in (0..k).rev() {
        let s: f64 = b[i] - ((i + 1)..k).map(|j| a[i][j] * x[j]).sum::<f64>();
        x[i] = s / a[i][i];
    }
    x[..k].iter().all(|v| v.is_finite()).then_some(x)
}

/// Bounds `(lower, upper)` on the smallest singular value of the task rows of `jac`: the Gram
/// matrix's smallest eigenvalue less its rounding, and `‖xᵀJ_t‖` for its computed unit
/// eigenvector `x` (any unit vector gives an upper bound). `None` for a zero or non-finite
/// Jacobian.
/// `M` is `rows.len()` where the caller knows it at compile time (the loops unroll), 0 otherwise.
fn sigma_min_bounds<const N: usize, const M: usize>(
    jac: &SMatrix<f64, 6, N>,
    rows: &[usize],
) -> Option<(f64, f64)> {
    let m = if M == 0 { rows.len() } else { M };
    let mut g: Mat = ZERO;
    let mut trace = 0.0;
    for i in 0..m {
        for k in 0..=i {
            let s: f64 = (0..N).map(|j| jac[(rows[i], j)] * jac[(rows[k], j)]).sum();
            g[i][k] = s;
            g[k][i] = s;
        }
        trace += g[i][i];
    }
    if !(trace.is_finite() && trace > 0.0) {
        return None;
    }
    for row in &mut g[..m] {
        for x in &mut row[..m] {
            *x /= trace;
        }
    }
    let mut reduced = g;
    let extremes = Extremes::new(&mut reduced, m);
    let lo = extremes.smallest_of_gram();
    // The scaled Gram matrix's entries are at most 1: forming it and reducing it moves its
    // eigenvalues by at most a few (m N + m) ε.
    let error = 4.0 * (m * N + m) as f64 * f64::EPSILON;
    let lower = ((lo - error).max(0.0) * trace).sqrt();
    let x = extremes.eigenvector(lo, f64::EPSILON * 1e-3, 3)?;
    let mut x = back_transform(|i, j| reduced[i][j], m, &x);
    let norm = x[..m].iter().map(|v| v * v).sum::<f64>().sqrt();
    for v in &mut x[..m] {
        *v /= norm;
    }
    let mut upper2 = 0.0;
    for j in 0..N {
        let s: f64 = (0..m).map(|i| x[i] * jac[(rows[i], j)]).sum();
        upper2 += s * s;
    }
    // The product's own rounding, a few ε ‖J_t‖.
    let upper = upper2.sqrt() + 4.0 * N as f64 * f64::EPSILON * trace.sqrt();
    upper.is_finite().then_some((lower, upper))
}

/// `value ≤ tolerance` judged with the band `band ≥ 1`: `Some` where `value` lies outside
/// `(tolerance/band, tolerance·band]`, or where `band = 1`.
fn within(value: f64, tolerance: f64, band: f64) -> Option<bool> {
    if value <= tolerance / band {
        Some(true)
    } else if value > tolerance * band {
        Some(false)
    } else {
        None
    }
}

impl<const N: usize> FibreProblem<'_, N> {
    /// The fibre point with coordinates `offset` along `coordinates`, by Newton's method from
    /// `start` (as [`crate::fibre::Fibre::point_from`]), with its pose and Jacobian; `None`
    /// where it does not converge.
    fn point<const M: usize>(
        &self,
        reference: &ChainPose,
        offset: &[f64; MAX],
        start: [f64; N],
    ) -> Option<([f64; N], [f64; 6], SMatrix<f64, 6, N>)> {
        let m = if M == 0 { self.rows.len() } else { M };
        let r = self.held.len();
        let ns = self.coordinates.len();
        let floor = NEWTON_RTOL * self.sigma.1.max(f64::MIN_POSITIVE);
        let mut previous = f64::INFINITY;
        let mut q = start;
        let mut system: Mat = ZERO;
        for c in 0..ns {
            system[r + c][..N].copy_from_slice(&self.coordinates[c]);
        }
        for _ in 0..NEWTON_STEPS {
            let (pose, jac) = self.chain.pose_and_jacobian(&q);
            if jac[(0, 0)].is_nan() {
                return None;
            }
            let (full, phi) = task_map(&pose, reference);
            let mut residual = [0.0; MAX];
            for c in 0..r {
                residual[c] = (0..m).map(|i| self.held[c][i] * full[self.rows[i]]).sum();
            }
            for c in 0..ns {
                let along: f64 = (0..N).map(|j| self.coordinates[c][j] * (q[j] - self.q0[j])).sum();
                residual[r + c] = along - offset[c];
            }
            let size = residual[..N].iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            // Quadratic convergence stalls at rounding: accept a residual that stopped falling
            // within a hundred times the floor.
            if size <= floor || (size >= previous && size <= 100.0 * floor) {
                return Some((q, full, jac));
            }
            previous = size;
            let df = map_jacobian(&jac, &phi);
            for c in 0..r {
                for j in 0..N {
                    system[c][j] = (0..m).map(|i| self.held[c][i] * df[self.rows[i]][j]).sum();
                }
            }
            let step = solve::<N>(system, residual)?;
            for j in 0..N {
                q[j] -= step[j];
            }
            if !q.iter().all(|x| x.is_finite()) {
                return None;
            }
        }
        None
    }

    /// Traces the fibre along the unit null direction `dir` at the self-motion offsets and
    /// reads whether `d` stays within `zero_tolerance·s²` of its first-order slope `uᵀJ dir`
    /// (or the rounding level) and `σ_min` under `2 σ_min(q₀) + max(zero_tolerance·|s|, ρ)`, as
    /// the general test does. `band ≥ 1` widens each comparison into an uncertain band
    /// (`analyze` passes 1, the batch loop more, so that it defers to `analyze` where rounding
    /// could tell them apart); with `band > 1` a Newton failure is uncertain too. `curvature` is
    /// the fibre's second-order term `w₀` along `dir` ([`crate::ThirdOrder::w0`], orthogonal to
    /// the null space; zeros where unknown): each point's Newton iteration starts from the
    /// fibre's Taylor polynomial `q₀ + s dir + ½ s² w₀`, stepped from the previous point on its
    /// side.
    pub fn verdict(&self, dir: &[f64; N], curvature: &[f64; N], band: f64) -> FibreVerdict {
        if self.rows.len() == 6 {
            self.verdict_of::<6>(dir, curvature, band)
        } else {
            self.verdict_of::<0>(dir, curvature, band)
        }
    }

    /// [`FibreProblem::verdict`] for `M` task rows, or any number where `M = 0`: the same
    /// operations in the same order, with lengths the compiler knows.
    #[inline]
    fn verdict_of<const M: usize>(&self, dir: &[f64; N], curvature: &[f64; N], band: f64) -> FibreVerdict {
        let m = if M == 0 { self.rows.len() } else { M };
        let (reference, jac0) = self.chain.pose_and_jacobian(&self.q0);
        if jac0[(0, 0)].is_nan() {
            return FibreVerdict::Uncertain;
        }
        let mut slope = 0.0;
        for i in 0..m {
            slope += self.u[i] * (0..N).map(|j| jac0[(self.rows[i], j)] * dir[j]).sum::<f64>();
        }
        let ns = self.coordinates.len();
        let mut along = [0.0; MAX];
        for c in 0..ns {
            along[c] = (0..N).map(|j| self.coordinates[c][j] * dir[j]).sum();
        }
        let failed = if band > 1.0 {
            FibreVerdict::Uncertain
        } else {
            FibreVerdict::NotSelfMotion
        };
        let mut previous: Option<(f64, [f64; N])> = None;
        for s in SELF_MOTION_OFFSETS {
            // Outward on each side, each point's Newton started from the previous one.
            let (base, p) = match previous {
                Some((p, q)) if p.signum() == s.signum() => (q, p),
                _ => (self.q0, 0.0),
            };
            let mut start = base;
            for j in 0..N {
                start[j] += 0.5 * (s * s - p * p) * curvature[j];
            }
            for c in 0..ns {
                for j in 0..N {
                    start[j] += self.coordinates[c][j] * (along[c] * (s - p));
                }
            }
            let mut offset = [0.0; MAX];
            for c in 0..ns {
                offset[c] = along[c] * s;
            }
            let Some((q, full, jac)) = self.point::<M>(&reference, &offset, start) else {
                return failed;
            };
            let d: f64 = (0..m).map(|i| self.u[i] * full[self.rows[i]]).sum();
            let Some((lower, upper)) = sigma_min_bounds::<N, M>(&jac, self.rows) else {
                return failed;
            };
            let flat = within(
                (d - s * slope).abs(),
                (self.zero_tolerance * s * s).max(self.rounding),
                band,
            );
            let limit = 2.0 * self.sigma.0 + (self.zero_tolerance * s.abs()).max(self.rounding);
            let singular = match (within(upper, limit, band), within(lower, limit, band)) {
                (Some(true), _) => Some(true),
                (_, Some(false)) => Some(false),
                _ => None,
            };
            match (flat, singular) {
                (Some(false), _) | (_, Some(false)) => return FibreVerdict::NotSelfMotion,
                (Some(true), Some(true)) => previous = Some((s, q)),
                _ => return FibreVerdict::Uncertain,
            }
        }
        FibreVerdict::SelfMotion
    }
}

/// The verdict of [`FibreProblem::verdict`] (band 1) for `analyze`'s terms: `u` (length m),
/// the held directions `u_r` (m × r), the null basis (n × (n − r)) and `(dir, w0)`, the unit
/// null direction and the fibre's curvature along it ([`crate::ThirdOrder`]);
/// [`FibreVerdict::Uncertain`] for chains of more than 7 joints.
#[allow(clippy::too_many_arguments)]
pub(crate) fn analysis_verdict(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    u: &DVector<f64>,
    u_r: &DMatrix<f64>,
    null_basis: &DMatrix<f64>,
    (dir, w0): (&DVector<f64>, &DVector<f64>),
    sigma: (f64, f64),
    zero_tolerance: f64,
    rounding: f64,
) -> FibreVerdict {
    type Terms<'a> = (
        &'a DVector<f64>,
        &'a DMatrix<f64>,
        &'a DMatrix<f64>,
        &'a DVector<f64>,
        &'a DVector<f64>,
    );
    fn sized<const N: usize>(
        robot: &Robot,
        rows: &[usize],
        q0: &[f64],
        terms: Terms<'_>,
        sigma: (f64, f64),
        tolerances: (f64, f64),
    ) -> FibreVerdict {
        let (u, u_r, null_basis, dir, w0) = terms;
        let chain = FixedChain::<N>::new(robot);
        let mut held = [[0.0; MAX]; MAX];
        for (c, row) in held.iter_mut().enumerate().take(u_r.ncols()) {
            for i in 0..rows.len() {
                row[i] = u_r[(i, c)];
            }
        }
        let mut coordinates = [[0.0; N]; N];
        for (c, col) in coordinates.iter_mut().enumerate().take(null_basis.ncols()) {
            for j in 0..N {
                col[j] = null_basis[(j, c)];
            }
        }
        let mut uu = [0.0; MAX];
        uu[..rows.len()].copy_from_slice(u.as_slice());
        let mut q = [0.0; N];
        q.copy_from_slice(q0);
        let mut d = [0.0; N];
        d.copy_from_slice(dir.as_slice());
        let mut curvature = [0.0; N];
        curvature.copy_from_slice(w0.as_slice());
        FibreProblem {
            chain: &chain,
            rows,
            q0: q,
            u: uu,
            held: &held[..u_r.ncols()],
            coordinates: &coordinates[..null_basis.ncols()],
            sigma,
            zero_tolerance: tolerances.0,
            rounding: tolerances.1,
        }
        .verdict(&d, &curvature, 1.0)
    }
    let terms = (u, u_r, null_basis, dir, w0);
    let tolerances = (zero_tolerance, rounding);
    match robot.dof() {
        1 => sized::<1>(robot, rows, q0, terms, sigma, tolerances),
        2 => sized::<2>(robot, rows, q0, terms, sigma, tolerances),
        3 => sized::<3>(robot, rows, q0, terms, sigma, tolerances),
        4 => sized::<4>(robot, rows, q0, terms, sigma, tolerances),
        5 => sized::<5>(robot, rows, q0, terms, sigma, tolerances),
        6 => sized::<6>(robot, rows, q0, terms, sigma, tolerances),
        7 => sized::<7>(robot, rows, q0, terms, sigma, tolerances),
        _ => FibreVerdict::Uncertain,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::rounding_level;
    use crate::catalog;
    use crate::classification::Classification;
    use crate::AnalysisOptions;

    /// Wrist configurations (the wrist joint `wrist` at zero) of catalog arms: wherever `analyze`
    /// calls them self-motions, the general-size test, an independent implementation (dynamic
    /// matrices, the SVD's `σ_min`, another rotation-vector code), agrees along the tangent.
    #[test]
    fn stack_test_agrees_with_the_general_one() {
        let mut compared = 0;
        for (robot, wrist) in [
            (catalog::ur5(), 4),
            (catalog::puma560(), 4),
            (catalog::iiwa14(), 5),
        ] {
            let n = robot.dof();
            for s in 0..40 {
                let mut q: Vec<f64> = (0..n)
                    .map(|j| ((s * 7 + j * 3) as f64 * 0.37).sin() * 2.0)
                    .collect();
                q[wrist] = 0.0;
                let analysis = robot.analyze(&q, &AnalysisOptions::default()).unwrap();
                let Classification::SelfMotion { tangent } = &analysis.classification else {
                    continue;
                };
                let terms = analysis.singular.as_ref().unwrap();
                let u = analysis.singular_directions.column(0).into_owned();
                let u_r = analysis.svd.u.columns(0, analysis.rank).into_owned();
                let sigma = (analysis.sigma_min(), analysis.svd.sigma_max());
                let rounding = rounding_level(&analysis.derivatives.jacobian6);
                let fixed = analysis_verdict(
                    &robot,
                    &analysis.task_rows,
                    &q,
                    &u,
                    &u_r,
                    &terms.null_basis,
                    (tangent, &terms.third_order.as_ref().unwrap().w0),
                    sigma,
                    terms.zero_tolerance,
                    rounding,
                );
                let general = crate::fibre::stays_singular(
                    &robot,
                    &analysis.task_rows,
                    &q,
                    &u,
                    &u_r,
                    &terms.null_basis,
                    tangent,
                    &analysis.jacobian,
                    sigma,
                    terms.zero_tolerance,
                    rounding,
                )
                .unwrap();
                assert_eq!(fixed, FibreVerdict::SelfMotion, "{} at {q:?}", robot.name());
                assert!(general.stays_singular, "{} at {q:?}", robot.name());
                compared += 1;
            }
        }
        assert!(compared >= 60, "{compared}");
    }

    /// A direction that leaves the fibre's singular set (the UR5's elbow fold, traced along a
    /// null direction) is not a self-motion for either test.
    #[test]
    fn a_fold_is_not_a_self_motion() {
        let robot = catalog::ur5();
        let q = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
        let analysis = robot.analyze(&q, &AnalysisOptions::default()).unwrap();
        assert_eq!(analysis.classification.name(), "fold");
        let terms = analysis.singular.as_ref().unwrap();
        let u = analysis.singular_directions.column(0).into_owned();
        let u_r = analysis.svd.u.columns(0, analysis.rank).into_owned();
        let dir = terms.null_basis.column(0).into_owned();
        let verdict = analysis_verdict(
            &robot,
            &analysis.task_rows,
            &q,
            &u,
            &u_r,
            &terms.null_basis,
            (&dir, &DVector::zeros(dir.len())),
            (analysis.sigma_min(), analysis.svd.sigma_max()),
            terms.zero_tolerance,
            rounding_level(&analysis.derivatives.jacobian6),
        );
        assert_eq!(verdict, FibreVerdict::NotSelfMotion);
    }
}
