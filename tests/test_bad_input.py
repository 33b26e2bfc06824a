"""Every public Python entry point answers bad input with a typed error that names the problem.

NaN and infinite values, wrong shapes and dtypes, empty batches, non-contiguous and read-only
arrays, out-of-range options. Nothing panics across the boundary, and nothing returns NaN
unflagged.
"""

from __future__ import annotations

import numpy as np
import pytest

import singid

Q = np.array([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])


@pytest.fixture(scope="module")
def ur5() -> singid.Robot:
    return singid.Robot.catalog("ur5")


def single_q_calls(robot: singid.Robot):
    return {
        "fk": lambda q: robot.fk(q),
        "joint_frames": lambda q: robot.joint_frames(q),
        "jacobian": lambda q: robot.jacobian(q),
        "hessian": lambda q: robot.hessian(q),
        "analyze": lambda q: robot.analyze(q),
        "escape": lambda q: robot.escape(q, np.ones(6)),
        "feasible_acceleration": lambda q: robot.feasible_acceleration(q, np.zeros(5), 1.0),
    }


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("index", [0, 5])
def test_non_finite_q_is_named(ur5, bad, index):
    q = Q.copy()
    q[index] = bad
    for name, call in single_q_calls(ur5).items():
        for form in (q, q.tolist()):
            with pytest.raises(singid.NonFiniteError, match=f"q.*{index}") as err:
                call(form)
            assert "must be finite" in str(err.value), name
    batch = np.tile(Q, (4, 1))
    batch[2, index] = bad
    with pytest.raises(singid.NonFiniteError, match="configuration 2"):
        ur5.classify(batch)


@pytest.mark.parametrize("shape", [(5,), (7,), (0,), (2, 5), (1, 2, 6)])
def test_wrong_shapes_are_named(ur5, shape):
    q = np.zeros(shape)
    for call in single_q_calls(ur5).values():
        with pytest.raises(singid.ShapeError, match="q"):
            call(q)


@pytest.mark.parametrize("bad", [["a", "b"], "text", {"x": 1}, [[1, 2], [3]], [1 + 2j] * 6])
def test_wrong_dtypes_raise_a_clear_error(ur5, bad):
    for call in single_q_calls(ur5).values():
        with pytest.raises((TypeError, ValueError)):
            call(bad)


def test_lists_and_tuples_read_as_numpy_reads_them(ur5):
    """Sequences of Python floats and ints are read without NumPy: the same values, the same
    shape errors, and anything else still goes through NumPy's conversion."""
    twist = [0, 0.0, 0.05, 0, 0.0, 0.0]  # ints among the floats
    forms = [Q.tolist(), tuple(Q.tolist()), Q, [np.float64(x) for x in Q]]
    steps = []
    for q in forms:
        servo = singid.Servo(ur5)
        steps.append(servo.step(q, twist, 0.002).qdot)
    servo = singid.Servo(ur5)
    steps.append(servo.step(Q, np.array(twist, dtype=float), 0.002).qdot)
    for qdot in steps[1:]:
        assert qdot.tobytes() == steps[0].tobytes()
    for name, call in single_q_calls(ur5).items():
        listed, arrayed = call(Q.tolist()), call(Q)
        if isinstance(arrayed, np.ndarray):
            assert listed.tobytes() == arrayed.tobytes(), name
    classifier = singid.Classifier(ur5)
    listed, arrayed = classifier.classify(Q.tolist()), classifier.classify(Q)
    assert listed.keys() == arrayed.keys()
    for key, value in arrayed.items():
        assert np.asarray(listed[key]).tobytes() == np.asarray(value).tobytes(), key
    servo = singid.Servo(ur5)
    with pytest.raises(singid.ShapeError, match="twist"):
        servo.step(Q, [0.0] * 5, 0.002)
    with pytest.raises(singid.ShapeError, match="q"):
        classifier.classify([0.0] * 7)
    with pytest.raises((TypeError, ValueError)):
        servo.step(Q, [0.0] * 5 + ["x"], 0.002)
    with pytest.raises(singid.ShapeError, match="twist"):
        servo.step(Q, [[0.0] * 6], 0.002)
    with pytest.raises(OverflowError):
        servo.step(Q, [0.0] * 5 + [10**400], 0.002)


def test_empty_batches(ur5):
    empty = np.zeros((0, 6))
    assert ur5.fk(empty).shape == (0, 4, 4)
    assert ur5.jacobian(empty).shape == (0, 6, 6)
    assert ur5.hessian(empty).shape == (0, 6, 6, 6)
    out = ur5.classify(empty)
    assert out["class"].shape == (0,)
    assert out["feasible_direction"].shape == (0, 6)


def test_non_contiguous_and_read_only_arrays(ur5):
    base = np.tile(Q, (6, 2))  # (6, 12): every other column is a valid configuration layout
    strided = base[::2, ::2]
    assert not strided.flags["C_CONTIGUOUS"]
    frozen = np.tile(Q, (3, 1))
    frozen.setflags(write=False)
    expected = ur5.jacobian(np.ascontiguousarray(strided))
    np.testing.assert_array_equal(ur5.jacobian(strided), expected)
    np.testing.assert_array_equal(
        ur5.classify(frozen)["class"], ur5.classify(frozen.copy())["class"]
    )
    np.testing.assert_array_equal(ur5.fk(frozen), ur5.fk(frozen.copy()))
    assert ur5.analyze(frozen[0]).classification == "fold"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"threshold": 0.0}, "threshold"),
        ({"threshold": -1e-3}, "threshold"),
        ({"threshold": 1.0}, "threshold"),
        ({"threshold": np.nan}, "threshold"),
        ({"rank_rtol": 0.0}, "rank_rtol"),
        ({"rank_rtol": np.inf}, "rank_rtol"),
        ({"rank_rtol": 0.5, "threshold": 0.1}, "threshold"),
    ],
)
def test_out_of_range_tolerances(ur5, kwargs, match):
    with pytest.raises(singid.InvalidParameterError, match=match):
        ur5.analyze(Q, **kwargs)
    with pytest.raises(singid.InvalidParameterError, match=match):
        ur5.classify(np.tile(Q, (2, 1)), **kwargs)


def test_bad_directions_and_rates(ur5):
    with pytest.raises(singid.NonFiniteError, match="direction"):
        ur5.escape(Q, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(singid.InvalidParameterError, match="zero vector"):
        ur5.escape(Q, np.zeros(6))
    with pytest.raises(singid.ShapeError, match="ydot"):
        ur5.feasible_acceleration(Q, np.zeros(4), 1.0)
    with pytest.raises(singid.NonFiniteError, match="dddot"):
        ur5.feasible_acceleration(Q, np.zeros(5), np.nan)
    with pytest.raises(singid.NotSingularError):
        ur5.analyze([0.1, -1.2, 1.3, 0.3, 0.9, -0.4]).coefficients(np.zeros(5))


UPRIGHT = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])


def test_bad_cone_directions(ur5):
    cone = ur5.analyze(UPRIGHT).cone
    assert cone is not None
    with pytest.raises(singid.ShapeError, match="direction"):
        cone.reach([1.0, 0.0])
    with pytest.raises(singid.ShapeError, match="direction"):
        cone.reach(np.ones((1, 6)))
    with pytest.raises((TypeError, ValueError)):
        cone.reach("text")
    with pytest.raises(OverflowError):
        cone.coverage(samples=-1)
    assert cone.coverage(samples=0) == 0.0


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_cone_directions_are_named(ur5, bad):
    cone = ur5.analyze(UPRIGHT).cone
    assert cone is not None
    with pytest.raises(singid.NonFiniteError, match="direction"):
        cone.reach([bad, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_bad_models(tmp_path):
    with pytest.raises(singid.UrdfParseError):
        singid.Robot.from_urdf("<robot name='x'><link name='a'></robot>")
    with pytest.raises(singid.MissingFileError, match=r"missing\.urdf"):
        singid.Robot.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(FileNotFoundError, match=r"missing\.urdf\.xacro"):
        singid.Robot.from_urdf(tmp_path / "missing.urdf.xacro")
    with pytest.raises(singid.UnknownRobotError, match="ur6"):
        singid.Robot.catalog("ur6")
    with pytest.raises(singid.InvalidParameterError, match="a2"):
        singid.Robot.catalog("paper", a2=-1.0)
    with pytest.raises(singid.NonFiniteError):
        singid.Robot.from_dh([np.nan], [0.0], [0.0], [0.0])
    with pytest.raises(singid.ShapeError):
        singid.Robot.from_dh([1.0, 1.0], [0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(singid.InvalidParameterError, match="joint_types"):
        singid.Robot.from_dh([1.0], [0.0], [0.0], [0.0], joint_types="X")
    with pytest.raises(singid.InvalidParameterError, match="convention"):
        singid.Robot.from_dh([1.0], [0.0], [0.0], [0.0], convention="sideways")
    robot = singid.Robot.catalog("ur5")
    with pytest.raises(singid.SingidError):
        robot.with_base(np.full((4, 4), np.nan))
    with pytest.raises(singid.ShapeError):
        robot.with_tool(np.eye(3))


def test_from_joints_bad_arrays():
    z = [0.0, 0.0, 1.0]
    for bad in (np.nan, np.inf, -np.inf):
        origin = np.eye(4)
        origin[1, 3] = bad
        with pytest.raises(singid.NonFiniteError, match=r"origins\[0\] must be finite"):
            singid.Robot.from_joints([origin], [z])
        with pytest.raises(singid.NonFiniteError, match="axis of joint 'joint1'"):
            singid.Robot.from_joints([np.eye(4)], [[0.0, bad, 1.0]])
        with pytest.raises(singid.NonFiniteError, match="flange must be finite"):
            singid.Robot.from_joints([np.eye(4)], [z], flange=origin)
    with pytest.raises(ValueError, match="could not convert"):
        singid.Robot.from_joints([np.full((4, 4), "a")], [z])
    with pytest.raises(TypeError):
        singid.Robot.from_joints("RR", [z, z])  # type: ignore[arg-type]
    with pytest.raises(
        singid.ShapeError, match=r"origins\[0\] has shape \(4,\), expected \(4, 4\)"
    ):
        singid.Robot.from_joints(np.eye(4), [z] * 4)


def test_from_joints_reads_any_memory_layout():
    rng = np.random.default_rng(3)
    origins = np.tile(np.eye(4), (3, 1, 1))
    origins[:, :3, 3] = rng.uniform(-1, 1, (3, 3))
    axes = rng.normal(size=(3, 3))
    reference = singid.Robot.from_joints(list(origins), list(axes))
    wide = np.zeros((3, 6))
    wide[:, ::2] = axes
    layouts = [
        (np.asfortranarray(origins), axes[::-1][::-1]),
        ([np.asfortranarray(o) for o in origins], list(wide[:, ::2])),
        (origins.transpose(0, 2, 1).copy().transpose(0, 2, 1), np.asfortranarray(axes)),
    ]
    for layout_origins, layout_axes in layouts:
        assert singid.Robot.from_joints(layout_origins, layout_axes) == reference


def test_from_pinocchio_bad_input():
    pin = pytest.importorskip("pinocchio")
    with pytest.raises(TypeError, match=r"expected a pinocchio.Model, not dict"):
        singid.Robot.from_pinocchio({}, "tool0")
    with pytest.raises(TypeError, match="frame name"):
        singid.Robot.from_pinocchio(pin.Model(), None)  # type: ignore[arg-type]
    with pytest.raises(singid.UnknownLinkError, match="frame id 7 is not in the Pinocchio model"):
        singid.Robot.from_pinocchio(pin.Model(), 7)


def test_nan_outputs_are_documented_not_applicable(ur5):
    rng = np.random.default_rng(0)
    q = rng.uniform(-3, 3, (2000, 6))
    q[::3, 2] = 0.0
    out = ur5.classify(q)
    assert np.all(np.isfinite(out["sigma_min"]))
    assert np.all(np.isfinite(out["feasible_direction"]))
    singular_corank1 = (out["class"] >= 2) & (out["corank"] == 1)
    assert np.all(np.isfinite(out["a_unit"][singular_corank1]))
    assert np.all(np.isnan(out["a_unit"][out["class"] <= 1]))
