//! Walking a self-motion (THEORY.md §6, §11): a curve of configurations with one tool pose,
//! followed from a singular configuration until a requested task direction lies in the range
//! of J.
//!
//! The walk (its steps, their adaptation, the sign change located by regula falsi) is written
//! once over [`Curve`], the arithmetic of one predictor–corrector step, which comes in two
//! sizes: on stack arrays for chains of up to 7 joints (the batch loop's [`FixedChain`], the
//! stack SVD and LQ: no heap allocation, which the servo relies on), and on nalgebra's dynamic
//! matrices for longer chains and the configurations the fixed-size chain declines.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use super::{newton_floor, TaskMap, NEWTON_STEPS};
use crate::analysis::Tolerances;
use crate::batch::self_motion::{map_jacobian, task_map};
use crate::batch::{ChainPose, FixedChain, Lq, Mat, ZERO};
use crate::error::Result;
use crate::kinematics::Frame;
use crate::model::Robot;
use crate::svd::{SmallSvd, Svd};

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

/// The arithmetic of one walk: its points (configuration, tangent and lost direction, signs
/// continuous, and the regular rows held by the corrector) and one predictor–corrector step.
trait Curve {
    type Point: Clone;
    /// `(q, tangent, lost)` of a point: lengths n, n and m.
    fn parts(point: &Self::Point) -> (&[f64], &[f64], &[f64]);
    /// `point` with the tangent `sign·tangent` (unit, length n).
    fn with_tangent(point: &Self::Point, tangent: &[f64], sign: f64) -> Self::Point;
    /// One predictor–corrector step of length `h` from `point`: Newton's method back onto the
    /// self-motion from `q + h·t` on `U_rᵀ f(q) = 0` (`U_rᵀ` the regular rows at `point`, held
    /// for the whole step: near the curve this set is the curve, since `f` vanishes on it and
    /// `U_rᵀ J` has full rank m − 1), with `tᵀ(q − q_predicted) = 0` fixing where along it, each
    /// iteration the minimum-norm solution of the linearised equations. Returns the corrected
    /// point, its tangent and lost direction signed to continue `point`'s, and `|f|` there
    /// (rounding on an exact self-motion). `None` when Newton's method does not converge or
    /// the configuration stops being singular by the rank tolerance.
    fn step(&self, point: &Self::Point, h: f64) -> Option<(Self::Point, f64)>;
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `‖a − b‖`.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The angle (radians) between the unit vectors `a` and `b`.
fn angle(a: &[f64], b: &[f64]) -> f64 {
    // 2·asin(|a − b|/2): accurate at small angles, where acos of the dot product is not.
    2.0 * (0.5 * distance(a, b)).min(1.0).asin()
}

/// The arc length of the curve between two walk points: their chord, lengthened as the arc of a
/// circle with the angle the tangent turns between them (exact on a circle or a line, and
/// within `chord·θ⁴/2000` of the arc of any smooth curve turning by θ).
fn arc_between<C: Curve>(a: &C::Point, b: &C::Point) -> f64 {
    let ((qa, ta, _), (qb, tb, _)) = (C::parts(a), C::parts(b));
    let chord = distance(qa, qb);
    let half = 0.5 * angle(ta, tb);
    if half > 0.0 {
        chord * half / half.sin()
    } else {
        chord
    }
}

/// Where a walk got to: the point past the sign change of the alignment, the arc walked, the
/// largest map residual met, and the sense (`±1`) of the start tangent it took.
struct Walked<P> {
    end: P,
    arc_length: f64,
    drift: f64,
    sign: f64,
}

impl<P> Walked<P> {
    /// The same walk with its end point mapped by `f`.
    fn map_end<Q>(self, f: impl FnOnce(P) -> Q) -> Walked<Q> {
        Walked {
            end: f(self.end),
            arc_length: self.arc_length,
            drift: self.drift,
            sign: self.sign,
        }
    }
}

/// What a walk on stack arrays found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum OnStack<T> {
    /// The shorter walk.
    Reached(T),
    /// Neither sense gets there.
    Unreached,
    /// The stack arithmetic declines the configuration (the chain's entries too large, a task
    /// of more rows than joints, a stack SVD that does not converge): the dynamic walk decides.
    Declined,
}

impl<T> OnStack<T> {
    /// The same outcome with what was reached mapped by `f`.
    fn map<U>(self, f: impl FnOnce(T) -> U) -> OnStack<U> {
        match self {
            OnStack::Reached(t) => OnStack::Reached(f(t)),
            OnStack::Unreached => OnStack::Unreached,
            OnStack::Declined => OnStack::Declined,
        }
    }
}

/// One sense of a walk under way: its last accepted point, the arc walked to it, the next
/// step's length, the largest map residual met and the alignment at the start.
struct Leg<P> {
    sign: f64,
    point: P,
    walked: f64,
    h: f64,
    drift: f64,
    initial: f64,
    /// Whether the sense has ended: its sign change found, or its step shrunk past the least.
    ended: bool,
}

/// Whether a walk locates the sign change it ends at, or only decides which sense is shorter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Locate {
    /// To the rounding of the step (regula falsi): the end point and the arc.
    Exactly,
    /// Only where the other sense's change falls within the same range of arc: the sense.
    WhereNeeded,
}

/// A sign change of the alignment within the step from `from` (reached after the arc
/// `walked`) to `to`, of length `h`, with the alignment `g` at both ends.
struct Crossing<P> {
    from: P,
    to: P,
    h: f64,
    g: (f64, f64),
    walked: f64,
    drift: f64,
    sign: f64,
}

impl<P: Clone> Crossing<P> {
    /// The least and the greatest arc the change can be at: the walk to the step's ends.
    fn bounds<C: Curve<Point = P>>(&self) -> (f64, f64) {
        (self.walked, self.walked + arc_between::<C>(&self.from, &self.to))
    }

    /// The walk to the change, located within its step (`Locate::Exactly`), or to the end of
    /// the step, its arc the greatest bound (`Locate::WhereNeeded`).
    fn walked<C: Curve<Point = P>>(
        self,
        curve: &C,
        alignment: &dyn Fn(&P) -> f64,
        locate: Locate,
    ) -> Walked<P> {
        if locate == Locate::WhereNeeded {
            return Walked {
                arc_length: self.bounds::<C>().1,
                end: self.to,
                drift: self.drift,
                sign: self.sign,
            };
        }
        let (found, d) = sign_change(curve, &self.from, (self.to, self.h), self.g, alignment);
        Walked {
            arc_length: self.walked + arc_between::<C>(&self.from, &found),
            end: found,
            drift: self.drift.max(d),
            sign: self.sign,
        }
    }
}

/// The walk of [`follow_self_motion`] from `origin` along `±start` (unit) toward the unit task
/// direction `target`, every accepted point inside `within`; `None` where neither sense gets
/// there.
///
/// The two senses advance in turn, the one that has walked less first, and a sense stops once
/// it has walked past the end of the step that holds the other's sign change: the cost is about
/// twice the shorter walk. Each sense's steps do not depend on the other's, and a change is
/// located (regula falsi) where the two senses' steps overlap in arc, so the sense taken is that
/// of walking one sense after the other with every change located (`+start` kept on equal
/// arcs). [`Locate::Exactly`] then locates the chosen sense's change; [`Locate::WhereNeeded`]
/// gives the end of its step.
fn walk<C: Curve>(
    curve: &C,
    origin: &C::Point,
    (start, target): (&[f64], &[f64]),
    within: &dyn Fn(&[f64]) -> bool,
    locate: Locate,
) -> Option<Walked<C::Point>> {
    let alignment = |p: &C::Point| dot(C::parts(p).2, target);
    let mut legs = [1.0, -1.0].map(|sign| {
        let point = C::with_tangent(origin, start, sign);
        Leg {
            sign,
            initial: alignment(&point),
            point,
            walked: 0.0,
            h: WALK_STEP,
            drift: 0.0,
            ended: false,
        }
    });
    let mut found: [Option<Crossing<C::Point>>; 2] = [None, None];
    loop {
        // A sense only goes on while it could still give the shorter walk.
        let open = |k: usize, legs: &[Leg<C::Point>; 2], found: &[Option<Crossing<C::Point>>; 2]| {
            let leg = &legs[k];
            !leg.ended
                && leg.walked < WALK_LENGTH
                && found[1 - k]
                    .as_ref()
                    .is_none_or(|f| leg.walked < f.bounds::<C>().1)
        };
        let k = match (open(0, &legs, &found), open(1, &legs, &found)) {
            (false, false) => break,
            (true, false) => 0,
            (false, true) => 1,
            (true, true) => usize::from(legs[1].walked < legs[0].walked),
        };
        if let Some(crossing) = advance(curve, &mut legs[k], &alignment, within) {
            found[k] = Some(crossing);
        }
    }
    match found {
        [None, None] => None,
        [Some(f), None] | [None, Some(f)] => Some(f.walked(curve, &alignment, locate)),
        [Some(plus), Some(minus)] => {
            let ((plus_lo, plus_hi), (minus_lo, minus_hi)) = (plus.bounds::<C>(), minus.bounds::<C>());
            if plus_hi < minus_lo {
                return Some(plus.walked(curve, &alignment, locate));
            }
            if minus_hi < plus_lo {
                return Some(minus.walked(curve, &alignment, locate));
            }
            let exactly = |c: Crossing<C::Point>| c.walked(curve, &alignment, Locate::Exactly);
            let (plus, minus) = (exactly(plus), exactly(minus));
            // On equal arcs the sense of `+start`.
            Some(if minus.arc_length < plus.arc_length {
                minus
            } else {
                plus
            })
        }
    }
}

/// One try of a step of `leg`: accepted (the leg moves on), refused (its step shortened, or the
/// leg ended where it would fall under the least), or across the sign change of the alignment,
/// which ends the leg and is returned.
fn advance<C: Curve>(
    curve: &C,
    leg: &mut Leg<C::Point>,
    alignment: &dyn Fn(&C::Point) -> f64,
    within: &dyn Fn(&[f64]) -> bool,
) -> Option<Crossing<C::Point>> {
    let (point, h) = (&leg.point, leg.h);
    // A step is taken inside the joint limits, turning by at most WALK_TURN.
    let next = curve
        .step(point, h)
        .filter(|(p, _)| within(C::parts(p).0))
        // A step of length h that moved under h/2 was absorbed by rounding (joint values so
        // large that q + h·t rounds back to q): it fails like any other, so a walk that cannot
        // progress ends instead of stepping in place.
        .filter(|(p, _)| arc_between::<C>(point, p) >= 0.5 * h)
        .map(|next| {
            let ((_, t1, l1), (_, t0, l0)) = (C::parts(&next.0), C::parts(point));
            let turn = angle(t1, t0).max(angle(l1, l0));
            (next, turn)
        });
    let (next, turn) = match next {
        Some((next, turn)) if turn <= WALK_TURN => (next, turn),
        failed => {
            // The turn grows with the step: aim at 80 % of the largest, at least halving.
            leg.h *= failed.map_or(0.5, |(_, turn)| (0.8 * WALK_TURN / turn).min(0.5));
            leg.ended = leg.h < WALK_STEP / 8.0;
            return None;
        }
    };
    leg.drift = leg.drift.max(next.1);
    let g = alignment(&next.0);
    if g * leg.initial <= 0.0 {
        leg.ended = true;
        return Some(Crossing {
            g: (alignment(point), g),
            from: point.clone(),
            to: next.0,
            h,
            walked: leg.walked,
            drift: leg.drift,
            sign: leg.sign,
        });
    }
    leg.walked += arc_between::<C>(point, &next.0);
    leg.point = next.0;
    // Toward 80 % of the largest turn, at most doubling.
    leg.h = (h * (0.8 * WALK_TURN / turn.max(f64::MIN_POSITIVE)).min(2.0)).min(WALK_STEP_MAX);
    None
}

/// The point within the step `(end, h)` of length `h` from `point` at which the alignment
/// changes sign, `(g_lo, g_hi)` its values at `point` and `end` (of the other sign, or zero):
/// regula falsi with the Illinois rule on the bracket, each trial point a corrected step from
/// `point`. Returns the point on the far side of the change and the largest map residual met.
fn sign_change<C: Curve>(
    curve: &C,
    point: &C::Point,
    (end, h): (C::Point, f64),
    (mut g_lo, mut g_hi): (f64, f64),
    alignment: &dyn Fn(&C::Point) -> f64,
) -> (C::Point, f64) {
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
        let Some((p, d)) = curve.step(point, mid) else {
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

/// Walks the self-motion through the singular configuration `q0` (corank 1: a curve of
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
/// Chains of up to 7 joints walk on stack arrays; longer ones, and configurations the
/// fixed-size chain declines (entries past
/// [`MAX_MAGNITUDE`](crate::second_order::MAX_MAGNITUDE)), on dynamic matrices.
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
    follow(robot, rows, q0, (start, target), tol, true)
}

/// [`follow_self_motion`], on stack arrays where `on_stack` and the chain allows, else on
/// dynamic matrices.
fn follow(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    (start, target): (&DVector<f64>, &DVector<f64>),
    tol: &Tolerances,
    on_stack: bool,
) -> Result<Option<Reconfiguration>> {
    fn sized<const N: usize>(
        robot: &Robot,
        rows: &[usize],
        q0: &[f64],
        (start, target): (&[f64], &[f64]),
        tol: &Tolerances,
        within: &dyn Fn(&[f64]) -> bool,
    ) -> OnStack<Walked<DVector<f64>>> {
        let chain = FixedChain::<N>::new(robot);
        walk_on_stack(&chain, rows, q0, (start, target), tol, within, Locate::Exactly)
            .map(|w| w.map_end(|end| DVector::from_column_slice(&end.q)))
    }
    let map = TaskMap::new(robot, rows, q0)?;
    let start = start.normalize();
    let target = target.normalize();
    let within = |q: &[f64]| within_limits(robot, q);
    let terms = (start.as_slice(), target.as_slice());
    let stack = match if on_stack { robot.dof() } else { 0 } {
        1 => sized::<1>(robot, rows, q0, terms, tol, &within),
        2 => sized::<2>(robot, rows, q0, terms, tol, &within),
        3 => sized::<3>(robot, rows, q0, terms, tol, &within),
        4 => sized::<4>(robot, rows, q0, terms, tol, &within),
        5 => sized::<5>(robot, rows, q0, terms, tol, &within),
        6 => sized::<6>(robot, rows, q0, terms, tol, &within),
        7 => sized::<7>(robot, rows, q0, terms, tol, &within),
        _ => OnStack::Declined,
    };
    let walked = match stack {
        OnStack::Reached(walked) => Some(walked),
        OnStack::Unreached => None,
        OnStack::Declined => walk_on_dynamic(map, q0, terms, tol, &within)?,
    };
    let Some(walked) = walked else {
        return Ok(None);
    };
    let tangent = &start * walked.sign;
    finish(
        robot,
        rows,
        q0,
        walked.end,
        (walked.arc_length, walked.drift),
        &target,
        tangent,
    )
    .map(Some)
}

/// Whether `q` lies inside the joint limits of `robot`.
pub(crate) fn within_limits(robot: &Robot, q: &[f64]) -> bool {
    robot
        .joints()
        .iter()
        .zip(q)
        .all(|(joint, &x)| joint.limits.is_none_or(|l| l.lower <= x && x <= l.upper))
}

/// The reconfiguration ending at `end` after the arc `arc_length` (the map's residual at most
/// `pose_drift` on the way), begun along `tangent`, with the rate that then tracks `target`.
fn finish(
    robot: &Robot,
    rows: &[usize],
    q0: &[f64],
    end: DVector<f64>,
    (arc_length, pose_drift): (f64, f64),
    target: &DVector<f64>,
    tangent: DVector<f64>,
) -> Result<Reconfiguration> {
    let j =
        crate::kinematics::Task::Rows(rows.to_vec()).select(&robot.jacobian(end.as_slice(), Frame::Base)?)?;
    let svd = Svd::new(&j)?;
    let m = j.nrows();
    let lost = svd.u.column(m - 1);
    let mut qdot = DVector::zeros(j.ncols());
    for i in 0..m - 1 {
        qdot += svd.v.column(i) * (svd.u.column(i).dot(target) / svd.sigma[i]);
    }
    let joint_travel = &end - DVector::from_column_slice(q0);
    Ok(Reconfiguration {
        tangent,
        residual_alignment: lost.dot(target).abs(),
        q: end,
        joint_travel,
        arc_length,
        pose_drift,
        qdot_after: qdot,
    })
}

/// The sense (`±1`) of the start tangent `start` (normalised here) along which the walk of
/// [`follow_self_motion`] from `q0` (length N) reaches the unit task direction `target`
/// (length m) the shorter way inside `within`. No heap allocation: the servo plans with it.
pub(crate) fn self_motion_sense<const N: usize>(
    chain: &FixedChain<N>,
    rows: &[usize],
    q0: &[f64],
    (start, target): (&[f64], &[f64]),
    tol: &Tolerances,
    within: &dyn Fn(&[f64]) -> bool,
) -> OnStack<f64> {
    if start.len() != N {
        return OnStack::Declined;
    }
    let length = dot(start, start).sqrt();
    let mut unit = [0.0; N];
    for (x, s) in unit.iter_mut().zip(start) {
        *x = s / length;
    }
    walk_on_stack(chain, rows, q0, (&unit, target), tol, within, Locate::WhereNeeded).map(|w| w.sign)
}

/// [`walk`] on [`StackCurve`].
fn walk_on_stack<const N: usize>(
    chain: &FixedChain<N>,
    rows: &[usize],
    q0: &[f64],
    (start, target): (&[f64], &[f64]),
    tol: &Tolerances,
    within: &dyn Fn(&[f64]) -> bool,
    locate: Locate,
) -> OnStack<Walked<StackPoint<N>>> {
    let m = rows.len();
    if m > N || m == 0 || q0.len() != N || start.len() != N || target.len() != m {
        return OnStack::Declined;
    }
    let mut q = [0.0; N];
    q.copy_from_slice(q0);
    let (reference, jac, extent) = chain.pose_jacobian_and_extent(&q);
    if jac[(0, 0)].is_nan() {
        return OnStack::Declined;
    }
    let mut task = [0; 6];
    task[..m].copy_from_slice(rows);
    let mut curve = StackCurve {
        chain,
        rows: task,
        m,
        reference,
        floor: 0.0,
        tol,
    };
    let (_, phi) = task_map(&reference, &reference);
    let Some((origin, sigma_max, _)) = curve.point(q, &map_jacobian(&jac, &phi), None) else {
        return OnStack::Declined;
    };
    curve.floor = newton_floor(sigma_max, extent);
    walk(&curve, &origin, (start, target), within, locate).map_or(OnStack::Unreached, OnStack::Reached)
}

/// A point of [`StackCurve`]'s walk: the first m entries of `lost` and of each of the m − 1
/// rows of `held` (`U_rᵀ`) used.
#[derive(Clone)]
struct StackPoint<const N: usize> {
    q: [f64; N],
    tangent: [f64; N],
    lost: [f64; 6],
    held: [[f64; 6]; 6],
    m: usize,
}

/// The walk's arithmetic on stack arrays for a chain of N joints: the task map of
/// [`task_map`] relative to the pose at `q₀`, the stack SVD of its Jacobian, Newton's steps
/// by the LQ of the held rows and the tangent.
struct StackCurve<'a, const N: usize> {
    chain: &'a FixedChain<N>,
    /// The task rows of `[v; ω]`, the first `m` entries used.
    rows: [usize; 6],
    m: usize,
    reference: ChainPose,
    /// Newton's residual floor ([`newton_floor`] at `q₀`).
    floor: f64,
    tol: &'a Tolerances,
}

impl<const N: usize> StackCurve<'_, N> {
    /// The point at `q` from the map's Jacobian `df` there (all six rows), with `σ₁` and `σ_min`
    /// of its task rows: the tangent (the last right singular vector) and the lost direction
    /// (the last left one) signed to continue `previous` (`(tangent, lost)`), if given. `None`
    /// where the stack SVD does not converge.
    fn point(
        &self,
        q: [f64; N],
        df: &[[f64; N]; 6],
        previous: Option<(&[f64], &[f64])>,
    ) -> Option<(StackPoint<N>, f64, f64)> {
        let m = self.m;
        let svd = SmallSvd::new(|r, c| df[self.rows[r]][c], m, N)?;
        let mut point = StackPoint {
            q,
            tangent: [0.0; N],
            lost: [0.0; 6],
            held: [[0.0; 6]; 6],
            m,
        };
        point.tangent.copy_from_slice(svd.v_column(N - 1));
        point.lost[..m].copy_from_slice(svd.u_column(m - 1));
        if let Some((tangent, lost)) = previous {
            if dot(&point.tangent, tangent) < 0.0 {
                point.tangent.iter_mut().for_each(|x| *x = -*x);
            }
            if dot(&point.lost[..m], lost) < 0.0 {
                point.lost.iter_mut().for_each(|x| *x = -*x);
            }
        }
        for c in 0..m - 1 {
            for i in 0..m {
                point.held[c][i] = svd.u(i, c);
            }
        }
        Some((point, svd.sigma[0], svd.sigma[m - 1]))
    }
}

impl<const N: usize> Curve for StackCurve<'_, N> {
    type Point = StackPoint<N>;

    fn parts(point: &StackPoint<N>) -> (&[f64], &[f64], &[f64]) {
        (&point.q, &point.tangent, &point.lost[..point.m])
    }

    fn with_tangent(point: &StackPoint<N>, tangent: &[f64], sign: f64) -> StackPoint<N> {
        let mut p = point.clone();
        for (t, x) in p.tangent.iter_mut().zip(tangent) {
            *t = x * sign;
        }
        p
    }

    fn step(&self, point: &StackPoint<N>, h: f64) -> Option<(StackPoint<N>, f64)> {
        let (m, rows) = (self.m, &self.rows);
        let r = m - 1;
        let mut q = point.q;
        for j in 0..N {
            q[j] += point.tangent[j] * h;
        }
        let predicted = q;
        // Rows 0..r: the held rows of Df; row r: the tangent.
        let mut system: Mat = ZERO;
        system[r][..N].copy_from_slice(&point.tangent);
        let mut previous = f64::INFINITY;
        for _ in 0..NEWTON_STEPS {
            let (pose, jac) = self.chain.pose_and_jacobian(&q);
            if jac[(0, 0)].is_nan() {
                return None;
            }
            let (full, phi) = task_map(&pose, &self.reference);
            let mut residual = [0.0; 7];
            for c in 0..r {
                residual[c] = (0..m).map(|i| point.held[c][i] * full[rows[i]]).sum();
            }
            let size = residual[..r].iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            let df = map_jacobian(&jac, &phi);
            // Quadratic convergence stalls at rounding: accept a residual that stopped falling
            // within a hundred times the floor.
            if size <= self.floor || (size >= previous && size <= 100.0 * self.floor) {
                let (next, sigma_max, sigma_min) =
                    self.point(q, &df, Some((&point.tangent, &point.lost[..m])))?;
                if sigma_min > self.tol.rank_tolerance(sigma_max, 0.0) {
                    return None;
                }
                let value = (0..m).fold(0.0_f64, |a, i| a.max(full[rows[i]].abs()));
                return Some((next, value));
            }
            previous = size;
            for c in 0..r {
                for j in 0..N {
                    system[c][j] = (0..m).map(|i| point.held[c][i] * df[rows[i]][j]).sum();
                }
            }
            residual[r] = (0..N).map(|j| point.tangent[j] * (q[j] - predicted[j])).sum();
            let step = Lq::new(&system, r + 1, N)?.solve(&residual[..=r])?;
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

/// [`walk`] on [`DynamicCurve`].
fn walk_on_dynamic(
    map: TaskMap<'_>,
    q0: &[f64],
    (start, target): (&[f64], &[f64]),
    tol: &Tolerances,
    within: &dyn Fn(&[f64]) -> bool,
) -> Result<Option<Walked<DVector<f64>>>> {
    let (_, j0) = map.value_and_jacobian(q0)?;
    let svd0 = Svd::new(&j0)?;
    let lost0 = svd0.u.column(svd0.u.ncols() - 1).into_owned();
    let start_v = DVector::from_column_slice(start);
    let origin = WalkPoint::new(DVector::from_column_slice(q0), &svd0, (&start_v, &lost0));
    let curve = DynamicCurve {
        floor: newton_floor(svd0.sigma_max(), map.extent()),
        map,
        tol,
    };
    Ok(walk(&curve, &origin, (start, target), within, Locate::Exactly).map(|w| w.map_end(|end| end.q)))
}

/// A point of [`DynamicCurve`]'s walk, with the regular rows `U_rᵀ` ((m − 1) × m) of the map's
/// Jacobian there.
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

/// The walk's arithmetic on dynamic matrices: the [`TaskMap`], Newton's residual floor, the
/// tolerances whose rank test says the walk is still on the singular set.
struct DynamicCurve<'a> {
    map: TaskMap<'a>,
    floor: f64,
    tol: &'a Tolerances,
}

impl Curve for DynamicCurve<'_> {
    type Point = WalkPoint;

    fn parts(point: &WalkPoint) -> (&[f64], &[f64], &[f64]) {
        (
            point.q.as_slice(),
            point.tangent.as_slice(),
            point.lost.as_slice(),
        )
    }

    fn with_tangent(point: &WalkPoint, tangent: &[f64], sign: f64) -> WalkPoint {
        WalkPoint {
            tangent: DVector::from_column_slice(tangent) * sign,
            ..point.clone()
        }
    }

    fn step(&self, point: &WalkPoint, h: f64) -> Option<(WalkPoint, f64)> {
        let (map, floor) = (&self.map, self.floor);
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
                if svd.sigma_min() > self.tol.rank_tolerance(svd.sigma_max(), 0.0) {
                    return None;
                }
                let next = WalkPoint::new(q, &svd, (&point.tangent, &point.lost));
                return Some((next, value.amax()));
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;
    use nalgebra::{Isometry3, Vector3};

    /// The walk's end and arc length, on stack arrays and on dynamic matrices, against the same
    /// curve traced independently: 4000 points of `f(q) = 0` with `t₀ᵀ(q − q₀) = s`
    /// (Gauss–Newton on all the task rows and that coordinate, `t₀` the start tangent), their
    /// chords summed.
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
        for (target, on_stack) in [
            (u.clone(), true),
            ((&u + &w * 0.5).normalize(), true),
            (u.clone(), false),
            ((&u + &w * 0.5).normalize(), false),
        ] {
            let walk = follow(
                &robot,
                &rows,
                &q0,
                (tangent, &target),
                &Tolerances::default(),
                on_stack,
            )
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
            assert!(
                gap < 1e-9,
                "the walk ends {gap:e} off the traced curve (stack {on_stack})"
            );
            let error = (walk.arc_length - length).abs() / length;
            assert!(
                error < 1e-6,
                "arc {} against the traced {length} (relative {error:e})",
                walk.arc_length
            );
            assert!(walk.residual_alignment < 1e-12, "{}", walk.residual_alignment);
        }
    }

    /// The two senses of a walk are the same walks whichever one `start` points along: started
    /// from `−start`, the walk ends at the same configuration, bit for bit, after the same arc,
    /// begun along the same tangent. On wrist self-motions of the UR5 and the PUMA 560 (θ₅ = 0),
    /// toward the lost direction and a direction half-way off it, on stack arrays and on
    /// dynamic matrices.
    #[test]
    fn the_walk_does_not_depend_on_the_sense_it_is_given() {
        use crate::classification::Classification;
        let rows: Vec<usize> = (0..6).collect();
        let w = DVector::from_vec(vec![0.3, -0.2, 0.5, 0.1, 0.7, -0.4]).normalize();
        let cases = [
            (catalog::ur5(), [0.3, -1.0, 0.7, 0.4, 0.0, 0.2]),
            (catalog::ur5(), [0.1, -0.6, 1.2, -0.8, 0.0, 1.0]),
            (catalog::ur5(), [1.0, -2.0, -1.0, 2.0, 0.0, -0.5]),
            (catalog::puma560(), [0.2, -0.5, 0.4, 0.9, 0.0, -0.3]),
        ];
        let mut walks = 0;
        for (robot, q0) in &cases {
            let analysis = robot.analyze(q0, &crate::AnalysisOptions::default()).unwrap();
            let Classification::SelfMotion { tangent } = &analysis.classification else {
                panic!("{q0:?}: not a self-motion: {}", analysis.classification);
            };
            let u = analysis.singular_directions.column(0).into_owned();
            for target in [u.clone(), (&u + &w * 0.5).normalize()] {
                for on_stack in [true, false] {
                    let walk = |start: &DVector<f64>| {
                        follow(
                            robot,
                            &rows,
                            q0,
                            (start, &target),
                            &Tolerances::default(),
                            on_stack,
                        )
                        .unwrap()
                    };
                    let (ahead, back) = (walk(tangent), walk(&-tangent));
                    assert_eq!(ahead, back, "{q0:?}, stack {on_stack}");
                    walks += usize::from(ahead.is_some());
                }
            }
        }
        assert!(walks >= 12, "only {walks} of 16 walks reached their target");
    }

    /// The sense the servo plans with, its changes located only where both senses' steps
    /// overlap in arc, is the sense of the located walk: 40 UR5 and 40 PUMA 560 wrist
    /// configurations (θ₅ = 0, the other joints random), toward the lost direction and a
    /// direction off it, from either sense of the start tangent, inside the joint limits.
    #[test]
    fn the_planned_sense_is_the_located_walks() {
        use crate::classification::Classification;
        use rand::rngs::StdRng;
        use rand::{Rng, SeedableRng};
        let rows: Vec<usize> = (0..6).collect();
        let tol = Tolerances::default();
        let mut rng = StdRng::seed_from_u64(21);
        let (mut reached, mut unreached) = (0, 0);
        for robot in [catalog::ur5(), catalog::puma560()] {
            let chain = FixedChain::<6>::new(&robot);
            let within = |q: &[f64]| within_limits(&robot, q);
            for _ in 0..40 {
                let mut q0: Vec<f64> = (0..6).map(|_| rng.random_range(-2.5..2.5)).collect();
                q0[4] = 0.0;
                let analysis = robot.analyze(&q0, &crate::AnalysisOptions::default()).unwrap();
                let Classification::SelfMotion { tangent } = &analysis.classification else {
                    continue;
                };
                let u = analysis.singular_directions.column(0).into_owned();
                let w = DVector::from_fn(6, |_, _| rng.random_range(-1.0..1.0)).normalize();
                for target in [u.clone(), (&u + &w * 0.7).normalize()] {
                    for start in [tangent.clone(), -tangent] {
                        let exact = follow(&robot, &rows, &q0, (&start, &target), &tol, true).unwrap();
                        let sense = self_motion_sense(
                            &chain,
                            &rows,
                            &q0,
                            (start.as_slice(), target.as_slice()),
                            &tol,
                            &within,
                        );
                        if let Some(walk) = exact {
                            reached += 1;
                            let expected = walk.tangent.dot(&start).signum();
                            assert_eq!(sense, OnStack::Reached(expected), "{q0:?}");
                        } else {
                            unreached += 1;
                            assert_eq!(sense, OnStack::Unreached, "{q0:?}");
                        }
                    }
                }
            }
        }
        assert!(reached >= 200, "{reached} reached, {unreached} not");
    }

    /// A prismatic joint at 1.8e127 m: a step of 0.02 along the fibre rounds back to the
    /// same configuration. The walk used to step in place forever; it now ends, found or not.
    #[test]
    fn a_walk_that_rounding_absorbs_ends() {
        use crate::analysis::AnalysisOptions;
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
        // The revolute column's vx (1.2e111) is the rounding of positions 1.8e127 m out: the
        // analysis reads both task rows as rounding (rank 0, no self-motion to follow). The
        // walk is asked to follow the prismatic joint, whose task column is exactly zero, as
        // it was when that entry counted.
        let analysis = robot.analyze(&q0, &options).unwrap();
        assert_eq!(analysis.rank, 0, "{:?}", analysis.classification);
        let jacobian = robot.jacobian(&q0, crate::kinematics::Frame::Base).unwrap();
        assert!(rows.iter().all(|&i| jacobian[(i, 1)] == 0.0));
        let tangent = DVector::from_row_slice(&[0.0, 1.0]);
        let (tx, rx) = std::sync::mpsc::channel();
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
}
