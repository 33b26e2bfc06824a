//! The identification algorithm for one configuration: SVD and rank, the rotated task, the
//! partition, `A` and the classification (THEORY.md §2–§7).

use nalgebra::{DMatrix, DVector, Dyn, SymmetricEigen};

use crate::classification::{beyond, definiteness, Classification, Definiteness, TwoSidedCause};
use crate::cone::ReachableCone;
use crate::error::{check_finite, Error, Result};
use crate::fibre::{analysis_verdict, AnalysisDirection, FibreVerdict};
use crate::kinematics::Task;
use crate::model::Robot;
use crate::partition::{Partition, PartitionChoice};
use crate::second_order::{
    constant_coefficient, kappa_tolerance, linear_coefficient, symmetric_part, Derivatives, ThirdOrder,
};
use crate::svd::{canonical_sign, Svd};

/// Tolerances of the analysis, all relative to the problem's own scale.
///
/// - A singular value counts as zero when `σ_i ≤ max(rank_rtol · σ_1, ρ)`. The default `1e-4`
///   counts as singular a configuration located numerically (`σ_min ≈ 1e-12 σ_1`) and a pose
///   read from a controller whose angles are rounded to 0.01° (about 1e-4 rad off the singular
///   set).
/// - A full-rank configuration is `near_singular` when
///   `σ_min ≤ max(near_singular_rtol · σ_1, ρ)` (default `1e-2`: joint rates amplified a
///   hundredfold over the best direction).
/// - `A`'s eigenvalues, `‖c‖` and `|T₀|` count as zero under
///   `zero_tolerance = max(h · max(zero_rtol, 10 · σ_min/σ_1), ρ)`, with `h` the task Hessian's
///   scale ([`Derivatives::hessian_scale`]): the term `10 σ_min/σ_1` absorbs the error of
///   evaluating them a little off the singular set.
///
/// The floor `ρ = ROUNDING_RTOL · max(‖J₆‖_F, ℓ)` is the rounding level of the kinematics, from
/// the Frobenius norm of the full six-row Jacobian and the extent `ℓ` of the chain's positions
/// ([`rounding_level`]). Where the task rows or the Hessian vanish identically they are rounding
/// noise, whose own scale (`σ_1`, `h`) says nothing: an angular-velocity row perpendicular to
/// every joint axis, a tool point on the axis of the only joint that could move it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative rank tolerance, in `(0, 1)`; default `1e-4`.
    pub rank_rtol: f64,
    /// Relative near-singular threshold, in `[rank_rtol, 1)`; default `1e-2`.
    pub near_singular_rtol: f64,
    /// Relative zero tolerance of the second- and third-order terms, in `(0, 1)`; default
    /// `1e-9`.
    pub zero_rtol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rank_rtol: 1e-4,
            near_singular_rtol: 1e-2,
            zero_rtol: 1e-9,
        }
    }
}

/// Rounding level of the kinematics relative to its scale (see [`rounding_level`]).
pub const ROUNDING_RTOL: f64 = 64.0 * f64::EPSILON;

/// The floor `ρ = ROUNDING_RTOL · max(‖J₆‖_F, ℓ)` of every tolerance, from the Frobenius norm
/// `jacobian6_norm` of the full six-row Jacobian at the tool point (all rows, whatever the task)
/// and the extent `ℓ` of the chain measured from its first joint's origin
/// ([`ChainState::extent`] of [`Robot::local_chain_state`], metres).
///
/// A revolute column `z_j × (p − o_j)` and the Hessian built from it carry the rounding of the
/// positions `p` and `o_j`, about `ε ℓ` however small their difference: a tool point tens of
/// metres from the first joint, on the axis of the only joint that could move it, has a zero
/// column computed to `1e-14`, not to `ε ‖J₆‖_F`. Where the base stands does not enter: the
/// positions are computed from the first joint's origin.
///
/// NaN where `jacobian6_norm` is NaN.
///
/// [`ChainState::extent`]: crate::ChainState::extent
/// [`Robot::local_chain_state`]: crate::Robot::local_chain_state
#[must_use]
pub fn rounding_level(jacobian6_norm: f64, extent: f64) -> f64 {
    ROUNDING_RTOL
        * if extent > jacobian6_norm {
            extent
        } else {
            jacobian6_norm
        }
}

impl Tolerances {
    /// The absolute rank tolerance `max(rank_rtol · σ_1, ρ)` for the largest singular value
    /// `sigma_max` of the task Jacobian and the rounding level `rounding` ([`rounding_level`]).
    #[must_use]
    pub fn rank_tolerance(&self, sigma_max: f64, rounding: f64) -> f64 {
        (self.rank_rtol * sigma_max).max(rounding)
    }

    /// The absolute near-singular threshold `max(near_singular_rtol · σ_1, ρ)`.
    #[must_use]
    pub fn near_singular_threshold(&self, sigma_max: f64, rounding: f64) -> f64 {
        (self.near_singular_rtol * sigma_max).max(rounding)
    }

    /// The absolute tolerance under which `A`'s eigenvalues, `‖c‖` and `|T₀|` count as zero, for
    /// the Hessian scale `hessian_scale`, the extreme singular values of the task Jacobian and
    /// the rounding level `rounding`.
    #[must_use]
    pub fn zero_tolerance(&self, hessian_scale: f64, sigma_min: f64, sigma_max: f64, rounding: f64) -> f64 {
        (hessian_scale * self.zero_rtol.max(10.0 * sigma_min / sigma_max)).max(rounding)
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the offending tolerance.
    pub fn validate(&self) -> Result<()> {
        let check = |name: &str, v: f64, lo: f64| {
            if v.is_finite() && v >= lo && v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name: name.into(),
                    reason: format!("{v} is outside [{lo:e}, 1) or not positive"),
                })
            }
        };
        check("rank_rtol", self.rank_rtol, 0.0)?;
        check(
            "near_singular_rtol (threshold)",
            self.near_singular_rtol,
            self.rank_rtol,
        )?;
        check("zero_rtol", self.zero_rtol, 0.0)
    }
}

/// Options of [`Robot::analyze`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AnalysisOptions {
    /// The task; `None` uses the robot's default task ([`Robot::task`]).
    pub task: Option<Task>,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// How `q_s` is chosen.
    pub partition: PartitionChoice,
}

/// What the analysis computes at a singular configuration (rank r < m).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularTerms {
    /// `K`: the r regular rows of `Uᵀ J` (r × n).
    pub k: DMatrix<f64>,
    /// `L`: the lost rows `u_kᵀ J` (corank × n), zero at an exact singularity.
    pub l: DMatrix<f64>,
    /// The partition into `K_p`, `K_s` with `M`, `N`.
    pub partition: Partition,
    /// `Θ_k` per singular direction (n × n each).
    pub theta: Vec<DMatrix<f64>>,
    /// `A_k = Nᵀ Θ_k N` per direction, for the chosen partition (`q̇_s` = joint rates of the
    /// secondary joints, as in the paper).
    pub a: Vec<DMatrix<f64>>,
    /// `A_k` for an orthonormal basis `Q` of the null space span of N (`A_unit = Qᵀ Θ_sym Q`;
    /// `A / ‖N‖²` when `n − r = 1`), the form the fibre check measures.
    pub a_unit: Vec<DMatrix<f64>>,
    /// Eigenvalues of each `A_unit`, ascending.
    pub a_eigenvalues: Vec<DVector<f64>>,
    /// The orthonormal null basis `Q` (n × (n − r)) that `a_unit` refers to.
    pub null_basis: DMatrix<f64>,
    /// Absolute zero tolerance used on `A`, `c` and `T₀`.
    pub zero_tolerance: f64,
    /// Third-order terms along the unit null direction where `A` vanishes (corank 1): of the
    /// kernel directions of `A`, the one with the largest `|κ|`.
    pub third_order: Option<ThirdOrder>,
}

/// The analysis of one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The configuration.
    pub q: DVector<f64>,
    /// Task rows of `[v; ω]`.
    pub task_rows: Vec<usize>,
    /// The kinematic derivatives (Jacobian, Hessian) at `q`.
    pub derivatives: Derivatives,
    /// Task Jacobian in the base frame at the tool point (m × n).
    pub jacobian: DMatrix<f64>,
    /// Full SVD of the task Jacobian.
    pub svd: Svd,
    /// Rank under `rank_tolerance`.
    pub rank: usize,
    /// `m − rank`.
    pub corank: usize,
    /// Absolute rank tolerance `max(rank_rtol · σ_1, ρ)` ([`Tolerances`]).
    pub rank_tolerance: f64,
    /// Absolute near-singular threshold `max(near_singular_rtol · σ_1, ρ)`.
    pub near_singular_threshold: f64,
    /// Singular directions `u_{r+1} … u_m` (m × corank), canonical signs; at a near-singular
    /// configuration the one direction being lost.
    pub singular_directions: DMatrix<f64>,
    /// Null-space basis of J: the last `n − r` columns of V.
    pub null_space: DMatrix<f64>,
    /// The terms of §3–§7 at a singular configuration.
    pub singular: Option<SingularTerms>,
    /// The verdict.
    pub classification: Classification,
}

impl Analysis {
    /// Smallest singular value.
    #[must_use]
    pub fn sigma_min(&self) -> f64 {
        self.svd.sigma_min()
    }

    /// Yoshikawa's manipulability `w = √det(J Jᵀ)` of the task Jacobian: the product of its
    /// singular values (zero at a singular configuration, in the units of `J` to the power m).
    #[must_use]
    pub fn manipulability(&self) -> f64 {
        self.svd.sigma.iter().product()
    }

    /// The condition number `κ = σ_1/σ_min` of the task Jacobian, `∞` where `σ_min = 0`
    /// (at least 1).
    #[must_use]
    pub fn condition_number(&self) -> f64 {
        condition_number(self.svd.sigma_max(), self.sigma_min())
    }

    /// `B` and `C` of `d̈ = q̇_sᵀ A q̇_s + B q̇_s + C` for regular task rates `Ẏ` (length r),
    /// one pair per singular direction.
    ///
    /// # Errors
    /// [`Error::NotSingular`] at a full-rank configuration, [`Error::Shape`] or
    /// [`Error::NonFinite`] for a bad `Ẏ`.
    pub fn coefficients(&self, ydot: &[f64]) -> Result<Vec<(DVector<f64>, f64)>> {
        let terms = self.singular.as_ref().ok_or(Error::NotSingular {
            sigma_min: self.sigma_min(),
            tolerance: self.rank_tolerance,
        })?;
        if ydot.len() != self.rank {
            return Err(Error::Shape {
                what: "ydot".into(),
                expected: format!("({},) (the rank r)", self.rank),
                got: format!("({},)", ydot.len()),
            });
        }
        crate::error::check_finite("ydot", ydot)?;
        let ydot = DVector::from_column_slice(ydot);
        Ok(terms
            .theta
            .iter()
            .map(|theta| {
                (
                    linear_coefficient(&terms.partition.m, &terms.partition.n, theta, &ydot),
                    constant_coefficient(&terms.partition.m, theta, &ydot),
                )
            })
            .collect())
    }
}

/// `κ = σ_1/σ_min`, `∞` where `σ_min = 0` (also for a zero Jacobian).
#[must_use]
pub fn condition_number(sigma_max: f64, sigma_min: f64) -> f64 {
    if sigma_min > 0.0 {
        sigma_max / sigma_min
    } else {
        f64::INFINITY
    }
}

/// The eigen-decomposition of the symmetric `m`, with the entries under `ε·max|m|` (below its
/// rounding) set to zero first: on matrices whose entries span hundreds of orders of magnitude,
/// nalgebra's implicit QR met subnormal intermediates and returned NaN eigenvalues.
pub(crate) fn symmetric_eigen(m: &DMatrix<f64>) -> SymmetricEigen<f64, Dyn> {
    if m.shape() == (1, 1) {
        return SymmetricEigen {
            eigenvectors: DMatrix::identity(1, 1),
            eigenvalues: DVector::from_element(1, m[(0, 0)]),
        };
    }
    let floor = f64::EPSILON * m.amax();
    SymmetricEigen::new(m.map(|x| if x.abs() < floor { 0.0 } else { x }))
}

/// Orthonormal basis of the column span of `n` (thin QR), sign-fixed so that
/// `diag(R) > 0`.
fn orthonormal_basis(n: &DMatrix<f64>) -> DMatrix<f64> {
    if n.ncols() == 1 {
        // The QR of one column: `n / ‖n‖` (R = ‖n‖ > 0).
        return n / n.norm();
    }
    let qr = n.clone().qr();
    let (q, r) = (qr.q(), qr.r());
    let mut q = q;
    for i in 0..r.nrows().min(q.ncols()) {
        if r[(i, i)] < 0.0 {
            q.column_mut(i).neg_mut();
        }
    }
    q
}

impl Robot {
    /// Analyses the configuration `q`: rank, singular directions and, at a singularity, the
    /// partition, `A` and the classification with the feasible direction.
    ///
    /// ```
    /// use singid::{catalog, AnalysisOptions};
    /// // UR5 at its elbow singularity (θ₃ = 0): a fold.
    /// let robot = catalog::ur5();
    /// let analysis = robot.analyze(&[0.3, -1.0, 0.0, 0.4, 1.1, 0.2], &AnalysisOptions::default())?;
    /// assert_eq!(analysis.classification.name(), "fold");
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] / [`Error::NonFinite`] for a bad `q` (or positions that overflow);
    /// [`Error::InvalidParameter`] for bad tolerances, a task with more rows than joints, or
    /// lengths so large that an entry of J or H exceeds
    /// [`MAX_MAGNITUDE`](crate::second_order::MAX_MAGNITUDE); the partition's errors when a
    /// forced partition does not fit.
    pub fn analyze(&self, q: &[f64], options: &AnalysisOptions) -> Result<Analysis> {
        self.check_q(q)?;
        options.tolerances.validate()?;
        let rows = options.task.as_ref().unwrap_or(self.task()).rows()?;
        let (m, n) = (rows.len(), self.dof());
        if m > n {
            return Err(Error::InvalidParameter {
                name: "task".into(),
                reason: format!(
                    "the task has {m} rows but the robot only {n} joints, so it is rank deficient \
                     everywhere; choose a task of at most {n} rows"
                ),
            });
        }
        let derivatives = Derivatives::new(self, q, rows.clone())?;
        let jacobian = derivatives.jacobian();
        let svd = Svd::new(&jacobian)?;
        let tol = options.tolerances;
        let sigma1 = svd.sigma_max();
        let rounding = derivatives.rounding_level();
        let rank_tolerance = tol.rank_tolerance(sigma1, rounding);
        let near_singular_threshold = tol.near_singular_threshold(sigma1, rounding);
        let rank = svd.rank(rank_tolerance);
        let corank = m - rank;
        let null_space = svd.v.columns(rank, n - rank).into_owned();
        let lost = corank.max(1);
        let mut singular_directions = svd.u.columns(m - lost, lost).into_owned();
        for i in 0..lost {
            canonical_sign(singular_directions.column_mut(i).as_mut_slice());
        }
        let mut analysis = Analysis {
            q: DVector::from_column_slice(q),
            task_rows: rows,
            derivatives,
            jacobian,
            svd,
            rank,
            corank,
            rank_tolerance,
            near_singular_threshold,
            singular_directions,
            null_space,
            singular: None,
            classification: Classification::Regular,
        };
        if corank == 0 {
            if analysis.sigma_min() <= near_singular_threshold {
                analysis.classification = Classification::NearSingular {
                    direction: analysis.singular_directions.column(0).into_owned(),
                };
            }
            return Ok(analysis);
        }
        let (terms, classification) = singular_terms(self, &analysis, &tol, &options.partition)?;
        analysis.singular = Some(terms);
        analysis.classification = classification;
        Ok(analysis)
    }
}

/// The terms of §3–§7 and the verdict at a configuration of rank r < m.
fn singular_terms(
    robot: &Robot,
    analysis: &Analysis,
    tol: &Tolerances,
    choice: &PartitionChoice,
) -> Result<(SingularTerms, Classification)> {
    let (m, r) = (analysis.task_rows.len(), analysis.rank);
    // Uᵀ J with the singular directions in their canonical signs, as column dot products
    // (`tr_mul`): nalgebra's general product of dynamic matrices packs them for a large-matrix
    // kernel.
    let k = analysis.svd.u.columns(0, r).tr_mul(&analysis.jacobian);
    let l = analysis.singular_directions.tr_mul(&analysis.jacobian);
    let partition = Partition::new(&k, choice)?;
    let null_basis = orthonormal_basis(&partition.n);
    // Q = N R⁻¹, so with A = Nᵀ Θ_sym N, A_unit = Qᵀ Θ_sym Q.
    let zero_tolerance = tol.zero_tolerance(
        analysis.derivatives.hessian_scale(),
        analysis.sigma_min(),
        analysis.svd.sigma_max(),
        analysis.derivatives.rounding_level(),
    );
    let lost = m - r;
    let mut theta = Vec::with_capacity(lost);
    let mut a = Vec::with_capacity(lost);
    let mut a_unit = Vec::with_capacity(lost);
    let mut a_eigenvalues = Vec::with_capacity(lost);
    // The first direction's eigenvectors too: at corank 1 they give A's kernel.
    let mut first_eigen = None;
    for dir in analysis.singular_directions.column_iter() {
        let th = analysis.derivatives.theta(&dir.into_owned());
        let sym = symmetric_part(&th);
        let unit = null_basis.tr_mul(&sym.tr_mul(&null_basis));
        // `quadratic_coefficient(N, Θ)`, with Θ's symmetric part formed once.
        a.push(partition.n.tr_mul(&sym.tr_mul(&partition.n)));
        let eigen = symmetric_eigen(&unit);
        let mut eig = eigen.eigenvalues.clone();
        check_finite(
            "eigenvalues of A_unit (the eigen-decomposition failed)",
            eig.as_slice(),
        )?;
        eig.as_mut_slice().sort_by(f64::total_cmp);
        a_eigenvalues.push(eig);
        a_unit.push(unit);
        theta.push(th);
        first_eigen.get_or_insert(eigen);
    }
    let first_eigen = first_eigen.expect("a singular configuration loses a direction");
    let mut terms = SingularTerms {
        k,
        l,
        partition,
        theta,
        a,
        a_unit,
        a_eigenvalues,
        null_basis,
        zero_tolerance,
        third_order: None,
    };
    let classification = if m - r >= 2 {
        Classification::HigherCorank {
            cone: ReachableCone::new(
                analysis.singular_directions.clone(),
                terms.null_basis.clone(),
                terms.a_unit.clone(),
                zero_tolerance,
            ),
        }
    } else {
        let u = analysis.singular_directions.column(0).into_owned();
        // A zero band always decides.
        let decided = definiteness(terms.a_eigenvalues[0].as_slice(), zero_tolerance, 0.0)
            .expect("a zero band decides");
        match decided {
            Definiteness::Positive => Classification::Fold {
                feasible_direction: u,
            },
            Definiteness::Negative => Classification::Fold {
                feasible_direction: -u,
            },
            Definiteness::Indefinite => Classification::TwoSided {
                cause: TwoSidedCause::IndefiniteA,
            },
            Definiteness::Semidefinite => vanishing_a(robot, analysis, &mut terms, &first_eigen, &u),
        }
    };
    Ok((terms, classification))
}

/// The verdict where `A` is semidefinite with a kernel (corank 1, THEORY.md §6): the cubic
/// coefficient `κ` of `d` on the fibre of the regular rows along each kernel direction; both
/// sides where one `κ` is non-zero (beyond [`kappa_tolerance`]), a self-motion where `A ≡ 0`,
/// every `κ` vanishes and the
/// traced fibre keeps `d` and `σ_min` at zero, degenerate otherwise. Stores the kernel
/// direction with the largest `|κ|` in `terms.third_order`. `eig` is the eigen-decomposition
/// of `terms.a_unit[0]` ([`symmetric_eigen`]).
fn vanishing_a(
    robot: &Robot,
    analysis: &Analysis,
    terms: &mut SingularTerms,
    eig: &SymmetricEigen<f64, Dyn>,
    u: &DVector<f64>,
) -> Classification {
    let zero_tolerance = terms.zero_tolerance;
    let u_r = analysis.svd.u.columns(0, analysis.rank).into_owned();
    let mut kernel = Vec::new();
    for (i, &lambda) in eig.eigenvalues.iter().enumerate() {
        if lambda.abs() > zero_tolerance {
            continue;
        }
        let mut dir = &terms.null_basis * eig.eigenvectors.column(i);
        canonical_sign(dir.as_mut_slice());
        kernel.push(ThirdOrder::new(
            &analysis.derivatives,
            u,
            &u_r,
            (&terms.partition.m, &terms.null_basis),
            &terms.theta[0],
            dir,
        ));
    }
    let evidence = |t: &ThirdOrder| t.kappa.abs() / kappa_tolerance(zero_tolerance, t.w0.norm());
    let strongest = kernel
        .iter()
        .max_by(|a, b| evidence(a).total_cmp(&evidence(b)))
        .cloned()
        .expect("a semidefinite A has a kernel");
    let kappa = strongest.kappa;
    let cusp = beyond(kappa.abs(), strongest.kappa_tolerance(zero_tolerance), 0.0) == Some(true);
    terms.third_order = Some(strongest);
    if cusp {
        return Classification::TwoSided {
            cause: TwoSidedCause::Cusp { kappa },
        };
    }
    let a_vanishes = kernel.len() == terms.null_basis.ncols();
    if a_vanishes {
        // With band 1 the verdict is never uncertain.
        let all = kernel.iter().all(|third| {
            let along = AnalysisDirection {
                robot,
                analysis,
                terms,
                u,
                dir: &third.direction,
                w0: &third.w0,
            };
            analysis_verdict(&along) == FibreVerdict::SelfMotion
        });
        if all {
            return Classification::SelfMotion {
                tangent: kernel[0].direction.clone(),
            };
        }
    }
    Classification::Degenerate {
        vanishing: format!(
            "A (eigenvalues {:?}) and the cubic coefficient kappa ({kappa:.3e}) vanish along a null \
             direction (zero tolerance {zero_tolerance:.3e}){}",
            terms.a_eigenvalues[0].as_slice(),
            if a_vanishes {
                ", and the fibre of the regular rows is not a self-motion"
            } else {
                ""
            }
        ),
    }
}
