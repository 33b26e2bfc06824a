//! `Robot::analyze`, `Robot::escape` and `Robot::feasible_acceleration` checked against
//! quantities computed without them: the closed forms of THEORY.md §8–§9, the tool's motion
//! integrated along joint paths (`d = ∫uᵀJ q̇`, see `common`), finite differences of the
//! Hessian, and nalgebra's SVD in place of the faer SVD the analysis uses.
//!
//! Error budgets (s the path parameter; the task Hessian's scale is about 1 for these arms):
//! - Second order, `(d(s) + d(−s))/s² = A + c₂s² + c₄s⁴ + …`: two Richardson levels over
//!   `s = 1e-2, 5e-3, 2.5e-3` leave `O(s⁶) ≈ 1e-12`; quadrature and RK4 errors are below
//!   `1e-13`; rounding of `d ≈ s²` adds `ε/s² ≈ 1e-11`. Measured: at most `2e-13` absolute
//!   (`2e-11` relative) on the fibres, `5e-13` relative for the redundant and corank-2 forms;
//!   tolerances `1e-8` relative on fibres, `1e-9` on the forms.
//! - Third order, `6(odd part − s·d'(0))/s³ = d''' + O(s²)`: two levels over
//!   `s = 2e-2, 1e-2, 5e-3`; measured at most `4e-11`, tolerance `1e-8`. Subtracting the linear
//!   term `d'(0) = uᵀJ(q₀)N` (about `1e-13` at a located singularity) matters: left in, it adds
//!   `6d'(0)/s²`, several `1e-9`.
//! - Escapes, `d(t)/(t²/2)` or `d(t)/(t³/6)` with an `O(t)` error, extrapolated once over
//!   `t = 5e-3, 2.5e-3`: measured at most `6e-6` relative, tolerance `1e-4`.
//! - Numerically located singularities have `σ_min < 1e-13 σ_1`; terms evaluated there are off
//!   the singular set by as much, far below the tolerances.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::cusp::{cusp, cuspidal_arm};
use common::{
    fibre_displacement, line_displacement, locate_singular, random_q, richardson, richardson2, rng,
    spherical_wrist_poses, svd, task_jacobian, within_limits,
};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::Rng;
use singid::catalog::{self, PaperParams};
use singid::cone::ConeReach;
use singid::second_order::{mixed_coefficient, symmetric_part};
use singid::{
    Analysis, AnalysisOptions, Classification, DhConvention, DhRow, Error, Feasibility, Frame,
    PartitionChoice, Robot, SingularTerms, Task, Tolerances, TwoSidedCause,
};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn options(task: Option<Task>, partition: PartitionChoice) -> AnalysisOptions {
    AnalysisOptions {
        task,
        partition,
        ..AnalysisOptions::default()
    }
}

fn analyze(robot: &Robot, q: &[f64]) -> Analysis {
    robot
        .analyze(q, &AnalysisOptions::default())
        .expect("valid configuration")
}

fn terms(analysis: &Analysis) -> &SingularTerms {
    analysis
        .singular
        .as_ref()
        .expect("singular terms at a singular configuration")
}

/// The reported singular direction `u` (canonical sign), the one `A`, `c`, `T₀` refer to.
fn singular_u(analysis: &Analysis) -> DVector<f64> {
    analysis.singular_directions.column(0).into_owned()
}

fn fold_direction(analysis: &Analysis) -> DVector<f64> {
    match &analysis.classification {
        Classification::Fold { feasible_direction } => feasible_direction.clone(),
        other => panic!("expected a fold, got {other:?}"),
    }
}

fn random_vector(rng: &mut StdRng, n: usize) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0))
}

/// Angle in `[-π, π]` drawn so that `|sin|` is at least `min_sin` (away from a wrist or elbow
/// singularity).
fn angle_away_from_zero_sine(rng: &mut StdRng, min_sin: f64) -> f64 {
    loop {
        let x: f64 = rng.random_range(-PI..PI);
        if x.sin().abs() >= min_sin {
            return x;
        }
    }
}

/// `d(s) = uᵀ ∫₀ˢ J q' dτ` along `q₀ + τa + ½τ²b`.
fn path_d(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q0: &[f64],
    a: &DVector<f64>,
    b: &DVector<f64>,
    s: f64,
) -> f64 {
    u.dot(&line_displacement(robot, rows, q0, a, b, s))
}

/// `(d(s) + d(−s))/s²` along the straight line `q₀ + τx`: `xᵀΘx + O(s²)`.
fn even_quotient(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q0: &[f64],
    x: &DVector<f64>,
    s: f64,
) -> f64 {
    let zero = DVector::zeros(x.len());
    (path_d(robot, rows, u, q0, x, &zero, s) + path_d(robot, rows, u, q0, x, &zero, -s)) / (s * s)
}

/// `d(s) = uᵀ f(q₀ + s a + ½ s² b)` for the task map `f` of THEORY.md §6: the rows of the tool
/// point's displacement and of the rotation vector of `R R₀ᵀ`, from forward kinematics alone.
fn map_d(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q0: &[f64],
    a: &DVector<f64>,
    b: &DVector<f64>,
    s: f64,
) -> f64 {
    let q: Vec<f64> = (0..q0.len())
        .map(|i| q0[i] + s * a[i] + 0.5 * s * s * b[i])
        .collect();
    u.dot(&map_value(robot, rows, q0, &q))
}

/// `d'''(0)` of the task map along `q₀ + sN + ½s²w` from the odd part of `d`, with the linear
/// term `d'(0) = uᵀJ(q₀)N` removed, Richardson-extrapolated over `s = 4e-2, 2e-2, 1e-2` (the map's values round at
/// `ε`, so smaller steps lose digits to rounding).
fn third_derivative(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q0: &[f64],
    n: &DVector<f64>,
    w: &DVector<f64>,
) -> f64 {
    let slope = u.dot(&(task_jacobian(robot, q0, rows) * n));
    let at = |s: f64| {
        let odd = 0.5 * (map_d(robot, rows, u, q0, n, w, s) - map_d(robot, rows, u, q0, n, w, -s));
        6.0 * (odd - s * slope) / s.powi(3)
    };
    richardson2(at(4e-2), at(2e-2), at(1e-2))
}

/// The symmetric 2×2 (or k×k) matrix of the quadratic form `x ↦ (d(sx) + d(−sx))/s²` on the
/// columns of `basis`, polarised and Richardson-extrapolated over `s = 1e-2, 5e-3, 2.5e-3`.
fn quadratic_form(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q0: &[f64],
    basis: &DMatrix<f64>,
) -> DMatrix<f64> {
    let k = basis.ncols();
    let form = |x: &DVector<f64>| {
        richardson2(
            even_quotient(robot, rows, u, q0, x, 1e-2),
            even_quotient(robot, rows, u, q0, x, 5e-3),
            even_quotient(robot, rows, u, q0, x, 2.5e-3),
        )
    };
    let mut m = DMatrix::zeros(k, k);
    for i in 0..k {
        let ei = basis.column(i).into_owned();
        m[(i, i)] = form(&ei);
        for j in 0..i {
            let ej = basis.column(j).into_owned();
            let off = (form(&(&ei + &ej)) - form(&(&ei - &ej))) / 4.0;
            m[(i, j)] = off;
            m[(j, i)] = off;
        }
    }
    m
}

fn sorted_eigenvalues(m: &DMatrix<f64>) -> Vec<f64> {
    let mut e: Vec<f64> = m.clone().symmetric_eigen().eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    e
}

/// The paper's robot with random `a₁`, `a₂`, `d₄`.
fn random_paper(rng: &mut StdRng) -> (Robot, PaperParams) {
    let params = PaperParams {
        a1: rng.random_range(-0.5..0.5),
        a2: rng.random_range(0.1..1.0),
        d4: rng.random_range(0.1..1.0),
    };
    (catalog::paper(params).expect("valid parameters"), params)
}

/// The first three joints of the paper's robot (prismatic d₁, θ₂, θ₃) with the wrist centre as
/// tool point and the position task: a non-redundant 3 × 3 problem of position rows.
fn paper_arm(params: PaperParams) -> Robot {
    let rows = [
        DhRow::prismatic(params.a1, 0.0, 0.0, 0.0).limited(-1.0, 1.0),
        DhRow::revolute(params.a2, 0.0, 0.0, 0.0).limited(-PI, PI),
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0).limited(-PI, PI),
    ];
    Robot::from_dh("paper arm", DhConvention::Standard, &rows)
        .and_then(|r| r.with_tool(Isometry3::translation(0.0, 0.0, params.d4)))
        .and_then(|r| r.with_task(Task::Position))
        .expect("valid arm")
}

/// UR5 DH lengths used by THEORY.md §9.
const UR5_A2: f64 = -0.425;
const UR5_A3: f64 = -0.39225;
const UR5_D5: f64 = 0.09465;

fn ur5_shoulder(q: &[f64]) -> f64 {
    UR5_A2 * q[1].cos() + UR5_A3 * (q[1] + q[2]).cos() + UR5_D5 * (q[1] + q[2] + q[3]).sin()
}

/// A UR5 configuration on the shoulder singularity `a₂c₂ + a₃c₂₃ + d₅s₂₃₄ = 0`, solved for θ₃
/// and θ₄, away from the elbow and wrist singularities.
fn ur5_shoulder_configuration(rng: &mut StdRng) -> Vec<f64> {
    loop {
        let th2: f64 = rng.random_range(-PI..PI);
        let t: f64 = rng.random_range(-0.9..0.9);
        let c23 = (-UR5_D5 * t - UR5_A2 * th2.cos()) / UR5_A3;
        if c23.abs() > 0.95 {
            continue;
        }
        let th23 = if rng.random_bool(0.5) {
            c23.acos()
        } else {
            -c23.acos()
        };
        let th234 = if rng.random_bool(0.5) {
            t.asin()
        } else {
            PI - t.asin()
        };
        let th3 = th23 - th2;
        if th3.sin().abs() < 0.3 {
            continue;
        }
        let q = vec![
            rng.random_range(-PI..PI),
            th2,
            th3,
            th234 - th23,
            angle_away_from_zero_sine(rng, 0.3),
            rng.random_range(-PI..PI),
        ];
        return q;
    }
}

/// The first five joints of the UR5 (the wrist flange at joint 5's frame) with the task
/// `[vx, vy, vz, ωx, ωy]`: a non-redundant 5 × 5 problem that leaves out an angular row.
fn ur5_five_joints() -> Robot {
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465];
    let a = [0.0, UR5_A2, UR5_A3, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2];
    let rows: Vec<DhRow> = (0..5)
        .map(|i| DhRow::revolute(a[i], alpha[i], d[i], 0.0).limited(-2.0 * PI, 2.0 * PI))
        .collect();
    Robot::from_dh("ur5 (five joints)", DhConvention::Standard, &rows)
        .and_then(|r| r.with_task(Task::Rows(vec![0, 1, 2, 3, 4])))
        .expect("valid arm")
}

/// A UR5 configuration with θ₃ = 0 (elbow), away from the wrist and shoulder singularities.
fn ur5_elbow_configuration(rng: &mut StdRng) -> Vec<f64> {
    loop {
        let q = vec![
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
            0.0,
            rng.random_range(-PI..PI),
            angle_away_from_zero_sine(rng, 0.3),
            rng.random_range(-PI..PI),
        ];
        if ur5_shoulder(&q).abs() > 0.2 {
            return q;
        }
    }
}

/// A UR5 configuration with θ₅ = 0 (wrist), away from the elbow and shoulder singularities.
fn ur5_wrist_configuration(rng: &mut StdRng) -> Vec<f64> {
    loop {
        let q = vec![
            rng.random_range(-PI..PI),
            rng.random_range(-PI..PI),
            angle_away_from_zero_sine(rng, 0.3),
            rng.random_range(-PI..PI),
            0.0,
            rng.random_range(-PI..PI),
        ];
        if ur5_shoulder(&q).abs() > 0.2 {
            return q;
        }
    }
}

/// Numerically located singular configurations from seeded random starts (at most `count`,
/// from at most `attempts` starts).
fn located(robot: &Robot, rows: &[usize], seed: u64, count: usize, attempts: usize) -> Vec<Vec<f64>> {
    let mut rng = rng(seed);
    let mut out = Vec::new();
    for _ in 0..attempts {
        if out.len() == count {
            break;
        }
        let start = random_q(robot, &mut rng, 0.05);
        if let Some(q) = locate_singular(robot, rows, &start) {
            out.push(q);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// 1. The singularity finder against the closed forms
// ---------------------------------------------------------------------------------------------

/// The determinant of THEORY.md §8–§9 for the three robots that have one.
fn closed_form_det(name: &str, q: &[f64]) -> f64 {
    match name {
        "paper" => {
            let p = PaperParams::default();
            p.a2 * p.d4 * q[2].cos() * q[4].sin()
        }
        "ur5" => UR5_A2 * UR5_A3 * q[2].sin() * q[4].sin() * ur5_shoulder(q),
        "puma560" => {
            let (a2, a3, d4) = (0.4318, 0.0203, 0.4318);
            let (c2, c23, s23) = (q[1].cos(), (q[1] + q[2]).cos(), (q[1] + q[2]).sin());
            a2 * q[4].sin() * (a3 * q[2].sin() + d4 * q[2].cos()) * (a2 * c2 + a3 * c23 - d4 * s23)
        }
        _ => unreachable!(),
    }
}

#[test]
fn closed_form_determinants_match_and_located_configurations_lie_on_them() {
    let mut rng = rng(1);
    let mut worst = 0.0_f64;
    for name in ["paper", "ur5", "puma560"] {
        let robot = catalog::by_name(name, &[]).unwrap();
        let rows = robot.task().rows().unwrap();
        // |det J| from the robot's Jacobian equals the closed form at random configurations.
        for _ in 0..20 {
            let q = random_q(&robot, &mut rng, 0.0);
            let det = task_jacobian(&robot, &q, &rows).determinant();
            let err = (det.abs() - closed_form_det(name, &q).abs()).abs();
            worst = worst.max(err);
            assert!(
                err < 1e-14,
                "{name} at {q:?}: det J = {det}, closed form {}",
                closed_form_det(name, &q)
            );
        }
        // The finder lands on the closed-form singular set, inside the joint limits, and the
        // analysis calls the result singular.
        let found = located(&robot, &rows, 11, 6, 60);
        assert!(
            found.len() >= 4,
            "{name}: only {} singular configurations located",
            found.len()
        );
        for q in &found {
            assert!(within_limits(&robot, q));
            let s = svd(&task_jacobian(&robot, q, &rows));
            assert!(s.sigma[5] < 1e-13 * s.sigma[0]);
            assert!(closed_form_det(name, q).abs() < 1e-12, "{name} at {q:?}");
            let analysis = analyze(&robot, q);
            assert!(
                analysis.classification.is_singular(),
                "{name}: {}",
                analysis.classification
            );
            assert_eq!(analysis.rank, 5);
        }
    }
    eprintln!("closed-form |det J| worst absolute error {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 2. The paper's result (THEORY.md §8)
// ---------------------------------------------------------------------------------------------

#[test]
fn paper_robot_arm_branch_reproduces_the_closed_form_of_a() {
    let mut rng = rng(2);
    let mut worst = 0.0_f64;
    let mut cases = 0;
    while cases < 40 {
        let (robot, p) = random_paper(&mut rng);
        if (p.a2 - p.d4).abs() < 0.05 * p.d4 {
            continue;
        }
        for eps in [1.0, -1.0] {
            cases += 1;
            let q = [
                rng.random_range(-0.9..0.9),
                rng.random_range(-PI..PI),
                eps * FRAC_PI_2,
                rng.random_range(-PI..PI),
                angle_away_from_zero_sine(&mut rng, 0.3),
                rng.random_range(-PI..PI),
            ];
            let analysis = robot
                .analyze(&q, &options(None, PartitionChoice::Secondary(vec![1])))
                .unwrap();
            assert_eq!(analysis.corank, 1);
            let t = terms(&analysis);
            assert_eq!(t.partition.secondary, vec![1]);
            // u lies along z₃ (the axis of the 4th joint), with no angular part.
            let u = singular_u(&analysis);
            let state = robot.chain_state(&q).unwrap();
            let z3 = state.axes[3];
            let along = u.fixed_rows::<3>(0).dot(&z3);
            assert!((along.abs() - 1.0).abs() < 1e-12, "u·z₃ = {along}");
            assert!(u.fixed_rows::<3>(3).norm() < 1e-12);
            let a_paper = t.a[0][(0, 0)] * along.signum();
            let expected = -p.a2 * eps * (p.d4 + p.a2 * eps) / p.d4;
            let rel = (a_paper - expected).abs() / expected.abs();
            worst = worst.max(rel);
            assert!(rel < 1e-9, "{p:?}, ε = {eps}: A = {a_paper}, paper {expected}");
            // Meaning: stretched, the wrist centre can only move toward the θ₂ axis; folded,
            // only away from it.
            let f = fold_direction(&analysis);
            let (o2, z2) = (state.origins[1], state.axes[1]);
            let rel_p = state.tool.translation.vector - o2;
            let radial = (rel_p - z2 * rel_p.dot(&z2)).normalize();
            let outward = f.fixed_rows::<3>(0).dot(&radial);
            assert!((outward.abs() - 1.0).abs() < 1e-12);
            assert!(outward * eps < 0.0, "{p:?}, ε = {eps}: f·radial = {outward}");
        }
    }
    eprintln!("paper A worst relative error {worst:.1e} over {cases} cases");
}

// ---------------------------------------------------------------------------------------------
// 3–4. Wrist branches, UR5 folds, and the fibre check on every non-redundant catalog robot
// ---------------------------------------------------------------------------------------------

/// What the fibre check measured at one configuration.
struct FibreMeasure {
    /// `|Richardson(D) − A_unit| / |A_unit|`.
    relative_error: f64,
    /// `e(1e-2)/e(5e-3)`, about 4 for an `O(s²)` error.
    ratio: f64,
}

/// THEORY.md §4: along the fibre `U_rᵀJ q' = 0` through the singular `q` with unit speed,
/// `d(s) = ½ A_unit s² + O(s³)` on both sides, so `(d(s) + d(−s))/s² → A_unit` with an `O(s²)`
/// error, and the tool moves along the reported feasible direction for both signs of s.
fn fibre_check(robot: &Robot, q: &[f64], analysis: &Analysis) -> FibreMeasure {
    let rows = &analysis.task_rows;
    let m = rows.len();
    let t = terms(analysis);
    let a_unit = t.a_unit[0][(0, 0)];
    let f = fold_direction(analysis);
    let u = singular_u(analysis);
    // U frozen at q from nalgebra's SVD; its lost direction agrees with the analysis'.
    let s = svd(&task_jacobian(robot, q, rows));
    assert!(s.u.column(m - 1).dot(&u).abs() > 1.0 - 1e-10);
    let u_r = s.u.columns(0, m - 1).into_owned();
    let start = t.null_basis.column(0).into_owned();
    let fibre = |step: f64| {
        let (xp, xm) = (
            fibre_displacement(robot, rows, &u_r, q, &start, step, 8),
            fibre_displacement(robot, rows, &u_r, q, &start, -step, 8),
        );
        // On the fibre the regular rows do not move.
        assert!((u_r.transpose() * &xp).norm() < 1e-13 && (u_r.transpose() * &xm).norm() < 1e-13);
        (xp, xm)
    };
    let quotient =
        |(xp, xm): &(DVector<f64>, DVector<f64>), step: f64| (u.dot(xp) + u.dot(xm)) / (step * step);
    let (f1, f2, f3) = (fibre(1e-2), fibre(5e-3), fibre(2.5e-3));
    let (d1, d2, d3) = (quotient(&f1, 1e-2), quotient(&f2, 5e-3), quotient(&f3, 2.5e-3));
    // The tool advances along f on both sides of the fibre once the s² term dominates the s³
    // term: at s with |κ|s/3 ≤ |A|/4, κ the third derivative estimated from the odd part.
    let kappa = 3.0 * (u.dot(&f2.0) - u.dot(&f2.1)) / 5e-3_f64.powi(3);
    let step = (0.75 * a_unit.abs() / kappa.abs()).min(5e-3);
    let (xp, xm) = fibre(step);
    for x in [&xp, &xm] {
        let advance = f.dot(x);
        let expected = 0.5 * a_unit.abs() * step * step;
        assert!(
            advance > 0.5 * expected,
            "{} at {q:?}: the tool moved {advance:e} along f, expected about {expected:e}",
            robot.name()
        );
    }
    let extrapolated = richardson2(d1, d2, d3);
    let relative_error = (extrapolated - a_unit).abs() / a_unit.abs();
    let (e1, e2) = (d1 - a_unit, d2 - a_unit);
    let ratio = e1 / e2;
    assert!(
        relative_error < 1e-8,
        "{} at {q:?}: fibre gives {extrapolated:e}, A_unit = {a_unit:e}",
        robot.name()
    );
    // The raw error is the O(s²) truncation of a correct limit, unless already at rounding.
    if e1.abs() > 1e-7 * a_unit.abs() {
        assert!(
            (3.5..4.5).contains(&ratio),
            "{} at {q:?}: error ratio {ratio}",
            robot.name()
        );
    }
    FibreMeasure {
        relative_error,
        ratio,
    }
}

#[test]
fn ur5_elbow_and_shoulder_are_folds_confirmed_on_the_fibre() {
    let mut rng = rng(5);
    let ur5 = catalog::ur5();
    let rows = ur5.task().rows().unwrap();
    let mut worst = 0.0_f64;
    for _ in 0..4 {
        for q in [
            ur5_elbow_configuration(&mut rng),
            ur5_shoulder_configuration(&mut rng),
        ] {
            assert!(ur5_shoulder(&q).abs() < 1e-14 || q[2] == 0.0);
            let s = svd(&task_jacobian(&ur5, &q, &rows));
            assert!(
                s.sigma[5] < 1e-14 * s.sigma[0],
                "closed form not singular: {:?}",
                s.sigma
            );
            let analysis = analyze(&ur5, &q);
            fold_direction(&analysis);
            worst = worst.max(fibre_check(&ur5, &q, &analysis).relative_error);
        }
    }
    eprintln!("UR5 elbow/shoulder fibre check: worst relative error {worst:.1e}");
}

#[test]
fn fibre_check_on_every_non_redundant_catalog_robot() {
    for (seed, name) in (100..).zip(catalog::NAMES) {
        let robot = catalog::by_name(name, &[]).unwrap();
        let rows = robot.task().rows().unwrap();
        if rows.len() != robot.dof() {
            continue;
        }
        let (mut folds, mut marginal, mut vanishing) = (0, 0, 0);
        let (mut worst, mut ratios) = (0.0_f64, Vec::new());
        for q in located(&robot, &rows, seed, 16, 100) {
            if folds == 4 {
                break;
            }
            let analysis = analyze(&robot, &q);
            let s = svd(&task_jacobian(&robot, &q, &rows));
            let t = terms(&analysis);
            let a_unit = t.a_unit[0][(0, 0)];
            if analysis.corank != 1 || s.sigma[rows.len() - 2] < 1e-2 * s.sigma[0] {
                continue;
            }
            if a_unit.abs() > 1e3 * t.zero_tolerance {
                let measure = fibre_check(&robot, &q, &analysis);
                worst = worst.max(measure.relative_error);
                ratios.push(measure.ratio);
                folds += 1;
                continue;
            }
            // |A_unit| within a thousand zero tolerances: the fibre still measures A_unit, to
            // its absolute accuracy, but the side is left to the well-conditioned cases (the
            // s² term is then comparable to the s·uᵀJ(q₀)N ≈ 1e-13·s left by locating q).
            let u = singular_u(&analysis);
            let u_r = s.u.columns(0, rows.len() - 1).into_owned();
            let start = t.null_basis.column(0).into_owned();
            let quotient = |step: f64| {
                let xp = fibre_displacement(&robot, &rows, &u_r, &q, &start, step, 8);
                let xm = fibre_displacement(&robot, &rows, &u_r, &q, &start, -step, 8);
                (u.dot(&xp) + u.dot(&xm)) / (step * step)
            };
            let limit = richardson2(quotient(1e-2), quotient(5e-3), quotient(2.5e-3));
            assert!(
                (limit - a_unit).abs() < 1e-12,
                "{name} at {q:?}: fibre {limit:e}, A_unit {a_unit:e}"
            );
            if a_unit.abs() > t.zero_tolerance {
                assert!(matches!(analysis.classification, Classification::Fold { .. }));
                marginal += 1;
                eprintln!("{name}: marginal fold, A_unit = {a_unit:e}, fibre {limit:e}, at {q:?}");
            } else {
                assert!(
                    !matches!(analysis.classification, Classification::Fold { .. }),
                    "{name}: {} with |A_unit| = {a_unit:e}",
                    analysis.classification
                );
                vanishing += 1;
            }
        }
        assert!(folds >= 3, "{name}: only {folds} folds located");
        eprintln!(
            "{name}: {folds} folds (worst relative error {worst:.1e}, error ratios {:.2}..{:.2}), \
             {marginal} folds with |A_unit| under 1e3 zero tolerances, {vanishing} with A = 0",
            ratios.iter().copied().fold(f64::INFINITY, f64::min),
            ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Third order (THEORY.md §6)
// ---------------------------------------------------------------------------------------------

/// Configurations with `A = 0` that are self-motions (THEORY.md §6, §8): UR5 at θ₅ = 0 and the
/// paper's robot with `a₂ = d₄`, `ε = −1` (full task), and the paper's arm with `a₂ = d₄`,
/// `ε = −1` (position task).
fn self_motion_cases(rng: &mut StdRng) -> Vec<(Robot, Vec<f64>)> {
    let equal = PaperParams {
        a1: 0.1,
        a2: 0.4,
        d4: 0.4,
    };
    let mut cases = Vec::new();
    for _ in 0..2 {
        cases.push((catalog::ur5(), ur5_wrist_configuration(rng)));
        let q = vec![
            rng.random_range(-0.9..0.9),
            rng.random_range(-PI..PI),
            -FRAC_PI_2,
            rng.random_range(-PI..PI),
            angle_away_from_zero_sine(rng, 0.3),
            rng.random_range(-PI..PI),
        ];
        cases.push((catalog::paper(equal).unwrap(), q));
        let q = vec![rng.random_range(-0.9..0.9), rng.random_range(-PI..PI), -FRAC_PI_2];
        cases.push((paper_arm(equal), q));
    }
    cases
}

#[test]
fn vanishing_a_cases_are_self_motions_on_the_fibre() {
    let mut rng = rng(3);
    for (robot, q) in self_motion_cases(&mut rng) {
        let analysis = analyze(&robot, &q);
        let t = terms(&analysis);
        assert!(t.a_unit[0][(0, 0)].abs() <= t.zero_tolerance);
        let third = t.third_order.as_ref().expect("third-order terms where A = 0");
        assert!(
            third.kappa.abs() <= t.zero_tolerance,
            "{}: kappa {}",
            robot.name(),
            third.kappa
        );
        assert!(
            matches!(analysis.classification, Classification::SelfMotion { .. }),
            "{} at {q:?}: {}",
            robot.name(),
            analysis.classification
        );
        // The fibre of the regular rows, integrated apart from the analysis: the tool does not
        // move along u on either side.
        let rows = analysis.task_rows.clone();
        let s = svd(&task_jacobian(&robot, &q, &rows));
        let u_r = s.u.columns(0, rows.len() - 1).into_owned();
        let u = singular_u(&analysis);
        let start = t.null_basis.column(0).into_owned();
        for step in [-2e-2, 2e-2] {
            let x = fibre_displacement(&robot, &rows, &u_r, &q, &start, step, 16);
            assert!(
                u.dot(&x).abs() < 1e-12 && x.norm() < 1e-11,
                "{}: d({step}) = {:e}, |X| = {:e}",
                robot.name(),
                u.dot(&x),
                x.norm()
            );
        }
    }
}

/// A chain of more than 7 joints takes the fibre test in dynamic matrices. A UR5 with two more
/// joints on its last axis (n = 8: no offset, no twist, so the tool pose is the UR5's at
/// `(θ₁ … θ₅, θ₆ + θ₇ + θ₈)`) is singular at θ₅ = 0 with a three-dimensional null space on which
/// `A` vanishes. The fibre of its regular rows is the UR5's, times the two motions of the joints
/// that share the axis: a self-motion along every null direction exactly where the UR5 has one.
#[test]
fn an_eight_joint_wrist_is_a_self_motion_like_the_ur5s() {
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823, 0.0, 0.0];
    let a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0];
    let rows: Vec<DhRow> = (0..8)
        .map(|i| DhRow::revolute(a[i], alpha[i], d[i], 0.0))
        .collect();
    let robot = Robot::from_dh(
        "ur5, two more joints on its last axis",
        DhConvention::Standard,
        &rows,
    )
    .expect("valid table");
    let ur5 = catalog::ur5();
    let mut rng = rng(31);
    for _ in 0..4 {
        let q6 = ur5_wrist_configuration(&mut rng);
        let (t7, t8) = (rng.random_range(-PI..PI), rng.random_range(-PI..PI));
        let mut q = q6.clone();
        q[5] -= t7 + t8;
        q.extend([t7, t8]);
        let reference = analyze(&ur5, &q6);
        let analysis = analyze(&robot, &q);
        assert!(
            (robot.fk(&q).unwrap().to_homogeneous() - ur5.fk(&q6).unwrap().to_homogeneous()).amax() < 1e-14,
            "the chain is the UR5 at {q6:?}"
        );
        assert!(matches!(
            reference.classification,
            Classification::SelfMotion { .. }
        ));
        assert_eq!((analysis.rank, analysis.null_space.ncols()), (5, 3), "at {q:?}");
        let t = terms(&analysis);
        assert!(
            t.a_eigenvalues[0].amax() <= t.zero_tolerance,
            "at {q:?}: {}",
            t.a_eigenvalues[0]
        );
        assert!(
            matches!(analysis.classification, Classification::SelfMotion { .. }),
            "at {q:?}: {}",
            analysis.classification
        );
    }
}

/// `d'''` of the task map along `q₀ + s n + ½ s² w` is `T₀ + 3 cᵀw` (map's `T₀`, `c = Θ_sym n`)
/// for every w and unit n, whatever rows the task holds; `κ` is its value at `w₀`, which holds
/// the regular rows at second order.
#[test]
fn cubic_coefficient_is_the_third_derivative_of_the_task_map() {
    let ur5 = catalog::ur5();
    let mut rng = rng(6);
    let (mut worst, mut widest) = (0.0_f64, 0.0_f64);
    for rows in [vec![0, 1, 2, 3, 4, 5], vec![0, 1, 2, 3, 4], vec![0, 1, 2, 4]] {
        let task = Some(Task::Rows(rows.clone()));
        for q in located(&ur5, &rows, 7, 3, 30) {
            let analysis = ur5
                .analyze(&q, &options(task.clone(), PartitionChoice::Auto))
                .unwrap();
            let t = terms(&analysis);
            let u = singular_u(&analysis);
            let theta = &t.theta[0];
            for _ in 0..3 {
                let dir = (&t.null_basis * random_vector(&mut rng, t.null_basis.ncols())).normalize();
                let w = random_vector(&mut rng, 6);
                let measured = third_derivative(&ur5, &rows, &u, &q, &dir, &w);
                let t0 = analysis.derivatives.map_third_order(&u, &dir);
                let predicted = t0 + 3.0 * mixed_coefficient(theta, &dir).dot(&w);
                worst = worst.max((measured - predicted).abs());
                widest = widest.max(measured.abs());
                assert!(
                    (measured - predicted).abs() < 1e-8,
                    "rows {rows:?}: d''' {measured:e} vs T0 + 3c.w {predicted:e}"
                );
                // c is THEORY's Θ_sym n.
                let c = mixed_coefficient(theta, &dir);
                assert!((c - symmetric_part(theta) * &dir).norm() < 1e-15);
            }
        }
    }
    assert!(widest > 1e-2, "only small third derivatives met: {widest:e}");
    eprintln!("d''' of the task map = T0 + 3 c.w: worst absolute error {worst:.1e}");
}

/// `ThirdOrder::w0` and `w1` hold the regular rows: along `q₀ + s n + ½ s² w₀ + (1/6) s³ w₁`
/// they move at `s⁴`, while along the straight line they move at `s²`.
#[test]
fn fibre_terms_hold_the_regular_rows() {
    let mut rng = rng(5);
    for (robot, q) in self_motion_cases(&mut rng) {
        let analysis = analyze(&robot, &q);
        let t = terms(&analysis);
        let third = t.third_order.as_ref().unwrap();
        let rows = analysis.task_rows.clone();
        let u_r = analysis.svd.u.columns(0, analysis.rank).into_owned();
        let held = |s: f64| {
            let qs: Vec<f64> = (0..q.len())
                .map(|i| {
                    q[i] + s * third.direction[i] + 0.5 * s * s * third.w0[i] + s * s * s / 6.0 * third.w1[i]
                })
                .collect();
            (u_r.transpose() * map_value(&robot, &rows, &q, &qs)).norm()
        };
        let (a, b) = (held(2e-2), held(1e-2));
        assert!(
            a < 1e-6 && (b < a / 10.0 || b < 1e-13),
            "{}: |Y| = {a:e} at 2e-2, {b:e} at 1e-2",
            robot.name()
        );
    }
}

/// The task map's value at `q` relative to `q0` (see [`map_d`]).
fn map_value(robot: &Robot, rows: &[usize], q0: &[f64], q: &[f64]) -> DVector<f64> {
    let (p0, p) = (robot.fk(q0).unwrap(), robot.fk(q).unwrap());
    let dp = p.translation.vector - p0.translation.vector;
    let phi = (p.rotation * p0.rotation.inverse()).scaled_axis();
    let full = [dp.x, dp.y, dp.z, phi.x, phi.y, phi.z];
    DVector::from_iterator(rows.len(), rows.iter().map(|&r| full[r]))
}

#[test]
fn escape_from_a_cusp_reaches_both_sides_with_the_regular_rows_held() {
    let robot = cuspidal_arm();
    let rows = vec![0, 1, 2];
    let opts = AnalysisOptions::default();
    for (theta2, theta3) in [(-1.37175, -3.00083), (2.26513, 1.15864)] {
        let q = cusp(&robot, theta2, theta3);
        let analysis = analyze(&robot, &q);
        let Classification::TwoSided {
            cause: TwoSidedCause::Cusp { kappa },
        } = analysis.classification
        else {
            panic!("{q:?}: {}", analysis.classification);
        };
        assert!(kappa.abs() > 0.5, "kappa {kappa}");
        let u = singular_u(&analysis);
        let u_r = analysis.svd.u.columns(0, 2).into_owned();
        for side in [1.0, -1.0] {
            let e = robot.escape(&q, (&u * side).as_slice(), 1.0, &opts).unwrap();
            assert_eq!(
                (e.feasibility, e.order),
                (Feasibility::Feasible, 3),
                "{}",
                e.reason
            );
            // The jerk along the requested direction ±u: positive on both sides.
            assert!((e.predicted - 1.0).abs() < 1e-12, "{}", e.predicted);
            assert!((&e.direction - &u * side).amax() < 1e-15);
            // The integrated motion q₀ + q̇t + ½q̈t² + (1/6)q⃛t³ on the task map.
            let at = |t: f64| {
                let qt: Vec<f64> = (0..3)
                    .map(|i| q[i] + e.qdot[i] * t + 0.5 * e.qddot[i] * t * t + e.qdddot[i] * t.powi(3) / 6.0)
                    .collect();
                map_value(&robot, &rows, &q, &qt)
            };
            let d: Vec<f64> = TIMES.iter().map(|&t| u.dot(&at(t)) / (t.powi(3) / 6.0)).collect();
            assert_converges(&d, side * e.predicted, 1e-3, "cusp escape d/(t³/6)");
            // The regular rows' drift is of lower order than d: their ratio shrinks with t.
            let ratio: Vec<f64> = TIMES
                .iter()
                .map(|&t| {
                    let x = at(t);
                    (u_r.transpose() * &x).norm() / u.dot(&x).abs()
                })
                .collect();
            assert!(
                ratio[2] < 0.6 * ratio[1] && ratio[1] < 0.6 * ratio[0] && ratio[0] < 0.1,
                "|Y|/|d| = {ratio:?}"
            );
        }
    }
}

#[test]
fn escape_from_a_self_motion_reconfigures_with_the_tool_at_rest() {
    let mut rng = rng(17);
    let opts = AnalysisOptions::default();
    let puma = catalog::puma560();
    let mut cases = self_motion_cases(&mut rng);
    cases.push((puma, vec![0.3, -0.5, 0.7, 0.4, 0.0, 0.2]));
    for (robot, q) in cases {
        let analysis = analyze(&robot, &q);
        let rows = analysis.task_rows.clone();
        let u = singular_u(&analysis);
        for side in [1.0, -1.0] {
            let target = &u * side;
            let e = robot.escape(&q, target.as_slice(), 1.0, &opts).unwrap();
            assert_eq!(e.feasibility, Feasibility::AfterReconfiguration, "{}", e.reason);
            let r = e.reconfiguration.as_ref().unwrap();
            // The tool is at rest: the end pose is the start pose.
            let drift = map_value(&robot, &rows, &q, r.q.as_slice()).amax();
            assert!(drift < 1e-12, "{}: pose moved by {drift:e}", robot.name());
            // From there the requested side is reached with every row exact, by Newton's
            // method on the task map from the end of the reconfiguration, and in few radians.
            let goal = &target * 0.01;
            let mut qk = r.q.clone();
            for _ in 0..30 {
                let residual = map_value(&robot, &rows, &q, qk.as_slice()) - &goal;
                if residual.amax() < 1e-13 {
                    break;
                }
                let j = task_jacobian(&robot, qk.as_slice(), &rows);
                let step = j.svd(true, true).solve(&residual, 1e-10).unwrap();
                qk -= step;
            }
            let reached = map_value(&robot, &rows, &q, qk.as_slice()) - &goal;
            assert!(
                reached.amax() < 1e-12 && (&qk - &r.q).norm() < 0.2,
                "{}: side {side}: residual {:e}, |dq| {}",
                robot.name(),
                reached.amax(),
                (&qk - &r.q).norm()
            );
            // The returned rate at the end moves the tool along the target at unit speed.
            let j = task_jacobian(&robot, r.q.as_slice(), &rows);
            assert!((j * &r.qdot_after - &target).norm() < 1e-9);
        }
    }
}

#[test]
fn cubic_term_t0_matches_finite_differences_of_the_hessian() {
    let mut rng = rng(8);
    let mut cases = self_motion_cases(&mut rng);
    let ur5 = catalog::ur5();
    cases.push((ur5.clone(), ur5_elbow_configuration(&mut rng)));
    let puma = catalog::puma560();
    for q in located(&puma, &[0, 1, 2, 3, 4, 5], 8, 2, 20) {
        cases.push((puma.clone(), q));
    }
    let mut worst = 0.0_f64;
    let mut largest = 0.0_f64;
    for (robot, q) in cases {
        let analysis = analyze(&robot, &q);
        let rows = analysis.task_rows.clone();
        let u = singular_u(&analysis);
        let null = terms(&analysis).null_basis.column(0).into_owned();
        // Along the null direction and along a random one (T₀ = uᵀD³f(n, n, n) needs neither).
        for dir in [null, random_vector(&mut rng, robot.dof()).normalize()] {
            // g(s) = uᵀ H(q₀ + s·dir)(dir, dir) from the robot's Hessian.
            let g = |s: f64| {
                let qs: Vec<f64> = q.iter().zip(dir.iter()).map(|(a, b)| a + s * b).collect();
                let h = robot.hessian(&qs, Frame::Base).unwrap();
                (0..robot.dof())
                    .map(|k| {
                        let col = h[k].clone() * &dir;
                        dir[k] * rows.iter().enumerate().map(|(i, &r)| u[i] * col[r]).sum::<f64>()
                    })
                    .sum::<f64>()
            };
            let central = |h: f64| (g(h) - g(-h)) / (2.0 * h);
            let fd = richardson(central(1e-3), central(5e-4));
            let t0 = analysis.derivatives.third_order(&u, &dir);
            worst = worst.max((fd - t0).abs());
            largest = largest.max(t0.abs());
            assert!(
                (fd - t0).abs() < 1e-9,
                "{}: T0 = {t0:e}, finite differences {fd:e}",
                robot.name()
            );
        }
    }
    assert!(largest > 0.05, "no case with a sizeable T0");
    eprintln!("T0 against finite differences: worst absolute error {worst:.1e} (|T0| up to {largest:.2})");
}

// ---------------------------------------------------------------------------------------------
// 6. Invariance
// ---------------------------------------------------------------------------------------------

#[test]
fn flipping_u_flips_a_but_not_the_feasible_direction() {
    let mut rng = rng(9);
    let ur5 = catalog::ur5();
    for _ in 0..5 {
        let q = ur5_elbow_configuration(&mut rng);
        let analysis = analyze(&ur5, &q);
        let t = terms(&analysis);
        let u = singular_u(&analysis);
        let n = &t.partition.n;
        let a_plus = (n.transpose() * symmetric_part(&analysis.derivatives.theta(&u)) * n)[(0, 0)];
        let a_minus = (n.transpose() * symmetric_part(&analysis.derivatives.theta(&-&u)) * n)[(0, 0)];
        assert!((a_plus - t.a[0][(0, 0)]).abs() <= 1e-15 * a_plus.abs().max(1.0));
        // Exactly: Θ is linear in u and every operation commutes with negation.
        assert_eq!(a_minus.to_bits(), (-a_plus).to_bits());
        assert_eq!(&u * a_plus.signum(), -&u * a_minus.signum());
        assert_eq!(fold_direction(&analysis), &u * a_plus.signum());
    }
}

fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    r.cross_matrix()
}

#[test]
fn moving_the_tool_point_transforms_f_as_a_covector() {
    let mut rng = rng(10);
    let ur5 = catalog::ur5();
    let paper = catalog::paper(PaperParams::default()).unwrap();
    let mut worst = (0.0_f64, 0.0_f64);
    let mut configurations = Vec::new();
    for _ in 0..3 {
        configurations.push((ur5.clone(), ur5_elbow_configuration(&mut rng)));
        configurations.push((ur5.clone(), ur5_shoulder_configuration(&mut rng)));
        configurations.push((ur5.clone(), ur5_wrist_configuration(&mut rng)));
        let q = vec![0.1, rng.random_range(-PI..PI), FRAC_PI_2, 0.4, 1.0, -0.2];
        configurations.push((paper.clone(), q));
    }
    for (robot, q) in configurations {
        let offset = Vector3::from_fn(|_, _| rng.random_range(-0.3..0.3));
        let spin = UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)));
        let moved = robot
            .clone()
            .with_tool(Isometry3::from_parts(offset.into(), spin))
            .unwrap();
        let before = analyze(&robot, &q);
        let after = analyze(&moved, &q);
        assert_eq!(before.classification.name(), after.classification.name());
        // ρ = p' − p in the base frame; v' = v + ω × ρ, so J' = T J with
        // T = [[I, −[ρ]×], [0, I]], and u'ᵀJ' = 0 for u' ∝ T⁻ᵀu = [u_v; u_ω − ρ × u_v].
        let rho = moved.fk(&q).unwrap().translation.vector - robot.fk(&q).unwrap().translation.vector;
        let cotransform = |x: &DVector<f64>| {
            let v = x.fixed_rows::<3>(0).into_owned();
            let w = x.fixed_rows::<3>(3) - skew(&rho) * v;
            DVector::from_iterator(6, v.iter().chain(w.iter()).copied())
        };
        let (u, u_moved) = (singular_u(&before), singular_u(&after));
        let image = cotransform(&u);
        let alpha = image.norm();
        let sign = u_moved.dot(&image).signum();
        assert!((&u_moved * sign - &image / alpha).norm() < 1e-9);
        // d' = u'ᵀx' changes at the rate uᵀJq̇/α along null motions, so A_unit' = A_unit/α (a
        // positive factor once u' is oriented as T⁻ᵀu).
        let (a0, a1) = (terms(&before).a_unit[0][(0, 0)], terms(&after).a_unit[0][(0, 0)]);
        if let Classification::Fold { feasible_direction } = &before.classification {
            let expected = cotransform(feasible_direction).normalize();
            let got = fold_direction(&after);
            worst.0 = worst.0.max((&got - &expected).norm());
            assert!(
                (&got - &expected).norm() < 1e-9,
                "{}: f' = {got}, T⁻ᵀf ∝ {expected}",
                robot.name()
            );
            let rel = (a1 * sign * alpha - a0).abs() / a0.abs();
            worst.1 = worst.1.max(rel);
            assert!(
                rel < 1e-9,
                "{}: A_unit {a0:e} → {a1:e}, α = {alpha}",
                robot.name()
            );
        }
    }
    eprintln!(
        "tool point moved: f' worst error {:.1e}, A_unit·α worst relative error {:.1e}",
        worst.0, worst.1
    );
}

#[test]
fn placing_the_base_rotates_the_feasible_direction() {
    let mut rng = rng(11);
    let ur5 = catalog::ur5();
    let puma = catalog::puma560();
    let arm = paper_arm(PaperParams::default());
    let mut cases = Vec::new();
    for _ in 0..3 {
        cases.push((ur5.clone(), ur5_elbow_configuration(&mut rng)));
        cases.push((ur5.clone(), ur5_wrist_configuration(&mut rng)));
        cases.push((arm.clone(), vec![0.2, rng.random_range(-PI..PI), FRAC_PI_2]));
    }
    for q in located(&puma, &[0, 1, 2, 3, 4, 5], 12, 3, 20) {
        cases.push((puma.clone(), q));
    }
    for (robot, q) in cases {
        let translation = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-1.8..1.8)));
        let placed = robot
            .clone()
            .with_base(Isometry3::from_parts(translation.into(), rotation))
            .unwrap();
        let before = analyze(&robot, &q);
        let after = analyze(&placed, &q);
        assert_eq!(before.classification.name(), after.classification.name());
        let r = rotation.to_rotation_matrix().into_inner();
        let rotate = |x: &DVector<f64>| {
            let mut out = x.clone();
            for block in 0..x.len() / 3 {
                let v = r * x.fixed_rows::<3>(3 * block);
                out.fixed_rows_mut::<3>(3 * block).copy_from(&v);
            }
            out
        };
        let (a0, a1) = (terms(&before).a_unit[0][(0, 0)], terms(&after).a_unit[0][(0, 0)]);
        assert!((a0.abs() - a1.abs()).abs() <= 1e-12 * a0.abs().max(1e-3));
        if let Classification::Fold { feasible_direction } = &before.classification {
            let got = fold_direction(&after);
            assert!(
                (&got - rotate(feasible_direction)).norm() < 1e-12,
                "{}: {got}",
                robot.name()
            );
        }
    }
}

#[test]
fn the_partition_changes_only_the_scale_of_a() {
    let mut rng = rng(12);
    let ur5 = catalog::ur5();
    let paper = catalog::paper(PaperParams::default()).unwrap();
    let mut cases = Vec::new();
    for _ in 0..2 {
        cases.push((ur5.clone(), ur5_elbow_configuration(&mut rng)));
        cases.push((ur5.clone(), ur5_shoulder_configuration(&mut rng)));
        cases.push((ur5.clone(), ur5_wrist_configuration(&mut rng)));
        cases.push((
            paper.clone(),
            vec![0.1, rng.random_range(-PI..PI), -FRAC_PI_2, 0.3, 0.9, 0.0],
        ));
    }
    let mut worst = 0.0_f64;
    for (robot, q) in cases {
        let reference = analyze(&robot, &q);
        let unit = terms(&reference).a_unit[0][(0, 0)];
        let null = reference.null_space.column(0).into_owned();
        let scale = analyze(&robot, &q).derivatives.hessian_scale();
        let mut valid = 0;
        for j in 0..robot.dof() {
            let result = robot.analyze(&q, &options(None, PartitionChoice::Secondary(vec![j])));
            // K_p (K without column j) is singular exactly when the null vector has no
            // component at joint j.
            match result {
                Ok(analysis) => {
                    assert!(
                        null[j].abs() > 1e-6,
                        "{}: joint {j} accepted with N_j = {:e}",
                        robot.name(),
                        null[j]
                    );
                    valid += 1;
                    let t = terms(&analysis);
                    assert_eq!(analysis.classification.name(), reference.classification.name());
                    if let Classification::Fold { feasible_direction } = &reference.classification {
                        assert_eq!(fold_direction(&analysis), *feasible_direction);
                    }
                    let a_unit = t.a_unit[0][(0, 0)];
                    let a = t.a[0][(0, 0)];
                    let norm2 = t.partition.n.norm_squared();
                    worst = worst.max((a_unit - unit).abs() / scale);
                    assert!(
                        (a_unit - unit).abs() < 1e-10 * scale,
                        "{}: A_unit {a_unit:e} vs {unit:e}",
                        robot.name()
                    );
                    assert!((a - a_unit * norm2).abs() <= 1e-12 * scale * norm2);
                    assert_eq!(t.partition.n[(j, 0)].to_bits(), 1.0_f64.to_bits());
                }
                Err(Error::SingularPartition { rcond }) => {
                    assert!(
                        null[j].abs() < 1e-6,
                        "{}: joint {j} refused with N_j = {:e}",
                        robot.name(),
                        null[j]
                    );
                    assert!(rcond < 1e-8);
                }
                Err(other) => panic!("unexpected error {other}"),
            }
        }
        assert!(valid >= 2, "{}: only {valid} valid partitions", robot.name());
    }
    eprintln!("partitions: A_unit worst deviation {worst:.1e} (relative to the Hessian scale)");
}

#[test]
fn the_partition_of_a_redundant_arm_rotates_a_within_the_null_space() {
    let panda = catalog::panda();
    let rows: Vec<usize> = (0..6).collect();
    for q in located(&panda, &rows, 13, 2, 40) {
        let reference = analyze(&panda, &q);
        let eig = &terms(&reference).a_eigenvalues[0];
        let mut valid = 0;
        for i in 0..7 {
            for j in (i + 1)..7 {
                let Ok(analysis) = panda.analyze(&q, &options(None, PartitionChoice::Secondary(vec![i, j])))
                else {
                    continue;
                };
                valid += 1;
                let t = terms(&analysis);
                assert_eq!(analysis.classification.name(), reference.classification.name());
                assert!((&t.a_eigenvalues[0] - eig).norm() < 1e-10);
                // A = Nᵀ Θ_sym N and A_unit = Qᵀ Θ_sym Q with N = Q R, R = QᵀN.
                let r = t.null_basis.transpose() * &t.partition.n;
                assert!(
                    (r.transpose() * &t.a_unit[0] * &r - &t.a[0]).norm() < 1e-11 * t.a[0].norm().max(1.0)
                );
            }
        }
        assert!(valid >= 10);
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Redundant arms
// ---------------------------------------------------------------------------------------------

#[test]
fn redundant_arms_a_unit_eigenvalues_match_the_integrated_quadratic_form() {
    let mut worst = 0.0_f64;
    for (seed, name) in [(20, "panda"), (21, "iiwa14")] {
        let robot = catalog::by_name(name, &[]).unwrap();
        let rows: Vec<usize> = (0..6).collect();
        let mut checked = 0;
        for q in located(&robot, &rows, seed, 4, 60) {
            let analysis = analyze(&robot, &q);
            let s = svd(&task_jacobian(&robot, &q, &rows));
            if analysis.corank != 1 || s.sigma[4] < 1e-2 * s.sigma[0] {
                continue;
            }
            let t = terms(&analysis);
            let basis = &t.null_basis;
            // The basis is orthonormal and spans the null space of J (checked with J alone).
            assert!((basis.transpose() * basis - DMatrix::identity(2, 2)).norm() < 1e-12);
            assert!((task_jacobian(&robot, &q, &rows) * basis).norm() < 1e-11);
            let u = singular_u(&analysis);
            let fd = quadratic_form(&robot, &rows, &u, &q, basis);
            let (got, want) = (sorted_eigenvalues(&fd), t.a_eigenvalues[0].as_slice().to_vec());
            // Relative to the largest eigenvalue, with a floor at the Hessian's scale for
            // configurations where A vanishes altogether.
            let scale = want
                .iter()
                .fold(1e-3 * analysis.derivatives.hessian_scale(), |m, x| m.max(x.abs()));
            for (g, w) in got.iter().zip(&want) {
                worst = worst.max((g - w).abs() / scale);
                assert!(
                    (g - w).abs() < 1e-9 * scale,
                    "{name}: eigenvalues {want:?}, integrated {got:?}"
                );
            }
            // The verdict follows the signs of the integrated eigenvalues.
            let zero = 1e3 * t.zero_tolerance;
            let (pos, neg) = (got.iter().any(|&e| e > zero), got.iter().any(|&e| e < -zero));
            match &analysis.classification {
                Classification::TwoSided {
                    cause: TwoSidedCause::IndefiniteA,
                } => assert!(pos && neg),
                Classification::Fold { .. } => assert!(pos != neg && got.iter().all(|e| e.abs() > zero)),
                Classification::TwoSided { .. } | Classification::Degenerate { .. } => {
                    assert!(got.iter().any(|e| e.abs() < zero));
                }
                Classification::SelfMotion { .. } => assert!(got.iter().all(|e| e.abs() < zero)),
                other => panic!("{name}: unexpected {other:?}"),
            }
            // For the position rows the integral is the FK displacement.
            let x = basis.column(0).into_owned();
            let zero_b = DVector::zeros(7);
            let moved: Vec<f64> = q.iter().zip(x.iter()).map(|(a, b)| a + 0.05 * b).collect();
            let dp = robot.fk(&moved).unwrap().translation.vector - robot.fk(&q).unwrap().translation.vector;
            let integral = line_displacement(&robot, &rows, &q, &x, &zero_b, 0.05);
            assert!((integral.fixed_rows::<3>(0) - dp).norm() < 1e-13);
            checked += 1;
        }
        assert!(checked >= 2, "{name}: only {checked} configurations checked");
    }
    eprintln!("redundant A_unit eigenvalues: worst relative error {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 8. Corank two
// ---------------------------------------------------------------------------------------------

#[test]
fn ur5_elbow_with_wrist_singularity_is_corank_one_and_a_self_motion() {
    let ur5 = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    let mut rng = rng(14);
    let (mut low, mut high) = (f64::INFINITY, 0.0_f64);
    for _ in 0..6 {
        let mut q = ur5_elbow_configuration(&mut rng);
        q[4] = 0.0;
        let s = svd(&task_jacobian(&ur5, &q, &rows));
        low = low.min(s.sigma[4]);
        high = high.max(s.sigma[4]);
        // Rank 5, not 4: one singular value is zero, the fifth is not.
        assert!(s.sigma[5] < 1e-15 * s.sigma[0]);
        assert!(s.sigma[4] > 1e-3, "σ₅ = {}", s.sigma[4]);
        let analysis = analyze(&ur5, &q);
        assert_eq!(analysis.corank, 1);
        assert!(
            matches!(analysis.classification, Classification::SelfMotion { .. }),
            "{}",
            analysis.classification
        );
        let t = terms(&analysis);
        let third = t.third_order.as_ref().expect("third-order terms");
        assert!(t.a_unit[0][(0, 0)].abs() <= t.zero_tolerance);
        assert!(third.kappa.abs() <= t.zero_tolerance);
        // The fibre of the regular rows, integrated apart from the analysis: the wrist's
        // self-motion, the tool at rest on both sides.
        let u_r = s.u.columns(0, 5).into_owned();
        let start = t.null_basis.column(0).into_owned();
        for step in [-2e-2, 2e-2] {
            let x = fibre_displacement(&ur5, &rows, &u_r, &q, &start, step, 16);
            assert!(x.norm() < 1e-11, "|X({step})| = {:e}", x.norm());
        }
    }
    eprintln!("UR5 θ₃ = θ₅ = 0: σ₅ in [{low:.3}, {high:.3}]; a self-motion, the tool at rest on the fibre");
}

/// [`spherical_wrist_poses`] for θ₄ ∈ {0, π} (corank 2) and two other θ₄ (rank 5): the rank
/// drops to 4 only when the arm's null motion rotates the tool about an axis the wrist can also
/// produce, which happens for `sin θ₄ = 0`.
fn corank_two_cases(rng: &mut StdRng) -> Vec<(Robot, Vec<f64>, bool)> {
    let mut cases = Vec::new();
    for (theta4, corank_two) in [(0.0, true), (PI, true), (0.7, false), (-2.0, false)] {
        for (robot, q) in spherical_wrist_poses(rng, theta4) {
            cases.push((robot, q, corank_two));
        }
    }
    cases
}

#[test]
fn spherical_wrist_robots_reach_corank_two_and_each_a_k_matches_the_integrated_form() {
    let mut rng = rng(15);
    let mut worst = 0.0_f64;
    for (robot, q, corank_two) in corank_two_cases(&mut rng) {
        let rows: Vec<usize> = (0..6).collect();
        let s = svd(&task_jacobian(&robot, &q, &rows));
        let analysis = analyze(&robot, &q);
        if !corank_two {
            assert!(
                s.sigma[4] > 1e-2,
                "{} at {q:?}: σ₅ = {}",
                robot.name(),
                s.sigma[4]
            );
            assert_eq!(analysis.corank, 1);
            continue;
        }
        assert!(
            s.sigma[4] < 1e-13 * s.sigma[0],
            "{}: σ = {:?}",
            robot.name(),
            s.sigma
        );
        assert_eq!(analysis.corank, 2);
        let Classification::HigherCorank { cone } = &analysis.classification else {
            panic!("{}: {}", robot.name(), analysis.classification);
        };
        assert_eq!(cone.corank(), 2);
        let t = terms(&analysis);
        assert_eq!(t.null_basis.ncols(), 2);
        let mut forms = Vec::new();
        for k in 0..2 {
            let u_k = analysis.singular_directions.column(k).into_owned();
            let fd = quadratic_form(&robot, &rows, &u_k, &q, &t.null_basis);
            let scale = t.a_unit[k].norm();
            worst = worst.max((&fd - &t.a_unit[k]).norm() / scale);
            assert!(
                (&fd - &t.a_unit[k]).norm() < 1e-9 * scale,
                "{}: A_{k} = {}, integrated {fd}",
                robot.name(),
                t.a_unit[k]
            );
            forms.push(fd);
        }
        // The cone against a brute-force image of the integrated forms on the null circle: a
        // lost direction is reached when some null rate's image points within 1e-3 rad of it,
        // missed when none comes within 1e-2 rad.
        let images: Vec<f64> = (0..20_000)
            .filter_map(|i| {
                let phi = f64::from(i) / 20_000.0 * 2.0 * PI;
                let x = DVector::from_vec(vec![phi.cos(), phi.sin()]);
                let image = (x.dot(&(&forms[0] * &x)), x.dot(&(&forms[1] * &x)));
                (image.0.hypot(image.1) > 1e-9).then(|| image.1.atan2(image.0))
            })
            .collect();
        for i in 0..36 {
            let angle = f64::from(i) / 36.0 * 2.0 * PI + 0.01;
            let gap = images
                .iter()
                .map(|a| {
                    let d = (a - angle).rem_euclid(2.0 * PI);
                    d.min(2.0 * PI - d)
                })
                .fold(f64::INFINITY, f64::min);
            let y = &analysis.singular_directions * DVector::from_vec(vec![angle.cos(), angle.sin()]);
            match cone.reach(&y) {
                ConeReach::Inside { .. } => assert!(gap < 1e-3, "{}: inside, gap {gap}", robot.name()),
                ConeReach::Outside { .. } => assert!(gap > 1e-4, "{}: outside, gap {gap}", robot.name()),
                ConeReach::Undecided => assert!(gap < 1e-2, "{}: undecided, gap {gap}", robot.name()),
            }
        }
    }
    eprintln!("corank 2: A_k against the integrated quadratic forms, worst relative error {worst:.1e}");
}

// ---------------------------------------------------------------------------------------------
// 9. Escape and feasible acceleration
// ---------------------------------------------------------------------------------------------

/// `X(t)` along the escape's `q₀ + q̇t + ½q̈t²`.
fn escape_displacement(robot: &Robot, rows: &[usize], q: &[f64], e: &singid::Escape, t: f64) -> DVector<f64> {
    line_displacement(robot, rows, q, &e.qdot, &e.qddot, t)
}

/// Checks that `values[i]` (at `t = 1e-2 / 2^i`, off by `O(t)`) converge to `target`: each
/// halving of t shrinks the error at least 1.8-fold (or it is already at rounding level), and
/// the extrapolation `2v(t/2) − v(t)` of the last two is within `tol·|target|`.
fn assert_converges(values: &[f64], target: f64, tol: f64, what: &str) {
    let errors: Vec<f64> = values.iter().map(|v| (v - target).abs()).collect();
    let n = values.len();
    let extrapolated = 2.0 * values[n - 1] - values[n - 2];
    assert!(
        (extrapolated - target).abs() < tol * target.abs(),
        "{what}: {values:?} → {target}"
    );
    for pair in errors.windows(2) {
        assert!(
            pair[1] < pair[0] / 1.8 || pair[1] < 1e-9 * target.abs(),
            "{what}: errors {errors:?}"
        );
    }
}

const TIMES: [f64; 3] = [1e-2, 5e-3, 2.5e-3];

#[test]
fn escape_from_a_fold_moves_the_tool_to_the_feasible_side_only() {
    let ur5 = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    let mut rng = rng(16);
    for _ in 0..4 {
        let q = ur5_elbow_configuration(&mut rng);
        let analysis = analyze(&ur5, &q);
        let f = fold_direction(&analysis);
        let u = singular_u(&analysis);
        let u_r = analysis.svd.u.columns(0, 5).into_owned();
        let opts = AnalysisOptions::default();
        for magnitude in [1.0, 4.0] {
            let e = ur5.escape(&q, f.as_slice(), magnitude, &opts).unwrap();
            assert_eq!(
                (e.feasibility, e.order),
                (Feasibility::Feasible, 2),
                "{}",
                e.reason
            );
            // Measured along the requested direction f, whichever sign of u it has.
            assert!((&e.direction - &f / f.norm()).amax() < 1e-15);
            assert!(
                (e.predicted - magnitude).abs() < 1e-12 * magnitude,
                "{}",
                e.predicted
            );
            let along: Vec<f64> = TIMES
                .iter()
                .map(|&t| f.dot(&escape_displacement(&ur5, &rows, &q, &e, t)) / (0.5 * t * t))
                .collect();
            assert_converges(&along, e.predicted, 1e-4, "fold escape along f");
            let d: Vec<f64> = TIMES
                .iter()
                .map(|&t| u.dot(&escape_displacement(&ur5, &rows, &q, &e, t)) / (0.5 * t * t))
                .collect();
            assert_converges(&d, magnitude * u.dot(&f), 1e-4, "fold escape d/(t²/2)");
            // q̈ cancels the second-order drift of the regular rows: Y(t)/(t²/2) = O(t) → 0.
            let y: Vec<f64> = TIMES
                .iter()
                .map(|&t| {
                    (u_r.transpose() * escape_displacement(&ur5, &rows, &q, &e, t)).norm() / (0.5 * t * t)
                })
                .collect();
            assert!(y[2] < 1e-3 * magnitude, "Y(t)/(t²/2) = {y:?}");
            assert!(
                y.windows(2).all(|p| p[1] < 0.6 * p[0] || p[1] < 1e-9),
                "Y(t)/(t²/2) = {y:?}"
            );
        }
        let e = ur5.escape(&q, (-&f).as_slice(), 1.0, &opts).unwrap();
        assert_eq!(
            (e.feasibility, e.order),
            (Feasibility::Infeasible, 2),
            "{}",
            e.reason
        );
        assert_eq!(e.qdot, DVector::zeros(6));
        // A direction with a regular component as well: the regular rows get their share.
        let mixed = (&f + analysis.svd.u.column(0) * 0.5).normalize();
        let e = ur5.escape(&q, mixed.as_slice(), 2.0, &opts).unwrap();
        assert_eq!(e.order, 2);
        let rates: Vec<DVector<f64>> = TIMES
            .iter()
            .map(|&t| escape_displacement(&ur5, &rows, &q, &e, t) / (0.5 * t * t))
            .collect();
        let limit = &mixed * 2.0;
        assert!(
            (&rates[2] - &limit).norm() < 1e-2,
            "mixed escape: {} vs {limit}",
            rates[2]
        );
    }
}

#[test]
fn escape_along_a_regular_direction_is_ordinary_motion() {
    let ur5 = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    let mut rng = rng(18);
    let q = ur5_elbow_configuration(&mut rng);
    let analysis = analyze(&ur5, &q);
    let u = singular_u(&analysis);
    let mut dir = random_vector(&mut rng, 6);
    dir -= &u * u.dot(&dir);
    dir.normalize_mut();
    let e = ur5
        .escape(&q, dir.as_slice(), 3.0, &AnalysisOptions::default())
        .unwrap();
    assert_eq!((e.feasibility, e.order), (Feasibility::Feasible, 1));
    assert_eq!(e.qdot, DVector::zeros(6));
    for &t in &TIMES {
        let x = escape_displacement(&ur5, &rows, &q, &e, t) / (0.5 * t * t);
        assert!(
            (&x - &dir * 3.0).norm() < 10.0 * t * t,
            "t = {t}: {x} vs {}",
            &dir * 3.0
        );
    }
}

#[test]
fn escape_at_corank_two_follows_the_reachable_cone() {
    let mut rng = rng(23);
    let ur5 = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    let opts = AnalysisOptions::default();
    let (mut inside, mut outside) = (0, 0);
    for (robot, q, corank_two) in corank_two_cases(&mut rng) {
        if !corank_two {
            continue;
        }
        let analysis = analyze(&robot, &q);
        let Classification::HigherCorank { cone } = &analysis.classification else {
            panic!("{}", analysis.classification);
        };
        for k in 0..analysis.corank {
            for side in [1.0, -1.0] {
                let y = analysis.singular_directions.column(k) * side;
                let e = robot.escape(&q, y.as_slice(), 1.0, &opts).unwrap();
                match cone.reach(&y) {
                    ConeReach::Inside { .. } => {
                        inside += 1;
                        assert_eq!(
                            (e.feasibility, e.order),
                            (Feasibility::Feasible, 2),
                            "{}",
                            e.reason
                        );
                        // The integrated motion moves the tool along y at second order.
                        let x: Vec<DVector<f64>> = TIMES
                            .iter()
                            .map(|&t| escape_displacement(&robot, &rows, &q, &e, t) / (0.5 * t * t))
                            .collect();
                        assert!((&x[2] - &y).norm() < 2e-2, "{}: {} vs {y}", robot.name(), x[2]);
                    }
                    ConeReach::Outside { .. } => {
                        outside += 1;
                        assert_eq!(e.feasibility, Feasibility::Infeasible, "{}", e.reason);
                        assert_eq!(e.qdot, DVector::zeros(6));
                    }
                    ConeReach::Undecided => assert_eq!(e.feasibility, Feasibility::Undecided),
                }
            }
        }
        // A direction in the range of J is still ordinary motion.
        let regular = analysis.svd.u.column(0).into_owned();
        let e = robot.escape(&q, regular.as_slice(), 1.0, &opts).unwrap();
        assert_eq!((e.feasibility, e.order), (Feasibility::Feasible, 1));
    }
    assert!(inside > 0 && outside > 0, "inside {inside}, outside {outside}");
    // The UR5 with both elbow and wrist singular is a self-motion: reconfigure, then track.
    // (Not from every such pose: along some the self-motion is a closed loop on which the lost
    // direction never turns into the range of J, and `escape` says undecided.)
    let q = [0.3, -1.0, 0.0, 0.4, 0.0, 0.2];
    let analysis = analyze(&ur5, &q);
    let u = singular_u(&analysis);
    let e = ur5.escape(&q, u.as_slice(), 1.0, &opts).unwrap();
    assert_eq!(e.feasibility, Feasibility::AfterReconfiguration, "{}", e.reason);
}

/// `d̈(0)` along the straight joint motion `q₀ + t q̇`, from the integrated `d`, with steps that
/// move the joints by at most 1e-2.
fn straight_line_acceleration(
    robot: &Robot,
    rows: &[usize],
    u: &DVector<f64>,
    q: &[f64],
    qdot: &DVector<f64>,
) -> f64 {
    let step = 1e-2 / qdot.norm().max(1.0);
    richardson2(
        even_quotient(robot, rows, u, q, qdot, step),
        even_quotient(robot, rows, u, q, qdot, step / 2.0),
        even_quotient(robot, rows, u, q, qdot, step / 4.0),
    )
}

#[test]
fn feasible_acceleration_roots_realise_the_requested_acceleration() {
    let mut rng = rng(19);
    let opts = AnalysisOptions::default();
    let mut worst = 0.0_f64;
    // UR5 elbow folds (full task) and folds of the five-joint arm (a task without ωz).
    let ur5 = catalog::ur5();
    let five = ur5_five_joints();
    let five_rows: Vec<usize> = (0..5).collect();
    let mut cases: Vec<(Robot, Vec<f64>)> = (0..3)
        .map(|_| (ur5.clone(), ur5_elbow_configuration(&mut rng)))
        .collect();
    for q in located(&five, &five_rows, 19, 3, 30) {
        if matches!(analyze(&five, &q).classification, Classification::Fold { .. }) {
            cases.push((five.clone(), q));
        }
    }
    assert!(cases.len() >= 5, "{} cases", cases.len());
    for (robot, q) in cases {
        let analysis = analyze(&robot, &q);
        let rows = analysis.task_rows.clone();
        let r = analysis.rank;
        let t = terms(&analysis);
        let u = singular_u(&analysis);
        let u_r = analysis.svd.u.columns(0, r).into_owned();
        let ydot = random_vector(&mut rng, r) * 0.3;
        let probe = robot
            .feasible_acceleration(&q, ydot.as_slice(), 0.0, &opts)
            .unwrap();
        let (a, b, c) = probe.coefficients;
        // A, B, C against d̈ measured along q̇ = MẎ + N x for x = −1, 0, 1.
        let rate = |x: f64| &t.partition.m * &ydot + t.partition.n.column(0) * x;
        let dd: Vec<f64> = [-1.0, 0.0, 1.0]
            .iter()
            .map(|&x| straight_line_acceleration(&robot, &rows, &u, &q, &rate(x)))
            .collect();
        let fitted = (0.5 * (dd[0] + dd[2]) - dd[1], 0.5 * (dd[2] - dd[0]), dd[1]);
        for (got, want) in [(a, fitted.0), (b, fitted.1), (c, fitted.2)] {
            worst = worst.max((got - want).abs());
            assert!(
                (got - want).abs() < 1e-10,
                "coefficients {:?} vs integrated {fitted:?}",
                probe.coefficients
            );
        }
        // A requested d̈* on the reachable side: two roots, each realising d̈* and Ẏ.
        let vertex = c - b * b / (4.0 * a);
        let target = vertex + a.signum() * rng.random_range(0.1..1.0);
        let roots = robot
            .feasible_acceleration(&q, ydot.as_slice(), target, &opts)
            .unwrap();
        assert_eq!(roots.roots.len(), 2);
        assert!(roots.roots[0] < roots.roots[1]);
        for (x, qdot) in roots.roots.iter().zip(&roots.joint_rates) {
            assert!((a * x * x + b * x + c - target).abs() < 1e-12 * (1.0 + target.abs()));
            assert!((qdot - rate(*x)).norm() < 1e-12 * qdot.norm());
            let measured = straight_line_acceleration(&robot, &rows, &u, &q, qdot);
            worst = worst.max((measured - target).abs());
            assert!(
                (measured - target).abs() < 1e-10,
                "d̈ = {measured}, requested {target}"
            );
            let regular = u_r.transpose() * task_jacobian(&robot, &q, &rows) * qdot;
            assert!((regular - &ydot).norm() < 1e-10);
        }
        // On the far side of the vertex there is no real root.
        let unreachable = vertex - a.signum() * 0.5;
        let none = robot
            .feasible_acceleration(&q, ydot.as_slice(), unreachable, &opts)
            .unwrap();
        assert!(none.roots.is_empty() && none.joint_rates.is_empty());
    }
    eprintln!("feasible acceleration: worst absolute error {worst:.1e}");
}

/// Where `A` vanishes the quadratic is linear: one root, still realising `d̈*`. Cases: the UR5
/// wrist (full task) and the configurations of the five-joint arm where `A` vanishes, whose task leaves
/// out ωz; there the null motion turns the tool about z and the skew part of Θ does not
/// annihilate N, so `B = ẎᵀMᵀ(Θ + Θᵀ)N` is told apart from forms that agree with it only at
/// full-task singularities (such as `2ẎᵀMᵀΘN`).
#[test]
fn feasible_acceleration_where_a_vanishes_has_one_root() {
    let mut rng = rng(24);
    let opts = AnalysisOptions::default();
    let ur5 = catalog::ur5();
    let five = ur5_five_joints();
    let five_rows: Vec<usize> = (0..5).collect();
    let mut cases: Vec<(Robot, Vec<f64>)> = (0..3)
        .map(|_| (ur5.clone(), ur5_wrist_configuration(&mut rng)))
        .collect();
    let mut skew = 0.0_f64;
    for q in located(&five, &five_rows, 19, 8, 60) {
        let analysis = analyze(&five, &q);
        let vanishing = matches!(
            analysis.classification,
            Classification::TwoSided { .. }
                | Classification::SelfMotion { .. }
                | Classification::Degenerate { .. }
        );
        if vanishing && analysis.corank == 1 {
            let t = terms(&analysis);
            let n = t.partition.n.column(0).into_owned();
            skew = skew.max(((&t.theta[0] - t.theta[0].transpose()) * n).norm());
            cases.push((five.clone(), q));
        }
    }
    assert!(
        cases.len() >= 4 && skew > 1e-2,
        "{} cases, |(Θ − Θᵀ)N| up to {skew:e}",
        cases.len()
    );
    for (robot, q) in cases {
        let analysis = analyze(&robot, &q);
        let rows = analysis.task_rows.clone();
        let u = singular_u(&analysis);
        let ydot = random_vector(&mut rng, analysis.rank) * 0.3;
        let target = rng.random_range(-1.0..1.0);
        let roots = robot
            .feasible_acceleration(&q, ydot.as_slice(), target, &opts)
            .unwrap();
        let (a, b, c) = roots.coefficients;
        assert!(a.abs() <= terms(&analysis).zero_tolerance);
        assert_eq!(roots.roots.len(), 1);
        let x = roots.roots[0];
        assert!((b * x + c - target).abs() < 1e-12 * (1.0 + target.abs()));
        let measured = straight_line_acceleration(&robot, &rows, &u, &q, &roots.joint_rates[0]);
        assert!(
            (measured - target).abs() < 1e-10,
            "{}: d̈ = {measured}, requested {target}",
            robot.name()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Thresholds
// ---------------------------------------------------------------------------------------------

/// The documented thresholds, against nalgebra's singular values: singular when
/// `σ_min ≤ 1e-4 σ_1`, near-singular when `σ_min ≤ 1e-2 σ_1`, regular above.
#[test]
fn rank_and_near_singular_thresholds_follow_the_singular_values() {
    let ur5 = catalog::ur5();
    let rows: Vec<usize> = (0..6).collect();
    for theta3 in [0.0, 1e-6, 1e-5, 3e-4, 3e-3, 0.03, 0.3] {
        let q = [0.3, -1.0, theta3, 0.4, 1.1, 0.2];
        let s = svd(&task_jacobian(&ur5, &q, &rows));
        let ratio = s.sigma[5] / s.sigma[0];
        let analysis = analyze(&ur5, &q);
        let expected = if ratio <= 1e-4 {
            "fold"
        } else if ratio <= 1e-2 {
            "near_singular"
        } else {
            "regular"
        };
        assert_eq!(
            analysis.classification.name(),
            expected,
            "θ₃ = {theta3}: σ_min/σ_1 = {ratio:e}"
        );
        if let Classification::NearSingular { direction } = &analysis.classification {
            assert!(direction.dot(&s.u.column(5)).abs() > 1.0 - 1e-12);
            let err = ur5
                .escape(&q, direction.as_slice(), 1.0, &AnalysisOptions::default())
                .unwrap_err();
            assert!(matches!(err, Error::NotSingular { .. }), "{err}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 10. Bad input
// ---------------------------------------------------------------------------------------------

fn assert_names(err: &Error, needle: &str) {
    assert!(
        err.to_string().contains(needle),
        "'{err}' does not mention '{needle}'"
    );
}

#[test]
fn bad_input_is_rejected_with_errors_that_name_the_problem() {
    let ur5 = catalog::ur5();
    let opts = AnalysisOptions::default();
    let regular = [0.3, -1.0, 1.2, 0.4, 1.1, 0.2];
    let elbow = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
    let u = singular_u(&analyze(&ur5, &elbow));

    let err = ur5.escape(&regular, u.as_slice(), 1.0, &opts).unwrap_err();
    assert!(
        matches!(err, Error::NotSingular { sigma_min, tolerance } if sigma_min > tolerance),
        "{err}"
    );
    assert_names(&err, "not singular");
    let err = ur5
        .feasible_acceleration(&regular, &[0.0; 5], 0.0, &opts)
        .unwrap_err();
    assert!(matches!(err, Error::NotSingular { .. }), "{err}");

    // K_p singular: a secondary joint at which the null vector vanishes (joint 1 of the UR5
    // elbow, whose null motion uses joints 2–4 only).
    let null = analyze(&ur5, &elbow).null_space.column(0).into_owned();
    let j = (0..6)
        .min_by(|&a, &b| null[a].abs().total_cmp(&null[b].abs()))
        .unwrap();
    assert!(null[j].abs() < 1e-12);
    let forced = options(None, PartitionChoice::Secondary(vec![j]));
    let err = ur5.analyze(&elbow, &forced).unwrap_err();
    assert!(
        matches!(err, Error::SingularPartition { rcond } if rcond < 1e-8),
        "{err}"
    );
    assert_names(&err, "K_p");
    let err = ur5.escape(&elbow, u.as_slice(), 1.0, &forced).unwrap_err();
    assert!(matches!(err, Error::SingularPartition { .. }), "{err}");

    for secondary in [vec![1, 2], vec![], vec![7], vec![2, 2]] {
        let err = ur5
            .analyze(&elbow, &options(None, PartitionChoice::Secondary(secondary)))
            .unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert_names(&err, "partition");
    }

    let err = ur5.escape(&elbow, &[1.0, 0.0, 0.0], 1.0, &opts).unwrap_err();
    assert!(matches!(err, Error::Shape { .. }), "{err}");
    assert_names(&err, "direction");
    let err = ur5.escape(&elbow, &[0.0; 6], 1.0, &opts).unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    assert_names(&err, "direction");
    for magnitude in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = ur5.escape(&elbow, u.as_slice(), magnitude, &opts).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert_names(&err, "magnitude");
    }
    let mut bad_direction = u.as_slice().to_vec();
    bad_direction[2] = f64::NAN;
    let err = ur5.escape(&elbow, &bad_direction, 1.0, &opts).unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 2, .. }), "{err}");

    let base = Tolerances::default();
    let bad = [
        (
            Tolerances {
                rank_rtol: 0.0,
                ..base
            },
            "rank_rtol",
        ),
        (
            Tolerances {
                rank_rtol: 1.0,
                ..base
            },
            "rank_rtol",
        ),
        (
            Tolerances {
                rank_rtol: f64::NAN,
                ..base
            },
            "rank_rtol",
        ),
        (
            Tolerances {
                near_singular_rtol: 1e-5,
                ..base
            },
            "near_singular_rtol",
        ),
        (
            Tolerances {
                near_singular_rtol: 1.5,
                ..base
            },
            "near_singular_rtol",
        ),
        (
            Tolerances {
                zero_rtol: 1.0,
                ..base
            },
            "zero_rtol",
        ),
        (
            Tolerances {
                zero_rtol: -1e-9,
                ..base
            },
            "zero_rtol",
        ),
    ];
    for (tolerances, name) in bad {
        let err = ur5
            .analyze(
                &elbow,
                &AnalysisOptions {
                    tolerances,
                    ..AnalysisOptions::default()
                },
            )
            .unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert_names(&err, name);
    }

    let mut nan_q = elbow;
    nan_q[3] = f64::NAN;
    let err = ur5.analyze(&nan_q, &opts).unwrap_err();
    assert!(
        matches!(&err, Error::NonFinite { what, index: 3, .. } if what == "q"),
        "{err}"
    );
    let err = ur5.escape(&nan_q, u.as_slice(), 1.0, &opts).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    let err = ur5.analyze(&elbow[..5], &opts).unwrap_err();
    assert!(matches!(err, Error::Shape { .. }), "{err}");

    let err = ur5
        .feasible_acceleration(&elbow, &[0.0; 4], 0.0, &opts)
        .unwrap_err();
    assert!(matches!(err, Error::Shape { .. }), "{err}");
    assert_names(&err, "ydot");
    let err = ur5
        .feasible_acceleration(&elbow, &[0.0; 5], f64::NAN, &opts)
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err}");
    assert_names(&err, "dddot");
    let panda = catalog::panda();
    let rows: Vec<usize> = (0..6).collect();
    let q = located(&panda, &rows, 22, 1, 40).remove(0);
    let err = panda
        .feasible_acceleration(&q, &[0.0; 5], 0.0, &opts)
        .unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    assert_names(&err, "corank 1 and n = m");

    let planar = catalog::by_name("planar2r", &[]).unwrap();
    let err = planar
        .analyze(&[0.1, 0.0], &options(Some(Task::Full), PartitionChoice::Auto))
        .unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    assert_names(&err, "task");
}

/// The task-twist form: a twist in the range of J at a UR5 elbow fold gives joint rates that
/// realise it (`J q̇ = ẋ`, checked on the Jacobian itself), the same roots as the rotated form
/// with `Ẏ = U_rᵀ ẋ`; a twist along the lost direction is refused.
#[test]
fn feasible_acceleration_takes_the_task_twist() {
    let mut rng = rng(23);
    let opts = AnalysisOptions::default();
    let robot = catalog::ur5();
    for _ in 0..5 {
        let q = ur5_elbow_configuration(&mut rng);
        let jac = robot.jacobian(&q, Frame::Base).unwrap();
        let qdot = random_vector(&mut rng, 6) * 0.3;
        let twist = &jac * &qdot;
        // A requested d̈ with the root q̇_s = 0.5 by construction.
        let probe = robot
            .feasible_acceleration_for_twist(&q, twist.as_slice(), 0.0, &opts)
            .unwrap();
        let (a, b, c) = probe.coefficients;
        let target = 0.25 * a + 0.5 * b + c;
        let roots = robot
            .feasible_acceleration_for_twist(&q, twist.as_slice(), target, &opts)
            .unwrap();
        let analysis = analyze(&robot, &q);
        let ydot = analysis.svd.u.columns(0, analysis.rank).transpose() * twist;
        let rotated = robot
            .feasible_acceleration(&q, ydot.as_slice(), target, &opts)
            .unwrap();
        assert_eq!(roots.roots, rotated.roots);
        assert!(!roots.joint_rates.is_empty());
        for rate in &roots.joint_rates {
            let realised = &jac * rate;
            assert!((realised - twist).amax() < 1e-9 * twist.amax().max(1.0), "{rate}");
        }
        let u = singular_u(&analysis);
        let along = twist + &u * 0.1;
        let err = robot
            .feasible_acceleration_for_twist(&q, along.as_slice(), 0.0, &opts)
            .unwrap_err();
        assert!(err.to_string().contains("lost direction"), "{err}");
    }
}
