//! The task as a map of the joints, and the fibres of its regular rows (THEORY.md §6).
//!
//! "Feasible toward ±u" is judged with the regular rows held: on the fibre
//! `{q : Y(q) = Y(q₀)}`, `Y = U_rᵀ f`, the sides the tool reaches are the signs that
//! `d = uᵀ f` takes. Both need `f` itself, not only its derivatives: [`TaskMap`] is the tool
//! point's position and the rotation vector of `R(q) R(q₀)ᵀ`, restricted to the task rows, whose
//! Jacobian at `q₀` is the geometric Jacobian's rows. [`Fibre`] finds its points by Newton's
//! method; [`follow_self_motion`] walks a curve of configurations with one tool pose.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3};

use crate::analysis::Tolerances;
use crate::error::Result;
use crate::kinematics::Frame;
use crate::model::Robot;
use crate::svd::Svd;

/// The task map `f(q)`: rows (of `[p; φ]`) of the tool point's displacement `p(q) − p(q₀)`
/// and the rotation vector `φ(q) = log(R(q) R(q₀)ᵀ)`, both in the base frame, relative to the
/// pose at the reference configuration `q₀`. `f(q₀) = 0`, and `Df(q₀)` is the geometric
/// Jacobian's task rows. A task that drops angular rows is a map only in this form: the
/// integral of the twist along a path is not a function of `q`.
#[derive(Debug, Clone)]
pub struct TaskMap<'a> {
    robot: &'a Robot,
    rows: Vec<usize>,
    reference: Isometry3<f64>,
}

/// `[a]×`, the cross-product matrix.
fn hat(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The inverse left Jacobian of SO(3) at `φ`: `φ̇ = J_l⁻¹(φ) ω` for `R = exp([φ]×) R₀` turning
/// with base-frame angular velocity `ω`.
pub(crate) fn inverse_left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let p = hat(phi);
    // (1/θ²)(1 − (θ/2) cot(θ/2)), with its series near 0.
    let coefficient = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        (1.0 - 0.5 * theta / (0.5 * theta).tan()) / (theta * theta)
    };
    Matrix3::identity() - p * 0.5 + p * p * coefficient
}

impl<'a> TaskMap<'a> {
    /// The map of `robot` over the task `rows` (each in `0..6`), relative to the pose at `q0`.
    ///
    /// # Errors
    /// The errors of [`Robot::fk`] for a bad `q0`.
    pub fn new(robot: &'a Robot, rows: &[usize], q0: &[f64]) -> Result<Self> {
        Ok(Self {
            robot,
            rows: rows.to_vec(),
            reference: robot.fk(q0)?,
        })
    }

    /// Six rows `[p(q) − p(q₀); φ(q)]` and the rotation vector `φ` for the tool pose `pose`.
    fn full_at(&self, pose: &Isometry3<f64>) -> ([f64; 6], Vector3<f64>) {
        let dp = pose.translation.vector - self.reference.translation.vector;
        let phi = (pose.rotation * self.reference.rotation.inverse()).scaled_axis();
        ([dp.x, dp.y, dp.z, phi.x, phi.y, phi.z], phi)
    }

    /// `f` over the task rows for the tool pose `pose`.
    fn rows_of(&self, pose: &Isometry3<f64>) -> DVector<f64> {
        let (full, _) = self.full_at(pose);
        DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| full[r]))
    }

    /// `f(q)` (length m).
    ///
    /// # Errors
    /// The errors of [`Robot::fk`].
    pub fn value(&self, q: &[f64]) -> Result<DVector<f64>> {
        Ok(self.rows_of(&self.robot.fk(q)?))
    }

    /// `f(q)` and `Df(q)` (m × n): the geometric Jacobian's rows, the angular ones turned by
    /// `J_l⁻¹(φ)`.
    ///
    /// # Errors
    /// The errors of [`Robot::fk`] and [`Robot::jacobian`].
    pub fn value_and_jacobian(&self, q: &[f64]) -> Result<(DVector<f64>, DMatrix<f64>)> {
        // One pass down the chain for both.
        let state = self.robot.chain_state(q)?;
        let (full, phi) = self.full_at(&state.tool);
        let mut j6 = crate::kinematics::base_jacobian(self.robot, &state);
        let turned = inverse_left_jacobian(&phi) * j6.fixed_rows::<3>(3);
        j6.fixed_rows_mut::<3>(3).copy_from(&turned);
        let value = DVector::from_iterator(self.rows.len(), self.rows.iter().map(|&r| full[r]));
        let jac = DMatrix::from_fn(self.rows.len(), j6.ncols(), |i, c| j6[(self.rows[i], c)]);
        Ok((value, jac))
    }
}

/// Newton's iterations at most, and the residual (relative to the task's scale) at which they
/// stop.
pub(crate) const NEWTON_STEPS: usize = 30;
pub(crate) const NEWTON_RTOL: f64 = 1e-14;

/// The fibre `{q : H f(q) = 0}` of the held rows `H f` (`H`: r × m, orthonormal rows) through
/// `q₀`, parametrised by the coordinates `Cᵀ(q − q₀)` along `p = n − r` orthonormal columns `C`
/// (the null basis of `H·Df(q₀)`).
#[derive(Debug, Clone)]
pub struct Fibre<'a> {
    map: TaskMap<'a>,
    held: DMatrix<f64>,
    coordinates: DMatrix<f64>,
    q0: DVector<f64>,
    scale: f64,
}

impl<'a> Fibre<'a> {
    /// The fibre of `map` through `q0` with the rows `held` (r × m) held and `coordinates`
    /// (n × (n − r)) as its parameters; `scale` is the task's length scale (for example `σ_1`),
    /// against which Newton's residual is judged.
    #[must_use]
    pub fn new(
        map: TaskMap<'a>,
        held: DMatrix<f64>,
        coordinates: DMatrix<f64>,
        q0: &[f64],
        scale: f64,
    ) -> Self {
        Self {
            map,
            held,
            coordinates,
            q0: DVector::from_column_slice(q0),
            scale,
        }
    }

    /// The task map.
    #[must_use]
    pub fn map(&self) -> &TaskMap<'a> {
        &self.map
    }

    /// The point `q` of the fibre with `Cᵀ(q − q₀) = offset` (length n − r), by Newton's method
    /// from `q₀ + C·offset`; `None` when it does not converge (the fibre is not a smooth
    /// manifold there, or the offset is too large).
    #[must_use]
    pub fn point(&self, offset: &DVector<f64>) -> Option<DVector<f64>> {
        self.point_from(offset, None)
    }

    /// [`Fibre::point`] with Newton's method started at `start` (default `q₀ + C·offset`).
    #[must_use]
    pub fn point_from(&self, offset: &DVector<f64>, start: Option<DVector<f64>>) -> Option<DVector<f64>> {
        let n = self.q0.len();
        let r = self.held.nrows();
        let mut q = start.unwrap_or_else(|| &self.q0 + &self.coordinates * offset);
        let mut system = DMatrix::zeros(n, n);
        system.rows_mut(r, n - r).copy_from(&self.coordinates.transpose());
        let floor = NEWTON_RTOL * self.scale.max(f64::MIN_POSITIVE);
        let mut previous = f64::INFINITY;
        for _ in 0..NEWTON_STEPS {
            let (value, jac) = self.map.value_and_jacobian(q.as_slice()).ok()?;
            let mut residual = DVector::zeros(n);
            residual.rows_mut(0, r).copy_from(&(&self.held * value));
            let along = self.coordinates.transpose() * (&q - &self.q0) - offset;
            residual.rows_mut(r, n - r).copy_from(&along);
            let size = residual.amax();
            if size <= floor {
                return Some(q);
            }
            // Quadratic convergence stalls at rounding: accept a residual that stopped falling
            // within a hundred times the floor.
            if size >= previous && size <= 100.0 * floor {
                return Some(q);
            }
            previous = size;
            system.rows_mut(0, r).copy_from(&(&self.held * jac));
            let step = system.clone().lu().solve(&residual)?;
            q -= step;
            if !q.iter().all(|x| x.is_finite()) {
                return None;
            }
        }
        None
    }
}

/// Offsets along the fibre at which the self-motion test of `analyze` reads `d` and `σ_min`
/// (joint units: radians, metres): the outer ones of the fibre checks of THEORY.md §6, where a
/// higher-order term that is not a self-motion is largest against the tolerances.
pub const SELF_MOTION_OFFSETS: [f64; 2] = [-2e-2, 2e-2];

/// What the fibre of the regular rows does along one null direction at a singularity with
/// `A = 0` and `κ = 0`.
pub(crate) struct FibreReading {
    /// Whether `d` and `σ_min` stayed at zero at every offset (a self-motion).
    pub stays_singular: bool,
}

/// Traces the fibre of the regular rows `u_r` (m × r columns) through `q0` along the unit null
/// direction `dir` (length n, inside the null basis `null_basis`, n × (n − r)) at
/// [`SELF_MOTION_OFFSETS`], and reports whether `d = uᵀ f` stays at zero (within
/// `zero_tolerance·s²` after its first-order slope `uᵀJ dir`, or the rounding level) and
/// `σ_min` stays under `2 σ_min(q₀) + max(zero_tolerance·|s|, ρ)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn stays_singular(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    u: &DVector<f64>,
    u_r: &DMatrix<f64>,
    null_basis: &DMatrix<f64>,
    dir: &DVector<f64>,
    jacobian: &DMatrix<f64>,
    sigma: (f64, f64),
    zero_tolerance: f64,
    rounding: f64,
) -> Result<FibreReading> {
    let (sigma_min, sigma_max) = sigma;
    let map = TaskMap::new(robot, rows, q0)?;
    let fibre = Fibre::new(map, u_r.transpose(), null_basis.clone(), q0, sigma_max);
    let slope = (u.transpose() * jacobian * dir)[0];
    let coordinates = null_basis.transpose() * dir;
    // Outward on each side, each point's Newton started from the previous one.
    let mut previous: Option<(f64, DVector<f64>)> = None;
    for s in SELF_MOTION_OFFSETS {
        let start = match &previous {
            Some((p, q)) if p.signum() == s.signum() => Some(q + null_basis * (&coordinates * (s - p))),
            _ => None,
        };
        let Some(q) = fibre.point_from(&(&coordinates * s), start) else {
            return Ok(FibreReading {
                stays_singular: false,
            });
        };
        let state = robot.chain_state(q.as_slice())?;
        let d = u.dot(&fibre.map().rows_of(&state.tool));
        let j6 = crate::kinematics::base_jacobian(robot, &state);
        let jac = DMatrix::from_fn(rows.len(), j6.ncols(), |i, c| j6[(rows[i], c)]);
        let smallest = jac.singular_values().min();
        let drift = (d - s * slope).abs();
        let flat = drift <= (zero_tolerance * s * s).max(rounding);
        let singular = smallest <= 2.0 * sigma_min + (zero_tolerance * s.abs()).max(rounding);
        previous = Some((s, q));
        if !(flat && singular) {
            return Ok(FibreReading {
                stays_singular: false,
            });
        }
    }
    Ok(FibreReading { stays_singular: true })
}

/// A reconfiguration along a self-motion: the tool at rest, the joints moved until a requested
/// task direction lies in the range of J (THEORY.md §6, §11).
#[derive(Debug, Clone, PartialEq)]
pub struct Reconfiguration {
    /// The configuration it ends at.
    pub q: DVector<f64>,
    /// `q − q₀`, the joint travel.
    pub joint_travel: DVector<f64>,
    /// Arc length in joint space (radians, metres).
    pub arc_length: f64,
    /// Largest change of the task map `f` along the way (task units), rounding only.
    pub pose_drift: f64,
    /// At the end, the joint rate `J⁺ v` that moves the tool along the requested unit direction
    /// `v` at unit speed, every task row exact (`J⁺`: the pseudo-inverse of rank m − 1).
    pub qdot_after: DVector<f64>,
    /// `|u·v|` at the end: the requested direction's component along the lost one, zero up to
    /// the search's resolution.
    pub residual_alignment: f64,
    /// The unit joint direction (length n) the reconfiguration starts along from `q₀`.
    pub tangent: DVector<f64>,
}

/// Arc-length step of [`follow_self_motion`] and its longest walk each way (radians of joint
/// space for revolute arms).
const WALK_STEP: f64 = 0.02;
const WALK_LENGTH: f64 = 2.0 * std::f64::consts::PI;

/// The last left and right singular vectors of `j` (square, corank 1 along a self-motion).
fn lost_pair(j: &DMatrix<f64>) -> Option<(DVector<f64>, DVector<f64>, Svd)> {
    let svd = Svd::new(j).ok()?;
    let m = j.nrows();
    let u = svd.u.column(m - 1).into_owned();
    let v = svd.v.column(j.ncols() - 1).into_owned();
    Some((u, v, svd))
}

/// One point of the walk: configuration, tangent and lost direction, signs continuous.
struct WalkPoint {
    q: DVector<f64>,
    tangent: DVector<f64>,
    lost: DVector<f64>,
}

/// Newton's method back onto `f(q) = 0` with the pseudo-inverse of rank m − 1 (the map is
/// singular all along a self-motion): it converges on the part of `f` in the range of J, and
/// returns the configuration with `|f|` there (rounding on an exact self-motion; the lost
/// component of `f`, of the order of `σ_min` times the travel, next to one). `None` when it
/// does not converge.
fn correct(map: &TaskMap<'_>, mut q: DVector<f64>, floor: f64) -> Option<(DVector<f64>, f64)> {
    let mut previous = f64::INFINITY;
    for _ in 0..NEWTON_STEPS {
        let (value, jac) = map.value_and_jacobian(q.as_slice()).ok()?;
        let svd = Svd::new(&jac).ok()?;
        let m = jac.nrows();
        let coefficients: Vec<f64> = (0..m - 1).map(|i| svd.u.column(i).dot(&value)).collect();
        let size = coefficients.iter().fold(0.0_f64, |a, c| a.max(c.abs()));
        if size <= floor || (size >= previous && size <= 100.0 * floor) {
            return Some((q, value.amax()));
        }
        previous = size;
        let mut step = DVector::zeros(q.len());
        for (i, c) in coefficients.iter().enumerate() {
            step += svd.v.column(i) * (c / svd.sigma[i]);
        }
        q -= step;
        if !q.iter().all(|x| x.is_finite()) {
            return None;
        }
    }
    None
}

/// Walks the self-motion through the singular configuration `q0` (n = m, corank 1: a curve of
/// configurations with the tool pose of `q0`) from the tangent `±start`, until the requested unit
/// task direction `target` (length m) is orthogonal to the lost direction, that is inside the
/// range of J; the shorter of the two ways that stay inside the joint limits. `None` when
/// neither way gets there within 2π of arc, or the curve is not a self-motion.
///
/// # Errors
/// The errors of [`Robot::fk`] for a bad `q0`.
pub fn follow_self_motion(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    start: &DVector<f64>,
    target: &DVector<f64>,
    tol: &Tolerances,
) -> Result<Option<Reconfiguration>> {
    let map = TaskMap::new(robot, rows, q0)?;
    let (_, j0) = map.value_and_jacobian(q0)?;
    let Some((lost0, _, svd0)) = lost_pair(&j0) else {
        return Ok(None);
    };
    let floor = NEWTON_RTOL * svd0.sigma_max().max(f64::MIN_POSITIVE);
    let target = target.normalize();
    let within = |q: &DVector<f64>| {
        robot
            .joints()
            .iter()
            .zip(q.iter())
            .all(|(joint, &x)| joint.limits.is_none_or(|l| l.lower <= x && x <= l.upper))
    };
    let mut best: Option<Reconfiguration> = None;
    for sign in [1.0, -1.0] {
        let mut point = WalkPoint {
            q: DVector::from_column_slice(q0),
            tangent: start.normalize() * sign,
            lost: lost0.clone(),
        };
        let mut drift = 0.0_f64;
        let mut walked = 0.0;
        let alignment = |p: &WalkPoint| p.lost.dot(&target);
        let initial = alignment(&point);
        // The second sense only matters while it could still give the shorter walk.
        while walked < WALK_LENGTH && best.as_ref().is_none_or(|b| walked < b.arc_length) {
            let Some(next) = step(&map, &point, WALK_STEP, floor, tol) else {
                break;
            };
            if !within(&next.0.q) {
                break;
            }
            drift = drift.max(next.1);
            let g = alignment(&next.0);
            if g * initial <= 0.0 {
                // Bisect the step on the sign of the alignment.
                let (mut lo, mut hi) = (0.0, WALK_STEP);
                let mut found = next.0;
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    let Some((p, d)) = step(&map, &point, mid, floor, tol) else {
                        break;
                    };
                    drift = drift.max(d);
                    if alignment(&p) * initial <= 0.0 {
                        hi = mid;
                        found = p;
                    } else {
                        lo = mid;
                    }
                }
                let arc = walked + hi;
                if best.as_ref().is_none_or(|b| arc < b.arc_length) {
                    best = finish(robot, rows, q0, found, arc, drift, &target)?;
                    if let Some(b) = best.as_mut() {
                        b.tangent = start.normalize() * sign;
                    }
                }
                break;
            }
            walked += WALK_STEP;
            point = next.0;
        }
    }
    Ok(best)
}

/// One predictor–corrector step of length `h` from `point`; the corrected point and the map's
/// residual there. `None` when the corrector fails or the configuration stops being singular.
fn step(
    map: &TaskMap<'_>,
    point: &WalkPoint,
    h: f64,
    floor: f64,
    tol: &Tolerances,
) -> Option<(WalkPoint, f64)> {
    let predicted = &point.q + &point.tangent * h;
    let (q, residual) = correct(map, predicted, floor)?;
    let (_, jac) = map.value_and_jacobian(q.as_slice()).ok()?;
    let (mut lost, mut tangent, svd) = lost_pair(&jac)?;
    if svd.sigma_min() > tol.rank_tolerance(svd.sigma_max(), 0.0) {
        return None;
    }
    if tangent.dot(&point.tangent) < 0.0 {
        tangent.neg_mut();
    }
    if lost.dot(&point.lost) < 0.0 {
        lost.neg_mut();
    }
    Some((WalkPoint { q, tangent, lost }, residual))
}

/// The reconfiguration ending at `end`, with the rate that then tracks `target`.
fn finish(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    end: WalkPoint,
    arc_length: f64,
    pose_drift: f64,
    target: &DVector<f64>,
) -> Result<Option<Reconfiguration>> {
    let j = crate::kinematics::Task::Rows(rows.to_vec())
        .select(&robot.jacobian(end.q.as_slice(), Frame::Base)?)?;
    let Some((lost, _, svd)) = lost_pair(&j) else {
        return Ok(None);
    };
    let m = j.nrows();
    let mut qdot = DVector::zeros(j.ncols());
    for i in 0..m - 1 {
        qdot += svd.v.column(i) * (svd.u.column(i).dot(target) / svd.sigma[i]);
    }
    let joint_travel = &end.q - DVector::from_column_slice(q0);
    Ok(Some(Reconfiguration {
        tangent: DVector::zeros(j.ncols()),
        residual_alignment: lost.dot(target).abs(),
        q: end.q,
        joint_travel,
        arc_length,
        pose_drift,
        qdot_after: qdot,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;

    /// `D³f` along a straight line by central differences of the map, against
    /// [`crate::second_order::Derivatives::map_third_order`], on a task that drops angular rows.
    #[test]
    fn map_third_order_matches_differences_of_the_map() {
        let robot = catalog::ur5();
        let q0 = [0.3, -1.1, 0.7, 0.4, 1.1, 0.2];
        for rows in [
            vec![0, 1, 2, 3, 4],
            vec![0, 2, 4],
            vec![3, 4],
            vec![0, 1, 2, 3, 4, 5],
        ] {
            let map = TaskMap::new(&robot, &rows, &q0).unwrap();
            let dir = DVector::from_vec(vec![0.2, -0.5, 0.3, 0.6, -0.1, 0.4]).normalize();
            let u = DVector::from_fn(rows.len(), |i, _| (i as f64 + 1.0).sin()).normalize();
            let h = 1e-2;
            let d = |s: f64| {
                let q: Vec<f64> = q0.iter().zip(dir.iter()).map(|(a, b)| a + s * b).collect();
                u.dot(&map.value(&q).unwrap())
            };
            let third = |h: f64| (d(2.0 * h) - 2.0 * d(h) + 2.0 * d(-h) - d(-2.0 * h)) / (2.0 * h * h * h);
            // Richardson on the O(h²) error.
            let fd = (4.0 * third(h / 2.0) - third(h)) / 3.0;
            let derivatives = crate::second_order::Derivatives::new(&robot, &q0, rows.clone()).unwrap();
            let analytic = derivatives.map_third_order(&u, &dir);
            assert!(
                (fd - analytic).abs() <= 1e-6 * (1.0 + analytic.abs()),
                "rows {rows:?}: differences {fd}, analytic {analytic}"
            );
        }
    }
}
