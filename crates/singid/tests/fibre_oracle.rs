//! `Robot::analyze`'s class against the fibre oracle of `common::fibre` (THEORY.md §6–§8): the
//! sides of `u` the tool reaches with the regular rows held, read off the traced fibre of the
//! task *map*, with nothing taken from singid's analysis but the verdict compared.
//!
//! The rule checked (non-redundant, corank 1): oracle `OneSide(σ)` ⇒ `"fold"` with
//! `sign(uᵀ feasible_direction) = σ` (u = the analysis' singular direction); `Stationary` ⇒
//! `"self_motion"`; `BothSides` ⇒ `"two_sided"`. An `Unclear` oracle (a marginal fold whose
//! cubic term dominates at the steps read) is counted and printed, not compared.
//!
//! Budgets: the fibre is traced to a Newton residual under `1e-13` (in practice at rounding);
//! `d` comes from a quadrature of the map's Jacobian along the joint-space segment from `q₀`,
//! whose rounding is about `ε‖J‖‖Δq‖ ≈ 1e-17`, so `|d| ≤ 1e-12` (after removing the linear term
//! `s·d'(0)` that a located `q₀` leaves, about `1e-12 s`) is no motion and `|d| ≥ 2e-12` a side.
//! Folds give `|d(5e-3)|` from `9e-12` (the PUMA 560's folded elbow, nearly a self-motion) to
//! `2e-6`, cusps about `2e-8`. `κ` from the odd part over `s = 1e-2, 5e-3` with one Richardson
//! level is off by `O(s⁴)`: measured `2e-9` relative against singid's closed form.
//!
//! The table of the catalog families is printed by
//! `cargo test -p singid --test fibre_oracle -- --ignored --nocapture oracle_table`.

#[allow(dead_code)]
mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::fibre::{self, Fibre, Sides, SidesReport, SIDE_STEPS};
use common::{locate_singular, rng, svd, task_jacobian};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::Rng;
use singid::catalog::{self, PaperParams};
use singid::{
    Analysis, AnalysisOptions, Classification, DhConvention, DhRow, Family, Robot, SearchOptions, Task,
};

/// The oracle's rank tolerance, relative to `σ_1`: located singularities have
/// `σ_min ≤ 1e-12 σ_1`, and every other singular value here is above `1e-3 σ_1`.
const RANK_RTOL: f64 = 1e-8;

/// The search of the catalog families: small, so that the file runs in seconds.
fn search_options() -> SearchOptions {
    SearchOptions {
        samples: 100,
        seed: 1,
        ..SearchOptions::default()
    }
}

fn analyze(robot: &Robot, q: &[f64]) -> Analysis {
    robot
        .analyze(q, &AnalysisOptions::default())
        .expect("valid configuration")
}

fn task_rows(robot: &Robot) -> Vec<usize> {
    robot.task().rows().expect("valid task")
}

/// The oracle at a corank-1 configuration of a non-redundant robot, its `u` oriented along the
/// analysis' singular direction: the fibre, the sides report and `|cos|` of the two `u`.
fn oracle<'a>(robot: &'a Robot, q: &[f64], analysis: &Analysis) -> (Fibre<'a>, Option<SidesReport>, f64) {
    let mut fibre = Fibre::new(robot, &analysis.task_rows, q, RANK_RTOL);
    let cos = fibre.orient(&analysis.singular_directions.column(0).into_owned());
    let report = fibre::sides(&fibre);
    (fibre, report, cos)
}

/// One comparison of the class with the oracle.
struct Comparison {
    class: &'static str,
    report: Option<SidesReport>,
    /// Why the two disagree; `None` when they agree or the oracle is unclear.
    mismatch: Option<String>,
}

/// Compares singid's class at the corank-1 configuration `q` (n = m) with the oracle.
fn compare(robot: &Robot, q: &[f64]) -> Comparison {
    let analysis = analyze(robot, q);
    let class = analysis.classification.name();
    let (_, report, cos) = oracle(robot, q, &analysis);
    let mut mismatch = None;
    if cos < 1.0 - 1e-8 {
        mismatch = Some(format!(
            "the oracle's u and the analysis' u differ (|cos| = {cos})"
        ));
    }
    let Some(r) = report else {
        return Comparison {
            class,
            report,
            mismatch: Some("the fibre could not be traced".into()),
        };
    };
    let expected = match r.verdict {
        Sides::OneSide(_) => Some("fold"),
        Sides::BothSides => Some("two_sided"),
        Sides::Stationary => Some("self_motion"),
        Sides::Unclear => None,
    };
    if let Some(expected) = expected {
        if class != expected {
            mismatch.get_or_insert(format!("singid says {class}, the oracle {:?}", r.verdict));
        } else if let (Sides::OneSide(sign), Classification::Fold { feasible_direction }) =
            (r.verdict, &analysis.classification)
        {
            let side = analysis.singular_directions.column(0).dot(feasible_direction);
            if (side > 0.0) != (sign > 0.0) {
                mismatch.get_or_insert(format!(
                    "fold toward uᵀf = {side:+.3e}, the oracle reaches sign {sign:+}"
                ));
            }
        }
    }
    Comparison {
        class,
        report,
        mismatch,
    }
}

fn format_d(report: Option<&SidesReport>) -> String {
    report.map_or_else(
        || "trace failed".into(),
        |r| {
            r.d.iter()
                .map(|d| format!("{d:+.3e}"))
                .collect::<Vec<_>>()
                .join(" ")
        },
    )
}

/// Panics with every mismatch found, each on its own line.
fn assert_no_mismatch(what: &str, mismatches: &[String]) {
    assert!(
        mismatches.is_empty(),
        "{what}: {} mismatches with the fibre oracle:\n{}",
        mismatches.len(),
        mismatches.join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// Robots
// ---------------------------------------------------------------------------------------------

/// The paper's robot with `a₂ = d₄` (THEORY.md §8): the folded arm branch is a self-motion.
fn paper_equal() -> Robot {
    catalog::paper(PaperParams {
        a1: 0.1,
        a2: 0.4,
        d4: 0.4,
    })
    .expect("valid parameters")
    .with_name("paper (a2 = d4)")
}

/// The cuspidal 3R arm of THEORY.md §6, standard DH rows `(θ, d, a, α)`: `(0, 0, 1, −90°)`,
/// `(0, 1, 2, 90°)`, `(0, 0, 1.5, 0)`, position task.
fn cuspidal_arm() -> Robot {
    let rows = [
        DhRow::revolute(1.0, -FRAC_PI_2, 0.0, 0.0),
        DhRow::revolute(2.0, FRAC_PI_2, 1.0, 0.0),
        DhRow::revolute(1.5, 0.0, 0.0, 0.0),
    ];
    Robot::from_dh("cuspidal 3R", DhConvention::Standard, &rows)
        .and_then(|r| r.with_task(Task::Position))
        .expect("valid arm")
}

/// A 6R arm of standard DH rows: random `a ∈ [0.1, 0.6]`, `d ∈ [−0.3, 0.3]`, `α ∈ (−π, π)` for
/// joints 1–3 and a spherical wrist (`a = 0`, `d₅ = 0`, `α₄ = ±90°`, `α₅ = ∓90°`, `α₆ = 0`,
/// random `d₄ ∈ [0.1, 0.5]`, `d₆ ∈ [0.05, 0.3]`), the tool point on the wrist's last axis. At
/// `θ₅ = 0` axes 4 and 6 coincide through the tool point.
fn random_spherical_wrist_arm(rng: &mut StdRng) -> Robot {
    let mut rows: Vec<DhRow> = (0..3)
        .map(|_| {
            DhRow::revolute(
                rng.random_range(0.1..0.6),
                rng.random_range(-PI..PI),
                rng.random_range(-0.3..0.3),
                0.0,
            )
        })
        .collect();
    let twist = if rng.random_bool(0.5) {
        FRAC_PI_2
    } else {
        -FRAC_PI_2
    };
    rows.push(DhRow::revolute(0.0, twist, rng.random_range(0.1..0.5), 0.0));
    rows.push(DhRow::revolute(0.0, -twist, 0.0, 0.0));
    rows.push(DhRow::revolute(0.0, 0.0, rng.random_range(0.05..0.3), 0.0));
    Robot::from_dh("random spherical-wrist 6R", DhConvention::Standard, &rows).expect("valid arm")
}

/// A 6R arm with every DH entry random: `a ∈ [0.05, 0.6]`, `d ∈ [−0.4, 0.4]`, `α ∈ (−π, π)`.
fn random_generic_arm(rng: &mut StdRng) -> Robot {
    let rows: Vec<DhRow> = (0..6)
        .map(|_| {
            DhRow::revolute(
                rng.random_range(0.05..0.6),
                rng.random_range(-PI..PI),
                rng.random_range(-0.4..0.4),
                0.0,
            )
        })
        .collect();
    Robot::from_dh("random 6R", DhConvention::Standard, &rows).expect("valid arm")
}

/// Whether `q` has corank exactly 1 with the second-smallest singular value well clear of zero.
fn clean_corank_one(robot: &Robot, q: &[f64]) -> bool {
    let rows = task_rows(robot);
    let m = rows.len();
    let sigma = svd(&task_jacobian(robot, q, &rows)).sigma;
    sigma[m - 1] <= 1e-12 * sigma[0] && sigma[m - 2] >= 1e-3 * sigma[0]
}

// ---------------------------------------------------------------------------------------------
// 0. The oracle's own map
// ---------------------------------------------------------------------------------------------

/// The task map's Jacobian is the geometric Jacobian's rows at `q₀`, matches central
/// differences of the map elsewhere (rotation-vector rows through `J_l⁻¹`, on both branches of
/// its coefficient), and the quadrature form of the map equals the direct one.
#[test]
fn the_task_map_is_consistent_with_the_geometric_jacobian() {
    let mut rng = rng(20);
    let robots = [
        (catalog::ur5(), vec![0, 1, 2, 3, 4, 5]),
        (catalog::panda(), vec![0, 1, 2, 3, 4]),
        (catalog::stanford(), vec![5, 3, 1]),
    ];
    for (robot, rows) in &robots {
        for step in [3e-3, 0.3] {
            let q0 = common::random_q(robot, &mut rng, 0.1);
            let map = fibre::TaskMap::new(robot, rows, &q0);
            let at_q0 = map.jacobian(&q0).expect("valid q");
            assert!((&at_q0 - task_jacobian(robot, &q0, rows)).amax() < 1e-15);
            let q: Vec<f64> = q0
                .iter()
                .map(|x| x + step * rng.random_range(-1.0..1.0))
                .collect();
            let analytic = map.jacobian(&q).expect("valid q");
            let h = 1e-5;
            for k in 0..q.len() {
                let (mut plus, mut minus) = (q.clone(), q.clone());
                plus[k] += h;
                minus[k] -= h;
                let fd =
                    (map.value(&plus).expect("valid q") - map.value(&minus).expect("valid q")) / (2.0 * h);
                let error = (&fd - analytic.column(k)).amax();
                assert!(
                    error < 1e-8,
                    "{} column {k}, |Δq| ~ {step}: error {error:e}",
                    robot.name()
                );
            }
            if step < 0.1 {
                let direct = map.value(&q).expect("valid q");
                let quadrature = map.displacement(&q).expect("valid q");
                assert!((&direct - &quadrature).amax() < 1e-14, "{direct} vs {quadrature}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Catalog families
// ---------------------------------------------------------------------------------------------

/// The corank-1 families of a non-redundant robot, from `find_singularities`.
fn corank_one_families(robot: &Robot) -> Vec<Family> {
    robot
        .find_singularities(&search_options())
        .expect("search")
        .into_iter()
        .filter(|f| f.corank() == 1)
        .collect()
}

#[test]
fn every_catalog_family_agrees_with_the_fibre_oracle() {
    let mut robots: Vec<Robot> = catalog::NAMES
        .iter()
        .map(|name| catalog::by_name(name, &[]).expect("catalog robot"))
        .collect();
    robots.push(paper_equal());
    let mut mismatches = Vec::new();
    let (mut compared, mut unclear) = (0, 0);
    for robot in robots.iter().filter(|r| task_rows(r).len() == r.dof()) {
        let families = corank_one_families(robot);
        assert!(!families.is_empty(), "{}: no corank-1 family found", robot.name());
        for family in &families {
            let c = compare(robot, &family.representative);
            if matches!(c.report, Some(r) if r.verdict == Sides::Unclear) {
                unclear += 1;
                eprintln!(
                    "{} {}: oracle unclear, singid {} (d = {})",
                    robot.name(),
                    family.condition,
                    c.class,
                    format_d(c.report.as_ref())
                );
            } else {
                compared += 1;
            }
            if let Some(why) = c.mismatch {
                mismatches.push(format!(
                    "{} {} at {:?}: {why} (d = {})",
                    robot.name(),
                    family.condition,
                    family.representative,
                    format_d(c.report.as_ref())
                ));
            }
        }
    }
    eprintln!("catalog families: {compared} compared, {unclear} unclear");
    assert_no_mismatch("catalog families", &mismatches);
    assert_eq!(unclear, 0, "every catalog family should be decided by the oracle");
}

// ---------------------------------------------------------------------------------------------
// 2. Random arms
// ---------------------------------------------------------------------------------------------

#[test]
fn spherical_wrists_at_theta5_zero_are_self_motions() {
    let mut rng = rng(21);
    let mut mismatches = Vec::new();
    let mut cases = 0;
    while cases < 20 {
        let robot = random_spherical_wrist_arm(&mut rng);
        let mut q: Vec<f64> = (0..6).map(|_| rng.random_range(-PI..PI)).collect();
        q[4] = 0.0;
        if !clean_corank_one(&robot, &q) {
            continue;
        }
        cases += 1;
        let c = compare(&robot, &q);
        let stationary = matches!(c.report, Some(r) if r.verdict == Sides::Stationary);
        if !stationary {
            mismatches.push(format!(
                "arm {:?} at {q:?}: the oracle is not stationary (d = {})",
                robot.joints().iter().map(|j| j.origin).collect::<Vec<_>>(),
                format_d(c.report.as_ref())
            ));
        } else if let Some(why) = c.mismatch {
            mismatches.push(format!("at {q:?}: {why}"));
        }
    }
    assert_no_mismatch("spherical wrists at θ₅ = 0", &mismatches);
}

#[test]
fn generic_arms_on_their_singular_set_are_folds_on_the_oracles_side() {
    let mut rng = rng(22);
    let mut mismatches = Vec::new();
    let (mut cases, mut unclear) = (0, 0);
    let rows: Vec<usize> = (0..6).collect();
    while cases < 20 {
        let robot = random_generic_arm(&mut rng);
        let start: Vec<f64> = (0..6).map(|_| rng.random_range(-PI..PI)).collect();
        let Some(q) = locate_singular(&robot, &rows, &start) else {
            continue;
        };
        if !clean_corank_one(&robot, &q) {
            continue;
        }
        cases += 1;
        let c = compare(&robot, &q);
        match c.report.map(|r| r.verdict) {
            Some(Sides::OneSide(_)) => {}
            Some(Sides::Unclear) => {
                unclear += 1;
                eprintln!(
                    "generic 6R at {q:?}: oracle unclear (d = {})",
                    format_d(c.report.as_ref())
                );
                continue;
            }
            other => mismatches.push(format!("at {q:?}: the oracle says {other:?}, expected one side")),
        }
        if let Some(why) = c.mismatch {
            mismatches.push(format!("at {q:?}: {why} (d = {})", format_d(c.report.as_ref())));
        }
    }
    assert_no_mismatch("generic 6R arms", &mismatches);
    assert!(unclear <= 2, "{unclear} of 20 generic singularities unclear");
}

// ---------------------------------------------------------------------------------------------
// 3. The cuspidal 3R arm of THEORY.md §6
// ---------------------------------------------------------------------------------------------

/// THEORY.md §6: the cusps `(θ₂, θ₃)` with `|κ|` (unit null vector).
const CUSPS: [(f64, f64, f64); 4] = [
    (-1.37175, -3.00083, 1.0629),
    (1.37175, -3.00083, 1.0629),
    (2.26513, 1.15864, 0.9893),
    (-2.26513, 1.15864, 0.9893),
];

/// THEORY.md §6: the impostors `(θ₂, θ₃)`, where the tool sits on the θ₁ axis.
const IMPOSTORS: [(f64, f64); 2] = [(1.8973, -0.7297), (-1.8973, -0.7297)];

/// θ₁ of the cusps and impostors (arbitrary: θ₁ turns the whole arm about z₀).
const THETA1: f64 = 0.3;

/// The point where `det J = 0` and `A = 0` near `(θ₂, θ₃)`, within 1e-4 of it.
fn refined(arm: &Robot, theta2: f64, theta3: f64) -> Vec<f64> {
    let q = fibre::locate_cusp(arm, &task_rows(arm), &[THETA1, theta2, theta3], [1, 2])
        .unwrap_or_else(|| panic!("no cusp near ({theta2}, {theta3})"));
    assert!(
        (q[1] - theta2).abs() < 1e-4 && (q[2] - theta3).abs() < 1e-4,
        "({theta2}, {theta3}) refined to {q:?}"
    );
    q
}

#[test]
fn cusps_of_the_3r_arm_are_two_sided_with_the_oracles_kappa() {
    let arm = cuspidal_arm();
    for (theta2, theta3, kappa_theory) in CUSPS {
        let q = refined(&arm, theta2, theta3);
        let analysis = analyze(&arm, &q);
        let (mut fibre, report, cos) = oracle(&arm, &q, &analysis);
        assert!(cos > 1.0 - 1e-8, "at {q:?}: |cos(u, u_singid)| = {cos}");
        let report = report.expect("fibre traced");
        assert_eq!(report.verdict, Sides::BothSides, "at {q:?}: d = {:?}", report.d);
        // d changes sign with s, and grows like s³ (ratio 64 from 5e-3 to 2e-2).
        assert!(report.d[1] * report.d[2] < 0.0 && report.d[0] * report.d[3] < 0.0);
        for (inner, outer) in [(report.d[1], report.d[0]), (report.d[2], report.d[3])] {
            let ratio = outer / inner;
            assert!(
                (50.0..80.0).contains(&ratio),
                "at {q:?}: d ratio {ratio}, d = {:?}",
                report.d
            );
        }
        let kappa = fibre::cubic_coefficient(&fibre, 1e-2).expect("fibre traced");
        assert!(
            (kappa.abs() - kappa_theory).abs() < 1e-4,
            "at {q:?}: oracle κ = {kappa}, THEORY |κ| = {kappa_theory}"
        );
        // d ≈ κs³/6 at the steps read.
        let predicted = kappa * SIDE_STEPS[2].powi(3) / 6.0;
        assert!((report.d[2] - predicted).abs() < 1e-2 * predicted.abs());
        assert_eq!(analysis.classification.name(), "two_sided", "at {q:?}");
        // κ flips with u and with N: orient the oracle's N along singid's null direction (u
        // already follows singid's).
        let third = analysis
            .singular
            .as_ref()
            .expect("singular terms")
            .third_order
            .as_ref()
            .expect("third-order terms where A = 0");
        let along = fibre.null.column(0).dot(&third.direction);
        assert!(
            along.abs() > 1.0 - 1e-8,
            "at {q:?}: the null directions differ ({along})"
        );
        if along < 0.0 {
            fibre.null.column_mut(0).neg_mut();
        }
        let kappa = fibre::cubic_coefficient(&fibre, 1e-2).expect("fibre traced");
        eprintln!(
            "cusp at {q:?}: κ = {kappa:.10} (oracle), {:.10} (singid), relative difference {:.1e}",
            third.kappa,
            (third.kappa - kappa).abs() / kappa.abs()
        );
        assert!(
            (third.kappa - kappa).abs() <= 1e-6 * kappa.abs(),
            "at {q:?}: singid κ = {}, oracle κ = {kappa}",
            third.kappa
        );
    }
}

#[test]
fn impostors_of_the_3r_arm_are_self_motions() {
    let arm = cuspidal_arm();
    let rows = task_rows(&arm);
    for (theta2, theta3) in IMPOSTORS {
        let q = refined(&arm, theta2, theta3);
        // The tool point is on the θ₁ axis: joint 1 does not move it.
        let j = task_jacobian(&arm, &q, &rows);
        assert!(j.column(0).norm() < 1e-12, "at {q:?}: J₁ = {}", j.column(0));
        let c = compare(&arm, &q);
        let report = c.report.expect("fibre traced");
        assert_eq!(report.verdict, Sides::Stationary, "at {q:?}: d = {:?}", report.d);
        assert_eq!(c.class, "self_motion", "at {q:?}");
        assert!(c.mismatch.is_none(), "{:?}", c.mismatch);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. The paper's robot (THEORY.md §8)
// ---------------------------------------------------------------------------------------------

/// An angle in `(−π, π)` with `|sin| ≥ 0.3`.
fn away_from_zero_sine(rng: &mut StdRng) -> f64 {
    loop {
        let x: f64 = rng.random_range(-PI..PI);
        if x.sin().abs() >= 0.3 {
            return x;
        }
    }
}

#[test]
fn paper_robot_folded_onto_the_theta2_axis_and_its_wrist_are_self_motions() {
    let mut rng = rng(23);
    let equal = paper_equal();
    let default = catalog::paper(PaperParams::default()).expect("valid parameters");
    let mut mismatches = Vec::new();
    for _ in 0..6 {
        // a₂ = d₄, θ₃ = −π/2 (ε = −1): the wrist centre on the θ₂ axis.
        let arm = [
            rng.random_range(-0.9..0.9),
            rng.random_range(-PI..PI),
            -FRAC_PI_2,
            rng.random_range(-PI..PI),
            away_from_zero_sine(&mut rng),
            rng.random_range(-PI..PI),
        ];
        // θ₅ = 0 with |cos θ₃| ≥ 0.3.
        let theta3 = away_from_zero_sine(&mut rng);
        let wrist = [
            rng.random_range(-0.9..0.9),
            rng.random_range(-PI..PI),
            if theta3 > 0.0 {
                theta3 - FRAC_PI_2
            } else {
                theta3 + FRAC_PI_2
            },
            rng.random_range(-PI..PI),
            0.0,
            rng.random_range(-PI..PI),
        ];
        for (robot, q) in [(&equal, arm), (&default, wrist)] {
            assert!(clean_corank_one(robot, &q), "{} at {q:?}", robot.name());
            let c = compare(robot, &q);
            let stationary = matches!(c.report, Some(r) if r.verdict == Sides::Stationary);
            if !stationary {
                mismatches.push(format!(
                    "{} at {q:?}: the oracle is not stationary (d = {})",
                    robot.name(),
                    format_d(c.report.as_ref())
                ));
            } else if let Some(why) = c.mismatch {
                mismatches.push(format!("{} at {q:?}: {why}", robot.name()));
            }
        }
    }
    assert_no_mismatch("paper's robot", &mismatches);
}

// ---------------------------------------------------------------------------------------------
// 5. Corank ≥ 2 (THEORY.md §7)
// ---------------------------------------------------------------------------------------------

/// The UR5's upright pose: elbow, wrist and shoulder singular at once (rank 3).
const UR5_UPRIGHT: [f64; 6] = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0];

/// `max_{|v| = 1} λ_min(Σ_k v_k M_k)` for three symmetric 3 × 3 forms, by a grid over the
/// sphere refined five times around the best point.
fn cone_margin(forms: &[DMatrix<f64>]) -> f64 {
    let value = |theta: f64, phi: f64| {
        let v = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()];
        let sum = forms
            .iter()
            .zip(v)
            .fold(DMatrix::zeros(3, 3), |acc, (m, vk)| acc + m * vk);
        sum.symmetric_eigen().eigenvalues.min()
    };
    let (mut best, mut at) = (f64::NEG_INFINITY, (0.0, 0.0));
    let (mut centre, mut width) = ((FRAC_PI_2, 0.0), (FRAC_PI_2, PI));
    for _ in 0..6 {
        for i in 0..=60 {
            for j in 0..=60 {
                let theta = centre.0 + width.0 * (f64::from(i) / 30.0 - 1.0);
                let phi = centre.1 + width.1 * (f64::from(j) / 30.0 - 1.0);
                let v = value(theta, phi);
                if v > best {
                    (best, at) = (v, (theta, phi));
                }
            }
        }
        centre = at;
        width = (width.0 / 10.0, width.1 / 10.0);
    }
    best
}

#[test]
fn ur5_upright_lost_components_follow_the_second_order_map() {
    let ur5 = catalog::ur5();
    let rows = task_rows(&ur5);
    let q = UR5_UPRIGHT;
    let fibre = Fibre::new(&ur5, &rows, &q, RANK_RTOL);
    assert_eq!(fibre.rank, 3, "σ = {}", fibre.sigma.transpose());
    assert_eq!((fibre.corank(), fibre.null.ncols()), (3, 3));
    let analysis = analyze(&ur5, &q);
    assert_eq!(analysis.corank, 3);
    let terms = analysis.singular.as_ref().expect("singular terms");
    let mut rng = rng(24);
    let mut worst = 0.0_f64;
    for _ in 0..6 {
        let x = DVector::from_fn(3, |_, _| rng.random_range(-1.0..1.0)).normalize();
        // The oracle's second-order lost motion, in task space.
        let second = fibre::second_order_lost(&fibre, &x, 1e-2).expect("fibre traced");
        let oracle = &fibre.lost * &second;
        // singid's: Σ_k u_k yᵀA_k y, y the same null rate in its own null basis.
        let y = terms.null_basis.transpose() * (&fibre.null * &x);
        let predicted = terms
            .a_unit
            .iter()
            .zip(analysis.singular_directions.column_iter())
            .fold(DVector::zeros(rows.len()), |acc, (a, u)| {
                acc + u * y.dot(&(a * &y))
            });
        let error = (&oracle - &predicted).norm() / oracle.norm();
        worst = worst.max(error);
        assert!(error < 1e-6, "x = {x}: oracle {oracle}, singid {predicted}");
        // On the traced fibre the lost components point along Q(x) (THEORY.md §7).
        let point = fibre.trace(&x, 5e-3).expect("fibre traced");
        let cos = point.lost.dot(&second) / (point.lost.norm() * second.norm());
        assert!(cos > 0.9999, "x = {x}: cos = {cos}");
    }
    // The cone of Q lies strictly inside a half-space: THEORY.md §7 measured +0.037.
    let forms: Vec<DMatrix<f64>> = (0..3)
        .map(|k| fibre::quadratic_form(&fibre, k, 1e-2).expect("fibre traced"))
        .collect();
    let margin = cone_margin(&forms);
    eprintln!("UR5 upright: worst relative error {worst:.1e}; cone margin {margin:.5}");
    assert!((margin - 0.037).abs() < 1.5e-3, "cone margin {margin}");
}

// ---------------------------------------------------------------------------------------------
// 6. The table
// ---------------------------------------------------------------------------------------------

/// Null rates for a redundant fibre: 16 on the half circle of a two-dimensional null space
/// (or the basis vectors), then the eigenvectors of the oracle's own form of `A`, which catch a
/// thin wedge of the other sign; with the number of eigenvectors appended.
fn null_directions(fibre: &Fibre) -> (Vec<DVector<f64>>, usize) {
    let dim = fibre.null.ncols();
    let mut directions: Vec<DVector<f64>> = if dim == 2 {
        (0..16)
            .map(|i| {
                let t = PI * f64::from(i) / 16.0;
                DVector::from_column_slice(&[t.cos(), t.sin()])
            })
            .collect()
    } else {
        (0..dim)
            .map(|i| DVector::from_fn(dim, |r, _| if r == i { 1.0 } else { 0.0 }))
            .collect()
    };
    let sampled = directions.len();
    if let Some(form) = fibre::quadratic_form(fibre, 0, 1e-2) {
        let eigen = form.symmetric_eigen();
        for vector in eigen.eigenvectors.column_iter() {
            directions.push(vector.into_owned());
        }
    }
    let eigenvectors = directions.len() - sampled;
    (directions, eigenvectors)
}

#[test]
#[ignore = "prints the oracle table; run with --ignored --nocapture oracle_table"]
fn oracle_table() {
    let robots = [
        catalog::ur5(),
        catalog::ur10(),
        catalog::puma560(),
        catalog::stanford(),
        catalog::paper(PaperParams::default()).expect("valid parameters"),
        paper_equal(),
        catalog::panda(),
    ];
    println!(
        "{:<16} | {:<42} | {:<14} | {:<14} | d at s = {:?}",
        "robot", "family", "singid", "oracle", SIDE_STEPS
    );
    for robot in &robots {
        let rows = task_rows(robot);
        for family in robot.find_singularities(&search_options()).expect("search") {
            let analysis = &family.analysis;
            let (verdict, d) = if analysis.corank != 1 {
                (format!("corank {}", analysis.corank), String::from("-"))
            } else if rows.len() == robot.dof() {
                let (_, report, _) = oracle(robot, &family.representative, analysis);
                (
                    report.map_or_else(|| "failed".into(), |r| format!("{:?}", r.verdict)),
                    format_d(report.as_ref()),
                )
            } else {
                // Redundant: the union over null rates on the fibre's plane; d printed along
                // the eigenvectors of the oracle's form of A.
                let mut fibre = Fibre::new(robot, &rows, &family.representative, RANK_RTOL);
                fibre.orient(&analysis.singular_directions.column(0).into_owned());
                let (directions, eigenvectors) = null_directions(&fibre);
                match fibre::sides_over(&fibre, &directions) {
                    Some((verdict, reports)) => (
                        format!("{verdict:?} ({} rates)", directions.len()),
                        reports[reports.len() - eigenvectors..]
                            .iter()
                            .map(|r| format!("[{}]", format_d(Some(r))))
                            .collect::<Vec<_>>()
                            .join(" "),
                    ),
                    None => ("failed".into(), String::from("-")),
                }
            };
            println!(
                "{:<16} | {:<42} | {:<14} | {:<14} | {d}",
                robot.name(),
                family.condition,
                family.class_name(),
                verdict
            );
        }
    }
}
