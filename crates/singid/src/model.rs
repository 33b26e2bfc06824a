//! The robot model: a serial chain of revolute and prismatic joints between a base and a tool.

use std::collections::HashSet;

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Rotation3, RowVector4, Translation3, Unit, UnitQuaternion, Vector3,
};

use crate::error::{check_finite, Error, Result};
use crate::kinematics::Task;

/// Most joints a robot may have. The analysis of one configuration costs O(n³) time and the
/// Hessian holds 6n² numbers (at this bound, a quarter of a second in a release build for the
/// worst case, a planar chain with the full task, and 3 MB); longer chains are rejected so that
/// no input can exhaust time or memory.
pub const MAX_JOINTS: usize = 256;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation by `q` radians about the joint axis.
    Revolute,
    /// Translation by `q` metres along the joint axis.
    Prismatic,
}

impl JointKind {
    /// `"revolute"` or `"prismatic"`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Prismatic => "prismatic",
        }
    }

    /// Parses `"revolute"` or `"prismatic"`, or their initials `"R"` and `"P"`, in any case.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the accepted values.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "r" | "revolute" => Ok(Self::Revolute),
            "p" | "prismatic" => Ok(Self::Prismatic),
            _ => Err(Error::InvalidParameter {
                name: "joint type".into(),
                reason: format!("'{name}', expected 'R'/'revolute' or 'P'/'prismatic'"),
            }),
        }
    }
}

/// Largest deviation from a rigid transform that [`rigid_transform`] accepts in a homogeneous
/// matrix: entries of the last row off `[0, 0, 0, 1]`, or of `RᵀR` off the identity.
pub const RIGID_TOLERANCE: f64 = 1e-6;

/// The rigid transform of a 4 × 4 homogeneous matrix `m` (rotation block, translation in the
/// last column, metres), `what` naming it in errors. The rotation is re-orthonormalised (it is
/// taken as the nearest unit quaternion).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite entry, [`Error::InvalidParameter`] unless the last row
/// is `[0, 0, 0, 1]` and the upper-left 3 × 3 block a proper rotation, both to
/// [`RIGID_TOLERANCE`].
pub fn rigid_transform(what: &str, m: &Matrix4<f64>) -> Result<Isometry3<f64>> {
    check_finite(what, m.transpose().as_slice())?;
    let reject = |reason: String| Error::InvalidParameter {
        name: what.to_owned(),
        reason,
    };
    let last_row = (m.row(3) - RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax();
    if last_row > RIGID_TOLERANCE {
        let row: Vec<String> = m.row(3).iter().map(|x| format!("{x}")).collect();
        return Err(reject(format!(
            "the last row must be [0, 0, 0, 1], got [{}]",
            row.join(", ")
        )));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let deviation = (r.transpose() * r - Matrix3::identity()).amax();
    if deviation > RIGID_TOLERANCE || r.determinant() <= 0.0 {
        return Err(reject(format!(
            "the upper-left 3x3 block is not a rotation (|R^T R - I| = {deviation:.3e}, \
             det R = {:.6}; tolerance {RIGID_TOLERANCE:e})",
            r.determinant()
        )));
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rotation,
    ))
}

/// Lower and upper bound of a joint value (radians or metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound, `>= lower`.
    pub upper: f64,
}

impl Limits {
    /// Checked constructor.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for NaN bounds, [`Error::InvalidParameter`] when `lower > upper`.
    pub fn new(lower: f64, upper: f64) -> Result<Self> {
        if lower.is_nan() || upper.is_nan() {
            return Err(Error::NonFinite {
                what: "joint limits".into(),
                index: usize::from(!lower.is_nan()),
                value: f64::NAN,
            });
        }
        if lower > upper {
            return Err(Error::InvalidParameter {
                name: "joint limits".into(),
                reason: format!("lower bound {lower} is above upper bound {upper}"),
            });
        }
        Ok(Self { lower, upper })
    }
}

/// A joint speed limit as [`Robot::with_velocity_limits`] takes it: positive, `+∞` meaning none.
///
/// # Errors
/// [`Error::NonFinite`] for NaN, [`Error::InvalidParameter`] for a limit that is not positive.
pub(crate) fn checked_velocity_limit(joint: &str, index: usize, limit: Option<f64>) -> Result<Option<f64>> {
    match limit {
        None => Ok(None),
        Some(value) if value.is_nan() => Err(Error::NonFinite {
            what: format!("velocity limit of joint '{joint}'"),
            index,
            value,
        }),
        Some(value) if value <= 0.0 => Err(Error::InvalidParameter {
            name: format!("velocity limit of joint '{joint}'"),
            reason: format!("{value} is not positive"),
        }),
        // Past the two tests above, an infinite limit is +∞.
        Some(value) if value.is_infinite() => Ok(None),
        Some(value) => Ok(Some(value)),
    }
}

/// One joint of the chain.
///
/// The joint frame sits at `origin` in the frame of the previous joint (after that joint's
/// motion), or in the base frame for the first joint. The joint then moves about (revolute) or
/// along (prismatic) `axis`, a unit vector expressed in its own frame, through the frame origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (unique within a robot).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Placement of the joint frame in the parent frame at `q = 0`.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Joint limits; `None` for a continuous joint.
    pub limits: Option<Limits>,
}

/// Axes shorter than this are rejected as zero (a joint axis is a direction).
pub const MIN_AXIS_NORM: f64 = 1e-12;

impl Joint {
    /// A joint moving about or along `axis`, given in its own frame at any non-zero length (it
    /// is normalised), whose frame sits at `origin` in the parent frame at `q = 0`.
    ///
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// use singid::{Joint, JointKind};
    /// let joint = Joint::new("slide", JointKind::Prismatic, Isometry3::identity(), Vector3::new(0.0, 0.0, 2.0), None)?;
    /// assert_eq!(joint.axis.into_inner(), Vector3::z());
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite entry of `axis` or `origin`,
    /// [`Error::InvalidParameter`] for an axis shorter than [`MIN_AXIS_NORM`].
    pub fn new(
        name: impl Into<String>,
        kind: JointKind,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
        limits: Option<Limits>,
    ) -> Result<Self> {
        let name = name.into();
        check_isometry(&format!("origin of joint '{name}'"), &origin)?;
        check_finite(&format!("axis of joint '{name}'"), axis.as_slice())?;
        let axis = Unit::try_new(axis, MIN_AXIS_NORM).ok_or_else(|| Error::InvalidParameter {
            name: format!("axis of joint '{name}'"),
            reason: format!(
                "[{}, {}, {}] is a zero vector; a {} joint needs a direction",
                axis.x,
                axis.y,
                axis.z,
                kind.as_str()
            ),
        })?;
        Ok(Self {
            name,
            kind,
            origin,
            axis,
            limits,
        })
    }
}

/// A serial manipulator: base transform, joints, and the fixed transforms to the tool point.
///
/// Poses and Jacobians are expressed in the *base frame*: the reference frame in which
/// [`Robot::base`] places the chain (the world frame of a URDF or of Pinocchio). The tool frame
/// is `base · Π(origin_i · motion_i(q_i)) · flange · tool`; its origin is the *tool point* at
/// which Jacobians are taken.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    name: String,
    joints: Vec<Joint>,
    base: Isometry3<f64>,
    flange: Isometry3<f64>,
    tool: Isometry3<f64>,
    task: Task,
    /// Joint speed limits, one entry per joint (see [`Robot::velocity_limits`]).
    velocity_limits: Vec<Option<f64>>,
}

impl Robot {
    /// Builds a robot from its joints, the fixed transform `flange` from the last joint frame to
    /// the end link, and identity base and tool transforms.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty chain, more than [`MAX_JOINTS`] joints or
    /// duplicate joint names, [`Error::NonFinite`] for non-finite transforms or limits.
    pub fn new(name: impl Into<String>, joints: Vec<Joint>, flange: Isometry3<f64>) -> Result<Self> {
        check_joint_count(joints.len())?;
        let mut names = HashSet::with_capacity(joints.len());
        for joint in &joints {
            if !names.insert(joint.name.as_str()) {
                return Err(Error::InvalidParameter {
                    name: "joint names".into(),
                    reason: format!("'{}' appears twice", joint.name),
                });
            }
            check_isometry(&format!("origin of joint '{}'", joint.name), &joint.origin)?;
            check_finite(&format!("axis of joint '{}'", joint.name), joint.axis.as_slice())?;
        }
        check_isometry("flange", &flange)?;
        Ok(Self {
            name: name.into(),
            velocity_limits: vec![None; joints.len()],
            joints,
            base: Isometry3::identity(),
            flange,
            tool: Isometry3::identity(),
            task: Task::Full,
        })
    }

    /// The same robot with another base transform (placement of the first joint's parent frame
    /// in the base frame).
    ///
    /// # Errors
    /// [`Error::NonFinite`] when the transform has a non-finite entry.
    pub fn with_base(mut self, base: Isometry3<f64>) -> Result<Self> {
        check_isometry("base transform", &base)?;
        self.base = base;
        Ok(self)
    }

    /// The same robot with another tool transform (tool point and orientation in the end link).
    ///
    /// # Errors
    /// [`Error::NonFinite`] when the transform has a non-finite entry.
    pub fn with_tool(mut self, tool: Isometry3<f64>) -> Result<Self> {
        check_isometry("tool transform", &tool)?;
        self.tool = tool;
        Ok(self)
    }

    /// The same robot with another default task (the rows of `[v; ω]` that the analysis uses
    /// when none is given; [`Task::Full`] unless set).
    ///
    /// # Errors
    /// As [`Task::rows`].
    pub fn with_task(mut self, task: Task) -> Result<Self> {
        task.rows()?;
        self.task = task;
        Ok(self)
    }

    /// The same robot under another name.
    #[must_use]
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The same robot with another flange (fixed transform from the last joint frame to the end
    /// link).
    ///
    /// # Errors
    /// [`Error::NonFinite`] when the transform has a non-finite entry.
    pub fn with_flange(mut self, flange: Isometry3<f64>) -> Result<Self> {
        check_isometry("flange", &flange)?;
        self.flange = flange;
        Ok(self)
    }

    /// The same robot with other joint limits, one entry per joint (`None`: unlimited).
    ///
    /// # Errors
    /// [`Error::Shape`] when `limits` does not have one entry per joint.
    pub fn with_limits(mut self, limits: &[Option<Limits>]) -> Result<Self> {
        if limits.len() != self.dof() {
            return Err(Error::Shape {
                what: "limits".into(),
                expected: format!("({},)", self.dof()),
                got: format!("({},)", limits.len()),
            });
        }
        for (joint, limit) in self.joints.iter_mut().zip(limits) {
            joint.limits = *limit;
        }
        Ok(self)
    }

    /// The same robot with other joint speed limits, one entry per joint (rad/s for a revolute
    /// joint, m/s for a prismatic one; `None`: no limit known). [`crate::servo::Servo`] scales
    /// its rates to them unless its options give limits of their own. A URDF's
    /// `<limit velocity="…"/>` sets them ([`Robot::from_urdf_str`]).
    ///
    /// ```
    /// use singid::catalog;
    /// let robot = catalog::ur5().with_velocity_limits(&[Some(3.15); 6])?;
    /// assert_eq!(robot.velocity_limits()[0], Some(3.15));
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] when `limits` does not have one entry per joint,
    /// [`Error::NonFinite`] for a NaN limit, [`Error::InvalidParameter`] for a limit that is not
    /// positive (`+∞` is taken as no limit).
    pub fn with_velocity_limits(mut self, limits: &[Option<f64>]) -> Result<Self> {
        if limits.len() != self.dof() {
            return Err(Error::Shape {
                what: "velocity limits".into(),
                expected: format!("({},) (one per joint)", self.dof()),
                got: format!("({},)", limits.len()),
            });
        }
        for (index, (slot, limit)) in self.velocity_limits.iter_mut().zip(limits).enumerate() {
            *slot = checked_velocity_limit(&self.joints[index].name, index, *limit)?;
        }
        Ok(self)
    }

    /// Joint speed limits, one entry per joint (rad/s or m/s; `None` where none is known).
    #[must_use]
    pub fn velocity_limits(&self) -> &[Option<f64>] {
        &self.velocity_limits
    }

    /// The robot's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints `n`.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    #[must_use]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Base transform.
    #[must_use]
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// Fixed transform from the last joint frame (after its motion) to the end link.
    #[must_use]
    pub fn flange(&self) -> &Isometry3<f64> {
        &self.flange
    }

    /// Tool transform in the end link.
    #[must_use]
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// The default task of the analysis.
    #[must_use]
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// Index of the joint called `name`.
    ///
    /// # Errors
    /// [`Error::UnknownJoint`].
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| Error::UnknownJoint(name.to_owned()))
    }

    /// Checks that `q` has one finite entry per joint.
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`].
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::Shape {
                what: "q".into(),
                expected: format!("({},)", self.dof()),
                got: format!("({},)", q.len()),
            });
        }
        check_finite("q", q)
    }

    /// The joints of `q` outside their [`Limits`], in joint order (empty when `q` is within
    /// them; a value on a bound is within).
    ///
    /// ```
    /// use singid::catalog;
    /// let robot = catalog::panda();
    /// let q = [0.0, 0.0, 0.0, -1.0, 0.0, 2.0, 3.5]; // joint 7 stops at ±2.8973 rad
    /// let outside = robot.limit_violations(&q)?;
    /// assert_eq!(outside.len(), 1);
    /// assert_eq!(outside[0].joint, 6);
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NonFinite`] for a bad `q`.
    pub fn limit_violations(&self, q: &[f64]) -> Result<Vec<LimitViolation>> {
        self.check_q(q)?;
        Ok(self
            .joints
            .iter()
            .zip(q)
            .enumerate()
            .filter_map(|(joint, (j, &value))| {
                let limits = j.limits?;
                (value < limits.lower || value > limits.upper).then_some(LimitViolation {
                    joint,
                    value,
                    limits,
                })
            })
            .collect())
    }

    /// Whether each row of `qs` (row-major, `n` values per row) is within the joint limits,
    /// into `out` (one entry per row). NaN is outside.
    ///
    /// # Errors
    /// [`Error::Shape`] when `qs` is not a whole number of rows or `out` has another length.
    pub fn within_limits(&self, qs: &[f64], out: &mut [bool]) -> Result<()> {
        let n = self.dof();
        if qs.len() % n != 0 || qs.len() / n != out.len() {
            return Err(Error::Shape {
                what: "Q".into(),
                expected: format!("({}, {n}) flattened row by row", out.len()),
                got: format!("{} values", qs.len()),
            });
        }
        for (row, inside) in qs.chunks_exact(n).zip(out.iter_mut()) {
            *inside = self
                .joints
                .iter()
                .zip(row)
                .all(|(j, &value)| j.limits.is_none_or(|l| value >= l.lower && value <= l.upper));
        }
        Ok(())
    }
}

/// A joint value outside the joint's limits ([`Robot::limit_violations`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    /// Index of the joint (0-based).
    pub joint: usize,
    /// Its value in the configuration.
    pub value: f64,
    /// Its limits.
    pub limits: Limits,
}

/// Checks that a chain of `count` joints is neither empty nor longer than [`MAX_JOINTS`].
pub(crate) fn check_joint_count(count: usize) -> Result<()> {
    if count == 0 {
        return Err(Error::InvalidParameter {
            name: "joints".into(),
            reason: "a robot needs at least one joint".into(),
        });
    }
    if count > MAX_JOINTS {
        return Err(Error::InvalidParameter {
            name: "joints".into(),
            reason: format!(
                "{count} joints are more than the {MAX_JOINTS} a robot may have (the analysis costs \
                 O(n^3) time and the Hessian O(n^2) memory)"
            ),
        });
    }
    Ok(())
}

fn check_isometry(what: &str, iso: &Isometry3<f64>) -> Result<()> {
    check_finite(what, iso.translation.vector.as_slice())?;
    check_finite(what, iso.rotation.coords.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_transforms_round_trip() {
        let pose = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 2.9, -1.0));
        let back = rigid_transform("T", &pose.to_homogeneous()).unwrap();
        assert!((back.to_homogeneous() - pose.to_homogeneous()).amax() < 1e-15);
    }

    #[test]
    fn non_rigid_transforms_are_rejected() {
        let mut m = Matrix4::identity();
        m[(0, 0)] = 2.0;
        let err = rigid_transform("T", &m).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        let mut m = Matrix4::identity();
        m[(0, 0)] = -1.0;
        assert!(rigid_transform("T", &m).is_err());
        let mut m = Matrix4::identity();
        m[(3, 0)] = 0.5;
        assert!(rigid_transform("T", &m)
            .unwrap_err()
            .to_string()
            .contains("last row"));
        let mut m = Matrix4::identity();
        m[(1, 3)] = f64::NAN;
        assert!(matches!(rigid_transform("T", &m), Err(Error::NonFinite { .. })));
    }

    #[test]
    fn joint_kinds_parse_by_name_and_initial() {
        for (text, kind) in [
            ("R", JointKind::Revolute),
            ("revolute", JointKind::Revolute),
            ("p", JointKind::Prismatic),
            ("Prismatic", JointKind::Prismatic),
        ] {
            assert_eq!(JointKind::parse(text).unwrap(), kind);
            assert_eq!(JointKind::parse(kind.as_str()).unwrap(), kind);
        }
        let err = JointKind::parse("spherical").unwrap_err();
        assert!(
            err.to_string().contains("'spherical', expected 'R'/'revolute'"),
            "{err}"
        );
    }

    #[test]
    fn joints_normalise_their_axis_and_reject_zero_or_non_finite_ones() {
        let origin = Isometry3::translation(0.1, 0.2, 0.3);
        let joint = Joint::new(
            "j",
            JointKind::Revolute,
            origin,
            Vector3::new(3.0, 0.0, 4.0),
            None,
        )
        .unwrap();
        assert!((joint.axis.into_inner() - Vector3::new(0.6, 0.0, 0.8)).amax() < 1e-16);
        assert_eq!((joint.name.as_str(), joint.origin), ("j", origin));
        let err = Joint::new("j", JointKind::Prismatic, origin, Vector3::zeros(), None).unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err:?}");
        assert!(
            err.to_string()
                .contains("axis of joint 'j': [0, 0, 0] is a zero vector; a prismatic joint"),
            "{err}"
        );
        let err = Joint::new(
            "j",
            JointKind::Revolute,
            origin,
            Vector3::new(0.0, f64::NAN, 1.0),
            None,
        )
        .unwrap_err();
        assert!(matches!(err, Error::NonFinite { index: 1, .. }), "{err:?}");
        let mut shifted = origin;
        shifted.translation.x = f64::INFINITY;
        let err = Joint::new("j", JointKind::Revolute, shifted, Vector3::z(), None).unwrap_err();
        assert!(err.to_string().contains("origin of joint 'j'"), "{err}");
    }
}
