"""First-order rate resolvers that singid's :class:`~singid.Servo` is measured against.

Each is a faithful implementation of a resolver in common use, with the interface of
:class:`singid.Servo` (``step(q, twist, dt)`` returning an object with ``qdot`` and ``status``,
``reset()``, ``robot`` and ``task_rows``), so that :func:`singid.simulate` runs them alike.
They act on the robot's task rows of the base-frame Jacobian (``[v; w]`` of the tool point).

- :class:`PseudoInverse`: the truncated pseudo-inverse (singular values under ``rcond * sigma_1``
  dropped).
- :class:`DampedLeastSquares`: ``qdot = J^T (J J^T + lambda^2 I)^-1 v`` with a fixed ``lambda``.
- :class:`AdaptiveDampedLeastSquares`: ``lambda^2 = (1 - (sigma_min / epsilon)^2) lambda_max^2``
  under ``sigma_min < epsilon``, zero above (Chiaverini's rule).
- :class:`MoveItServoRule`: MoveIt Servo's singularity handling: the pseudo-inverse, the command
  scaled down linearly between condition numbers 17 and 30 and halted above; both thresholds
  multiplied by 2 when a small look-ahead step along the last column of U says the command
  leaves the singularity.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ._singid import Robot

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "AdaptiveDampedLeastSquares",
    "BaselineStep",
    "DampedLeastSquares",
    "MoveItServoRule",
    "PseudoInverse",
]

_ROWS = {"full": [0, 1, 2, 3, 4, 5], "position": [0, 1, 2], "orientation": [3, 4, 5]}


@dataclass(frozen=True)
class BaselineStep:
    """The result of one baseline step: ``qdot`` (n,), ``status`` and ``details``."""

    qdot: FloatArray
    status: str
    details: dict[str, Any] = field(default_factory=dict)


class _Resolver:
    """Common parts: the robot, the task rows and the task Jacobian."""

    def __init__(self, robot: Robot, task: str | list[int] | None = None) -> None:
        self.robot = robot
        if task is None:
            task = "full"
        self.task_rows = _ROWS[task] if isinstance(task, str) else [int(r) for r in task]

    def reset(self) -> None:
        """Forget any state (these resolvers keep none)."""

    def _jacobian(self, q: FloatArray) -> FloatArray:
        return np.asarray(self.robot.jacobian(q), dtype=np.float64)[self.task_rows]

    @staticmethod
    def _check(twist: FloatArray, m: int, dt: float) -> FloatArray:
        v = np.asarray(twist, dtype=np.float64)
        if v.shape != (m,):
            raise ValueError(f"twist has shape {v.shape}, expected ({m},)")
        if not np.all(np.isfinite(v)):
            raise ValueError("twist has a non-finite entry")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt} must be positive and finite")
        return v


class PseudoInverse(_Resolver):
    """The pseudo-inverse, singular values under ``rcond * sigma_1`` truncated."""

    def __init__(
        self, robot: Robot, task: str | list[int] | None = None, *, rcond: float = 1e-6
    ) -> None:
        super().__init__(robot, task)
        self.rcond = rcond

    def step(self, q: FloatArray, twist: FloatArray, dt: float) -> BaselineStep:
        """``qdot = J^+ v``."""
        v = self._check(twist, len(self.task_rows), dt)
        qdot = np.linalg.pinv(self._jacobian(q), rcond=self.rcond) @ v
        return BaselineStep(qdot, "tracking")


class DampedLeastSquares(_Resolver):
    """Damped least squares with a fixed damping ``damping`` (lambda)."""

    def __init__(
        self, robot: Robot, task: str | list[int] | None = None, *, damping: float = 0.05
    ) -> None:
        super().__init__(robot, task)
        self.damping = damping

    def step(self, q: FloatArray, twist: FloatArray, dt: float) -> BaselineStep:
        """``qdot = J^T (J J^T + lambda^2 I)^-1 v``."""
        v = self._check(twist, len(self.task_rows), dt)
        j = self._jacobian(q)
        gram = j @ j.T + self.damping**2 * np.eye(j.shape[0])
        return BaselineStep(j.T @ np.linalg.solve(gram, v), "tracking")


class AdaptiveDampedLeastSquares(_Resolver):
    """Damped least squares with ``lambda^2 = (1 - (sigma_min/epsilon)^2) lambda_max^2`` under
    ``sigma_min < epsilon``."""

    def __init__(
        self,
        robot: Robot,
        task: str | list[int] | None = None,
        *,
        epsilon: float = 0.05,
        max_damping: float = 0.1,
    ) -> None:
        super().__init__(robot, task)
        self.epsilon = epsilon
        self.max_damping = max_damping

    def step(self, q: FloatArray, twist: FloatArray, dt: float) -> BaselineStep:
        """The adaptive-damping rate."""
        v = self._check(twist, len(self.task_rows), dt)
        j = self._jacobian(q)
        sigma_min = float(np.linalg.svd(j, compute_uv=False)[-1])
        lam2 = 0.0
        if sigma_min < self.epsilon:
            lam2 = (1.0 - (sigma_min / self.epsilon) ** 2) * self.max_damping**2
        gram = j @ j.T + lam2 * np.eye(j.shape[0])
        status = "damped" if lam2 > 0 else "tracking"
        return BaselineStep(j.T @ np.linalg.solve(gram, v), status, {"damping": lam2**0.5})


class MoveItServoRule(_Resolver):
    """MoveIt Servo's rule (``velocityScalingFactorForSingularity``): the pseudo-inverse, scaled
    by ``1 - (k - lower)/(upper - lower)`` for condition numbers ``k`` between ``lower`` (17)
    and ``upper`` (30), halted above ``upper``; both thresholds times ``leaving_multiplier`` (2)
    when the command points away from the singularity, judged by the condition number after
    a look-ahead step ``J^+ u_m / 100`` along the last column of U."""

    def __init__(
        self,
        robot: Robot,
        task: str | list[int] | None = None,
        *,
        lower: float = 17.0,
        upper: float = 30.0,
        leaving_multiplier: float = 2.0,
    ) -> None:
        super().__init__(robot, task)
        self.lower = lower
        self.upper = upper
        self.leaving_multiplier = leaving_multiplier

    @staticmethod
    def _condition(sigma: npt.NDArray[np.floating[Any]]) -> float:
        return float(sigma[0] / sigma[-1]) if sigma[-1] > 0 else float("inf")

    def step(self, q: FloatArray, twist: FloatArray, dt: float) -> BaselineStep:
        """The scaled pseudo-inverse rate."""
        v = self._check(twist, len(self.task_rows), dt)
        q = np.asarray(q, dtype=np.float64)
        j = self._jacobian(q)
        u, sigma, vt = np.linalg.svd(j)
        condition = self._condition(sigma)
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = vt.T[:, : len(sigma)] @ np.diag(1.0 / sigma) @ u.T
        if not np.all(np.isfinite(inverse)):
            return BaselineStep(np.zeros(len(q)), "halt", {"condition": condition})
        toward = u[:, -1].copy()
        ahead = q + inverse @ (toward / 100.0)
        ahead_sigma = np.asarray(
            np.linalg.svd(self._jacobian(ahead), compute_uv=False), dtype=np.float64
        )
        new_condition = self._condition(ahead_sigma)
        if condition >= new_condition:
            toward = -toward
        leaving = float(toward @ v) <= 0.0
        factor = self.leaving_multiplier if leaving else 1.0
        lower, upper = self.lower * factor, self.upper * factor
        qdot = inverse @ v
        if condition >= upper:
            return BaselineStep(np.zeros(len(q)), "halt", {"condition": condition})
        if condition > lower:
            scale = 1.0 - (condition - lower) / (upper - lower)
            return BaselineStep(qdot * scale, "decelerate", {"condition": condition})
        return BaselineStep(qdot, "tracking", {"condition": condition})
