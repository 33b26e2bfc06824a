//! `singid.Servo` and `singid.ServoStep`: glue over `singid::servo`.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use singid::servo::{Servo, ServoOptions, ServoStatus};

use crate::analysis::{extract_task, vector};
use crate::arrays::extract_vector;
use crate::errors::guard;
use crate::robot::PyRobot;

/// A singularity-aware velocity servo: task twist in, joint rate out, every cycle
/// (THEORY.md §11).
///
/// Outside the band ``sigma_min <= band * sigma_1`` it is the exact inverse (``J^-1 v``, or the
/// minimum-norm rate for redundant arms). Inside it the command's regular part is tracked
/// exactly, and its component along a lost direction is realised the way the singularity
/// allows: at a fold toward ``f = sign(A) u`` by the second-order null motion (the component
/// toward ``-f`` is not amplified: ``"blocked"``), at a self-motion by reconfiguring along it
/// with the tool at rest until the command lies in the range of J, near a self-motion but off
/// it by turning the lost direction away from the command while the regular rows are tracked
/// (``"turning"``), at corank >= 2 through the reachable cone. The rate is continuous across the band's edge; speed and acceleration limits
/// scale the whole rate; no joint is commanded past a position limit.
///
/// Parameters
/// ----------
/// robot : Robot
/// task : the task rows (``"full"``, ``"position"``, ``"orientation"`` or row indices); by
///     default the robot's.
/// max_joint_speed : float or (n,) positive limits (``inf``: none on that joint), or None for
///     the robot's velocity limits (a URDF's ``<limit velocity>``), none where it has none.
/// max_joint_acceleration : float or (n,) positive limits (``inf``: none on that joint), or
///     None.
/// band : float in (0, 1), the singular band relative to ``sigma_1`` (default 2e-2).
/// ramp_time : seconds in which the second-order motion builds the commanded speed along a
///     lost direction (default 0.1).
/// reconfiguration_speed : largest joint speed of a self-motion reconfiguration (default 3.0).
/// position_limits : whether the robot's joint limits are respected (default True).
///
/// Examples
/// --------
/// >>> import singid
/// >>> robot = singid.Robot.catalog("ur5")
/// >>> servo = singid.Servo(robot, max_joint_speed=3.0)
/// >>> step = servo.step([0.3, -1.0, 0.0, 0.4, 1.1, 0.2], [0.0, 0.0, 0.05, 0.0, 0.0, 0.0], 0.002)
/// >>> step.qdot.shape
/// (6,)
#[pyclass(module = "singid", name = "Servo")]
pub struct PyServo {
    inner: Servo,
    robot: PyRobot,
}

#[pymethods]
impl PyServo {
    #[new]
    #[pyo3(signature = (robot, *, task = None, max_joint_speed = None, max_joint_acceleration = None,
                        band = 2e-2, ramp_time = 0.1, reconfiguration_speed = 3.0,
                        position_limits = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: &PyRobot,
        task: Option<&Bound<'_, PyAny>>,
        max_joint_speed: Option<&Bound<'_, PyAny>>,
        max_joint_acceleration: Option<&Bound<'_, PyAny>>,
        band: f64,
        ramp_time: f64,
        reconfiguration_speed: f64,
        position_limits: bool,
    ) -> PyResult<Self> {
        let n = robot.inner.dof();
        let limits = |obj: Option<&Bound<'_, PyAny>>, what: &str| -> PyResult<Option<Vec<f64>>> {
            match obj {
                Some(o) if !o.is_none() => {
                    if let Ok(scalar) = o.extract::<f64>() {
                        Ok(Some(vec![scalar; n]))
                    } else {
                        extract_vector(o, what, Some(n)).map(Some)
                    }
                }
                _ => Ok(None),
            }
        };
        let options = ServoOptions {
            task: extract_task(task)?,
            band,
            ramp_time,
            reconfiguration_speed,
            max_joint_speed: limits(max_joint_speed, "max_joint_speed")?,
            max_joint_acceleration: limits(max_joint_acceleration, "max_joint_acceleration")?,
            position_limits,
            ..ServoOptions::default()
        };
        let inner = guard(|| Servo::new(&robot.inner, options))?;
        Ok(Self {
            inner,
            robot: robot.clone(),
        })
    }

    /// The robot.
    #[getter]
    fn robot(&self) -> PyRobot {
        self.robot.clone()
    }

    /// The rows of ``[vx, vy, vz, wx, wy, wz]`` the twist is given in.
    #[getter]
    fn task_rows(&self) -> Vec<usize> {
        self.inner.task_rows().to_vec()
    }

    /// The joint speed limits in force (n,), ``inf`` where a joint has none: the option's,
    /// else the robot's velocity limits; None where neither gives one.
    #[getter]
    fn max_joint_speed<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .max_joint_speed()
            .map(|limits| PyArray1::from_slice(py, limits))
    }

    /// Forget the previous rate and the null motion's sign (a new motion from rest).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The joint rate for the task twist ``twist`` (m,), base frame, at ``q`` (n,), for a
    /// cycle of ``dt`` seconds.
    ///
    /// Raises ``ShapeError`` or ``NonFiniteError`` for a bad ``q`` or ``twist``,
    /// ``InvalidParameterError`` for a ``dt`` that is not positive, and ``NonFiniteError``
    /// naming the joint rate where a twist of finite entries is too large for its rate.
    fn step(
        &mut self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        twist: &Bound<'_, PyAny>,
        dt: f64,
    ) -> PyResult<PyServoStep> {
        let q = extract_vector(q, "q", None)?;
        let twist = extract_vector(twist, "twist", None)?;
        let inner = &mut self.inner;
        let step = py.detach(|| guard(|| inner.step(&q, &twist, dt)))?;
        Ok(PyServoStep { inner: step })
    }

    fn __repr__(&self) -> String {
        format!("Servo(task_rows={:?})", self.inner.task_rows())
    }
}

/// The result of one :meth:`Servo.step`.
#[pyclass(frozen, module = "singid", name = "ServoStep")]
pub struct PyServoStep {
    inner: singid::ServoStep,
}

#[pymethods]
impl PyServoStep {
    /// Joint rate (n,).
    #[getter]
    fn qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.inner.qdot)
    }

    /// ``"tracking"``, ``"near_singular"``, ``"escaping"``, ``"reconfiguring"``,
    /// ``"turning"``, ``"blocked"`` or ``"fallback"``.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.name()
    }

    /// The factor (<= 1) by which the speed and acceleration limits scaled the rate.
    #[getter]
    fn limit_scale(&self) -> f64 {
        self.inner.limit_scale
    }

    /// The joint whose position limit stopped the rate, if one did.
    #[getter]
    fn joint_limit(&self) -> Option<usize> {
        self.inner.joint_limit
    }

    /// The status's values: ``sigma_ratio``, ``direction`` and ``order`` (escaping),
    /// ``direction`` (blocked: the one that cannot be taken), ``alignment`` (reconfiguring,
    /// turning: ``|u . v|/|v|``), ``reason`` (fallback).
    #[getter]
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        match &self.inner.status {
            ServoStatus::Tracking => {}
            ServoStatus::NearSingular { sigma_ratio } => out.set_item("sigma_ratio", sigma_ratio)?,
            ServoStatus::Escaping {
                direction,
                order,
                sigma_ratio,
            } => {
                out.set_item("direction", PyArray1::from_slice(py, direction.as_slice()))?;
                out.set_item("order", order)?;
                out.set_item("sigma_ratio", sigma_ratio)?;
            }
            ServoStatus::Reconfiguring {
                alignment,
                sigma_ratio,
            }
            | ServoStatus::Turning {
                alignment,
                sigma_ratio,
            } => {
                out.set_item("alignment", alignment)?;
                out.set_item("sigma_ratio", sigma_ratio)?;
            }
            ServoStatus::Blocked {
                direction,
                sigma_ratio,
            } => {
                out.set_item("direction", PyArray1::from_slice(py, direction.as_slice()))?;
                out.set_item("sigma_ratio", sigma_ratio)?;
            }
            ServoStatus::Fallback { reason } => out.set_item("reason", reason.to_string())?,
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "ServoStep(status='{}', limit_scale={:.3}, joint_limit={:?})",
            self.inner.status.name(),
            self.inner.limit_scale,
            self.inner.joint_limit
        )
    }
}
