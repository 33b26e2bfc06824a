"""The Robot class: construction, properties, kinematics, layouts, errors, derivatives."""

from __future__ import annotations

import errno
import os
import pathlib
import re
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import singid
from conftest import random_q
from singid import Robot

REPO_DATA = pathlib.Path(__file__).parent / "data"

CATALOG_DOF = {
    "paper": 6,
    "ur5": 6,
    "ur10": 6,
    "puma560": 6,
    "stanford": 6,
    "panda": 7,
    "iiwa14": 7,
    "planar2r": 2,
    "planar3r": 3,
}

# A two-joint URDF chain with a fixed tool link: base -> j1 -> j2 -> fixed -> tool.
TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="twolink">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/><child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""


def skew_to_vector(m: np.ndarray) -> np.ndarray:
    """The vector ``w`` of the skew part of ``m`` (``[w]x ≈ m``)."""
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def fd_jacobian(robot: Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Base-frame Jacobian by central differences of ``fk``: ``[dp/dq; vee(dR/dq Rᵀ)]``."""
    rotation = robot.fk(q)[:3, :3]
    jac = np.zeros((6, robot.dof))
    for j in range(robot.dof):
        step = np.zeros(robot.dof)
        step[j] = h
        plus, minus = robot.fk(q + step), robot.fk(q - step)
        jac[:3, j] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        jac[3:, j] = skew_to_vector((plus[:3, :3] - minus[:3, :3]) / (2 * h) @ rotation.T)
    return jac


def fd_hessian(robot: Robot, q: np.ndarray, frame: str, h: float = 1e-6) -> np.ndarray:
    """``H[k] = ∂J/∂q_k`` by central differences of ``jacobian``."""
    hess = np.zeros((robot.dof, 6, robot.dof))
    for k in range(robot.dof):
        step = np.zeros(robot.dof)
        step[k] = h
        hess[k] = (robot.jacobian(q + step, frame) - robot.jacobian(q - step, frame)) / (2 * h)
    return hess


def block_rotate(rotation: np.ndarray, twists: np.ndarray) -> np.ndarray:
    """Apply ``rotation`` to both halves of every 6-row column."""
    return np.vstack([rotation @ twists[:3], rotation @ twists[3:]])


# --- construction and properties ------------------------------------------------------------


def test_catalog_names_lists_every_robot():
    assert singid.catalog_names() == list(CATALOG_DOF)


@pytest.mark.parametrize(("name", "dof"), CATALOG_DOF.items())
def test_catalog_robots_have_their_joints(name, dof):
    robot = Robot.catalog(name)
    assert robot.dof == dof
    assert robot.name == name
    assert len(robot.joint_names) == dof
    assert len(set(robot.joint_names)) == dof
    assert set(robot.joint_types) <= {"revolute", "prismatic"}
    assert robot.limits.shape == (dof, 2)
    assert robot.limits.dtype == np.float64
    assert np.all(robot.limits[:, 0] <= robot.limits[:, 1])


def test_paper_robot_properties():
    robot = Robot.catalog("paper")
    assert robot.joint_names == ["d1", "theta2", "theta3", "theta4", "theta5", "theta6"]
    assert robot.joint_types == ["prismatic"] + ["revolute"] * 5
    np.testing.assert_array_equal(robot.limits[0], [-1.0, 1.0])
    assert repr(robot) == "Robot(name='paper', dof=6, joint_types='PRRRRR')"


def test_catalog_parameters_change_the_robot():
    default = Robot.catalog("paper")
    longer = Robot.catalog("paper", a2=0.9, d4=0.7)
    assert default != longer
    assert Robot.catalog("PAPER") == default
    q = np.zeros(6)
    # At q = 0 the wrist centre is a1 + a2 along x and d4 along z3 = Rx(90°) z = -y.
    np.testing.assert_allclose(longer.fk(q)[:3, 3], [0.1 + 0.9, -0.7, 0.0], atol=1e-15)
    planar = Robot.catalog("planar2r", l1=2.0, l2=0.5)
    np.testing.assert_allclose(planar.fk([0.0, 0.0])[:3, 3], [2.5, 0.0, 0.0], atol=1e-15)


def test_from_dh_builds_a_planar_arm():
    robot = Robot.from_dh([1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], name="p2")
    assert robot.name == "p2"
    assert robot.joint_names == ["joint1", "joint2"]
    assert robot.joint_types == ["revolute", "revolute"]
    assert np.all(np.isinf(robot.limits))
    assert np.all(robot.limits[:, 0] < 0)
    np.testing.assert_allclose(robot.fk([0.0, np.pi / 2])[:3, 3], [1.0, 1.0, 0.0], atol=1e-15)


def test_from_dh_options():
    robot = Robot.from_dh(
        a=[0.1, 0.0, 0.2],
        alpha=[0.0, np.pi / 2, 0.0],
        d=[0.0, 0.3, 0.0],
        theta=[0.0, 0.0, 0.1],
        joint_types=["prismatic", "revolute", "Revolute"],
        convention="modified",
        names=["slide", "turn", "twist"],
        limits=[[-1.0, 1.0], [-np.inf, np.inf], [-2.0, 3.0]],
        name="custom",
    )
    assert robot.joint_types == ["prismatic", "revolute", "revolute"]
    assert robot.joint_names == ["slide", "turn", "twist"]
    np.testing.assert_array_equal(robot.limits, [[-1, 1], [-np.inf, np.inf], [-2, 3]])
    same = Robot.from_dh(
        np.array([0.1, 0.0, 0.2]),
        (0.0, np.pi / 2, 0.0),
        [0, 0.3, 0],
        [0, 0, 0.1],
        "PRR",
        "Modified",
        ["slide", "turn", "twist"],
        np.array([[-1.0, 1.0], [-np.inf, np.inf], [-2.0, 3.0]]),
        "custom",
    )
    assert same == robot


def test_from_dh_standard_matches_the_textbook_matrices():
    a, alpha, d, theta = [0.1, -0.2, 0.4], [0.7, -1.1, 1.3], [0.3, 0.05, -0.1], [0.2, 0.4, -0.6]
    robot = Robot.from_dh(a, alpha, d, theta, joint_types="RPR")
    q = np.array([0.3, 0.25, -1.2])
    expected = np.eye(4)
    for i in range(3):
        th = theta[i] + (q[i] if i != 1 else 0.0)
        di = d[i] + (q[i] if i == 1 else 0.0)
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha[i]), np.sin(alpha[i])
        expected = expected @ np.array(
            [
                [ct, -st * ca, st * sa, a[i] * ct],
                [st, ct * ca, -ct * sa, a[i] * st],
                [0.0, sa, ca, di],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    np.testing.assert_allclose(robot.fk(q), expected, atol=1e-14)


def test_from_urdf_text_path_and_pathlike(tmp_path):
    from_text = Robot.from_urdf(TWO_LINK_URDF)
    assert from_text.name == "twolink"
    assert from_text.joint_names == ["shoulder", "elbow"]
    np.testing.assert_array_equal(from_text.limits[0], [-2.0, 2.0])
    assert np.all(np.isinf(from_text.limits[1]))
    path = tmp_path / "twolink.urdf"
    path.write_text(TWO_LINK_URDF)
    assert Robot.from_urdf(path) == from_text
    assert Robot.from_urdf(str(path)) == from_text
    assert Robot.from_urdf("\n   " + TWO_LINK_URDF) == from_text

    class PathLike(os.PathLike):
        def __fspath__(self) -> str:
            return str(path)

    assert Robot.from_urdf(PathLike(), base="base", tip="tool") == from_text
    # At q = 0 the tool sits 0.5 + 0.4 along x, 0.3 up.
    np.testing.assert_allclose(from_text.fk([0.0, 0.0])[:3, 3], [0.9, 0.0, 0.3], atol=1e-15)
    shorter = Robot.from_urdf(TWO_LINK_URDF, tip="fore")
    np.testing.assert_allclose(shorter.fk([0.0, 0.0])[:3, 3], [0.5, 0.0, 0.3], atol=1e-15)


def test_with_base_and_tool_return_new_robots():
    robot = Robot.catalog("ur5")
    base = np.eye(4)
    base[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    base[:3, 3] = [1.0, 2.0, 3.0]
    tool = np.eye(4)
    tool[2, 3] = 0.15
    moved = robot.with_base(base).with_tool(tool)
    assert moved != robot
    np.testing.assert_array_equal(robot.base, np.eye(4))
    np.testing.assert_allclose(moved.base, base, atol=1e-15)
    np.testing.assert_allclose(moved.tool, tool, atol=1e-15)
    q = np.array([0.1, -1.0, 1.2, 0.3, 0.9, -0.4])
    np.testing.assert_allclose(moved.fk(q), base @ robot.fk(q) @ tool, atol=1e-14)
    assert robot.flange.shape == (4, 4)


# --- shapes, batches, layouts ----------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper", "panda", "planar3r"])
def test_result_shapes(name, rng):
    robot = Robot.catalog(name)
    n = robot.dof
    q = random_q(robot, rng)
    assert robot.fk(q).shape == (4, 4)
    assert robot.joint_frames(q).shape == (n, 4, 4)
    for frame in ("base", "tool", "spatial"):
        assert robot.jacobian(q, frame).shape == (6, n)
        assert robot.hessian(q, frame=frame).shape == (n, 6, n)
    batch = random_q(robot, rng, count=5)
    assert robot.fk(batch).shape == (5, 4, 4)
    assert robot.joint_frames(batch).shape == (5, n, 4, 4)
    assert robot.jacobian(batch).shape == (5, 6, n)
    assert robot.hessian(batch).shape == (5, n, 6, n)
    empty = np.zeros((0, n))
    assert robot.fk(empty).shape == (0, 4, 4)
    assert robot.hessian(empty).shape == (0, n, 6, n)
    for result in (robot.fk(q), robot.jacobian(batch)):
        assert result.dtype == np.float64
        assert result.flags.c_contiguous


@pytest.mark.parametrize("name", ["paper", "iiwa14", "stanford"])
def test_batches_equal_per_row_results(name, rng):
    robot = Robot.catalog(name)
    batch = random_q(robot, rng, count=7)
    for method in ("fk", "joint_frames", "jacobian", "hessian"):
        together = getattr(robot, method)(batch)
        for i, q in enumerate(batch):
            np.testing.assert_array_equal(together[i], getattr(robot, method)(q))
    for frame in ("tool", "spatial"):
        together = robot.hessian(batch, frame=frame)
        for i, q in enumerate(batch):
            np.testing.assert_array_equal(together[i], robot.hessian(q, frame=frame))


def test_joint_frames_end_at_the_tool():
    robot = Robot.catalog("paper")
    q = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    frames = robot.joint_frames(q)
    np.testing.assert_allclose(frames[-1] @ robot.flange @ robot.tool, robot.fk(q), atol=1e-15)
    # The prismatic first joint slides its frame along the base z axis.
    np.testing.assert_allclose(frames[0][:3, 3], [0.0, 0.0, 0.2], atol=1e-15)


def layouts(batch: np.ndarray):
    """The same configurations in C order, Fortran order, strided and reversed views."""
    n = batch.shape[1]
    big = np.zeros((2 * batch.shape[0], 3 * n))
    big[::2, 1::3] = batch
    reversed_view = np.ascontiguousarray(batch[::-1])[::-1]
    return {
        "c": np.ascontiguousarray(batch),
        "fortran": np.asfortranarray(batch),
        "strided": big[::2, 1::3],
        "reversed": reversed_view,
        "list": batch.tolist(),
    }


@pytest.mark.parametrize("layout", ["c", "fortran", "strided", "reversed", "list"])
def test_every_memory_layout_gives_the_same_result(layout, rng):
    robot = Robot.catalog("paper")
    batch = random_q(robot, rng, count=4)
    data = layouts(batch)[layout]
    if isinstance(data, np.ndarray) and layout != "c":
        assert not data.flags.c_contiguous or layout == "reversed"
    for method in ("fk", "jacobian", "hessian", "joint_frames"):
        expected = getattr(robot, method)(np.ascontiguousarray(batch))
        np.testing.assert_array_equal(getattr(robot, method)(data), expected)
    # 1-D views with a stride, reversed, and from a Fortran-ordered batch's column-major rows.
    row = batch[1]
    strided = np.zeros(3 * robot.dof)
    strided[::3] = row
    for one in (strided[::3], row[::-1].copy()[::-1], np.asfortranarray(batch)[1], list(row)):
        np.testing.assert_array_equal(robot.jacobian(one), robot.jacobian(row))


def test_integer_and_tuple_input_is_converted():
    robot = Robot.catalog("planar2r")
    np.testing.assert_array_equal(robot.fk((0, 1)), robot.fk(np.array([0.0, 1.0])))
    np.testing.assert_array_equal(robot.fk(np.array([0, 1], dtype=np.int32)), robot.fk([0.0, 1.0]))
    np.testing.assert_array_equal(robot.fk([[0, 1], [1, 0]])[1], robot.fk([1.0, 0.0]))


# --- errors -----------------------------------------------------------------------------------


def test_exception_hierarchy():
    assert issubclass(singid.SingidError, ValueError)
    for cls in (
        singid.ShapeError,
        singid.NonFiniteError,
        singid.InvalidParameterError,
        singid.UrdfError,
        singid.UnknownRobotError,
        singid.UnknownJointError,
        singid.NotSingularError,
        singid.SingularPartitionError,
    ):
        assert issubclass(cls, singid.SingidError)
        assert cls.__module__ == "singid"
    for cls in (
        singid.UrdfParseError,
        singid.UnsupportedJointError,
        singid.MimicJointError,
        singid.UnknownLinkError,
        singid.NotATreeError,
        singid.NoPathError,
        singid.AmbiguousTipError,
    ):
        assert issubclass(cls, singid.UrdfError)
    # A missing file is a SingidError (so a ValueError) and a FileNotFoundError.
    assert issubclass(singid.MissingFileError, singid.SingidError)
    assert issubclass(singid.MissingFileError, FileNotFoundError)
    assert singid.MissingFileError.__module__ == "singid"


@pytest.mark.parametrize(
    ("q", "got"),
    [
        ([0.0] * 5, "(5,)"),
        (np.zeros((3, 5)), "(3, 5)"),
        (np.zeros((2, 2, 6)), "(2, 2, 6)"),
        (0.5, "()"),
        ([], "(0,)"),
    ],
)
def test_wrong_q_shape_is_a_shape_error(q, got):
    robot = Robot.catalog("paper")
    message = f"q has shape {got}, expected (6,) or (N, 6)"
    for method in (robot.fk, robot.joint_frames, robot.jacobian, robot.hessian):
        with pytest.raises(singid.ShapeError, match=re.escape(message)):
            method(q)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_q_is_a_non_finite_error(bad):
    robot = Robot.catalog("ur5")
    q = np.zeros(6)
    q[3] = bad
    with pytest.raises(singid.NonFiniteError, match=r"q must be finite, but entry 3 is"):
        robot.jacobian(q)
    batch = np.zeros((3, 6))
    batch[2, 1] = bad
    with pytest.raises(singid.NonFiniteError, match=r"q\[2\] must be finite, but entry 1 is"):
        robot.fk(batch)


def test_bad_frame_is_an_invalid_parameter():
    robot = Robot.catalog("ur5")
    with pytest.raises(singid.InvalidParameterError, match="'body' is not one of 'base'"):
        robot.jacobian(np.zeros(6), frame="body")
    with pytest.raises(singid.InvalidParameterError, match="invalid frame"):
        robot.hessian(np.zeros(6), "nowhere")
    # Pinocchio's names are accepted too.
    np.testing.assert_array_equal(
        robot.jacobian(np.zeros(6), "LOCAL_WORLD_ALIGNED"), robot.jacobian(np.zeros(6))
    )


def test_non_numeric_q_is_rejected():
    robot = Robot.catalog("planar2r")
    with pytest.raises(ValueError, match="could not convert"):
        robot.fk(["a", "b"])


def test_catalog_errors():
    with pytest.raises(
        singid.UnknownRobotError, match="unknown catalog robot 'r2d2'; known: paper"
    ):
        Robot.catalog("r2d2")
    with pytest.raises(singid.InvalidParameterError, match="'paper' takes a1, a2, d4"):
        Robot.catalog("paper", a3=1.0)
    with pytest.raises(singid.InvalidParameterError, match="'ur5' takes no parameters"):
        Robot.catalog("ur5", a2=1.0)
    with pytest.raises(singid.InvalidParameterError, match=r"a2.*must be positive"):
        Robot.catalog("paper", a2=-0.5)
    with pytest.raises(TypeError):
        Robot.catalog("paper", a2="long")  # type: ignore[arg-type]


def test_from_dh_errors():
    zeros = [0.0, 0.0]
    with pytest.raises(singid.ShapeError, match=re.escape("alpha has shape (3,), expected (2,)")):
        Robot.from_dh(zeros, [0.0] * 3, zeros, zeros)
    with pytest.raises(singid.ShapeError, match=re.escape("a has shape (2, 1), expected (n,)")):
        Robot.from_dh([[0.0], [0.0]], zeros, zeros, zeros)
    with pytest.raises(singid.ShapeError, match=re.escape("joint_types has shape (3,)")):
        Robot.from_dh(zeros, zeros, zeros, zeros, joint_types="RRP")
    with pytest.raises(singid.ShapeError, match=re.escape("names has shape (1,), expected (2,)")):
        Robot.from_dh(zeros, zeros, zeros, zeros, names=["only"])
    with pytest.raises(
        singid.ShapeError, match=re.escape("limits has shape (2,), expected (2, 2)")
    ):
        Robot.from_dh(zeros, zeros, zeros, zeros, limits=[1.0, 2.0])
    with pytest.raises(singid.InvalidParameterError, match="entry 1 is 'X'"):
        Robot.from_dh(zeros, zeros, zeros, zeros, joint_types="RX")
    with pytest.raises(singid.InvalidParameterError, match="entry 0 is 'helical'"):
        Robot.from_dh(zeros, zeros, zeros, zeros, joint_types=["helical", "revolute"])
    with pytest.raises(singid.InvalidParameterError, match="'euler' is not one of 'standard'"):
        Robot.from_dh(zeros, zeros, zeros, zeros, convention="euler")
    with pytest.raises(singid.InvalidParameterError, match="'dup' appears twice"):
        Robot.from_dh(zeros, zeros, zeros, zeros, names=["dup", "dup"])
    with pytest.raises(singid.InvalidParameterError, match="lower bound 1 is above upper bound -1"):
        Robot.from_dh(zeros, zeros, zeros, zeros, limits=[[1.0, -1.0], [0.0, 1.0]])
    with pytest.raises(singid.InvalidParameterError, match="DH table"):
        Robot.from_dh([], [], [], [])
    with pytest.raises(singid.NonFiniteError, match="DH row 1"):
        Robot.from_dh([0.0, np.nan], zeros, zeros, zeros)
    with pytest.raises(singid.NonFiniteError, match="joint limits"):
        Robot.from_dh(zeros, zeros, zeros, zeros, limits=[[np.nan, 1.0], [0.0, 1.0]])


def test_transform_errors():
    robot = Robot.catalog("planar2r")
    with pytest.raises(singid.ShapeError, match=re.escape("base transform has shape (3, 3)")):
        robot.with_base(np.eye(3))
    with pytest.raises(singid.ShapeError, match=re.escape("expected (4, 4)")):
        robot.with_tool(np.eye(4).ravel())
    bad = np.eye(4)
    bad[1, 3] = np.nan
    with pytest.raises(singid.NonFiniteError, match="tool transform must be finite"):
        robot.with_tool(bad)
    scaled = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(singid.InvalidParameterError, match="not a rotation"):
        robot.with_base(scaled)
    mirrored = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(singid.InvalidParameterError, match="det R = -1"):
        robot.with_tool(mirrored)
    projective = np.eye(4)
    projective[3, 0] = 0.1
    with pytest.raises(singid.InvalidParameterError, match="last row must be"):
        robot.with_base(projective)


def urdf(joints: str, links: str | list[str] = "abc") -> str:
    """A URDF with the given joint elements and one-letter links."""
    return f'<robot name="t">{"".join(f"<link name={link!r}/>" for link in links)}{joints}</robot>'


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<axis xyz="0 0 1"/>{limit}{extra}</joint>'
    )


CHAIN = urdf(joint("j1", "a", "b") + joint("j2", "b", "c"))


@pytest.mark.parametrize(
    ("text", "kwargs", "error", "words"),
    [
        ("<robot", {}, singid.UrdfParseError, ["malformed URDF"]),
        (
            urdf(joint("j1", "a", "b", "floating"), "ab"),
            {},
            singid.UnsupportedJointError,
            ["'j1'", "floating"],
        ),
        (
            urdf(joint("j1", "a", "b") + joint("j2", "b", "c", extra='<mimic joint="j1"/>')),
            {},
            singid.MimicJointError,
            ["'j2'", "'j1'"],
        ),
        (CHAIN, {"tip": "zz"}, singid.UnknownLinkError, ["'zz'"]),
        (CHAIN, {"base": "nowhere"}, singid.UnknownLinkError, ["'nowhere'"]),
        (urdf(joint("j1", "a", "b") + joint("j2", "c", "b")), {}, singid.NotATreeError, ["'b'"]),
        (CHAIN, {"base": "c", "tip": "a"}, singid.NoPathError, ["'c'", "'a'"]),
        (
            urdf(joint("j1", "a", "b") + joint("j2", "a", "c")),
            {},
            singid.AmbiguousTipError,
            ["b", "c", "tip"],
        ),
    ],
)
def test_urdf_errors(text, kwargs, error, words):
    with pytest.raises(error) as info:
        Robot.from_urdf(text, **kwargs)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize("kwargs", [{"tip": "zz"}, {"base": "nowhere", "tip": "c"}])
def test_unknown_links_carry_the_links_to_choose_from(kwargs):
    with pytest.raises(singid.UnknownLinkError) as info:
        Robot.from_urdf(CHAIN, **kwargs)
    err = info.value
    assert (err.link, err.candidates, err.omitted) == (next(iter(kwargs.values())), list("abc"), 0)
    assert str(err).endswith("is not in the URDF; its links are a, b, c")


def test_an_ambiguous_tip_carries_the_leaves():
    fork = urdf(joint("j1", "a", "b") + joint("j2", "a", "c"))
    with pytest.raises(singid.AmbiguousTipError) as info:
        Robot.from_urdf(fork)
    assert (info.value.candidates, info.value.omitted) == (["b", "c"], 0)
    # A star of 30 leaves: the first MAX_LISTED are listed, the others counted.
    leaves = [f"l{i:02}" for i in range(30)]
    star = urdf("".join(joint(f"j{leaf}", "r", leaf) for leaf in leaves), ["r", *leaves])
    with pytest.raises(singid.AmbiguousTipError) as info:
        Robot.from_urdf(star)
    listed = singid.MAX_LISTED
    assert (info.value.candidates, info.value.omitted) == (leaves[:listed], 30 - listed)
    assert f"{leaves[listed - 1]}, and {30 - listed} more); choose one" in str(info.value)


@pytest.mark.parametrize("as_text", [False, True])
def test_a_missing_urdf_file_is_a_missing_file_error(tmp_path, as_text):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(singid.MissingFileError) as info:
        Robot.from_urdf(str(missing) if as_text else missing)
    err = info.value
    assert isinstance(err, FileNotFoundError)
    assert isinstance(err, singid.SingidError)
    assert (err.errno, err.filename) == (errno.ENOENT, str(missing))
    assert str(err) == f"[Errno {errno.ENOENT}] {os.strerror(errno.ENOENT)}: '{missing}'"
    # A path that exists but is not a readable file stays a parse error.
    with pytest.raises(singid.UrdfParseError, match=f"cannot read '{re.escape(str(tmp_path))}'"):
        Robot.from_urdf(tmp_path)
    with pytest.raises(TypeError):
        Robot.from_urdf(42)  # type: ignore[arg-type]
    assert isinstance(missing, pathlib.Path)


# --- xacro --------------------------------------------------------------------------------------

XACRO = pathlib.Path(__file__).parent / "data" / "two_link.urdf.xacro"


def test_xacro_files_load_like_the_urdf_they_expand_to():
    pytest.importorskip("xacro")
    assert Robot.from_urdf(XACRO) == Robot.from_urdf(TWO_LINK_URDF)
    assert Robot.from_urdf(str(XACRO), tip="fore") == Robot.from_urdf(TWO_LINK_URDF, tip="fore")
    # An argument changes the expansion.
    longer = Robot.from_urdf(XACRO, xacro_args={"forearm": "0.75"})
    assert longer == Robot.from_urdf(TWO_LINK_URDF.replace('xyz="0.4 0 0"', 'xyz="0.75 0 0"'))
    assert longer != Robot.from_urdf(XACRO)


def test_xacro_errors(tmp_path):
    pytest.importorskip("xacro")
    with pytest.raises(singid.MissingFileError) as info:
        Robot.from_urdf(tmp_path / "absent.urdf.xacro")
    assert info.value.filename == str(tmp_path / "absent.urdf.xacro")
    broken = tmp_path / "broken.xacro"
    broken.write_text(
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:nowhere/></robot>'
    )
    with pytest.raises(singid.UrdfParseError, match=r"xacro cannot expand '.*broken\.xacro'"):
        Robot.from_urdf(broken)
    with pytest.raises(singid.InvalidParameterError, match=r"xacro_args.*URDF text"):
        Robot.from_urdf(TWO_LINK_URDF, xacro_args={"a": "1"})
    with pytest.raises(singid.InvalidParameterError, match=r"xacro_args.*a URDF file"):
        Robot.from_urdf(REPO_DATA / "ur5.urdf", xacro_args={"a": "1"})
    with pytest.raises(TypeError, match="xacro_args must map str to str"):
        Robot.from_urdf(XACRO, xacro_args={"forearm": 0.75})  # type: ignore[dict-item]


def test_xacro_without_the_xacro_package_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "xacro", None)  # makes `import xacro` fail
    with pytest.raises(ModuleNotFoundError, match=r"needs the 'xacro' package.*pip install xacro"):
        Robot.from_urdf(XACRO)


def test_from_pinocchio_without_pinocchio_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    with pytest.raises(ModuleNotFoundError, match=r"needs Pinocchio.*pip install pin") as info:
        Robot.from_pinocchio(object(), "tool0")
    assert info.value.name == "pinocchio"


# --- Robot.from_joints --------------------------------------------------------------------------


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def random_placement(rng: np.random.Generator) -> np.ndarray:
    t = np.eye(4)
    axis = rng.normal(size=3)
    t[:3, :3] = rotation_about(axis / np.linalg.norm(axis), rng.uniform(-np.pi, np.pi))
    t[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    return t


def chain_fk(origins, axes, kinds, flange, q) -> np.ndarray:
    """``Π(origin_i · motion_i(q_i)) · flange``, with numpy."""
    pose = np.eye(4)
    for origin, axis, kind, qi in zip(origins, axes, kinds, q):
        motion = np.eye(4)
        unit = np.asarray(axis) / np.linalg.norm(axis)
        if kind == "R":
            motion[:3, :3] = rotation_about(unit, qi)
        else:
            motion[:3, 3] = qi * unit
        pose = pose @ origin @ motion
    return pose @ flange


def test_from_joints_builds_the_chain_it_is_given(rng):
    kinds = "RPRRPRR"
    origins = [random_placement(rng) for _ in kinds]
    axes = [rng.normal(size=3) * rng.uniform(0.1, 3.0) for _ in kinds]  # any length
    flange = random_placement(rng)
    robot = Robot.from_joints(
        np.array(origins),  # one (n, 4, 4) array works as well as a list
        axes,
        joint_types=kinds,
        names=[f"n{i}" for i in range(7)],
        limits=[[-1.0, 1.0]] * 6 + [[-np.inf, np.inf]],
        flange=flange,
        name="general",
    )
    assert (robot.name, robot.dof, robot.joint_names[2]) == ("general", 7, "n2")
    assert robot.joint_types == ["prismatic" if k == "P" else "revolute" for k in kinds]
    np.testing.assert_array_equal(robot.limits[6], [-np.inf, np.inf])
    np.testing.assert_allclose(robot.flange, flange, atol=1e-15)
    for q in rng.uniform(-np.pi, np.pi, (5, 7)):
        np.testing.assert_allclose(
            robot.fk(q), chain_fk(origins, axes, kinds, flange, q), rtol=0, atol=1e-13
        )
        np.testing.assert_allclose(robot.jacobian(q), fd_jacobian(robot, q), atol=1e-8)
    default = Robot.from_joints(origins[:2], axes[:2])
    assert (default.name, default.joint_names) == ("chain", ["joint1", "joint2"])
    assert default.joint_types == ["revolute", "revolute"]
    np.testing.assert_array_equal(default.flange, np.eye(4))


def test_from_joints_reproduces_a_urdf_chain():
    # TWO_LINK_URDF written out: shoulder at z = 0.3 about z, elbow 0.5 along x turned by a
    # quarter turn about x, tool 0.4 along x.
    shoulder, elbow, flange = np.eye(4), np.eye(4), np.eye(4)
    shoulder[2, 3] = 0.3
    elbow[:3, :3] = rotation_about(np.array([1.0, 0.0, 0.0]), np.pi / 2)
    elbow[0, 3] = 0.5
    flange[0, 3] = 0.4
    robot = Robot.from_joints(
        [shoulder, elbow],
        [[0, 0, 1], [0, 0, 1]],
        names=["shoulder", "elbow"],
        limits=[[-2, 2], [-np.inf, np.inf]],
        flange=flange,
    )
    urdf_robot = Robot.from_urdf(TWO_LINK_URDF)
    for q in ([0.0, 0.0], [0.7, -1.9], [2.0, 3.0]):
        np.testing.assert_allclose(robot.fk(q), urdf_robot.fk(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(robot.jacobian(q), urdf_robot.jacobian(q), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(robot.limits, urdf_robot.limits)


def test_from_joints_errors():
    eye = np.eye(4)
    z = [0.0, 0.0, 1.0]
    cases = [
        (([eye, np.eye(3)], [z, z]), {}, singid.ShapeError, "origins[1] has shape (3, 3)"),
        (([eye], [z, z]), {}, singid.ShapeError, "axes has shape 2 rows, expected (1, 3)"),
        (([eye], [[0.0, 1.0]]), {}, singid.ShapeError, "axes[0] has shape (2,), expected (3,)"),
        (([eye], [z]), {"joint_types": "RP"}, singid.ShapeError, "joint_types has shape (2,)"),
        (([eye], [z]), {"names": ["a", "b"]}, singid.ShapeError, "names has shape (2,)"),
        (([eye], [z]), {"limits": [1.0, 2.0]}, singid.ShapeError, "limits has shape (2,)"),
        (([eye], [z]), {"flange": np.eye(3)}, singid.ShapeError, "flange has shape (3, 3)"),
        (([], []), {}, singid.InvalidParameterError, "at least one joint"),
        (([eye], [[0, 0, 0]]), {}, singid.InvalidParameterError, "[0, 0, 0] is a zero vector"),
        (([eye], [[0, np.nan, 1]]), {}, singid.NonFiniteError, "axis of joint 'joint1'"),
        (([np.diag([2.0, 1, 1, 1])], [z]), {}, singid.InvalidParameterError, "not a rotation"),
        (([eye], [z]), {"joint_types": "X"}, singid.InvalidParameterError, "entry 0 is 'X'"),
        (([eye, eye], [z, z]), {"names": ["a", "a"]}, singid.InvalidParameterError, "'a' appears"),
        (([eye], [z]), {"limits": [[1, -1]]}, singid.InvalidParameterError, "lower bound 1 is"),
        (([eye], [z]), {"limits": [[np.nan, 1]]}, singid.NonFiniteError, "joint limits"),
    ]
    for args, kwargs, error, words in cases:
        with pytest.raises(error) as info:
            Robot.from_joints(*args, **kwargs)
        assert words in str(info.value), (words, str(info.value))


# --- derivatives against finite differences --------------------------------------------------


@pytest.mark.parametrize("name", ["paper", "ur5", "puma560", "stanford", "panda", "planar3r"])
def test_jacobian_matches_finite_differences_of_fk(name, rng):
    robot = Robot.catalog(name)
    for q in random_q(robot, rng, count=5):
        jac = robot.jacobian(q)
        np.testing.assert_allclose(jac, fd_jacobian(robot, q), atol=1e-8)
        pose = robot.fk(q)
        rotation, point = pose[:3, :3], pose[:3, 3]
        np.testing.assert_allclose(
            robot.jacobian(q, "tool"), block_rotate(rotation.T, jac), atol=1e-14
        )
        spatial = jac.copy()
        spatial[:3] += np.cross(point, jac[3:].T).T  # v0 = v_p + p × ω
        np.testing.assert_allclose(robot.jacobian(q, "spatial"), spatial, atol=1e-14)


def test_paper_prismatic_column_is_the_base_z_axis(rng):
    robot = Robot.catalog("paper")
    for q in random_q(robot, rng, count=5):
        jac = robot.jacobian(q)
        np.testing.assert_allclose(jac[:, 0], [0, 0, 1, 0, 0, 0], atol=1e-15)
        np.testing.assert_allclose(jac[:, 0], fd_jacobian(robot, q)[:, 0], atol=1e-8)
        # det J = a2 d4 cos(θ3) sin(θ5), with the default a2 = 0.5, d4 = 0.4.
        expected = 0.5 * 0.4 * np.cos(q[2]) * np.sin(q[4])
        assert abs(abs(np.linalg.det(jac)) - abs(expected)) < 1e-12


@pytest.mark.parametrize("name", ["paper", "ur5", "stanford", "iiwa14"])
@pytest.mark.parametrize("frame", ["base", "tool", "spatial"])
def test_hessian_matches_finite_differences_of_the_jacobian(name, frame, rng):
    robot = Robot.catalog(name)
    for q in random_q(robot, rng, count=3):
        np.testing.assert_allclose(robot.hessian(q, frame), fd_hessian(robot, q, frame), atol=1e-8)


dh_tables = st.integers(min_value=1, max_value=7).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(-1.0, 1.0), min_size=4 * n, max_size=4 * n),
        st.text(alphabet="RP", min_size=n, max_size=n),
        st.sampled_from(["standard", "modified"]),
        st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n),
    )
)


@given(dh_tables)
def test_random_dh_tables_have_consistent_derivatives(table):
    values, types, convention, q = table
    n = len(types)
    a, alpha, d, theta = (np.array(values[i * n : (i + 1) * n]) for i in range(4))
    robot = Robot.from_dh(a, 3 * alpha, d, 3 * theta, joint_types=types, convention=convention)
    q = np.array(q)
    np.testing.assert_allclose(robot.jacobian(q), fd_jacobian(robot, q), atol=1e-7)
    np.testing.assert_allclose(robot.hessian(q), fd_hessian(robot, q, "base"), atol=1e-7)
    for i, kind in enumerate(types):
        if kind == "P":
            np.testing.assert_array_equal(robot.jacobian(q)[3:, i], 0.0)
