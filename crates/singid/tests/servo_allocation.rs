//! The servo's step allocates nothing on the heap once the servo is built, for chains of up to
//! 7 joints, outside the singular band and in a corank-1 band: a counting global allocator
//! (`stats_alloc`, which this test binary alone installs) sees no allocation over many
//! `Servo::step_into` calls tracking (with and without limits), escaping a fold toward `f`,
//! blocked toward `−f`, near-singular, turning next to a self-motion, and reconfiguring along
//! a self-motion, its first step (which reads κ and plans the walk) included, and leaving a cusp
//! of the cuspidal 3R arm, its first step (which starts the walk along the fibre) included.
//!
//! At corank 3 (the UR5 upright), every step allocates nothing either: the first, which searches
//! the reachable cone, a command the search leaves undecided, which searches every step, a
//! blocked command that a certificate decides, and one inside the cone, over 300 integrated
//! steps that leave the band and come back.
//!
//! What may still allocate (`Servo::step_into`'s documentation): a corank ≥ 2 search that looks
//! beside the zeros of the cone's quadratic map (fewer lost directions than null coordinates),
//! chains of more than 7 joints, and the rare configurations the stack step leaves to the full
//! SVD.
//!
//! Its own binary without the test harness (`harness = false`): the harness's main thread sets
//! up its wait for the test's result concurrently with the test, and those allocations were
//! counted whenever the counted steps began first. Here nothing else runs.

#[allow(dead_code)]
mod common;

use std::alloc::System;

use common::cusp::{cusp, cuspidal_arm};

use singid::servo::{Servo, ServoOptions};
use singid::{catalog, AnalysisOptions, Classification, Robot};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const DT: f64 = 0.002;

/// The statuses, in the order of `ServoStatus::name`'s documentation, counted without allocating.
const NAMES: [&str; 7] = [
    "tracking",
    "near_singular",
    "escaping",
    "reconfiguring",
    "turning",
    "blocked",
    "fallback",
];

/// Runs `steps` servo cycles from `q0` under `twist`, integrating `q ← q + q̇ dt`, and returns
/// the heap allocations counted over them (after `warm_up` uncounted steps) and how many steps
/// had each status of [`NAMES`].
fn allocations(
    robot: &Robot,
    options: ServoOptions,
    q0: &[f64],
    twist: &[f64],
    warm_up: usize,
    steps: usize,
) -> (usize, [usize; 7]) {
    let mut servo = Servo::new(robot, options).unwrap();
    let mut q = q0.to_vec();
    let mut qdot = vec![0.0; robot.dof()];
    let integrate = |q: &mut Vec<f64>, qdot: &[f64]| {
        for (qi, r) in q.iter_mut().zip(qdot) {
            *qi += r * DT;
        }
    };
    for _ in 0..warm_up {
        servo.step_into(&q, twist, DT, &mut qdot).unwrap();
        integrate(&mut q, &qdot);
    }
    let mut seen = [0; 7];
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        let (status, _, _) = servo.step_into(&q, twist, DT, &mut qdot).unwrap();
        let name = status.name();
        if let Some(k) = NAMES.iter().position(|&x| x == name) {
            seen[k] += 1;
        }
        integrate(&mut q, &qdot);
    }
    let change = region.change();
    (change.allocations + change.reallocations, seen)
}

fn count(seen: &[usize; 7], name: &str) -> usize {
    seen[NAMES.iter().position(|&x| x == name).unwrap()]
}

fn main() {
    regular_and_corank_one_steps_do_not_allocate();
    corank_three_steps_do_not_allocate();
    println!("servo_allocation: no heap allocation in the counted steps");
}

fn regular_and_corank_one_steps_do_not_allocate() {
    let twist = [0.01, -0.02, 0.03, 0.1, 0.0, -0.1];
    let limited = ServoOptions {
        max_joint_speed: Some(vec![2.0; 7]),
        max_joint_acceleration: Some(vec![20.0; 7]),
        ..ServoOptions::default()
    };
    let cases = [
        (catalog::ur5(), vec![0.3, -1.1, 0.9, 0.4, 1.1, 0.2]),
        (catalog::puma560(), vec![0.3, -0.5, 0.7, 0.4, 0.9, 0.2]),
        (catalog::panda(), vec![0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4]),
    ];
    for (robot, q) in &cases {
        for options in [ServoOptions::default(), trimmed_to(&limited, robot.dof())] {
            let (allocated, seen) = allocations(robot, options, q, &twist, 1, 200);
            assert_eq!(
                count(&seen, "tracking"),
                200,
                "{}: left the regular region",
                robot.name()
            );
            assert_eq!(
                allocated,
                0,
                "{}: {allocated} heap allocations in 200 steps",
                robot.name()
            );
        }
    }

    // The corank-1 band of the UR5: the stretched elbow (a fold) and the wrist (θ₅ = 0, a
    // self-motion), with and without limits.
    let ur5 = &cases[0].0;
    let elbow = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
    let wrist = [0.3, -1.0, 0.7, 0.4, 0.0, 0.2];
    let analyze = |q: &[f64]| ur5.analyze(q, &AnalysisOptions::default()).unwrap();
    let elbow_analysis = analyze(&elbow);
    let Classification::Fold {
        feasible_direction: f,
    } = &elbow_analysis.classification
    else {
        panic!("the stretched elbow is a fold");
    };
    let u = elbow_analysis.singular_directions.column(0).into_owned();
    // A command orthogonal to the lost direction: near-singular.
    let mut across = nalgebra::DVector::from_column_slice(&twist);
    across -= &u * u.dot(&across);
    let wrist_u = analyze(&wrist).singular_directions.column(0).into_owned();
    // The teleoperation line of `tests/servo.rs` from θ₅ = 0.02, in the band next to the wrist:
    // the lost direction is turned away from the command.
    let near_wrist = [0.3, -1.0, 0.7, 0.4, 0.02, 0.2];
    let line = ur5
        .jacobian(&[0.3, -1.0, 0.7, 0.4, 0.3, 0.2], singid::Frame::Base)
        .unwrap()
        .column(4)
        * -0.3;
    let line = nalgebra::DVector::from_column_slice(line.as_slice());
    for options in [ServoOptions::default(), trimmed_to(&limited, 6)] {
        for (what, q0, command, warm_up, status, at_least) in [
            ("toward f", &elbow, f * 0.05, 0, "escaping", 20),
            ("toward -f", &elbow, f * -0.05, 0, "blocked", 200),
            ("across u", &elbow, across.clone(), 0, "near_singular", 20),
            (
                "a line next to the wrist",
                &near_wrist,
                line.clone(),
                0,
                "turning",
                60,
            ),
            // The first step reads the cubic coefficient κ (zero: not a cusp) and plans the
            // reconfiguration (the walk along the self-motion); the rest follow it.
            (
                "along u at the wrist",
                &wrist,
                &wrist_u * 0.05,
                0,
                "reconfiguring",
                100,
            ),
        ] {
            let (allocated, seen) = allocations(ur5, options.clone(), q0, command.as_slice(), warm_up, 200);
            assert!(
                count(&seen, status) >= at_least,
                "{what}: only {} of 200 steps {status}: {seen:?}",
                count(&seen, status)
            );
            assert_eq!(
                allocated, 0,
                "{what}: {allocated} heap allocations in 200 steps {seen:?}"
            );
        }
    }

    // A cusp of the cuspidal 3R arm (THEORY.md §6), commanded along ±u: the first step reads κ
    // and starts the walk along the fibre; the rest follow it (escaping at third order, then
    // at second as A grows) and track once the band is left.
    let arm = cuspidal_arm();
    let q0 = cusp(&arm, -1.37175, -3.00083);
    let u = arm
        .analyze(&q0, &AnalysisOptions::default())
        .unwrap()
        .singular_directions
        .column(0)
        .into_owned();
    for side in [1.0, -1.0] {
        let command = &u * (0.05 * side);
        let (allocated, seen) = allocations(&arm, ServoOptions::default(), &q0, command.as_slice(), 0, 200);
        assert!(count(&seen, "escaping") >= 30, "side {side}: {seen:?}");
        assert_eq!(
            allocated, 0,
            "leaving a cusp, side {side}: {allocated} heap allocations in 200 steps {seen:?}"
        );
    }

    // The counter counts: a chain of 8 joints takes the full SVD, which allocates, so a zero
    // above is not the counter missing the servo's allocations.
    let planar = catalog::planar(&[0.3, 0.25, 0.2, 0.2, 0.15, 0.1, 0.1, 0.05]).unwrap();
    let (allocated, _) = allocations(
        &planar,
        ServoOptions::default(),
        &[0.3; 8],
        &[0.01, 0.0, 0.0],
        0,
        1,
    );
    assert!(allocated > 0, "{allocated} allocations on the general path");
}

/// The UR5 upright (corank 3) commanded along each lost direction, both signs, and along a
/// mix of them that the cone holds, 300 integrated steps from the first: no allocation, whether
/// the step searches the cone (the first step; a command the search leaves undecided), a
/// certificate decides it (blocked) or Gauss–Newton starts from the last step's null rate
/// (escaping). Between them the steps see every corank-3 status.
fn corank_three_steps_do_not_allocate() {
    let ur5 = &catalog::ur5();
    let upright = [
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
    ];
    let analysis = ur5.analyze(&upright, &AnalysisOptions::default()).unwrap();
    let u = &analysis.singular_directions;
    assert_eq!(u.ncols(), 3);
    let mut commands: Vec<_> = (0..3)
        .flat_map(|k| [u.column(k) * 0.05, u.column(k) * -0.05])
        .collect();
    commands.push((u.column(0) + u.column(1) + u.column(2)) * -0.03);
    let mut all = [0; 7];
    for (i, command) in commands.iter().enumerate() {
        let (allocated, seen) =
            allocations(ur5, ServoOptions::default(), &upright, command.as_slice(), 0, 300);
        assert_eq!(
            allocated, 0,
            "command {i}: {allocated} allocations in 300 steps {seen:?}"
        );
        for (a, s) in all.iter_mut().zip(seen) {
            *a += s;
        }
    }
    for status in ["blocked", "escaping", "fallback", "near_singular"] {
        assert!(count(&all, status) > 0, "no {status} step: {all:?}");
    }
}

/// `options` with per-joint limits cut to `n` joints.
fn trimmed_to(options: &ServoOptions, n: usize) -> ServoOptions {
    ServoOptions {
        max_joint_speed: options.max_joint_speed.as_ref().map(|v| v[..n].to_vec()),
        max_joint_acceleration: options.max_joint_acceleration.as_ref().map(|v| v[..n].to_vec()),
        ..options.clone()
    }
}
