//! The batch loop against the single-configuration analysis.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::batch::{self, BatchResults, ConfigResult};
use singid::{catalog, AnalysisOptions, Classification, Robot};

fn random_q(robot: &Robot, rng: &mut StdRng) -> Vec<f64> {
    robot
        .joints()
        .iter()
        .map(|j| match j.limits {
            Some(l) => rng.random_range(l.lower.max(-4.0)..l.upper.min(4.0)),
            None => rng.random_range(-3.1..3.1),
        })
        .collect()
}

/// Configurations of `robot`: random ones, and ones pushed onto singular sets by zeroing the
/// joints listed (plus small offsets for a near-singular band).
fn configurations(robot: &Robot, singular_joints: &[usize], rng: &mut StdRng) -> Vec<f64> {
    let mut qs = Vec::new();
    for i in 0..600 {
        let mut q = random_q(robot, rng);
        match i % 4 {
            0 => {}
            1 => q[singular_joints[i % singular_joints.len()]] = 0.0,
            2 => q[singular_joints[i % singular_joints.len()]] = rng.random_range(-1e-3..1e-3),
            _ => q[singular_joints[i % singular_joints.len()]] = rng.random_range(-1e-1..1e-1),
        }
        qs.extend(q);
    }
    qs
}

fn compare(robot: &Robot, qs: &[f64]) {
    let options = AnalysisOptions::default();
    let n = robot.dof();
    let m = robot.task().rows().unwrap().len();
    let count = qs.len() / n;
    let mut out = BatchResults::new(count, m);
    let summary = batch::classify(robot, qs, &options, out.view()).unwrap();
    let mut par = BatchResults::new(count, m);
    batch::classify_parallel(robot, qs, &options, par.view(), Some(2)).unwrap();
    assert_eq!(out.class, par.class);
    assert_eq!(
        out.sigma_min.iter().map(|s| s.to_bits()).collect::<Vec<_>>(),
        par.sigma_min.iter().map(|s| s.to_bits()).collect::<Vec<_>>()
    );
    let mut seen = [0usize; Classification::NAMES.len()];
    for (i, q) in qs.chunks(n).enumerate() {
        let analysis = robot.analyze(q, &options).unwrap();
        let expected = ConfigResult::from_analysis(&analysis);
        let sigma1 = analysis.svd.sigma_max();
        seen[usize::from(expected.class)] += 1;
        assert_eq!(out.class[i], expected.class, "{} class at {q:?}", robot.name());
        assert_eq!(out.corank[i], expected.corank);
        assert!(
            (out.sigma_min[i] - expected.sigma_min).abs() <= 1e-12 * sigma1,
            "{} sigma_min {} vs {} at {q:?}",
            robot.name(),
            out.sigma_min[i],
            expected.sigma_min
        );
        for r in 0..m {
            assert!((out.feasible_direction[i * m + r] - expected.feasible_direction[r]).abs() < 1e-9);
        }
        if expected.a_unit.is_nan() {
            assert!(out.a_unit[i].is_nan());
        } else {
            let scale = analysis
                .singular
                .as_ref()
                .unwrap()
                .zero_tolerance
                .max(1e-9 * expected.a_unit.abs());
            assert!(
                (out.a_unit[i] - expected.a_unit).abs() <= 10.0 * scale,
                "a_unit {} vs {}",
                out.a_unit[i],
                expected.a_unit
            );
        }
    }
    eprintln!(
        "{}: classes seen {seen:?}, fallbacks {} of {count}",
        robot.name(),
        summary.fallbacks
    );
}

#[test]
fn ur5_batch_equals_analyze() {
    let robot = catalog::ur5();
    let mut rng = StdRng::seed_from_u64(1);
    compare(&robot, &configurations(&robot, &[2, 4], &mut rng));
}

#[test]
fn every_catalog_robot_batch_equals_analyze() {
    let mut rng = StdRng::seed_from_u64(2);
    for name in catalog::NAMES {
        let robot = catalog::by_name(name, &[]).unwrap();
        let joints: Vec<usize> = (1..robot.dof()).collect();
        compare(&robot, &configurations(&robot, &joints, &mut rng));
    }
}

/// The UR5's wrist singularities (θ₅ = 0) are self-motions: the loop traces their fibre itself
/// and hands almost none to `analyze`, with the same verdicts.
#[test]
fn wrist_self_motions_are_decided_in_the_loop() {
    let robot = catalog::ur5();
    let mut rng = StdRng::seed_from_u64(3);
    let mut qs = Vec::new();
    for _ in 0..400 {
        let mut q = random_q(&robot, &mut rng);
        q[4] = 0.0;
        qs.extend(q);
    }
    let mut out = BatchResults::new(400, 6);
    let summary = batch::classify(&robot, &qs, &AnalysisOptions::default(), out.view()).unwrap();
    let self_motion = Classification::NAMES
        .iter()
        .position(|&n| n == "self_motion")
        .unwrap();
    let count = out
        .class
        .iter()
        .filter(|&&c| usize::from(c) == self_motion)
        .count();
    assert!(count >= 390, "{count} self-motions of 400");
    assert!(summary.fallbacks <= 4, "{} fallbacks", summary.fallbacks);
    compare(&robot, &qs);
}

#[test]
fn bad_rows_and_lengths_are_errors() {
    let robot = catalog::ur5();
    let mut out = BatchResults::new(2, 6);
    let mut qs = vec![0.1; 12];
    qs[9] = f64::NAN;
    let err = batch::classify(&robot, &qs, &AnalysisOptions::default(), out.view()).unwrap_err();
    assert!(err.to_string().contains("configuration 1"), "{err}");
    let err = batch::classify(&robot, &qs[..11], &AnalysisOptions::default(), out.view()).unwrap_err();
    assert!(matches!(err, singid::Error::Shape { .. }), "{err}");
    let err = batch::classify_parallel(
        &robot,
        &[0.1; 12],
        &AnalysisOptions::default(),
        out.view(),
        Some(0),
    )
    .unwrap_err();
    assert!(matches!(err, singid::Error::InvalidParameter { .. }), "{err}");
}
