//! The arithmetic of the self-motion test of THEORY.md §6 ([`crate::fibre::verdict`]) on stack
//! arrays, for chains of up to 7 joints: Newton's method on the task map from one pass down the
//! chain, `σ_min` bounded from the Gram matrix. The batch loop and
//! [`Robot::analyze`](crate::Robot::analyze) both run it.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Rotation3, SMatrix, UnitQuaternion, Vector3};

use super::chain::{ChainPose, FixedChain};
use super::small::{back_transform, Extremes, Mat, MAX, ZERO};
use crate::fibre::verdict::{verdict, AnalysisDirection, FibrePoint, FibrePoints, FibreVerdict, Thresholds};
use crate::fibre::{inverse_left_jacobian, newton_floor, NEWTON_STEPS};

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

impl<const N: usize> FibreProblem<'_, N> {
    /// The verdict of [`crate::fibre::verdict`] on these stack arrays: along the unit null
    /// direction `dir` with the fibre's curvature `curvature` there, with the band `band ≥ 1`.
    /// Revolute angles beyond eight turns are walked reduced ([`crate::fibre::walked_angle`]).
    pub fn verdict(&self, dir: &[f64; N], curvature: &[f64; N], band: f64) -> FibreVerdict {
        let walked = FibreProblem {
            q0: self.chain.walked(&self.q0),
            ..*self
        };
        let problem = &walked;
        let (reference, jac0, extent) = problem.chain.pose_jacobian_and_extent(&problem.q0);
        if jac0[(0, 0)].is_nan() {
            return FibreVerdict::Uncertain;
        }
        let thresholds = Thresholds {
            sigma_min: problem.sigma.0,
            zero_tolerance: problem.zero_tolerance,
            rounding: problem.rounding,
        };
        if problem.rows.len() == 6 {
            let fibre = StackFibre::<N, 6> {
                problem,
                reference,
                jac0,
                extent,
            };
            verdict(&fibre, dir, curvature, band, &thresholds)
        } else {
            let fibre = StackFibre::<N, 0> {
                problem,
                reference,
                jac0,
                extent,
            };
            verdict(&fibre, dir, curvature, band, &thresholds)
        }
    }
}

/// A [`FibreProblem`] with the pose and Jacobian at `q₀`, for `M` task rows, or any number where
/// `M = 0`: the same operations in the same order, with lengths the compiler knows.
struct StackFibre<'a, const N: usize, const M: usize> {
    problem: &'a FibreProblem<'a, N>,
    reference: ChainPose,
    jac0: SMatrix<f64, 6, N>,
    /// The chain's extent `ℓ` at `q₀`, for Newton's residual floor.
    extent: f64,
}

impl<const N: usize, const M: usize> StackFibre<'_, N, M> {
    fn rows(&self) -> usize {
        if M == 0 {
            self.problem.rows.len()
        } else {
            M
        }
    }
}

impl<const N: usize, const M: usize> FibrePoints for StackFibre<'_, N, M> {
    type Q = [f64; N];

    fn origin(&self) -> [f64; N] {
        self.problem.q0
    }

    fn zeros(&self) -> [f64; N] {
        [0.0; N]
    }

    fn coordinate_count(&self) -> usize {
        self.problem.coordinates.len()
    }

    fn coordinate(&self, c: usize) -> &[f64] {
        &self.problem.coordinates[c]
    }

    fn slope(&self, dir: &[f64]) -> f64 {
        let problem = self.problem;
        let mut slope = 0.0;
        for i in 0..self.rows() {
            slope += problem.u[i]
                * (0..N)
                    .map(|j| self.jac0[(problem.rows[i], j)] * dir[j])
                    .sum::<f64>();
        }
        slope
    }

    /// Newton's method as [`crate::fibre::Fibre::point_from`], with `σ_min` bounded from the
    /// Gram matrix ([`sigma_min_bounds`]).
    fn point(&self, offset: &[f64], start: [f64; N]) -> Option<FibrePoint<[f64; N]>> {
        let problem = self.problem;
        let m = self.rows();
        let r = problem.held.len();
        let ns = problem.coordinates.len();
        let floor = newton_floor(problem.sigma.1, self.extent);
        let mut previous = f64::INFINITY;
        let mut q = start;
        let mut system: Mat = ZERO;
        for c in 0..ns {
            system[r + c][..N].copy_from_slice(&problem.coordinates[c]);
        }
        for _ in 0..NEWTON_STEPS {
            let (pose, jac) = problem.chain.pose_and_jacobian(&q);
            if jac[(0, 0)].is_nan() {
                return None;
            }
            let (full, phi) = task_map(&pose, &self.reference);
            let mut residual = [0.0; MAX];
            for c in 0..r {
                residual[c] = (0..m).map(|i| problem.held[c][i] * full[problem.rows[i]]).sum();
            }
            for c in 0..ns {
                let along: f64 = (0..N)
                    .map(|j| problem.coordinates[c][j] * (q[j] - problem.q0[j]))
                    .sum();
                residual[r + c] = along - offset[c];
            }
            let size = residual[..N].iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            // Quadratic convergence stalls at rounding: accept a residual that stopped falling
            // within a hundred times the floor.
            if size <= floor || (size >= previous && size <= 100.0 * floor) {
                let d: f64 = (0..m).map(|i| problem.u[i] * full[problem.rows[i]]).sum();
                let sigma_min = sigma_min_bounds::<N, M>(&jac, problem.rows)?;
                return Some(FibrePoint { q, d, sigma_min });
            }
            previous = size;
            let df = map_jacobian(&jac, &phi);
            for c in 0..r {
                for j in 0..N {
                    system[c][j] = (0..m).map(|i| problem.held[c][i] * df[problem.rows[i]][j]).sum();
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
}

/// The stack problem of [`crate::fibre::analysis_verdict`] and its verdict (band 1); `None` for
/// chains of more than 7 joints.
pub(crate) fn analysis_problem(along: &AnalysisDirection<'_>) -> Option<FibreVerdict> {
    fn sized<const N: usize>(along: &AnalysisDirection<'_>) -> FibreVerdict {
        let AnalysisDirection {
            robot,
            analysis,
            terms,
            u,
            dir,
            w0,
        } = *along;
        let rows = &analysis.task_rows;
        let u_r = analysis.svd.u.columns(0, analysis.rank);
        let null_basis = &terms.null_basis;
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
        q.copy_from_slice(analysis.q.as_slice());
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
            sigma: (analysis.sigma_min(), analysis.svd.sigma_max()),
            zero_tolerance: terms.zero_tolerance,
            rounding: analysis.derivatives.rounding_level(),
        }
        .verdict(&d, &curvature, 1.0)
    }
    Some(match along.robot.dof() {
        1 => sized::<1>(along),
        2 => sized::<2>(along),
        3 => sized::<3>(along),
        4 => sized::<4>(along),
        5 => sized::<5>(along),
        6 => sized::<6>(along),
        7 => sized::<7>(along),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;
    use crate::classification::Classification;
    use crate::fibre::verdict::general_verdict;
    use crate::AnalysisOptions;

    /// Wrist configurations (the wrist joint `wrist` at zero) of catalog arms: wherever `analyze`
    /// calls them self-motions, the dynamic-matrix arithmetic (the SVD's `σ_min`, another
    /// rotation-vector code, nalgebra's LU) agrees along the tangent.
    #[test]
    fn stack_arithmetic_agrees_with_the_dynamic_one() {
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
                let along = AnalysisDirection {
                    robot: &robot,
                    analysis: &analysis,
                    terms,
                    u: &u,
                    dir: tangent,
                    w0: &terms.third_order.as_ref().unwrap().w0,
                };
                let stack = analysis_problem(&along);
                let dynamic = general_verdict(&along);
                assert_eq!(stack, Some(FibreVerdict::SelfMotion), "{} at {q:?}", robot.name());
                assert_eq!(dynamic, FibreVerdict::SelfMotion, "{} at {q:?}", robot.name());
                compared += 1;
            }
        }
        assert!(compared >= 60, "{compared}");
    }

    /// A direction that leaves the fibre's singular set (the UR5's elbow fold, traced along a
    /// null direction) is not a self-motion in either arithmetic.
    #[test]
    fn a_fold_is_not_a_self_motion() {
        let robot = catalog::ur5();
        let q = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
        let analysis = robot.analyze(&q, &AnalysisOptions::default()).unwrap();
        assert_eq!(analysis.classification.name(), "fold");
        let terms = analysis.singular.as_ref().unwrap();
        let u = analysis.singular_directions.column(0).into_owned();
        let dir = terms.null_basis.column(0).into_owned();
        let flat = nalgebra::DVector::zeros(dir.len());
        let along = AnalysisDirection {
            robot: &robot,
            analysis: &analysis,
            terms,
            u: &u,
            dir: &dir,
            w0: &flat,
        };
        assert_eq!(analysis_problem(&along), Some(FibreVerdict::NotSelfMotion));
        let dynamic = general_verdict(&along);
        assert_eq!(dynamic, FibreVerdict::NotSelfMotion);
    }
}
