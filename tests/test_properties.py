"""Property tests with Hypothesis on random DH robots.

FK of a concatenated chain composes; the class and feasible direction do not depend on where
the base stands; and at numerically located singular configurations ``A_unit`` matches the
fibre check of THEORY.md §4 (integrated motion, no Hessian involved).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import singid

lengths = st.floats(0.1, 1.0)
angles = st.floats(-np.pi, np.pi)


def rows(n: int):
    return st.tuples(
        st.lists(lengths, min_size=n, max_size=n),  # a
        st.lists(st.sampled_from([0.0, np.pi / 2, -np.pi / 2]) | angles, min_size=n, max_size=n),
        st.lists(st.floats(-0.5, 0.5), min_size=n, max_size=n),  # d
        st.lists(angles, min_size=n, max_size=n),  # theta offsets
    )


def robot_from(table, types: str) -> singid.Robot:
    a, alpha, d, theta = (np.array(x) for x in table)
    return singid.Robot.from_dh(a, alpha, d, theta, joint_types=types)


@given(
    st.integers(1, 4).flatmap(lambda n: st.tuples(rows(n), st.text("RP", min_size=n, max_size=n))),
    st.integers(1, 3).flatmap(lambda n: st.tuples(rows(n), st.text("RP", min_size=n, max_size=n))),
    st.lists(angles, min_size=7, max_size=7),
)
def test_fk_of_a_concatenated_chain_composes(first, second, q):
    (t1, k1), (t2, k2) = first, second
    a, b = robot_from(t1, k1), robot_from(t2, k2)
    joined = robot_from([x + y for x, y in zip(t1, t2)], k1 + k2)
    q = np.array(q[: a.dof + b.dof])
    expected = a.fk(q[: a.dof]) @ b.fk(q[a.dof :])
    np.testing.assert_allclose(joined.fk(q), expected, atol=1e-12)


def rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def locate_singularity(robot: singid.Robot, q: np.ndarray, task: str) -> np.ndarray | None:
    """Newton steps on σ_min: q ← q − σ_min g/‖g‖², g_k = u_mᵀ ∂J/∂q_k v_m (task rows)."""
    rows_of = {"position": slice(0, 3), "full": slice(0, 6)}[task]
    for _ in range(60):
        jac = robot.jacobian(q)[rows_of]
        u, s, vt = np.linalg.svd(jac)
        if s[-1] < 1e-13 * s[0]:
            return q
        h = robot.hessian(q)[:, rows_of, :]
        g = np.einsum("r,krj,j->k", u[:, -1], h, vt[-1])
        gg = g @ g
        if gg < 1e-20:
            return None
        q = q - s[-1] * g / gg
    return None


def fibre_a(robot: singid.Robot, q0: np.ndarray, task: str, s: float, u: np.ndarray) -> float:
    """(d(s) + d(−s))/s² along ``u`` on the fibre of THEORY.md §4, integrated with RK4 (U frozen
    at q0)."""
    rows_of = {"position": slice(0, 3), "full": slice(0, 6)}[task]
    u_full, _, vt = np.linalg.svd(robot.jacobian(q0)[rows_of])
    u_r = u_full[:, :-1]

    def tangent(q: np.ndarray, previous: np.ndarray) -> np.ndarray:
        null = np.linalg.svd(u_r.T @ robot.jacobian(q)[rows_of])[2][-1]
        return null if null @ previous >= 0 else -null

    def d_of(sign: float) -> float:
        steps = 40
        h = sign * s / steps
        q, t_prev, d = q0.copy(), vt[-1], 0.0
        for _ in range(steps):
            k1 = tangent(q, t_prev)
            k2 = tangent(q + 0.5 * h * k1, k1)
            k3 = tangent(q + 0.5 * h * k2, k2)
            k4 = tangent(q + h * k3, k3)
            rate = lambda qq, kk: u @ robot.jacobian(qq)[rows_of] @ kk  # noqa: E731
            d += (
                h
                / 6
                * (
                    rate(q, k1)
                    + 2 * rate(q + 0.5 * h * k1, k2)
                    + 2 * rate(q + 0.5 * h * k2, k3)
                    + rate(q + h * k3, k4)
                )
            )
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t_prev = k4
        return d  # ∫ uᵀJ q' ds from 0 to ±s along the curve oriented by +N

    return (d_of(1.0) + d_of(-1.0)) / s**2


@settings(max_examples=15)
@given(
    st.sampled_from([("position", "RRR"), ("full", "RRRRRR")]).flatmap(
        lambda case: st.tuples(
            st.just(case), rows(len(case[1])), st.lists(angles, min_size=6, max_size=6)
        )
    )
)
def test_a_unit_matches_the_fibre_check(case):
    (task, types), table, q = case
    robot = robot_from(table, types)
    q0 = locate_singularity(robot, np.array(q[: robot.dof]), task)
    assume(q0 is not None)
    analysis = robot.analyze(q0, task=task)
    assume(analysis.corank == 1 and analysis.rank == robot.dof - 1)
    a_unit = float(analysis.A_unit)
    assume(abs(a_unit) > 1e-3)
    measured = fibre_a(robot, q0, task, 1e-2, analysis.direction)
    assert measured == np.float64(measured)
    assert abs(measured - a_unit) <= 1e-3 * max(1.0, abs(a_unit)), (measured, a_unit)
    if analysis.classification == "fold":
        f = analysis.feasible_direction
        assert f is not None
        assert np.sign(f @ analysis.direction) == np.sign(a_unit)


@settings(max_examples=15)
@given(
    rows(6),
    st.lists(angles, min_size=6, max_size=6),
    st.tuples(angles, angles, angles),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_class_and_direction_follow_the_base(table, q, euler, shift):
    robot = robot_from(table, "RRRRRR")
    q0 = locate_singularity(robot, np.array(q), "full")
    assume(q0 is not None)
    before = robot.analyze(q0)
    assume(before.corank == 1)
    base = np.eye(4)
    base[:3, :3] = rotation(*euler)
    base[:3, 3] = shift
    after = robot.with_base(base).analyze(q0)
    assert after.classification == before.classification
    if before.feasible_direction is not None:
        rot = np.kron(np.eye(2), base[:3, :3])
        assert after.feasible_direction is not None
        np.testing.assert_allclose(
            after.feasible_direction, rot @ before.feasible_direction, atol=1e-8
        )
