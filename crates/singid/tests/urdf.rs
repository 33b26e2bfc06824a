//! The URDF loader: the UR5 and Panda files of `tests/data` (written by hand from the published
//! parameters) against the catalog's DH models, tip and base selection, and every error kind.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::{catalog, Error, Frame, JointKind, Limits, Robot};

const TOL: f64 = 1e-12;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(name)
}

fn ur5(base: Option<&str>, tip: Option<&str>) -> Result<Robot, Error> {
    Robot::from_urdf_file(data("ur5.urdf"), base, tip)
}

fn panda(base: Option<&str>, tip: Option<&str>) -> Result<Robot, Error> {
    Robot::from_urdf_file(data("panda.urdf"), base, tip)
}

/// 25 configurations, uniform in [-π, π] per joint.
fn configs(dof: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..25)
        .map(|_| (0..dof).map(|_| rng.random_range(-PI..PI)).collect())
        .collect()
}

fn rot_z(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
    )
}

fn rot_x(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle),
    )
}

/// `world_joint` of ur5.urdf: the table mount, xyz = (0.25, -0.4, 0.72), yaw 0.5.
fn ur5_mount() -> Isometry3<f64> {
    Isometry3::translation(0.25, -0.4, 0.72) * rot_z(0.5)
}

/// `base_link-base_link_inertia` of ur5.urdf: base_link_inertia (DH frame 0) is base_link turned
/// by π about z.
fn ur5_inertia() -> Isometry3<f64> {
    rot_z(PI)
}

fn max_abs(a: &nalgebra::Matrix4<f64>, b: &nalgebra::Matrix4<f64>) -> f64 {
    (a - b).abs().max()
}

/// Asserts `pre · reference.fk(q) == robot.fk(q)` and that the base-frame Jacobians agree once
/// the reference one is turned by `pre`'s rotation, at 25 random configurations.
fn assert_same_kinematics(robot: &Robot, reference: &Robot, pre: &Isometry3<f64>, seed: u64) {
    assert_eq!(robot.dof(), reference.dof());
    let r = pre.rotation.to_rotation_matrix().into_inner();
    for q in configs(robot.dof(), seed) {
        let pose = robot.fk(&q).unwrap().to_homogeneous();
        let expected = (pre * reference.fk(&q).unwrap()).to_homogeneous();
        let err = max_abs(&pose, &expected);
        assert!(err < TOL, "FK differs by {err:e} at q = {q:?}");

        let jac = robot.jacobian(&q, Frame::Base).unwrap();
        let jref = reference.jacobian(&q, Frame::Base).unwrap();
        let mut expected = Matrix6xX::zeros(jref.ncols());
        for j in 0..jref.ncols() {
            let v = r * jref.fixed_view::<3, 1>(0, j);
            let w = r * jref.fixed_view::<3, 1>(3, j);
            expected.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
            expected.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
        }
        let err = (jac - expected).abs().max();
        assert!(err < TOL, "Jacobian differs by {err:e} at q = {q:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// The published robots against the DH catalog.

#[test]
fn ur5_from_dh_frame_0_to_tool0_matches_the_catalog() {
    let robot = ur5(Some("base_link_inertia"), Some("tool0")).unwrap();
    assert_eq!(robot.name(), "ur5");
    let names: Vec<&str> = robot.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert!(robot.joints().iter().all(|j| j.kind == JointKind::Revolute));
    assert_eq!(*robot.base(), Isometry3::identity());
    assert_same_kinematics(&robot, &catalog::ur5(), &Isometry3::identity(), 1);
}

#[test]
fn panda_with_default_base_and_tip_matches_the_catalog() {
    let robot = panda(None, None).unwrap();
    let reference = catalog::panda();
    assert_eq!(robot.name(), "panda");
    assert_same_kinematics(&robot, &reference, &Isometry3::identity(), 2);
    for (joint, expected) in robot.joints().iter().zip(reference.joints()) {
        assert_eq!(joint.name, expected.name);
        assert_eq!(joint.limits, expected.limits, "{}", joint.name);
    }
    // panda_joint8 (fixed, 0.107 along z) is the flange.
    assert_eq!(*robot.flange(), Isometry3::translation(0.0, 0.0, 0.107));
}

#[test]
fn ur5_limits_are_read_from_the_file() {
    let robot = ur5(None, Some("tool0")).unwrap();
    let two_pi = 2.0 * PI;
    for joint in robot.joints() {
        let bound = if joint.name == "elbow_joint" { PI } else { two_pi };
        assert_eq!(
            joint.limits,
            Some(Limits::new(-bound, bound).unwrap()),
            "{}",
            joint.name
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Base selection.

#[test]
fn default_base_is_the_root_link_and_folds_the_fixed_joints_before_the_first_joint() {
    // world -> base_link (mount) -> base_link_inertia (π about z) -> shoulder_pan_joint.
    let robot = ur5(None, Some("tool0")).unwrap();
    assert_eq!(robot.dof(), 6);
    assert_eq!(*robot.base(), Isometry3::identity());
    assert_same_kinematics(&robot, &catalog::ur5(), &(ur5_mount() * ur5_inertia()), 3);
}

#[test]
fn a_base_link_other_than_the_root_gives_poses_in_that_link() {
    let robot = ur5(Some("base_link"), Some("tool0")).unwrap();
    assert_same_kinematics(&robot, &catalog::ur5(), &ur5_inertia(), 4);
}

#[test]
fn a_base_link_inside_the_chain_drops_the_joints_above_it() {
    // Poses relative to panda_link2; by hand, panda_link2 sits at Tz(0.333) Rz(q1) Rx(-π/2) Rz(q2)
    // in panda_link0.
    let robot = panda(Some("panda_link2"), None).unwrap();
    let names: Vec<&str> = robot.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    let reference = catalog::panda();
    for q in configs(7, 5) {
        let link2 = Isometry3::translation(0.0, 0.0, 0.333) * rot_z(q[0]) * rot_x(-FRAC_PI_2) * rot_z(q[1]);
        let pose = (link2 * robot.fk(&q[2..]).unwrap()).to_homogeneous();
        let expected = reference.fk(&q).unwrap().to_homogeneous();
        let err = max_abs(&pose, &expected);
        assert!(err < TOL, "FK differs by {err:e} at q = {q:?}");

        // Columns 3..7 of the full Jacobian are the sub-chain's, turned into panda_link0.
        let r = link2.rotation.to_rotation_matrix().into_inner();
        let jac = robot.jacobian(&q[2..], Frame::Base).unwrap();
        let jref = reference.jacobian(&q, Frame::Base).unwrap();
        for j in 0..5 {
            let v = r * jac.fixed_view::<3, 1>(0, j);
            let w = r * jac.fixed_view::<3, 1>(3, j);
            let err = (v - jref.fixed_view::<3, 1>(0, j + 2))
                .abs()
                .max()
                .max((w - jref.fixed_view::<3, 1>(3, j + 2)).abs().max());
            assert!(err < TOL, "Jacobian column {j} differs by {err:e} at q = {q:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Tip selection.

#[test]
fn default_tip_is_the_only_leaf() {
    let default = panda(None, None).unwrap();
    let explicit = panda(Some("panda_link0"), Some("panda_link8")).unwrap();
    assert_eq!(default, explicit);
    // Below base_link_inertia the UR5's only leaf is tool0 (`base` hangs from base_link).
    let below = ur5(Some("base_link_inertia"), None).unwrap();
    assert_eq!(below, ur5(Some("base_link_inertia"), Some("tool0")).unwrap());
}

#[test]
fn several_leaves_make_the_tip_ambiguous() {
    let err = ur5(None, None).unwrap_err();
    assert_eq!(
        err,
        Error::AmbiguousTip {
            candidates: vec!["tool0".into(), "base".into()],
            omitted: 0
        }
    );
    let message = err.to_string();
    assert!(message.contains("(tool0, base)"), "{message}");
    assert!(!message.contains("more"), "{message}");
}

#[test]
fn an_explicit_tip_before_the_end_link_changes_only_the_end_frame() {
    // flange sits at tool0's origin; its axes in tool0 are (x, y, z) -> (z, x, y): the inverse
    // of the flange -> tool0 rotation Rz(π/2) Rx(π/2).
    let flange_in_tool0 = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, 1.0, 0.0, //
            0.0, 0.0, 1.0, //
            1.0, 0.0, 0.0,
        ))),
    );
    let tool0 = ur5(None, Some("tool0")).unwrap();
    let flange = ur5(None, Some("flange")).unwrap();
    assert_eq!(flange.joints(), tool0.joints());
    for q in configs(6, 6) {
        let pose = flange.fk(&q).unwrap().to_homogeneous();
        let expected = (tool0.fk(&q).unwrap() * flange_in_tool0).to_homogeneous();
        let err = max_abs(&pose, &expected);
        assert!(err < TOL, "FK differs by {err:e} at q = {q:?}");
        let err = (flange.jacobian(&q, Frame::Base).unwrap() - tool0.jacobian(&q, Frame::Base).unwrap())
            .abs()
            .max();
        assert!(err < TOL, "Jacobian differs by {err:e} at q = {q:?}");
    }
}

#[test]
fn a_tip_inside_the_chain_keeps_the_joints_up_to_it() {
    // wrist_2_link = DH frame 4 turned by q5 and moved by d5 = 0.09465 along that axis; the
    // catalog's joint frame 5 (after its motion) is DH frame 4 turned by q5.
    let robot = ur5(Some("base_link_inertia"), Some("wrist_2_link")).unwrap();
    assert_eq!(robot.dof(), 5);
    assert_eq!(robot.joints().last().unwrap().name, "wrist_2_joint");
    let reference = catalog::ur5();
    for q in configs(6, 7) {
        let pose = robot.fk(&q[..5]).unwrap().to_homogeneous();
        let frame5 = reference.chain_state(&q).unwrap().joint_frames[4];
        let expected = (frame5 * Isometry3::translation(0.0, 0.0, 0.09465)).to_homogeneous();
        let err = max_abs(&pose, &expected);
        assert!(err < TOL, "FK differs by {err:e} at q = {q:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Joint conversion, on a small chain computed by hand.

const HAND: &str = r#"<robot name="hand">
  <link name="ground"/><link name="post"/><link name="arm"/><link name="slider_mount"/>
  <link name="slider"/><link name="tip"/>
  <joint name="post_mount" type="fixed">
    <parent link="ground"/><child link="post"/><origin xyz="0 0 1" rpy="0.2 0 0"/>
  </joint>
  <joint name="swing" type="continuous">
    <parent link="post"/><child link="arm"/><origin xyz="0 0.3 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="arm_end" type="fixed">
    <parent link="arm"/><child link="slider_mount"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="slider_mount"/><child link="slider"/><origin xyz="0.2 0 0"/><axis xyz="0 2 0"/>
    <limit lower="-0.5" upper="0.25" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_mount" type="fixed">
    <parent link="slider"/><child link="tip"/><origin xyz="0 0 0.5"/>
  </joint>
</robot>"#;

#[test]
fn fixed_joints_fold_into_the_next_joint_or_the_flange() {
    let robot = Robot::from_urdf_str(HAND, None, None).unwrap();
    assert_eq!(robot.name(), "hand");
    let [swing, slide] = robot.joints() else {
        panic!("expected two joints, got {:?}", robot.joints());
    };
    assert_eq!(
        (swing.name.as_str(), swing.kind, swing.limits),
        ("swing", JointKind::Revolute, None)
    );
    assert_eq!(slide.kind, JointKind::Prismatic);
    assert_eq!(slide.limits, Some(Limits::new(-0.5, 0.25).unwrap()));
    // The axis "0 2 0" is normalised.
    assert!((slide.axis.into_inner() - Vector3::y()).norm() < 1e-15);
    // The joints' transforms in chain order, written out from the file.
    let expected = |theta: f64, s: f64| {
        Isometry3::translation(0.0, 0.0, 1.0)
            * rot_x(0.2)
            * Isometry3::translation(0.0, 0.3, 0.0)
            * rot_z(theta)
            * Isometry3::translation(1.0, 0.0, 0.0)
            * rot_z(FRAC_PI_2)
            * Isometry3::translation(0.2, s, 0.0)
            * Isometry3::translation(0.0, 0.0, 0.5)
    };
    for (theta, s) in [(0.0, 0.0), (0.7, 0.2), (-2.5, -0.4)] {
        let pose = robot.fk(&[theta, s]).unwrap();
        let err = max_abs(&pose.to_homogeneous(), &expected(theta, s).to_homogeneous());
        assert!(err < 1e-15, "FK differs by {err:e} at ({theta}, {s})");
    }
    // At θ = 0, s = 0 the tip is at (1 - 0, 0.3 + 0.2, 0.5) turned by Rx(0.2), plus (0, 0, 1).
    let (sin, cos) = 0.2_f64.sin_cos();
    let tip = robot.fk(&[0.0, 0.0]).unwrap().translation.vector;
    assert!((tip - Vector3::new(1.0, 0.5 * cos - 0.5 * sin, 1.0 + 0.5 * sin + 0.5 * cos)).norm() < 1e-15);
    assert!((robot.flange().translation.vector - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
}

/// A URDF with one revolute joint whose `<limit>` is `limit` (empty: none).
fn one_joint(robot_attrs: &str, limit: &str) -> String {
    format!(
        r#"<robot name="t" {robot_attrs}><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{limit}</joint>
        </robot>"#
    )
}

#[test]
fn missing_or_infinite_limits_mean_unlimited() {
    let robot = Robot::from_urdf_str(&one_joint("", ""), None, None).unwrap();
    assert_eq!(robot.joints()[0].limits, None);
    // URDF 1.2: omitted bounds are infinite.
    let robot = Robot::from_urdf_str(
        &one_joint(r#"version="1.2""#, r#"<limit effort="1" velocity="1"/>"#),
        None,
        None,
    )
    .unwrap();
    assert_eq!(robot.joints()[0].limits, None);
}

#[test]
fn inverted_limits_are_rejected_naming_the_joint() {
    let text = one_joint("", r#"<limit lower="1" upper="-1" effort="1" velocity="1"/>"#);
    let err = Robot::from_urdf_str(&text, None, None).unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err:?}");
    assert!(err.to_string().contains("'j'"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Errors, each naming the culprit.

fn link(name: &str) -> String {
    format!(r#"<link name="{name}"/>"#)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!(r#"<robot name="t">{}</robot>"#, parts.concat())
}

fn load(text: &str) -> Error {
    Robot::from_urdf_str(text, None, None).unwrap_err()
}

fn assert_names(err: &Error, names: &[&str]) {
    let message = err.to_string();
    for name in names {
        assert!(
            message.contains(&format!("'{name}'")),
            "'{name}' missing from: {message}"
        );
    }
}

#[test]
fn malformed_xml_is_a_parse_error() {
    for text in [
        "",
        "not xml at all",
        r#"<robot name="t"><link name="a"></robot>"#,
        r#"<robot name="t"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 2"/></joint></robot>"#,
        r#"<robot name="t"><link name="a"/><link name="b"/><joint name="j" type="ball"><parent link="a"/><child link="b"/></joint></robot>"#,
    ] {
        let err = load(text);
        let Error::UrdfParse(message) = &err else {
            panic!("expected UrdfParse for {text:?}, got {err:?}");
        };
        assert!(!message.is_empty(), "{text:?}");
    }
    // urdf-rs's own message is passed on.
    let err = load(
        r#"<robot name="t"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 2"/></joint></robot>"#,
    );
    assert!(err.to_string().contains("Wrong vector element count"), "{err}");
    assert!(matches!(load(r#"<robot name="t"></robot>"#), Error::UrdfParse(_)));
}

#[test]
fn a_missing_file_is_its_own_error_naming_it() {
    let path = data("no_such_robot.urdf");
    let err = Robot::from_urdf_file(&path, None, None).unwrap_err();
    assert_eq!(err, Error::FileNotFound { path: path.clone() });
    assert_eq!(err.to_string(), format!("no such file: '{}'", path.display()));
}

#[test]
fn a_file_that_exists_but_cannot_be_read_is_a_parse_error() {
    // A directory exists, so it is not "not found"; reading it fails.
    let dir = data("");
    let err = Robot::from_urdf_file(&dir, None, None).unwrap_err();
    let Error::UrdfParse(message) = &err else {
        panic!("expected UrdfParse, got {err:?}");
    };
    assert!(
        message.starts_with(&format!("cannot read '{}'", dir.display())),
        "{message}"
    );
}

#[test]
fn floating_and_planar_joints_on_the_chain_are_unsupported() {
    for kind in ["floating", "planar", "spherical"] {
        let text = robot(&[
            link("a"),
            link("b"),
            link("c"),
            joint("j1", "revolute", "a", "b"),
            joint("loose", kind, "b", "c"),
        ]);
        let err = load(&text);
        match &err {
            Error::UnsupportedJoint { joint, kind: k } => {
                assert_eq!((joint.as_str(), k.as_str()), ("loose", kind));
            }
            other => panic!("expected UnsupportedJoint, got {other:?}"),
        }
        assert_names(&err, &["loose", kind]);
        // Off the chain it does not matter.
        let robot = Robot::from_urdf_str(&text, None, Some("b")).unwrap();
        assert_eq!(robot.dof(), 1);
    }
}

#[test]
fn mimic_joints_on_the_chain_are_rejected() {
    let text = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("leader", "revolute", "a", "b"),
        r#"<joint name="follower" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
           <mimic joint="leader" multiplier="2"/></joint>"#
            .to_owned(),
    ]);
    let err = load(&text);
    match &err {
        Error::MimicJoint { joint, mimicked } => {
            assert_eq!((joint.as_str(), mimicked.as_str()), ("follower", "leader"));
        }
        other => panic!("expected MimicJoint, got {other:?}"),
    }
    assert_names(&err, &["follower", "leader"]);
    assert_eq!(Robot::from_urdf_str(&text, None, Some("b")).unwrap().dof(), 1);
}

/// The names of the `<link name="...">` elements of a URDF file, in file order, read with a
/// plain text scan (not with the loader under test).
fn link_names_in(path: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.split("<link name=\"")
        .skip(1)
        .map(|rest| rest[..rest.find('"').unwrap()].to_owned())
        .collect()
}

#[test]
fn unknown_base_or_tip_links_are_named_with_the_links_to_choose_from() {
    let links = link_names_in(&data("ur5.urdf"));
    assert_eq!(links.len(), 12);
    assert_eq!((links[0].as_str(), links[11].as_str()), ("world", "base"));
    // The first MAX_LISTED (10) of the 12 are listed, the others counted.
    let listed = links[..singid::error::MAX_LISTED].to_vec();
    for (base, tip, unknown) in [
        (Some("pedestal"), Some("tool0"), "pedestal"),
        (None, Some("gripper"), "gripper"),
    ] {
        let err = ur5(base, tip).unwrap_err();
        assert_eq!(
            err,
            Error::UnknownLink {
                link: unknown.into(),
                candidates: listed.clone(),
                omitted: 2
            }
        );
        assert_eq!(
            err.to_string(),
            format!(
                "link '{unknown}' is not in the URDF; its links are {}, and 2 more",
                listed.join(", ")
            )
        );
    }
}

#[test]
fn a_tip_that_is_not_below_the_base_has_no_path() {
    // Upwards, and across to a sibling branch.
    for (base, tip) in [
        ("tool0", "base_link"),
        ("flange", "base"),
        ("shoulder_link", "base"),
    ] {
        let err = ur5(Some(base), Some(tip)).unwrap_err();
        assert_eq!(
            err,
            Error::NoPath {
                base: base.into(),
                tip: tip.into()
            }
        );
        assert_names(&err, &[base, tip]);
    }
}

#[test]
fn cycles_are_not_trees() {
    // Every link has a parent: no root.
    let closed = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("ab", "revolute", "a", "b"),
        joint("bc", "revolute", "b", "c"),
        joint("ca", "revolute", "c", "a"),
    ]);
    let err = load(&closed);
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert!(err.to_string().contains("cycle"), "{err}");
    assert_names(&err, &["ab", "bc", "ca"]);
    // A cycle beside a proper tree.
    let beside = robot(&[
        link("root"),
        link("arm"),
        link("x"),
        link("y"),
        joint("shoulder", "revolute", "root", "arm"),
        joint("xy", "revolute", "x", "y"),
        joint("yx", "revolute", "y", "x"),
    ]);
    let err = load(&beside);
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["xy", "yx"]);
    // A joint from a link to itself.
    let err = load(&robot(&[link("a"), joint("self", "revolute", "a", "a")]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["self", "a"]);
}

#[test]
fn a_link_with_two_parents_is_not_a_tree() {
    let err = load(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("ab", "revolute", "a", "b"),
        joint("ac", "revolute", "a", "c"),
        joint("bc", "revolute", "b", "c"),
    ]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["c", "ac", "bc"]);
}

#[test]
fn duplicate_names_are_not_a_tree() {
    let err = load(&robot(&[
        link("a"),
        link("b"),
        link("a"),
        joint("ab", "revolute", "a", "b"),
    ]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["a"]);
    let err = load(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j", "revolute", "a", "b"),
        joint("j", "revolute", "b", "c"),
    ]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["j"]);
}

#[test]
fn a_joint_to_an_undefined_link_is_not_a_tree() {
    let err = load(&robot(&[link("a"), joint("j", "revolute", "a", "ghost")]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["j", "ghost"]);
    let err = load(&robot(&[link("b"), joint("j", "revolute", "phantom", "b")]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["j", "phantom"]);
}

#[test]
fn several_roots_are_not_a_tree() {
    let err = load(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        link("d"),
        joint("ab", "revolute", "a", "b"),
        joint("cd", "revolute", "c", "d"),
    ]));
    assert!(matches!(err, Error::NotATree(_)), "{err:?}");
    assert_names(&err, &["a", "c"]);
}

#[test]
fn a_chain_without_movable_joints_is_rejected() {
    let text = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("ab", "fixed", "a", "b"),
        joint("bc", "fixed", "b", "c"),
    ]);
    let err = load(&text);
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err:?}");
    assert_names(&err, &["a", "c"]);
    // base = tip.
    let err = ur5(Some("tool0"), Some("tool0")).unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err:?}");
}

#[test]
fn a_zero_axis_is_rejected_naming_the_joint() {
    let text = robot(&[
        link("a"),
        link("b"),
        r#"<joint name="limp" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>"#
            .to_owned(),
    ]);
    let err = load(&text);
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err:?}");
    assert_names(&err, &["limp"]);
}

#[test]
fn non_finite_numbers_are_rejected_naming_the_joint() {
    let text = robot(&[
        link("a"),
        link("b"),
        link("c"),
        r#"<joint name="bad_mount" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 nan 0"/></joint>"#
            .to_owned(),
        joint("j", "revolute", "b", "c"),
    ]);
    let err = load(&text);
    assert!(matches!(err, Error::NonFinite { .. }), "{err:?}");
    assert_names(&err, &["bad_mount"]);
    let text = robot(&[
        link("a"),
        link("b"),
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 inf 1"/></joint>"#
            .to_owned(),
    ]);
    let err = load(&text);
    assert!(matches!(err, Error::NonFinite { .. }), "{err:?}");
    assert_names(&err, &["j"]);
}

#[test]
fn deep_nesting_is_rejected_before_it_can_overflow_the_stack() {
    // Unguarded, urdf-rs overflows a 2 MiB test thread's stack at about 2000 levels.
    let deep = format!(
        r#"<robot name="t"><link name="a">{}{}</link></robot>"#,
        "<x>".repeat(10_000),
        "</x>".repeat(10_000)
    );
    let err = load(&deep);
    assert!(matches!(err, Error::UrdfParse(_)), "{err:?}");
    assert!(err.to_string().contains("nest"), "{err}");
    // The deepest accepted input parses on a thread with a small (256 KiB) stack.
    let depth = singid::urdf::MAX_XML_DEPTH;
    let deepest = format!(
        r#"<robot name="t"><link name="a"/><link name="b"/>{}{}{}</robot>"#,
        joint("j", "revolute", "a", "b"),
        "<x>".repeat(depth - 1),
        "</x>".repeat(depth - 1)
    );
    let robot = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || Robot::from_urdf_str(&deepest, None, None))
        .unwrap()
        .join()
        .unwrap();
    assert_eq!(robot.unwrap().dof(), 1);
}

#[test]
fn no_input_panics() {
    // Every 13th prefix of a real file, and 600 random mutations of it.
    let text = std::fs::read_to_string(data("ur5.urdf")).unwrap();
    for end in (0..text.len()).filter(|&i| text.is_char_boundary(i)).step_by(13) {
        let _ = Robot::from_urdf_str(&text[..end], None, None);
    }
    let mut rng = StdRng::seed_from_u64(8);
    let bytes = text.as_bytes();
    let alphabet = b"<>/=\"' abz019.-&;!?[]";
    for _ in 0..600 {
        let mut mutated = bytes.to_vec();
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..mutated.len());
            mutated[i] = alphabet[rng.random_range(0..alphabet.len())];
        }
        if let Ok(s) = String::from_utf8(mutated) {
            let _ = Robot::from_urdf_str(&s, None, Some("tool0"));
        }
    }
}
