"""``Robot.find_singularities`` and ``singid.Family`` from Python."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import singid


def by_joints(families: list[singid.Family]) -> dict[tuple[int, ...], singid.Family]:
    return {tuple(f.joints): f for f in families}


def test_ur5_has_the_elbow_wrist_and_shoulder_families():
    robot = singid.Robot.catalog("ur5")
    families = by_joints(robot.find_singularities(samples=100, seed=0))
    assert set(families) == {(2,), (4,), (1, 2, 3)}
    elbow, wrist, shoulder = families[(2,)], families[(4,)], families[(1, 2, 3)]
    assert elbow.classification == "fold"
    assert elbow.condition == "joint3 = 0 or π"
    assert elbow.joint_names == ["joint3"]
    np.testing.assert_allclose(elbow.values, [0.0, np.pi], atol=1e-9)
    assert wrist.classification == "self_motion"
    assert wrist.analysis.self_motion_tangent is not None
    assert wrist.condition == "joint5 = 0 or π"
    assert shoulder.classification == "fold"
    assert shoulder.condition == "f(joint2, joint3, joint4) = 0"
    assert shoulder.joint_names == ["joint2", "joint3", "joint4"]
    assert shoulder.values == []
    assert sum(f.count for f in families.values()) <= 100


def test_family_fields_agree_with_the_analysis_of_the_representative():
    robot = singid.Robot.catalog("paper")
    families = robot.find_singularities(samples=60, seed=3)
    assert families
    for family in families:
        q = family.representative
        assert isinstance(q, np.ndarray)
        assert q.shape == (robot.dof,)
        assert q.dtype == np.float64
        analysis = family.analysis
        assert isinstance(analysis, singid.Analysis)
        assert analysis is family.analysis  # one object, not rebuilt on every access
        np.testing.assert_array_equal(analysis.q, q)
        assert analysis.classification == family.classification
        assert analysis.corank == family.corank == 1
        fresh = robot.analyze(q)
        assert fresh.classification == family.classification
        assert family.count >= 1
        assert family.joint_names == [robot.joint_names[k] for k in family.joints]
        assert "Family(condition=" in repr(family)
    arm = by_joints(families)[(2,)]
    np.testing.assert_allclose(arm.values, [-np.pi / 2, np.pi / 2], atol=1e-9)


def test_the_search_depends_on_the_seed_only():
    robot = singid.Robot.catalog("puma560")
    first = robot.find_singularities(samples=80, seed=11)
    again = robot.find_singularities(samples=80, seed=11)
    assert [(f.condition, f.count) for f in first] == [(f.condition, f.count) for f in again]
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a.representative, b.representative)
    other = robot.find_singularities(samples=80, seed=12)
    assert [f.representative.tolist() for f in other] != [f.representative.tolist() for f in first]


def test_options_reach_the_analysis():
    robot = singid.Robot.catalog("ur5")
    families = robot.find_singularities(samples=40, seed=1, task="position", rank_rtol=1e-3)
    assert families
    for family in families:
        assert family.analysis.task_rows == [0, 1, 2]
        assert family.analysis.rank_tolerance == pytest.approx(
            1e-3 * family.analysis.singular_values[0]
        )


def test_progress_is_reported_on_the_calling_thread():
    robot = singid.Robot.catalog("ur5")
    calls: list[tuple[int, int]] = []
    threads: set[int] = set()

    def progress(done: int, total: int) -> None:
        calls.append((done, total))
        threads.add(threading.get_ident())

    robot.find_singularities(samples=50, progress=progress)
    assert calls[-1] == (50, 50)
    assert all(total == 50 for _, total in calls)
    done = [d for d, _ in calls]
    assert done == sorted(done)
    assert len(set(done)) == len(done)
    assert threads == {threading.get_ident()}


class StopSearchError(Exception):
    pass


def test_an_exception_in_the_progress_callback_stops_the_search_and_propagates():
    robot = singid.Robot.catalog("ur5")
    calls: list[int] = []

    def progress(done: int, total: int) -> None:
        calls.append(done)
        raise StopSearchError(f"stopped at {done} of {total}")

    with pytest.raises(StopSearchError, match="stopped at 100 of 10000"):
        robot.find_singularities(samples=10_000, progress=progress)
    assert calls == [100]
    # The robot is usable afterwards.
    assert robot.find_singularities(samples=20, seed=2)


def test_bad_arguments():
    robot = singid.Robot.catalog("ur5")
    with pytest.raises(TypeError, match="progress must be a callable"):
        robot.find_singularities(samples=10, progress=42)  # type: ignore[arg-type]
    with pytest.raises(singid.InvalidParameterError, match="samples"):
        robot.find_singularities(samples=0)
    with pytest.raises(singid.InvalidParameterError, match="max_newton_steps"):
        robot.find_singularities(max_newton_steps=0)
    with pytest.raises(OverflowError):
        robot.find_singularities(samples=-1)
    with pytest.raises(singid.InvalidParameterError):
        robot.find_singularities(samples=10, threshold=2.0)
    planar = singid.Robot.catalog("planar2r")
    with pytest.raises(singid.InvalidParameterError, match="task"):
        planar.find_singularities(samples=10, task="full")
