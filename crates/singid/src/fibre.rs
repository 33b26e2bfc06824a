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

/// Arc-length steps of [`follow_self_motion`] (radians of joint space for revolute arms): the
/// first and shortest one, the longest one, and the longest walk each way.
const WALK_STEP: f64 = 0.02;
const WALK_STEP_MAX: f64 = 0.32;
const WALK_LENGTH: f64 = 2.0 * std::f64::consts::PI;

/// The largest turn (radians) of the tangent or of the lost direction that one walk step
/// accepts: below it the alignment `lost·target` changes by at most this much per step, so a
/// step cannot pass over two of its sign changes unnoticed unless they are this close.
const WALK_TURN: f64 = 0.1;

/// One point of the walk: configuration, tangent and lost direction, signs continuous, and the
/// regular rows `U_rᵀ` ((m − 1) × m) of the map's Jacobian there.
#[derive(Clone)]
struct WalkPoint {
    q: DVector<f64>,
    tangent: DVector<f64>,
    lost: DVector<f64>,
    held: DMatrix<f64>,
}

impl WalkPoint {
    /// The point at `q` from the SVD of the map's Jacobian there, the signs of the tangent and
    /// the lost direction following `previous` (`(tangent, lost)`).
    fn new(q: DVector<f64>, svd: &Svd, previous: (&DVector<f64>, &DVector<f64>)) -> Self {
        let m = svd.u.ncols();
        let mut lost = svd.u.column(m - 1).into_owned();
        let mut tangent = svd.v.column(svd.v.ncols() - 1).into_owned();
        if tangent.dot(previous.0) < 0.0 {
            tangent.neg_mut();
        }
        if lost.dot(previous.1) < 0.0 {
            lost.neg_mut();
        }
        Self {
            q,
            tangent,
            lost,
            held: svd.u.columns(0, m - 1).transpose(),
        }
    }
}

/// What every step of one walk shares: the task map, Newton's residual floor, the tolerances
/// whose rank test says the walk is still on the singular set.
struct Walker<'a> {
    map: TaskMap<'a>,
    floor: f64,
    tol: &'a Tolerances,
}

/// Newton's method back onto the self-motion from `point.q + h·point.tangent`: on
/// `U_rᵀ f(q) = 0` (`U_rᵀ` the regular rows at `point`, held for the whole step: near the curve
/// this set is the curve, since `f` vanishes on it and `U_rᵀ J` has full rank m − 1), with
/// `tᵀ(q − q_predicted) = 0` fixing where along it, each step the minimum-norm solution of the
/// linearised equations. Returns the configuration, `|f|` there (rounding on an exact
/// self-motion) and the SVD of the map's Jacobian there. `None` when it does not converge.
fn correct(walker: &Walker<'_>, point: &WalkPoint, h: f64) -> Option<(DVector<f64>, f64, Svd)> {
    let (map, floor) = (&walker.map, walker.floor);
    let mut q = &point.q + &point.tangent * h;
    let predicted = q.clone();
    let (n, r) = (q.len(), point.held.nrows());
    let mut system = DMatrix::zeros(r + 1, n);
    system.row_mut(r).copy_from(&point.tangent.transpose());
    let mut previous = f64::INFINITY;
    for _ in 0..NEWTON_STEPS {
        let (value, jac) = map.value_and_jacobian(q.as_slice()).ok()?;
        let held = &point.held * &value;
        let size = held.amax();
        if size <= floor || (size >= previous && size <= 100.0 * floor) {
            let svd = Svd::new(&jac).ok()?;
            return Some((q, value.amax(), svd));
        }
        previous = size;
        system.rows_mut(0, r).copy_from(&(&point.held * &jac));
        let mut residual = DVector::zeros(r + 1);
        residual.rows_mut(0, r).copy_from(&held);
        residual[r] = point.tangent.dot(&(&q - &predicted));
        // Minimum norm through the QR of the transpose: Sᵀ = Q R, S·x = b ⇒ x = Q R⁻ᵀ b.
        let qr = system.transpose().qr();
        let y = qr.r().transpose().solve_lower_triangular(&residual)?;
        q -= qr.q() * y;
        if !q.iter().all(|x| x.is_finite()) {
            return None;
        }
    }
    None
}

/// The angle (radians) between the unit vectors `a` and `b`.
fn angle(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    // 2·asin(|a − b|/2): accurate at small angles, where acos of the dot product is not.
    2.0 * (0.5 * (a - b).norm()).min(1.0).asin()
}

/// The arc length of the curve between two walk points: their chord, lengthened as the arc of a
/// circle with the angle the tangent turns between them (exact on a circle or a line, and
/// within `chord·θ⁴/2000` of the arc of any smooth curve turning by θ).
fn arc_between(a: &WalkPoint, b: &WalkPoint) -> f64 {
    let chord = (&b.q - &a.q).norm();
    let half = 0.5 * angle(&a.tangent, &b.tangent);
    if half > 0.0 {
        chord * half / half.sin()
    } else {
        chord
    }
}

/// Walks the self-motion through the singular configuration `q0` (n = m, corank 1: a curve of
/// configurations with the tool pose of `q0`) from the tangent `±start`, until the requested unit
/// task direction `target` (length m) is orthogonal to the lost direction, that is inside the
/// range of J; the shorter of the two ways that stay inside the joint limits. `None` when
/// neither way gets there within 2π of arc, or the curve is not a self-motion.
///
/// The walk is a predictor–corrector with its step adapted (from 0.02, within 0.02/8 … 0.32) so
/// that the tangent and the lost direction turn by at most a tenth of a radian per step; a step
/// that turns them more is retried shorter, as is one that fails to converge, leaves the
/// singular set, leaves the joint limits or moves less than half its length (rounding absorbed
/// it). The sign change of the alignment `lost·target` is then located within the last step by
/// regula falsi (Illinois), to the rounding of the step.
/// The arc length adds up each step's chord, lengthened as a circular arc by the angle the
/// tangent turns over it.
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
    let svd0 = Svd::new(&j0)?;
    let start = start.normalize();
    let lost0 = svd0.u.column(svd0.u.ncols() - 1).into_owned();
    let origin = WalkPoint::new(DVector::from_column_slice(q0), &svd0, (&start, &lost0));
    let walker = Walker {
        floor: NEWTON_RTOL * svd0.sigma_max().max(f64::MIN_POSITIVE),
        map,
        tol,
    };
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
            tangent: &start * sign,
            ..origin.clone()
        };
        let mut drift = 0.0_f64;
        let mut walked = 0.0;
        let mut h = WALK_STEP;
        let alignment = |p: &WalkPoint| p.lost.dot(&target);
        let initial = alignment(&point);
        // The second sense only matters while it could still give the shorter walk.
        while walked < WALK_LENGTH && best.as_ref().is_none_or(|b| walked < b.arc_length) {
            // A step is taken inside the joint limits, turning by at most WALK_TURN.
            let next = step(&walker, &point, h)
                .filter(|(p, _)| within(&p.q))
                // A step of length h that moved under h/2 was absorbed by rounding (joint
                // values so large that q + h·t rounds back to q): it fails like any other, so
                // a walk that cannot progress ends instead of stepping in place.
                .filter(|(p, _)| arc_between(&point, p) >= 0.5 * h)
                .map(|next| {
                    let turn = angle(&next.0.tangent, &point.tangent).max(angle(&next.0.lost, &point.lost));
                    (next, turn)
                });
            let (next, turn) = match next {
                Some((next, turn)) if turn <= WALK_TURN => (next, turn),
                failed => {
                    // The turn grows with the step: aim at 80 % of the largest, at least halving.
                    h *= failed.map_or(0.5, |(_, turn)| (0.8 * WALK_TURN / turn).min(0.5));
                    if h < WALK_STEP / 8.0 {
                        break;
                    }
                    continue;
                }
            };
            drift = drift.max(next.1);
            let g = alignment(&next.0);
            if g * initial <= 0.0 {
                let (found, d) =
                    sign_change(&walker, &point, (next.0, h), (alignment(&point), g), &alignment);
                drift = drift.max(d);
                let arc = walked + arc_between(&point, &found);
                if best.as_ref().is_none_or(|b| arc < b.arc_length) {
                    best = finish(robot, rows, q0, found, arc, drift, &target)?;
                    if let Some(b) = best.as_mut() {
                        b.tangent = &start * sign;
                    }
                }
                break;
            }
            walked += arc_between(&point, &next.0);
            point = next.0;
            // Toward 80 % of the largest turn, at most doubling.
            h = (h * (0.8 * WALK_TURN / turn.max(f64::MIN_POSITIVE)).min(2.0)).min(WALK_STEP_MAX);
        }
    }
    Ok(best)
}

/// The point within the step `(end, h)` of length `h` from `point` at which the alignment
/// changes sign, `(g_lo, g_hi)` its values at `point` and `end` (of the other sign, or zero):
/// regula falsi with the Illinois rule on the bracket, each trial point a corrected step from
/// `point`. Returns the point on the far side of the change and the largest map residual met.
fn sign_change(
    walker: &Walker<'_>,
    point: &WalkPoint,
    (end, h): (WalkPoint, f64),
    (mut g_lo, mut g_hi): (f64, f64),
    alignment: &dyn Fn(&WalkPoint) -> f64,
) -> (WalkPoint, f64) {
    let (mut lo, mut hi) = (0.0, h);
    let mut found = end;
    let mut drift = 0.0_f64;
    // Which end moved last, to halve the stale one's value (Illinois).
    let mut last = 0_i8;
    for _ in 0..60 {
        if g_hi == 0.0 || hi - lo <= 4.0 * f64::EPSILON * hi {
            break;
        }
        let secant = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        // Inside the bracket, away from its ends by rounding at least.
        let mid = if secant > lo && secant < hi {
            secant
        } else {
            0.5 * (lo + hi)
        };
        if mid <= lo || mid >= hi {
            break;
        }
        let Some((p, d)) = step(walker, point, mid) else {
            break;
        };
        drift = drift.max(d);
        let g = alignment(&p);
        if g * g_hi >= 0.0 {
            hi = mid;
            g_hi = g;
            found = p;
            if last == 1 {
                g_lo *= 0.5;
            }
            last = 1;
        } else {
            lo = mid;
            g_lo = g;
            if last == -1 {
                g_hi *= 0.5;
            }
            last = -1;
        }
    }
    (found, drift)
}

/// One predictor–corrector step of length `h` from `point`; the corrected point and the map's
/// residual there. `None` when the corrector fails or the configuration stops being singular.
fn step(walker: &Walker<'_>, point: &WalkPoint, h: f64) -> Option<(WalkPoint, f64)> {
    let (q, residual, svd) = correct(walker, point, h)?;
    if svd.sigma_min() > walker.tol.rank_tolerance(svd.sigma_max(), 0.0) {
        return None;
    }
    Some((WalkPoint::new(q, &svd, (&point.tangent, &point.lost)), residual))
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
    let svd = Svd::new(&j)?;
    let m = j.nrows();
    let lost = svd.u.column(m - 1);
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

    /// The walk's end and arc length against the same curve traced independently: 4000 points
    /// of `f(q) = 0` with `t₀ᵀ(q − q₀) = s` (Gauss–Newton on all the task rows and that
    /// coordinate, `t₀` the start tangent), their chords summed.
    #[test]
    fn the_walk_ends_on_the_curve_and_measures_its_arc() {
        use crate::classification::Classification;
        let robot = catalog::ur5();
        let rows: Vec<usize> = (0..6).collect();
        let q0 = [0.3, -1.0, 0.7, 0.4, 0.0, 0.2];
        let analysis = robot.analyze(&q0, &crate::AnalysisOptions::default()).unwrap();
        let Classification::SelfMotion { tangent } = &analysis.classification else {
            panic!("not a self-motion: {}", analysis.classification);
        };
        let u = analysis.singular_directions.column(0).into_owned();
        let w = DVector::from_vec(vec![0.3, -0.2, 0.5, 0.1, 0.7, -0.4]).normalize();
        let map = TaskMap::new(&robot, &rows, &q0).unwrap();
        let origin = DVector::from_column_slice(&q0);
        for target in [u.clone(), (&u + &w * 0.5).normalize()] {
            let walk = follow_self_motion(&robot, &rows, &q0, tangent, &target, &Tolerances::default())
                .unwrap()
                .expect("a reconfiguration");
            let t0 = &walk.tangent;
            let on_curve = |s: f64, mut q: DVector<f64>| {
                for _ in 0..20 {
                    let (value, jac) = map.value_and_jacobian(q.as_slice()).unwrap();
                    let mut system = DMatrix::zeros(7, 6);
                    system.rows_mut(0, 6).copy_from(&jac);
                    system.row_mut(6).copy_from(&t0.transpose());
                    let mut residual = DVector::zeros(7);
                    residual.rows_mut(0, 6).copy_from(&value);
                    residual[6] = t0.dot(&(&q - &origin)) - s;
                    if residual.amax() < 1e-15 {
                        break;
                    }
                    q -= system.svd(true, true).solve(&residual, 1e-12).unwrap();
                }
                q
            };
            let end = t0.dot(&walk.joint_travel);
            let points = 4000;
            let mut previous = origin.clone();
            let mut length = 0.0;
            for i in 1..=points {
                let s = end * f64::from(i) / f64::from(points);
                let p = on_curve(s, &previous + &walk.joint_travel / f64::from(points));
                length += (&p - &previous).norm();
                previous = p;
            }
            let gap = (&previous - &walk.q).amax();
            assert!(gap < 1e-9, "the walk ends {gap:e} off the traced curve");
            let error = (walk.arc_length - length).abs() / length;
            assert!(
                error < 1e-6,
                "arc {} against the traced {length} (relative {error:e})",
                walk.arc_length
            );
            assert!(walk.residual_alignment < 1e-12, "{}", walk.residual_alignment);
        }
    }

    /// A prismatic joint at 1.8e127 m: a step of 0.02 along the self-motion rounds back to the
    /// same configuration. The walk used to step in place forever; it now ends, found or not.
    #[test]
    fn a_walk_that_rounding_absorbs_ends() {
        use crate::analysis::AnalysisOptions;
        use crate::classification::Classification;
        use crate::model::{Joint, JointKind};
        use nalgebra::{Quaternion, Translation3, UnitQuaternion};
        let pose = |t: [f64; 3], [x, y, z, w]: [f64; 4]| {
            Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
            )
        };
        let joints = vec![
            Joint::new(
                "joint1",
                JointKind::Revolute,
                pose(
                    [std::f64::consts::PI, 0.0, 0.0],
                    [0.217_724_490_700_952_82, 0.0, 0.0, 0.976_010_269_489_522_7],
                ),
                Vector3::z(),
                None,
            )
            .unwrap(),
            Joint::new(
                "joint2",
                JointKind::Prismatic,
                pose(
                    [
                        0.817_110_012_887_779_1,
                        0.867_723_343_273_759_6,
                        0.627_197_265_625,
                    ],
                    [
                        2.710_933_217_147_416_4e-183,
                        1.170_898_314_510_591_4e-183,
                        0.396_512_524_671_788_05,
                        0.918_029_312_047_499_3,
                    ],
                ),
                Vector3::z(),
                None,
            )
            .unwrap(),
        ];
        let robot = Robot::new(
            "absorbed",
            joints,
            pose(
                [0.0, 0.0, 1.819_824_218_75],
                [0.0, 0.0, 3.123_134_213_065_011e-125, 1.0],
            ),
        )
        .unwrap()
        .with_tool(pose(
            [2.885_986_328_125, 3.074_218_75, 3.183_160_086_880_742e-28],
            [
                0.005_817_800_931_244_867,
                0.008_677_735_443_783_386,
                0.110_785_423_731_393_29,
                0.993_789_434_431_936_2,
            ],
        ))
        .unwrap();
        let q0 = [-0.000_244_140_625, 1.783_886_751_732_141_8e127];
        let rows = vec![0, 5];
        let options = AnalysisOptions {
            task: Some(crate::kinematics::Task::Rows(rows.clone())),
            ..AnalysisOptions::default()
        };
        let analysis = robot.analyze(&q0, &options).unwrap();
        let Classification::SelfMotion { tangent } = &analysis.classification else {
            panic!("expected a self-motion, got {:?}", analysis.classification);
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let tangent = tangent.clone();
        std::thread::spawn(move || {
            for target in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [0.6, 0.8]] {
                let target = DVector::from_row_slice(&target);
                let walk = follow_self_motion(&robot, &rows, &q0, &tangent, &target, &Tolerances::default());
                tx.send(walk.map(|w| w.is_some())).unwrap();
            }
        });
        for _ in 0..5 {
            // Termination, not speed: a walk that ends takes milliseconds.
            let walk = rx
                .recv_timeout(std::time::Duration::from_secs(120))
                .expect("the walk did not end");
            assert!(walk.is_ok(), "{walk:?}");
        }
    }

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
