"""The worked examples in examples/: run as scripts, small, and judged on what they produce."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import singid

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

# UR5, standard DH (the catalog's doc comment): Rz(theta) Tz(d) Tx(a) Rx(alpha).
UR5_D = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
UR5_A = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
UR5_ALPHA = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]


def ur5_fk(q: np.ndarray) -> np.ndarray:
    """Tool pose of the UR5 from its DH table, with numpy alone."""
    t = np.eye(4)
    for theta, d, a, alpha in zip(q, UR5_D, UR5_A, UR5_ALPHA):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    return t


def task_displacement(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """[Δp; rotation vector of R1 R0ᵀ] of the UR5 tool from q0 to q1."""
    t0, t1 = ur5_fk(q0), ur5_fk(q1)
    r = t1[:3, :3] @ t0[:3, :3].T
    angle = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    scale = angle / (2.0 * np.sin(angle)) if angle > 1e-12 else 0.5
    return np.concatenate([t1[:3, 3] - t0[:3, 3], scale * axis])


def run_example(name: str, out: Path, *args: str) -> str:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--out", str(out), *args],
        capture_output=True,
        text=True,
        env=env,
        check=False,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_the_numpy_fk_is_the_catalog_ur5():
    robot = singid.Robot.catalog("ur5")
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, 6)
    np.testing.assert_allclose(ur5_fk(q), robot.fk(q), atol=1e-12)


def test_servo_example_leaves_the_stretched_pose_toward_f(tmp_path):
    pytest.importorskip("matplotlib")
    out = run_example("servo_out_of_stretch.py", tmp_path, "--duration", "0.5")
    assert (tmp_path / "servo_out_of_stretch.png").stat().st_size > 10_000
    data = np.load(tmp_path / "servo_out_of_stretch.npz")
    f, servo_q, dls_q = data["f"], data["servo_q"], data["dls_q"]
    start = servo_q[0]
    assert abs(np.sin(start[2])) < 1e-12  # joint3 = 0: the stretched elbow
    # f is, up to its sign, numpy's left singular vector of the lost direction.
    jac = singid.Robot.catalog("ur5").jacobian(start)
    u = np.linalg.svd(jac)[0][:, -1]
    assert abs(abs(float(u @ f)) - 1.0) < 1e-9
    along = task_displacement(start, servo_q[-1]) @ f
    assert along >= 0.01  # at least 1 cm along the command, by the DH table
    assert along <= 0.05 * 0.5 * 1.001  # and no more than commanded (5 cm/s for 0.5 s)
    # Damped least squares, first order, gives the lost direction no rate: it stays.
    assert abs(task_displacement(start, dls_q[-1]) @ f) < 1e-3
    assert "mm along f" in out


def test_scan_example_finds_the_singular_cells(tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("dask")
    points = 9
    out = run_example("scan_workspace.py", tmp_path, "--points", str(points), "--chunks", "200")
    assert "729 configurations in 4 blocks" in out
    assert (tmp_path / "scan_workspace.png").stat().st_size > 10_000
    data = np.load(tmp_path / "scan_workspace.npz")
    singular = data["singular"]
    fractions = dict(zip(data["class_names"].tolist(), data["fractions"].tolist()))
    assert sum(fractions.values()) == pytest.approx(1.0)
    # The grid, rebuilt here, and its singular cells from the closed form of the UR5's
    # det J ∝ s3 s5 (a2 c2 + a3 c23 + d5 s234).
    line = np.linspace(-np.pi, np.pi, points)
    mesh = np.meshgrid(line, line, line, indexing="ij")
    q = np.zeros((points**3, 6))
    q[:, 1], q[:, 2], q[:, 4] = (m.ravel() for m in mesh)
    q[:, 3] = 0.4
    t2, t3, t4, t5 = q[:, 1], q[:, 2], q[:, 3], q[:, 4]
    shoulder = UR5_A[1] * np.cos(t2) + UR5_A[2] * np.cos(t2 + t3) + UR5_D[4] * np.sin(t2 + t3 + t4)
    closed_form = (
        (np.abs(np.sin(t3)) < 1e-9) | (np.abs(np.sin(t5)) < 1e-9) | (np.abs(shoulder) < 1e-9)
    )
    assert closed_form.sum() > 0
    np.testing.assert_array_equal(np.unique(singular, axis=0), np.unique(q[closed_form], axis=0))
    # Each also singular by numpy's SVD of the Jacobian.
    sigma = np.linalg.svd(singid.Robot.catalog("ur5").jacobian(singular), compute_uv=False)
    assert np.all(sigma[:, -1] <= 1e-10 * sigma[:, 0])
    singular_share = sum(v for k, v in fractions.items() if k not in ("regular", "near_singular"))
    assert singular_share == pytest.approx(closed_form.mean())
