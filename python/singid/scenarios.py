"""Servo scenarios: singid's :class:`~singid.Servo` and the baselines of :mod:`singid.baselines`
run from one start under one command in the same kinematic simulation
(:func:`singid.simulate`), and the metrics that compare them.

``scripts/bench_servo.py`` (the table of the README) and ``singid servo`` (one scenario) share
this code. Every resolver runs under the same joint speed limit: the baselines' rates are
scaled uniformly under it, as the servo scales its own.

Examples
--------
>>> import singid
>>> from singid import scenarios
>>> robot = singid.Robot.catalog("ur5")
>>> rows = scenarios.run(robot, [0.3, -1.1, 0.9, 0.4, 1.1, 0.2], [0, 0, 0.05, 0, 0, 0], 0.02)
>>> [name for name, _, _ in rows]
['singid', 'pinv', 'dls', 'adaptive dls', 'moveit rule']
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from . import baselines
from ._singid import Robot, Servo
from .simulation import Simulation, simulate

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "DEFAULT_SPEED_LIMIT",
    "DT",
    "Limited",
    "Metrics",
    "measure",
    "resolvers",
    "run",
    "table",
]

#: Servo cycle of the scenarios (seconds).
DT = 0.002
#: Joint speed limit of every resolver, rad/s (or m/s), unless told otherwise.
DEFAULT_SPEED_LIMIT = math.pi
#: Distance along the command (metres, or radians for a pure rotation) whose first arrival is
#: timed.
REACH = 0.01


class Limited:
    """A baseline under the servo's speed limit: its rate scaled uniformly under ``limit``."""

    def __init__(self, inner: Any, limit: float) -> None:
        self.inner = inner
        self.limit = limit
        self.robot = inner.robot
        self.task_rows = inner.task_rows

    def reset(self) -> None:
        """Forget the inner resolver's state."""
        self.inner.reset()

    def step(self, q: Any, twist: Any, dt: float) -> baselines.BaselineStep:
        """The inner resolver's step, scaled under the limit (a non-finite rate: zero)."""
        step = self.inner.step(q, twist, dt)
        qdot = np.asarray(step.qdot, dtype=np.float64)
        peak = float(np.abs(qdot).max()) if np.all(np.isfinite(qdot)) else math.inf
        if not math.isfinite(peak):
            return baselines.BaselineStep(np.zeros_like(qdot), "non_finite")
        if peak > self.limit:
            qdot = qdot * (self.limit / peak)
        return baselines.BaselineStep(qdot, step.status)


def resolvers(robot: Robot, limit: float = DEFAULT_SPEED_LIMIT) -> dict[str, Any]:
    """singid's servo and the baselines, all under the joint speed limit ``limit``, by name."""
    return {
        "singid": Servo(robot, max_joint_speed=limit),
        "pinv": Limited(baselines.PseudoInverse(robot), limit),
        "dls": Limited(baselines.DampedLeastSquares(robot, damping=0.05), limit),
        "adaptive dls": Limited(baselines.AdaptiveDampedLeastSquares(robot), limit),
        "moveit rule": Limited(baselines.MoveItServoRule(robot), limit),
    }


@dataclass
class Metrics:
    """What one resolver did in one scenario.

    Attributes
    ----------
    to_1cm : seconds until the tool first moved ``REACH`` along the command (NaN: never).
    fraction : distance along the command at the end over the commanded distance.
    rms_error : RMS norm of the realised twist ``J qdot`` minus the commanded one.
    peak_speed : largest joint speed.
    peak_acceleration : largest joint acceleration (difference quotient of the rates).
    over_limit : steps whose rate exceeds the speed limit.
    final_ratio : ``sigma_min/sigma_1`` at the end.
    lateral : largest displacement across the command.
    statuses : how many steps had each status.
    """

    to_1cm: float
    fraction: float
    rms_error: float
    peak_speed: float
    peak_acceleration: float
    over_limit: int
    final_ratio: float
    lateral: float
    statuses: dict[str, int]


def measure(
    robot: Robot,
    sim: Simulation,
    direction: FloatArray,
    limit: float,
    speed: float,
    rows: Sequence[int],
) -> Metrics:
    """The metrics of a run commanded at ``speed`` along the unit task ``direction`` (over the
    task rows ``rows``)."""
    disp = sim.displacement()[:, list(rows)]
    along = disp @ direction
    reached = np.nonzero(along >= REACH)[0]
    commanded = speed * sim.times[-1]
    lateral = np.linalg.norm(disp - np.outer(along, direction), axis=1)
    sigma = np.linalg.svd(robot.jacobian(sim.q[-1])[list(rows)], compute_uv=False)
    dt = float(sim.times[1] - sim.times[0])
    acc = np.abs(np.diff(sim.qdot, axis=0)).max() / dt if len(sim.qdot) > 1 else 0.0
    return Metrics(
        to_1cm=float(sim.times[reached[0]]) if len(reached) else math.nan,
        fraction=float(along[-1] / commanded) if commanded > 0 else math.nan,
        rms_error=float(np.sqrt(np.mean(np.sum((sim.achieved - sim.commanded) ** 2, axis=1)))),
        peak_speed=float(np.abs(sim.qdot).max()),
        peak_acceleration=float(acc),
        over_limit=int(np.sum(np.abs(sim.qdot).max(axis=1) > limit * (1 + 1e-9))),
        final_ratio=float(sigma[-1] / sigma[0]) if sigma[0] > 0 else 0.0,
        lateral=float(lateral.max()),
        statuses={s: sim.statuses.count(s) for s in dict.fromkeys(sim.statuses)},
    )


def run(
    robot: Robot,
    q0: Sequence[float] | FloatArray,
    twist: Sequence[float] | FloatArray,
    duration: float,
    dt: float = DT,
    limit: float = DEFAULT_SPEED_LIMIT,
) -> list[tuple[str, Metrics, Simulation]]:
    """Every resolver of :func:`resolvers` from ``q0`` under the constant task ``twist`` (the
    servo's task rows, base frame) for ``duration`` seconds: ``(name, metrics, simulation)``,
    the metrics measured along the twist's direction."""
    v = np.asarray(twist, dtype=np.float64)
    speed = float(np.linalg.norm(v))
    if speed == 0.0:
        raise ValueError("the twist is zero: there is no direction to measure along")
    direction = v / speed
    out = []
    for name, resolver in resolvers(robot, limit).items():
        sim = simulate(resolver, q0, v, duration, dt)
        metrics = measure(robot, sim, direction, limit, speed, resolver.task_rows)
        out.append((name, metrics, sim))
    return out


def _reach(metrics: Metrics) -> str:
    return "never" if math.isnan(metrics.to_1cm) else f"{metrics.to_1cm:.3f} s"


def table(rows: Sequence[tuple[str, str, Metrics]]) -> str:
    """A Markdown table of ``(scenario, resolver, metrics)`` rows."""
    lines = [
        "| scenario | resolver | 1 cm after | along / commanded | RMS twist error | "
        "peak joint speed | peak joint accel. | steps over limit | final sigma ratio | statuses |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, key, m in rows:
        statuses = ", ".join(f"{k} {v}" for k, v in m.statuses.items())
        lines.append(
            f"| {name} | {key} | {_reach(m)} | {m.fraction:.1%} | {m.rms_error:.4f} | "
            f"{m.peak_speed:.2f} | {m.peak_acceleration:.0f} | {m.over_limit} | "
            f"{m.final_ratio:.1e} | {statuses} |"
        )
    return "\n".join(lines)
