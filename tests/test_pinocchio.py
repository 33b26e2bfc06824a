"""Peer check against Pinocchio on the URDFs of example-robot-data.

Both libraries load the same URDF file. Joints are matched by name, and at 20 random
configurations per chain the tip's FK, its Jacobian in the three frames and the kinematic Hessian
must agree to 1e-10.

``Robot.from_pinocchio`` is checked on every frame of the fixed-base arms of example-robot-data
and on hand-built models with unaligned and unbounded joints: FK and base-frame Jacobian equal
Pinocchio's to 1e-12.

Frame correspondence (singid ↔ Pinocchio): ``"base"`` ↔ ``LOCAL_WORLD_ALIGNED``, ``"tool"`` ↔
``LOCAL``, ``"spatial"`` ↔ ``WORLD``.

The Hessian: Pinocchio offers it for *joint* frames only (``getJointKinematicHessian``). Its
Python binding returns a ``(6, nv, nv)`` array that must be re-read in Fortran order,
``np.asarray(H).reshape(-1).reshape((6, nv, nv), order="F")[r, j, k] = ∂J[r, j]/∂q_k``; read in
C order it is wrong (checked against finite differences below). The spatial (``WORLD``) Jacobian
of a body does not depend on the point, so it is compared at the tip directly; ``LOCAL`` and
``LOCAL_WORLD_ALIGNED`` refer to the joint's origin and axes, so singid's robot gets its tool
moved onto the frame of the tip's parent joint first (``with_tool``).
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

import singid
import singid.pinocchio
from singid import Robot

pin = pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is not installed")

CASES = [
    # (URDF inside example-robot-data's robots/ directory, base link, tip link)
    ("ur_description/urdf/ur5_robot.urdf", "world", "tool0"),
    ("ur_description/urdf/ur5_robot.urdf", "base_link", "ee_link"),
    ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
    ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8"),
]
SAMPLES = 20
TOL = 1e-10
FRAMES = [("base", "LOCAL_WORLD_ALIGNED"), ("tool", "LOCAL"), ("spatial", "WORLD")]


def robots_dir() -> Path:
    """example-robot-data's ``robots`` directory, from the installed distribution's files."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        pytest.skip(f"example-robot-data has no robots directory at {path}")
    return path


class Pair:
    """The same chain loaded into singid and into Pinocchio, with the joint-order map."""

    def __init__(self, urdf: str, base: str | None, tip: str) -> None:
        path = robots_dir() / urdf
        self.robot = singid.Robot.from_urdf(path, base=base, tip=tip)
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.frame_id = self.model.getFrameId(tip)
        assert self.frame_id < len(self.model.frames), f"Pinocchio has no frame {tip}"
        joints = [self.model.joints[self.model.getJointId(n)] for n in self.robot.joint_names]
        # Every chain joint is a one-dof joint: q and v share its single coordinate.
        assert all(j.nv == 1 for j in joints)
        self.columns = [j.idx_v for j in joints]
        frame = self.model.frames[self.frame_id]
        self.parent_joint = frame.parentJoint
        assert self.model.names[self.parent_joint] == self.robot.joint_names[-1]

    def configurations(self, rng: np.random.Generator):
        """Random Pinocchio configurations (size nq) and the matching singid ones (size n).

        Built as ``integrate(neutral, v)`` so that a continuous joint would get its proper
        (cos, sin) coordinates; the joint's angle is then ``v`` at its velocity index.
        """
        for _ in range(SAMPLES):
            v = rng.uniform(-np.pi, np.pi, self.model.nv)
            q_pin = pin.integrate(self.model, pin.neutral(self.model), v)
            yield q_pin, v[self.columns]

    def jacobian(self, q_pin: np.ndarray, reference: str) -> np.ndarray:
        rf = getattr(pin.ReferenceFrame, reference)
        jac = pin.computeFrameJacobian(self.model, self.data, q_pin, self.frame_id, rf)
        return jac[:, self.columns]

    def joint_hessian(self, q_pin: np.ndarray, reference: str) -> np.ndarray:
        """Pinocchio's Hessian of the tip's parent joint, as singid's ``H[k, r, j]``."""
        rf = getattr(pin.ReferenceFrame, reference)
        pin.computeJointKinematicHessians(self.model, self.data, q_pin)
        raw = np.asarray(pin.getJointKinematicHessian(self.model, self.data, self.parent_joint, rf))
        nv = self.model.nv
        hess = raw.reshape(-1).reshape((6, nv, nv), order="F")  # [r, j, k] = ∂J[r, j]/∂q_k
        cols = self.columns
        return np.transpose(hess[:, cols][:, :, cols], (2, 0, 1))

    def robot_at_parent_joint(self) -> singid.Robot:
        """singid's robot with the tool moved from the tip frame onto the parent joint frame."""
        tip_in_joint = self.model.frames[self.frame_id].placement.homogeneous
        return self.robot.with_tool(np.linalg.inv(tip_in_joint))


@pytest.fixture(params=CASES, ids=lambda case: f"{Path(case[0]).stem}-{case[2]}")
def pair(request) -> Pair:
    return Pair(*request.param)


def test_chains_are_revolute_and_complete(pair):
    assert pair.robot.joint_types == ["revolute"] * pair.robot.dof
    names = {pair.model.names[i] for i in range(1, pair.model.njoints)}
    assert set(pair.robot.joint_names) <= names
    expected = 7 if "panda" in pair.robot.joint_names[0] else 6
    assert pair.robot.dof == expected
    for name in pair.robot.joint_names:
        assert pair.model.joints[pair.model.getJointId(name)].shortname().startswith("JointModelR")


def test_fk_agrees(pair, rng):
    for q_pin, q in pair.configurations(rng):
        pin.framesForwardKinematics(pair.model, pair.data, q_pin)
        expected = pair.data.oMf[pair.frame_id].homogeneous
        np.testing.assert_allclose(pair.robot.fk(q), expected, rtol=0, atol=TOL)


@pytest.mark.parametrize(("frame", "reference"), FRAMES)
def test_jacobian_agrees(pair, rng, frame, reference):
    for q_pin, q in pair.configurations(rng):
        expected = pair.jacobian(q_pin, reference)
        np.testing.assert_allclose(pair.robot.jacobian(q, frame), expected, rtol=0, atol=TOL)


def test_spatial_hessian_agrees_at_the_tip(pair, rng):
    for q_pin, q in pair.configurations(rng):
        expected = pair.joint_hessian(q_pin, "WORLD")
        np.testing.assert_allclose(pair.robot.hessian(q, "spatial"), expected, rtol=0, atol=TOL)


@pytest.mark.parametrize(("frame", "reference"), FRAMES)
def test_hessian_agrees_at_the_parent_joint(pair, rng, frame, reference):
    robot = pair.robot_at_parent_joint()
    for q_pin, q in pair.configurations(rng):
        expected = pair.joint_hessian(q_pin, reference)
        np.testing.assert_allclose(robot.hessian(q, frame), expected, rtol=0, atol=TOL)


def test_pinocchio_hessian_layout_is_fortran_order(rng):
    """Pins down the reading of Pinocchio's array with finite differences of its Jacobian."""
    pair = Pair(*CASES[0])
    model, jid, nv, h = pair.model, pair.parent_joint, pair.model.nv, 1e-6
    q_pin, _ = next(pair.configurations(rng))

    def world_jacobian(q: np.ndarray) -> np.ndarray:
        data = model.createData()
        pin.computeJointJacobians(model, data, q)
        return pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.WORLD)

    fd = np.zeros((6, nv, nv))
    for k in range(nv):
        step = np.zeros(nv)
        step[k] = h
        plus = world_jacobian(pin.integrate(model, q_pin, step))
        minus = world_jacobian(pin.integrate(model, q_pin, -step))
        fd[:, :, k] = (plus - minus) / (2 * h)
    pin.computeJointKinematicHessians(model, pair.data, q_pin)
    raw = np.asarray(pin.getJointKinematicHessian(model, pair.data, jid, pin.ReferenceFrame.WORLD))
    fortran = raw.reshape(-1).reshape((6, nv, nv), order="F")
    np.testing.assert_allclose(fortran, fd, atol=1e-8)
    assert np.abs(raw.reshape(-1).reshape((6, nv, nv)) - fd).max() > 1e-3


# --- Robot.from_pinocchio ----------------------------------------------------------------------

# Fixed-base arms of example-robot-data (inside its robots/ directory).
ARMS = [
    "ur_description/urdf/ur3_robot.urdf",
    "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur10_robot.urdf",
    "ur_description/urdf/ur5_gripper.urdf",
    "panda_description/urdf/panda.urdf",
    "kinova_description/robots/kinova.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "z1_description/urdf/z1.urdf",
    "so_arm_description/urdf/so101.urdf",
    "talos_data/robots/talos_left_arm.urdf",
    "baxter_description/urdf/baxter.urdf",
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
]
PIN_TOL = 1e-12
PIN_SAMPLES = 5


def arm_model(urdf: str):
    return pin.buildModelFromUrdf(str(robots_dir() / urdf))


def chain_columns(model, frame_id: int) -> list[int]:
    """The velocity indices of the joints from the universe to the frame, root first."""
    joints = []
    joint = model.frames[frame_id].parentJoint
    while joint != 0:
        joints.append(joint)
        joint = model.parents[joint]
    return [model.joints[j].idx_v for j in reversed(joints)]


def frame_agreement(model, frame_id: int, rng: np.random.Generator) -> float:
    """Largest difference of FK and base-frame Jacobian between Pinocchio and singid."""
    robot = Robot.from_pinocchio(model, frame_id)
    columns = chain_columns(model, frame_id)
    assert robot.dof == len(columns)
    data = model.createData()
    worst = 0.0
    for _ in range(PIN_SAMPLES):
        v = rng.uniform(-np.pi, np.pi, model.nv)
        q_pin = pin.integrate(model, pin.neutral(model), v)
        q = v[columns]  # the angle of a bounded or unbounded joint is its velocity coordinate
        mapped = singid.pinocchio.chain_configuration(model, frame_id, q_pin)
        np.testing.assert_allclose(np.cos(mapped), np.cos(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(np.sin(mapped), np.sin(q), rtol=0, atol=1e-14)
        expected = pin.computeFrameJacobian(
            model, data, q_pin, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, columns]
        pin.framesForwardKinematics(model, data, q_pin)
        pose = data.oMf[frame_id].homogeneous
        for got, want in ((robot.jacobian(mapped, "base"), expected), (robot.fk(mapped), pose)):
            worst = max(worst, float(np.abs(got - want).max()))
    return worst


def moving_frames(model) -> list[int]:
    return [i for i, f in enumerate(model.frames) if f.parentJoint != 0]


@pytest.mark.parametrize("urdf", ARMS, ids=lambda path: Path(path).stem)
def test_from_pinocchio_agrees_on_every_frame(urdf, rng):
    model = arm_model(urdf)
    frames = moving_frames(model)
    assert frames
    for frame_id in frames:
        worst = frame_agreement(model, frame_id, rng)
        assert worst < PIN_TOL, f"{model.frames[frame_id].name}: {worst:.3e}"


@pytest.mark.parametrize("urdf", ARMS[:6], ids=lambda path: Path(path).stem)
def test_from_pinocchio_keeps_names_limits_and_the_flange(urdf):
    model = arm_model(urdf)
    frame_id = moving_frames(model)[-1]
    frame = model.frames[frame_id]
    by_name = Robot.from_pinocchio(model, frame.name)
    assert by_name == Robot.from_pinocchio(model, frame_id)
    assert by_name.name == model.name
    joints = [model.getJointId(name) for name in by_name.joint_names]
    assert joints[-1] == frame.parentJoint
    assert all(model.parents[b] == a for a, b in zip(joints, joints[1:]))
    np.testing.assert_allclose(by_name.flange, frame.placement.homogeneous, rtol=0, atol=1e-15)
    for (lower, upper), joint in zip(by_name.limits, joints):
        idx = model.joints[joint].idx_q
        if model.joints[joint].nq == 1:
            assert (lower, upper) == (model.lowerPositionLimit[idx], model.upperPositionLimit[idx])
        else:
            assert (lower, upper) == (-np.inf, np.inf)


def test_continuous_joints_are_unlimited_revolute_joints():
    model = arm_model("double_pendulum_description/urdf/double_pendulum_continuous.urdf")
    kinds = [model.joints[i].shortname() for i in range(1, model.njoints)]
    assert kinds.count("JointModelRUBX") == 2
    robot = Robot.from_pinocchio(model, "link2")
    assert robot.joint_types == ["revolute", "revolute"]
    assert np.isinf(robot.limits).all()
    q_pin = pin.neutral(model)  # (cos, sin) = (1, 0) for both joints
    q_pin[2:4] = [np.cos(2.9), np.sin(2.9)]
    np.testing.assert_allclose(
        singid.pinocchio.chain_configuration(model, "link2", np.stack([q_pin, q_pin])),
        [[0.0, 2.9], [0.0, 2.9]],
        atol=1e-15,
    )
    with pytest.raises(singid.ShapeError, match=r"q has shape \(3,\), expected \(4,\)"):
        singid.pinocchio.chain_configuration(model, "link2", q_pin[:3])


def se3(rng: np.random.Generator):
    """A random rigid placement, up to half a metre from the origin."""
    return pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.5, 0.5, 3))


def unit(rng: np.random.Generator) -> np.ndarray:
    axis = rng.normal(size=3)
    return axis / np.linalg.norm(axis)


def hand_built_model(rng: np.random.Generator):
    """A chain of every joint type that singid accepts and Python can build, in general
    position."""
    model = pin.Model()
    model.name = "mixed"
    joints = [
        pin.JointModelRevoluteUnaligned(unit(rng)),
        pin.JointModelPrismaticUnaligned(unit(rng)),
        pin.JointModelRY(),
        pin.JointModelPX(),
        pin.JointModelRUBZ(),
        pin.JointModelRevoluteUnaligned(unit(rng)),
    ]
    parent = 0
    for i, joint in enumerate(joints):
        parent = model.addJoint(parent, joint, se3(rng), f"j{i}")
    model.lowerPositionLimit[:] = -1.5
    model.upperPositionLimit[:] = 2.5
    model.addFrame(pin.Frame("tool", parent, se3(rng), pin.FrameType.OP_FRAME))
    return model


def test_from_pinocchio_agrees_on_unaligned_prismatic_and_unbounded_joints(rng):
    model = hand_built_model(rng)
    assert (model.nq, model.nv) == (7, 6)
    robot = Robot.from_pinocchio(model, "tool")
    assert (
        robot.joint_types == ["revolute", "prismatic", "revolute", "prismatic"] + ["revolute"] * 2
    )
    assert robot.joint_names == [f"j{i}" for i in range(6)]
    expected_limits = [(-1.5, 2.5)] * 4 + [(-np.inf, np.inf), (-1.5, 2.5)]
    np.testing.assert_array_equal(robot.limits, expected_limits)
    for frame_id in moving_frames(model):
        worst = frame_agreement(model, frame_id, rng)
        assert worst < PIN_TOL, f"{model.frames[frame_id].name}: {worst:.3e}"


def test_from_pinocchio_agrees_on_unaligned_continuous_joints(rng):
    """URDF continuous joints of unaligned axes: Pinocchio's RevoluteUnboundedUnaligned."""
    axes = [unit(rng) for _ in range(3)]
    joints = "".join(
        f'<joint name="c{i}" type="continuous"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="{0.1 * i} 0.2 0.3" rpy="0.1 {0.2 * i} 0.3"/>'
        f'<axis xyz="{a[0]} {a[1]} {a[2]}"/></joint>'
        for i, a in enumerate(axes)
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    model = pin.buildModelFromXML(f'<robot name="spun">{links}{joints}</robot>')
    kinds = {model.joints[i].shortname() for i in range(1, model.njoints)}
    assert kinds == {"JointModelRevoluteUnboundedUnaligned"}
    robot = Robot.from_pinocchio(model, "l3")
    assert np.isinf(robot.limits).all()
    for frame_id in moving_frames(model):
        worst = frame_agreement(model, frame_id, rng)
        assert worst < PIN_TOL, f"{model.frames[frame_id].name}: {worst:.3e}"


@pytest.mark.parametrize(
    "joint",
    [
        "JointModelFreeFlyer",
        "JointModelSpherical",
        "JointModelSphericalZYX",
        "JointModelPlanar",
        "JointModelTranslation",
        "JointModelHZ",
    ],
)
def test_multi_dof_and_helical_joints_on_the_chain_are_rejected(joint, rng):
    model = pin.Model()
    loose = model.addJoint(0, getattr(pin, joint)(), se3(rng), "loose")
    arm = model.addJoint(loose, pin.JointModelRZ(), se3(rng), "arm")
    model.addFrame(pin.Frame("tip", arm, se3(rng), pin.FrameType.OP_FRAME))
    side = model.addJoint(0, pin.JointModelRX(), se3(rng), "side")
    model.addFrame(pin.Frame("side_tip", side, se3(rng), pin.FrameType.OP_FRAME))
    with pytest.raises(
        singid.UnsupportedJointError, match=f"joint 'loose' has Pinocchio type '{joint}'"
    ):
        Robot.from_pinocchio(model, "tip")
    # Off the chain it does not matter.
    assert Robot.from_pinocchio(model, "side_tip").joint_names == ["side"]


def test_a_free_flyer_root_is_rejected():
    model = pin.buildModelFromUrdf(
        str(robots_dir() / "ur_description/urdf/ur5_robot.urdf"), pin.JointModelFreeFlyer()
    )
    with pytest.raises(singid.UnsupportedJointError, match=r"'root_joint'.*JointModelFreeFlyer"):
        Robot.from_pinocchio(model, "tool0")


def test_unknown_frames_list_the_model_frames():
    model = arm_model("ur_description/urdf/ur5_robot.urdf")
    names = [f.name for f in model.frames]
    assert len(names) > singid.MAX_LISTED
    for frame in ("tool1", len(names), -1):
        with pytest.raises(singid.UnknownLinkError) as info:
            Robot.from_pinocchio(model, frame)
        err = info.value
        assert err.link == str(frame)
        assert err.candidates == names[: singid.MAX_LISTED]
        assert err.omitted == len(names) - singid.MAX_LISTED
        assert str(err).endswith(f", and {err.omitted} more")
        assert "is not in the Pinocchio model; its frames are universe, world" in str(err)
    with pytest.raises(TypeError, match=r"frame name .* or index .*, not float"):
        Robot.from_pinocchio(model, 1.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"expected a pinocchio.Model, not str"):
        Robot.from_pinocchio("ur5.urdf", "tool0")
    with pytest.raises(singid.InvalidParameterError, match="'world' is fixed to the universe"):
        Robot.from_pinocchio(model, "world")


def test_from_urdf_points_a_pinocchio_model_to_from_pinocchio():
    model = arm_model("ur_description/urdf/ur5_robot.urdf")
    with pytest.raises(TypeError, match=r"not a pinocchio\.Model; .*Robot\.from_pinocchio"):
        Robot.from_urdf(model)  # type: ignore[arg-type]
