//! The servo's regular step allocates nothing on the heap once the servo is built: a counting
//! global allocator (`stats_alloc`, which this test binary alone installs) sees no allocation
//! over many `Servo::step_into` calls outside the singular band, with and without limits.
//!
//! One test in its own binary: no other test's thread allocates meanwhile.

use std::alloc::System;

use singid::servo::{Servo, ServoOptions, ServoStatus};
use singid::{catalog, Robot};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const DT: f64 = 0.002;

/// Runs `steps` servo cycles from `q0` under `twist`, integrating `q ← q + q̇ dt`, and returns
/// the heap allocations counted over them (after one warm-up step) and whether every step
/// tracked.
fn allocations(
    robot: &Robot,
    options: ServoOptions,
    q0: &[f64],
    twist: &[f64],
    steps: usize,
) -> (usize, bool) {
    let mut servo = Servo::new(robot, options).unwrap();
    let mut q = q0.to_vec();
    let mut qdot = vec![0.0; robot.dof()];
    servo.step_into(&q, twist, DT, &mut qdot).unwrap();
    let mut tracked = true;
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        let (status, _, _) = servo.step_into(&q, twist, DT, &mut qdot).unwrap();
        tracked &= status == ServoStatus::Tracking;
        for (qi, r) in q.iter_mut().zip(&qdot) {
            *qi += r * DT;
        }
    }
    let change = region.change();
    (change.allocations + change.reallocations, tracked)
}

#[test]
fn regular_steps_do_not_allocate() {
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
        let n = robot.dof();
        let trimmed = |o: &ServoOptions| ServoOptions {
            max_joint_speed: o.max_joint_speed.as_ref().map(|v| v[..n].to_vec()),
            max_joint_acceleration: o.max_joint_acceleration.as_ref().map(|v| v[..n].to_vec()),
            ..o.clone()
        };
        for options in [ServoOptions::default(), trimmed(&limited)] {
            let (count, tracked) = allocations(robot, options, q, &twist, 200);
            assert!(tracked, "{}: left the regular region", robot.name());
            assert_eq!(
                count,
                0,
                "{}: {count} heap allocations in 200 steps",
                robot.name()
            );
        }
    }
    // The counter counts: a singular step (the UR5's stretched elbow) does allocate, so a zero
    // above is not the counter missing the servo's allocations.
    let (count, tracked) = allocations(
        &cases[0].0,
        ServoOptions::default(),
        &[0.3, -1.0, 0.0, 0.4, 1.1, 0.2],
        &[0.0, 0.0, 0.05, 0.0, 0.0, 0.0],
        1,
    );
    assert!(!tracked && count > 0, "{count} allocations at the elbow");
}
