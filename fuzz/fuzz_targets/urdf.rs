//! Arbitrary bytes as URDF text: `Robot::from_urdf_str` with the default base and tip, and with
//! base and tip links named in the text. Every robot it returns must pass the kinematics and
//! analysis checks; every error must name its problem.
#![no_main]

use libfuzzer_sys::fuzz_target;
use singid::Robot;
use singid_fuzz::{check_error, check_loaded_robot, link_names};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let names = link_names(text, 8);
    let mut picks: Vec<(Option<&str>, Option<&str>)> = vec![(None, None)];
    if let (Some(&first), Some(&last)) = (names.first(), names.last()) {
        picks.extend([
            (Some(first), None),
            (None, Some(last)),
            (Some(first), Some(last)),
            (Some(last), Some(first)),
        ]);
    }
    for (base, tip) in picks {
        match Robot::from_urdf_str(text, base, tip) {
            Ok(robot) => check_loaded_robot(&robot),
            Err(e) => check_error(&e),
        }
    }
});
