"""singid.Servo takes a URDF's joint velocity limits as its default ``max_joint_speed``."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import singid

DT = 0.002


def planar(shoulder: str, elbow: str) -> str:
    """A planar two-link arm whose joints' ``<limit velocity>`` are ``shoulder`` and ``elbow``."""
    return f"""<robot name="planar">
  <link name="base"/><link name="upper"/><link name="lower"/><link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="{shoulder}"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="{elbow}"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="lower"/><child link="tool"/><origin xyz="1 0 0"/>
  </joint>
</robot>"""


def test_the_urdf_velocity_limits_scale_the_rate():
    robot = singid.Robot.from_urdf(planar("0.2", "0.3"))
    q, twist = np.array([0.3, 0.8]), np.array([0.8, -0.6])
    limited = singid.Servo(robot, task=[0, 1])
    np.testing.assert_array_equal(limited.max_joint_speed, [0.2, 0.3])
    free = singid.Servo(robot, task=[0, 1], max_joint_speed=np.inf)
    np.testing.assert_array_equal(free.max_joint_speed, [np.inf, np.inf])
    exact = free.step(q, twist, DT)
    assert exact.status == "tracking"
    assert exact.limit_scale == 1.0
    scale = min(0.2 / abs(exact.qdot[0]), 0.3 / abs(exact.qdot[1]))
    assert scale < 1.0
    step = limited.step(q, twist, DT)
    assert step.limit_scale == pytest.approx(scale, rel=1e-12)
    np.testing.assert_allclose(step.qdot, scale * exact.qdot, rtol=1e-12)
    # Pickling keeps the limits.
    back = pickle.loads(pickle.dumps(robot))
    assert back == robot
    np.testing.assert_array_equal(singid.Servo(back, task=[0, 1]).max_joint_speed, [0.2, 0.3])


def test_a_robot_without_velocity_limits_has_no_default():
    assert singid.Servo(singid.Robot.catalog("ur5")).max_joint_speed is None
    # velocity="0" is what exporters write for "not set".
    assert (
        singid.Servo(singid.Robot.from_urdf(planar("0", "0")), task=[0, 1]).max_joint_speed is None
    )


def test_bad_velocity_limits_get_typed_errors():
    with pytest.raises(singid.InvalidParameterError, match="elbow"):
        singid.Robot.from_urdf(planar("1", "-2"))
    with pytest.raises(singid.NonFiniteError, match="shoulder"):
        singid.Robot.from_urdf(planar("nan", "1"))
    robot = singid.Robot.catalog("ur5")
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(singid.InvalidParameterError, match="max_joint_speed"):
            singid.Servo(robot, max_joint_speed=bad)
