"""The identification algorithm from Python: analyze, escape, feasible_acceleration, classify.

Checked against closed forms (THEORY.md §8), NumPy's SVD, finite differences of ``fk`` and the
single-configuration path.
"""

from __future__ import annotations

import numpy as np
import pytest

import singid

UR5_ELBOW = np.array([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
UR5_WRIST = np.array([0.3, -1.0, 0.7, 0.4, 0.0, 0.2])
UR5_REGULAR = np.array([0.1, -1.2, 1.3, 0.3, 0.9, -0.4])


@pytest.fixture(scope="module")
def ur5() -> singid.Robot:
    return singid.Robot.catalog("ur5")


def test_paper_closed_form_of_a() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        a2, d4 = rng.uniform(0.1, 1.0, 2)
        eps = rng.choice([-1, 1])
        robot = singid.Robot.catalog("paper", a1=rng.uniform(0, 0.3), a2=a2, d4=d4)
        q = rng.uniform(-1, 1, 6)
        q[2] = eps * np.pi / 2
        analysis = robot.analyze(q, partition=["theta2"])
        z3 = robot.joint_frames(q)[3][:3, 2]
        orientation = np.sign(analysis.direction[:3] @ z3)
        expected = -a2 * eps * (d4 + a2 * eps) / d4
        assert analysis.classification == "fold"
        assert analysis.partition == ["theta2"]
        assert orientation * analysis.A == pytest.approx(expected, rel=1e-9)


def test_paper_a2_equal_d4_is_two_sided_not_infeasible() -> None:
    robot = singid.Robot.catalog("paper", a2=0.4, d4=0.4)
    q = np.array([0.1, 0.5, -np.pi / 2, 0.3, 0.8, -0.2])
    analysis = robot.analyze(q, partition=[1])
    assert analysis.classification == "two_sided"
    assert analysis.two_sided_cause == "third_order"
    third = analysis.third_order
    assert third is not None
    assert np.linalg.norm(third["c"]) > 1e3 * analysis.zero_tolerance


def test_ur5_elbow_fold_wrist_two_sided_regular(ur5: singid.Robot) -> None:
    elbow = ur5.analyze(UR5_ELBOW)
    assert elbow.classification == "fold"
    assert elbow.corank == 1
    assert elbow.rank == 5
    f = elbow.feasible_direction
    assert f is not None
    # f = sign(A) u, whatever sign the SVD gave u.
    assert np.allclose(f, np.sign(elbow.A) * elbow.direction)
    assert elbow.A_unit == pytest.approx(elbow.A / np.sum(elbow.N**2), rel=1e-12)
    wrist = ur5.analyze(UR5_WRIST)
    assert wrist.classification == "two_sided"
    regular = ur5.analyze(UR5_REGULAR)
    assert regular.classification == "regular"
    assert regular.A is None
    assert regular.N is None
    assert regular.feasible_direction is None
    # Singular values agree with NumPy's.
    sigma = np.linalg.svd(ur5.jacobian(UR5_REGULAR), compute_uv=False)
    assert np.allclose(regular.singular_values, sigma, rtol=0, atol=1e-13)


def test_m_and_n_invert_k(ur5: singid.Robot) -> None:
    a = ur5.analyze(UR5_ELBOW)
    assert a.K is not None
    assert a.M is not None
    assert a.N is not None
    assert np.allclose(a.K @ a.M, np.eye(5), atol=1e-12)
    assert np.allclose(a.K @ a.N, 0, atol=1e-12)
    assert np.allclose(a.jacobian @ a.N, 0, atol=1e-12)


def test_near_singular_names_the_direction(ur5: singid.Robot) -> None:
    q = UR5_ELBOW.copy()
    q[2] = 2e-3
    a = ur5.analyze(q)
    assert a.classification == "near_singular"
    lost = ur5.analyze(UR5_ELBOW).direction
    assert abs(a.direction @ lost) > 0.99
    assert ur5.analyze(q, threshold=1e-4).classification == "regular"
    assert ur5.analyze(q, rank_rtol=1e-2, threshold=2e-2).classification == "fold"


def d_along(robot: singid.Robot, q0, qdot, qddot, t: float, u) -> float:
    """``d(t) = ∫ uᵀ J(q) q̇ dt`` along ``q(t) = q0 + qdot t + qddot t²/2`` (Simpson's rule)."""
    steps = 200
    tau = np.linspace(0.0, t, steps + 1)
    q = q0 + np.outer(tau, qdot) + 0.5 * np.outer(tau * tau, qddot)
    rates = qdot + np.outer(tau, qddot)
    integrand = np.einsum("r,trj,tj->t", u, robot.jacobian(q), rates)
    weights = np.ones(steps + 1)
    weights[1:-1:2] = 4.0
    weights[2:-1:2] = 2.0
    return float(weights @ integrand * (t / steps) / 3.0)


def test_escape_moves_the_tool_to_the_predicted_side(ur5: singid.Robot) -> None:
    analysis = ur5.analyze(UR5_ELBOW)
    assert analysis.classification == "fold"
    f = analysis.feasible_direction
    assert f is not None
    out = ur5.escape(UR5_ELBOW, f, 1.0)
    assert out.feasible
    assert out.order == 2
    for t in (1e-2, 1e-3):
        moved = d_along(ur5, UR5_ELBOW, out.qdot, out.qddot, t, f)
        assert moved / (0.5 * t * t) == pytest.approx(1.0, rel=20 * t)
    back = ur5.escape(UR5_ELBOW, -f, 1.0)
    assert back.feasibility == "infeasible"
    with pytest.raises(singid.NotSingularError, match="not singular"):
        ur5.escape(UR5_REGULAR, f)
    with pytest.raises(singid.ShapeError, match="direction"):
        ur5.escape(UR5_ELBOW, [1.0, 0.0])
    with pytest.raises(singid.InvalidParameterError, match="magnitude"):
        ur5.escape(UR5_ELBOW, np.ones(6), magnitude=-1.0)


def test_two_sided_escape_leaves_toward_both_sides(ur5: singid.Robot) -> None:
    analysis = ur5.analyze(UR5_WRIST)
    u = analysis.direction
    for sign in (1.0, -1.0):
        out = ur5.escape(UR5_WRIST, sign * u, 1.0)
        assert out.feasible
        assert out.order == 3
        assert np.sign(out.predicted) == sign
        t = 2e-3
        moved = d_along(ur5, UR5_WRIST, out.qdot, out.qddot, t, u)
        assert moved / (t**3 / 6) == pytest.approx(out.predicted, rel=1e-2)


def test_feasible_acceleration_roots_satisfy_the_quadratic(ur5: singid.Robot) -> None:
    ydot = np.array([0.1, -0.2, 0.05, 0.3, 0.0])
    analysis = ur5.analyze(UR5_ELBOW)
    ((b, c),) = analysis.coefficients(ydot)
    a = analysis.A
    for target in (0.5, -0.5):
        roots = ur5.feasible_acceleration(UR5_ELBOW, ydot, target)
        assert roots.coefficients == pytest.approx((a, b[0], c))
        for x in roots.roots:
            assert a * x * x + b[0] * x + c == pytest.approx(target, abs=1e-9)
        assert roots.joint_rates.shape == (len(roots.roots), 6)
    # Far side of the fold at rest in the regular directions: no real root.
    far = -np.sign(a) * 1.0
    assert not ur5.feasible_acceleration(UR5_ELBOW, np.zeros(5), far).feasible


def test_forced_partition_errors(ur5: singid.Robot) -> None:
    with pytest.raises(singid.InvalidParameterError, match="partition"):
        ur5.analyze(UR5_ELBOW, partition=[0, 1])
    with pytest.raises(singid.UnknownJointError, match="nope"):
        ur5.analyze(UR5_ELBOW, partition=["nope"])
    a = ur5.analyze(UR5_ELBOW)
    assert a.N is not None
    zero_rows = [j for j in range(6) if abs(a.N[j, 0]) < 1e-12]
    assert zero_rows, "the elbow null motion leaves some joint still"
    with pytest.raises(singid.SingularPartitionError):
        ur5.analyze(UR5_ELBOW, partition=[zero_rows[0]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"threshold": 0.0}, "threshold"),
        ({"threshold": 2.0}, "threshold"),
        ({"rank_rtol": -1.0}, "rank_rtol"),
        ({"task": "elbow"}, "task"),
        ({"task": [0, 9]}, "row 9"),
    ],
)
def test_bad_options_are_typed_errors(ur5: singid.Robot, kwargs: dict, match: str) -> None:
    with pytest.raises(singid.InvalidParameterError, match=match):
        ur5.analyze(UR5_ELBOW, **kwargs)


def configurations(robot: singid.Robot, count: int, seed: int) -> np.ndarray:
    """Random configurations, a quarter put on the elbow and wrist sets, a quarter near them."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, robot.dof))
    quarter = count // 4
    q[:quarter, 2] = 0.0
    q[quarter : 2 * quarter, 4] = 0.0
    q[2 * quarter : 3 * quarter, 2] = rng.choice([-1, 1], quarter) * 10 ** rng.uniform(
        -5, -1.5, quarter
    )
    return q


def test_classify_matches_numpy_svd_on_1e5_configurations(ur5: singid.Robot) -> None:
    q = configurations(ur5, 100_000, 0)
    out = ur5.classify(q)
    sigma = np.linalg.svd(ur5.jacobian(q), compute_uv=False)
    assert np.all(np.abs(out["sigma_min"] - sigma[:, -1]) <= 1e-12 * sigma[:, 0])
    codes = out["class"]
    ratio = sigma[:, -1] / sigma[:, 0]
    # The class boundaries are those of the documented tolerances.
    assert np.all((codes == 0) == (ratio > 1e-2))
    assert np.all((codes >= 2) == (ratio <= 1e-4))
    names = singid.CLASS_NAMES
    seen = {names[c] for c in np.unique(codes)}
    assert {"regular", "near_singular", "fold", "two_sided"} <= seen


def test_classify_matches_analyze_on_1e5_configurations(ur5: singid.Robot) -> None:
    q = configurations(ur5, 100_000, 1)
    out = ur5.classify(q)
    for i, qi in enumerate(q):
        a = ur5.analyze(qi)
        assert out["class"][i] == a.class_code
        assert out["corank"][i] == a.corank
        assert abs(out["sigma_min"][i] - a.sigma_min) <= 1e-12 * a.singular_values[0]
        f = a.feasible_direction
        if f is not None:
            assert np.allclose(out["feasible_direction"][i], f, atol=1e-9)


def test_classify_layouts_and_threads(ur5: singid.Robot) -> None:
    q = configurations(ur5, 4000, 2)
    reference = ur5.classify(q, threads=1)
    for variant in (np.asfortranarray(q), np.repeat(q, 2, axis=0)[::2], q.tolist()):
        got = ur5.classify(variant, threads=2)
        for key, value in reference.items():
            np.testing.assert_array_equal(got[key], value)
    assert reference["feasible_direction"].shape == (4000, 6)
    assert reference["class"].dtype == np.uint8


def test_classify_bad_input(ur5: singid.Robot) -> None:
    q = np.zeros((5, 6))
    q[3, 2] = np.nan
    with pytest.raises(singid.NonFiniteError, match="configuration 3"):
        ur5.classify(q)
    with pytest.raises(singid.ShapeError, match=r"\(N, 6\)"):
        ur5.classify(np.zeros((5, 5)))
    with pytest.raises(singid.ShapeError):
        ur5.classify(np.zeros(6))
    with pytest.raises(singid.InvalidParameterError, match="threads"):
        ur5.classify(np.zeros((2, 6)), threads=0)
    empty = ur5.classify(np.zeros((0, 6)))
    assert empty["class"].shape == (0,)


def test_paper_reproduction_script_agrees_with_the_closed_forms() -> None:
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "scripts" / "reproduce_paper.py"
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, check=True
    ).stdout
    worst = float(out.split("and the paper's:")[1].split()[0])
    assert worst < 1e-9
    assert "no feasible path" in out
    assert "both sides" in out
    assert "wrist branch (theta5 = 0, not worked out in the paper): two_sided" in out
