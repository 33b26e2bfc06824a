"""singid.Servo, singid.simulate and singid.baselines, judged on integrated motion."""

from __future__ import annotations

import numpy as np
import pytest

import singid
from singid import baselines

ELBOW = np.array([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
WRIST = np.array([0.3, -1.0, 0.7, 0.4, 0.0, 0.2])
REGULAR = np.array([0.3, -1.1, 0.9, 0.4, 1.1, 0.2])
DT = 0.002


@pytest.fixture(scope="module")
def ur5() -> singid.Robot:
    return singid.Robot.catalog("ur5")


def along(sim: singid.simulation.Simulation, direction: np.ndarray) -> np.ndarray:
    return sim.displacement() @ (direction / np.linalg.norm(direction))


def test_regular_step_is_the_exact_inverse(ur5):
    servo = singid.Servo(ur5)
    v = np.array([0.01, -0.02, 0.03, 0.1, 0.0, -0.1])
    step = servo.step(REGULAR, v, DT)
    assert step.status == "tracking"
    exact = np.linalg.solve(ur5.jacobian(REGULAR), v)
    assert np.linalg.norm(step.qdot - exact) <= 1e-12 * np.linalg.norm(exact)


def test_fold_toward_f_moves_and_baselines_stall(ur5):
    f = ur5.analyze(ELBOW).feasible_direction
    twist = 0.05 * f
    sim = singid.simulate(singid.Servo(ur5, max_joint_speed=np.pi), ELBOW, twist, 1.0, DT)
    moved = along(sim, f)
    assert moved[-1] >= 0.8 * 0.05 * 1.0
    assert sim.times[np.argmax(moved >= 0.01)] <= 0.5
    assert "escaping" in sim.statuses
    assert np.abs(sim.qdot).max() <= np.pi * (1 + 1e-12)
    for resolver in (
        baselines.PseudoInverse(ur5),
        baselines.DampedLeastSquares(ur5),
        baselines.MoveItServoRule(ur5),
    ):
        stalled = singid.simulate(resolver, ELBOW, twist, 0.2, DT)
        assert abs(along(stalled, f)[-1]) < 1e-6


def test_fold_toward_minus_f_is_blocked(ur5):
    f = ur5.analyze(ELBOW).feasible_direction
    sim = singid.simulate(singid.Servo(ur5), ELBOW, -0.05 * f, 1.0, DT)
    assert along(sim, -f).max() <= 1e-3
    assert set(sim.statuses) == {"blocked"}
    assert np.abs(sim.qdot).max() < 1.0
    step = singid.Servo(ur5).step(ELBOW, -0.05 * f, DT)
    np.testing.assert_allclose(step.details["direction"], -f, atol=1e-9)


def test_wrist_self_motion_reconfigures_with_the_tool_at_rest(ur5):
    u = ur5.analyze(WRIST).direction
    for side in (1.0, -1.0):
        sim = singid.simulate(singid.Servo(ur5), WRIST, 0.05 * side * u, 2.0, DT)
        moved = along(sim, side * u)
        assert moved[-1] >= 0.5 * 0.1
        assert sim.times[np.argmax(moved >= 0.01)] <= 1.0
        reconfiguring = [k for k, s in enumerate(sim.statuses) if s == "reconfiguring"]
        assert reconfiguring
        # While the wrist reconfigures (command misaligned), the tool stays put.
        first = reconfiguring[: len(reconfiguring) // 2]
        disp = sim.displacement()[first]
        assert np.abs(disp[:, :3]).max() < 1e-3
        assert np.abs(disp[:, 3:]).max() < 1e-2


def test_simulation_records_what_the_tool_did(ur5):
    servo = singid.Servo(ur5)
    v = np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    sim = singid.simulate(servo, REGULAR, v, 0.1, DT)
    assert sim.q.shape == (51, 6)
    assert sim.qdot.shape == (50, 6)
    assert sim.positions.shape == (51, 3)
    assert sim.rotations.shape == (51, 3, 3)
    np.testing.assert_allclose(sim.achieved, sim.commanded, atol=1e-12)
    # Euler steps of the exact rate: the tool rises 2 mm, to first order in dt.
    assert abs(sim.displacement()[-1, 2] - 0.002) < 1e-5
    moving = singid.simulate(servo, REGULAR, lambda t, q: v * (t < 0.05), 0.1, DT)
    assert np.all(moving.commanded[25:] == 0.0)


def test_bad_input_is_named(ur5):
    servo = singid.Servo(ur5)
    with pytest.raises(singid.NonFiniteError, match="twist"):
        servo.step(REGULAR, [np.nan, 0, 0, 0, 0, 0], DT)
    with pytest.raises(singid.ShapeError, match="twist"):
        servo.step(REGULAR, [0.0] * 5, DT)
    with pytest.raises(singid.InvalidParameterError, match="dt"):
        servo.step(REGULAR, [0.0] * 6, 0.0)
    with pytest.raises(singid.NonFiniteError, match="joint rate"):
        servo.step(REGULAR, [1.7e308, -1.7e308, 1e308, 0, 0, 1e308], DT)
    with pytest.raises(singid.InvalidParameterError, match="max_joint_speed"):
        singid.Servo(ur5, max_joint_speed=-1.0)
    with pytest.raises(singid.ShapeError, match="max_joint_acceleration"):
        singid.Servo(ur5, max_joint_acceleration=[1.0, 2.0])
    with pytest.raises(TypeError):
        singid.Servo(ur5, unknown_option=1.0)  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="dt"):
        singid.simulate(servo, REGULAR, [0.0] * 6, 1.0, -1.0)
