//! `Robot::check_trajectory` against closed forms: the UR5's `det J = a₂ a₃ s₃ s₅ (a₂c₂ + a₃c₂₃ +
//! d₅ s₂₃₄)` (THEORY.md §9) says where a straight joint segment crosses the singular sets, and
//! the verdict at each crossing is checked against `analyze` and `feasible_acceleration`.

use nalgebra::DVector;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::trajectory::{EventKind, PassCause, PassCoefficients, TrajectoryOptions, Verdict};
use singid::{catalog, AnalysisOptions, Error, Robot};

const A2: f64 = -0.425;
const A3: f64 = -0.39225;
const D5: f64 = 0.09465;

/// The UR5's `det J` from its closed form (THEORY.md §9), up to the constant factor.
fn ur5_det(q: &[f64]) -> f64 {
    let (s3, s5) = (q[2].sin(), q[4].sin());
    let shoulder = A2 * q[1].cos() + A3 * (q[1] + q[2]).cos() + D5 * (q[1] + q[2] + q[3]).sin();
    A2 * A3 * s3 * s5 * shoulder
}

/// The segment parameters in (0, 1) where the closed form changes sign on `a + s (b − a)`,
/// from a fine grid refined by bisection.
fn closed_form_crossings(a: &[f64], b: &[f64]) -> Vec<f64> {
    let at = |s: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect() };
    let det = |s: f64| ur5_det(&at(s));
    let steps: u32 = 20_000;
    let mut out = Vec::new();
    for k in 0..steps {
        let (mut lo, mut hi) = (
            f64::from(k) / f64::from(steps),
            f64::from(k + 1) / f64::from(steps),
        );
        if det(lo).signum() == det(hi).signum() {
            continue;
        }
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if det(mid).signum() == det(lo).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push(0.5 * (lo + hi));
    }
    out
}

fn base() -> [f64; 6] {
    [0.4, -1.1, 0.5, 0.7, 1.2, 0.3]
}

fn with(joint_values: &[(usize, f64)]) -> Vec<f64> {
    let mut q = base().to_vec();
    for &(k, v) in joint_values {
        q[k] = v;
    }
    q
}

fn check(robot: &Robot, q: &[Vec<f64>]) -> singid::TrajectoryReport {
    robot
        .check_trajectory(q, None, &TrajectoryOptions::default())
        .unwrap()
}

#[test]
fn two_samples_across_the_elbow_and_the_wrist_give_both_crossings() {
    let ur5 = catalog::ur5();
    // θ₃ from −0.3 to 0.5 (zero at s = 3/8), θ₅ from −0.6 to 0.2 (zero at s = 3/4).
    let (a, b) = (with(&[(2, -0.3), (4, -0.6)]), with(&[(2, 0.5), (4, 0.2)]));
    let expected = closed_form_crossings(&a, &b);
    assert_eq!(expected.len(), 2, "{expected:?}");
    assert!((expected[0] - 0.375).abs() < 1e-12 && (expected[1] - 0.75).abs() < 1e-12);
    let report = check(&ur5, &[a.clone(), b.clone()]);
    let crossings: Vec<_> = report.crossings().collect();
    let seen: Vec<_> = report.events.iter().map(|e| (e.kind, e.index)).collect();
    assert_eq!(crossings.len(), 2, "{seen:?}");
    for (event, s) in crossings.iter().zip(&expected) {
        assert_eq!(event.kind, EventKind::Crossing);
        assert!(
            (event.index - s).abs() < 1e-12,
            "index {} against {s}",
            event.index
        );
        assert_eq!(event.samples, (0, 1));
        assert!((event.time - s).abs() < 1e-12);
        let qdot = DVector::from_iterator(6, a.iter().zip(&b).map(|(x, y)| y - x));
        assert!((&event.qdot - qdot).amax() < 1e-15);
    }
    assert!(crossings[0].q[2].abs() < 1e-12);
    assert!(crossings[1].q[4].abs() < 1e-12);
    assert_eq!(crossings[0].analysis.classification.name(), "fold");
    assert_eq!(crossings[1].analysis.classification.name(), "self_motion");
    let wrist = crossings[1].passage.as_ref().unwrap();
    assert_eq!(
        (wrist.verdict, wrist.cause),
        (Verdict::Undecided, PassCause::SelfMotion)
    );
    // The elbow's verdict is the documented rule, from the core's own pieces.
    let elbow = crossings[0].passage.as_ref().unwrap();
    let k = &crossings[0].analysis.singular.as_ref().unwrap().k;
    let ydot = k * &crossings[0].qdot;
    let roots = ur5
        .feasible_acceleration(
            crossings[0].q.as_slice(),
            ydot.as_slice(),
            0.0,
            &AnalysisOptions::default(),
        )
        .unwrap();
    assert!((elbow.ydot.as_ref().unwrap() - &ydot).amax() < 1e-14);
    let verdict = if roots.roots.is_empty() {
        Verdict::Infeasible
    } else {
        Verdict::Feasible
    };
    assert_eq!(elbow.verdict, verdict);
    assert_eq!(report.passes(), verdict != Verdict::Infeasible);
    assert!(report.unresolved.is_empty());
}

#[test]
fn crossings_of_random_jumps_match_the_closed_form() {
    let ur5 = catalog::ur5();
    let mut rng = StdRng::seed_from_u64(13);
    let mut total = 0;
    for _ in 0..24 {
        let a: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let b: Vec<f64> = a.iter().map(|x| x + rng.random_range(-0.8..0.8)).collect();
        let expected = closed_form_crossings(&a, &b);
        let report = check(&ur5, &[a.clone(), b.clone()]);
        let found: Vec<f64> = report
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Crossing)
            .map(|e| e.index)
            .collect();
        assert_eq!(
            found.len(),
            expected.len(),
            "{a:?} -> {b:?}: {found:?} against {expected:?}"
        );
        for (s, t) in found.iter().zip(&expected) {
            assert!((s - t).abs() < 1e-9, "{a:?} -> {b:?}: {s} against {t}");
        }
        total += expected.len();
    }
    assert!(
        total >= 12,
        "the jumps cross {total} times: too few to test the search"
    );
}

#[test]
fn the_verdict_is_that_of_the_analysis_at_the_crossing() {
    let ur5 = catalog::ur5();
    let options = AnalysisOptions::default();
    // Dense samples through the stretched (θ₃ = 0) and the folded (θ₃ = π) elbow.
    let folded = std::f64::consts::PI;
    for (start, stop, verdict, roots) in [
        (-0.3, 0.3, Verdict::Infeasible, 0),
        (folded - 0.06, folded + 0.2, Verdict::Feasible, 2),
    ] {
        let q: Vec<Vec<f64>> = (0..41)
            .map(|i| with(&[(2, start + (stop - start) * f64::from(i) / 40.0)]))
            .collect();
        // The closed form: only the elbow is crossed on the way.
        assert_eq!(closed_form_crossings(&q[0], &q[40]).len(), 1);
        let report = check(&ur5, &q);
        let crossings: Vec<_> = report.crossings().collect();
        let seen: Vec<_> = report.events.iter().map(|e| (e.kind, e.index)).collect();
        assert_eq!(crossings.len(), 1, "{seen:?}");
        let event = crossings[0];
        let analysis = ur5.analyze(event.q.as_slice(), &options).unwrap();
        assert_eq!(event.analysis, analysis);
        let passage = event.passage.as_ref().unwrap();
        assert_eq!(passage.verdict, verdict);
        let Some(PassCoefficients::Scalar { roots: found, .. }) = &passage.coefficients else {
            panic!("{passage:?}");
        };
        assert_eq!(found.len(), roots);
        // d'' of the trajectory itself: q̇ᵀ Θ q̇ with Θ from the analysis.
        let theta = &analysis.singular.as_ref().unwrap().theta[0];
        let dddot = event.qdot.dot(&(theta * &event.qdot));
        assert!((passage.trajectory_dddot.unwrap() - dddot).abs() < 1e-15);
        assert_eq!(report.passes(), verdict == Verdict::Feasible);
    }
}

#[test]
fn times_place_the_crossing() {
    let ur5 = catalog::ur5();
    let q = [with(&[(2, -0.25)]), with(&[(2, 0.35)])];
    let report = ur5
        .check_trajectory(&q, Some(&[1.0, 5.0]), &TrajectoryOptions::default())
        .unwrap();
    let event = report.crossings().next().unwrap();
    assert!((event.time - (1.0 + 4.0 * 0.25 / 0.6)).abs() < 1e-12);
    assert!((event.qdot[2] - 0.6 / 4.0).abs() < 1e-15);
}

#[test]
fn a_near_approach_between_samples_is_found_and_does_not_fail() {
    let ur5 = catalog::ur5();
    // θ₃ = 0.3 → 0.004 → 0.3 in two samples... the dip is at the middle sample.
    let q = [with(&[(2, 0.3)]), with(&[(2, 0.004)]), with(&[(2, 0.3)])];
    let report = check(&ur5, &q);
    let seen: Vec<_> = report.events.iter().map(|e| (e.kind, e.index)).collect();
    assert_eq!(report.events.len(), 1, "{seen:?}");
    let event = &report.events[0];
    assert_eq!(event.kind, EventKind::NearApproach);
    assert!((event.index - 1.0).abs() < 1e-15);
    assert!(event.passage.is_none());
    assert!(report.passes());
}

#[test]
fn a_budget_too_small_leaves_the_segment_unresolved_and_fails() {
    let ur5 = catalog::ur5();
    let (a, b) = (with(&[(2, -0.3), (4, -0.6)]), with(&[(2, 0.5), (4, 0.2)]));
    let options = TrajectoryOptions {
        max_pieces: 2,
        ..TrajectoryOptions::default()
    };
    let report = ur5.check_trajectory(&[a, b], None, &options).unwrap();
    assert_eq!(report.unresolved.len(), 1);
    assert_eq!(report.unresolved[0].samples, (0, 1));
    assert!(!report.passes());
}

#[test]
fn bad_trajectories_are_typed_errors() {
    let ur5 = catalog::ur5();
    let options = TrajectoryOptions::default();
    let one = [base().to_vec()];
    assert!(matches!(
        ur5.check_trajectory(&one, None, &options),
        Err(Error::InvalidParameter { .. })
    ));
    let short = [base().to_vec(), vec![0.0; 5]];
    assert!(matches!(
        ur5.check_trajectory(&short, None, &options),
        Err(Error::Shape { .. })
    ));
    let mut nan = base().to_vec();
    nan[3] = f64::NAN;
    assert!(matches!(
        ur5.check_trajectory(&[base().to_vec(), nan], None, &options),
        Err(Error::NonFinite { index: 3, .. })
    ));
    let two = [base().to_vec(), base().to_vec()];
    assert!(matches!(
        ur5.check_trajectory(&two, Some(&[1.0, 1.0]), &options),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        ur5.check_trajectory(&two, Some(&[1.0]), &options),
        Err(Error::Shape { .. })
    ));
    for bad in [
        TrajectoryOptions {
            resolution: 0.0,
            ..TrajectoryOptions::default()
        },
        TrajectoryOptions {
            max_step: 1e-4,
            ..TrajectoryOptions::default()
        },
        TrajectoryOptions {
            max_pieces: 0,
            ..TrajectoryOptions::default()
        },
    ] {
        assert!(matches!(
            ur5.check_trajectory(&two, None, &bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
}
