//! A DH or catalog robot, an arbitrary configuration, task rows, tolerances and forced
//! partition: `analyze`, `escape`, `feasible_acceleration` and `batch::classify` on a few rows,
//! each checked against its contract (no panic; finite numbers or an error; batch classes equal
//! to those of `analyze`).
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use singid_fuzz::{catalog_robot, check_error, configuration, dh_robot, exercise, options};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let robot = if u.arbitrary()? {
        catalog_robot(u)?
    } else {
        dh_robot(u)?
    };
    let robot = match robot {
        Ok(robot) => robot,
        Err(e) => {
            check_error(&e);
            return Ok(());
        }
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
