//! The motion out of a singularity: joint rate and acceleration that start the tool along a
//! requested task direction (THEORY.md §4–§6), and the quadratic of §4 for moving through one.

use nalgebra::DVector;

use crate::analysis::{symmetric_eigen, Analysis, AnalysisOptions, Tolerances};
use crate::classification::Classification;
use crate::cone::ConeReach;
use crate::error::{check_finite, check_positive, check_task_vector, Error, Result};
use crate::fibre::{follow_self_motion, Reconfiguration};
use crate::model::Robot;

/// Whether a requested direction can be taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feasibility {
    /// The returned motion starts the tool along the direction.
    Feasible,
    /// No joint motion starting from rest moves the tool that way (the far side of a fold).
    Infeasible,
    /// Not decided by the terms singid computes (directions on the boundary of a corank ≥ 2
    /// cone, degenerate cases).
    Undecided,
    /// Not reachable locally with the regular rows held, but after the finite reconfiguration
    /// in [`Escape::reconfiguration`] (a self-motion, tool at rest), from whose end the
    /// direction is ordinary first-order motion.
    AfterReconfiguration,
}

/// A joint motion that starts at the singular configuration from rest (`Ẏ(0) = 0`).
///
/// Follow `q(t) = q₀ + q̇ t + ½ q̈ t² + (1/6) q⃛ t³` for small `t`. The tool's displacement along the
/// requested direction grows like `½·magnitude·t²` (order 2) or `(1/6)·magnitude·t³` (order 3,
/// the two-sided curve of §6).
#[derive(Debug, Clone, PartialEq)]
pub struct Escape {
    /// Whether the direction can be taken.
    pub feasibility: Feasibility,
    /// Order in `t` at which the tool leaves along the singular direction: 1 when the request has
    /// no component along it (ordinary motion, `q̇ = 0`, `q̈ = M·a·Y`), 2 for `d̈ = A q̇_s²`, 3
    /// for the cubic of §6; 1 also after a reconfiguration.
    pub order: u8,
    /// Joint rate `q̇ = N q̇_s` (length n); zero when infeasible or undecided.
    pub qdot: DVector<f64>,
    /// Joint acceleration `q̈` (length n). Orders 1 and 2: cancels the second-order drift of the
    /// regular task rows and adds the requested regular component. Order 3: `ρ² w₀` of the
    /// fibre `q₀ + sN + ½s²w₀`, `s = ρt` (§6), which holds the regular rows at second order. A
    /// regular component of the request is not followed at order 3.
    pub qddot: DVector<f64>,
    /// Joint jerk `q⃛` (length n): at order 3, `ρ³ w₁` of the fibre
    /// `q₀ + sN + ½s²w₀ + (1/6)s³w₁`, which holds the regular rows at third order too, so that
    /// they drift at `t⁴` while `d` moves at `t³`; zero otherwise.
    pub qdddot: DVector<f64>,
    /// Predicted acceleration (orders 1 and 2) or jerk (order 3) of the tool along
    /// [`Escape::direction`], the requested direction: `magnitude` where the motion realises the
    /// request (orders 1 and 2; after a reconfiguration, from rest at its end),
    /// `magnitude·(uᵀe)²` at order 3 (the cubic moves the tool along `u` only, `d⃛ = magnitude·uᵀe`
    /// for the unit request `e`); 0 when infeasible or undecided. Its sign says whether the tool
    /// goes the requested way: a feasible escape never reads negative.
    pub predicted: f64,
    /// The requested direction, normalised (length m): what [`Escape::predicted`] refers to.
    pub direction: DVector<f64>,
    /// At a self-motion: the reconfiguration with the tool at rest after which the requested
    /// direction is tracked with every row exact. `qdot` is then zero and `qddot` is
    /// `magnitude·qdot_after`, the acceleration that starts the tool along the direction from
    /// rest at the reconfiguration's end.
    pub reconfiguration: Option<Reconfiguration>,
    /// What was decided, in words.
    pub reason: String,
}

/// Real roots of `A q̇_s² + B q̇_s + (C − d̈*) = 0` and the joint rates they give.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationRoots {
    /// Real roots `q̇_s` (0, 1 or 2 of them), ascending.
    pub roots: Vec<f64>,
    /// `q̇ = M Ẏ + N q̇_s` for each root.
    pub joint_rates: Vec<DVector<f64>>,
    /// `(A, B, C)` of the scalar quadratic, for the chosen partition.
    pub coefficients: (f64, f64, f64),
}

fn require_singular(analysis: &Analysis) -> Result<()> {
    if analysis.classification.is_singular() {
        Ok(())
    } else {
        Err(Error::NotSingular {
            sigma_min: analysis.sigma_min(),
            tolerance: analysis.rank_tolerance,
        })
    }
}

/// `Θ_Y(q̇, q̇)`: the second-order drift of the regular rotated task rows, `U_rᵀ Σ_k q̇_k H_k q̇`.
fn regular_drift(analysis: &Analysis, qdot: &DVector<f64>) -> DVector<f64> {
    let d = &analysis.derivatives;
    let n = qdot.len();
    let mut acc6 = nalgebra::Vector6::zeros();
    for k in 0..n {
        if qdot[k] != 0.0 {
            acc6 += &d.hessian6[k] * qdot * qdot[k];
        }
    }
    let acc = DVector::from_fn(d.rows.len(), |i, _| acc6[d.rows[i]]);
    analysis.svd.u.columns(0, analysis.rank).transpose() * acc
}

impl Robot {
    /// Joint motion that starts the tool along `direction` (a task-space vector of length m, in
    /// the base frame; normalised here) from the singular configuration `q`, with tool
    /// acceleration (order 2) or jerk (order 3) `magnitude` along it.
    ///
    /// # Errors
    /// [`Error::NotSingular`] when `q` is not singular; [`Error::Shape`],
    /// [`Error::NonFinite`] or [`Error::InvalidParameter`] for a bad `direction` or a
    /// non-positive `magnitude`, [`Error::InvalidParameter`] for a magnitude so large that the
    /// joint motion overflows; the errors of [`Robot::analyze`].
    pub fn escape(
        &self,
        q: &[f64],
        direction: &[f64],
        magnitude: f64,
        options: &AnalysisOptions,
    ) -> Result<Escape> {
        let analysis = self.analyze(q, options)?;
        escape_from(self, &analysis, direction, magnitude)
    }

    /// Solves `A q̇_s² + B q̇_s + (C − d̈*) = 0` at the singular configuration `q` for regular task
    /// rates `ydot` (length m − 1) and a requested singular acceleration `dddot` (THEORY.md §4).
    /// Non-redundant corank-1 configurations only (`q̇_s` a scalar).
    ///
    /// # Errors
    /// [`Error::NotSingular`], [`Error::InvalidParameter`] for a redundant or corank ≥ 2
    /// configuration or for `ydot`, `dddot` so large that the quadratic overflows,
    /// [`Error::Shape`] / [`Error::NonFinite`] for bad input.
    pub fn feasible_acceleration(
        &self,
        q: &[f64],
        ydot: &[f64],
        dddot: f64,
        options: &AnalysisOptions,
    ) -> Result<AccelerationRoots> {
        check_finite("dddot", &[dddot])?;
        let analysis = self.analyze(q, options)?;
        acceleration_roots(&analysis, ydot, dddot)
    }
}

impl Robot {
    /// [`Robot::feasible_acceleration`] for a task twist `twist` (length m, the task rows of
    /// `[v; ω]` in the base frame) instead of the rotated regular rates: `Ẏ = U_rᵀ ẋ`. The twist
    /// must have no component along the lost direction `u` (no joint rate gives one at the
    /// singularity: the acceleration along `u` is what `dddot` requests); it may have one of
    /// up to `1e-9·|ẋ|`.
    ///
    /// # Errors
    /// As [`Robot::feasible_acceleration`]; [`Error::Shape`] for a twist of the wrong length,
    /// [`Error::InvalidParameter`] for a twist with a component along `u`.
    pub fn feasible_acceleration_for_twist(
        &self,
        q: &[f64],
        twist: &[f64],
        dddot: f64,
        options: &AnalysisOptions,
    ) -> Result<AccelerationRoots> {
        let analysis = self.analyze(q, options)?;
        require_singular(&analysis)?;
        let m = analysis.task_rows.len();
        check_task_vector("twist", twist, m)?;
        let twist = DVector::from_column_slice(twist);
        let lost = analysis.singular_directions.transpose() * &twist;
        if lost.amax() > 1e-9 * twist.amax() {
            return Err(Error::InvalidParameter {
                name: "twist".into(),
                reason: format!(
                    "it has a component {:.3e} along the lost direction u, which no joint rate gives \
                     at this singularity; request the motion along u with dddot",
                    lost.amax()
                ),
            });
        }
        let ydot = analysis.svd.u.columns(0, analysis.rank).transpose() * &twist;
        acceleration_roots(&analysis, ydot.as_slice(), dddot)
    }
}

/// [`Robot::feasible_acceleration`] on a computed analysis: the real roots of
/// `A q̇_s² + B q̇_s + (C − d̈*) = 0` for the regular rates `ydot` and the requested `dddot`.
///
/// # Errors
/// As [`Robot::feasible_acceleration`].
pub(crate) fn acceleration_roots(analysis: &Analysis, ydot: &[f64], dddot: f64) -> Result<AccelerationRoots> {
    check_finite("dddot", &[dddot])?;
    require_singular(analysis)?;
    let terms = analysis
        .singular
        .as_ref()
        .expect("singular terms at a singularity");
    if analysis.corank != 1 || terms.partition.n.ncols() != 1 {
        return Err(Error::InvalidParameter {
            name: "configuration".into(),
            reason: format!(
                "the scalar quadratic needs corank 1 and n = m; here corank {} with {} secondary joints",
                analysis.corank,
                terms.partition.n.ncols()
            ),
        });
    }
    let (b, c) = analysis.coefficients(ydot)?.remove(0);
    let (a, b) = (terms.a[0][(0, 0)], b[0]);
    let roots = real_roots(
        a,
        b,
        c - dddot,
        terms.zero_tolerance * terms.partition.n.norm_squared(),
    );
    let ydot = DVector::from_column_slice(ydot);
    let base = &terms.partition.m * &ydot;
    let joint_rates: Vec<DVector<f64>> = roots
        .iter()
        .map(|&s| &base + terms.partition.n.column(0) * s)
        .collect();
    let finite = [a, b, c]
        .iter()
        .chain(&roots)
        .chain(joint_rates.iter().flatten())
        .all(|v| v.is_finite());
    if !finite {
        return Err(Error::InvalidParameter {
            name: "ydot and dddot".into(),
            reason: "they are too large: the quadratic's coefficients or roots overflow f64".into(),
        });
    }
    Ok(AccelerationRoots {
        roots,
        joint_rates,
        coefficients: (a, b, c),
    })
}

/// Real roots of `a x² + b x + c`, treating `|a| ≤ zero` as a linear equation.
fn real_roots(a: f64, b: f64, c: f64, zero: f64) -> Vec<f64> {
    if a.abs() <= zero {
        return if b == 0.0 { Vec::new() } else { vec![-c / b] };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    // Numerically stable form: q = −(b + sign(b)√disc)/2, roots q/a and c/q.
    let sq = disc.sqrt();
    let qq = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
    let mut roots = if qq == 0.0 {
        vec![0.0, 0.0]
    } else {
        vec![qq / a, c / qq]
    };
    roots.sort_by(f64::total_cmp);
    if disc == 0.0 {
        roots.truncate(1);
    }
    roots
}

/// [`Robot::escape`] on a computed analysis of `robot`.
///
/// # Errors
/// As [`Robot::escape`].
pub fn escape_from(robot: &Robot, analysis: &Analysis, direction: &[f64], magnitude: f64) -> Result<Escape> {
    let escape = escape_motion(robot, analysis, direction, magnitude)?;
    let finite = (escape.qdot.iter().chain(&escape.qddot).chain(&escape.qdddot))
        .chain([&escape.predicted])
        .all(|v| v.is_finite());
    if finite {
        Ok(escape)
    } else {
        Err(Error::InvalidParameter {
            name: "magnitude".into(),
            reason: format!("{magnitude:e} is too large: the joint motion it asks for overflows f64"),
        })
    }
}

fn escape_motion(robot: &Robot, analysis: &Analysis, direction: &[f64], magnitude: f64) -> Result<Escape> {
    require_singular(analysis)?;
    let m = analysis.task_rows.len();
    check_task_vector("direction", direction, m)?;
    check_positive("magnitude", magnitude)?;
    let dir = DVector::from_column_slice(direction);
    // Scaled by its largest entry first, so that the norm neither overflows nor underflows.
    let largest = dir.amax();
    if largest == 0.0 {
        return Err(Error::InvalidParameter {
            name: "direction".into(),
            reason: "the zero vector has no direction".into(),
        });
    }
    let dir = (dir / largest).normalize();
    let terms = analysis
        .singular
        .as_ref()
        .expect("singular terms at a singularity");
    let n = analysis.q.len();
    let r = analysis.rank;
    let regular = analysis.svd.u.columns(0, r).transpose() * &dir;
    let along: DVector<f64> = analysis.singular_directions.transpose() * &dir;
    let m_mat = &terms.partition.m;
    let zero = DVector::zeros(n);
    let undecided = |reason: String| Escape {
        feasibility: Feasibility::Undecided,
        order: 0,
        qdot: zero.clone(),
        qddot: zero.clone(),
        qdddot: DVector::zeros(n),
        predicted: 0.0,
        direction: dir.clone(),
        reconfiguration: None,
        reason,
    };
    // No motion starts the tool that way (order 2: the second-order terms say so).
    let infeasible = |reason: String| Escape {
        feasibility: Feasibility::Infeasible,
        order: 2,
        ..undecided(reason)
    };
    // Components along the lost directions below this are treated as absent.
    let negligible = 1e-9;
    if along.amax() <= negligible {
        return Ok(Escape {
            feasibility: Feasibility::Feasible,
            order: 1,
            qdot: zero.clone(),
            qddot: m_mat * (&regular * magnitude),
            qdddot: DVector::zeros(n),
            // J q̈ = U_r K M (magnitude U_rᵀe): the tool accelerates along e at `magnitude`.
            predicted: magnitude * regular.norm_squared(),
            direction: dir.clone(),
            reconfiguration: None,
            reason: "the direction lies in the range of J: ordinary first-order motion".into(),
        });
    }
    if let Classification::HigherCorank { cone } = &analysis.classification {
        return Ok(match cone.reach(&dir) {
            ConeReach::Inside { null_rate, curvature } => {
                // d̈ = |Q(x)| ρ² along the request's lost part: ρ² = magnitude·|lost part|/|Q(x)|.
                let lost = along.norm();
                let rho = (magnitude * lost / curvature).sqrt();
                let qdot = null_rate * rho;
                let drift = regular_drift(analysis, &qdot);
                Escape {
                    feasibility: Feasibility::Feasible,
                    order: 2,
                    qddot: m_mat * (&regular * magnitude - drift),
                    qdddot: DVector::zeros(n),
                    qdot,
                    // ẍ = magnitude·U_r U_rᵀe + |Q|ρ²·(unit lost part) = magnitude·e.
                    predicted: magnitude * (regular.norm_squared() + along.norm_squared()),
                    direction: dir.clone(),
                    reconfiguration: None,
                    reason: format!(
                        "corank {}: the lost part of the direction is inside the reachable cone; \
                         second order along a null rate that the cone's map sends onto it",
                        analysis.corank
                    ),
                }
            }
            ConeReach::Outside { best_cosine } => infeasible(format!(
                "corank {}: the lost part of the direction is outside the reachable cone (the \
                 closest reachable direction is at cosine {best_cosine:.6})",
                analysis.corank
            )),
            ConeReach::Undecided => undecided(format!(
                "corank {}: the direction is on the boundary of the reachable cone, or the cone is \
                 {{0}} at second order",
                analysis.corank
            )),
        });
    }

    let delta = along[0];
    let basis = &terms.null_basis;
    let eig = symmetric_eigen(&terms.a_unit[0]);
    // Second order: the unit null direction whose eigenvalue has the sign of δ and the largest
    // magnitude gives d̈ = λ ρ² along u.
    let best = eig
        .eigenvalues
        .iter()
        .enumerate()
        .filter(|(_, &l)| l * delta > 0.0 && l.abs() > terms.zero_tolerance)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    if let Some((i, &lambda)) = best {
        let rho = (magnitude * delta.abs() / lambda.abs()).sqrt();
        let qdot = basis * eig.eigenvectors.column(i) * rho;
        let drift = regular_drift(analysis, &qdot);
        let qddot = m_mat * (&regular * magnitude - drift);
        return Ok(Escape {
            feasibility: Feasibility::Feasible,
            order: 2,
            qdot,
            qddot,
            qdddot: DVector::zeros(n),
            // ẍ = magnitude·U_r U_rᵀe + λρ²·u with λρ² = magnitude·δ: magnitude·e.
            predicted: magnitude * (regular.norm_squared() + delta * delta),
            direction: dir.clone(),
            reconfiguration: None,
            reason: format!("second order: d̈ = A q̇_s² with A = {lambda:.6e} along the null direction"),
        });
    }
    match &analysis.classification {
        Classification::Fold { .. } => Ok(infeasible(
            "fold: the requested side is the far side; the tool can only leave toward sign(A)·u".into(),
        )),
        Classification::TwoSided { .. } => {
            let third = terms
                .third_order
                .as_ref()
                .expect("third-order terms of a two-sided singularity with a vanishing A");
            // The fibre q(s) = q₀ + s n + ½ s² w₀, regular rows held: d''' = κ, oriented so
            // that it has the sign of δ.
            let kappa = third.kappa;
            let sign = if kappa * delta > 0.0 { 1.0 } else { -1.0 };
            let rho = (magnitude * delta.abs() / kappa.abs()).cbrt();
            Ok(Escape {
                feasibility: Feasibility::Feasible,
                order: 3,
                qdot: &third.direction * (sign * rho),
                qddot: &third.w0 * (rho * rho),
                qdddot: &third.w1 * (sign * rho.powi(3)),
                // d⃛ = κ·sign·ρ³ = magnitude·δ along u, the regular rows held.
                predicted: kappa * sign * rho.powi(3) * delta,
                direction: dir.clone(),
                reconfiguration: None,
                reason: format!(
                    "third order (A = 0, a cusp): d''' = kappa = T0 + 3 c.w0 = {kappa:.6e} per unit \
                     null rate on the fibre of the regular rows; both sides reachable"
                ),
            })
        }
        Classification::SelfMotion { tangent } => {
            let found = follow_self_motion(
                robot,
                &analysis.task_rows,
                analysis.q.as_slice(),
                tangent,
                &dir,
                &Tolerances::default(),
            )?;
            Ok(match found {
                Some(reconfiguration) => {
                    let travel = reconfiguration.joint_travel.norm();
                    Escape {
                        feasibility: Feasibility::AfterReconfiguration,
                        order: 1,
                        qdot: zero,
                        qddot: &reconfiguration.qdot_after * magnitude,
                        qdddot: DVector::zeros(n),
                        // From rest at the end, J q̈ = magnitude·J q̇_after = magnitude·e.
                        predicted: magnitude,
                        direction: dir.clone(),
                        reason: format!(
                            "self-motion: no side of u is reachable locally with the regular rows \
                             held; after reconfiguring along the self-motion with the tool at rest \
                             (joint travel {travel:.4}, arc {:.4}), the direction is in the range of J \
                             and tracked with every row exact",
                            reconfiguration.arc_length
                        ),
                        reconfiguration: Some(reconfiguration),
                    }
                }
                None => undecided(
                    "self-motion: no side of u is reachable locally with the regular rows held, and \
                     no reconfiguration along the self-motion within the joint limits brings the \
                     direction into the range of J"
                        .into(),
                ),
            })
        }
        _ => Ok(undecided(format!(
            "{}: not decided by the second- and third-order terms",
            analysis.classification
        ))),
    }
}
