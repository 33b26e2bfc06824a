"""A kinematic simulation of a rate resolver: the honest judge of a servo (THEORY.md §11).

:func:`simulate` integrates ``q <- q + qdot dt`` under a constant or time-varying task twist
with any resolver that has ``step(q, twist, dt)``, ``robot`` and ``task_rows``
(:class:`singid.Servo` and the resolvers of :mod:`singid.baselines`), and records what the tool
actually did.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, Union

import numpy as np
import numpy.typing as npt

from ._singid import Robot

FloatArray = npt.NDArray[np.float64]
Twist = Union[Sequence[float], FloatArray, Callable[[float, FloatArray], Any]]

__all__ = ["Simulation", "simulate"]


class Resolver(Protocol):
    """What :func:`simulate` needs of a resolver."""

    @property
    def robot(self) -> Robot:
        """The robot the resolver drives."""

    @property
    def task_rows(self) -> list[int]:
        """Rows of ``[v; w]`` the twist holds."""

    def step(self, q: Any, twist: Any, dt: float) -> Any:
        """The resolver's answer at ``q`` for ``twist`` over ``dt``: an object with ``qdot``
        (n,) and ``status`` (str)."""


@dataclass(frozen=True)
class Simulation:
    """What a simulated motion did.

    Attributes
    ----------
    times : (N + 1,) seconds, from 0.
    q : (N + 1, n) joint positions.
    qdot : (N, n) joint rates commanded at each step.
    positions : (N + 1, 3) tool point positions, base frame (metres).
    rotations : (N + 1, 3, 3) tool orientations, base frame.
    commanded : (N, m) the task twist commanded at each step.
    achieved : (N, m) the task twist realised at first order, ``J(q) qdot``.
    statuses : the resolver's status at each step.
    """

    times: FloatArray
    q: FloatArray
    qdot: FloatArray
    positions: FloatArray
    rotations: FloatArray
    commanded: FloatArray
    achieved: FloatArray
    statuses: list[str]

    def displacement(self) -> FloatArray:
        """Task-space displacement from the start, (N + 1, m): position rows in metres, angular
        rows as the rotation vector of ``R R_0^T`` (radians)."""
        dp = self.positions - self.positions[0]
        relative = self.rotations @ self.rotations[0].T
        angle = np.arccos(np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
        axis = np.stack(
            [
                relative[:, 2, 1] - relative[:, 1, 2],
                relative[:, 0, 2] - relative[:, 2, 0],
                relative[:, 1, 0] - relative[:, 0, 1],
            ],
            axis=1,
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = np.where(angle > 1e-12, angle / (2.0 * np.sin(angle)), 0.5)
        return np.hstack([dp, axis * factor[:, None]])


def simulate(
    resolver: Resolver,
    q0: Sequence[float] | FloatArray,
    twist: Twist,
    duration: float,
    dt: float,
) -> Simulation:
    """Integrates ``q <- q + qdot dt`` for ``duration`` seconds under the task twist ``twist``
    (length m, the resolver's task rows of ``[v; w]`` in the base frame; or a callable
    ``twist(t, q)`` returning one), with ``qdot = resolver.step(q, twist, dt).qdot``.

    Parameters
    ----------
    resolver : a :class:`singid.Servo` or a resolver of :mod:`singid.baselines`.
    q0 : (n,) the start configuration.
    twist : (m,) constant twist, or a callable of the time and the configuration.
    duration, dt : seconds, positive.

    Returns
    -------
    Simulation

    Examples
    --------
    >>> import singid
    >>> robot = singid.Robot.catalog("ur5")
    >>> servo = singid.Servo(robot)
    >>> run = singid.simulate(servo, [0.3, -1.0, 0.0, 0.4, 1.1, 0.2], [0.0] * 6, 0.01, 0.002)
    >>> run.q.shape
    (6, 6)
    """
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration} must be positive and finite")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt} must be positive and finite")
    robot = resolver.robot
    rows = list(resolver.task_rows)
    n, m = robot.dof, len(rows)
    steps = max(1, round(duration / dt))
    times = np.arange(steps + 1, dtype=np.float64) * dt
    q = np.empty((steps + 1, n))
    q[0] = np.asarray(q0, dtype=np.float64)
    qdot = np.empty((steps, n))
    commanded = np.empty((steps, m))
    statuses: list[str] = []
    for k in range(steps):
        v = twist(float(times[k]), q[k].copy()) if callable(twist) else twist
        commanded[k] = np.asarray(v, dtype=np.float64)
        step = resolver.step(q[k], commanded[k], dt)
        qdot[k] = np.asarray(step.qdot, dtype=np.float64)
        statuses.append(str(step.status))
        q[k + 1] = q[k] + qdot[k] * dt
    jac = np.asarray(robot.jacobian(q[:-1]), dtype=np.float64)[:, rows, :]
    achieved = np.einsum("kij,kj->ki", jac, qdot)
    poses = np.asarray(robot.fk(q), dtype=np.float64)
    return Simulation(
        times=times,
        q=q,
        qdot=qdot,
        positions=poses[:, :3, 3],
        rotations=poses[:, :3, :3],
        commanded=commanded,
        achieved=achieved,
        statuses=statuses,
    )
