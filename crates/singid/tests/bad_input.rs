//! Bad input at every public entry point of the core: each test takes one kind of bad input,
//! feeds it to every function that reads it, and checks that the call returns the typed error
//! whose message names the problem. Nothing may panic, and no NaN or infinity may come back
//! unflagged: the one documented NaN is the batch `a_unit` of configurations where it does not
//! apply (regular, near-singular, corank ≥ 2).
//!
//! Each test prints how many cases it tried (`cargo test --test bad_input -- --nocapture`).

use std::f64::consts::PI;
use std::fmt::Write;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Quaternion, Unit, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::batch::{self, BatchResults};
use singid::model::MAX_JOINTS;
use singid::{
    catalog, AnalysisOptions, Classification, DhConvention, DhRow, Error, Frame, Joint, JointKind, Limits,
    PartitionChoice, Robot, Task, Tolerances,
};

/// Asserts that `$result` is an `Err` matching `$pattern` whose message contains every needle,
/// and counts the case in `$tried`.
macro_rules! rejects {
    ($tried:ident, $result:expr, $pattern:pat, $needles:expr) => {{
        $tried += 1;
        match $result {
            Ok(value) => panic!(
                "`{}` accepted bad input and returned {:?}",
                stringify!($result),
                value
            ),
            Err(e) => {
                assert!(
                    matches!(e, $pattern),
                    "`{}`: wrong kind of error: {e:?}",
                    stringify!($result)
                );
                let message = e.to_string();
                for needle in $needles {
                    assert!(
                        message.contains(needle),
                        "`{}`: message {message:?} does not name {needle:?}",
                        stringify!($result),
                    );
                }
            }
        }
    }};
}

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
const FRAMES: [Frame; 3] = [Frame::Base, Frame::Tool, Frame::Spatial];

/// The UR5 at its elbow singularity (θ₃ = 0): a fold.
const UR5_ELBOW: [f64; 6] = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];
/// The KUKA iiwa with its elbow stretched (θ₄ = 0): corank 1 with a two-dimensional null space.
const IIWA_ELBOW: [f64; 7] = [0.1, 0.3, -0.2, 0.0, 0.4, 1.2, 0.3];
/// The UR5 at a regular configuration.
const UR5_REGULAR: [f64; 6] = [0.1, -1.2, 1.3, 0.3, 0.9, -0.4];

/// Asserts that every `(call, result)` is an error of the kind `kind` accepts whose message
/// contains every needle, and counts them in `tried`.
fn all_reject(
    tried: &mut usize,
    results: Vec<(&str, Result<(), Error>)>,
    kind: fn(&Error) -> bool,
    needles: &[&str],
) {
    for (call, result) in results {
        *tried += 1;
        let e = match result {
            Ok(()) => panic!("{call} accepted bad input"),
            Err(e) => e,
        };
        assert!(kind(&e), "{call}: wrong kind of error: {e:?}");
        let message = e.to_string();
        for needle in needles {
            assert!(
                message.contains(needle),
                "{call}: message {message:?} does not name {needle:?}"
            );
        }
    }
}

fn invalid_parameter(e: &Error) -> bool {
    matches!(e, Error::InvalidParameter { .. })
}

fn report(kind: &str, tried: usize) {
    eprintln!("{kind}: {tried} cases");
}

fn catalog_robots() -> Vec<Robot> {
    catalog::NAMES
        .iter()
        .map(|name| catalog::by_name(name, &[]).unwrap())
        .collect()
}

fn default_rows(robot: &Robot) -> usize {
    robot.task().rows().unwrap().len()
}

#[test]
fn non_finite_configurations() {
    let mut tried = 0;
    let options = AnalysisOptions::default();
    for robot in catalog_robots() {
        let (n, m) = (robot.dof(), default_rows(&robot));
        for j in 0..n {
            for bad in NON_FINITE {
                let mut q = vec![0.1; n];
                q[j] = bad;
                let entry = format!("entry {j} is {bad}");
                let needles = ["q must be finite", entry.as_str()];
                rejects!(tried, robot.fk(&q), Error::NonFinite { .. }, needles);
                rejects!(tried, robot.chain_state(&q), Error::NonFinite { .. }, needles);
                for frame in FRAMES {
                    rejects!(tried, robot.jacobian(&q, frame), Error::NonFinite { .. }, needles);
                    rejects!(tried, robot.hessian(&q, frame), Error::NonFinite { .. }, needles);
                }
                rejects!(
                    tried,
                    robot.analyze(&q, &options),
                    Error::NonFinite { .. },
                    needles
                );
                rejects!(
                    tried,
                    robot.escape(&q, &vec![1.0; m], 1.0, &options),
                    Error::NonFinite { .. },
                    needles
                );
                rejects!(
                    tried,
                    robot.feasible_acceleration(&q, &vec![0.0; m - 1], 0.0, &options),
                    Error::NonFinite { .. },
                    needles
                );
                // The bad row second, so that the message must name it.
                let qs = [vec![0.1; n], q.clone()].concat();
                let mut out = BatchResults::new(2, m);
                let needles = ["configuration 1 (row of Q)", entry.as_str()];
                rejects!(
                    tried,
                    batch::classify(&robot, &qs, &options, out.view()),
                    Error::NonFinite { .. },
                    needles
                );
                rejects!(
                    tried,
                    batch::classify_parallel(&robot, &qs, &options, out.view(), Some(1)),
                    Error::NonFinite { .. },
                    needles
                );
            }
        }
    }
    report("non-finite configurations", tried);
}

fn table() -> Vec<DhRow> {
    vec![
        DhRow::revolute(0.1, 0.7, 0.3, 0.2),
        DhRow::prismatic(-0.2, -1.1, 0.05, 0.4),
        DhRow::revolute(0.4, 1.3, -0.1, -0.6),
    ]
}

/// A rigid transform whose translation entry `index` (0..3) or quaternion (index 3) is `bad`.
fn bad_isometry(index: usize, bad: f64) -> Isometry3<f64> {
    let mut t = Vector3::new(0.1, 0.2, 0.3);
    if index < 3 {
        t[index] = bad;
        Isometry3::from_parts(t.into(), UnitQuaternion::identity())
    } else {
        Isometry3::from_parts(
            t.into(),
            UnitQuaternion::new_unchecked(Quaternion::new(bad, 0.0, 0.0, 0.0)),
        )
    }
}

#[test]
fn non_finite_model_parameters() {
    let mut tried = 0;
    for convention in [DhConvention::Standard, DhConvention::Modified] {
        for row in 0..3 {
            for field in 0..4 {
                for bad in NON_FINITE {
                    let mut rows = table();
                    let r = &mut rows[row];
                    *[&mut r.a, &mut r.alpha, &mut r.d, &mut r.theta][field] = bad;
                    let row_name = format!("DH row {row}");
                    let entry = format!("entry {field} is {bad}");
                    rejects!(
                        tried,
                        Robot::from_dh("t", convention, &rows),
                        Error::NonFinite { .. },
                        [row_name.as_str(), entry.as_str()]
                    );
                }
            }
        }
    }
    // NaN limits (infinite bounds are allowed: an open side).
    for (lower, upper) in [(f64::NAN, 1.0), (-1.0, f64::NAN), (f64::NAN, f64::NAN)] {
        rejects!(
            tried,
            Limits::new(lower, upper),
            Error::NonFinite { .. },
            ["joint limits", "NaN"]
        );
        let rows = [DhRow::revolute(1.0, 0.0, 0.0, 0.0).limited(lower, upper)];
        rejects!(
            tried,
            Robot::from_dh("t", DhConvention::Standard, &rows),
            Error::NonFinite { .. },
            ["joint limits", "NaN"]
        );
    }
    assert!(Limits::new(f64::NEG_INFINITY, f64::INFINITY).is_ok());
    // Base, tool and flange transforms; joint origins and axes of `Robot::new`.
    let robot = catalog::ur5();
    for index in 0..4 {
        for bad in NON_FINITE {
            let iso = bad_isometry(index, bad);
            rejects!(
                tried,
                robot.clone().with_base(iso),
                Error::NonFinite { .. },
                ["base transform"]
            );
            rejects!(
                tried,
                robot.clone().with_tool(iso),
                Error::NonFinite { .. },
                ["tool transform"]
            );
            rejects!(
                tried,
                robot.clone().with_flange(iso),
                Error::NonFinite { .. },
                ["flange"]
            );
            let joint = |origin, axis| Joint {
                name: "j".into(),
                kind: JointKind::Revolute,
                origin,
                axis,
                limits: None,
            };
            rejects!(
                tried,
                Robot::new("r", vec![joint(iso, Vector3::z_axis())], Isometry3::identity()),
                Error::NonFinite { .. },
                ["origin of joint 'j'"]
            );
            rejects!(
                tried,
                Robot::new("r", vec![joint(Isometry3::identity(), Vector3::z_axis())], iso),
                Error::NonFinite { .. },
                ["flange"]
            );
            let mut axis = Vector3::new(0.0, 0.0, 1.0);
            axis[index % 3] = bad;
            rejects!(
                tried,
                Robot::new(
                    "r",
                    vec![joint(Isometry3::identity(), Unit::new_unchecked(axis))],
                    Isometry3::identity()
                ),
                Error::NonFinite { .. },
                ["axis of joint 'j'"]
            );
        }
    }
    // Catalog parameters.
    for bad in NON_FINITE {
        for param in ["a1", "a2", "d4"] {
            rejects!(
                tried,
                catalog::by_name("paper", &[(param, bad)]),
                Error::InvalidParameter { .. },
                [param, "not finite"]
            );
        }
        for (name, param) in [("planar2r", "l1"), ("planar2r", "l2"), ("planar3r", "l3")] {
            rejects!(
                tried,
                catalog::by_name(name, &[(param, bad)]),
                Error::InvalidParameter { .. },
                [param, "positive and finite"]
            );
        }
    }
    report("non-finite model parameters", tried);
}

fn tolerances(field: usize, value: f64) -> Tolerances {
    let mut t = Tolerances::default();
    *[&mut t.rank_rtol, &mut t.near_singular_rtol, &mut t.zero_rtol][field] = value;
    t
}

const TOLERANCE_NAMES: [&str; 3] = ["rank_rtol", "near_singular_rtol", "zero_rtol"];

/// Every entry point that reads analysis options, with `options`, on the UR5.
fn option_results(options: &AnalysisOptions) -> Vec<(&'static str, Result<(), Error>)> {
    let robot = catalog::ur5();
    let mut out = BatchResults::new(1, 6);
    vec![
        ("analyze", robot.analyze(&UR5_ELBOW, options).map(drop)),
        (
            "escape",
            robot.escape(&UR5_ELBOW, &[1.0; 6], 1.0, options).map(drop),
        ),
        (
            "feasible_acceleration",
            robot
                .feasible_acceleration(&UR5_ELBOW, &[0.0; 5], 0.0, options)
                .map(drop),
        ),
        (
            "classify",
            batch::classify(&robot, &UR5_ELBOW, options, out.view()).map(drop),
        ),
        (
            "classify_parallel",
            batch::classify_parallel(&robot, &UR5_ELBOW, options, out.view(), None).map(drop),
        ),
    ]
}

#[test]
fn non_finite_options_and_requests() {
    let mut tried = 0;
    for (field, name) in TOLERANCE_NAMES.iter().enumerate() {
        for bad in NON_FINITE {
            let options = AnalysisOptions {
                tolerances: tolerances(field, bad),
                ..AnalysisOptions::default()
            };
            let value = format!("{bad} is outside");
            all_reject(
                &mut tried,
                option_results(&options),
                invalid_parameter,
                &[name, &value],
            );
        }
    }
    let robot = catalog::ur5();
    let options = AnalysisOptions::default();
    for bad in NON_FINITE {
        for i in 0..6 {
            let mut direction = [1.0; 6];
            direction[i] = bad;
            let entry = format!("entry {i} is {bad}");
            rejects!(
                tried,
                robot.escape(&UR5_ELBOW, &direction, 1.0, &options),
                Error::NonFinite { .. },
                ["direction", entry.as_str()]
            );
        }
        rejects!(
            tried,
            robot.escape(&UR5_ELBOW, &[1.0; 6], bad, &options),
            Error::InvalidParameter { .. },
            ["magnitude", "positive and finite"]
        );
        for i in 0..5 {
            let mut ydot = [0.0; 5];
            ydot[i] = bad;
            let entry = format!("entry {i} is {bad}");
            rejects!(
                tried,
                robot.feasible_acceleration(&UR5_ELBOW, &ydot, 0.0, &options),
                Error::NonFinite { .. },
                ["ydot", entry.as_str()]
            );
        }
        rejects!(
            tried,
            robot.feasible_acceleration(&UR5_ELBOW, &[0.0; 5], bad, &options),
            Error::NonFinite { .. },
            ["dddot"]
        );
        let analysis = robot.analyze(&UR5_ELBOW, &options).unwrap();
        rejects!(
            tried,
            analysis.coefficients(&[bad, 0.0, 0.0, 0.0, 0.0]),
            Error::NonFinite { .. },
            ["ydot"]
        );
    }
    report("non-finite options and requests", tried);
}

#[test]
fn finite_values_that_overflow() {
    let mut tried = 0;
    let needles = ["too large for f64"];
    // Two links of 1e308 m, and a prismatic joint driven to 1e308 m.
    let long = Robot::from_dh(
        "long",
        DhConvention::Standard,
        &[
            DhRow::revolute(1e308, 0.0, 0.0, 0.0),
            DhRow::revolute(1e308, 0.0, 0.0, 0.0),
        ],
    )
    .unwrap();
    let sliding = Robot::from_dh(
        "sliding",
        DhConvention::Standard,
        &[
            DhRow::prismatic(0.0, 0.0, 0.0, 0.0),
            DhRow::prismatic(0.0, 0.0, 0.0, 0.0),
        ],
    )
    .unwrap();
    let planar = AnalysisOptions {
        task: Some(Task::Rows(vec![0, 1])),
        ..AnalysisOptions::default()
    };
    for (robot, q) in [
        (&long, [0.0, 0.0]),
        (&sliding, [1e308, 1e308]),
        (&sliding, [-1e308, -1e308]),
    ] {
        rejects!(tried, robot.fk(&q), Error::NonFinite { .. }, needles);
        rejects!(tried, robot.chain_state(&q), Error::NonFinite { .. }, needles);
        for frame in FRAMES {
            rejects!(tried, robot.jacobian(&q, frame), Error::NonFinite { .. }, needles);
            rejects!(tried, robot.hessian(&q, frame), Error::NonFinite { .. }, needles);
        }
        rejects!(
            tried,
            robot.analyze(&q, &planar),
            Error::NonFinite { .. },
            needles
        );
        let mut out = BatchResults::new(1, 2);
        rejects!(
            tried,
            batch::classify(robot, &q, &planar, out.view()),
            Error::NonFinite { .. },
            needles
        );
    }
    // Requests whose answer overflows.
    let robot = catalog::ur5();
    let options = AnalysisOptions::default();
    let Classification::Fold {
        feasible_direction: f,
    } = robot.analyze(&UR5_ELBOW, &options).unwrap().classification
    else {
        panic!("the UR5 elbow is a fold");
    };
    for magnitude in [1e308, f64::MAX] {
        rejects!(
            tried,
            robot.escape(&UR5_ELBOW, f.as_slice(), magnitude, &options),
            Error::InvalidParameter { .. },
            ["magnitude", "too large"]
        );
    }
    for (ydot, dddot) in [
        ([1e200; 5], 0.0),
        ([0.0; 5], f64::MAX),
        ([1e160, 0.0, 0.0, 0.0, 0.0], -1e300),
    ] {
        match robot.feasible_acceleration(&UR5_ELBOW, &ydot, dddot, &options) {
            // Large but representable answers are fine, as long as they are finite.
            Ok(roots) => {
                tried += 1;
                assert!(roots.roots.iter().all(|r| r.is_finite()), "{roots:?}");
            }
            result => rejects!(
                tried,
                result,
                Error::InvalidParameter { .. },
                ["ydot and dddot", "overflow"]
            ),
        }
    }
    report("finite values that overflow", tried);
}

#[test]
fn wrong_lengths() {
    let mut tried = 0;
    let options = AnalysisOptions::default();
    for robot in catalog_robots() {
        let (n, m) = (robot.dof(), default_rows(&robot));
        for len in [0, n - 1, n + 1, 2 * n] {
            let q = vec![0.1; len];
            let (expected, got) = (format!("expected ({n},)"), format!("shape ({len},)"));
            let needles = ["q has", expected.as_str(), got.as_str()];
            rejects!(tried, robot.fk(&q), Error::Shape { .. }, needles);
            rejects!(tried, robot.chain_state(&q), Error::Shape { .. }, needles);
            for frame in FRAMES {
                rejects!(tried, robot.jacobian(&q, frame), Error::Shape { .. }, needles);
                rejects!(tried, robot.hessian(&q, frame), Error::Shape { .. }, needles);
            }
            rejects!(tried, robot.analyze(&q, &options), Error::Shape { .. }, needles);
            rejects!(
                tried,
                robot.escape(&q, &vec![1.0; m], 1.0, &options),
                Error::Shape { .. },
                needles
            );
            rejects!(
                tried,
                robot.feasible_acceleration(&q, &vec![0.0; m - 1], 0.0, &options),
                Error::Shape { .. },
                needles
            );
            let limits = vec![None; len];
            rejects!(
                tried,
                robot.clone().with_limits(&limits),
                Error::Shape { .. },
                ["limits", expected.as_str()]
            );
        }
        // A flattened Q that is not a whole number of rows.
        let qs = vec![0.1; n + 1];
        let mut out = BatchResults::new(1, m);
        let needle = format!("not a multiple of {n}");
        rejects!(
            tried,
            batch::classify(&robot, &qs, &options, out.view()),
            Error::Shape { .. },
            ["Q", needle.as_str()]
        );
        rejects!(
            tried,
            batch::classify_parallel(&robot, &qs, &options, out.view(), None),
            Error::Shape { .. },
            ["Q", needle.as_str()]
        );
        // Outputs of the wrong length, one at a time.
        let qs = vec![0.1; 2 * n];
        for (output, wrong) in [
            ("class", 0),
            ("sigma_min", 1),
            ("corank", 2),
            ("feasible_direction", 3),
            ("a_unit", 4),
        ] {
            for delta in [0, 2] {
                let mut out = BatchResults::new(2, m);
                match wrong {
                    0 => out.class.resize(1 + delta, 0),
                    1 => out.sigma_min.resize(1 + delta, 0.0),
                    2 => out.corank.resize(1 + delta, 0),
                    3 => out.feasible_direction.resize(2 * m - 1 + delta, 0.0),
                    _ => out.a_unit.resize(1 + delta, 0.0),
                }
                let what = format!("output {output}");
                rejects!(
                    tried,
                    batch::classify(&robot, &qs, &options, out.view()),
                    Error::Shape { .. },
                    [what.as_str()]
                );
                rejects!(
                    tried,
                    batch::classify_parallel(&robot, &qs, &options, out.view(), Some(2)),
                    Error::Shape { .. },
                    [what.as_str()]
                );
            }
        }
    }
    // Request vectors of the wrong length at a singular configuration.
    let robot = catalog::ur5();
    for len in [0, 5, 7] {
        rejects!(
            tried,
            robot.escape(&UR5_ELBOW, &vec![1.0; len], 1.0, &options),
            Error::Shape { .. },
            ["direction", "expected (6,)"]
        );
    }
    for len in [0, 4, 6] {
        rejects!(
            tried,
            robot.feasible_acceleration(&UR5_ELBOW, &vec![0.0; len], 0.0, &options),
            Error::Shape { .. },
            ["ydot", "expected (5,)"]
        );
        let analysis = robot.analyze(&UR5_ELBOW, &options).unwrap();
        rejects!(
            tried,
            analysis.coefficients(&vec![0.0; len]),
            Error::Shape { .. },
            ["ydot"]
        );
    }
    report("wrong lengths", tried);
}

#[test]
fn empty_input() {
    let mut tried = 0;
    let options = AnalysisOptions::default();
    // Empty batches are fine and do nothing.
    for robot in catalog_robots() {
        let mut out = BatchResults::new(0, default_rows(&robot));
        tried += 4;
        let summary = batch::classify(&robot, &[], &options, out.view()).unwrap();
        assert_eq!((summary.configurations, summary.fallbacks), (0, 0));
        for threads in [None, Some(1), Some(2)] {
            let summary = batch::classify_parallel(&robot, &[], &options, out.view(), threads).unwrap();
            assert_eq!((summary.configurations, summary.fallbacks), (0, 0));
        }
        // An empty batch still checks its outputs.
        let mut out = BatchResults::new(0, 1);
        out.a_unit.push(0.0);
        rejects!(
            tried,
            batch::classify(&robot, &[], &options, out.view()),
            Error::Shape { .. },
            ["output a_unit"]
        );
    }
    rejects!(
        tried,
        Robot::from_dh("t", DhConvention::Standard, &[]),
        Error::InvalidParameter { .. },
        ["DH table", "no rows"]
    );
    rejects!(
        tried,
        Robot::new("t", Vec::new(), Isometry3::identity()),
        Error::InvalidParameter { .. },
        ["joints", "at least one joint"]
    );
    let empty_task = AnalysisOptions {
        task: Some(Task::Rows(Vec::new())),
        ..AnalysisOptions::default()
    };
    all_reject(
        &mut tried,
        option_results(&empty_task),
        invalid_parameter,
        &["task", "no rows"],
    );
    rejects!(
        tried,
        catalog::ur5().with_task(Task::Rows(Vec::new())),
        Error::InvalidParameter { .. },
        ["no rows"]
    );
    rejects!(
        tried,
        catalog::ur5().escape(&UR5_ELBOW, &[0.0; 6], 1.0, &options),
        Error::InvalidParameter { .. },
        ["direction", "zero vector"]
    );
    rejects!(
        tried,
        catalog::by_name("", &[]),
        Error::UnknownRobot { .. },
        ["''", "ur5"]
    );
    rejects!(
        tried,
        Task::parse(""),
        Error::InvalidParameter { .. },
        ["task", "''"]
    );
    rejects!(
        tried,
        Frame::parse(""),
        Error::InvalidParameter { .. },
        ["frame", "''"]
    );
    rejects!(
        tried,
        Robot::from_urdf_str("", None, None),
        Error::UrdfParse(_),
        ["malformed URDF"]
    );
    report("empty input", tried);
}

#[test]
fn tolerances_out_of_range() {
    let mut tried = 0;
    let d = Tolerances::default();
    let cases: [(usize, &[f64]); 3] = [
        (0, &[0.0, -0.0, -1e-4, 1.0, 1.5, 1e300, f64::MAX]),
        // Under rank_rtol, or at or above 1.
        (1, &[0.0, -1e-2, d.rank_rtol / 2.0, 1.0, 2.0]),
        (2, &[0.0, -0.0, -1e-9, 1.0, 10.0]),
    ];
    for (field, values) in cases {
        for &value in values {
            let options = AnalysisOptions {
                tolerances: tolerances(field, value),
                ..AnalysisOptions::default()
            };
            let shown = format!("invalid {}", TOLERANCE_NAMES[field]);
            let value = format!("{value} is outside");
            assert!(options.tolerances.validate().is_err());
            all_reject(
                &mut tried,
                option_results(&options),
                invalid_parameter,
                &[&shown, &value],
            );
        }
    }
    // Edges that are valid.
    for t in [
        Tolerances {
            rank_rtol: f64::MIN_POSITIVE,
            near_singular_rtol: f64::MIN_POSITIVE,
            zero_rtol: f64::MIN_POSITIVE,
        },
        Tolerances {
            rank_rtol: 0.999,
            near_singular_rtol: 0.999,
            zero_rtol: 0.999,
        },
    ] {
        let options = AnalysisOptions {
            tolerances: t,
            ..AnalysisOptions::default()
        };
        for (call, result) in option_results(&options) {
            tried += 1;
            assert!(
                matches!(
                    result,
                    Ok(()) | Err(Error::NotSingular { .. } | Error::InvalidParameter { .. })
                ),
                "{call}: {result:?}"
            );
            if let Err(Error::InvalidParameter { name, .. }) = &result {
                assert_eq!(name, "configuration", "{call}: {result:?}");
            }
        }
    }
    let robot = catalog::ur5();
    let mut out = BatchResults::new(1, 6);
    rejects!(
        tried,
        batch::classify_parallel(
            &robot,
            &UR5_ELBOW,
            &AnalysisOptions::default(),
            out.view(),
            Some(0)
        ),
        Error::InvalidParameter { .. },
        ["threads", "at least 1"]
    );
    report("tolerances out of range", tried);
}

#[test]
fn bad_tasks_partitions_and_names() {
    let mut tried = 0;
    for (rows, needle) in [
        (vec![6], "row 6 is outside 0..6"),
        (vec![0, 9], "row 9 is outside 0..6"),
        (vec![usize::MAX], "is outside 0..6"),
        (vec![0, 0], "row 0 is selected twice"),
        (vec![3, 4, 3], "row 3 is selected twice"),
    ] {
        let options = AnalysisOptions {
            task: Some(Task::Rows(rows.clone())),
            ..AnalysisOptions::default()
        };
        all_reject(
            &mut tried,
            option_results(&options),
            invalid_parameter,
            &["task", needle],
        );
        rejects!(
            tried,
            catalog::ur5().with_task(Task::Rows(rows)),
            Error::InvalidParameter { .. },
            [needle]
        );
    }
    // More task rows than joints: rank deficient everywhere.
    let planar = catalog::by_name("planar2r", &[]).unwrap();
    let full = AnalysisOptions {
        task: Some(Task::Full),
        ..AnalysisOptions::default()
    };
    rejects!(
        tried,
        planar.analyze(&[0.1, 0.2], &full),
        Error::InvalidParameter { .. },
        ["6 rows", "only 2 joints"]
    );
    let mut out = BatchResults::new(1, 6);
    rejects!(
        tried,
        batch::classify(&planar, &[0.1, 0.2], &full, out.view()),
        Error::InvalidParameter { .. },
        ["6 rows", "only 2 joints"]
    );
    for name in ["bogus", "fulll", "x"] {
        let shown = format!("'{name}'");
        rejects!(
            tried,
            Task::parse(name),
            Error::InvalidParameter { .. },
            ["task", shown.as_str()]
        );
        rejects!(
            tried,
            Frame::parse(name),
            Error::InvalidParameter { .. },
            ["frame", shown.as_str()]
        );
    }
    // Forced partitions at the UR5 elbow (n − r = 1) and at the iiwa's stretched elbow (n − r = 2).
    let robot = catalog::ur5();
    let forced = |secondary: Vec<usize>| AnalysisOptions {
        partition: PartitionChoice::Secondary(secondary),
        ..AnalysisOptions::default()
    };
    for (secondary, needle) in [
        (vec![6], "joint index 6 is out of range for 6 joints"),
        (vec![usize::MAX], "is out of range"),
        (vec![], "0 secondary joints given"),
        (vec![1, 2], "2 secondary joints given"),
    ] {
        all_reject(
            &mut tried,
            option_results(&forced(secondary)),
            invalid_parameter,
            &["partition", needle],
        );
    }
    // θ₁, θ₅ and θ₆ do not move the elbow fibre (zero components of N): K_p singular.
    for secondary in [0, 4, 5] {
        let singular_partition = |e: &Error| matches!(e, Error::SingularPartition { .. });
        all_reject(
            &mut tried,
            option_results(&forced(vec![secondary])),
            singular_partition,
            &["K_p singular"],
        );
    }
    let iiwa = catalog::iiwa14();
    for (secondary, needle) in [
        (vec![3, 3], "joint index 3 is given twice"),
        (vec![3], "1 secondary joints given"),
    ] {
        rejects!(
            tried,
            iiwa.analyze(&IIWA_ELBOW, &forced(secondary)),
            Error::InvalidParameter { .. },
            ["partition", needle]
        );
    }
    // Names.
    rejects!(
        tried,
        robot.joint_index("nope"),
        Error::UnknownJoint(_),
        ["'nope'"]
    );
    rejects!(
        tried,
        catalog::by_name("nope", &[]),
        Error::UnknownRobot { .. },
        ["'nope'", "ur5, ur10"]
    );
    rejects!(
        tried,
        catalog::by_name("ur5", &[("a2", 1.0)]),
        Error::InvalidParameter { .. },
        ["a2", "takes no parameters"]
    );
    rejects!(
        tried,
        catalog::by_name("paper", &[("l1", 1.0)]),
        Error::InvalidParameter { .. },
        ["l1", "takes a1, a2, d4"]
    );
    rejects!(
        tried,
        catalog::by_name("paper", &[("a2", 1.0), ("a2", 2.0)]),
        Error::InvalidParameter { .. },
        ["a2", "given twice"]
    );
    for value in [0.0, -0.5] {
        for param in ["a2", "d4"] {
            rejects!(
                tried,
                catalog::by_name("paper", &[(param, value)]),
                Error::InvalidParameter { .. },
                [param, "must be positive"]
            );
        }
        rejects!(
            tried,
            catalog::by_name("planar3r", &[("l2", value)]),
            Error::InvalidParameter { .. },
            ["l2", "positive"]
        );
    }
    let rows = [
        DhRow::revolute(1.0, 0.0, 0.0, 0.0).named("j"),
        DhRow::revolute(1.0, 0.0, 0.0, 0.0).named("j"),
    ];
    rejects!(
        tried,
        Robot::from_dh("t", DhConvention::Standard, &rows),
        Error::InvalidParameter { .. },
        ["joint names", "'j' appears twice"]
    );
    // An explicit name equal to a default one.
    let rows = [
        DhRow::revolute(1.0, 0.0, 0.0, 0.0).named("joint2"),
        DhRow::revolute(1.0, 0.0, 0.0, 0.0),
    ];
    rejects!(
        tried,
        Robot::from_dh("t", DhConvention::Standard, &rows),
        Error::InvalidParameter { .. },
        ["'joint2' appears twice"]
    );
    // Limits the wrong way round.
    rejects!(
        tried,
        Limits::new(1.0, -1.0),
        Error::InvalidParameter { .. },
        ["lower bound 1", "upper bound -1"]
    );
    let rows = [DhRow::revolute(1.0, 0.0, 0.0, 0.0).limited(2.0, 1.0)];
    rejects!(
        tried,
        Robot::from_dh("t", DhConvention::Standard, &rows),
        Error::InvalidParameter { .. },
        ["lower bound 2"]
    );
    report("bad tasks, partitions and names", tried);
}

#[test]
fn requests_at_the_wrong_configuration() {
    let mut tried = 0;
    let robot = catalog::ur5();
    let options = AnalysisOptions::default();
    for magnitude in [0.0, -0.0, -1.0, -f64::MIN_POSITIVE] {
        rejects!(
            tried,
            robot.escape(&UR5_ELBOW, &[1.0; 6], magnitude, &options),
            Error::InvalidParameter { .. },
            ["magnitude", "positive"]
        );
    }
    rejects!(
        tried,
        robot.escape(&UR5_REGULAR, &[1.0; 6], 1.0, &options),
        Error::NotSingular { .. },
        ["not singular", "sigma_min"]
    );
    rejects!(
        tried,
        robot.feasible_acceleration(&UR5_REGULAR, &[0.0; 5], 0.0, &options),
        Error::NotSingular { .. },
        ["not singular"]
    );
    let analysis = robot.analyze(&UR5_REGULAR, &options).unwrap();
    rejects!(
        tried,
        analysis.coefficients(&[0.0; 6]),
        Error::NotSingular { .. },
        ["not singular"]
    );
    rejects!(
        tried,
        singid::escape::escape_from(&robot, &analysis, &[1.0; 6], 1.0),
        Error::NotSingular { .. },
        ["not singular"]
    );
    // The scalar quadratic needs n = m: the iiwa (7 joints) with its elbow stretched.
    let iiwa = catalog::iiwa14();
    let a = iiwa.analyze(&IIWA_ELBOW, &options).unwrap();
    assert!(a.classification.is_singular(), "{}", a.classification);
    rejects!(
        tried,
        iiwa.feasible_acceleration(&IIWA_ELBOW, &[0.0; 5], 0.0, &options),
        Error::InvalidParameter { .. },
        ["corank 1 and n = m"]
    );
    report("requests at the wrong configuration", tried);
}

/// A serial chain of `n` revolute joints about parallel axes (planar), 0.1 m apart.
fn planar_chain(n: usize) -> Vec<DhRow> {
    (0..n).map(|_| DhRow::revolute(0.1, 0.0, 0.0, 0.0)).collect()
}

/// A URDF chain of `n` revolute joints.
fn urdf_chain(n: usize) -> String {
    let mut text = String::from("<robot name='chain'><link name='l0'/>");
    for i in 0..n {
        write!(
            text,
            "<link name='l{}'/><joint name='j{i}' type='revolute'><parent link='l{i}'/>\
             <child link='l{}'/><origin xyz='0.1 0 0'/><axis xyz='0 0 1'/></joint>",
            i + 1,
            i + 1
        )
        .unwrap();
    }
    text + "</robot>"
}

#[test]
fn huge_joint_counts() {
    let mut tried = 0;
    let needles = ["joints", "10000 joints", "more than the 256"];
    let start = Instant::now();
    rejects!(
        tried,
        Robot::from_dh("big", DhConvention::Standard, &planar_chain(10_000)),
        Error::InvalidParameter { .. },
        needles
    );
    let joints: Vec<Joint> = (0..10_000)
        .map(|i| Joint {
            name: format!("j{i}"),
            kind: JointKind::Revolute,
            origin: Isometry3::translation(0.1, 0.0, 0.0),
            axis: Vector3::z_axis(),
            limits: None,
        })
        .collect();
    rejects!(
        tried,
        Robot::new("big", joints, Isometry3::identity()),
        Error::InvalidParameter { .. },
        needles
    );
    rejects!(
        tried,
        Robot::from_urdf_str(&urdf_chain(2_000), None, None),
        Error::InvalidParameter { .. },
        ["2000 joints", "more than the 256"]
    );
    rejects!(
        tried,
        Robot::from_dh("big", DhConvention::Standard, &planar_chain(MAX_JOINTS + 1)),
        Error::InvalidParameter { .. },
        ["257 joints"]
    );
    let rejected_in = start.elapsed();
    assert!(
        rejected_in < Duration::from_secs(30),
        "rejecting took {rejected_in:?}"
    );

    // At the bound everything works and the cost stays bounded: a planar chain with the full
    // task has corank 3 everywhere, the worst case of the analysis (an (n − 3)-dimensional null
    // space and its eigenvalues).
    let robot = Robot::from_dh("max", DhConvention::Standard, &planar_chain(MAX_JOINTS)).unwrap();
    let q: Vec<f64> = (0..MAX_JOINTS).map(|i| 0.01 * i as f64).collect();
    let start = Instant::now();
    tried += 4;
    robot.fk(&q).unwrap();
    assert_eq!(robot.hessian(&q, Frame::Base).unwrap().len(), MAX_JOINTS);
    let analysis = robot.analyze(&q, &AnalysisOptions::default()).unwrap();
    assert_eq!(analysis.corank, 3);
    assert!(matches!(
        analysis.classification,
        Classification::HigherCorank { .. }
    ));
    let mut out = BatchResults::new(2, 6);
    let qs = [q.clone(), q].concat();
    let summary = batch::classify(&robot, &qs, &AnalysisOptions::default(), out.view()).unwrap();
    assert_eq!(summary.configurations, 2);
    let took = start.elapsed();
    eprintln!("{MAX_JOINTS} joints: FK, Hessian, analysis and a batch of 2 in {took:?}");
    assert!(took < Duration::from_secs(300), "{took:?}");
    report("huge joint counts", tried);
}

/// A minimal valid URDF around `body` (links `base`, `a`, `b`).
fn urdf(body: &str) -> String {
    format!("<robot name='r'>{body}</robot>")
}

const LINKS: &str = "<link name='base'/><link name='a'/><link name='b'/>";

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        "<joint name='{name}' type='{kind}'><parent link='{parent}'/><child link='{child}'/>{extra}</joint>"
    )
}

fn revolute(name: &str, parent: &str, child: &str) -> String {
    joint(name, "revolute", parent, child, "<axis xyz='0 0 1'/>")
}

#[test]
fn malformed_urdfs() {
    let mut tried = 0;
    let good = urdf(&format!(
        "{LINKS}{}{}",
        revolute("j1", "base", "a"),
        revolute("j2", "a", "b")
    ));
    assert_eq!(Robot::from_urdf_str(&good, None, None).unwrap().dof(), 2);
    let not_a_tree: [(String, &[&str]); 6] = [
        (
            urdf(&format!(
                "{LINKS}{}{}{}",
                revolute("j1", "base", "a"),
                revolute("j2", "a", "b"),
                revolute("j3", "b", "a")
            )),
            &["link 'a' is the child of two joints", "'j1'", "'j3'"],
        ),
        (
            urdf(&format!(
                "<link name='a'/><link name='b'/>{}{}",
                revolute("j1", "a", "b"),
                revolute("j2", "b", "a")
            )),
            &["form a cycle", "'j1'", "'j2'"],
        ),
        (
            urdf(&format!(
                "{LINKS}{}{}",
                revolute("j1", "base", "a"),
                revolute("j2", "a", "ghost")
            )),
            &["joint 'j2' has child link 'ghost', which is not defined"],
        ),
        (
            urdf(&format!(
                "{LINKS}{}{}",
                revolute("j1", "nowhere", "a"),
                revolute("j2", "a", "b")
            )),
            &["joint 'j1' has parent link 'nowhere', which is not defined"],
        ),
        (
            urdf(&format!("{LINKS}<link name='a'/>{}", revolute("j1", "base", "a"))),
            &["link 'a' is defined twice"],
        ),
        (
            urdf(&format!(
                "{LINKS}{}{}",
                revolute("j1", "base", "a"),
                revolute("j1", "a", "b")
            )),
            &["joint 'j1' is defined twice"],
        ),
    ];
    for (text, needles) in &not_a_tree {
        for (base, tip) in [(None, None), (Some("base"), Some("b"))] {
            tried += 1;
            let e = Robot::from_urdf_str(text, base, tip).unwrap_err();
            assert!(matches!(e, Error::NotATree(_)), "{e:?}");
            for needle in *needles {
                assert!(e.to_string().contains(needle), "{e} does not name {needle}");
            }
        }
    }
    let more: [(String, &[&str]); 3] = [
        (
            urdf(&format!("{LINKS}{}", revolute("j1", "a", "a"))),
            &["joint 'j1' connects link 'a' to itself"],
        ),
        (
            urdf(&format!("{LINKS}{}", revolute("j1", "base", "a"))),
            &["several root links", "'base'", "'b'"],
        ),
        (
            urdf(&format!(
                "{LINKS}<link name='c'/>{}{}",
                revolute("j1", "base", "a"),
                revolute("j2", "b", "c")
            )),
            &["several root links"],
        ),
    ];
    for (text, needles) in &more {
        tried += 1;
        let e = Robot::from_urdf_str(text, None, None).unwrap_err();
        assert!(matches!(e, Error::NotATree(_)), "{text}: {e:?}");
        for needle in *needles {
            assert!(e.to_string().contains(needle), "{e} does not name {needle}");
        }
    }
    // Links and paths.
    rejects!(
        tried,
        Robot::from_urdf_str(&good, Some("ghost"), None),
        Error::UnknownLink { .. },
        ["'ghost'"]
    );
    rejects!(
        tried,
        Robot::from_urdf_str(&good, None, Some("ghost")),
        Error::UnknownLink { .. },
        ["'ghost'"]
    );
    rejects!(
        tried,
        Robot::from_urdf_str(&good, Some("b"), Some("base")),
        Error::NoPath { .. },
        ["'b'", "'base'"]
    );
    let fork = urdf(&format!(
        "{LINKS}{}{}",
        revolute("j1", "base", "a"),
        revolute("j2", "base", "b")
    ));
    rejects!(
        tried,
        Robot::from_urdf_str(&fork, None, None),
        Error::AmbiguousTip { .. },
        ["a, b"]
    );
    rejects!(
        tried,
        Robot::from_urdf_str(&fork, Some("a"), Some("b")),
        Error::NoPath { .. },
        ["'a'", "'b'"]
    );
    // Joints on the chain.
    for kind in ["floating", "planar", "spherical"] {
        let text = urdf(&format!(
            "{LINKS}{}{}",
            revolute("j1", "base", "a"),
            joint("j2", kind, "a", "b", "")
        ));
        let shown = format!("type '{kind}'");
        rejects!(
            tried,
            Robot::from_urdf_str(&text, None, None),
            Error::UnsupportedJoint { .. },
            ["'j2'", shown.as_str()]
        );
    }
    let mimic = urdf(&format!(
        "{LINKS}{}{}",
        revolute("j1", "base", "a"),
        joint(
            "j2",
            "revolute",
            "a",
            "b",
            "<axis xyz='0 0 1'/><mimic joint='j1'/>"
        )
    ));
    rejects!(
        tried,
        Robot::from_urdf_str(&mimic, None, None),
        Error::MimicJoint { .. },
        ["'j2' mimics 'j1'"]
    );
    let with = |extra: &str| {
        urdf(&format!(
            "{LINKS}{}{}",
            revolute("j1", "base", "a"),
            joint("j2", "revolute", "a", "b", extra)
        ))
    };
    for (extra, needle) in [
        ("<axis xyz='0 0 0'/>", "zero vector"),
        ("<axis xyz='0 0 1e-300'/>", "zero vector"),
        (
            "<axis xyz='0 0 1'/><limit lower='1' upper='-1' effort='1' velocity='1'/>",
            "lower bound 1",
        ),
    ] {
        rejects!(
            tried,
            Robot::from_urdf_str(&with(extra), None, None),
            Error::InvalidParameter { .. },
            ["joint 'j2'", needle]
        );
    }
    for bad in ["nan", "inf", "-inf", "NaN"] {
        for (extra, what) in [
            (
                format!("<axis xyz='0 0 1'/><origin xyz='0 {bad} 0'/>"),
                "origin xyz of joint 'j2'",
            ),
            (
                format!("<axis xyz='0 0 1'/><origin rpy='{bad} 0 0'/>"),
                "origin rpy of joint 'j2'",
            ),
            (format!("<axis xyz='0 {bad} 1'/>"), "axis of joint 'j2'"),
        ] {
            rejects!(
                tried,
                Robot::from_urdf_str(&with(&extra), None, None),
                Error::NonFinite { .. },
                [what]
            );
        }
        if bad == "nan" || bad == "NaN" {
            let extra =
                format!("<axis xyz='0 0 1'/><limit lower='{bad}' upper='1' effort='1' velocity='1'/>");
            rejects!(
                tried,
                Robot::from_urdf_str(&with(&extra), None, None),
                Error::NonFinite { .. },
                ["limits of joint 'j2'"]
            );
        }
    }
    let fixed_only = urdf(&format!(
        "{LINKS}{}{}",
        joint("f1", "fixed", "base", "a", ""),
        joint("f2", "fixed", "a", "b", "")
    ));
    rejects!(
        tried,
        Robot::from_urdf_str(&fixed_only, None, None),
        Error::InvalidParameter { .. },
        ["URDF chain", "no revolute, continuous or prismatic joint"]
    );
    // Text that is not a URDF.
    let deep = format!("{}{}", "<a>".repeat(10_000), "</a>".repeat(10_000));
    for text in [
        "",
        "not xml at all",
        "<robot",
        "<robot name='r'>",
        "<robot name='r'></robot>",
        "<robot name='r'><link name='a'></robot>",
        "<robot name='r'><link/></robot>",
        "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/></joint></robot>",
        "<robot name='r'><joint name='j' type='hinge'><parent link='a'/><child link='b'/></joint></robot>",
        "<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/><origin xyz='1 2'/></joint></robot>",
        "\u{feff}<?xml version='1.0'?>",
        deep.as_str(),
    ] {
        rejects!(tried, Robot::from_urdf_str(text, None, None), Error::UrdfParse(_), ["malformed URDF"]);
    }
    rejects!(
        tried,
        Robot::from_urdf_file("/nonexistent/robot.urdf", None, None),
        Error::FileNotFound { .. },
        ["no such file: '/nonexistent/robot.urdf'"]
    );
    rejects!(
        tried,
        Robot::from_urdf_file(std::env::temp_dir(), None, None),
        Error::UrdfParse(_),
        ["cannot read '"]
    );
    report("malformed URDFs", tried);
}

#[test]
fn absurd_urdf_sizes() {
    let mut tried = 0;
    // urdf-rs reads about a megabyte a second (linear in the size): the files here stay under one.
    let n = 2_000;
    // Trees of 2 000 links: a star (ambiguous tip), loose links (several roots), a cycle. Their
    // messages list ten names and count the rest.
    let mut star = String::from("<robot name='star'><link name='root'/>");
    let mut roots = String::from("<robot name='roots'>");
    let mut cycle = String::from("<robot name='cycle'>");
    for i in 0..n {
        let link = format!("<link name='l{i}'/>");
        star += &link;
        star += &revolute(&format!("j{i}"), "root", &format!("l{i}"));
        roots += &link;
        cycle += &link;
        cycle += &revolute(&format!("j{i}"), &format!("l{i}"), &format!("l{}", (i + 1) % n));
    }
    let start = Instant::now();
    for (text, ok) in [
        (star + "</robot>", true),
        (roots + "</robot>", false),
        (cycle + "</robot>", false),
    ] {
        tried += 1;
        let e = Robot::from_urdf_str(&text, None, None).unwrap_err();
        let message = e.to_string();
        assert!(message.contains("and 1990 more"), "{message}");
        assert!(message.len() < 500, "a message of {} bytes", message.len());
        if ok {
            // The leaves l0 .. l1999, the first ten listed.
            let Error::AmbiguousTip { candidates, omitted } = &e else {
                panic!("expected AmbiguousTip, got {e:?}");
            };
            let first: Vec<String> = (0..10).map(|i| format!("l{i}")).collect();
            assert_eq!((candidates, *omitted), (&first, 1990));
            // An unknown tip lists the first ten links of 2 001 (root, l0 .. l8).
            tried += 1;
            let unknown = Robot::from_urdf_str(&text, None, Some("l2000")).unwrap_err();
            let Error::UnknownLink {
                link,
                candidates,
                omitted,
            } = &unknown
            else {
                panic!("expected UnknownLink, got {unknown:?}");
            };
            let first: Vec<String> = std::iter::once("root".to_owned())
                .chain((0..9).map(|i| format!("l{i}")))
                .collect();
            assert_eq!((link.as_str(), candidates, *omitted), ("l2000", &first, 1991));
            let message = unknown.to_string();
            assert!(message.ends_with("l8, and 1991 more"), "{message}");
            assert!(message.len() < 500, "a message of {} bytes", message.len());
            // With a tip, the star is a one-joint robot.
            tried += 1;
            assert_eq!(Robot::from_urdf_str(&text, None, Some("l1999")).unwrap().dof(), 1);
        } else {
            assert!(matches!(e, Error::NotATree(_)), "{e:?}");
        }
    }
    // A chain longer than a robot may be.
    rejects!(
        tried,
        Robot::from_urdf_str(&urdf_chain(n), None, None),
        Error::InvalidParameter { .. },
        ["2000 joints", "more than the 256"]
    );
    // A name of 64 KiB, and a number of 64 KiB.
    let long_name = "x".repeat(1 << 16);
    let text = urdf(&format!(
        "<link name='{long_name}'/><link name='a'/>{}",
        revolute("j", &long_name, "a")
    ));
    tried += 1;
    assert_eq!(
        Robot::from_urdf_str(&text, Some(&long_name), Some("a"))
            .unwrap()
            .dof(),
        1
    );
    let digits = format!("0.{}1", "0".repeat(1 << 16));
    let text = urdf(&format!(
        "<link name='b'/><link name='a'/>{}",
        joint(
            "j",
            "revolute",
            "b",
            "a",
            &format!("<axis xyz='0 0 1'/><origin xyz='{digits} 0 0'/>")
        )
    ));
    tried += 1;
    let robot = Robot::from_urdf_str(&text, None, None).unwrap();
    assert!(robot.joints()[0].origin.translation.x.abs() < 1e-300);
    let took = start.elapsed();
    assert!(took < Duration::from_secs(300), "{took:?}");
    report("absurd URDF sizes", tried);
}

/// A configuration uniform in [-π, π] per joint.
fn random_q(n: usize, rng: &mut StdRng) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-PI..PI)).collect()
}

#[test]
fn nan_only_where_documented() {
    let mut tried = 0;
    let mut rng = StdRng::seed_from_u64(7);
    let options = AnalysisOptions::default();
    for robot in catalog_robots() {
        let (n, m) = (robot.dof(), default_rows(&robot));
        // Random configurations and, to reach the singular classes, configurations with joints
        // set to 0 and ±π/2.
        let mut qs = Vec::new();
        for i in 0..96 {
            let mut q = random_q(n, &mut rng);
            if i % 2 == 1 {
                for qj in &mut q {
                    if rng.random_bool(0.5) {
                        *qj = [0.0, PI / 2.0, -PI / 2.0][rng.random_range(0..3)];
                    }
                }
            }
            qs.extend(q);
        }
        let count = qs.len() / n;
        let mut out = BatchResults::new(count, m);
        batch::classify(&robot, &qs, &options, out.view()).unwrap();
        for (i, q) in qs.chunks_exact(n).enumerate() {
            tried += 1;
            let class = out.class[i];
            assert!(
                out.sigma_min[i].is_finite(),
                "{}: sigma_min at {q:?}",
                robot.name()
            );
            assert!(out.feasible_direction[i * m..(i + 1) * m]
                .iter()
                .all(|f| f.is_finite()));
            // `a_unit` is NaN exactly where it does not apply.
            assert_eq!(
                out.a_unit[i].is_nan(),
                matches!(class, 0 | 1 | 5),
                "{}: class {class}",
                robot.name()
            );
            let a = robot.analyze(q, &options).unwrap();
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            assert!(finite(a.svd.sigma.as_slice()) && finite(a.jacobian.as_slice()));
            assert!(finite(&[a.rank_tolerance, a.near_singular_threshold]));
            if let Some(t) = &a.singular {
                assert!(t.a_unit.iter().all(|x| finite(x.as_slice())));
                assert!(t.a_eigenvalues.iter().all(|x| finite(x.as_slice())));
                assert!(finite(&[t.zero_tolerance]));
            }
            if a.classification.is_singular() {
                let f = a.singular_directions.column(0).into_owned();
                if let Ok(e) = robot.escape(q, f.as_slice(), 1.0, &options) {
                    assert!(
                        finite(e.qdot.as_slice()) && finite(e.qddot.as_slice()) && e.predicted.is_finite()
                    );
                }
            }
        }
    }
    report("NaN only where documented", tried);
}
