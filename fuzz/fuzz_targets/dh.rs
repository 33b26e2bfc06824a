//! Arbitrary DH tables (kinds, a, α, d, θ with NaN, infinities and huge values, names, limits,
//! base and tool transforms), then FK, the chain state, the Jacobian and the Hessian in every
//! frame at an arbitrary configuration: errors for bad input, finite values otherwise.
#![no_main]

use arbitrary::Unstructured;
use libfuzzer_sys::fuzz_target;
use singid_fuzz::{check_error, check_kinematics, check_robot, configuration, dh_robot};

fn run(u: &mut Unstructured<'_>) -> arbitrary::Result<()> {
    let robot = match dh_robot(u)? {
        Ok(robot) => robot,
        Err(e) => {
            check_error(&e);
            return Ok(());
        }
    };
    check_robot(&robot);
    let q = configuration(u, robot.dof())?;
    if std::env::var_os("SINGID_FUZZ_SHOW").is_some() {
        eprintln!("{robot:?}\nq = {q:?}");
    }
    check_kinematics(&robot, &q);
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
