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
UR5_UPRIGHT = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])
THIRD_ORDER_KEYS = {"direction", "c", "T0", "w0", "kappa", "kappa_tolerance"}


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


def test_paper_a2_equal_d4_is_a_self_motion() -> None:
    # THEORY.md §6, §8: the wrist centre on the theta2 axis. The mixed term c does not vanish,
    # but the fibre's cubic coefficient kappa does, and the fibre is a self-motion: the paper's
    # "no feasible path" holds locally; both sides open after turning theta2 by a quarter turn
    # with the tool at rest.
    robot = singid.Robot.catalog("paper", a2=0.4, d4=0.4)
    q = np.array([0.1, 0.5, -np.pi / 2, 0.3, 0.8, -0.2])
    analysis = robot.analyze(q, partition=[1])
    assert analysis.classification == "self_motion"
    assert analysis.class_code == singid.CLASS_NAMES.index("self_motion") == 6
    assert analysis.two_sided_cause is None
    assert analysis.feasible_direction is None
    assert analysis.cone is None
    third = analysis.third_order
    assert third is not None
    assert set(third) == THIRD_ORDER_KEYS
    assert analysis.zero_tolerance is not None
    assert np.linalg.norm(third["c"]) > 1e3 * analysis.zero_tolerance
    assert abs(third["kappa"]) <= analysis.zero_tolerance
    tangent = analysis.self_motion_tangent
    assert tangent is not None
    assert tangent.shape == (6,)
    assert np.linalg.norm(tangent) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(analysis.jacobian @ tangent) < 1e-12
    for sign in (1.0, -1.0):
        out = robot.escape(q, sign * analysis.direction, partition=[1])
        assert out.feasibility == "after_reconfiguration"
        assert not out.feasible
        moved = out.reconfiguration
        assert moved is not None
        assert abs(moved["joint_travel"][1]) == pytest.approx(np.pi / 2, abs=1e-6)
        np.testing.assert_allclose(robot.fk(moved["q"]), robot.fk(q), rtol=0, atol=1e-12)


def test_ur5_elbow_fold_wrist_self_motion_regular(ur5: singid.Robot) -> None:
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
    assert wrist.classification == "self_motion"
    assert wrist.class_code == 6
    assert wrist.feasible_direction is None
    assert wrist.two_sided_cause is None
    third = wrist.third_order
    assert third is not None
    assert set(third) == THIRD_ORDER_KEYS
    assert wrist.zero_tolerance is not None
    assert abs(third["kappa"]) <= wrist.zero_tolerance
    # The self-motion: joints 4 and 6 counter-rotate (with 2 and 3), joints 1 and 5 stay.
    tangent = wrist.self_motion_tangent
    assert tangent is not None
    assert np.linalg.norm(wrist.jacobian @ tangent) < 1e-12
    assert abs(tangent[0]) < 1e-12
    assert abs(tangent[4]) < 1e-12
    assert abs(tangent[3]) > 0.1
    assert abs(tangent[5]) > 0.1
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


def d_along(
    robot: singid.Robot, q0, qdot, qddot, t: float, u, qdddot=None, rows=slice(None)
) -> float:
    """``d(t) = ∫ uᵀ J(q) q̇ dt`` along ``q(t) = q0 + qdot t + qddot t²/2 + qdddot t³/6``
    (Simpson's rule), over the task rows ``rows``."""
    steps = 200
    jerk = np.zeros_like(qdot) if qdddot is None else qdddot
    tau = np.linspace(0.0, t, steps + 1)
    q = q0 + np.outer(tau, qdot) + 0.5 * np.outer(tau**2, qddot) + np.outer(tau**3, jerk) / 6
    rates = qdot + np.outer(tau, qddot) + 0.5 * np.outer(tau**2, jerk)
    integrand = np.einsum("r,trj,tj->t", u, robot.jacobian(q)[:, rows, :], rates)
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
    # predicted is measured along the requested direction, whichever sign of u f has.
    np.testing.assert_allclose(out.direction, f / np.linalg.norm(f), atol=1e-15)
    assert out.predicted == pytest.approx(1.0, rel=1e-12)
    for t in (1e-2, 1e-3):
        moved = d_along(ur5, UR5_ELBOW, out.qdot, out.qddot, t, f)
        assert moved / (0.5 * t * t) == pytest.approx(out.predicted, rel=20 * t)
    back = ur5.escape(UR5_ELBOW, -f, 1.0)
    assert back.feasibility == "infeasible"
    with pytest.raises(singid.NotSingularError, match="not singular"):
        ur5.escape(UR5_REGULAR, f)
    with pytest.raises(singid.ShapeError, match="direction"):
        ur5.escape(UR5_ELBOW, [1.0, 0.0])
    with pytest.raises(singid.InvalidParameterError, match="magnitude"):
        ur5.escape(UR5_ELBOW, np.ones(6), magnitude=-1.0)


def test_wrist_escape_is_a_reconfiguration_with_the_tool_at_rest(ur5: singid.Robot) -> None:
    analysis = ur5.analyze(UR5_WRIST)
    assert analysis.classification == "self_motion"
    u = analysis.direction
    pose = ur5.fk(UR5_WRIST)
    for sign in (1.0, -1.0):
        out = ur5.escape(UR5_WRIST, sign * u, 1.0)
        assert out.feasibility == "after_reconfiguration"
        assert not out.feasible
        assert out.order == 1
        np.testing.assert_array_equal(out.qdot, np.zeros(6))
        np.testing.assert_array_equal(out.qdddot, np.zeros(6))
        moved = out.reconfiguration
        assert moved is not None
        assert set(moved) == {
            "q",
            "joint_travel",
            "arc_length",
            "pose_drift",
            "qdot_after",
            "residual_alignment",
            "tangent",
        }
        q_end = moved["q"]
        np.testing.assert_allclose(moved["joint_travel"], q_end - UR5_WRIST, rtol=0, atol=1e-12)
        assert moved["arc_length"] >= np.linalg.norm(moved["joint_travel"]) - 1e-9
        assert np.linalg.norm(moved["joint_travel"]) > 0.1  # a finite reconfiguration
        # The tool stays put along the way, and from the end ±u is tracked, every row exact.
        np.testing.assert_allclose(ur5.fk(q_end), pose, rtol=0, atol=1e-12)
        assert moved["pose_drift"] < 1e-12
        np.testing.assert_allclose(
            ur5.jacobian(q_end) @ moved["qdot_after"], sign * u, rtol=0, atol=1e-12
        )
        assert moved["residual_alignment"] < 1e-9


def cuspidal_arm() -> singid.Robot:
    """The 3R arm of THEORY.md §6 (standard DH rows (θ, d, a, α): (0, 0, 1, −90°),
    (0, 1, 2, 90°), (0, 0, 1.5, 0)), with cusps of its singular surface."""
    return singid.Robot.from_dh(
        [1.0, 2.0, 1.5], [-np.pi / 2, np.pi / 2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]
    )


def on_the_singular_curve(robot: singid.Robot, theta2: float, theta3: float) -> np.ndarray:
    """``[0.3, theta2, θ₃]`` with θ₃ near ``theta3`` on ``det J = 0`` (Newton)."""

    def det(t3: float) -> float:
        return float(np.linalg.det(robot.jacobian([0.3, theta2, t3])[:3]))

    for _ in range(50):
        h = 1e-6
        step = det(theta3) / ((det(theta3 + h) - det(theta3 - h)) / (2 * h))
        theta3 -= step
        if abs(step) < 1e-15:
            break
    return np.array([0.3, theta2, theta3])


def where_a_vanishes(robot: singid.Robot, theta2: float, theta3: float) -> np.ndarray:
    """The point of the singular curve near ``(theta2, theta3)`` where ``A_unit`` vanishes
    (secant method along the curve)."""

    def a_unit(t2: float) -> float:
        value = robot.analyze(on_the_singular_curve(robot, t2, theta3), task="position").A_unit
        assert isinstance(value, float)
        return value

    x0, x1 = theta2 - 1e-3, theta2 + 1e-3
    f0, f1 = a_unit(x0), a_unit(x1)
    for _ in range(40):
        if f1 == f0:
            break
        x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
        f1 = a_unit(x1)
        if abs(x1 - x0) < 1e-14:
            break
    return on_the_singular_curve(robot, x1, theta3)


@pytest.mark.parametrize(
    ("theta2", "theta3", "kappa"), [(-1.37175, -3.00083, 1.0629), (2.26513, 1.15864, 0.9893)]
)
def test_a_cusp_is_two_sided_and_its_escape_leaves_toward_both_sides(
    theta2: float, theta3: float, kappa: float
) -> None:
    robot = cuspidal_arm()
    q = where_a_vanishes(robot, theta2, theta3)
    analysis = robot.analyze(q, task="position")
    assert analysis.classification == "two_sided"
    assert analysis.two_sided_cause == "cusp"
    third = analysis.third_order
    assert third is not None
    assert set(third) == THIRD_ORDER_KEYS
    # |kappa| of THEORY.md §6 (its sign follows the SVD's sign of u).
    assert abs(third["kappa"]) == pytest.approx(kappa, abs=1e-4)
    c, w0 = np.asarray(third["c"]), np.asarray(third["w0"])
    assert third["kappa"] == pytest.approx(third["T0"] + 3 * c @ w0, rel=1e-12)
    u = analysis.direction
    for sign in (1.0, -1.0):
        out = robot.escape(q, sign * u, 1.0, task="position")
        assert out.feasible
        assert out.order == 3
        assert out.reconfiguration is None
        # The jerk along the requested direction (here ±u): positive on both sides.
        assert out.predicted == pytest.approx(1.0, rel=1e-12)
        np.testing.assert_allclose(out.direction, sign * u, atol=1e-15)
        assert np.linalg.norm(out.qdddot) > 0
        t = 2e-3
        moved = d_along(robot, q, out.qdot, out.qddot, t, sign * u, out.qdddot, rows=slice(0, 3))
        assert moved / (t**3 / 6) == pytest.approx(out.predicted, rel=1e-2)


def test_the_cuspidal_arms_impostor_is_a_self_motion() -> None:
    # THEORY.md §6: A changes sign there too, but the tool is on the joint-1 axis.
    robot = cuspidal_arm()
    q = where_a_vanishes(robot, 1.8973, -0.7297)
    analysis = robot.analyze(q, task="position")
    assert analysis.classification == "self_motion"
    tangent = analysis.self_motion_tangent
    assert tangent is not None
    np.testing.assert_allclose(np.abs(tangent), [1.0, 0.0, 0.0], atol=1e-9)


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
    assert {"regular", "near_singular", "fold", "self_motion"} <= seen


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


def test_classify_codes_of_the_wrist_and_the_upright_pose(ur5: singid.Robot) -> None:
    out = ur5.classify(np.array([UR5_WRIST, UR5_UPRIGHT, UR5_ELBOW]))
    np.testing.assert_array_equal(out["class"], [6, 5, 2])
    assert [singid.CLASS_NAMES[c] for c in out["class"]] == [
        "self_motion",
        "higher_corank",
        "fold",
    ]
    np.testing.assert_array_equal(out["corank"], [1, 3, 1])
    np.testing.assert_array_equal(out["feasible_direction"][:2], np.zeros((2, 6)))


def test_the_upright_ur5_has_a_cone_inside_a_half_space(ur5: singid.Robot) -> None:
    # THEORY.md §7: every A_k is indefinite, yet the cone lies strictly inside a half-space.
    analysis = ur5.analyze(UR5_UPRIGHT)
    assert analysis.classification == "higher_corank"
    assert analysis.corank == 3
    assert not hasattr(analysis, "verdicts")
    cone = analysis.cone
    assert isinstance(cone, singid.ReachableCone)
    assert "ReachableCone(corank=3" in repr(cone)
    lost = cone.lost_directions
    assert lost.shape == (6, 3)
    np.testing.assert_allclose(lost.T @ lost, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(analysis.jacobian.T @ lost, 0, atol=1e-12)
    p = cone.null_basis.shape[1]
    assert cone.null_basis.shape == (6, p)
    assert cone.forms.shape == (3, p, p)
    np.testing.assert_allclose(cone.forms, np.transpose(cone.forms, (0, 2, 1)), atol=1e-12)
    assert not cone.is_degenerate
    margin, axis = cone.half_space()
    assert margin == pytest.approx(0.037, abs=2e-3)
    assert axis.shape == (6,)
    assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-9)
    # A per-basis verdict would call every ±u_k two-sided: each form is indefinite.
    for form in cone.forms:
        eigenvalues = np.linalg.eigvalsh(form)
        assert eigenvalues[0] < 0 < eigenvalues[-1]
    coverage = cone.coverage()
    assert 0.1 < coverage < 0.5
    assert cone.coverage(samples=400) == coverage

    # The lost directions' basis is arbitrary (THEORY.md §7): besides its ±u_k, try directions
    # that are second-order images of null rates, inside by construction, and their opposites.
    def image_of(x: np.ndarray) -> np.ndarray:
        return lost @ np.array([x @ form @ x for form in cone.forms])

    rng = np.random.default_rng(3)
    images = [image_of(x) for x in rng.normal(size=(3, p))]
    directions = [sign * lost[:, k] for k in range(3) for sign in (1.0, -1.0)]
    directions += [sign * d / np.linalg.norm(d) for d in images for sign in (1.0, -1.0)]
    # Where it is inside, the null rate is a unit joint rate in the null space of J whose
    # second-order image points along the direction; the escape follows the cone.
    verdicts = set()
    for direction in directions:
        where, null_rate = cone.reach(direction)
        verdicts.add(where)
        out = ur5.escape(UR5_UPRIGHT, direction)
        if where == "inside":
            assert null_rate is not None
            assert np.linalg.norm(null_rate) == pytest.approx(1.0, abs=1e-9)
            assert np.linalg.norm(analysis.jacobian @ null_rate) < 1e-12
            image = image_of(cone.null_basis.T @ null_rate)
            assert image @ direction == pytest.approx(np.linalg.norm(image), rel=1e-6)
            assert out.feasibility == "feasible"
            assert out.order == 2
        else:
            assert null_rate is None
            expected = "infeasible" if where == "outside" else "undecided"
            assert out.feasibility == expected
        # The cone lies in the half-space: nothing inside points against the axis.
        if where == "inside":
            assert direction @ axis > 0
    assert "inside" in verdicts
    assert "outside" in verdicts
    with pytest.raises(singid.ShapeError, match="direction"):
        cone.reach([1.0, 0.0])


def test_the_upright_cone_verdicts_agree_with_a_dense_sampling(ur5: singid.Robot) -> None:
    # An independent check of `reach` (THEORY.md §7): the second-order images Q(x) of 10⁶ unit
    # null rates drawn uniformly on the sphere. Their largest cosine with a direction is a
    # lower bound on the cone's: a direction called outside (cosine under 1 − 1e-5 for every
    # null rate) must not be met closer by a sample; one called inside or undecided must be
    # met within the samples' resolution. The directions are those of `bench_servo.py`: ±u_k
    # and four combinations.
    cone = ur5.analyze(UR5_UPRIGHT).cone
    forms, lost = cone.forms, cone.lost_directions
    p = forms.shape[1]
    x = np.random.default_rng(11).normal(size=(1_000_000, p))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    images = np.einsum("np,kpq,nq->nk", x, forms, x)
    sizes = np.linalg.norm(images, axis=1)
    # Only images the cone test counts as reaching (1e-3 of the forms' scale).
    substantial = sizes >= 1e-3 * np.sqrt((forms**2).sum())
    spread = [lost[:, k] * s for k in range(3) for s in (1.0, -1.0)]
    combinations = ([1, 1, 1], [1, -1, 1], [-1, 1, -1], [-1, -1, -1])
    spread += [lost @ np.array(c, dtype=float) for c in combinations]
    verdicts = []
    for y in spread:
        y = y / np.linalg.norm(y)
        where, _ = cone.reach(y)
        cosines = images[substantial] @ (lost.T @ y) / sizes[substantial]
        sampled = cosines.max()
        verdicts.append(where)
        if where == "outside":
            assert sampled < 1.0 - 1e-5, (y, sampled)
        else:
            # The samples lie within about 3e-3 rad of every null rate: their cosine within
            # about 1e-5 of the cone's.
            assert sampled > 1.0 - 1e-4, (where, y, sampled)
    assert set(verdicts) == {"inside", "outside", "undecided"}


def test_upright_outside_directions_have_certificates_checked_here(ur5: singid.Robot) -> None:
    # A functional lam with sum_i lam_i A_i positive semidefinite holds the cone in the
    # half-space lam . z >= 0 (THEORY.md §7): checked with numpy's eigenvalues and the same
    # dense sampling of the null sphere, for the ±u_k that the search calls outside.
    cone = ur5.analyze(UR5_UPRIGHT).cone
    forms, lost = cone.forms, cone.lost_directions
    x = np.random.default_rng(12).normal(size=(200_000, forms.shape[1]))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    images = np.einsum("np,kpq,nq->nk", x, forms, x)
    certified = 0
    for y in [lost[:, k] * s for k in range(3) for s in (1.0, -1.0)]:
        functional = cone.separating_functional(y)
        where, _ = cone.reach(y)
        if functional is None:
            continue
        certified += 1
        assert where == "outside"
        assert cone.certifies_outside(functional, y)
        lam = lost.T @ functional
        assert np.linalg.eigvalsh(np.einsum("k,kpq->pq", lam, forms)).min() >= 0.0
        assert lam @ (lost.T @ y) <= -5e-3 * np.linalg.norm(lam)
        cosines = images @ (lost.T @ y) / np.linalg.norm(images, axis=1)
        assert cosines.max() < 1.0 - 1e-5
        # The opposite functional certifies nothing.
        assert not cone.certifies_outside(-functional, y)
    assert certified == 5
    # The undecided first direction has none.
    assert cone.separating_functional(lost[:, 0]) is None
    with pytest.raises(singid.ShapeError, match="functional"):
        cone.certifies_outside([1.0, 0.0], lost[:, 1])
    with pytest.raises(singid.NonFiniteError, match="direction"):
        cone.separating_functional([np.nan] * 6)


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


@pytest.mark.parametrize(
    ("name", "task"), [("ur5", None), ("ur5", "position"), ("panda", None), ("iiwa14", None)]
)
def test_classifier_gives_the_rows_of_classify(name: str, task: str | None) -> None:
    robot = singid.Robot.catalog(name)
    if name == "ur5":
        q = np.vstack([configurations(robot, 300, 5), [UR5_WRIST, UR5_UPRIGHT, UR5_ELBOW]])
    else:
        rng = np.random.default_rng(5)
        limits = np.clip(robot.limits, -np.pi, np.pi)
        q = rng.uniform(limits[:, 0], limits[:, 1], size=(300, robot.dof))
        q[::3, 3] = 0.0  # the stretched elbow of both redundant arms
    batch = robot.classify(q, task=task, threads=1)
    classifier = singid.Classifier(robot, task=task)
    assert classifier.robot == robot
    assert classifier.task_rows == ([0, 1, 2] if task == "position" else list(range(6)))
    m = len(classifier.task_rows)
    classes = set()
    for i, row in enumerate(q):
        one = classifier.classify(row)
        assert set(one) == set(batch)
        assert isinstance(one["class"], int)
        assert isinstance(one["corank"], int)
        assert one["feasible_direction"].shape == (m,)
        for key, value in batch.items():
            # The same bits, NaN included.
            np.testing.assert_array_equal(np.asarray(one[key]), value[i], err_msg=f"{key}, row {i}")
        classes.add(singid.CLASS_NAMES[one["class"]])
    assert "regular" in classes
    assert len(classes) >= 2, classes


def test_classifier_bad_input(ur5: singid.Robot) -> None:
    classifier = singid.Classifier(ur5)
    with pytest.raises(singid.ShapeError, match="q"):
        classifier.classify(np.zeros(5))
    with pytest.raises(singid.ShapeError):
        classifier.classify(np.zeros((2, 6)))
    with pytest.raises(singid.NonFiniteError):
        classifier.classify([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(singid.InvalidParameterError):
        singid.Classifier(ur5, rank_rtol=2.0)
    with pytest.raises(singid.InvalidParameterError):
        singid.Classifier(ur5, threshold=-1.0)
    with pytest.raises(singid.SingidError):
        singid.Classifier(ur5, task=[0, 7])
    assert "Classifier(robot=" in repr(classifier)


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
    assert "self_motion" in out
    assert '"no feasible path" holds locally (a self-motion' in out
    assert "theta2 -1.5708 (= -π/2)" in out or "theta2 +1.5708 (= π/2)" in out
    assert "wrist branch (theta5 = 0, not worked out in the paper): self_motion" in out
