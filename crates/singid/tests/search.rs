//! `Robot::find_singularities` against the closed forms of THEORY.md §8–§9: every family found
//! must be one of the factors of `det J` (its representative zeroes that factor to 1e-9), with
//! the defining joints, values and class the factor implies, and every factor must be found.
//!
//! Each robot is searched with three seeds and 100 samples; every family of these robots
//! collects at least ten landings per seed, so missing one would take a very unlucky seed.
//! Beside the families the closed forms predict, a search may report two kinds of edge
//! families, which the checks accept only when they are explained:
//! - `higher_corank`: a sample that ended within the rank tolerance of a second singular set
//!   (a crossing); at least two factors of `det J` must then (nearly) vanish.
//! - the same support as an expected family but another class: a configuration where `A`
//!   lies within a few zero tolerances of 0 (near a crossing `A` tends to 0), and only a few
//!   landings.
//!
//! Run with seeds 1 to 30, every check held; the only edge families were two PUMA shoulder
//! configurations (seeds 6 and 13) with `|A|` under the zero tolerance, and no crossing.

use std::f64::consts::{FRAC_PI_2, PI};

use singid::catalog::{self, PaperParams};
use singid::{
    AnalysisOptions, Classification, DhConvention, DhRow, Error, Family, PartitionChoice, Robot,
    SearchOptions, Task, Tolerances,
};

const SAMPLES: usize = 100;
const SEEDS: [u64; 3] = [1, 2, 3];

fn options(seed: u64) -> SearchOptions {
    SearchOptions {
        samples: SAMPLES,
        seed,
        ..SearchOptions::default()
    }
}

/// A factor of `det J` and the family it defines.
struct Expected {
    joints: Vec<usize>,
    class: &'static str,
    /// Values of the single defining joint, ascending in (−π, π]; empty for a combination.
    values: Vec<f64>,
    condition: String,
    factor: fn(&[f64]) -> f64,
}

impl Expected {
    fn new(
        joints: &[usize],
        class: &'static str,
        values: &[f64],
        condition: &str,
        factor: fn(&[f64]) -> f64,
    ) -> Self {
        Self {
            joints: joints.to_vec(),
            class,
            values: values.to_vec(),
            condition: condition.to_owned(),
            factor,
        }
    }
}

fn within_limits(robot: &Robot, q: &[f64]) -> bool {
    robot
        .joints()
        .iter()
        .zip(q)
        .all(|(joint, &qi)| joint.limits.is_none_or(|l| l.lower <= qi && qi <= l.upper))
}

/// `A_unit`'s eigenvalue of smallest magnitude and the zero tolerance, at a corank-1 family.
fn a_and_tolerance(family: &Family) -> (f64, f64) {
    let terms = family
        .analysis
        .singular
        .as_ref()
        .expect("a singular representative");
    let a = terms.a_eigenvalues[0]
        .iter()
        .copied()
        .min_by(|x, y| x.abs().total_cmp(&y.abs()))
        .expect("n - r >= 1");
    (a, terms.zero_tolerance)
}

/// Checks the families of one search against the expected factors; returns how many edge
/// families (see the file comment) it accepted.
fn check(robot: &Robot, seed: u64, families: &[Family], expected: &[Expected]) -> usize {
    let context = format!("{} seed {seed}", robot.name());
    let summary: Vec<String> = families
        .iter()
        .map(|f| format!("{:?} {} '{}' x{}", f.joints, f.class_name(), f.condition, f.count))
        .collect();
    let landed: usize = families.iter().map(|f| f.count).sum();
    assert!(landed <= SAMPLES, "{context}: {landed} landings");
    for pair in families.windows(2) {
        let key = |f: &Family| (f.joints.clone(), f.analysis.classification.code());
        assert!(
            key(&pair[0]) < key(&pair[1]),
            "{context}: not sorted: {summary:?}"
        );
    }
    let mut edge = 0;
    for family in families {
        let q = &family.representative;
        assert!(within_limits(robot, q), "{context}: {q:?} outside the limits");
        assert_eq!(family.analysis.q.as_slice(), q.as_slice());
        assert!(family.count >= 1);
        let factors: Vec<f64> = expected.iter().map(|e| (e.factor)(q).abs()).collect();
        if matches!(
            family.analysis.classification,
            Classification::HigherCorank { .. }
        ) {
            let vanishing = factors.iter().filter(|&&f| f < 1e-3).count();
            assert!(
                vanishing >= 2 && factors.iter().any(|&f| f < 1e-9),
                "{context}: corank-{} family off every crossing: factors {factors:?}",
                family.corank()
            );
            assert!(family
                .condition
                .ends_with(&format!("(corank {})", family.corank())));
            edge += 1;
            continue;
        }
        assert_eq!(family.corank(), 1, "{context}");
        let Some(e) = expected
            .iter()
            .find(|e| e.joints == family.joints && e.class == family.class_name())
            .or_else(|| expected.iter().find(|e| e.joints == family.joints))
        else {
            panic!("{context}: unexpected support {:?}: {summary:?}", family.joints);
        };
        let factor = (e.factor)(q);
        assert!(
            factor.abs() < 1e-9,
            "{context}: {} at {q:?}: factor {factor:e}",
            e.condition
        );
        for &v in &family.values {
            assert!(
                e.values.iter().any(|&x| (x - v).abs() < 1e-9),
                "{context}: value {v} not among {:?}",
                e.values
            );
        }
        if e.class != family.class_name() {
            let (a, zero_tolerance) = a_and_tolerance(family);
            assert!(
                a.abs() <= 10.0 * zero_tolerance && family.count * 20 <= SAMPLES,
                "{context}: {:?} is {} (A = {a:e}, zero tolerance {zero_tolerance:e}, {} landings)",
                family.joints,
                family.class_name(),
                family.count
            );
            edge += 1;
        }
    }
    for e in expected {
        let found: Vec<&Family> = families
            .iter()
            .filter(|f| f.joints == e.joints && f.class_name() == e.class)
            .collect();
        assert_eq!(
            found.len(),
            1,
            "{context}: {} ({}) missing: {summary:?}",
            e.condition,
            e.class
        );
        let family = found[0];
        assert_eq!(family.condition, e.condition, "{context}");
        assert_eq!(
            family.values.len(),
            e.values.len(),
            "{context}: {:?}",
            family.values
        );
        for (v, x) in family.values.iter().zip(&e.values) {
            assert!((v - x).abs() < 1e-9, "{context}: {v} against {x}");
        }
    }
    edge
}

fn check_seeds(robot: &Robot, expected: &[Expected]) -> Vec<Vec<Family>> {
    SEEDS
        .iter()
        .map(|&seed| {
            let families = robot.find_singularities(&options(seed)).unwrap();
            let edge = check(robot, seed, &families, expected);
            assert!(edge <= 2, "{} seed {seed}: {edge} edge families", robot.name());
            families
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// THEORY.md §9: UR5 and PUMA 560
// ---------------------------------------------------------------------------------------------

fn ur5_expected() -> Vec<Expected> {
    vec![
        Expected::new(&[1, 2, 3], "fold", &[], "f(joint2, joint3, joint4) = 0", |q| {
            let (a2, a3, d5) = (-0.425, -0.39225, 0.09465);
            a2 * q[1].cos() + a3 * (q[1] + q[2]).cos() + d5 * (q[1] + q[2] + q[3]).sin()
        }),
        Expected::new(&[2], "fold", &[0.0, PI], "joint3 = 0 or π", |q| q[2].sin()),
        Expected::new(&[4], "self_motion", &[0.0, PI], "joint5 = 0 or π", |q| {
            q[4].sin()
        }),
    ]
}

#[test]
fn ur5_has_an_elbow_a_wrist_and_a_shoulder_family() {
    let robot = catalog::ur5();
    let runs = check_seeds(&robot, &ur5_expected());
    for families in runs {
        // Exactly the three factors of det J = a₂a₃s₃s₅(a₂c₂ + a₃c₂₃ + d₅s₂₃₄), nothing else.
        assert_eq!(families.len(), 3);
        let joints: Vec<&[usize]> = families.iter().map(|f| f.joints.as_slice()).collect();
        assert_eq!(joints, [&[1, 2, 3][..], &[2], &[4]]);
    }
}

#[test]
fn puma560_has_its_three_families() {
    const A2: f64 = 0.4318;
    const A3: f64 = 0.0203;
    const D4: f64 = 0.4318;
    let robot = catalog::puma560();
    // Elbow a₃s₃ + d₄c₃ = 0: θ₃ = atan2(−d₄, a₃) and its antipode, both inside ±135°.
    let elbow = [(-D4).atan2(A3), D4.atan2(-A3)];
    let expected = vec![
        Expected::new(&[1, 2], "fold", &[], "f(joint2, joint3) = 0", |q| {
            A2 * q[1].cos() + A3 * (q[1] + q[2]).cos() - D4 * (q[1] + q[2]).sin()
        }),
        Expected::new(&[2], "fold", &elbow, "joint3 = -1.523818 or 1.617774", |q| {
            A3 * q[2].sin() + D4 * q[2].cos()
        }),
        // s₅ = 0 only at θ₅ = 0: π is outside the ±100° limits.
        Expected::new(&[4], "self_motion", &[0.0], "joint5 = 0", |q| q[4].sin()),
    ];
    check_seeds(&robot, &expected);
}

// ---------------------------------------------------------------------------------------------
// THEORY.md §8: the paper's robot
// ---------------------------------------------------------------------------------------------

fn cos_theta3(q: &[f64]) -> f64 {
    q[2].cos()
}

fn sin_theta5(q: &[f64]) -> f64 {
    q[4].sin()
}

#[test]
fn paper_robot_has_an_arm_and_a_wrist_branch() {
    // det J = a₂d₄ cos θ₃ sin θ₅. Arm branch: A = −a₂ε(d₄ + a₂ε)/d₄ ≠ 0 for a₂ ≠ d₄, a fold on
    // both sides ε = ±1; wrist branch: A = 0 with c ≠ 0, two-sided.
    let robot = catalog::paper(PaperParams::default()).unwrap();
    let expected = vec![
        Expected::new(
            &[2],
            "fold",
            &[-FRAC_PI_2, FRAC_PI_2],
            "theta3 = -π/2 or π/2",
            cos_theta3,
        ),
        Expected::new(&[4], "self_motion", &[0.0, PI], "theta5 = 0 or π", sin_theta5),
    ];
    for families in check_seeds(&robot, &expected) {
        assert_eq!(families.len(), 2);
    }
}

#[test]
fn paper_robot_with_equal_links_has_a_self_motion_folded_arm() {
    // a₂ = d₄: at ε = sin θ₃ = −1 the wrist centre is on the θ₂ axis, A = 0 and κ = 0 (§6, §8):
    // turning θ₂ leaves the tool where it is, a self-motion; the stretched branch (ε = +1)
    // stays a fold.
    let robot = catalog::paper(PaperParams {
        a2: 0.4,
        d4: 0.4,
        ..PaperParams::default()
    })
    .unwrap();
    let expected = vec![
        Expected::new(&[2], "fold", &[FRAC_PI_2], "theta3 = π/2", cos_theta3),
        Expected::new(&[2], "self_motion", &[-FRAC_PI_2], "theta3 = -π/2", cos_theta3),
        Expected::new(&[4], "self_motion", &[0.0, PI], "theta5 = 0 or π", sin_theta5),
    ];
    for families in check_seeds(&robot, &expected) {
        assert_eq!(families.len(), 3);
        let folded = &families[1];
        let (a, zero_tolerance) = a_and_tolerance(folded);
        assert!(a.abs() <= zero_tolerance, "A = {a:e}");
    }
}

// ---------------------------------------------------------------------------------------------
// Unlimited joints and redundant arms
// ---------------------------------------------------------------------------------------------

#[test]
fn unlimited_joints_are_sampled_over_a_turn() {
    // Planar 2R, l₁ = l₂ = 1, no limits: singular at θ₂ = 0 (stretched, a fold) and θ₂ = π
    // (the tool on the base axis, which turning θ₁ leaves in place: a self-motion).
    let robot = catalog::by_name("planar2r", &[])
        .unwrap()
        .with_limits(&[None, None])
        .unwrap();
    for seed in SEEDS {
        let families = robot.find_singularities(&options(seed)).unwrap();
        let found: Vec<(&[usize], &str)> = families
            .iter()
            .map(|f| (f.joints.as_slice(), f.class_name()))
            .collect();
        assert_eq!(found, [(&[1][..], "fold"), (&[1], "self_motion")], "seed {seed}");
        for (family, value) in families.iter().zip([0.0, PI]) {
            assert_eq!(family.values.len(), 1);
            assert!((family.values[0] - value).abs() < 1e-9, "{:?}", family.values);
            assert!(family.representative[1].sin().abs() < 1e-9);
            assert!(family.representative.iter().all(|q| q.abs() <= PI + 1.0));
        }
        assert_eq!(families[1].condition, "joint2 = π");
    }
}

#[test]
fn redundant_arm_reaches_its_codimension_two_singular_set() {
    // Planar 3R, position task (m = 2, n = 3): rank drops only where all three links are
    // collinear, sin θ₂ = sin θ₃ = 0, a set of codimension n − m + 1 = 2 defined by joints 2
    // and 3 together. Fully stretched (θ₂ = θ₃ = 0) is the workspace boundary, a fold; the
    // folded ones reach |p| = 1, inside the disc of radius 3: two-sided.
    let robot = catalog::by_name("planar3r", &[]).unwrap();
    let mut search = options(0);
    search.analysis.task = Some(Task::Rows(vec![0, 1]));
    for seed in SEEDS {
        search.seed = seed;
        let families = robot.find_singularities(&search).unwrap();
        let classes: Vec<(&[usize], &str)> = families
            .iter()
            .map(|f| (f.joints.as_slice(), f.class_name()))
            .collect();
        assert_eq!(
            classes,
            [(&[1, 2][..], "fold"), (&[1, 2], "two_sided")],
            "seed {seed}"
        );
        for family in &families {
            let q = &family.representative;
            assert!(q[1].sin().abs() < 1e-9 && q[2].sin().abs() < 1e-9, "{q:?}");
            assert_eq!(family.condition, "f(joint2, joint3) = 0");
            assert!(family.values.is_empty());
        }
        let stretched = &families[0].representative;
        assert!(stretched[1].cos() > 0.0 && stretched[2].cos() > 0.0);
        let folded = &families[1].representative;
        assert!(folded[1].cos() < 0.0 || folded[2].cos() < 0.0);
        assert!(families.iter().map(|f| f.count).sum::<usize>() > SAMPLES * 9 / 10);
    }
}

// ---------------------------------------------------------------------------------------------
// Determinism, progress, errors
// ---------------------------------------------------------------------------------------------

#[test]
fn same_seed_gives_the_same_families_whatever_the_thread_count() {
    let robot = catalog::ur5();
    let search = SearchOptions {
        samples: 60,
        seed: 11,
        ..SearchOptions::default()
    };
    let pooled = robot.find_singularities(&search).unwrap();
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| robot.find_singularities(&search).unwrap());
    assert_eq!(pooled, single);
    let other = robot
        .find_singularities(&SearchOptions { seed: 12, ..search })
        .unwrap();
    assert_ne!(pooled[0].representative, other[0].representative);
}

#[test]
fn progress_is_reported_after_every_batch() {
    let robot = catalog::paper(PaperParams::default()).unwrap();
    let search = SearchOptions {
        samples: 50,
        seed: 3,
        ..SearchOptions::default()
    };
    let mut calls = Vec::new();
    let families = robot
        .find_singularities_with_progress(&search, &mut |done, total| calls.push((done, total)))
        .unwrap();
    assert!(calls.len() >= 2, "{calls:?}");
    assert!(calls.iter().all(|&(_, total)| total == 50));
    assert!(calls.windows(2).all(|w| w[0].0 < w[1].0), "{calls:?}");
    assert_eq!(calls.last(), Some(&(50, 50)));
    assert_eq!(families, robot.find_singularities(&search).unwrap());
}

#[test]
fn bad_options_are_typed_errors() {
    let robot = catalog::ur5();
    let invalid = |search: SearchOptions, what: &str| match robot.find_singularities(&search) {
        Err(Error::InvalidParameter { name, .. }) => assert!(name.contains(what), "{name}"),
        other => panic!("{what}: {other:?}"),
    };
    let base = SearchOptions::default();
    invalid(
        SearchOptions {
            samples: 0,
            ..base.clone()
        },
        "samples",
    );
    invalid(
        SearchOptions {
            max_newton_steps: 0,
            ..base.clone()
        },
        "max_newton_steps",
    );
    for tolerance in [0.0, -1e-12, f64::NAN, 1e-3] {
        invalid(
            SearchOptions {
                tolerance,
                ..base.clone()
            },
            "tolerance",
        );
    }
    let mut bad_tolerances = base.clone();
    bad_tolerances.analysis.tolerances = Tolerances {
        rank_rtol: 2.0,
        ..Tolerances::default()
    };
    invalid(bad_tolerances, "rank_rtol");
    let mut bad_task = base.clone();
    bad_task.analysis.task = Some(Task::Rows(vec![7]));
    invalid(bad_task, "task");
    let planar = catalog::by_name("planar2r", &[]).unwrap();
    let too_many_rows = SearchOptions {
        analysis: AnalysisOptions {
            task: Some(Task::Full),
            ..AnalysisOptions::default()
        },
        ..base.clone()
    };
    assert!(matches!(
        planar.find_singularities(&too_many_rows),
        Err(Error::InvalidParameter { .. })
    ));
    // A forced partition that does not fit a configuration found is the analysis' error.
    let forced = SearchOptions {
        samples: 10,
        analysis: AnalysisOptions {
            partition: PartitionChoice::Secondary(vec![0, 1]),
            ..AnalysisOptions::default()
        },
        ..base
    };
    assert!(matches!(
        robot.find_singularities(&forced),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn folded_equal_links_are_a_corank_two_family() {
    // An elbow arm (joint 1 about the vertical, joints 2 and 3 parallel, links l₁ = l₂ = l, the
    // tool at the end, position task): det J = l₁l₂ s₃ (l₁c₂ + l₂c₂₃) = 2l³ s₃ cos(θ₃/2)
    // cos(θ₂ + θ₃/2). Folded (θ₃ = π) the tool sits at the shoulder, on the axes of joints 1
    // and 2: J keeps rank 1 on that whole hypersurface, a corank-2 family found by every seed.
    // Stretched (θ₃ = 0) is the workspace boundary, a fold; the tool on the joint-1 axis
    // (cos(θ₂ + θ₃/2) = 0), which turning joint 1 leaves in place, is a self-motion.
    let l = 0.5;
    let rows = [
        DhRow::revolute(0.0, FRAC_PI_2, 0.0, 0.0).limited(-PI, PI),
        DhRow::revolute(l, 0.0, 0.0, 0.0).limited(-PI, PI),
        DhRow::revolute(l, 0.0, 0.0, 0.0).limited(-PI, PI),
    ];
    let robot = Robot::from_dh("elbow3r", DhConvention::Standard, &rows)
        .unwrap()
        .with_task(Task::Position)
        .unwrap();
    for seed in SEEDS {
        let families = robot.find_singularities(&options(seed)).unwrap();
        let found: Vec<(&[usize], &str, &str)> = families
            .iter()
            .map(|f| (f.joints.as_slice(), f.class_name(), f.condition.as_str()))
            .collect();
        assert_eq!(
            found,
            [
                (&[1, 2][..], "self_motion", "f(joint2, joint3) = 0"),
                (&[2], "fold", "joint3 = 0"),
                (&[2], "higher_corank", "joint3 = π (corank 2)"),
            ],
            "seed {seed}"
        );
        let [shoulder, stretched, folded] = &families[..] else {
            unreachable!()
        };
        let q = &shoulder.representative;
        assert!((q[1] + q[2] / 2.0).cos().abs() < 1e-9, "{q:?}");
        assert!(stretched.representative[2].abs() < 1e-9);
        assert!((folded.representative[2].abs() - PI).abs() < 1e-9);
        assert_eq!(folded.corank(), 2);
        assert_eq!(folded.values, [PI]);
    }
}
