//! Sampled joint trajectories against the singular sets: where a trajectory crosses, touches or
//! comes near a singular configuration, and whether its tool path can pass through there
//! (THEORY.md §4–§6).
//!
//! The trajectory is the polyline through its samples: between samples `a` and `b` the joints
//! move on the straight segment `q(s) = q_a + s (q_b − q_a)`, `s ∈ [0, 1]`.
//!
//! **Between samples.** Each segment is cut into pieces until every piece is either *clear*
//! (`σ_min` stays above the rank tolerance on it, by the bound below), lies on the singular set
//! at both ends, or is no longer than [`TrajectoryOptions::resolution`]. By Weyl's inequality
//! `σ_min(J(s)) ≥ σ_min(J(e)) − ‖J(s) − J(e)‖₂` from either end `e` of a piece, and
//! `‖J(s) − J(e)‖ ≤ g_e |s − e| + ½ G (s − e)²` with `g_e = ‖∂J/∂s‖_F` at the end (from the
//! kinematic Hessian) and `G` an allowance for `‖∂²J/∂s²‖`: `G = CURVATURE_ALLOWANCE · n · h ·
//! ℓ²` with `h` the task Hessian's scale (the largest `‖∂J/∂q_k‖_F` at the two ends) and `ℓ` the
//! piece's joint-space length. A piece is clear when the two ends' bounds cover it. Pieces longer
//! than [`TrajectoryOptions::max_step`] are always cut. `G` is an estimate, not a proof: two sign
//! changes of `det J` closer than the resolution, or a dip that the allowance underestimates,
//! can still be missed. A segment that needs more than [`TrajectoryOptions::max_pieces`] pieces
//! is not searched further and is reported in [`TrajectoryReport::unresolved`], which fails the
//! check ([`TrajectoryReport::passes`]).
//!
//! **Events**, on the refined points: a *crossing* is a sign change of `det J` (square tasks),
//! located by bisection on the piece; a *touch* is a stretch of points on the singular set
//! without or with a sign change across it, or a local minimum of `σ_min/σ_1` that golden-section
//! minimisation on the neighbouring pieces brings under the rank tolerance (any task); a *near
//! approach* is a local minimum under the near-singular threshold that is not singular. Each
//! crossing and touch is analysed ([`Robot::analyze`]) at its located configuration `q*`.
//!
//! **Verdict** ([`Passage`]). At `q*` the trajectory's joint velocity `q̇` (the difference
//! quotient of its segment) gives the regular task rates `Ẏ = K q̇`. Since `uᵀJ(q*) = 0` the tool
//! path is tangent there to the image of the singular set; it passes through only if
//! `d̈ = 0` is possible, i.e. `A q̇_s² + B q̇_s + C = 0` has a real root (§4): feasible, else
//! infeasible (every joint motion through `q*` with this `Ẏ` turns the tool back toward `f`).
//! Redundant arms: `q̇_s` a vector, a root exists unless `A` is definite and
//! `C − ¼ Bᵀ A⁻¹ B` has its sign. Two-sided singularities are feasible; self-motions, degenerate
//! and corank ≥ 2 points, and folds where the tool stops (`Ẏ = 0`) are undecided.

use nalgebra::{DMatrix, DVector, Matrix6xX};

use crate::analysis::{rounding_level, symmetric_eigen, Analysis, AnalysisOptions};
use crate::classification::Classification;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::escape::acceleration_roots;
use crate::kinematics::{base_hessian, base_jacobian};
use crate::model::Robot;
use crate::second_order::symmetric_part;

/// `σ_min/σ_1` at or under which a point counts as lying exactly on the singular set (rounding
/// of a configuration located to machine precision): `det J` has no sign there.
pub const ON_SET_RTOL: f64 = 1e-10;

/// Factor of the allowance `G` for `‖∂²J/∂s²‖` in the clearance bound (module docs).
pub const CURVATURE_ALLOWANCE: f64 = 2.0;

/// `‖Ẏ‖ ≤ TOOL_STOPS_RTOL · σ_1 · ‖q̇‖`: the tool stops at the crossing (the paper's case).
pub const TOOL_STOPS_RTOL: f64 = 1e-9;

/// Options of [`Robot::check_trajectory`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryOptions {
    /// The analysis options at each located configuration; its near-singular threshold is the
    /// near-approach threshold and its rank tolerance decides what is singular.
    pub analysis: AnalysisOptions,
    /// Shortest piece (joint-space Euclidean length, radians and metres) into which a segment is
    /// cut; default `1e-3`. Two crossings closer than this can be missed.
    pub resolution: f64,
    /// Longest piece checked without cutting it; default `0.1`.
    pub max_step: f64,
    /// Most pieces per segment; a segment that needs more is reported unresolved. Default
    /// `100_000`.
    pub max_pieces: usize,
}

impl Default for TrajectoryOptions {
    fn default() -> Self {
        Self {
            analysis: AnalysisOptions::default(),
            resolution: 1e-3,
            max_step: 0.1,
            max_pieces: 100_000,
        }
    }
}

impl TrajectoryOptions {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending option.
    pub fn validate(&self) -> Result<()> {
        self.analysis.tolerances.validate()?;
        check_positive("resolution", self.resolution)?;
        check_positive("max_step", self.max_step)?;
        if self.max_step < self.resolution {
            return Err(Error::InvalidParameter {
                name: "max_step".into(),
                reason: format!("{} is below the resolution {}", self.max_step, self.resolution),
            });
        }
        if self.max_pieces == 0 {
            return Err(Error::InvalidParameter {
                name: "max_pieces".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// What kind of event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// `det J` changes sign (square tasks).
    Crossing,
    /// The trajectory reaches the singular set without a located sign change.
    Touch,
    /// A local minimum of `σ_min/σ_1` under the near-singular threshold, not singular.
    NearApproach,
}

impl EventKind {
    /// `"crossing"`, `"touch"` or `"near_approach"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Crossing => "crossing",
            Self::Touch => "touch",
            Self::NearApproach => "near_approach",
        }
    }
}

/// Whether the tool path can pass through a crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// It can: `d̈ = 0` is possible with the trajectory's `Ẏ`, or both sides are reachable.
    Feasible,
    /// It cannot: every joint motion through `q*` with this `Ẏ` turns the tool back toward `f`.
    Infeasible,
    /// Not decided by the terms singid computes.
    Undecided,
}

impl Verdict {
    /// `"feasible"`, `"infeasible"` or `"undecided"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Feasible => "feasible",
            Self::Infeasible => "infeasible",
            Self::Undecided => "undecided",
        }
    }
}

/// Why the verdict is what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassCause {
    /// The located configuration is not singular (to the rank tolerance).
    NotSingular,
    /// Two-sided: both sides of `u` are reachable.
    TwoSided,
    /// A self-motion: no side of `u` is reachable with the regular rows held.
    SelfMotion,
    /// Degenerate or corank ≥ 2: not decided.
    NotDecided,
    /// A fold where the tool stops (`Ẏ = 0`): it can only leave toward `f`.
    ToolStops,
    /// A fold decided by the quadratic `A q̇_s² + B q̇_s + C = 0` (scalar `q̇_s`).
    Quadratic,
    /// A fold of a redundant arm, decided by the minimum of the quadratic form.
    QuadraticForm,
}

/// The coefficients of `d̈ = q̇_sᵀ A q̇_s + B q̇_s + C` at a fold crossing, for the chosen
/// partition.
#[derive(Debug, Clone, PartialEq)]
pub enum PassCoefficients {
    /// Non-redundant: scalars, and the real roots of the quadratic (ascending).
    Scalar {
        /// `A`.
        a: f64,
        /// `B`.
        b: f64,
        /// `C`.
        c: f64,
        /// Real roots `q̇_s` of `A q̇_s² + B q̇_s + C = 0`.
        roots: Vec<f64>,
    },
    /// Redundant: `A` a definite matrix, `B` a vector, and `sign(A)·(C − ¼ Bᵀ A⁻¹ B)`, the
    /// least value of `sign(A)·d̈` over the null rates (≤ 0: a root exists).
    Matrix {
        /// `A` ((n − r) × (n − r)).
        a: DMatrix<f64>,
        /// `B` (length n − r).
        b: DVector<f64>,
        /// `C`.
        c: f64,
        /// `sign(A)·(C − ¼ Bᵀ A⁻¹ B)`.
        least: f64,
    },
}

/// Whether the tool path can pass through a located singular configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Passage {
    /// The verdict.
    pub verdict: Verdict,
    /// Why.
    pub cause: PassCause,
    /// The trajectory's regular task rates `Ẏ = K q̇` (length r), at a fold.
    pub ydot: Option<DVector<f64>>,
    /// The quadratic's coefficients, where it decided.
    pub coefficients: Option<PassCoefficients>,
    /// `d̈ = q̇ᵀ Θ_sym q̇` of the trajectory itself along `u` (corank 1).
    pub trajectory_dddot: Option<f64>,
}

impl Passage {
    /// The verdict in words, for the class name `class` of the analysis at `q*`.
    #[must_use]
    pub fn reason(&self, class: &str) -> String {
        match (self.cause, &self.coefficients) {
            (PassCause::NotSingular, _) => "not singular at the located configuration".into(),
            (PassCause::TwoSided, _) => "two-sided: both sides of u are reachable".into(),
            (PassCause::SelfMotion, _) => {
                "self-motion: with the regular rows held no side of u is reachable \
                 here; a task-space controller cannot follow ±u at this configuration without first \
                 reconfiguring along the self-motion (tool at rest)"
                    .into()
            }
            (PassCause::NotDecided, _) => {
                format!(
                    "{}: not decided by the terms singid computes",
                    class.replace('_', " ")
                )
            }
            (PassCause::ToolStops, _) => {
                "the tool stops here (Ydot = 0): it can only leave toward f, as in the paper".into()
            }
            (_, Some(coefficients)) => {
                let detail = match coefficients {
                    PassCoefficients::Scalar { a, b, c, .. } => format!(
                        "A qs_dot^2 + B qs_dot + C = 0 with A = {}, B = {}, C = {}",
                        short(*a),
                        short(*b),
                        short(*c)
                    ),
                    PassCoefficients::Matrix { least, .. } => format!(
                        "min of sign(A) (qs_dot^T A qs_dot + B qs_dot + C) = {}",
                        short(*least)
                    ),
                };
                if self.verdict == Verdict::Feasible {
                    format!("{detail}: a real root; the tool path can pass through with d'' = 0")
                } else {
                    format!(
                        "{detail}: no real root; every joint motion through here with this Ydot turns \
                         the tool back toward f"
                    )
                }
            }
            (_, None) => String::new(),
        }
    }
}

/// A number in four significant digits.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let exponent = x.abs().log10().floor();
    if (-4.0..4.0).contains(&exponent) {
        let decimals = (3.0 - exponent).max(0.0) as usize;
        let text = format!("{x:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            text
        }
    } else {
        format!("{x:.3e}")
    }
}

/// One event along the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryEvent {
    /// What happened.
    pub kind: EventKind,
    /// Fractional sample index of `q*` (sample `a` plus the segment parameter `s`).
    pub index: f64,
    /// The samples around the event, `(first, last)` (equal for an event at a sample).
    pub samples: (usize, usize),
    /// Time at `q*` (linear between samples).
    pub time: f64,
    /// The located configuration `q*` (length n).
    pub q: DVector<f64>,
    /// The trajectory's joint velocity there (length n): the difference quotient of its
    /// segment.
    pub qdot: DVector<f64>,
    /// `σ_min/σ_1` at `q*`.
    pub sigma_ratio: f64,
    /// [`Robot::analyze`] at `q*`.
    pub analysis: Analysis,
    /// The verdict (crossings and touches; `None` for a near approach).
    pub passage: Option<Passage>,
}

/// A segment that needed more than [`TrajectoryOptions::max_pieces`] pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct UnresolvedSegment {
    /// The samples at its ends, `(a, a + 1)`.
    pub samples: (usize, usize),
    /// Its joint-space length.
    pub length: f64,
    /// The shortest piece reached.
    pub finest: f64,
}

/// What [`Robot::check_trajectory`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryReport {
    /// Task rows of `[v; ω]`.
    pub task_rows: Vec<usize>,
    /// Number of samples.
    pub samples: usize,
    /// Events in trajectory order.
    pub events: Vec<TrajectoryEvent>,
    /// Segments not searched to the resolution.
    pub unresolved: Vec<UnresolvedSegment>,
    /// Configurations evaluated between and at the samples (the cost of the search).
    pub evaluations: usize,
    /// The longest segment (joint-space length between consecutive samples).
    pub longest_segment: f64,
    /// The resolution searched to ([`TrajectoryOptions::resolution`]).
    pub resolution: f64,
    /// The budget of pieces per segment ([`TrajectoryOptions::max_pieces`]).
    pub max_pieces: usize,
}

impl TrajectoryReport {
    /// Crossings and touches.
    pub fn crossings(&self) -> impl Iterator<Item = &TrajectoryEvent> {
        self.events.iter().filter(|e| e.kind != EventKind::NearApproach)
    }

    /// Crossings and touches whose verdict is infeasible.
    pub fn infeasible(&self) -> impl Iterator<Item = &TrajectoryEvent> {
        self.crossings().filter(|e| {
            e.passage
                .as_ref()
                .is_some_and(|p| p.verdict == Verdict::Infeasible)
        })
    }

    /// Whether the trajectory passes the check: no infeasible crossing and every segment searched
    /// to the resolution.
    #[must_use]
    pub fn passes(&self) -> bool {
        self.infeasible().next().is_none() && self.unresolved.is_empty()
    }
}

/// A point on the trajectory with what the search needs there.
#[derive(Debug, Clone)]
struct Probe {
    /// Fractional sample index.
    index: f64,
    q: DVector<f64>,
    sigma_min: f64,
    sigma_max: f64,
    /// `max(rank_rtol · σ_1, ρ)`.
    rank_tolerance: f64,
    /// Sign of `det J` (square tasks; 0 on the set or for other tasks).
    sign: i8,
    /// `‖∂J/∂s‖_F` per unit joint-space length along the segment's direction.
    slope: f64,
    /// The task Hessian's scale `max_k ‖∂J/∂q_k‖_F`.
    curvature: f64,
}

impl Probe {
    fn ratio(&self) -> f64 {
        if self.sigma_max > 0.0 {
            self.sigma_min / self.sigma_max
        } else {
            0.0
        }
    }

    fn on_set(&self) -> bool {
        self.sigma_min <= self.rank_tolerance
    }
}

/// The sign of `x` as −1, 0 or 1.
fn sign_of(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Evaluates probes along one trajectory.
struct Prober<'a> {
    robot: &'a Robot,
    rows: Vec<usize>,
    options: &'a TrajectoryOptions,
    square: bool,
    evaluations: usize,
}

impl Prober<'_> {
    /// The probe at `q` (fractional index `index`) for the unit joint direction `direction`.
    fn probe(&mut self, index: f64, q: DVector<f64>, direction: &DVector<f64>) -> Result<Probe> {
        self.evaluations += 1;
        let state = self.robot.local_chain_state(q.as_slice())?;
        let jacobian6: Matrix6xX<f64> = base_jacobian(self.robot, &state);
        check_finite("Jacobian", jacobian6.as_slice())?;
        let hessian6 = base_hessian(&jacobian6);
        let n = q.len();
        let select = |m: &Matrix6xX<f64>| DMatrix::from_fn(self.rows.len(), n, |i, j| m[(self.rows[i], j)]);
        let jacobian = select(&jacobian6);
        let sigma = jacobian.clone().singular_values();
        let sigma_max = sigma.max();
        let sigma_min = if self.rows.len() > n { 0.0 } else { sigma.min() };
        let rounding = rounding_level(jacobian6.norm(), state.extent());
        let tolerances = &self.options.analysis.tolerances;
        let rank_tolerance = tolerances.rank_tolerance(sigma_max, rounding);
        let on_exact_set = sigma_min <= (ON_SET_RTOL * sigma_max).max(rounding);
        let sign = if self.square && !on_exact_set {
            sign_of(jacobian.determinant())
        } else {
            0
        };
        let mut along = Matrix6xX::zeros(n);
        for (k, h) in hessian6.iter().enumerate() {
            along += h * direction[k];
        }
        let slope = select(&along).norm();
        let curvature = hessian6.iter().map(|h| select(h).norm()).fold(0.0, f64::max);
        Ok(Probe {
            index,
            q,
            sigma_min,
            sigma_max,
            rank_tolerance,
            sign,
            slope,
            curvature,
        })
    }

    /// Whether `σ_min` stays above the rank tolerance on the piece between `a` and `b` (joint
    /// length `length`), by the bound of the module docs.
    fn clear(a: &Probe, b: &Probe, length: f64) -> bool {
        let n = a.q.len() as f64;
        let allowance = CURVATURE_ALLOWANCE * n * a.curvature.max(b.curvature) * length * length;
        // Largest t in [0, 1] with g t + ½ G t² < σ − τ from one end.
        let reach = |p: &Probe| {
            let margin = p.sigma_min - p.rank_tolerance;
            if margin <= 0.0 {
                return 0.0;
            }
            let g = p.slope * length;
            let half = 0.5 * allowance;
            let t = if half > 0.0 {
                (-g + (g * g + 4.0 * half * margin).sqrt()) / (2.0 * half)
            } else if g > 0.0 {
                margin / g
            } else {
                f64::INFINITY
            };
            t.min(1.0)
        };
        reach(a) + reach(b) > 1.0
    }

    /// The refined points of the segment from `a` to `b` (both probes of it), `a` excluded, in
    /// order; `Err(finest)` when it needs more than `max_pieces` pieces.
    fn refine(&mut self, a: Probe, b: Probe, direction: &DVector<f64>) -> Result<(Vec<Probe>, Option<f64>)> {
        let mut out = Vec::new();
        let mut stack = vec![(a, b)];
        let mut pieces = 0usize;
        let mut finest = f64::INFINITY;
        while let Some((left, right)) = stack.pop() {
            let length = (&right.q - &left.q).norm();
            finest = finest.min(length);
            let settled = length <= self.options.resolution
                || (length <= self.options.max_step && Self::clear(&left, &right, length))
                || (left.on_set() && right.on_set() && length <= self.options.max_step);
            if settled || pieces >= self.options.max_pieces {
                if !settled {
                    // Out of budget: the rest of the segment is kept as it is.
                    out.push(right);
                    while let Some((_, r)) = stack.pop() {
                        out.push(r);
                    }
                    return Ok((out, Some(finest)));
                }
                out.push(right);
                continue;
            }
            pieces += 1;
            let index = 0.5 * (left.index + right.index);
            let mid = self.probe(index, (&left.q + &right.q) * 0.5, direction)?;
            stack.push((mid.clone(), right));
            stack.push((left, mid));
        }
        Ok((out, None))
    }
}

/// The trajectory's joint samples, checked.
fn read_samples<R: AsRef<[f64]>>(
    robot: &Robot,
    q: &[R],
    times: Option<&[f64]>,
) -> Result<(Vec<DVector<f64>>, Vec<f64>)> {
    if q.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "trajectory".into(),
            reason: format!("a trajectory needs at least 2 samples, got {}", q.len()),
        });
    }
    let mut rows = Vec::with_capacity(q.len());
    for (i, row) in q.iter().enumerate() {
        let row = row.as_ref();
        if row.len() != robot.dof() {
            return Err(Error::Shape {
                what: format!("q[{i}]"),
                expected: format!("({},)", robot.dof()),
                got: format!("({},)", row.len()),
            });
        }
        check_finite(&format!("q[{i}]"), row)?;
        rows.push(DVector::from_column_slice(row));
    }
    let times = match times {
        None => (0..q.len()).map(|i| i as f64).collect(),
        Some(t) => {
            if t.len() != q.len() {
                return Err(Error::Shape {
                    what: "times".into(),
                    expected: format!("({},) (one per sample)", q.len()),
                    got: format!("({},)", t.len()),
                });
            }
            check_finite("times", t)?;
            if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
                return Err(Error::InvalidParameter {
                    name: "times".into(),
                    reason: format!("they must increase strictly (samples {k} and {})", k + 1),
                });
            }
            t.to_vec()
        }
    };
    Ok((rows, times))
}

impl Robot {
    /// Checks the sampled joint trajectory `q` (one row of n joint values per sample, at least
    /// two) against the singular sets: its crossings, touches and near approaches in order, each
    /// crossing and touch analysed at its located configuration `q*` with the verdict whether the
    /// tool path can pass through (module docs: the search between samples and the rule).
    /// `times` (one per sample, strictly increasing) defaults to the sample index.
    ///
    /// ```
    /// use singid::{catalog, trajectory::{EventKind, TrajectoryOptions, Verdict}};
    /// // Two samples of a UR5 on either side of the stretched elbow θ₃ = 0 (a fold).
    /// let robot = catalog::ur5();
    /// let q = [[0.4, -1.1, -0.2, 0.7, 1.2, 0.3], [0.4, -1.1, 0.3, 0.7, 1.2, 0.3]];
    /// let report = robot.check_trajectory(&q, None, &TrajectoryOptions::default())?;
    /// let crossing = report.crossings().next().expect("the elbow is crossed");
    /// assert_eq!(crossing.kind, EventKind::Crossing);
    /// assert!(crossing.q[2].abs() < 1e-12 && (crossing.index - 0.4).abs() < 1e-12);
    /// assert_eq!(crossing.passage.as_ref().unwrap().verdict, Verdict::Infeasible);
    /// assert!(!report.passes());
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for fewer than two samples, times that do not increase
    /// strictly or options out of range; [`Error::Shape`] / [`Error::NonFinite`] for a bad row
    /// or time; the errors of [`Robot::analyze`].
    pub fn check_trajectory<R: AsRef<[f64]>>(
        &self,
        q: &[R],
        times: Option<&[f64]>,
        options: &TrajectoryOptions,
    ) -> Result<TrajectoryReport> {
        options.validate()?;
        let (samples, times) = read_samples(self, q, times)?;
        let rows = options.analysis.task.as_ref().unwrap_or(self.task()).rows()?;
        // The analysis checks the task against the robot (rows ≤ joints) once, up front.
        self.analyze(samples[0].as_slice(), &options.analysis)?;
        let mut prober = Prober {
            robot: self,
            square: rows.len() == self.dof(),
            rows: rows.clone(),
            options,
            evaluations: 0,
        };
        let mut points = Vec::new();
        let mut unresolved = Vec::new();
        let mut longest_segment = 0.0_f64;
        for a in 0..samples.len() - 1 {
            let delta = &samples[a + 1] - &samples[a];
            let length = delta.norm();
            longest_segment = longest_segment.max(length);
            let direction = if length > 0.0 {
                &delta / length
            } else {
                delta.clone()
            };
            let start = prober.probe(a as f64, samples[a].clone(), &direction)?;
            let end = prober.probe((a + 1) as f64, samples[a + 1].clone(), &direction)?;
            if a == 0 {
                points.push(start.clone());
            }
            let (refined, finest) = prober.refine(start, end, &direction)?;
            points.extend(refined);
            if let Some(finest) = finest {
                unresolved.push(UnresolvedSegment {
                    samples: (a, a + 1),
                    length,
                    finest,
                });
            }
        }
        let locate = Locator {
            robot: self,
            options: &options.analysis,
            samples: &samples,
            times: &times,
            rows: &rows,
        };
        let events = locate.events(&points)?;
        Ok(TrajectoryReport {
            task_rows: rows,
            samples: samples.len(),
            events,
            unresolved,
            evaluations: prober.evaluations,
            longest_segment,
            resolution: options.resolution,
            max_pieces: options.max_pieces,
        })
    }
}

/// Finds and analyses the events on the refined points.
struct Locator<'a> {
    robot: &'a Robot,
    options: &'a AnalysisOptions,
    samples: &'a [DVector<f64>],
    times: &'a [f64],
    rows: &'a [usize],
}

impl Locator<'_> {
    /// The configuration at fractional sample index `index`.
    fn at(&self, index: f64) -> DVector<f64> {
        let (a, s) = self.split(index);
        if s == 0.0 {
            return self.samples[a].clone();
        }
        &self.samples[a] + (&self.samples[a + 1] - &self.samples[a]) * s
    }

    /// `(a, s)` with `index = a + s`, `s ∈ [0, 1)` (the last sample: `s = 0`).
    fn split(&self, index: f64) -> (usize, f64) {
        let last = self.samples.len() - 1;
        let a = (index.floor() as usize).min(last);
        if a == last {
            (last, 0.0)
        } else {
            (a, index - a as f64)
        }
    }

    fn time(&self, index: f64) -> f64 {
        let (a, s) = self.split(index);
        if s == 0.0 {
            self.times[a]
        } else {
            self.times[a] + s * (self.times[a + 1] - self.times[a])
        }
    }

    /// The difference quotient of the segment that holds `index`, or of the samples around it
    /// when it is a sample.
    fn velocity(&self, index: f64) -> DVector<f64> {
        let (a, s) = self.split(index);
        let last = self.samples.len() - 1;
        let (lo, hi) = if s > 0.0 {
            (a, a + 1)
        } else {
            (a.saturating_sub(1), (a + 1).min(last))
        };
        (&self.samples[hi] - &self.samples[lo]) / (self.times[hi] - self.times[lo])
    }

    fn ratio_at(&self, index: f64) -> Result<f64> {
        let q = self.at(index);
        let jacobian = self
            .robot
            .jacobian(q.as_slice(), crate::kinematics::Frame::Base)?;
        let task = DMatrix::from_fn(self.rows.len(), q.len(), |i, j| jacobian[(self.rows[i], j)]);
        let sigma = task.singular_values();
        let max = sigma.max();
        Ok(if max > 0.0 && self.rows.len() <= q.len() {
            sigma.min() / max
        } else {
            0.0
        })
    }

    fn det_sign(&self, index: f64) -> Result<i8> {
        let q = self.at(index);
        let jacobian = self
            .robot
            .jacobian(q.as_slice(), crate::kinematics::Frame::Base)?;
        let task = DMatrix::from_fn(self.rows.len(), q.len(), |i, j| jacobian[(self.rows[i], j)]);
        Ok(sign_of(task.determinant()))
    }

    /// The index between `lo` and `hi` (signs `sign_lo` at `lo`) where `det J` changes sign.
    fn bisect(&self, mut lo: f64, mut hi: f64, sign_lo: i8) -> Result<f64> {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let sign = self.det_sign(mid)?;
            if sign == 0 {
                return Ok(mid);
            }
            if sign == sign_lo {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Golden-section minimum of `σ_min/σ_1` on the indices `[lo, hi]`: `(index, ratio)`.
    fn minimise(&self, mut lo: f64, mut hi: f64) -> Result<(f64, f64)> {
        let golden = (5.0_f64.sqrt() - 1.0) / 2.0;
        let (mut x1, mut x2) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
        let (mut f1, mut f2) = (self.ratio_at(x1)?, self.ratio_at(x2)?);
        for _ in 0..80 {
            if f1 < f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - golden * (hi - lo);
                f1 = self.ratio_at(x1)?;
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + golden * (hi - lo);
                f2 = self.ratio_at(x2)?;
            }
        }
        let x = 0.5 * (lo + hi);
        Ok((x, self.ratio_at(x)?))
    }

    fn samples_around(&self, first: f64, last: f64) -> (usize, usize) {
        let last_sample = self.samples.len() - 1;
        (
            (first.floor() as usize).min(last_sample),
            (last.ceil() as usize).min(last_sample),
        )
    }

    /// The event of `kind` at `index`, analysed there; `(first, last)` are the indices of the
    /// points that bound it.
    fn event(&self, kind: EventKind, index: f64, first: f64, last: f64) -> Result<TrajectoryEvent> {
        let q = self.at(index);
        let qdot = self.velocity(index);
        let analysis = self.robot.analyze(q.as_slice(), self.options)?;
        let sigma = &analysis.svd.sigma;
        let sigma_ratio = if sigma[0] > 0.0 {
            analysis.sigma_min() / sigma[0]
        } else {
            0.0
        };
        let passage = if kind == EventKind::NearApproach {
            None
        } else {
            Some(passage(&analysis, &qdot)?)
        };
        Ok(TrajectoryEvent {
            kind,
            index,
            samples: self.samples_around(first, last),
            time: self.time(index),
            q,
            qdot,
            sigma_ratio,
            analysis,
            passage,
        })
    }

    fn events(&self, points: &[Probe]) -> Result<Vec<TrajectoryEvent>> {
        let count = points.len();
        let mut events = Vec::new();
        let mut claimed = vec![false; count];
        let claim = |claimed: &mut Vec<bool>, first: usize, last: usize| {
            for c in claimed
                .iter_mut()
                .take((last + 2).min(count))
                .skip(first.saturating_sub(1))
            {
                *c = true;
            }
        };
        // Sign changes of det J between points with a sign, across any points on the set.
        let signed: Vec<usize> = (0..count).filter(|&k| points[k].sign != 0).collect();
        for pair in signed.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let changes = points[a].sign != points[b].sign;
            if b == a + 1 {
                if changes {
                    let index = self.bisect(points[a].index, points[b].index, points[a].sign)?;
                    events.push(self.event(EventKind::Crossing, index, points[a].index, points[b].index)?);
                    claim(&mut claimed, a, b);
                }
            } else {
                let k = usize::midpoint(a, b);
                let kind = if changes {
                    EventKind::Crossing
                } else {
                    EventKind::Touch
                };
                events.push(self.event(kind, points[k].index, points[a + 1].index, points[b - 1].index)?);
                claim(&mut claimed, a + 1, b - 1);
            }
        }
        // Stretches on the set at either end (square tasks: no sign at all there).
        if !points.is_empty() && points.iter().all(|p| p.sign == 0) && points[0].q.len() == self.rows.len() {
            let k = count / 2;
            events.push(self.event(
                EventKind::Touch,
                points[k].index,
                points[0].index,
                points[count - 1].index,
            )?);
            claim(&mut claimed, 0, count - 1);
        } else if let (Some(&first), Some(&last)) = (signed.first(), signed.last()) {
            if first > 0 {
                let k = first / 2;
                events.push(self.event(
                    EventKind::Touch,
                    points[k].index,
                    points[0].index,
                    points[first - 1].index,
                )?);
                claim(&mut claimed, 0, first - 1);
            }
            if last + 1 < count {
                let k = usize::midpoint(last + 1, count - 1);
                events.push(self.event(
                    EventKind::Touch,
                    points[k].index,
                    points[last + 1].index,
                    points[count - 1].index,
                )?);
                claim(&mut claimed, last + 1, count - 1);
            }
        }
        // Local minima of σ_min/σ_1: touches where minimisation reaches the rank tolerance,
        // near approaches under the threshold otherwise.
        let rank_rtol = self.options.tolerances.rank_rtol;
        let threshold = self.options.tolerances.near_singular_rtol;
        let ratios: Vec<f64> = points.iter().map(Probe::ratio).collect();
        for k in 0..count {
            if claimed[k] || ratios[k] >= threshold {
                continue;
            }
            let left = if k > 0 { ratios[k - 1] } else { f64::INFINITY };
            let right = if k + 1 < count {
                ratios[k + 1]
            } else {
                f64::INFINITY
            };
            if !(ratios[k] <= left && ratios[k] < right) {
                continue;
            }
            let (a, b) = (k.saturating_sub(1), (k + 1).min(count - 1));
            let mut best = (points[k].index, ratios[k]);
            for (lo, hi) in [(a, k), (k, b)] {
                if lo != hi {
                    let found = self.minimise(points[lo].index, points[hi].index)?;
                    if found.1 < best.1 {
                        best = found;
                    }
                }
            }
            if best.1 <= rank_rtol {
                events.push(self.event(EventKind::Touch, best.0, points[a].index, points[b].index)?);
            } else {
                events.push(self.event(
                    EventKind::NearApproach,
                    points[k].index,
                    points[k].index,
                    points[k].index,
                )?);
            }
            claim(&mut claimed, k, k);
        }
        events.sort_by(|x, y| x.index.total_cmp(&y.index));
        Ok(events)
    }
}

/// Whether the tool path with joint velocity `qdot` can pass through the configuration of
/// `analysis` (module docs).
///
/// # Errors
/// The errors of [`Analysis::coefficients`] and of the quadratic's roots (overflow).
pub fn passage(analysis: &Analysis, qdot: &DVector<f64>) -> Result<Passage> {
    let undecided = |cause| Passage {
        verdict: Verdict::Undecided,
        cause,
        ydot: None,
        coefficients: None,
        trajectory_dddot: None,
    };
    let Some(terms) = analysis.singular.as_ref() else {
        return Ok(undecided(PassCause::NotSingular));
    };
    let trajectory_dddot = (analysis.corank == 1).then(|| {
        let sym = symmetric_part(&terms.theta[0]);
        qdot.dot(&(&sym * qdot))
    });
    let with_dddot = |p: Passage| Passage {
        trajectory_dddot,
        ..p
    };
    match &analysis.classification {
        Classification::Fold { .. } => {}
        Classification::TwoSided { .. } => {
            return Ok(with_dddot(Passage {
                verdict: Verdict::Feasible,
                ..undecided(PassCause::TwoSided)
            }))
        }
        Classification::SelfMotion { .. } => return Ok(with_dddot(undecided(PassCause::SelfMotion))),
        _ => return Ok(with_dddot(undecided(PassCause::NotDecided))),
    }
    let ydot = &terms.k * qdot;
    let sigma1 = analysis.svd.sigma_max();
    if ydot.norm() <= TOOL_STOPS_RTOL * sigma1 * qdot.norm().max(f64::MIN_POSITIVE) {
        return Ok(with_dddot(Passage {
            ydot: Some(ydot),
            ..undecided(PassCause::ToolStops)
        }));
    }
    let (verdict, cause, coefficients) = if terms.partition.n.ncols() == 1 {
        let roots = acceleration_roots(analysis, ydot.as_slice(), 0.0)?;
        let (a, b, c) = roots.coefficients;
        let feasible = !roots.roots.is_empty();
        (
            feasible,
            PassCause::Quadratic,
            PassCoefficients::Scalar {
                a,
                b,
                c,
                roots: roots.roots,
            },
        )
    } else {
        let (b, c) = analysis.coefficients(ydot.as_slice())?.remove(0);
        let a = symmetric_part(&terms.a[0]);
        let positive = symmetric_eigen(&a).eigenvalues.iter().all(|&e| e > 0.0);
        let sign = if positive { 1.0 } else { -1.0 };
        // The least of sign(A)·(xᵀAx + Bx + C) at x = −½ A⁻¹ Bᵀ.
        let solved = a.clone().lu().solve(&b).ok_or_else(|| Error::InvalidParameter {
            name: "A".into(),
            reason: "the fold's A is not invertible".into(),
        })?;
        let least = sign * (c - 0.25 * b.dot(&solved));
        (
            least <= 0.0,
            PassCause::QuadraticForm,
            PassCoefficients::Matrix { a, b, c, least },
        )
    };
    Ok(Passage {
        verdict: if verdict {
            Verdict::Feasible
        } else {
            Verdict::Infeasible
        },
        cause,
        ydot: Some(ydot),
        coefficients: Some(coefficients),
        trajectory_dddot,
    })
}
