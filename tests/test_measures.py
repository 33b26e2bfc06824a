"""Manipulability, condition number and joint-limit checks, against numpy and the limits read
joint by joint."""

from __future__ import annotations

import numpy as np
import pytest

import singid
from singid import Robot

ARMS = ["ur5", "puma560", "panda", "iiwa14", "planar3r", "paper", "stanford"]


def random_q(robot: Robot, rng: np.random.Generator, count: int) -> np.ndarray:
    limits = np.clip(robot.limits, -np.pi, np.pi)
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, robot.dof))


def numpy_measures(jacobian: np.ndarray) -> tuple[float, float]:
    """``sqrt(det(J J^T))`` and ``sigma_1 / sigma_min`` by numpy."""
    w = float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))
    return w, float(np.linalg.cond(jacobian))


@pytest.mark.parametrize("name", ARMS)
def test_measures_equal_numpy_at_regular_configurations(name):
    robot = Robot.catalog(name)
    for q in random_q(robot, np.random.default_rng(11), 40):
        analysis = robot.analyze(q)
        if analysis.condition_number > 1e6:
            continue
        w, kappa = numpy_measures(analysis.jacobian)
        sigma = np.linalg.svd(analysis.jacobian, compute_uv=False)
        assert analysis.manipulability == pytest.approx(w, rel=1e-10)
        assert analysis.manipulability == pytest.approx(np.prod(sigma), rel=1e-12)
        assert analysis.condition_number == pytest.approx(kappa, rel=1e-10)


def test_measures_at_a_singularity():
    robot = Robot.catalog("ur5")
    analysis = robot.analyze([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])  # stretched elbow
    sigma = np.linalg.svd(analysis.jacobian, compute_uv=False)
    assert analysis.manipulability <= 1e-14 * sigma[0] ** 6
    assert analysis.condition_number >= 1e12 or np.isinf(analysis.condition_number)
    assert analysis.condition_number == pytest.approx(
        analysis.singular_values[0] / analysis.sigma_min
    )


@pytest.mark.parametrize("name", ["ur5", "panda", "planar3r"])
def test_classify_measures_equal_analyze(name):
    robot = Robot.catalog(name)
    q = random_q(robot, np.random.default_rng(5), 300)
    q[::4, robot.dof // 2] = 0.0  # singular for the UR5's elbow
    out = robot.classify(q, threads=1)
    assert out["manipulability"].shape == (len(q),)
    assert out["condition_number"].dtype == np.float64
    for i, row in enumerate(q):
        analysis = robot.analyze(row)
        sigma = analysis.singular_values
        # Within rounding of the SVD's product: eps sigma_1^m absolute.
        scale = 1e-12 * sigma[0] ** len(sigma)
        assert abs(out["manipulability"][i] - analysis.manipulability) <= max(
            scale, 1e-10 * analysis.manipulability
        )
        if analysis.sigma_min > 1e-3 * sigma[0]:
            assert out["condition_number"][i] == pytest.approx(analysis.condition_number, rel=1e-9)
        # 1/kappa = sigma_min/sigma_1, which the batch loop gets to 2.2e-13 of the SVD's.
        assert abs(1.0 / out["condition_number"][i] - 1.0 / analysis.condition_number) <= 3e-13


def test_limit_violations_name_the_joints_outside():
    robot = Robot.catalog("panda")
    limits = robot.limits
    q = np.array([0.0, 0.0, 0.0, -1.0, 0.0, 2.0, 3.5])
    q[1] = limits[1, 0] - 0.01
    analysis = robot.analyze(q)
    assert not analysis.within_limits
    violations = analysis.limit_violations
    assert [v.joint for v in violations] == [1, 6]
    assert [v.name for v in violations] == [robot.joint_names[1], robot.joint_names[6]]
    for v in violations:
        assert v.value == q[v.joint]
        assert (v.lower, v.upper) == tuple(limits[v.joint])
        assert not v.lower <= v.value <= v.upper
    assert "LimitViolation(joint=1" in repr(violations[0])
    assert isinstance(violations[0], singid.LimitViolation)


def test_a_value_on_a_bound_is_within():
    robot = Robot.catalog("panda")
    q = robot.limits[:, 1].copy()
    analysis = robot.analyze(q)
    assert analysis.within_limits
    assert analysis.limit_violations == []


@pytest.mark.parametrize("name", ["panda", "ur5", "planar2r"])
def test_classify_checks_limits_row_by_row(name):
    robot = Robot.catalog(name)
    limits = robot.limits
    rng = np.random.default_rng(3)
    wide = np.where(np.isfinite(limits), limits * 1.3, np.sign(limits) * 4.0)
    q = rng.uniform(wide[:, 0], wide[:, 1], size=(500, robot.dof))
    out = robot.classify(q, check_limits=True)
    expected = np.all((q >= limits[:, 0]) & (q <= limits[:, 1]), axis=1)
    np.testing.assert_array_equal(out["within_limits"], expected)
    assert out["within_limits"].dtype == np.bool_
    for row, inside in zip(q[:50], out["within_limits"][:50]):
        assert robot.analyze(row).within_limits == inside
    assert "within_limits" not in robot.classify(q)
    if np.isfinite(limits).all():
        assert 0 < np.count_nonzero(expected) < len(q)
