//! The self-motion test of THEORY.md §6, written once over the arithmetic of a fibre point: the
//! fibre of the held regular rows traced by Newton's method at [`SELF_MOTION_OFFSETS`], with
//! `d = uᵀ f` and `σ_min` read at each point. The stack arrays of
//! [`crate::batch::self_motion`] run it for chains of up to 7 joints (the batch loop and
//! `analyze`), the dynamic matrices of [`GeneralFibre`] beyond.

use nalgebra::{DMatrix, DVector};

use super::{walked_angle, Fibre, TaskMap, SELF_MOTION_OFFSETS};
use crate::analysis::{Analysis, SingularTerms};
use crate::batch::self_motion::analysis_problem;
use crate::model::{JointKind, Robot};

/// What the fibre does along one null direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FibreVerdict {
    /// `d` and `σ_min` stayed at zero at every offset: a self-motion.
    SelfMotion,
    /// They did not (or Newton's method did not converge): not a self-motion.
    NotSelfMotion,
    /// A reading fell inside the decision band (never with band 1): `analyze` decides.
    Uncertain,
}

/// A point of the fibre and what the test reads there.
pub(crate) struct FibrePoint<Q> {
    /// The configuration (length n).
    pub q: Q,
    /// `d = uᵀ f(q)`.
    pub d: f64,
    /// Bounds `(lower, upper)` on `σ_min` of the task Jacobian at `q` (equal where it is
    /// computed by an SVD).
    pub sigma_min: (f64, f64),
}

/// The arithmetic of the fibre `{q : U_rᵀ f(q) = 0}` of one singular configuration `q₀`.
pub(crate) trait FibrePoints {
    /// A joint vector (length n).
    type Q: AsRef<[f64]> + AsMut<[f64]> + Clone;
    /// `q₀`.
    fn origin(&self) -> Self::Q;
    /// A joint vector of zeros.
    fn zeros(&self) -> Self::Q;
    /// The number `p` of the fibre's coordinates.
    fn coordinate_count(&self) -> usize;
    /// Column `c` (length n) of the orthonormal null basis `C` the fibre is parametrised by.
    fn coordinate(&self, c: usize) -> &[f64];
    /// `d`'s first-order slope `uᵀ J(q₀) dir` along the joint direction `dir`.
    fn slope(&self, dir: &[f64]) -> f64;
    /// The point with `Cᵀ(q − q₀) = offset` (length p), by Newton's method from `start`, and
    /// its readings; `None` where Newton's method does not converge.
    fn point(&self, offset: &[f64], start: Self::Q) -> Option<FibrePoint<Self::Q>>;
}

/// The thresholds the readings are judged against.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Thresholds {
    /// `σ_min` of the task Jacobian at `q₀`.
    pub sigma_min: f64,
    /// The zero tolerance of `A`, `c` and `T₀`.
    pub zero_tolerance: f64,
    /// The rounding level `ρ` of the kinematics.
    pub rounding: f64,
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

/// Traces the fibre along the unit null direction `dir` (length n) at the self-motion offsets
/// and reads whether `d` stays within `zero_tolerance·s²` of its first-order slope `uᵀJ dir`
/// (or the rounding level) and `σ_min` under `2 σ_min(q₀) + max(zero_tolerance·|s|, ρ)`.
/// `band ≥ 1` widens each comparison into an uncertain band (`analyze` passes 1, the batch loop
/// more, so that it defers to `analyze` where rounding could tell them apart); with `band > 1`
/// a Newton failure is uncertain too. `curvature` is the fibre's second-order term `w₀` along
/// `dir` ([`crate::ThirdOrder::w0`], orthogonal to the null space; zeros where unknown): each
/// point's Newton iteration starts from the fibre's Taylor polynomial `q₀ + s dir + ½ s² w₀`,
/// stepped from the previous point on its side.
#[inline]
pub(crate) fn verdict<F: FibrePoints>(
    fibre: &F,
    dir: &[f64],
    curvature: &[f64],
    band: f64,
    thresholds: &Thresholds,
) -> FibreVerdict {
    let slope = fibre.slope(dir);
    let ns = fibre.coordinate_count();
    // The coordinates of `dir` (p ≤ n of them, in a joint vector's first entries).
    let mut along = fibre.zeros();
    for c in 0..ns {
        along.as_mut()[c] = fibre.coordinate(c).iter().zip(dir).map(|(a, b)| a * b).sum();
    }
    let along = along.as_ref();
    let failed = if band > 1.0 {
        FibreVerdict::Uncertain
    } else {
        FibreVerdict::NotSelfMotion
    };
    let mut previous: Option<(f64, F::Q)> = None;
    let mut offset = fibre.zeros();
    for s in SELF_MOTION_OFFSETS {
        // Outward on each side, each point's Newton started from the previous one.
        let (mut start, p) = match previous.take() {
            Some((p, q)) if p.signum() == s.signum() => (q, p),
            _ => (fibre.origin(), 0.0),
        };
        let x = start.as_mut();
        for (xj, wj) in x.iter_mut().zip(curvature) {
            *xj += 0.5 * (s * s - p * p) * wj;
        }
        for (c, &a) in along[..ns].iter().enumerate() {
            for (xj, cj) in x.iter_mut().zip(fibre.coordinate(c)) {
                *xj += cj * (a * (s - p));
            }
        }
        for (o, &a) in offset.as_mut().iter_mut().zip(&along[..ns]) {
            *o = a * s;
        }
        let Some(point) = fibre.point(&offset.as_ref()[..ns], start) else {
            return failed;
        };
        let (lower, upper) = point.sigma_min;
        let flat = within(
            (point.d - s * slope).abs(),
            (thresholds.zero_tolerance * s * s).max(thresholds.rounding),
            band,
        );
        let limit =
            2.0 * thresholds.sigma_min + (thresholds.zero_tolerance * s.abs()).max(thresholds.rounding);
        let singular = match (within(upper, limit, band), within(lower, limit, band)) {
            (Some(true), _) => Some(true),
            (_, Some(false)) => Some(false),
            _ => None,
        };
        match (flat, singular) {
            (Some(false), _) | (_, Some(false)) => return FibreVerdict::NotSelfMotion,
            (Some(true), Some(true)) => previous = Some((s, point.q)),
            _ => return FibreVerdict::Uncertain,
        }
    }
    FibreVerdict::SelfMotion
}

/// The fibre in dynamic matrices, for chains of any length: [`Fibre`]'s Newton iteration on the
/// [`TaskMap`], `d` from the map and `σ_min` from the SVD of the task Jacobian at each point.
pub(crate) struct GeneralFibre<'a> {
    robot: &'a Robot,
    rows: &'a [usize],
    fibre: Fibre<'a>,
    u: &'a DVector<f64>,
    jacobian: &'a DMatrix<f64>,
}

impl FibrePoints for GeneralFibre<'_> {
    type Q = Vec<f64>;

    fn origin(&self) -> Vec<f64> {
        self.fibre.q0.as_slice().to_vec()
    }

    fn zeros(&self) -> Vec<f64> {
        vec![0.0; self.fibre.q0.len()]
    }

    fn coordinate_count(&self) -> usize {
        self.fibre.coordinates.ncols()
    }

    fn coordinate(&self, c: usize) -> &[f64] {
        let n = self.fibre.q0.len();
        &self.fibre.coordinates.as_slice()[c * n..(c + 1) * n]
    }

    fn slope(&self, dir: &[f64]) -> f64 {
        (self.u.transpose() * self.jacobian * DVector::from_column_slice(dir))[0]
    }

    fn point(&self, offset: &[f64], start: Vec<f64>) -> Option<FibrePoint<Vec<f64>>> {
        let q = self.fibre.point_from(
            &DVector::from_column_slice(offset),
            Some(DVector::from_vec(start)),
        )?;
        let state = self.robot.local_chain_state(q.as_slice()).ok()?;
        let d = self.u.dot(&self.fibre.map().rows_of(&state.tool));
        let j6 = crate::kinematics::base_jacobian(self.robot, &state);
        let jac = DMatrix::from_fn(self.rows.len(), j6.ncols(), |i, c| j6[(self.rows[i], c)]);
        let smallest = jac.singular_values().min();
        Some(FibrePoint {
            q: q.as_slice().to_vec(),
            d,
            sigma_min: (smallest, smallest),
        })
    }
}

/// A unit null direction of `analyze`'s singular configuration, with what the test reads of it.
#[derive(Clone, Copy)]
pub(crate) struct AnalysisDirection<'a> {
    /// The robot analysed.
    pub robot: &'a Robot,
    /// The analysis (Jacobian, SVD, rank, task rows, rounding level).
    pub analysis: &'a Analysis,
    /// Its singular terms (the null basis, the zero tolerance).
    pub terms: &'a SingularTerms,
    /// The lost direction `u` (length m).
    pub u: &'a DVector<f64>,
    /// The unit null direction (length n).
    pub dir: &'a DVector<f64>,
    /// The fibre's curvature `w₀` along it ([`crate::ThirdOrder`]).
    pub w0: &'a DVector<f64>,
}

/// [`verdict`] (band 1) along `along`: on stack arrays for chains of up to 7 joints, in dynamic
/// matrices beyond.
pub(crate) fn analysis_verdict(along: &AnalysisDirection<'_>) -> FibreVerdict {
    analysis_problem(along).unwrap_or_else(|| general_verdict(along))
}

/// [`analysis_verdict`] in dynamic matrices, whatever the chain's length.
pub(crate) fn general_verdict(along: &AnalysisDirection<'_>) -> FibreVerdict {
    let (robot, analysis, terms) = (along.robot, along.analysis, along.terms);
    let thresholds = Thresholds {
        sigma_min: analysis.sigma_min(),
        zero_tolerance: terms.zero_tolerance,
        rounding: analysis.derivatives.rounding_level(),
    };
    // Revolute angles beyond eight turns walked reduced (`walked_angle`).
    let q0: Vec<f64> = robot
        .joints()
        .iter()
        .zip(analysis.q.iter())
        .map(|(joint, &q)| match joint.kind {
            JointKind::Revolute => walked_angle(q),
            JointKind::Prismatic => q,
        })
        .collect();
    let Ok(map) = TaskMap::new(robot, &analysis.task_rows, &q0) else {
        return FibreVerdict::NotSelfMotion;
    };
    let u_r = analysis.svd.u.columns(0, analysis.rank);
    let fibre = GeneralFibre {
        robot,
        rows: &analysis.task_rows,
        fibre: Fibre::new(
            map,
            u_r.transpose(),
            terms.null_basis.clone(),
            &q0,
            analysis.svd.sigma_max(),
        ),
        u: along.u,
        jacobian: &analysis.jacobian,
    };
    verdict(
        &fibre,
        along.dir.as_slice(),
        along.w0.as_slice(),
        1.0,
        &thresholds,
    )
}
