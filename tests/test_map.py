"""Singular curves of ``singid map`` (``singid.slices``) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

import singid
from singid import slices
from singid.cli import main

# UR5 DH (catalog doc comment): a2, a3 (metres) and d5.
A2, A3, D5 = -0.425, -0.39225, 0.09465
# The slice of joints 3 and 5 through the stretched pose: joint3 = 0 is both the elbow and, to
# within 0.0017 rad, the shoulder set, so det J changes sign twice inside one grid cell and
# keeps its sign across it.
BASE = np.array([0.0, -1.57, 0.0, -1.57, 0.0, 0.0])
ELBOW, WRIST = 2, 4  # joint3 and joint5, 0-based


def shoulder_roots(theta2: float, theta4: float) -> np.ndarray:
    """theta3 where a2 c2 + a3 c23 + d5 s234 = 0 (the UR5 shoulder set), in (-π, π]."""
    p = A3 * np.cos(theta2) + D5 * np.sin(theta2 + theta4)
    q = -A3 * np.sin(theta2) + D5 * np.cos(theta2 + theta4)
    r = A2 * np.cos(theta2)
    phi, rho = np.arctan2(q, p), np.hypot(p, q)
    roots = phi + np.array([1.0, -1.0]) * np.arccos(-r / rho)
    return np.sort((roots + np.pi) % (2 * np.pi) - np.pi)


def fk_displacement(robot: singid.Robot, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """[Δp; rotation vector of R1 R0ᵀ] from q0 to q1, base frame."""
    t0, t1 = robot.fk(q0), robot.fk(q1)
    dr = t1[:3, :3] @ t0[:3, :3].T
    angle = np.arccos(np.clip((np.trace(dr) - 1.0) / 2.0, -1.0, 1.0))
    axis = np.array([dr[2, 1] - dr[1, 2], dr[0, 2] - dr[2, 0], dr[1, 0] - dr[0, 1]])
    w = axis * (angle / (2.0 * np.sin(angle))) if angle > 1e-12 else axis / 2.0
    return np.concatenate([t1[:3, 3] - t0[:3, 3], w])


@pytest.fixture(scope="module")
def ur5_slice() -> slices.SliceSingularities:
    robot = singid.Robot.catalog("ur5")
    grid = np.linspace(-np.pi, np.pi, 60)
    return slices.slice_singularities(robot, BASE, ELBOW, WRIST, grid, grid, {})


def test_the_shoulder_is_near_the_elbow_in_this_slice():
    # The premise of the slice, from the closed form alone.
    roots = shoulder_roots(BASE[1], BASE[3])
    assert 0.0 < -roots[0] < 0.002
    robot = singid.Robot.catalog("ur5")
    grid = np.linspace(-np.pi, np.pi, 60)
    q = slices.configurations(BASE, ELBOW, WRIST, grid[29:31], np.full(2, 0.3))
    det = np.linalg.det(robot.jacobian(q))
    assert grid[29] < roots[0] < 0.0 < grid[30]
    assert np.sign(det[0]) == np.sign(det[1])  # no sign change across the cell


def test_elbow_and_wrist_lines_are_found_located_and_classified(ur5_slice):
    lines = {
        (c.joint, round(float(c.value), 6)): c for c in ur5_slice.curves if c.joint is not None
    }
    elbow = lines[(ELBOW, 0.0)]
    wrist = lines[(WRIST, 0.0)]
    # Located: the closed forms are sin(theta3) = 0 and sin(theta5) = 0.
    assert abs(elbow.value) < 1e-9
    assert abs(wrist.value) < 1e-9
    assert np.all(np.abs(elbow.points[:, 0]) < 1e-9)
    assert np.all(np.abs(wrist.points[:, 1]) < 1e-9)
    # Classified: the elbow a fold, the wrist a self-motion, away from where they cross (and
    # from theta5 = ±π and theta3 = ±π, where two sets meet: corank 2).
    away = np.abs(np.sin(elbow.points[:, 1])) > 0.1
    assert {c for c, a in zip(elbow.classes, away) if a} == {"fold"}
    away = np.abs(np.sin(wrist.points[:, 0])) > 0.1
    assert {c for c, a in zip(wrist.classes, away) if a} == {"self_motion"}
    # And the core agrees point by point.
    robot = singid.Robot.catalog("ur5")
    for curve in (elbow, wrist):
        for k in range(0, len(curve.points), 7):
            q = slices.configurations(
                BASE, ELBOW, WRIST, curve.points[k : k + 1, 0], curve.points[k : k + 1, 1]
            )
            assert robot.analyze(q[0]).classification == curve.classes[k]


def test_the_shoulder_curve_beside_the_elbow_is_found_from_the_valley(ur5_slice):
    root = shoulder_roots(BASE[1], BASE[3])[0]
    valley = [c for c in ur5_slice.curves if c.source == "valley"]
    assert len(valley) == 1
    points = valley[0].points
    # One point per grid row away from the wrist lines, each on the closed form.
    assert len(points) >= 50
    assert np.max(np.abs(points[:, 0] - root)) < 1e-8
    assert set(valley[0].classes) == {"fold"}
    assert len(ur5_slice.not_located) == 0


def test_no_sign_change_curve_is_a_family_line_twice(ur5_slice):
    for curve in ur5_slice.curves:
        if curve.source == "sign change":
            assert np.max(np.abs(curve.points[:, 1])) > 1e-6  # theta5 = 0 is drawn once


def test_arrows_leave_toward_f(ur5_slice):
    robot = singid.Robot.catalog("ur5")
    folds = [e for e in ur5_slice.escapes if e.classification == "fold"]
    assert len(folds) >= 6
    t = 1e-3
    for escape in folds:
        assert escape.order == 2
        assert np.hypot(escape.qdot[ELBOW], escape.qdot[WRIST]) > 0  # an arrow in the plane
        for sign in (1.0, -1.0):
            q1 = escape.q + sign * t * escape.qdot + 0.5 * t * t * escape.qddot
            moved = fk_displacement(robot, escape.q, q1) @ escape.direction
            # d = ½ t² along f (magnitude 1), independent of fk's other rows.
            assert moved == pytest.approx(0.5 * t * t, rel=0.05)
        analysis = robot.analyze(escape.q)
        np.testing.assert_allclose(escape.direction, analysis.feasible_direction)
        a = analysis.A_unit
        assert isinstance(a, float)
        np.testing.assert_allclose(escape.direction, np.sign(a) * analysis.direction)


def test_an_exact_double_root_is_seen_through_the_search():
    # theta2 = theta4 = -π/2: the shoulder and elbow sets coincide on theta3 = 0, det J ∝ s3² s5
    # and no sign change exists at any resolution.
    base = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])
    robot = singid.Robot.catalog("ur5")
    fine = np.linspace(-0.01, 0.01, 41)
    q = slices.configurations(base, ELBOW, WRIST, fine, np.full_like(fine, 0.3))
    det = np.linalg.det(robot.jacobian(q))
    assert np.all(det[np.abs(fine) > 1e-9] <= 0) or np.all(det[np.abs(fine) > 1e-9] >= 0)
    grid = np.linspace(-np.pi, np.pi, 40)
    found = slices.slice_singularities(robot, base, ELBOW, WRIST, grid, grid, {})
    elbow = [c for c in found.curves if c.joint == ELBOW and abs(c.value) < 1e-9]
    assert len(elbow) == 1
    away = np.abs(np.sin(elbow[0].points[:, 1])) > 0.1
    classes = {c for c, a in zip(elbow[0].classes, away) if a}
    assert classes == {"higher_corank"}  # two sets at once: rank lost twice


def test_map_draws_both_curves_with_arrowheads(tmp_path, monkeypatch, capsys):
    matplotlib = pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    figures = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figures.append(fig))
    out = tmp_path / "ur5.png"
    argv = ["map", "--robot", "ur5", "--joints", "3,5", "--q", "0,-1.57,0,-1.57,0,0"]
    assert main([*argv, "--out", str(out), "--resolution", "60"]) == 0
    text = capsys.readouterr().out
    assert "line joint3 = 0 (singularity search): fold" in text
    assert "line joint5 = 0 (singularity search): higher_corank, self_motion" in text
    (figure,) = figures
    ax = figure.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"fold", "self_motion", "higher_corank"} <= set(labels)
    assert any(label.startswith("escape toward") for label in labels)
    quivers = [c for c in ax.collections if isinstance(c, matplotlib.quiver.Quiver)]
    assert len(quivers) == 1
    assert quivers[0].headlength > 0
    assert quivers[0].N >= 12  # two arrows per fold point
    close(figure)
    assert out.stat().st_size > 10_000


def test_a_redundant_arm_has_no_det_and_gets_the_ratio_grid():
    robot = singid.Robot.catalog("panda")
    base = np.array([0.3, 0.4, 0.5, -1.57, 0.7, 0.8, 0.9])
    xs = np.linspace(-2.5, -0.1, 25)
    ys = np.linspace(0.1, 3.0, 20)
    found = slices.slice_singularities(robot, base, 3, 5, xs, ys, {})
    assert found.ratio.shape == (len(ys), len(xs))
    gx, gy = np.meshgrid(xs, ys)
    q = slices.configurations(base, 3, 5, gx.ravel(), gy.ravel())
    sigma = np.linalg.svd(robot.jacobian(q), compute_uv=False)
    np.testing.assert_allclose(
        found.ratio.ravel(), sigma[:, -1] / sigma[:, 0], rtol=1e-9, atol=1e-14
    )
    assert all(c.source in ("family", "grid") for c in found.curves)
