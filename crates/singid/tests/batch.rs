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
    let classifier = batch::Classifier::new(robot, &options).unwrap();
    let mut seen = [0usize; Classification::NAMES.len()];
    for (i, q) in qs.chunks(n).enumerate() {
        // One at a time, the same bits as in the batch.
        let one = classifier.classify(q).unwrap();
        assert_eq!(
            (
                one.class,
                one.corank,
                one.sigma_min.to_bits(),
                one.a_unit.to_bits()
            ),
            (
                out.class[i],
                out.corank[i],
                out.sigma_min[i].to_bits(),
                out.a_unit[i].to_bits()
            ),
            "{} at {q:?}",
            robot.name()
        );
        assert_eq!(one.manipulability.to_bits(), out.manipulability[i].to_bits());
        assert_eq!(one.condition_number.to_bits(), out.condition_number[i].to_bits());
        for r in 0..m {
            assert_eq!(
                one.feasible_direction[r].to_bits(),
                out.feasible_direction[i * m + r].to_bits()
            );
        }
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
        // w = √det(J Jᵀ) and κ = σ_1/σ_min: to a relative 1e-9 away from singular sets, to
        // 1e-12 σ_1^m (w) and 1e-12 in σ_min/σ_1 = 1/κ near them.
        let w = analysis.manipulability();
        let w_err = (out.manipulability[i] - w).abs();
        assert!(
            w_err <= 1e-9 * w + 1e-12 * sigma1.powi(i32::try_from(m).unwrap()),
            "{} manipulability {} vs {w} at {q:?}",
            robot.name(),
            out.manipulability[i]
        );
        assert_eq!(out.manipulability[i].to_bits(), par.manipulability[i].to_bits());
        assert_eq!(
            out.condition_number[i].to_bits(),
            par.condition_number[i].to_bits()
        );
        let inverse = 1.0 / analysis.condition_number();
        assert!(
            (1.0 / out.condition_number[i] - inverse).abs() <= 1e-9 * inverse + 1e-12,
            "{} condition number {} vs {} at {q:?}",
            robot.name(),
            out.condition_number[i],
            analysis.condition_number()
        );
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

/// A robot's classes do not depend on where its base stands. The UR5's elbow (θ₃ = 0, folds)
/// and wrist (θ₅ = 0, self-motions) configurations, its random ones and the PUMA 560's and
/// Panda's and iiwa 14's, with the base moved 100 km and 100 000 km from the base frame's
/// origin (and turned): the batch loop and `analyze` give the classes of the robot at the
/// origin. The kinematics are computed relative to the first joint's origin, so the base's
/// distance does not enter their rounding.
#[test]
fn classes_do_not_depend_on_where_the_base_stands() {
    let mut rng = StdRng::seed_from_u64(3);
    let options = AnalysisOptions::default();
    let robots = [
        (catalog::ur5(), vec![2, 4]),
        (catalog::puma560(), vec![2, 4]),
        (catalog::panda(), vec![2, 4]),
        (catalog::iiwa14(), vec![1, 3, 5]),
    ];
    for (robot, singular_joints) in robots {
        let n = robot.dof();
        let qs = configurations(&robot, &singular_joints, &mut rng);
        let classes = |robot: &Robot| {
            let mut out = BatchResults::new(qs.len() / n, 6);
            batch::classify(robot, &qs, &options, out.view()).unwrap();
            let analyzed: Vec<u8> = qs
                .chunks(n)
                .map(|q| robot.analyze(q, &options).unwrap().classification.code())
                .collect();
            (out.class, analyzed)
        };
        let (batch_here, here) = classes(&robot);
        assert_eq!(batch_here, here, "{}", robot.name());
        let mut seen = [0usize; Classification::NAMES.len()];
        for &c in &here {
            seen[usize::from(c)] += 1;
        }
        for distance in [1e5, 1e8] {
            let placement = nalgebra::Isometry3::new(
                nalgebra::Vector3::new(distance, -0.6 * distance, 0.3 * distance),
                nalgebra::Vector3::new(0.3, -0.2, 0.1),
            );
            let far = robot.clone().with_base(placement * robot.base()).unwrap();
            let (batch_there, there) = classes(&far);
            for (i, q) in qs.chunks(n).enumerate() {
                assert_eq!(
                    (batch_there[i], there[i]),
                    (here[i], here[i]),
                    "{} at {distance} m, {q:?}",
                    robot.name()
                );
            }
        }
        if robot.name() == "ur5" {
            let count = |name: &str| seen[Classification::NAMES.iter().position(|&c| c == name).unwrap()];
            assert!(count("fold") >= 50 && count("self_motion") >= 50, "{seen:?}");
        }
    }
}

/// 400 random configurations of `robot` with joint `joint` at zero: at least 390 of them of the
/// class `class`, at most 4 handed to `analyze`, and every one as `analyze` says.
fn decided_in_the_loop(robot: &Robot, joint: usize, class: &str, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut qs = Vec::new();
    for _ in 0..400 {
        let mut q = random_q(robot, &mut rng);
        q[joint] = 0.0;
        qs.extend(q);
    }
    let mut out = BatchResults::new(400, 6);
    let summary = batch::classify(robot, &qs, &AnalysisOptions::default(), out.view()).unwrap();
    let code = Classification::NAMES.iter().position(|&n| n == class).unwrap();
    let count = out.class.iter().filter(|&&c| usize::from(c) == code).count();
    assert!(count >= 390, "{count} of 400 are {class}");
    assert!(summary.fallbacks <= 4, "{} fallbacks", summary.fallbacks);
    compare(robot, &qs);
}

/// The UR5's wrist singularities (θ₅ = 0) are self-motions: the loop traces their fibre itself
/// and hands almost none to `analyze`, with the same verdicts.
#[test]
fn wrist_self_motions_are_decided_in_the_loop() {
    decided_in_the_loop(&catalog::ur5(), 4, "self_motion", 3);
}

/// The iiwa 14's stretched elbow (joint 4 at zero): `A` is semidefinite on a two-dimensional null
/// space with a kernel line along which `κ` vanishes, a degenerate point for `analyze`. The loop
/// decides it itself from `κ` along that line, with the same verdicts.
#[test]
fn a_redundant_arms_kernel_line_is_decided_in_the_loop() {
    decided_in_the_loop(&catalog::iiwa14(), 3, "degenerate", 4);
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
    // One at a time: the same checks.
    let options = AnalysisOptions::default();
    let classifier = batch::Classifier::new(&robot, &options).unwrap();
    let err = classifier.classify(&qs[6..]).unwrap_err();
    assert!(matches!(err, singid::Error::NonFinite { .. }), "{err}");
    let err = classifier.classify(&qs[..5]).unwrap_err();
    assert!(matches!(err, singid::Error::Shape { .. }), "{err}");
    let bad = AnalysisOptions {
        tolerances: singid::Tolerances {
            rank_rtol: 2.0,
            ..singid::Tolerances::default()
        },
        ..AnalysisOptions::default()
    };
    assert!(matches!(
        batch::Classifier::new(&robot, &bad),
        Err(singid::Error::InvalidParameter { .. })
    ));
}

/// The bits of a result, NaN included.
fn bits(r: &ConfigResult) -> (u8, u8, [u64; 10]) {
    let mut values = [0; 10];
    values[0] = r.sigma_min.to_bits();
    values[1] = r.a_unit.to_bits();
    values[2] = r.manipulability.to_bits();
    values[3] = r.condition_number.to_bits();
    for (v, x) in values[4..].iter_mut().zip(r.feasible_direction) {
        *v = x.to_bits();
    }
    (r.class, r.corank, values)
}

/// A classifier on its own copies of the robot and options, moved to another thread (which
/// takes only `'static` values), gives the borrowing classifier's results bit for bit (UR5 and
/// Panda, random and singular configurations, the full and the position task).
#[test]
fn an_owned_classifier_gives_the_borrowing_ones_bits_on_another_thread() {
    let mut rng = StdRng::seed_from_u64(9);
    for (robot, joints) in [(catalog::ur5(), vec![2, 4]), (catalog::panda(), vec![3, 5])] {
        let qs = configurations(&robot, &joints, &mut rng);
        for task in [None, Some(singid::Task::Position)] {
            let options = AnalysisOptions {
                task,
                ..AnalysisOptions::default()
            };
            let borrowed = batch::Classifier::new(&robot, &options).unwrap();
            let expected: Vec<_> = qs
                .chunks(robot.dof())
                .map(|q| bits(&borrowed.classify(q).unwrap()))
                .collect();
            let owned = batch::Classifier::owned(robot.clone(), options.clone()).unwrap();
            assert_eq!(owned.robot(), &robot);
            assert_eq!(owned.options(), &options);
            let n = robot.dof();
            let qs = qs.clone();
            let got = std::thread::spawn(move || {
                qs.chunks(n)
                    .map(|q| bits(&owned.classify(q).unwrap()))
                    .collect::<Vec<_>>()
            })
            .join()
            .unwrap();
            assert_eq!(got, expected, "{}", robot.name());
        }
    }
}

/// Work items of 2048 rows on 2 threads and on the global pool, and one thread or a single
/// item in the calling thread, write the bits of the sequential loop (5000 UR5 rows, a
/// quarter on or near the elbow and wrist sets; and the first 1500 of them).
#[test]
fn parallel_runs_write_the_sequential_bits() {
    let robot = catalog::ur5();
    let mut rng = StdRng::seed_from_u64(12);
    let mut qs = Vec::new();
    while qs.len() < 5000 * 6 {
        qs.extend(configurations(&robot, &[2, 4], &mut rng));
    }
    qs.truncate(5000 * 6);
    let options = AnalysisOptions::default();
    for rows in [5000, 1500] {
        let qs = &qs[..rows * 6];
        let mut sequential = BatchResults::new(rows, 6);
        batch::classify(&robot, qs, &options, sequential.view()).unwrap();
        for threads in [None, Some(1), Some(2), Some(3)] {
            let mut out = BatchResults::new(rows, 6);
            let summary = batch::classify_parallel(&robot, qs, &options, out.view(), threads).unwrap();
            assert_eq!(summary.configurations, rows);
            assert_eq!(out.class, sequential.class, "{threads:?}");
            assert_eq!(out.corank, sequential.corank, "{threads:?}");
            for (a, b) in [
                (&out.sigma_min, &sequential.sigma_min),
                (&out.feasible_direction, &sequential.feasible_direction),
                (&out.a_unit, &sequential.a_unit),
                (&out.manipulability, &sequential.manipulability),
                (&out.condition_number, &sequential.condition_number),
            ] {
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(a), bits(b), "{threads:?}");
            }
        }
    }
}

/// `within_limits` and `limit_violations` agree with the limits read joint by joint.
#[test]
fn limits_are_checked_row_by_row() {
    let robot = catalog::panda();
    let mut rng = StdRng::seed_from_u64(4);
    let n = robot.dof();
    let qs: Vec<f64> = (0..200 * n).map(|_| rng.random_range(-4.0..4.0)).collect();
    let mut inside = vec![false; 200];
    robot.within_limits(&qs, &mut inside).unwrap();
    let mut outside_count = 0;
    for (q, &ok) in qs.chunks(n).zip(&inside) {
        let expected: Vec<usize> = (0..n)
            .filter(|&j| {
                let l = robot.joints()[j].limits.unwrap();
                q[j] < l.lower || q[j] > l.upper
            })
            .collect();
        let found: Vec<usize> = robot
            .limit_violations(q)
            .unwrap()
            .iter()
            .map(|v| v.joint)
            .collect();
        assert_eq!(found, expected);
        assert_eq!(ok, expected.is_empty());
        outside_count += usize::from(!ok);
    }
    assert!(outside_count > 0 && outside_count < 200);
    // A value on a bound is within; a row of the wrong length is a shape error.
    let mut q = vec![0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0];
    q[3] = robot.joints()[3].limits.unwrap().upper;
    assert!(robot.limit_violations(&q).unwrap().is_empty());
    assert!(robot.within_limits(&qs, &mut inside[..10]).is_err());
    assert!(robot.limit_violations(&q[..6]).is_err());
}
