"""Peer check against Pinocchio on the UR5 and Panda URDFs of example-robot-data.

Both libraries load the same URDF file. Joints are matched by name, and at 20 random
configurations per chain the tip's FK, its Jacobian in the three frames and the kinematic Hessian
must agree to 1e-10.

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
