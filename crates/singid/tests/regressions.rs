//! Regression tests: each reproduces a bug found by fuzzing (`fuzz/`) or by the bad-input audit
//! (`tests/bad_input.rs`), with the input that showed it.

use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt::Write;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Vector3};
use singid::{
    catalog, AnalysisOptions, Classification, DhConvention, DhRow, Error, Feasibility, Frame, Joint,
    JointKind, Robot,
};

/// One configuration through `batch::classify`: its class, `σ_min`, corank, feasible
/// direction (one entry per task row) and `A_unit`, or the batch's error.
fn batch_one(
    robot: &Robot,
    q: &[f64],
    options: &AnalysisOptions,
) -> Result<(u8, f64, u8, Vec<f64>, f64), Error> {
    let m = options.task.as_ref().unwrap_or(robot.task()).rows()?.len();
    let mut out = singid::BatchResults::new(1, m);
    singid::batch::classify(robot, q, options, out.view())?;
    Ok((
        out.class[0],
        out.sigma_min[0],
        out.corank[0],
        out.feasible_direction,
        out.a_unit[0],
    ))
}

/// The position task with every relative tolerance at 0.1, as two fuzz inputs had them.
fn position_task_coarse_tolerances() -> AnalysisOptions {
    AnalysisOptions {
        task: Some(singid::Task::Position),
        tolerances: singid::Tolerances {
            rank_rtol: 0.1,
            near_singular_rtol: 0.1,
            zero_rtol: 0.1,
        },
        ..AnalysisOptions::default()
    }
}

/// The UR5 at its elbow singularity (θ₃ = 0): a fold.
const UR5_ELBOW: [f64; 6] = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2];

fn ur5_feasible_direction() -> Vec<f64> {
    match catalog::ur5()
        .analyze(&UR5_ELBOW, &AnalysisOptions::default())
        .unwrap()
        .classification
    {
        Classification::Fold { feasible_direction } => feasible_direction.iter().copied().collect(),
        other => panic!("the UR5 elbow is a fold, not {other}"),
    }
}

/// Finite lengths and joint values whose sums overflow: FK returned a tool position of `inf`
/// (and the Jacobian `inf − inf = NaN`) as if it were a pose.
#[test]
fn overflowing_kinematics_is_an_error() {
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
    for (robot, q) in [(&long, [0.0, 0.0]), (&sliding, [1e308, 1e308])] {
        let e = robot.fk(&q).unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }), "{e:?}");
        assert!(e.to_string().contains("tool position"), "{e}");
        assert!(e.to_string().contains("too large for f64"), "{e}");
        for frame in [Frame::Base, Frame::Tool, Frame::Spatial] {
            assert!(matches!(robot.jacobian(&q, frame), Err(Error::NonFinite { .. })));
            assert!(matches!(robot.hessian(&q, frame), Err(Error::NonFinite { .. })));
        }
    }
    // Large lengths that stay representable are fine.
    let big = Robot::from_dh(
        "big",
        DhConvention::Standard,
        &[
            DhRow::revolute(1e100, 0.0, 0.0, 0.0),
            DhRow::revolute(1e100, 0.0, 0.0, 0.0),
        ],
    )
    .unwrap();
    assert!(big
        .jacobian(&[0.3, 0.4], Frame::Base)
        .unwrap()
        .iter()
        .all(|x| x.is_finite()));
}

/// The escape direction was normalised by its norm, which overflows for entries near 1e200
/// (the direction became zero and the request was answered as "ordinary first-order motion")
/// and underflows for entries near 1e-200 (the request was rejected as the zero vector).
#[test]
fn escape_direction_of_any_scale() {
    let robot = catalog::ur5();
    let options = AnalysisOptions::default();
    let f = ur5_feasible_direction();
    let unit = robot.escape(&UR5_ELBOW, &f, 1.0, &options).unwrap();
    assert_eq!((unit.feasibility, unit.order), (Feasibility::Feasible, 2));
    for scale in [1e200, 1e-200, f64::MAX / 2.0, 1e-300] {
        let scaled: Vec<f64> = f.iter().map(|x| x * scale).collect();
        let escape = robot.escape(&UR5_ELBOW, &scaled, 1.0, &options).unwrap();
        assert_eq!(
            (escape.feasibility, escape.order),
            (unit.feasibility, unit.order),
            "scale {scale:e}"
        );
        assert!((&escape.qdot - &unit.qdot).amax() < 1e-9, "scale {scale:e}");
    }
}

/// A magnitude of 1e308 asked for a joint rate of `sqrt(1e308 / A)`, which overflows: the escape
/// came back with NaN rates.
#[test]
fn escape_magnitude_that_overflows() {
    let robot = catalog::ur5();
    let f = ur5_feasible_direction();
    let e = robot
        .escape(&UR5_ELBOW, &f, 1e308, &AnalysisOptions::default())
        .unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{e:?}");
    assert!(e.to_string().contains("magnitude"), "{e}");
    // Small and large magnitudes that stay representable still work.
    for magnitude in [1e-300, 1e100] {
        let escape = robot
            .escape(&UR5_ELBOW, &f, magnitude, &AnalysisOptions::default())
            .unwrap();
        assert!(escape.qdot.iter().chain(&escape.qddot).all(|x| x.is_finite()));
    }
}

/// Regular task rates of 1e200 made `C = Ẏᵀ Mᵀ Θ M Ẏ` overflow: the roots came back as NaN.
#[test]
fn feasible_acceleration_that_overflows() {
    let robot = catalog::ur5();
    let e = robot
        .feasible_acceleration(&UR5_ELBOW, &[1e200; 5], 0.0, &AnalysisOptions::default())
        .unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{e:?}");
    assert!(e.to_string().contains("ydot and dddot"), "{e}");
}

/// `Robot::new` checked joint names pairwise: 50 000 joints took ten seconds before the analysis
/// could even start, and nothing bounded the O(n³) analysis after it (a planar chain of 10 000
/// joints asks for an eigen-decomposition of order 10 000).
#[test]
fn long_chains_are_bounded() {
    let start = Instant::now();
    let joints: Vec<Joint> = (0..50_000)
        .map(|i| Joint {
            name: format!("j{i}"),
            kind: JointKind::Revolute,
            origin: Isometry3::translation(0.1, 0.0, 0.0),
            axis: Vector3::z_axis(),
            limits: None,
        })
        .collect();
    let e = Robot::new("long", joints, Isometry3::identity()).unwrap_err();
    assert!(
        e.to_string().contains("50000 joints are more than the 256"),
        "{e}"
    );
    assert!(start.elapsed() < Duration::from_secs(10), "{:?}", start.elapsed());
}

/// URDF errors listed every leaf, root or joint of a cycle: a 100 000-link file made a message
/// of a megabyte.
#[test]
fn urdf_messages_list_ten_names() {
    let mut text = String::from("<robot name='roots'>");
    for i in 0..500 {
        write!(text, "<link name='l{i}'/>").unwrap();
    }
    text.push_str("</robot>");
    let e = Robot::from_urdf_str(&text, None, None).unwrap_err();
    let message = e.to_string();
    assert!(message.contains("'l0', 'l1'"), "{message}");
    assert!(message.contains("and 490 more"), "{message}");
    assert!(message.len() < 300, "{message}");
}

/// Fuzzing (`analyze`): links of 1e154 m. The Hessian's squared norms overflowed, so the zero
/// tolerance became infinite and the fold at θ₂ = 0 (A = −4e153) was reported as degenerate;
/// from 1e155 m faer's SVD did not converge. Entries above `MAX_MAGNITUDE` are now refused by
/// name.
#[test]
fn lengths_whose_squares_overflow() {
    let planar = AnalysisOptions {
        task: Some(singid::Task::Rows(vec![0, 1])),
        ..AnalysisOptions::default()
    };
    for length in [1e154, 1e160, 1e300] {
        let robot = Robot::from_dh(
            "huge",
            DhConvention::Standard,
            &[
                DhRow::revolute(length, 0.0, 0.0, 0.0),
                DhRow::revolute(length, 0.0, 0.0, 0.0),
            ],
        )
        .unwrap();
        let e = robot.analyze(&[0.3, 0.0], &planar).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { .. }), "{e:?}");
        assert!(e.to_string().contains("invalid scale"), "{e}");
        // The batch refuses it the same way.
        let e = batch_one(&robot, &[0.3, 0.0], &planar).unwrap_err();
        assert!(e.to_string().contains("invalid scale"), "{e}");
    }
    // Under the bound the fold is found, with A_unit = −0.4 l as for unit links.
    let robot = Robot::from_dh(
        "large",
        DhConvention::Standard,
        &[
            DhRow::revolute(1e149, 0.0, 0.0, 0.0),
            DhRow::revolute(1e149, 0.0, 0.0, 0.0),
        ],
    )
    .unwrap();
    let analysis = robot.analyze(&[0.3, 0.0], &planar).unwrap();
    assert_eq!(analysis.classification.name(), "fold");
    let a = analysis.singular.unwrap().a_unit[0][(0, 0)];
    assert!((a / 1e149 + 0.4).abs() < 1e-12, "{a}");
}

/// Fuzzing (`analyze`): four prismatic joints, one of whose origins lies 1.8e308 m away. The tool
/// position overflows, so `analyze` refuses the configuration, but the batch loop (whose
/// prismatic Jacobian columns do not depend on positions) classified it as regular.
#[test]
fn batch_refuses_what_analyze_refuses() {
    let joint = |name: &str, z: f64| Joint {
        name: name.into(),
        kind: JointKind::Prismatic,
        origin: Isometry3::translation(0.0, 0.0, z),
        axis: Vector3::z_axis(),
        limits: None,
    };
    let robot = Robot::new(
        "far",
        vec![
            joint("j1", 0.0),
            joint("j2", 1.0),
            joint("j3", f64::MAX),
            joint("j4", f64::MAX),
        ],
        Isometry3::identity(),
    )
    .unwrap();
    let options = AnalysisOptions {
        task: Some(singid::Task::Position),
        ..AnalysisOptions::default()
    };
    let q = [0.0, -1.8, -6.0, 5.0];
    let e = robot.analyze(&q, &options).unwrap_err();
    assert!(e.to_string().contains("tool position"), "{e}");
    assert_eq!(batch_one(&robot, &q, &options).err(), Some(e));
}

/// Property tests: a prismatic-prismatic-revolute arm in modified DH with the position task. The
/// tool point lies on the last joint's axis, so that joint never moves it: J loses a column
/// everywhere and the Hessian vanishes. Its scale was rounding noise (1e-16), the zero tolerance
/// 1e-25, and every configuration came out as a fold whose feasible direction flipped from one
/// configuration to the next (and whose escape asked for joint rates of 1e8). It is a self-motion:
/// turning the last joint leaves the tool point where it is, and no reconfiguration along it turns
/// the lost direction, so `escape` stays undecided.
#[test]
fn a_joint_that_cannot_move_the_tool_is_a_self_motion() {
    let rows = [
        DhRow::prismatic(
            0.7536197625539661,
            2.867492437641426,
            -0.8865030393641812,
            1.0809349586284682,
        ),
        DhRow::prismatic(
            -0.856320338365159,
            0.8346682422332218,
            -0.15503816256776712,
            1.8373278326445905,
        ),
        DhRow::revolute(
            0.22138364145421274,
            -2.0357313095074683,
            0.7626622792282215,
            2.109447001743278,
        ),
    ];
    let robot = Robot::from_dh("ppr", DhConvention::Modified, &rows).unwrap();
    let options = AnalysisOptions {
        task: Some(singid::Task::Position),
        ..AnalysisOptions::default()
    };
    for q in [[2.46, 0.05, 0.42], [0.1, 0.2, 0.3], [-1.0, 0.5, 2.0]] {
        let analysis = robot.analyze(&q, &options).unwrap();
        assert_eq!(analysis.classification.name(), "self_motion", "{q:?}");
        let (class, ..) = batch_one(&robot, &q, &options).unwrap();
        assert_eq!(class, singid::ClassCode::SelfMotion as u8, "{q:?}");
        let u = analysis.singular_directions.column(0).into_owned();
        let escape = robot.escape(&q, u.as_slice(), 1.0, &options).unwrap();
        assert_eq!(escape.feasibility, Feasibility::Undecided, "{q:?}");
    }
}

/// Fuzzing (`analyze`): nine joints, a prismatic one driven to 1.2e132 m, so that one Jacobian
/// column is 1e127 and the others about 1. `A_unit` then has entries from 1e96 down to 1e-155,
/// and nalgebra's symmetric eigen-decomposition returned NaN eigenvalues, reported as the
/// eigenvalues of A. Entries under the rounding of the largest one are now zeroed first.
#[test]
fn eigenvalues_of_a_badly_scaled_a_are_finite() {
    let rotation = |[x, y, z, w]: [f64; 4]| {
        nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z))
    };
    let pose = |r: [f64; 4], [x, y, z]: [f64; 3]| {
        Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), rotation(r))
    };
    let a = [
        0.42073549240394825,
        0.22984884706593015,
        0.42073549240394825,
        0.7701511529340699,
    ];
    let ta = [0.5403023058681398, 0.8414709848078965, 1.0];
    let b = [
        6.123233995736766e-17,
        1.0,
        6.123233995736766e-17,
        3.749399456654644e-33,
    ];
    let tb = [-PI, 3.8473413874435795e-16, PI];
    let origins = [
        pose(
            [2.249766136050014e-235, 0.0, 0.0, 1.0],
            [-3.292236328125, 0.0, 0.0],
        ),
        pose(
            [
                0.4794255380049211,
                2.397127692022212e-5,
                4.387912807623567e-5,
                0.8775825607933946,
            ],
            [-1.4568159828646624e144, -1.4568159877207157e140, 2.25390625],
        ),
        pose(a, ta),
        pose(a, ta),
        pose(a, ta),
        pose(
            [
                -0.4660131958549549,
                -0.2545841691956239,
                -0.40624592042370605,
                -0.7436281693313678,
            ],
            ta,
        ),
        pose(b, tb),
        pose(b, tb),
        pose(b, tb),
    ];
    let joints = origins
        .iter()
        .enumerate()
        .map(|(i, &origin)| Joint {
            name: format!("j{i}"),
            kind: if i == 6 {
                JointKind::Revolute
            } else {
                JointKind::Prismatic
            },
            origin,
            axis: Vector3::z_axis(),
            limits: None,
        })
        .collect();
    let flange = pose([0.0, 0.0, 1.0, 6.123233995736766e-17], [0.0, 0.0, PI]);
    let robot = Robot::new("mixed", joints, flange).unwrap();
    let mut q = [1.07109375; 9];
    q[0] = 3.215811403589793;
    q[8] = 1.2135781052547603e132;
    let analysis = robot.analyze(&q, &AnalysisOptions::default()).unwrap();
    let terms = analysis.singular.unwrap();
    for eigenvalues in &terms.a_eigenvalues {
        assert!(eigenvalues.iter().all(|e| e.is_finite()), "{eigenvalues}");
    }
}

/// Fuzzing (`analyze`): task rows that vanish identically are rounding noise. A planar arm with
/// its base turned by 90° about x has horizontal axes, so ωz is zero whatever the joints do; its
/// computed row was 1e-16 and, the rank tolerance being relative to σ₁ = 4e-16 alone, the
/// configuration came out regular. The paper's arm at θ₂ = θ₃ = π/2 with the rows (ωx, vy) was
/// regular too. Tolerances now have a floor at the rounding level of the full Jacobian.
#[test]
fn rows_that_vanish_identically_are_singular() {
    let base = Isometry3::new(
        Vector3::zeros(),
        Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
    );
    let robot = catalog::by_name("planar2r", &[])
        .unwrap()
        .with_base(base)
        .unwrap();
    let omega_z = AnalysisOptions {
        task: Some(singid::Task::Rows(vec![5])),
        ..AnalysisOptions::default()
    };
    for q in [[0.3, 0.7], [-2.0, 1.0]] {
        let analysis = robot.analyze(&q, &omega_z).unwrap();
        assert_eq!((analysis.rank, analysis.corank), (0, 1), "{q:?}");
        assert!(analysis.classification.is_singular());
    }
    let paper = catalog::by_name("paper", &[]).unwrap();
    let rows = AnalysisOptions {
        task: Some(singid::Task::Rows(vec![3, 1])),
        ..AnalysisOptions::default()
    };
    let q = [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 1.192138671875];
    let analysis = paper.analyze(&q, &rows).unwrap();
    assert_eq!(analysis.corank, 2);
    assert_eq!(analysis.classification.name(), "higher_corank");
}

/// Fuzzing (`analyze`), after the previous fix: a joint origin 1.8e308 m up and a prismatic
/// joint at −1.8e308 m. The batch loop sums the positions in another order than
/// `Robot::chain_state`, where the two terms cancelled instead of overflowing; its tool position
/// was finite, so it classified a configuration that `analyze` refuses. It now bounds every
/// position along the chain.
#[test]
fn batch_refuses_what_analyze_refuses_when_huge_terms_cancel() {
    let rotation = |[x, y, z, w]: [f64; 4]| {
        nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z))
    };
    let pose = |r: [f64; 4], [x, y, z]: [f64; 3]| {
        Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), rotation(r))
    };
    let origins = [
        pose(
            [2.2497664023086957e-235, 0.0, 0.0, 1.0],
            [-3.292236328125, 0.0, 0.0],
        ),
        pose(
            [
                0.7466800869386142,
                0.6115240561917129,
                0.165840967817838,
                0.20249432056583958,
            ],
            [7.46061874842872e-271, 3.711525754308104e-270, 1.0498046875],
        ),
        pose(
            [
                0.00011277826296591883,
                4.671428606136298e-5,
                -0.38268342951387635,
                -0.9238795256278477,
            ],
            [-4.9625223466768755, -4.962522346676883, f64::MAX],
        ),
        pose(
            [
                1.2246467900230236e-16,
                -1.4949301710277223e-20,
                0.0001220703121968351,
                -0.9999999925494194,
            ],
            [-0.0002441406177240424, 5.960464418327168e-8, -0.000244140625],
        ),
    ];
    let joints = origins
        .iter()
        .enumerate()
        .map(|(i, &origin)| Joint {
            name: format!("j{i}"),
            kind: JointKind::Prismatic,
            origin,
            axis: Vector3::z_axis(),
            limits: None,
        })
        .collect();
    let flange = pose(
        [0.0, 0.0, -0.0001220703121968351, 0.9999999925494194],
        [0.0, 0.0, -0.000244140625],
    );
    let robot = Robot::new("far", joints, flange).unwrap();
    let options = position_task_coarse_tolerances();
    let q = [std::f64::consts::TAU, -f64::MAX, -7.01806640625, -0.000244140625];
    let e = robot.analyze(&q, &options).unwrap_err();
    assert!(e.to_string().contains("tool position"), "{e}");
    assert_eq!(batch_one(&robot, &q, &options).err(), Some(e));
}

/// Fuzzing (`analyze`): a planar 3R arm with a tilted base, stretched out (θ₃ ≈ 0) with
/// `σ_2/σ_1 ≈ 4e-3` and `zero_rtol = ε`. The batch loop finds `u` by inverse iteration on
/// `J Jᵀ`, good to an angle of `ε (σ_1/σ_2)² ≈ 2e-11`, so its `A` (−1.7e-13) was rounding of
/// that size and exceeded the zero tolerance (5.9e-14): the batch said fold where `analyze`
/// (A = 1.6e-14) said degenerate. Decisions inside the error band of `u` now go to `analyze`.
/// (`analyze` said degenerate because no step of the fibre's walk moved `θ₂ = −6.6e95`; walked
/// reduced, as [`huge_revolute_angles_are_walked_reduced`], the configuration is a self-motion,
/// the class of the same rotation written in `(−π, π]`.)
#[test]
fn batch_does_not_decide_inside_the_error_of_its_singular_direction() {
    let base = Isometry3::from_parts(
        nalgebra::Translation3::new(1.4129682316998051e-180, -0.0, 1e-9),
        nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
            0.955990608409838,
            -0.16147112670524744,
            -0.18291683795637237,
            -0.16294312585920298,
        )),
    );
    let robot = catalog::by_name("planar3r", &[])
        .unwrap()
        .with_base(base)
        .unwrap();
    let options = AnalysisOptions {
        task: Some(singid::Task::Position),
        tolerances: singid::Tolerances {
            zero_rtol: f64::EPSILON,
            ..singid::Tolerances::default()
        },
        ..AnalysisOptions::default()
    };
    for q in [
        [0.40185546875, -6.617371601432697e95, 2.220446049250313e-16],
        [0.401855476875, -6.617371601432697e95, 3.281250222044605e-9],
    ] {
        let analysis = robot.analyze(&q, &options).unwrap();
        let reduced = [q[0], q[1].sin().atan2(q[1].cos()), q[2]];
        let reference = robot.analyze(&reduced, &options).unwrap().classification;
        assert_eq!(reference.name(), "self_motion", "{reduced:?}");
        assert_eq!(analysis.classification.name(), reference.name(), "{q:?}");
        let (class, sigma, corank, ..) = batch_one(&robot, &q, &options).unwrap();
        assert_eq!(class, analysis.classification.code(), "{q:?}");
        assert_eq!(corank, 1, "{q:?}");
        assert!(
            (sigma - analysis.sigma_min()).abs() <= 1e-12 * analysis.svd.sigma[0],
            "{q:?}"
        );
    }
}

/// Fuzzing (`analyze`): a planar 2R arm, the task row `vx` only, at `q₁ = 8.9e-159`. The row's
/// entries are about 1e-158, their squares (the Gram matrix, its trace) underflow to
/// subnormals and `1/trace` overflowed: the batch returned `σ_min = ∞` where `analyze` has
/// 1.98e-158. Traces under `2^-970` now go to `analyze`.
#[test]
fn batch_leaves_underflowing_gram_matrices_to_analyze() {
    let robot = catalog::by_name("planar2r", &[]).unwrap();
    let options = AnalysisOptions {
        task: Some(singid::Task::Rows(vec![0])),
        tolerances: singid::Tolerances {
            rank_rtol: 1e-4,
            near_singular_rtol: 0.1,
            zero_rtol: 0.1,
        },
        ..AnalysisOptions::default()
    };
    for q in [[8.854494587473355e-159, -0.0], [1e-150, 0.0], [0.0, 1e-160]] {
        let analysis = robot.analyze(&q, &options).unwrap();
        let (class, sigma, corank, ..) = batch_one(&robot, &q, &options).unwrap();
        assert_eq!(class, analysis.classification.code(), "{q:?}");
        assert_eq!(corank, u8::try_from(analysis.corank).unwrap(), "{q:?}");
        assert!(
            (sigma - analysis.sigma_min()).abs() <= 1e-12 * analysis.svd.sigma[0],
            "{q:?}: batch sigma_min {sigma}, analyze {}",
            analysis.sigma_min()
        );
    }
}

/// Fuzzing (`urdf`): the Panda of `tests/data` with four joint origins edited (a twist off π/2
/// by 5e-8, an origin dropped, a twist of 1.0758, the flange moved by 1 m), at q = 0. On the
/// two-dimensional null space `A` has the eigenvalues −7.1e-9 and 0, with a zero tolerance of
/// 3.0e-9: the kernel direction is an eigenvector across a gap of 2.4 zero tolerances, and the
/// mixed term `c` along it (2.4e-9 in `analyze`) crossed the tolerance with the batch loop's
/// basis of the null space, so the batch said two-sided where `analyze` says degenerate.
/// Third-order decisions in null spaces of two or more dimensions now go to `analyze`.
#[test]
fn batch_leaves_third_order_decisions_in_wide_null_spaces_to_analyze() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/panda.urdf");
    let mut text = std::fs::read_to_string(path).unwrap();
    for (from, to) in [
        (
            r#"<origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>"#,
            r#"<origin xyz="0 -0.316 0" rpy="1.5707963782694696 0 0"/>"#,
        ),
        (r#"<origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>"#, ""),
        (
            r#"<origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>"#,
            r#"<origin xyz="0 0 0" rpy="1.0757963751223262 0 0"/>"#,
        ),
        (
            r#"<origin xyz="0 0 0.107" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 1 0.107" rpy="0 0 0"/>"#,
        ),
    ] {
        assert_eq!(text.matches(from).count(), 1, "{from}");
        text = text.replace(from, to);
    }
    let robot = Robot::from_urdf_str(&text, None, None).unwrap();
    let q = [0.0; 7];
    let options = AnalysisOptions::default();
    let analysis = robot.analyze(&q, &options).unwrap();
    assert_eq!(analysis.classification.name(), "degenerate");
    let (class, sigma, corank, ..) = batch_one(&robot, &q, &options).unwrap();
    assert_eq!(class, analysis.classification.code());
    assert_eq!(corank, 1);
    assert!((sigma - analysis.sigma_min()).abs() <= 1e-12 * analysis.svd.sigma[0]);
}

/// Fuzzing (`analyze`): a prismatic–prismatic–revolute chain whose tool point lies on the
/// revolute axis, 80 m out along it, with joint origins tens of metres from the base; position
/// task, every relative tolerance 0.1. Turning the revolute joint leaves the tool point where it
/// is, so the regular rows' fibre holds that circle: a self-motion. Its Jacobian column and
/// Hessian are zero, computed to the rounding of the positions (`ε · 80 m`), and `A_unit` came
/// out as 1.2e-14 at `q` and −3.1e-14 at `q + 1e-13`, against a floor `64 ε ‖J₆‖_F = 2.5e-14`
/// that knew nothing of the positions: `analyze` called the second a fold, the batch loop
/// (2.0e-15) a self-motion. The floor now scales with the chain's extent too.
#[test]
fn zero_columns_far_from_the_base_are_rounding_at_the_scale_of_the_positions() {
    let pose = |[x, y, z, w]: [f64; 4], [tx, ty, tz]: [f64; 3]| {
        Isometry3::from_parts(
            nalgebra::Translation3::new(tx, ty, tz),
            nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z)),
        )
    };
    let limits = Some(singid::Limits::new(-80.89601082993717, -80.89601082993717).unwrap());
    let joint = |name: &str, kind, origin, limits| Joint {
        name: name.into(),
        kind,
        origin,
        axis: Vector3::z_axis(),
        limits,
    };
    let turn = [
        0.35355339059327645,
        0.14644660940672893,
        0.35355339059327645,
        0.8535533905932711,
    ];
    let offset = [-57.20211782878852, -57.2021178287894, -80.89601082993717];
    let joints = vec![
        joint(
            "joint1",
            JointKind::Prismatic,
            pose(
                [-0.3826834323650933, 0.0, 0.0, -0.9238795325112853],
                [-80.89601082993717, 0.0, 0.0],
            ),
            limits,
        ),
        joint("joint2", JointKind::Prismatic, pose(turn, offset), limits),
        joint("joint3", JointKind::Revolute, pose(turn, offset), None),
    ];
    // The tool 80.9 m along joint 3's axis (local z).
    let flange = pose(
        [0.0, 0.0, -0.3826834323650933, -0.9238795325112853],
        [0.0, 0.0, -80.89601082993717],
    );
    let robot = Robot::new("far", joints, flange).unwrap();
    let options = position_task_coarse_tolerances();
    let rows = [
        [-4.042236328125, 5.91845703125, -0.13720703125],
        [-4.042236328125095, 5.918457031250058, -0.1372070312499164],
    ];
    for q in rows {
        // The premise, from the chain itself: the tool point is on joint 3's axis to rounding.
        let state = robot.chain_state(&q).unwrap();
        let arm = state.tool.translation.vector - state.origins[2];
        assert!(arm.norm() > 80.0);
        assert!(arm.cross(&state.axes[2]).norm() < 1e-12, "{arm}");
        let analysis = robot.analyze(&q, &options).unwrap();
        assert_eq!(analysis.classification.name(), "self_motion", "{q:?}");
        let (class, ..) = batch_one(&robot, &q, &options).unwrap();
        assert_eq!(class, analysis.classification.code(), "{q:?}");
    }
}

/// A fuzz input: the paper's robot with `θ₂ = 1e300` rad, where the floats are 1e284 apart,
/// so that no step of the fibre's walk moved `θ₂`. `analyze` called the wrist configuration
/// degenerate and the batch a self-motion. The walk now reduces revolute angles beyond eight
/// turns: both give the class of the same rotation written as an angle in `(−π, π]`.
#[test]
fn huge_revolute_angles_are_walked_reduced() {
    let robot = catalog::paper(catalog::PaperParams::default()).unwrap();
    let options = AnalysisOptions::default();
    let huge = 1e300_f64;
    let reduced = huge.sin().atan2(huge.cos());
    let at = |theta2: f64| {
        [
            7.654_785_156_25,
            theta2,
            std::f64::consts::TAU,
            3.274_414_062_5,
            -0.000_244_140_625,
            0.0,
        ]
    };
    let reference = robot.analyze(&at(reduced), &options).unwrap().classification;
    assert_eq!(reference.name(), "self_motion");
    for theta2 in [huge, reduced + 64.0 * PI, reduced - 1e6 * 2.0 * PI] {
        let q = at(theta2);
        let analysis = robot.analyze(&q, &options).unwrap();
        assert_eq!(
            analysis.classification.name(),
            reference.name(),
            "analyze, θ₂ = {theta2}"
        );
        let (class, ..) = batch_one(&robot, &q, &options).unwrap();
        assert_eq!(class, reference.code(), "batch, θ₂ = {theta2}");
    }
}

/// A twist of finite entries whose joint rate overflows (fuzz `servo`: an entry of −1e300 m/s on
/// a DH arm gave a rate of NaNs): the step is an error naming the rate, at regular, fold, wrist
/// and corank-3 configurations alike, while the same twist scaled into range gives a finite rate.
#[test]
fn servo_twist_whose_rate_overflows() {
    use singid::{Servo, ServoOptions};
    let robot = catalog::ur5();
    let h = FRAC_PI_2;
    for q in [
        [0.1, -1.0, 1.2, 0.3, 0.9, -0.4],
        [0.3, -1.0, 0.0, 0.4, 1.1, 0.2],
        [0.3, -1.0, 0.7, 0.4, 0.0, 0.2],
        [0.0, -h, 0.0, -h, 0.0, 0.0],
    ] {
        for scale in [1e300, 1e308, f64::MAX] {
            let twist = [0.3 * scale, -scale, 0.5 * scale, 0.2 * scale, -0.1 * scale, scale];
            let mut servo = Servo::new(&robot, ServoOptions::default()).unwrap();
            match servo.step(&q, &twist, 0.002) {
                Ok(step) => assert!(
                    step.qdot.iter().all(|x| x.is_finite()),
                    "{q:?} × {scale:e}: rate {}",
                    step.qdot
                ),
                Err(Error::NonFinite { what, value, .. }) => {
                    assert!(what.contains("joint rate"), "{what}");
                    assert!(!value.is_finite());
                }
                Err(e) => panic!("{q:?} × {scale:e}: {e}"),
            }
            let small: Vec<f64> = twist.iter().map(|x| x / scale).collect();
            let step = servo.step(&q, &small, 0.002).unwrap();
            assert!(step.qdot.iter().all(|x| x.is_finite()), "{q:?}: {}", step.qdot);
        }
    }
}
