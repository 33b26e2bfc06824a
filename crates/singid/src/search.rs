//! Where a robot is singular: seeded sampling of the joint space, Newton projection of every
//! sample onto `σ_min = 0`, and grouping of the singular configurations found into families.
//!
//! - **Sampling.** `samples` configurations, uniform within the joint limits (an unlimited side
//!   of a range is clamped to ±π), each drawn from its own SplitMix64 stream derived from the
//!   seed and the sample's index, so the result does not depend on the number of threads.
//! - **Projection.** Newton steps onto the singular set. For a square task Jacobian the step
//!   is `q ← q − σ_min·g/‖g‖²` with `g_k = ∂σ_min/∂q_k = u_mᵀ (∂J/∂q_k) v_m` (`u_m`, `v_m` the
//!   singular vectors of `σ_min`; THEORY.md §1–§2). For a redundant arm (`n > m`), whose
//!   singular set has codimension `n − m + 1`, it is the least-norm Gauss–Newton step on the
//!   `n − m + 1` functions `u_mᵀ J v_b`, `v_b` ranging over `v_m` and the null space (the scalar
//!   step converges only linearly there). Steps are at most [`MAX_STEP`] long. Measured on
//!   300 samples each (seed 5, steps to `σ_min ≤ 1e-12 σ₁`): 3.9, 5.5 and 3.4 steps on average
//!   for the UR5, the PUMA 560 and the paper's robot, against 4.5, 6.8 and 3.5 for Newton on
//!   `det J`, which moreover only serves square Jacobians. A sample converges when
//!   `σ_min ≤ tolerance·σ₁` and the next step is under [`STEP_TOLERANCE`]; one that does not
//!   within `max_newton_steps` steps, or that ends outside the joint limits by more than
//!   [`LIMIT_SLACK`], is discarded.
//! - **Families.** At a corank-1 configuration of a square Jacobian `g` is the normal of the
//!   singular set (for a redundant arm the vectors `Θ(u_m) v_b` span its normal space). The
//!   *support*, the joints `k` with a component above `SUPPORT_RTOL` times the normal's norm,
//!   says which joints define the set there: one joint (`joint3 = 0 or π`) or several
//!   (`f(joint2, joint3, joint4) = 0`). Configurations are grouped by (support, class of
//!   [`Robot::analyze`]); for a one-joint family the distinct values of that joint are
//!   collected (revolute joints modulo 2π, in `(−π, π]`; values within [`VALUE_MERGE_TOL`]
//!   merge). One singular set can give families of two classes: where the class changes along
//!   it (the paper's arm branch when `a₂ = d₄`), or at the few configurations where `A` passes
//!   within the analysis' zero tolerance of 0 (near a crossing with another set, `A` → 0).
//!   The support is local: on a redundant arm the joints that define the set can change along
//!   it, and one set then shows as several families.
//! - **Corank ≥ 2.** Configurations where the analysis finds corank ≥ 2 are reported, as
//!   families of class `higher_corank` (condition suffixed `(corank c)`), with the union of
//!   the supports of all `Θ(u_a) v_b` over the lost left singular vectors `u_a` and the right
//!   singular vectors `v_b` of the smallest singular values. Where rank drops by two on a whole
//!   hypersurface (an elbow arm with equal links, folded) every search finds them. Where two
//!   corank-1 sets merely cross (the UR5's elbow and wrist) the crossing has measure zero on
//!   either set: a sample lands there only when it ends within about the rank tolerance of the
//!   second set, so whether such a family shows depends on the seed.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector, Matrix6xX};
use rayon::prelude::*;

use crate::analysis::{Analysis, AnalysisOptions};
use crate::batch::{self, BatchOutput};
use crate::error::{Error, Result};
use crate::kinematics::base_jacobian;
use crate::model::{JointKind, Robot};
use crate::svd::Hestenes;

/// A joint belongs to a family's support when its component of the normalised normal exceeds
/// this.
pub const SUPPORT_RTOL: f64 = 1e-6;

/// Values of a one-joint family closer than this (radians or metres; modulo 2π for revolute
/// joints) count as one.
pub const VALUE_MERGE_TOL: f64 = 1e-6;

/// A value is printed as a fraction `pπ/q` (q ≤ 12) when it is that close to one.
pub const NICE_TOL: f64 = 1e-9;

/// A projected configuration may end this far (radians or metres) outside a joint limit; it is
/// then clamped onto the limit. Singular sets that lie on a limit (θ₅ = ±π with limits ±π) are
/// found from both sides.
pub const LIMIT_SLACK: f64 = 1e-9;

/// A projected sample has converged when, besides `σ_min ≤ tolerance·σ₁`, the next Newton step
/// is shorter than this (Euclidean norm in joint space, radians or metres): its distance to the
/// singular set.
pub const STEP_TOLERANCE: f64 = 1e-11;

/// Longest Newton step (Euclidean norm in joint space): far from the singular set the linear
/// model of `σ_min` is poor, and a shorter step keeps the sample near where it started.
pub const MAX_STEP: f64 = 1.0;

/// Under this fraction of the task Hessian's scale, the normal `g` counts as zero: `σ_min` is
/// stationary on the set and no defining joints are reported.
const NORMAL_ZERO_RTOL: f64 = 1e-9;

/// Options of [`Robot::find_singularities`].
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOptions {
    /// Number of sampled configurations, at least 1; default 200.
    pub samples: usize,
    /// Seed of the sampling; the same seed gives the same families, whatever the thread count.
    /// Default 0.
    pub seed: u64,
    /// Newton steps allowed per sample, at least 1; default 50.
    pub max_newton_steps: usize,
    /// Convergence: a sample is singular when `σ_min ≤ tolerance·σ₁`. In
    /// `(0, analysis.tolerances.rank_rtol]`, so that every configuration kept is singular for
    /// the analysis; default `1e-12`.
    pub tolerance: f64,
    /// Task, tolerances and partition of the analysis of each singular configuration.
    pub analysis: AnalysisOptions,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            samples: 200,
            seed: 0,
            max_newton_steps: 50,
            tolerance: 1e-12,
            analysis: AnalysisOptions::default(),
        }
    }
}

impl SearchOptions {
    /// Checks the ranges (the analysis options included).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending option.
    pub fn validate(&self) -> Result<()> {
        if self.samples == 0 {
            return Err(Error::InvalidParameter {
                name: "samples".into(),
                reason: "must be at least 1".into(),
            });
        }
        if self.max_newton_steps == 0 {
            return Err(Error::InvalidParameter {
                name: "max_newton_steps".into(),
                reason: "must be at least 1".into(),
            });
        }
        self.analysis.tolerances.validate()?;
        let rank_rtol = self.analysis.tolerances.rank_rtol;
        if !(self.tolerance > 0.0 && self.tolerance <= rank_rtol) {
            return Err(Error::InvalidParameter {
                name: "tolerance".into(),
                reason: format!(
                    "{} is outside (0, {rank_rtol:e}] (0 up to the analysis' rank_rtol)",
                    self.tolerance
                ),
            });
        }
        Ok(())
    }
}

/// A family of singular configurations: one singular set (or several with the same defining
/// joints and class), as found by [`Robot::find_singularities`].
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// The support of the singular set's normal: the joints (0-based indices) whose values
    /// define the set near the configurations found, ascending. Empty when `σ_min` has no
    /// first-order normal there.
    pub joints: Vec<usize>,
    /// For a one-joint family, the distinct values of that joint on the set, ascending
    /// (revolute: modulo 2π, in `(−π, π]`, radians; prismatic: metres). Empty otherwise.
    pub values: Vec<f64>,
    /// The defining condition in words, with the joints' names: `"joint3 = 0 or π"`,
    /// `"joint3 = -1.523818 or 1.617774"`, `"f(joint2, joint3, joint4) = 0"`; `" (corank 2)"`
    /// is appended for crossings.
    pub condition: String,
    /// The first configuration, in sample order, that landed in the family (inside the joint
    /// limits).
    pub representative: Vec<f64>,
    /// [`Robot::analyze`] at the representative, with the search's analysis options; its class
    /// is the family's.
    pub analysis: Analysis,
    /// How many samples landed in the family.
    pub count: usize,
}

impl Family {
    /// Name of the family's class ([`crate::Classification::name`] of the representative):
    /// `"fold"`, `"two_sided"`, `"degenerate"` or `"higher_corank"`.
    #[must_use]
    pub fn class_name(&self) -> &'static str {
        self.analysis.classification.name()
    }

    /// Corank of the representative.
    #[must_use]
    pub fn corank(&self) -> usize {
        self.analysis.corank
    }
}

/// SplitMix64 (Steele, Lea and Flood, 2014): a tiny, well-mixed generator, enough to draw
/// uniform samples and to derive independent per-sample streams.
struct SplitMix64(u64);

impl SplitMix64 {
    const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

    fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// The stream of sample `index`: its start is a hash of both, so streams do not overlap
    /// in practice (consecutive SplitMix64 states would share all but one draw).
    fn for_sample(seed: u64, index: u64) -> Self {
        Self(Self::mix(seed ^ Self::mix(index.wrapping_add(Self::GAMMA))))
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(Self::GAMMA);
        Self::mix(self.0)
    }

    /// Uniform in `[0, 1)`.
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The sampling range of each joint: its limits, with an unlimited side clamped to ±π.
fn sampling_ranges(robot: &Robot) -> Vec<(f64, f64)> {
    robot
        .joints()
        .iter()
        .map(|joint| {
            let (lower, upper) = joint.limits.map_or((-PI, PI), |l| (l.lower, l.upper));
            let lower = if lower.is_finite() { lower } else { -PI };
            let upper = if upper.is_finite() { upper } else { PI };
            if upper < lower {
                // One finite bound beyond ±π: a 2π range from it.
                if joint.limits.is_some_and(|l| l.lower.is_finite()) {
                    (lower, lower + 2.0 * PI)
                } else {
                    (upper - 2.0 * PI, upper)
                }
            } else {
                (lower, upper)
            }
        })
        .collect()
}

/// A sample that converged onto a singular set, with what the grouping needs.
struct Landing {
    q: Vec<f64>,
    class: u8,
    support: Vec<usize>,
}

struct Search<'a> {
    robot: &'a Robot,
    options: &'a SearchOptions,
    rows: Vec<usize>,
    ranges: Vec<(f64, f64)>,
}

impl Search<'_> {
    /// Draws sample `index`, projects it and classifies the result (`None`: discarded).
    fn land(&self, index: usize) -> Result<Option<Landing>> {
        let mut rng = SplitMix64::for_sample(self.options.seed, index as u64);
        let q0: Vec<f64> = self
            .ranges
            .iter()
            .map(|&(lo, hi)| lo + (hi - lo) * rng.next_f64())
            .collect();
        let Some(q) = self.project(q0).and_then(|q| self.within_limits(q)) else {
            return Ok(None);
        };
        let (class, corank) = self.classify(&q)?;
        let Some(support) = self.normal_support(&q, corank) else {
            return Ok(None);
        };
        Ok(Some(Landing { q, class, support }))
    }

    /// The base-frame Jacobian at `q`, `None` when it is not finite.
    fn jacobian(&self, q: &[f64]) -> Option<Matrix6xX<f64>> {
        let state = self.robot.local_chain_state(q).ok()?;
        let jac = base_jacobian(self.robot, &state);
        jac.iter().all(|x| x.is_finite()).then_some(jac)
    }

    /// The task rows of J, column-major (m × n).
    fn task_matrix(&self, jac: &Matrix6xX<f64>) -> Vec<f64> {
        (0..jac.ncols())
            .flat_map(|j| self.rows.iter().map(move |&r| jac[(r, j)]))
            .collect()
    }

    /// `Jᵀ` over the task rows, column-major (n × m): column i is task row i of J.
    fn task_transpose(&self, jac: &Matrix6xX<f64>) -> Vec<f64> {
        self.rows
            .iter()
            .flat_map(|&r| (0..jac.ncols()).map(move |j| jac[(r, j)]))
            .collect()
    }

    /// `Θ(u)` (n × n), `Θ[k][j] = uᵀ ∂J_j/∂q_k` with `u` over the task rows (THEORY.md §4), and
    /// the Hessian's scale ([`Derivatives::hessian_scale`]).
    ///
    /// [`Derivatives::hessian_scale`]: crate::Derivatives::hessian_scale
    fn theta(&self, jac: &Matrix6xX<f64>, u: &[f64]) -> (DMatrix<f64>, f64) {
        let (mut u6, mut in_task) = ([0.0; 6], [0.0; 6]);
        for (&r, &ui) in self.rows.iter().zip(u) {
            u6[r] = ui;
            in_task[r] = 1.0;
        }
        let n = jac.ncols();
        let entries = jac.as_slice();
        let column = |j: usize| {
            let c = &entries[6 * j..6 * j + 6];
            ([c[0], c[1], c[2]], [c[3], c[4], c[5]])
        };
        let mut theta = DMatrix::zeros(n, n);
        let scale = batch::theta_with(n, column, &u6, &in_task, |k, j, x| theta[(k, j)] = x);
        (theta, scale)
    }

    /// Newton onto `σ_min = 0`; `None` when it does not converge.
    ///
    /// Converged means `σ_min ≤ tolerance·σ₁` and a next step shorter than
    /// [`STEP_TOLERANCE`]: where `σ_min` has a small slope (near another singular set) the first
    /// alone leaves the configuration up to `σ_min/‖g‖` away from the set.
    fn project(&self, mut q: Vec<f64>) -> Option<Vec<f64>> {
        let m = self.rows.len();
        for step in 0..=self.options.max_newton_steps {
            let jac = self.jacobian(&q)?;
            let right = Hestenes::new(self.task_matrix(&jac), m, jac.ncols());
            let (sigma1, sigma) = (right.norms[0], right.norms[m - 1]);
            if sigma1 <= 0.0 {
                return None;
            }
            let on_set = sigma <= self.options.tolerance * sigma1;
            let Some(mut delta) = self.newton_step(&jac, &right, sigma) else {
                return on_set.then_some(q);
            };
            let length = delta.norm();
            if on_set && length <= STEP_TOLERANCE {
                return Some(q);
            }
            if step == self.options.max_newton_steps {
                return None;
            }
            if length > MAX_STEP {
                delta *= MAX_STEP / length;
            }
            for (qi, di) in q.iter_mut().zip(delta.iter()) {
                *qi -= di;
            }
        }
        None
    }

    /// The Newton step `δ` (to subtract from q) at a configuration with the SVD `right` of J
    /// and `σ_min = sigma`; `None` when `σ_min = 0` or the normals vanish.
    ///
    /// A one-sided Jacobi SVD of J gives `σ_min` to `ε σ₁` whatever its size, the right
    /// singular vectors `v_m … v_n` of the `n − m + 1` smallest singular values (`v_m` and the
    /// null space) and `u_m = J v_m / σ_min`. The rows `g_b = Θ(u_m) v_b` are the derivatives of
    /// `u_mᵀ J v_b`, which is `(σ_min, 0, …, 0)` here and vanishes on the singular set to first
    /// order; the step is the least-norm solution of `[g_b] δ = (σ_min, 0, …, 0)`. For a square
    /// J that is `δ = σ_min g/‖g‖²` with `g = ∂σ_min/∂q`; for a redundant arm, whose singular
    /// set has codimension `n − m + 1`, the same Gauss–Newton step keeps the quadratic rate that
    /// Newton on the scalar `σ_min` loses there.
    fn newton_step(&self, jac: &Matrix6xX<f64>, right: &Hestenes, sigma: f64) -> Option<DVector<f64>> {
        let (m, n) = (self.rows.len(), jac.ncols());
        if sigma <= 0.0 {
            return None;
        }
        let u: Vec<f64> = right.image(m - 1).iter().map(|x| x / sigma).collect();
        let (theta, _) = self.theta(jac, &u);
        let normals = DMatrix::from_fn(n - m + 1, n, |b, k| {
            theta
                .row(k)
                .iter()
                .zip(right.vector(m - 1 + b))
                .map(|(t, v)| t * v)
                .sum()
        });
        let mut residual = DVector::zeros(n - m + 1);
        residual[0] = sigma;
        let svd = normals.svd(true, true);
        let floor: f64 = 1e-10 * svd.singular_values.max();
        if floor.is_nan() || floor <= 0.0 {
            return None;
        }
        let delta = svd.solve(&residual, floor).ok()?;
        delta.iter().all(|d| d.is_finite()).then_some(delta)
    }

    /// `q` clamped into the joint limits when it is at most [`LIMIT_SLACK`] outside them.
    fn within_limits(&self, mut q: Vec<f64>) -> Option<Vec<f64>> {
        for (qi, joint) in q.iter_mut().zip(self.robot.joints()) {
            if !qi.is_finite() {
                return None;
            }
            if let Some(l) = joint.limits {
                if *qi < l.lower - LIMIT_SLACK || *qi > l.upper + LIMIT_SLACK {
                    return None;
                }
                *qi = qi.clamp(l.lower, l.upper);
            }
        }
        Some(q)
    }

    /// Class code and corank of [`Robot::analyze`] at `q`, by the batch classifier (which
    /// agrees with it and is several times faster).
    fn classify(&self, q: &[f64]) -> Result<(u8, usize)> {
        let (mut class, mut sigma_min, mut corank) = ([0_u8], [0.0], [0_u8]);
        let (mut direction, mut a_unit) = ([0.0; 6], [0.0]);
        let (mut manipulability, mut condition_number) = ([0.0], [0.0]);
        let out = BatchOutput {
            class: &mut class,
            sigma_min: &mut sigma_min,
            corank: &mut corank,
            feasible_direction: &mut direction[..self.rows.len()],
            a_unit: &mut a_unit,
            manipulability: &mut manipulability,
            condition_number: &mut condition_number,
        };
        batch::classify(self.robot, q, &self.options.analysis, out)?;
        Ok((class[0], usize::from(corank[0])))
    }

    /// Support of the singular set's normal at the singular configuration `q` of the given
    /// corank `c`: the joints whose component exceeds `SUPPORT_RTOL` times the largest norm
    /// among the vectors `Θ(u_a) v_b`, over the `c` lost left singular vectors `u_a` and the
    /// `n − m + c` right singular vectors `v_b` of the smallest singular values (for a square
    /// corank-1 Jacobian, `g` alone; for a redundant arm they span the normal space of the
    /// singular set). Empty when every such vector vanishes; `None` if `q` cannot be evaluated.
    fn normal_support(&self, q: &[f64], corank: usize) -> Option<Vec<usize>> {
        let jac = self.jacobian(q)?;
        let (m, n) = (self.rows.len(), jac.ncols());
        let c = corank.clamp(1, m);
        let left = Hestenes::new(self.task_transpose(&jac), n, m);
        let right = Hestenes::new(self.task_matrix(&jac), m, n);
        let mut largest = vec![0.0_f64; n];
        let mut scale = 0.0_f64;
        let mut hessian_scale = 0.0_f64;
        for a in m - c..m {
            let theta;
            (theta, hessian_scale) = self.theta(&jac, left.vector(a));
            for b in m - c..n {
                let g = &theta * DVector::from_column_slice(right.vector(b));
                scale = scale.max(g.norm());
                for (l, gk) in largest.iter_mut().zip(g.iter()) {
                    *l = l.max(gk.abs());
                }
            }
        }
        if scale.is_nan() || scale <= NORMAL_ZERO_RTOL * hessian_scale {
            return Some(Vec::new());
        }
        Some((0..n).filter(|&k| largest[k] > SUPPORT_RTOL * scale).collect())
    }
}

/// A revolute joint value modulo 2π, in `(−π, π]`.
fn wrap_angle(v: f64) -> f64 {
    let w = v - 2.0 * PI * (v / (2.0 * PI)).round();
    if w <= -PI + NICE_TOL {
        w + 2.0 * PI
    } else {
        w
    }
}

/// Distance of two values of one joint (modulo 2π for a revolute joint).
fn value_distance(kind: JointKind, a: f64, b: f64) -> f64 {
    match kind {
        JointKind::Revolute => wrap_angle(a - b).abs(),
        JointKind::Prismatic => (a - b).abs(),
    }
}

/// `v` as `pπ/q` (q ≤ 12) when within [`NICE_TOL`] of one, otherwise as a decimal.
fn format_angle(v: f64) -> String {
    for q in 1..=12_i32 {
        let p = (v * f64::from(q) / PI).round() as i64;
        if (v - p as f64 * PI / f64::from(q)).abs() <= NICE_TOL {
            if p == 0 {
                return "0".into();
            }
            let sign = if p < 0 { "-" } else { "" };
            let numerator = if p.abs() == 1 {
                "π".to_owned()
            } else {
                format!("{}π", p.abs())
            };
            return if q == 1 {
                format!("{sign}{numerator}")
            } else {
                format!("{sign}{numerator}/{q}")
            };
        }
    }
    format_decimal(v)
}

/// Six decimals without trailing zeros; scientific notation for tiny non-zero values.
fn format_decimal(v: f64) -> String {
    let text = format!("{v:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "0" || text == "-0" {
        if v == 0.0 {
            "0".into()
        } else {
            format!("{v:e}")
        }
    } else {
        text.to_owned()
    }
}

/// `"a"`, `"a or b"`, `"a, b or c"`.
fn join_alternatives(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

fn condition(robot: &Robot, joints: &[usize], values: &[f64], corank: usize) -> String {
    let joint_name = |k: usize| robot.joints()[k].name.as_str();
    let text = match joints {
        [] => "no defining joints: sigma_min has no first-order normal here".to_owned(),
        [k] if !values.is_empty() => {
            let formatted: Vec<String> = values
                .iter()
                .map(|&v| match robot.joints()[*k].kind {
                    JointKind::Revolute => format_angle(v),
                    JointKind::Prismatic => format_decimal(v),
                })
                .collect();
            format!("{} = {}", joint_name(*k), join_alternatives(&formatted))
        }
        _ => {
            let names: Vec<&str> = joints.iter().map(|&k| joint_name(k)).collect();
            format!("f({}) = 0", names.join(", "))
        }
    };
    if corank >= 2 {
        format!("{text} (corank {corank})")
    } else {
        text
    }
}

/// A family under construction.
struct Group {
    joints: Vec<usize>,
    class: u8,
    values: Vec<f64>,
    representative: Vec<f64>,
    count: usize,
}

impl Group {
    fn absorb_value(&mut self, kind: JointKind, value: f64) {
        let value = match kind {
            JointKind::Revolute => wrap_angle(value),
            JointKind::Prismatic => value,
        };
        if !self
            .values
            .iter()
            .any(|&v| value_distance(kind, v, value) <= VALUE_MERGE_TOL)
        {
            self.values.push(value);
        }
    }
}

/// Samples projected per parallel batch (between two progress reports).
fn batch_size(total: usize) -> usize {
    total.div_ceil(100).max(16)
}

impl Robot {
    /// Finds the robot's singular sets: samples the joint space, projects every sample onto
    /// `σ_min = 0` by Newton steps and groups the singular configurations found into families
    /// (see the [module documentation](crate::search)). Deterministic for a given seed.
    ///
    /// Families are sorted by their joints (lexicographically), then by class code. Samples
    /// that do not converge or end outside the limits count in no family.
    ///
    /// ```
    /// use singid::{catalog, SearchOptions};
    /// // A planar 2R arm (l1 = 1, l2 = 0.5) is singular where the elbow is straight or folded.
    /// let robot = catalog::by_name("planar2r", &[("l2", 0.5)])?;
    /// let options = SearchOptions { samples: 40, seed: 7, ..SearchOptions::default() };
    /// let families = robot.find_singularities(&options)?;
    /// assert_eq!(families.len(), 1);
    /// assert_eq!(families[0].joints, [1]);
    /// assert_eq!(families[0].condition, "joint2 = 0 or π");
    /// assert_eq!(families[0].class_name(), "fold");
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad options ([`SearchOptions::validate`]) or a task
    /// with more rows than joints; the errors of [`Robot::analyze`] at a configuration found
    /// (a forced partition that does not fit it), the first in sample order.
    pub fn find_singularities(&self, options: &SearchOptions) -> Result<Vec<Family>> {
        self.find_singularities_with_progress(options, &mut |_, _| {})
    }

    /// [`Robot::find_singularities`], calling `progress(done, total)` on the calling thread
    /// after every batch of samples (`total = options.samples`; the last call has
    /// `done = total`).
    ///
    /// # Errors
    /// As [`Robot::find_singularities`].
    pub fn find_singularities_with_progress(
        &self,
        options: &SearchOptions,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Vec<Family>> {
        options.validate()?;
        let rows = options.analysis.task.as_ref().unwrap_or(self.task()).rows()?;
        let (m, n) = (rows.len(), self.dof());
        if m > n {
            return Err(Error::InvalidParameter {
                name: "task".into(),
                reason: format!(
                    "the task has {m} rows but the robot only {n} joints; choose at most {n} rows"
                ),
            });
        }
        let search = Search {
            robot: self,
            options,
            ranges: sampling_ranges(self),
            rows,
        };
        let total = options.samples;
        let step = batch_size(total);
        let mut groups: Vec<Group> = Vec::new();
        let mut start = 0;
        while start < total {
            let end = (start + step).min(total);
            let landings: Vec<Result<Option<Landing>>> =
                (start..end).into_par_iter().map(|i| search.land(i)).collect();
            for landing in landings {
                let Some(landing) = landing? else {
                    continue;
                };
                self.merge(&mut groups, landing);
            }
            start = end;
            progress(end, total);
        }
        let mut families = groups
            .into_iter()
            .map(|mut g| {
                g.values.sort_by(f64::total_cmp);
                let analysis = self.analyze(&g.representative, &options.analysis)?;
                Ok(Family {
                    condition: condition(self, &g.joints, &g.values, analysis.corank),
                    joints: g.joints,
                    values: g.values,
                    representative: g.representative,
                    analysis,
                    count: g.count,
                })
            })
            .collect::<Result<Vec<Family>>>()?;
        families.sort_by(|a, b| {
            a.joints.cmp(&b.joints).then(
                a.analysis
                    .classification
                    .code()
                    .cmp(&b.analysis.classification.code()),
            )
        });
        Ok(families)
    }

    fn merge(&self, groups: &mut Vec<Group>, landing: Landing) {
        let class = landing.class;
        let single = match landing.support.as_slice() {
            &[k] => Some((k, self.joints()[k].kind)),
            _ => None,
        };
        let index = if let Some(i) = groups
            .iter()
            .position(|g| g.class == class && g.joints == landing.support)
        {
            groups[i].count += 1;
            i
        } else {
            groups.push(Group {
                joints: landing.support,
                class,
                values: Vec::new(),
                representative: landing.q.clone(),
                count: 1,
            });
            groups.len() - 1
        };
        if let Some((k, kind)) = single {
            groups[index].absorb_value(kind, landing.q[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_print_as_fractions_of_pi() {
        assert_eq!(format_angle(0.0), "0");
        assert_eq!(format_angle(PI), "π");
        assert_eq!(format_angle(-PI / 2.0), "-π/2");
        assert_eq!(format_angle(2.0 * PI / 3.0), "2π/3");
        assert_eq!(format_angle(-3.0 * PI / 4.0 + 1e-12), "-3π/4");
        assert_eq!(format_angle(1.5238), "1.5238");
        assert_eq!(format_angle(1e-7), "1e-7");
        assert_eq!(format_decimal(-0.25), "-0.25");
    }

    #[test]
    fn angles_wrap_into_the_half_open_circle() {
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(2.0 * PI + 0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-2.0 * PI) - 0.0).abs() < 1e-15);
        assert!(value_distance(JointKind::Revolute, PI - 1e-9, -PI + 1e-9) < 1e-8);
        assert!((value_distance(JointKind::Prismatic, 1.0, -1.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn alternatives_are_joined_in_words() {
        let items = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
        assert_eq!(join_alternatives(&items(&["0"])), "0");
        assert_eq!(join_alternatives(&items(&["0", "π"])), "0 or π");
        assert_eq!(join_alternatives(&items(&["a", "b", "c"])), "a, b or c");
    }

    #[test]
    fn sample_streams_are_uniform_and_distinct() {
        let mut a = SplitMix64::for_sample(1, 0);
        let mut b = SplitMix64::for_sample(1, 1);
        let xs: Vec<f64> = (0..1000).map(|_| a.next_f64()).collect();
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.05, "{mean}");
        let ys: Vec<f64> = (0..1000).map(|_| b.next_f64()).collect();
        assert!(xs.iter().all(|x| !ys.contains(x)));
    }
}
