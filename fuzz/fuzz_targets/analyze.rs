//! A DH or catalog robot, an arbitrary configuration, task rows, tolerances and forced
//! partition: `analyze`, `escape`, `feasible_acceleration` and `batch::classify` on a few rows,
//! each checked against its contract (no panic; finite numbers or an error; batch classes equal
//! to those of `analyze`).
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use singid_fuzz::{any_robot, configuration, exercise, options};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let Some(robot) = any_robot(u)? else {
        return Ok(());
    };
    let options = options(u)?;
    let q = configuration(u, robot.dof())?;
    if std::env::var_os("SINGID_FUZZ_SHOW").is_some() {
        eprintln!("{robot:?}\n{options:?}\nq = {q:?}");
    }
    exercise(u, &robot, &q, &options)
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
