//! A DH or catalog robot, a configuration (often on a singular set: the generator favours
//! multiples of π/4), servo options, a twist and a time step: a few cycles of `Servo::step`
//! integrated, each checked against its contract (no panic; a finite rate within the speed
//! limits, a status with finite numbers and unit directions, or an error naming the problem).
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use singid_fuzz::{any_robot, configuration, exercise_servo, float, floats, length, servo_options};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let Some(robot) = any_robot(u)? else {
        return Ok(());
    };
    let options = servo_options(u, robot.dof())?;
    let q = configuration(u, robot.dof())?;
    let rows = options
        .task
        .as_ref()
        .unwrap_or(robot.task())
        .rows()
        .map_or(6, |r| r.len());
    let len = length(u, rows)?;
    let twist = floats(u, len)?;
    let dt = if u.arbitrary()? { 0.002 } else { float(u)? };
    let cycles = u.int_in_range(1_usize..=12)?;
    if std::env::var_os("SINGID_FUZZ_SHOW").is_some() {
        eprintln!("{robot:?}\n{options:?}\nq = {q:?}\ntwist = {twist:?}, dt = {dt}, cycles = {cycles}");
    }
    exercise_servo(&robot, &options, &q, &twist, dt, cycles);
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
