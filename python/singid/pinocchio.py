"""Robots from Pinocchio models: the serial chain from the universe to one frame.

:meth:`singid.Robot.from_pinocchio` calls :func:`robot_from_model`; :func:`chain_configuration`
turns a Pinocchio configuration into the robot's. Pinocchio (PyPI package ``pin``) is optional:
it is imported when a function here is called.

The chain holds the joints from the universe down to the frame's parent joint. Each keeps its
placement ``model.jointPlacements[i]`` as origin and its Pinocchio name; the frame's placement
in that joint becomes the flange. The robot's base frame is Pinocchio's world frame, so
``robot.jacobian(q, "base")`` is ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` and
``robot.fk(q)`` is ``data.oMf[frame]``.

Joint types:

- ``JointModelRX``/``RY``/``RZ`` and ``JointModelRevoluteUnaligned`` become revolute joints,
  ``JointModelPX``/``PY``/``PZ`` and ``JointModelPrismaticUnaligned`` prismatic ones, with the
  limits ``model.lowerPositionLimit``/``upperPositionLimit`` (a bound of ``±inf`` or of the
  largest float, Pinocchio's "no limit", leaves the joint unlimited);
- the unbounded revolute joints ``JointModelRUBX``/``RUBY``/``RUBZ`` and
  ``JointModelRevoluteUnboundedUnaligned`` (URDF ``continuous``) become unlimited revolute
  joints. Pinocchio stores their angle ``θ`` as ``(cos θ, sin θ)``, singid as ``θ``:
  :func:`chain_configuration` converts;
- every other joint on the chain (free-flyer, spherical, planar, translation, universal,
  helical, mimic, composite, ellipsoid) is rejected with :class:`singid.UnsupportedJointError`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ._singid import (
    MAX_LISTED,
    InvalidParameterError,
    Robot,
    ShapeError,
    UnknownLinkError,
    UnsupportedJointError,
)

__all__ = ["chain_configuration", "robot_from_model"]

FloatArray = npt.NDArray[np.float64]

_AXES = "XYZ"
# Pinocchio's short joint names: one-dof bounded joints, with their kind.
_BOUNDED = {
    **{f"JointModelR{axis}": "revolute" for axis in _AXES},
    **{f"JointModelP{axis}": "prismatic" for axis in _AXES},
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelPrismaticUnaligned": "prismatic",
}
# Unbounded revolute joints: angle stored as (cos, sin), nq = 2, nv = 1.
_UNBOUNDED = {f"JointModelRUB{axis}" for axis in _AXES} | {"JointModelRevoluteUnboundedUnaligned"}


def _pinocchio() -> Any:
    """The ``pinocchio`` module, or a ``ModuleNotFoundError`` that says how to install it."""
    try:
        return importlib.import_module("pinocchio")
    except ImportError as err:
        raise ModuleNotFoundError(
            "singid needs Pinocchio for pinocchio.Model input, and it is not installed "
            "(pip install pin)",
            name="pinocchio",
        ) from err


@dataclass(frozen=True)
class _ChainJoint:
    """One joint of the chain, as Pinocchio holds it."""

    index: int
    name: str
    kind: str
    axis: tuple[float, float, float]
    unbounded: bool
    idx_q: int


def _listed(names: list[str]) -> tuple[list[str], int, str]:
    """The first ``MAX_LISTED`` names, how many more there are, and the text that lists them."""
    shown, omitted = names[:MAX_LISTED], max(len(names) - MAX_LISTED, 0)
    text = ", ".join(shown) + (f", and {omitted} more" if omitted else "")
    return shown, omitted, text


def _unknown_frame(model: Any, frame: object) -> UnknownLinkError:
    names = [str(f.name) for f in model.frames]
    shown, omitted, text = _listed(names)
    what = f"frame id {frame}" if isinstance(frame, int) else f"frame {frame!r}"
    err = UnknownLinkError(f"{what} is not in the Pinocchio model; its frames are {text}")
    err.link = str(frame)
    err.candidates = shown
    err.omitted = omitted
    return err


def _frame_id(model: Any, frame: object) -> int:
    """The index of ``frame`` (a name or an index) in ``model.frames``."""
    if isinstance(frame, (int, np.integer)) and not isinstance(frame, bool):
        if 0 <= frame < len(model.frames):
            return int(frame)
        raise _unknown_frame(model, int(frame))
    if isinstance(frame, str):
        if model.existFrame(frame):
            return int(model.getFrameId(frame))
        raise _unknown_frame(model, frame)
    raise TypeError(f"frame must be a frame name (str) or index (int), not {type(frame).__name__}")


def _chain(model: Any, frame: object) -> tuple[int, list[_ChainJoint]]:
    """The frame's index and the joints from the universe down to its parent joint."""
    pin = _pinocchio()
    if not isinstance(model, pin.Model):
        raise TypeError(f"expected a pinocchio.Model, not {type(model).__name__}")
    frame_id = _frame_id(model, frame)
    # The joints' motion subspaces S = (linear; angular), in their own frames, are constant for
    # the joint types accepted here; they hold the axes (Python has no axis for every type).
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    indices = []
    joint = int(model.frames[frame_id].parentJoint)
    while joint != 0:
        indices.append(joint)
        joint = int(model.parents[joint])
    if not indices:
        raise InvalidParameterError(
            f"invalid frame: {model.frames[frame_id].name!r} is fixed to the universe, so no "
            "joint moves it"
        )
    chain = []
    for index in reversed(indices):
        joint_model = model.joints[index]
        kind_name = str(joint_model.shortname())
        name = str(model.names[index])
        unbounded = kind_name in _UNBOUNDED
        if kind_name in _BOUNDED:
            kind = _BOUNDED[kind_name]
        elif unbounded:
            kind = "revolute"
        else:
            raise UnsupportedJointError(
                f"joint {name!r} has Pinocchio type {kind_name!r}, which singid does not support "
                "(revolute and prismatic joints of any axis, and unbounded revolute ones, are)"
            )
        subspace = np.asarray(data.joints[index].S, dtype=np.float64).reshape(6)
        x, y, z = (float(c) for c in (subspace[3:] if kind == "revolute" else subspace[:3]))
        axis = (x, y, z)
        chain.append(_ChainJoint(index, name, kind, axis, unbounded, int(joint_model.idx_q)))
    return frame_id, chain


def _limit(value: float) -> float:
    """A Pinocchio bound, with its "no limit" (the largest float) read as infinity."""
    return float(np.copysign(np.inf, value)) if abs(value) >= np.finfo(np.float64).max else value


def robot_from_model(model: Any, frame: str | int) -> Robot:
    """The serial chain from the universe to ``frame`` of a Pinocchio model.

    Parameters
    ----------
    model : pinocchio.Model
        The model, for example from ``pinocchio.buildModelFromUrdf``.
    frame : str or int
        Name or index of the frame at the chain's end (a link, joint or operational frame).

    Returns
    -------
    Robot
        Named after the model, with the chain's joint names; the flange is the frame's
        placement in its parent joint, base and tool transforms are the identity.

    Raises
    ------
    ModuleNotFoundError
        If Pinocchio is not installed.
    TypeError
        If ``model`` is not a ``pinocchio.Model`` or ``frame`` neither a str nor an int.
    UnknownLinkError
        If the model has no such frame (``candidates`` lists the model's frames).
    UnsupportedJointError
        For a joint on the chain that is not revolute or prismatic (free-flyer, spherical,
        planar, ...).
    InvalidParameterError
        If the frame is fixed to the universe (no joint on the chain).
    """
    frame_id, chain = _chain(model, frame)
    limits = []
    for joint in chain:
        if joint.unbounded:
            limits.append((-np.inf, np.inf))
        else:
            lower = _limit(float(model.lowerPositionLimit[joint.idx_q]))
            upper = _limit(float(model.upperPositionLimit[joint.idx_q]))
            limits.append((lower, upper))
    return Robot.from_joints(
        [model.jointPlacements[joint.index].homogeneous for joint in chain],
        [joint.axis for joint in chain],
        joint_types=[joint.kind for joint in chain],
        names=[joint.name for joint in chain],
        limits=limits,
        flange=model.frames[frame_id].placement.homogeneous,
        name=str(model.name),
    )


def chain_configuration(model: Any, frame: str | int, q: npt.ArrayLike) -> FloatArray:
    """The configuration of ``Robot.from_pinocchio(model, frame)`` at Pinocchio's ``q``.

    Picks the chain's joints out of ``q`` and turns the ``(cos θ, sin θ)`` of an unbounded
    revolute joint into ``θ = atan2(sin θ, cos θ)``.

    Parameters
    ----------
    model : pinocchio.Model
        The model.
    frame : str or int
        The chain's end frame, as given to :meth:`singid.Robot.from_pinocchio`.
    q : array_like, shape (model.nq,) or (N, model.nq)
        Pinocchio configurations.

    Returns
    -------
    numpy.ndarray, shape (n,) or (N, n)
        The robot's configurations (radians, metres), joints in chain order.

    Raises
    ------
    ShapeError
        If ``q`` does not have ``model.nq`` entries per row.
    """
    _, chain = _chain(model, frame)
    q = np.asarray(q, dtype=np.float64)
    if q.ndim not in (1, 2) or q.shape[-1] != model.nq:
        raise ShapeError(f"q has shape {q.shape}, expected ({model.nq},) or (N, {model.nq})")
    columns = [
        np.arctan2(q[..., j.idx_q + 1], q[..., j.idx_q]) if j.unbounded else q[..., j.idx_q]
        for j in chain
    ]
    return np.stack(columns, axis=-1)
