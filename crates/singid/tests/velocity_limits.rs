//! Joint speed limits from a URDF's `<limit velocity="…"/>`: read into the model
//! (`Robot::velocity_limits`) and taken by the servo as its default `max_joint_speed`.

use singid::servo::{Servo, ServoOptions, ServoStatus};
use singid::{Error, Robot, Task};

/// A planar arm: two revolute joints about z with unit links along x, a third continuous one at
/// the tool, whose `<limit>` elements carry the given velocity attributes (`None`: no `<limit>`).
fn planar(velocities: [Option<&str>; 3]) -> String {
    let limit = |v: Option<&str>, bounds: &str| {
        v.map_or(String::new(), |v| {
            format!(r#"<limit {bounds} effort="10" velocity="{v}"/>"#)
        })
    };
    format!(
        r#"<robot name="planar">
  <link name="base"/><link name="upper"/><link name="lower"/><link name="hand"/><link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>{}
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>{}
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="lower"/><child link="hand"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>{}
  </joint>
  <joint name="mount" type="fixed">
    <parent link="hand"/><child link="tool"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>"#,
        limit(velocities[0], r#"lower="-3" upper="3""#),
        limit(velocities[1], r#"lower="-3" upper="3""#),
        limit(velocities[2], ""),
    )
}

#[test]
fn urdf_velocities_are_read_per_joint() {
    let robot = Robot::from_urdf_str(&planar([Some("1.5"), Some("0"), Some("2")]), None, None).unwrap();
    // 0 is what exporters write for "not set": no limit.
    assert_eq!(robot.velocity_limits(), &[Some(1.5), None, Some(2.0)]);
    let robot = Robot::from_urdf_str(&planar([None, Some("0.25"), None]), None, None).unwrap();
    assert_eq!(robot.velocity_limits(), &[None, Some(0.25), None]);
    let robot = Robot::from_urdf_str(&planar([Some("inf"), None, None]), None, None).unwrap();
    assert_eq!(robot.velocity_limits(), &[None, None, None]);
}

#[test]
fn bad_urdf_velocities_get_typed_errors() {
    let err = Robot::from_urdf_str(&planar([Some("1"), Some("-2"), None]), None, None).unwrap_err();
    assert!(
        matches!(&err, Error::InvalidParameter { name, .. } if name.contains("elbow")),
        "{err:?}"
    );
    let err = Robot::from_urdf_str(&planar([Some("nan"), None, None]), None, None).unwrap_err();
    assert!(
        matches!(&err, Error::NonFinite { what, index: 0, .. } if what.contains("shoulder")),
        "{err:?}"
    );
}

#[test]
fn with_velocity_limits_checks_its_input() {
    let robot = Robot::from_urdf_str(&planar([None, None, None]), None, None).unwrap();
    assert!(matches!(
        robot.clone().with_velocity_limits(&[Some(1.0); 2]),
        Err(Error::Shape { .. })
    ));
    assert!(matches!(
        robot.clone().with_velocity_limits(&[Some(1.0), Some(0.0), None]),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        robot.clone().with_velocity_limits(&[Some(f64::NAN), None, None]),
        Err(Error::NonFinite { index: 0, .. })
    ));
    let set = robot
        .with_velocity_limits(&[Some(f64::INFINITY), Some(2.0), None])
        .unwrap();
    assert_eq!(set.velocity_limits(), &[None, Some(2.0), None]);
}

/// The servo scales its rate to the URDF's limits when its options give none, keeping the
/// direction of the exact rate; explicit options (here `+∞`: none) take precedence.
#[test]
fn the_servo_defaults_to_the_urdf_velocity_limits() {
    let robot = Robot::from_urdf_str(&planar([Some("0.2"), Some("0.3"), None]), None, None)
        .unwrap()
        .with_task(Task::Rows(vec![0, 1, 5]))
        .unwrap();
    let q = [0.3, 0.8, -0.4];
    let twist = [0.4, -0.3, 0.5];
    let mut limited = Servo::new(&robot, ServoOptions::default()).unwrap();
    assert_eq!(limited.max_joint_speed(), Some(&[0.2, 0.3, f64::INFINITY][..]));
    let mut free = Servo::new(
        &robot,
        ServoOptions {
            max_joint_speed: Some(vec![f64::INFINITY; 3]),
            ..ServoOptions::default()
        },
    )
    .unwrap();
    let exact = free.step(&q, &twist, 0.002).unwrap();
    assert_eq!(exact.status, ServoStatus::Tracking);
    assert!((exact.limit_scale - 1.0).abs() < f64::EPSILON);
    // The exact rate breaks the limits (else this test would show nothing).
    assert!(
        exact.qdot[0].abs() > 0.2 || exact.qdot[1].abs() > 0.3,
        "{}",
        exact.qdot
    );
    let step = limited.step(&q, &twist, 0.002).unwrap();
    assert!(step.qdot[0].abs() <= 0.2 * (1.0 + 1e-12) && step.qdot[1].abs() <= 0.3 * (1.0 + 1e-12));
    let expected_scale = (0.2 / exact.qdot[0].abs()).min(0.3 / exact.qdot[1].abs());
    assert!(
        (step.limit_scale - expected_scale).abs() < 1e-12,
        "{} vs {expected_scale}",
        step.limit_scale
    );
    let scaled = &exact.qdot * expected_scale;
    assert!(
        (&step.qdot - &scaled).norm() < 1e-12 * scaled.norm(),
        "{} vs {scaled}",
        step.qdot
    );
    // A robot without velocity limits: no default limit.
    let bare = Robot::from_urdf_str(&planar([None, None, None]), None, None)
        .unwrap()
        .with_task(Task::Rows(vec![0, 1, 5]))
        .unwrap();
    assert_eq!(
        Servo::new(&bare, ServoOptions::default())
            .unwrap()
            .max_joint_speed(),
        None
    );
}

#[test]
fn servo_limits_must_be_positive() {
    let robot = Robot::from_urdf_str(&planar([None, None, None]), None, None).unwrap();
    for bad in [f64::NAN, 0.0, -1.0, f64::NEG_INFINITY] {
        for options in [
            ServoOptions {
                max_joint_speed: Some(vec![1.0, bad, 1.0]),
                ..ServoOptions::default()
            },
            ServoOptions {
                max_joint_acceleration: Some(vec![bad, 1.0, 1.0]),
                ..ServoOptions::default()
            },
        ] {
            assert!(
                matches!(Servo::new(&robot, options), Err(Error::InvalidParameter { .. })),
                "{bad}"
            );
        }
    }
}
