"""Robot.feasible_acceleration_for_twist: the task-twist form of the quadratic of THEORY.md §4."""

import numpy as np
import pytest

import singid

UR5_ELBOW = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2]


def test_joint_rates_realise_the_twist() -> None:
    robot = singid.Robot.catalog("ur5")
    jac = robot.jacobian(UR5_ELBOW)
    rng = np.random.default_rng(5)
    for _ in range(5):
        twist = jac @ rng.normal(size=6) * 0.3
        # A requested acceleration with the root qs_dot = 0.5 by construction.
        a, b, c = robot.feasible_acceleration_for_twist(UR5_ELBOW, twist, 0.0).coefficients
        target = 0.25 * a + 0.5 * b + c
        roots = robot.feasible_acceleration_for_twist(UR5_ELBOW, twist, target)
        assert np.min(np.abs(roots.roots - 0.5)) < 1e-9
        for rate in roots.joint_rates:
            np.testing.assert_allclose(jac @ rate, twist, atol=1e-9 * max(1.0, np.abs(twist).max()))
        # The rotated form with Y_dot = U_r^T twist gives the same roots.
        analysis = robot.analyze(UR5_ELBOW)
        u_r = analysis.U[:, : analysis.rank]
        rotated = robot.feasible_acceleration(UR5_ELBOW, u_r.T @ twist, target)
        np.testing.assert_allclose(roots.roots, rotated.roots, rtol=1e-12, atol=1e-12)


def test_a_twist_along_the_lost_direction_is_refused() -> None:
    robot = singid.Robot.catalog("ur5")
    analysis = robot.analyze(UR5_ELBOW)
    u = analysis.U[:, -1]
    with pytest.raises(singid.InvalidParameterError, match="lost direction"):
        robot.feasible_acceleration_for_twist(UR5_ELBOW, 0.1 * u, 0.0)
    with pytest.raises(singid.ShapeError):
        robot.feasible_acceleration_for_twist(UR5_ELBOW, np.zeros(5), 0.0)
