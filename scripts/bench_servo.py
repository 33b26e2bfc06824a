"""Servo scenarios: singid's Servo against first-order resolvers, judged on integrated motion.

Each scenario starts a UR5 (or a Panda) at a configuration and commands a constant task twist
for a while; every resolver runs in the same kinematic simulation (``singid.simulate``,
``q <- q + qdot dt``), with the same joint speed limit applied to all (uniform scaling of the
rate, as the servo does). The table gives, per resolver: the time until the tool has moved 1 cm
along the command, the distance along the command over the commanded distance, the RMS error
of the realised twist, the peak joint speed and acceleration, the steps over the speed limit,
and the final sigma_min/sigma_1.

    .venv/bin/python scripts/bench_servo.py              # table, and docs/servo.png
    .venv/bin/python scripts/bench_servo.py --no-plot

Scenarios (THEORY.md §11): (a) UR5 stretched elbow commanded toward the feasible side f;
(b) the same toward -f; (c) UR5 wrist theta5 = 0 commanded along +u and -u; (d) UR5 at q = 0
along +-u, and at the upright pose along directions spread over its three lost directions
(inside or outside the reachable cone); (e) a Panda fold commanded toward f; (f) a
teleoperation line through a wrist singularity, and (f') one whose twist lies in the range of J
where it crosses; (g) random regular configurations, against the
exact inverse.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

import singid
from singid.scenarios import DT, Metrics, measure, resolvers, table

SPEED = 0.05  # m/s (or rad/s) along the command
UR5_SPEED_LIMIT = math.pi  # rad/s, every joint
PANDA_SPEED_LIMIT = 2.0


def run(
    name: str,
    robot: singid.Robot,
    q0: np.ndarray,
    twist: Any,
    direction: np.ndarray,
    duration: float,
    limit: float,
    runs: dict[str, dict[str, Any]],
) -> list[tuple[str, str, Metrics]]:
    rows = []
    speed = float(np.linalg.norm(twist))
    for key, resolver in resolvers(robot, limit).items():
        sim = singid.simulate(resolver, q0, twist, duration, DT)
        rows.append((name, key, measure(robot, sim, direction, limit, speed, resolver.task_rows)))
        runs.setdefault(name, {})[key] = sim
    return rows


def pose_error(robot: singid.Robot, q: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The 6-vector from the pose at ``q`` to ``target`` (position, rotation vector)."""
    pose = robot.fk(q)
    dp = target[:3, 3] - pose[:3, 3]
    relative = target[:3, :3] @ pose[:3, :3].T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(relative) - 1.0) / 2.0)))
    axis = np.array(
        [
            relative[2, 1] - relative[1, 2],
            relative[0, 2] - relative[2, 0],
            relative[1, 0] - relative[0, 1],
        ]
    )
    factor = angle / (2.0 * math.sin(angle)) if angle > 1e-12 else 0.5
    return np.concatenate([dp, axis * factor])


def inverse_kinematics(robot: singid.Robot, target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Damped Newton on the pose error from ``q``."""
    for _ in range(200):
        e = pose_error(robot, q, target)
        if np.linalg.norm(e) < 1e-12:
            break
        j = robot.jacobian(q)
        q = q + j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(6), e)
    return q


def teleop_line(robot: singid.Robot) -> tuple[np.ndarray, np.ndarray]:
    """A constant tool twist that drives the UR5's wrist into its singularity: at the start
    (theta5 = 0.3) it is the twist of theta5 turning at -0.3 rad/s, so that the straight tool
    line reaches the wrist singularity after about a second and carries on past it."""
    q0 = np.array([0.3, -1.0, 0.7, 0.4, 0.3, 0.2])
    e5 = np.zeros(6)
    e5[4] = -0.3
    return q0, robot.jacobian(q0) @ e5


def line_in_range(robot: singid.Robot) -> tuple[np.ndarray, np.ndarray]:
    """A constant tool twist that crosses the UR5's wrist singularity where it lies in the range
    of J: the twist of theta5 turning at -0.3 rad/s at the singular pose, and the start one
    second before it on the exact inverse's path (RK4 backwards from just off the crossing)."""
    crossing = np.array([0.3, -1.0, 0.7, 0.4, 0.0, 0.2])
    e5 = np.zeros(6)
    e5[4] = -0.3
    twist = robot.jacobian(crossing) @ e5

    def back(q: np.ndarray) -> np.ndarray:
        return -np.linalg.solve(robot.jacobian(q), twist)

    h = 1e-3
    q = crossing - h * e5
    for _ in range(999):
        k1 = back(q)
        k2 = back(q + h / 2 * k1)
        k3 = back(q + h / 2 * k2)
        k4 = back(q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q, twist


def regular_check(robot: singid.Robot, count: int) -> float:
    """(g): the largest relative difference between the servo's rate and the exact inverse at
    random configurations with sigma_min/sigma_1 > 0.05."""
    rng = np.random.default_rng(0)
    servo = singid.Servo(robot, position_limits=False)
    worst = 0.0
    done = 0
    while done < count:
        q = rng.uniform(-math.pi, math.pi, robot.dof)
        j = robot.jacobian(q)
        sigma = np.linalg.svd(j, compute_uv=False)
        if sigma[-1] < 0.05 * sigma[0]:
            continue
        v = rng.normal(size=6) * 0.05
        servo.reset()
        got = servo.step(q, v, DT).qdot
        exact = np.linalg.solve(j, v)
        worst = max(worst, float(np.linalg.norm(got - exact) / np.linalg.norm(exact)))
        done += 1
    return worst


def python_overhead(robot: singid.Robot) -> tuple[float, float]:
    """Mean wall time of ``Servo.step`` from Python (regular and singular configuration)."""
    servo = singid.Servo(robot)
    out = []
    for q in ([0.3, -1.1, 0.9, 0.4, 1.1, 0.2], [0.3, -1.0, 0.0, 0.4, 1.1, 0.2]):
        v = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]
        for _ in range(200):
            servo.step(q, v, DT)
        start = time.perf_counter()
        for _ in range(2000):
            servo.step(q, v, DT)
        out.append((time.perf_counter() - start) / 2000)
    return out[0], out[1]


def plot(runs: dict[str, dict[str, Any]], path: Path, directions: dict[str, np.ndarray]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in ("(a) elbow, toward f", "(c) wrist, along +u") if n in runs]
    fig, axes = plt.subplots(2, len(names), figsize=(6 * len(names), 7), squeeze=False)
    for col, name in enumerate(names):
        for key, sim in runs[name].items():
            along = sim.displacement() @ directions[name]
            robot = sim_robot[name]
            sigma = np.linalg.svd(robot.jacobian(sim.q), compute_uv=False)
            axes[0][col].plot(sim.times, along * 1e3, label=key)
            axes[1][col].semilogy(
                sim.times, np.maximum(sigma[:, -1] / sigma[:, 0], 1e-17), label=key
            )
        axes[0][col].plot(sim.times, SPEED * sim.times * 1e3, "k:", linewidth=1, label="commanded")
        axes[0][col].set_title(f"UR5 {name}")
        axes[0][col].set_ylabel("distance along the command (mm)")
        axes[1][col].set_ylabel("sigma_min / sigma_1")
        axes[1][col].set_xlabel("time (s)")
        axes[0][col].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


sim_robot: dict[str, singid.Robot] = {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-plot", action="store_true")
    parser.add_argument("--plot", default="docs/servo.png")
    args = parser.parse_args()
    ur5 = singid.Robot.catalog("ur5")
    panda = singid.Robot.catalog("panda")
    rows: list[tuple[str, str, Metrics]] = []
    runs: dict[str, dict[str, Any]] = {}
    directions: dict[str, np.ndarray] = {}

    def scenario(name, robot, q0, direction, duration=2.0, limit=UR5_SPEED_LIMIT, twist=None):
        direction = direction / np.linalg.norm(direction)
        directions[name] = direction
        sim_robot[name] = robot
        rows.extend(
            run(
                name,
                robot,
                q0,
                SPEED * direction if twist is None else twist,
                direction,
                duration,
                limit,
                runs,
            )
        )

    elbow = np.array([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
    f = ur5.analyze(elbow).feasible_direction
    scenario("(a) elbow, toward f", ur5, elbow, f)
    scenario("(b) elbow, toward -f", ur5, elbow, -f)
    wrist = np.array([0.3, -1.0, 0.7, 0.4, 0.0, 0.2])
    u = ur5.analyze(wrist).direction
    scenario("(c) wrist, along +u", ur5, wrist, u)
    scenario("(c) wrist, along -u", ur5, wrist, -u)
    zero = np.zeros(6)
    u0 = ur5.analyze(zero).direction
    scenario("(d) q = 0, along +u", ur5, zero, u0)
    scenario("(d) q = 0, along -u", ur5, zero, -u0)
    upright = np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0])
    cone = ur5.analyze(upright).cone
    assert cone is not None
    lost = cone.lost_directions
    spread = [lost[:, k] * s for k in range(lost.shape[1]) for s in (1.0, -1.0)]
    spread += [lost @ c for c in ([1, 1, 1], [1, -1, 1], [-1, 1, -1], [-1, -1, -1])]
    cone_rows = []
    for i, y in enumerate(spread):
        y = y / np.linalg.norm(y)
        verdict, _ = cone.reach(y)
        cone_rows.append((i, verdict))
        scenario(f"(d) upright, dir {i} ({verdict})", ur5, upright, y)
    families = panda.find_singularities(samples=200, seed=0)
    folds = [fam for fam in families if fam.classification == "fold"]
    if folds:
        fam = folds[0]
        fp = fam.analysis.feasible_direction
        scenario(
            f"(e) panda {fam.condition}",
            panda,
            np.asarray(fam.representative),
            fp,
            limit=PANDA_SPEED_LIMIT,
        )
    q_line, v_line = teleop_line(ur5)
    scenario("(f) teleop line", ur5, q_line, v_line, twist=v_line)
    q_range, v_range = line_in_range(ur5)
    scenario("(f') line in the range at the crossing", ur5, q_range, v_range, twist=v_range)
    print(table(rows))
    print()
    worst = regular_check(ur5, 200)
    print(
        f"(g) 200 random regular UR5 configurations: servo vs exact inverse, worst relative "
        f"difference {worst:.1e}"
    )
    regular, singular = python_overhead(ur5)
    print(
        f"Python Servo.step: {regular * 1e6:.1f} us regular, "
        f"{singular * 1e6:.1f} us at the elbow fold"
    )
    if not args.no_plot:
        plot(runs, Path(args.plot), directions)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
