"""``Robot.check_trajectory``: the core's trajectory check through the binding."""

from __future__ import annotations

import numpy as np
import pytest

import singid

# A generic UR5 configuration; each trajectory sets joints 3 and 5.
UR5_BASE = np.array([0.4, -1.1, 0.5, 0.7, 1.2, 0.3])


def jump(theta3: tuple[float, float], theta5: tuple[float, float]) -> np.ndarray:
    q = np.tile(UR5_BASE, (2, 1))
    q[:, 2] = theta3
    q[:, 4] = theta5
    return q


@pytest.fixture(scope="module")
def ur5() -> singid.Robot:
    return singid.Robot.catalog("ur5")


def test_two_samples_across_the_elbow_and_the_wrist(ur5: singid.Robot) -> None:
    # theta3 = 0 at s = 3/8 and theta5 = 0 at s = 3/4 of the straight segment: det J changes
    # sign twice, so the two samples have the same sign and only the search between them finds
    # the crossings.
    q = jump((-0.3, 0.5), (-0.6, 0.2))
    assert np.sign(np.linalg.det(ur5.jacobian(q[0]))) == np.sign(np.linalg.det(ur5.jacobian(q[1])))
    report = ur5.check_trajectory(q)
    assert report.crossings == 2
    assert report.samples == 2
    assert report.task_rows == [0, 1, 2, 3, 4, 5]
    assert report.longest_segment == pytest.approx(np.linalg.norm(q[1] - q[0]), rel=1e-15)
    assert report.evaluations > 2
    assert (report.resolution, report.max_pieces) == (1e-3, 100_000)
    elbow, wrist = report.events
    assert elbow.kind == wrist.kind == "crossing"
    assert elbow.index == pytest.approx(0.375, abs=1e-12)
    assert wrist.index == pytest.approx(0.75, abs=1e-12)
    assert elbow.samples == wrist.samples == (0, 1)
    assert elbow.q[2] == pytest.approx(0.0, abs=1e-12)
    assert wrist.q[4] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(elbow.qdot, q[1] - q[0], atol=1e-15)
    assert elbow.analysis.classification == "fold"
    assert wrist.analysis.classification == "self_motion"
    assert wrist.verdict == "undecided"
    assert "reconfiguring along the self-motion" in wrist.reason
    # The elbow's verdict is the documented rule: the quadratic for the trajectory's Ydot.
    analysis = ur5.analyze(elbow.q)
    ydot = analysis.K @ elbow.qdot
    np.testing.assert_allclose(elbow.ydot, ydot, atol=1e-14)
    roots = ur5.feasible_acceleration(elbow.q, ydot, 0.0)
    assert elbow.verdict == ("feasible" if roots.feasible else "infeasible")
    assert elbow.coefficients == pytest.approx(roots.coefficients, rel=1e-12)
    assert elbow.roots == pytest.approx(roots.roots, rel=1e-12)
    assert elbow.trajectory_dddot == pytest.approx(
        elbow.qdot @ analysis.Theta[0] @ elbow.qdot, rel=1e-12
    )
    assert report.passes == (elbow.verdict != "infeasible")
    assert report.infeasible == (elbow.verdict == "infeasible")
    assert "TrajectoryReport(samples=2" in repr(report)


def test_any_layout_and_times(ur5: singid.Robot) -> None:
    q = jump((-0.25, 0.5), (0.6, 0.6))
    times = np.array([1.0, 5.0])
    reference = ur5.check_trajectory(q, times)
    (event,) = reference.events
    assert event.time == pytest.approx(1.0 + 4.0 * 0.25 / 0.75, abs=1e-12)
    np.testing.assert_allclose(event.qdot, (q[1] - q[0]) / 4.0, atol=1e-15)
    wide = np.zeros((2, 12))
    wide[:, ::2] = q
    for layout in (np.asfortranarray(q), wide[:, ::2], q.tolist()):
        (same,) = ur5.check_trajectory(layout, times).events
        assert same.index == event.index
        np.testing.assert_array_equal(same.q, event.q)


def test_bad_trajectories_raise_typed_errors(ur5: singid.Robot) -> None:
    with pytest.raises(singid.InvalidParameterError, match="at least 2 samples"):
        ur5.check_trajectory(UR5_BASE[None, :])
    with pytest.raises(singid.ShapeError):
        ur5.check_trajectory(np.zeros((3, 5)))
    bad = np.tile(UR5_BASE, (2, 1))
    bad[1, 3] = np.nan
    with pytest.raises(singid.NonFiniteError):
        ur5.check_trajectory(bad)
    good = np.tile(UR5_BASE, (2, 1))
    with pytest.raises(singid.ShapeError, match="times"):
        ur5.check_trajectory(good, [0.0])
    with pytest.raises(singid.InvalidParameterError, match="increase strictly"):
        ur5.check_trajectory(good, [1.0, 1.0])
    with pytest.raises(singid.InvalidParameterError, match="resolution"):
        ur5.check_trajectory(good, resolution=0.0)
    with pytest.raises(singid.InvalidParameterError, match="max_pieces"):
        ur5.check_trajectory(good, max_pieces=0)


def test_a_budget_too_small_is_unresolved_and_fails(ur5: singid.Robot) -> None:
    report = ur5.check_trajectory(jump((-0.3, 0.5), (-0.6, 0.2)), max_pieces=2)
    assert report.max_pieces == 2
    (segment,) = report.unresolved
    assert segment["samples"] == (0, 1)
    assert segment["finest"] < segment["length"]
    assert not report.passes
