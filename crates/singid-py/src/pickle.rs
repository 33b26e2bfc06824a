//! Pickling of `singid.Robot`: the robot's description as plain Python values, and back.
//!
//! `Robot.__reduce__` returns `(_robot_from_state, (state,))`. The state is a dict of built-in
//! types only (str, int, float, list, tuple, None), so a pickle carries the description, never
//! a pointer, and any Python process with singid can rebuild the robot. Transforms travel as the
//! core stores them, translation and unit quaternion, never through a 4×4 matrix, so the rebuilt
//! robot equals the original bit for bit.
//!
//! State, format 1:
//!
//! ```text
//! {"format": 1, "name": str,
//!  "joints": [{"name": str, "kind": "revolute" | "prismatic",
//!              "origin": transform, "axis": [x, y, z],
//!              "limits": (lower, upper) | None,
//!              "velocity_limit": float | None}, ...],
//!  "flange": transform, "base": transform, "tool": transform,
//!  "task": "full" | "position" | "orientation" | [row, ...]}
//! ```
//!
//! where a transform is `([x, y, z], [qx, qy, qz, qw])`: translation in metres, then the unit
//! quaternion with its scalar part last. `velocity_limit` (the joint's speed limit,
//! [`singid::Robot::velocity_limits`]) may be absent from a state written before it was carried:
//! no limit.

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use pyo3::prelude::*;
use singid::{Joint, JointKind, Limits, Task};

use crate::errors::{guard, to_py_err};
use crate::robot::PyRobot;

/// Version of the state layout; a state of another version is refused.
const FORMAT: u32 = 1;

/// How far from 1 the norm of a stored axis or quaternion may be: a state written by
/// `__reduce__` is unit to rounding; anything further was not.
const UNIT_TOLERANCE: f64 = 1e-9;

/// A rigid transform: translation `(x, y, z)` and unit quaternion `(qx, qy, qz, qw)`.
type TransformState = ([f64; 3], [f64; 4]);

/// One joint of the state.
#[derive(IntoPyObject, FromPyObject)]
#[pyo3(from_item_all)]
struct JointState {
    name: String,
    kind: String,
    origin: TransformState,
    axis: [f64; 3],
    limits: Option<(f64, f64)>,
    #[pyo3(default)]
    velocity_limit: Option<f64>,
}

/// The default task: a name or explicit rows.
#[derive(IntoPyObject, FromPyObject)]
enum TaskState {
    Named(String),
    Rows(Vec<usize>),
}

/// Everything a robot is made of.
#[derive(IntoPyObject, FromPyObject)]
#[pyo3(from_item_all)]
pub(crate) struct RobotState {
    format: u32,
    name: String,
    joints: Vec<JointState>,
    flange: TransformState,
    base: TransformState,
    tool: TransformState,
    task: TaskState,
}

fn transform_state(iso: &Isometry3<f64>) -> TransformState {
    let t = &iso.translation.vector;
    let q = iso.rotation.coords;
    ([t.x, t.y, t.z], [q.x, q.y, q.z, q.w])
}

fn rejected(reason: String) -> singid::Error {
    singid::Error::InvalidParameter {
        name: "pickled robot state".into(),
        reason,
    }
}

fn check_unit(what: &str, norm: f64) -> singid::Result<()> {
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(rejected(format!("{what} has norm {norm}, expected 1")));
    }
    Ok(())
}

/// The transform of a state, stored values taken as they are (no re-normalisation).
fn transform(what: &str, ([x, y, z], [qx, qy, qz, qw]): TransformState) -> singid::Result<Isometry3<f64>> {
    let quaternion = Quaternion::new(qw, qx, qy, qz);
    check_unit(&format!("the rotation of {what}"), quaternion.norm())?;
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::new_unchecked(quaternion),
    ))
}

impl From<&singid::Robot> for RobotState {
    fn from(robot: &singid::Robot) -> Self {
        let joints = robot
            .joints()
            .iter()
            .zip(robot.velocity_limits())
            .map(|(joint, &velocity_limit)| JointState {
                name: joint.name.clone(),
                kind: joint.kind.as_str().to_owned(),
                origin: transform_state(&joint.origin),
                axis: [joint.axis.x, joint.axis.y, joint.axis.z],
                limits: joint.limits.map(|l| (l.lower, l.upper)),
                velocity_limit,
            })
            .collect();
        let task = match robot.task() {
            Task::Full => TaskState::Named("full".into()),
            Task::Position => TaskState::Named("position".into()),
            Task::Orientation => TaskState::Named("orientation".into()),
            Task::Rows(rows) => TaskState::Rows(rows.clone()),
        };
        Self {
            format: FORMAT,
            name: robot.name().to_owned(),
            joints,
            flange: transform_state(robot.flange()),
            base: transform_state(robot.base()),
            tool: transform_state(robot.tool()),
            task,
        }
    }
}

impl RobotState {
    /// Rebuilds the robot through the core's checked constructors.
    fn into_robot(self) -> singid::Result<singid::Robot> {
        if self.format != FORMAT {
            return Err(rejected(format!(
                "format {} is not {FORMAT}, the one this version of singid reads",
                self.format
            )));
        }
        let velocity_limits: Vec<Option<f64>> = self.joints.iter().map(|j| j.velocity_limit).collect();
        let joints = self
            .joints
            .into_iter()
            .map(|joint| {
                let what = format!("joint '{}'", joint.name);
                let kind = JointKind::parse(&joint.kind)
                    .map_err(|_| rejected(format!("{what} has kind '{}'", joint.kind)))?;
                let axis = Vector3::from(joint.axis);
                check_unit(&format!("the axis of {what}"), axis.norm())?;
                Ok(Joint {
                    origin: transform(&what, joint.origin)?,
                    axis: Unit::new_unchecked(axis),
                    limits: joint
                        .limits
                        .map(|(lower, upper)| Limits::new(lower, upper))
                        .transpose()?,
                    name: joint.name,
                    kind,
                })
            })
            .collect::<singid::Result<Vec<_>>>()?;
        let task = match self.task {
            TaskState::Named(name) => Task::parse(&name)?,
            TaskState::Rows(rows) => Task::Rows(rows),
        };
        singid::Robot::new(self.name, joints, transform("the flange", self.flange)?)?
            .with_base(transform("the base", self.base)?)?
            .with_tool(transform("the tool", self.tool)?)?
            .with_task(task)?
            .with_velocity_limits(&velocity_limits)
    }
}

/// `Robot.__reduce__`: the module-level constructor and its one argument, the state.
pub(crate) fn reduce<'py>(
    py: Python<'py>,
    robot: &singid::Robot,
) -> PyResult<(Bound<'py, PyAny>, (RobotState,))> {
    let constructor = py.import("singid._singid")?.getattr("_robot_from_state")?;
    Ok((constructor, (RobotState::from(robot),)))
}

/// Rebuild a robot from the state written by :meth:`Robot.__reduce__` (used by pickle).
///
/// Raises
/// ------
/// InvalidParameterError
///     For a state of another layout or format version, or with a non-unit axis or rotation.
#[pyfunction]
#[pyo3(name = "_robot_from_state")]
pub fn robot_from_state(state: &Bound<'_, PyAny>) -> PyResult<PyRobot> {
    let state: RobotState = state
        .extract()
        .map_err(|err| to_py_err(rejected(format!("it does not have the expected layout: {err}"))))?;
    guard(|| state.into_robot()).map(PyRobot::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_catalog_robot_round_trips_exactly() {
        let base = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let tool = Isometry3::new(Vector3::new(0.0, 0.01, 0.12), Vector3::new(-0.3, 0.0, 0.2));
        for name in singid::catalog::NAMES {
            let robot = singid::catalog::by_name(name, &[]).unwrap();
            assert_eq!(RobotState::from(&robot).into_robot().unwrap(), robot, "{name}");
            let placed = robot.with_base(base).unwrap().with_tool(tool).unwrap();
            assert_eq!(RobotState::from(&placed).into_robot().unwrap(), placed, "{name}");
        }
        let rows = singid::catalog::by_name("ur5", &[])
            .unwrap()
            .with_task(Task::Rows(vec![5, 0, 2]))
            .unwrap();
        assert_eq!(RobotState::from(&rows).into_robot().unwrap(), rows);
        let speeds = rows
            .with_velocity_limits(&[Some(3.15), None, Some(2.0), None, None, Some(1.0)])
            .unwrap();
        assert_eq!(RobotState::from(&speeds).into_robot().unwrap(), speeds);
    }

    #[test]
    fn other_formats_and_broken_values_are_refused() {
        let robot = singid::catalog::by_name("paper", &[]).unwrap();
        let mut state = RobotState::from(&robot);
        state.format = 2;
        assert!(state.into_robot().unwrap_err().to_string().contains("format 2"));
        let mut state = RobotState::from(&robot);
        state.joints[0].axis = [0.0, 0.0, 1.5];
        assert!(state
            .into_robot()
            .unwrap_err()
            .to_string()
            .contains("axis of joint"));
        let mut state = RobotState::from(&robot);
        state.base.1 = [0.0, 0.0, 0.0, 0.0];
        assert!(state
            .into_robot()
            .unwrap_err()
            .to_string()
            .contains("rotation of the base"));
        let mut state = RobotState::from(&robot);
        state.joints[1].limits = Some((1.0, -1.0));
        assert!(state.into_robot().is_err());
    }
}
