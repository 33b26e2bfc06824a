//! Classification of many configurations: a per-configuration loop on fixed-size types for
//! chains of up to 7 joints, in one thread or in parallel (rayon), writing into caller-provided
//! outputs.
//!
//! Each configuration gets what [`Robot::analyze`] would say of it, reduced to numbers: the class
//! code (index in [`Classification::NAMES`]), `σ_min`, the corank, the feasible direction (fold
//! only) and `A_unit`, with `σ_min` within `2.2e-13 σ_1` of the SVD's. Regular and most
//! near-singular configurations cost a Jacobian and the extreme eigenvalues of `J Jᵀ`, for
//! [`LANES`] configurations side by side ([`Level`]); the second-order analysis runs only under
//! the rank tolerance. Chains of more
//! than 7 joints, and the rare configurations the fast loop leaves to it (see [`kernel`]), are
//! analysed by [`Robot::analyze`] itself.

mod chain;
pub mod kernel;
mod lanes;
pub(crate) mod self_motion;
mod small;
pub(crate) mod theta;
mod trig;

use std::borrow::Cow;

use rayon::prelude::*;

use crate::analysis::{Analysis, AnalysisOptions, Tolerances};
use crate::classification::Classification;
use crate::error::{check_finite, Error, Result};
use crate::model::Robot;
use crate::partition::PartitionChoice;
pub(crate) use chain::{ChainPose, FixedChain};
pub(crate) use kernel::cubic_coefficient;
use kernel::{Classify, Kernel, Outcome};
pub use lanes::{Level, LANES};
pub(crate) use small::{back_transform, Extremes, Lq, Mat, MAX, ZERO};
pub(crate) use theta::{theta_and_scale, theta_with, thetas_with, Twists};

/// The result for one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigResult {
    /// Class code, the index in [`Classification::NAMES`].
    pub class: u8,
    /// Smallest singular value of the task Jacobian.
    pub sigma_min: f64,
    /// Number of singular values under the rank tolerance.
    pub corank: u8,
    /// `sign(A)·u` for a fold (first m entries), zeros otherwise.
    pub feasible_direction: [f64; 6],
    /// For corank 1: the eigenvalue of `A_unit` of smallest magnitude (the scalar `A_unit` when
    /// n = m), NaN for regular, near-singular and corank ≥ 2 configurations.
    pub a_unit: f64,
    /// Manipulability `w = √det(J Jᵀ)` of the task Jacobian ([`Analysis::manipulability`]).
    pub manipulability: f64,
    /// Condition number `κ = σ_1/σ_min` of the task Jacobian, `∞` where `σ_min = 0`
    /// ([`Analysis::condition_number`]).
    pub condition_number: f64,
}

/// The two measures of the task Jacobian that the batch loop reports beside the class.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Measures {
    /// `w = √det(J Jᵀ)`.
    pub manipulability: f64,
    /// `κ = σ_1/σ_min`.
    pub condition_number: f64,
}

impl ConfigResult {
    fn regular(sigma_min: f64, measures: Measures) -> Self {
        Self {
            class: 0,
            sigma_min,
            corank: 0,
            feasible_direction: [0.0; 6],
            a_unit: f64::NAN,
            manipulability: measures.manipulability,
            condition_number: measures.condition_number,
        }
    }

    fn near_singular(sigma_min: f64, measures: Measures) -> Self {
        Self {
            class: 1,
            ..Self::regular(sigma_min, measures)
        }
    }

    fn singular(
        class: u8,
        sigma_min: f64,
        feasible_direction: [f64; 6],
        a_unit: f64,
        measures: Measures,
    ) -> Self {
        Self {
            class,
            sigma_min,
            corank: 1,
            feasible_direction,
            a_unit,
            manipulability: measures.manipulability,
            condition_number: measures.condition_number,
        }
    }

    /// The reduction of a full analysis.
    #[must_use]
    pub fn from_analysis(analysis: &Analysis) -> Self {
        let mut feasible_direction = [0.0; 6];
        if let Classification::Fold {
            feasible_direction: f,
        } = &analysis.classification
        {
            feasible_direction[..f.len()].copy_from_slice(f.as_slice());
        }
        let a_unit = match (&analysis.singular, analysis.corank) {
            (Some(terms), 1) => terms.a_eigenvalues[0].iter().copied().fold(f64::NAN, |best, e| {
                if best.is_nan() || e.abs() < best.abs() {
                    e
                } else {
                    best
                }
            }),
            _ => f64::NAN,
        };
        Self {
            class: analysis.classification.code(),
            sigma_min: analysis.sigma_min(),
            corank: u8::try_from(analysis.corank).unwrap_or(u8::MAX),
            feasible_direction,
            a_unit,
            manipulability: analysis.manipulability(),
            condition_number: analysis.condition_number(),
        }
    }
}

/// Caller-provided outputs of a batch of `N` configurations with a task of `m` rows.
#[derive(Debug)]
pub struct BatchOutput<'a> {
    /// Class codes (length N).
    pub class: &'a mut [u8],
    /// `σ_min` (length N).
    pub sigma_min: &'a mut [f64],
    /// Corank (length N).
    pub corank: &'a mut [u8],
    /// Feasible directions, row-major N × m (zeros unless the class is fold).
    pub feasible_direction: &'a mut [f64],
    /// `A_unit` (length N; see [`ConfigResult::a_unit`]).
    pub a_unit: &'a mut [f64],
    /// Manipulability `√det(J Jᵀ)` (length N).
    pub manipulability: &'a mut [f64],
    /// Condition number `σ_1/σ_min` (length N; `∞` at `σ_min = 0`).
    pub condition_number: &'a mut [f64],
}

/// Owned outputs of a batch of `count` configurations with a task of `m` rows, for callers
/// that do not keep buffers of their own; [`BatchResults::view`] lends them to
/// [`classify`] and [`classify_parallel`]. Entries not yet written hold `u8::MAX` (class and
/// corank) or NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchResults {
    /// Class codes (length `count`).
    pub class: Vec<u8>,
    /// `σ_min` (length `count`).
    pub sigma_min: Vec<f64>,
    /// Corank (length `count`).
    pub corank: Vec<u8>,
    /// Feasible directions, row-major `count × m`.
    pub feasible_direction: Vec<f64>,
    /// `A_unit` (length `count`).
    pub a_unit: Vec<f64>,
    /// Manipulability `√det(J Jᵀ)` (length `count`).
    pub manipulability: Vec<f64>,
    /// Condition number `σ_1/σ_min` (length `count`).
    pub condition_number: Vec<f64>,
}

impl BatchResults {
    /// Buffers for `count` configurations and `m` task rows.
    #[must_use]
    pub fn new(count: usize, m: usize) -> Self {
        Self {
            class: vec![u8::MAX; count],
            sigma_min: vec![f64::NAN; count],
            corank: vec![u8::MAX; count],
            feasible_direction: vec![f64::NAN; count * m],
            a_unit: vec![f64::NAN; count],
            manipulability: vec![f64::NAN; count],
            condition_number: vec![f64::NAN; count],
        }
    }

    /// The buffers as the outputs of one batch call.
    pub fn view(&mut self) -> BatchOutput<'_> {
        BatchOutput {
            class: &mut self.class,
            sigma_min: &mut self.sigma_min,
            corank: &mut self.corank,
            feasible_direction: &mut self.feasible_direction,
            a_unit: &mut self.a_unit,
            manipulability: &mut self.manipulability,
            condition_number: &mut self.condition_number,
        }
    }
}

/// What a batch run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BatchSummary {
    /// Configurations classified.
    pub configurations: usize,
    /// Configurations the fixed-size loop handed to the general analysis.
    pub fallbacks: usize,
}

/// Builds the fixed-size kernel for a task of `m` rows on a chain of `n` joints, if there is
/// one (`1 ≤ m ≤ 6`, `m ≤ n ≤ 7`).
fn fixed_kernel(robot: &Robot, rows: &[usize], tol: Tolerances) -> Option<Box<dyn Classify>> {
    macro_rules! dispatch {
        ($(($m:literal, $n:literal)),*) => {
            match (rows.len(), robot.dof()) {
                $(($m, $n) => {
                    let kernel: Box<dyn Classify> = Box::new(Kernel::<$m, $n>::new(FixedChain::new(robot), rows, tol));
                    Some(kernel)
                })*
                _ => None,
            }
        };
    }
    dispatch!(
        (1, 1),
        (1, 2),
        (1, 3),
        (1, 4),
        (1, 5),
        (1, 6),
        (1, 7),
        (2, 2),
        (2, 3),
        (2, 4),
        (2, 5),
        (2, 6),
        (2, 7),
        (3, 3),
        (3, 4),
        (3, 5),
        (3, 6),
        (3, 7),
        (4, 4),
        (4, 5),
        (4, 6),
        (4, 7),
        (5, 5),
        (5, 6),
        (5, 7),
        (6, 6),
        (6, 7)
    )
}

struct Prepared<'a> {
    /// Borrowed for one call, owned by an owning [`Classifier`].
    robot: Cow<'a, Robot>,
    options: Cow<'a, AnalysisOptions>,
    m: usize,
    kernel: Option<Box<dyn Classify>>,
    /// The instruction set the groups run on.
    level: Level,
}

impl<'a> Prepared<'a> {
    fn new(robot: Cow<'a, Robot>, options: Cow<'a, AnalysisOptions>) -> Result<Self> {
        options.tolerances.validate()?;
        let rows = options.task.as_ref().unwrap_or(robot.task()).rows()?;
        let m = rows.len();
        let n = robot.dof();
        if m > n {
            return Err(Error::InvalidParameter {
                name: "task".into(),
                reason: format!(
                    "the task has {m} rows but the robot only {n} joints; choose at most {n} rows"
                ),
            });
        }
        // A forced partition goes to the general analysis, which checks it.
        let kernel = if matches!(options.partition, PartitionChoice::Auto) {
            fixed_kernel(&robot, &rows, options.tolerances)
        } else {
            None
        };
        Ok(Self {
            robot,
            options,
            m,
            kernel,
            level: Level::detect(),
        })
    }

    /// Classifies one finite configuration; the flag says whether the general analysis ran.
    fn classify(&self, q: &[f64]) -> Result<(ConfigResult, bool)> {
        let outcome = match &self.kernel {
            Some(kernel) => kernel.classify(q),
            None => Outcome::Fallback,
        };
        self.finish(outcome, q)
    }

    /// The result of `outcome` for the finite configuration `q`, running the general analysis
    /// where the kernel left it; the flag says whether it ran.
    fn finish(&self, outcome: Outcome, q: &[f64]) -> Result<(ConfigResult, bool)> {
        match outcome {
            Outcome::Done(result) => Ok((result, false)),
            Outcome::Fallback => {
                let analysis = self.robot.analyze(q, &self.options)?;
                Ok((ConfigResult::from_analysis(&analysis), true))
            }
        }
    }

    /// Runs over the rows of `qs` (row-major, n per row) starting at row `first`.
    fn run(&self, qs: &[f64], first: usize, out: &mut BatchOutput<'_>) -> Result<BatchSummary> {
        let n = self.robot.dof();
        let m = self.m;
        let mut summary = BatchSummary::default();
        let mut write = |i: usize, (result, fell_back): (ConfigResult, bool)| {
            summary.configurations += 1;
            summary.fallbacks += usize::from(fell_back);
            out.class[i] = result.class;
            out.sigma_min[i] = result.sigma_min;
            out.corank[i] = result.corank;
            out.feasible_direction[i * m..(i + 1) * m].copy_from_slice(&result.feasible_direction[..m]);
            out.a_unit[i] = result.a_unit;
            out.manipulability[i] = result.manipulability;
            out.condition_number[i] = result.condition_number;
        };
        let count = qs.len() / n;
        let mut outcomes = [Outcome::Fallback; LANES];
        let mut i = 0;
        while i < count {
            // Groups of finite configurations go through the kernel side by side; a group with a
            // non-finite entry goes one by one, so that errors come in row order.
            if let Some(kernel) = &self.kernel {
                let group = &qs[i * n..(i + LANES).min(count) * n];
                if group.len() == LANES * n && group.iter().all(|x| x.is_finite()) {
                    kernel.classify_group(self.level, group, &mut outcomes);
                    for (l, &outcome) in outcomes.iter().enumerate() {
                        let result = self.finish(outcome, &group[l * n..(l + 1) * n])?;
                        write(i + l, result);
                    }
                    i += LANES;
                    continue;
                }
            }
            let q = &qs[i * n..(i + 1) * n];
            if let Err(Error::NonFinite { index, value, .. }) = check_finite("q", q) {
                return Err(Error::NonFinite {
                    what: format!("configuration {} (row of Q)", first + i),
                    index,
                    value,
                });
            }
            write(i, self.classify(q)?);
            i += 1;
        }
        Ok(summary)
    }
}

/// The batch loop prepared once for one robot and its options, for configurations that come one
/// at a time (a planner's states, a controller's cycles): each gets what [`classify`] would
/// write for it, the same bits, without the preparation per call or `analyze`'s matrices.
///
/// ```
/// use singid::{batch::Classifier, catalog, AnalysisOptions};
/// let robot = catalog::ur5();
/// let options = AnalysisOptions::default();
/// let classifier = Classifier::new(&robot, &options)?;
/// let elbow = classifier.classify(&[0.3, -1.0, 0.0, 0.4, 1.1, 0.2])?;
/// assert_eq!(elbow.class, 2); // fold
/// assert_eq!(classifier.classify(&[0.1, -1.2, 1.3, 0.3, 0.9, -0.4])?.class, 0); // regular
/// # Ok::<(), singid::Error>(())
/// ```
///
/// [`Classifier::owned`] keeps its own copies, for a classifier that outlives the robot it was
/// built from (`Classifier<'static>`: stored in a struct, sent to another thread).
pub struct Classifier<'a> {
    prepared: Prepared<'a>,
}

impl Classifier<'static> {
    /// [`Classifier::new`] on its own copies of `robot` and `options`.
    ///
    /// # Errors
    /// As [`Classifier::new`].
    pub fn owned(robot: Robot, options: AnalysisOptions) -> Result<Self> {
        Ok(Self {
            prepared: Prepared::new(Cow::Owned(robot), Cow::Owned(options))?,
        })
    }
}

impl<'a> Classifier<'a> {
    /// The loop for `robot` under `options`.
    ///
    /// # Errors
    /// The errors of [`Robot::analyze`] for bad options.
    pub fn new(robot: &'a Robot, options: &'a AnalysisOptions) -> Result<Self> {
        Ok(Self {
            prepared: Prepared::new(Cow::Borrowed(robot), Cow::Borrowed(options))?,
        })
    }

    /// The robot it classifies for.
    #[must_use]
    pub fn robot(&self) -> &Robot {
        &self.prepared.robot
    }

    /// The options it classifies under.
    #[must_use]
    pub fn options(&self) -> &AnalysisOptions {
        &self.prepared.options
    }

    /// The result for the configuration `q` (length n), as [`classify`] gives it; its
    /// `feasible_direction` holds the task's m entries first.
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`, and the errors of
    /// [`Robot::analyze`] where the general analysis decides.
    pub fn classify(&self, q: &[f64]) -> Result<ConfigResult> {
        self.prepared.robot.check_q(q)?;
        Ok(self.prepared.classify(q)?.0)
    }

    /// [`classify`] of the rows of `qs` with this preparation.
    ///
    /// # Errors
    /// As [`classify`].
    pub fn classify_into(&self, qs: &[f64], out: BatchOutput<'_>) -> Result<BatchSummary> {
        check_lengths(&self.prepared.robot, self.prepared.m, qs, &out)?;
        let mut out = out;
        self.prepared.run(qs, 0, &mut out)
    }
}

fn check_lengths(robot: &Robot, m: usize, qs: &[f64], out: &BatchOutput<'_>) -> Result<usize> {
    let n = robot.dof();
    if qs.len() % n != 0 {
        return Err(Error::Shape {
            what: "Q".into(),
            expected: format!("(N, {n}) flattened row by row"),
            got: format!("{} values, not a multiple of {n}", qs.len()),
        });
    }
    let count = qs.len() / n;
    let lens = [
        ("class", out.class.len(), count),
        ("sigma_min", out.sigma_min.len(), count),
        ("corank", out.corank.len(), count),
        ("feasible_direction", out.feasible_direction.len(), count * m),
        ("a_unit", out.a_unit.len(), count),
        ("manipulability", out.manipulability.len(), count),
        ("condition_number", out.condition_number.len(), count),
    ];
    for (what, got, expected) in lens {
        if got != expected {
            return Err(Error::Shape {
                what: format!("output {what}"),
                expected: format!("({expected},)"),
                got: format!("({got},)"),
            });
        }
    }
    Ok(count)
}

/// Classifies the configurations `qs` (row-major, `n` values per row) in this thread, into the
/// caller's buffers (or those of a [`BatchResults`]).
///
/// ```
/// use singid::{batch, catalog, AnalysisOptions};
/// let robot = catalog::ur5();
/// let qs = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2, 0.1, -1.2, 1.3, 0.3, 0.9, -0.4];
/// let (mut class, mut sigma, mut corank) = ([0u8; 2], [0.0; 2], [0u8; 2]);
/// let (mut dir, mut a) = ([0.0; 12], [0.0; 2]);
/// let (mut w, mut kappa) = ([0.0; 2], [0.0; 2]);
/// let out = batch::BatchOutput {
///     class: &mut class, sigma_min: &mut sigma, corank: &mut corank,
///     feasible_direction: &mut dir, a_unit: &mut a,
///     manipulability: &mut w, condition_number: &mut kappa,
/// };
/// batch::classify(&robot, &qs, &AnalysisOptions::default(), out)?;
/// assert_eq!(class, [2, 0]); // fold (elbow), regular
/// assert!(w[1] > 0.0 && kappa[0] >= 1e4 && kappa[1] < 100.0); // σ_min ≤ 1e-4 σ_1, > 1e-2 σ_1
/// # Ok::<(), singid::Error>(())
/// ```
///
/// # Errors
/// [`Error::Shape`] for lengths that do not fit, [`Error::NonFinite`] naming the first bad row,
/// and the errors of [`Robot::analyze`] for bad options.
pub fn classify(
    robot: &Robot,
    qs: &[f64],
    options: &AnalysisOptions,
    out: BatchOutput<'_>,
) -> Result<BatchSummary> {
    Classifier::new(robot, options)?.classify_into(qs, out)
}

/// [`classify`] with the groups run at `level` instead of the widest level the machine has
/// ([`Level::detect`]): for benchmarks and for checks that every level gives the same bits.
/// A level the machine lacks runs the baseline code.
///
/// # Errors
/// As [`classify`].
pub fn classify_at(
    level: Level,
    robot: &Robot,
    qs: &[f64],
    options: &AnalysisOptions,
    out: BatchOutput<'_>,
) -> Result<BatchSummary> {
    let mut prepared = Prepared::new(Cow::Borrowed(robot), Cow::Borrowed(options))?;
    prepared.level = level;
    check_lengths(robot, prepared.m, qs, &out)?;
    let mut out = out;
    prepared.run(qs, 0, &mut out)
}

/// Rows per parallel work item.
const CHUNK: usize = 2048;

/// [`classify`] on rayon's thread pool: `threads = None` uses the global pool, `Some(t)` a pool
/// of `t` threads built for this call. One thread, or rows for one work item (2048), run in
/// the calling thread without a pool, as [`classify`] (building a pool costs tens of
/// microseconds). The results are the same bits however many threads run.
///
/// # Errors
/// As [`classify`], and [`Error::InvalidParameter`] for `threads = Some(0)` or a pool that
/// cannot be built.
pub fn classify_parallel(
    robot: &Robot,
    qs: &[f64],
    options: &AnalysisOptions,
    out: BatchOutput<'_>,
    threads: Option<usize>,
) -> Result<BatchSummary> {
    let prepared = Prepared::new(Cow::Borrowed(robot), Cow::Borrowed(options))?;
    let m = prepared.m;
    let count = check_lengths(robot, m, qs, &out)?;
    let n = robot.dof();
    if threads == Some(0) {
        return Err(Error::InvalidParameter {
            name: "threads".into(),
            reason: "must be at least 1".into(),
        });
    }
    if threads == Some(1) || count <= CHUNK {
        let mut out = out;
        return prepared.run(qs, 0, &mut out);
    }
    let work = || -> Result<BatchSummary> {
        let BatchOutput {
            class,
            sigma_min,
            corank,
            feasible_direction,
            a_unit,
            manipulability,
            condition_number,
        } = out;
        qs.par_chunks(CHUNK * n)
            .zip(class.par_chunks_mut(CHUNK))
            .zip(sigma_min.par_chunks_mut(CHUNK))
            .zip(corank.par_chunks_mut(CHUNK))
            .zip(feasible_direction.par_chunks_mut(CHUNK * m.max(1)))
            .zip(a_unit.par_chunks_mut(CHUNK))
            .zip(manipulability.par_chunks_mut(CHUNK))
            .zip(condition_number.par_chunks_mut(CHUNK))
            .enumerate()
            .map(
                |(
                    chunk,
                    (
                        ((((((q, class), sigma_min), corank), feasible_direction), a_unit), manipulability),
                        condition_number,
                    ),
                )| {
                    let mut out = BatchOutput {
                        class,
                        sigma_min,
                        corank,
                        feasible_direction,
                        a_unit,
                        manipulability,
                        condition_number,
                    };
                    prepared.run(q, chunk * CHUNK, &mut out)
                },
            )
            .try_reduce(BatchSummary::default, |a, b| {
                Ok(BatchSummary {
                    configurations: a.configurations + b.configurations,
                    fallbacks: a.fallbacks + b.fallbacks,
                })
            })
    };
    match threads {
        None => work(),
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| Error::InvalidParameter {
                name: "threads".into(),
                reason: format!("cannot build a pool of {t} threads: {e}"),
            })?
            .install(work),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;

    fn bits(r: &ConfigResult) -> (u8, u64, u8, [u64; 6], u64, u64, u64) {
        (
            r.class,
            r.sigma_min.to_bits(),
            r.corank,
            r.feasible_direction.map(f64::to_bits),
            r.a_unit.to_bits(),
            r.manipulability.to_bits(),
            r.condition_number.to_bits(),
        )
    }

    /// Random configurations, a quarter of them with one joint zeroed (on or near the singular
    /// sets of most catalog arms), and the same with tiny offsets; one in 24 has an angle of up
    /// to 3e6 rad.
    fn configurations(n: usize, count: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 6.0 - 3.0
        };
        let mut qs: Vec<f64> = (0..count * n).map(|_| next()).collect();
        for c in 0..count {
            match c % 8 {
                0 | 1 => qs[c * n + (c / 8) % n] = 0.0,
                2 => qs[c * n + (c / 8) % n] = 1e-4 * next(),
                // An angle past the sine's reduced range (`f64::sin_cos` in that lane only).
                3 if c % 24 == 3 => qs[c * n + (c / 8) % n] = 1e6 * next(),
                _ => {}
            }
        }
        qs
    }

    #[test]
    fn groups_at_every_level_equal_one_configuration_at_a_time_bit_for_bit() {
        let mut compared = 0;
        for name in catalog::NAMES {
            let robot = catalog::by_name(name, &[]).unwrap();
            let rows = robot.task().rows().unwrap();
            let Some(kernel) = fixed_kernel(&robot, &rows, Tolerances::default()) else {
                continue;
            };
            let n = robot.dof();
            let qs = configurations(n, 4000, 7 + n as u64);
            for level in Level::available() {
                let lanes = level.lanes();
                for group in qs.chunks_exact(lanes * n) {
                    let mut buffer = [Outcome::Fallback; LANES];
                    let together = &mut buffer[..lanes];
                    kernel.classify_group(level, group, together);
                    for (l, outcome) in together.iter().enumerate() {
                        let alone = kernel.classify(&group[l * n..(l + 1) * n]);
                        match (outcome, &alone) {
                            (Outcome::Done(a), Outcome::Done(b)) => assert_eq!(bits(a), bits(b), "{name}"),
                            (Outcome::Fallback, Outcome::Fallback) => {}
                            _ => panic!("{name}: the lanes and the single path disagree on the fallback"),
                        }
                        compared += 1;
                    }
                }
            }
        }
        // Every catalog arm with a kernel, at every level this machine runs.
        assert!(compared >= 8 * 4000 * Level::available().len(), "{compared}");
        eprintln!("levels compared: {:?}", Level::available());
    }
}
