"""``singid servo``: one servo scenario. singid's servo and the baselines of
:mod:`singid.baselines` run from one configuration under one constant twist in the same
kinematic simulation (:mod:`singid.scenarios`), and the table compares them."""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any, TextIO

import numpy as np

from .. import scenarios
from .._singid import Robot
from .common import (
    DH_FORMAT,
    ROWS,
    CliError,
    add_robot_options,
    configuration,
    floats,
    labelled,
    load_robot,
    num,
    paragraph,
    positive_float,
    print_json,
    robot_json,
)

SERVO_SCHEMA = "singid-servo/1"


def add_parser(commands: Any) -> None:
    """Add the command to the subparsers ``commands``."""
    servo = commands.add_parser(
        "servo",
        help="run one servo scenario: singid's servo against the baselines, in simulation",
        description=paragraph(
            "Start the robot at --q, command the constant task twist --twist for --duration "
            "seconds, and resolve it every --dt by singid's servo and by the baselines "
            "(pseudo-inverse, damped least squares, adaptive damped least squares, MoveIt "
            "Servo's rule), all under the same joint speed limit, in a kinematic simulation "
            "(q <- q + qdot dt). The table says what each did to the tool."
        ),
        epilog=SERVO_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_robot_options(servo, required=True)
    servo.add_argument(
        "--q", type=floats, required=True, metavar="Q", help="start configuration, n numbers"
    )
    servo.add_argument(
        "--twist",
        type=floats,
        required=True,
        metavar="V",
        help="constant task twist of the robot's task rows, base frame: vx vy vz (m/s) wx wy "
        "wz (rad/s) for the full task",
    )
    servo.add_argument("--duration", type=positive_float, default=2.0, help="seconds (default 2)")
    servo.add_argument(
        "--dt", type=positive_float, default=scenarios.DT, help="servo cycle (default 0.002 s)"
    )
    servo.add_argument(
        "--speed-limit",
        type=positive_float,
        default=scenarios.DEFAULT_SPEED_LIMIT,
        metavar="W",
        help="joint speed limit of every resolver (default pi rad/s)",
    )
    servo.add_argument(
        "--plot",
        metavar="FILE",
        help="write the distance along the command and sigma_min/sigma_1 against time (PNG; "
        "needs matplotlib)",
    )
    servo.add_argument("--json", action="store_true", help="machine-readable output")
    servo.set_defaults(run=run_servo)


SERVO_HELP = """\
The table, one row per resolver (scenarios.measure):
  1 cm after       time until the tool first moved 1 cm along the command ("never")
  along/commanded  distance along the command at the end over speed * duration
  RMS twist error  RMS of |J qdot - twist| over the steps
  peak joint speed, peak joint accel.
                   largest |qdot_i| and |qdot_i(k+1) - qdot_i(k)| / dt
  steps over limit steps whose rate exceeds --speed-limit
  final sigma ratio
                   sigma_min/sigma_1 at the end
  statuses         how many steps ended in each status of the resolver
Every baseline's rate is scaled uniformly under the speed limit, as singid's servo scales its
own. The baselines are first-order: at a singularity they do not move the tool along the
lost direction u (THEORY.md §11); singid's servo does, toward the side the singularity
allows.

JSON (--json), schema "singid-servo/1":
  {"schema", "robot", "q", "twist", "task_rows", "duration", "dt", "speed_limit",
   "class" (of q, Robot.analyze), "sigma_ratio",
   "resolvers": [{name, to_1cm (null: never), fraction, rms_error, peak_speed,
                  peak_acceleration, over_limit, final_ratio, lateral, statuses}]}
"""


def _plot(
    robot: Robot, runs: list[tuple[str, scenarios.Metrics, Any]], rows: list[int], path: str
) -> None:
    """Distance along the command and sigma_min/sigma_1 against time, one line per resolver."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise CliError(
            "--plot needs matplotlib; install it with pip install 'singid[plot]'"
        ) from None
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    for name, _, sim in runs:
        commanded = sim.commanded[0]
        direction = commanded / np.linalg.norm(commanded)
        along = sim.displacement()[:, rows] @ direction
        jacobians = np.asarray(robot.jacobian(sim.q), dtype=np.float64)[:, rows, :]
        sigma = np.linalg.svd(jacobians, compute_uv=False)
        axes[0].plot(sim.times, along * 1e3, label=name)
        axes[1].semilogy(sim.times, np.maximum(sigma[:, -1] / sigma[:, 0], 1e-17), label=name)
    speed = float(np.linalg.norm(runs[0][2].commanded[0]))
    axes[0].plot(
        runs[0][2].times, speed * runs[0][2].times * 1e3, "k:", linewidth=1, label="commanded"
    )
    axes[0].set_ylabel("along the command (mm)")
    axes[1].set_ylabel("sigma_min / sigma_1")
    axes[1].set_xlabel("time (s)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    try:
        fig.savefig(path)
    except (OSError, ValueError) as err:
        raise CliError(f"--plot {path}: cannot write it: {err}") from None
    finally:
        plt.close(fig)


def run_servo(args: argparse.Namespace, out: TextIO) -> int:
    """The ``servo`` command."""
    if args.robot is None and args.urdf is None and args.dh is None:
        raise CliError("servo needs a robot: give --robot NAME, --urdf FILE or --dh FILE")
    robot = load_robot(args)
    q0 = configuration(robot, args.q, "--q")
    servo = scenarios.resolvers(robot, args.speed_limit)["singid"]
    rows = list(servo.task_rows)
    twist = np.asarray(args.twist, dtype=np.float64)
    if twist.shape != (len(rows),):
        names = " ".join(ROWS[r] for r in rows)
        raise CliError(
            f"--twist has {twist.size} value(s), expected {len(rows)} (the task rows {names})"
        )
    if not np.all(np.isfinite(twist)) or not np.any(twist != 0.0):
        raise CliError("--twist must be finite and not zero")
    analysis = robot.analyze(q0)
    sigma = analysis.singular_values
    ratio = float(sigma[-1] / sigma[0]) if sigma[0] > 0 else 0.0
    runs = scenarios.run(robot, q0, twist, args.duration, args.dt, args.speed_limit)
    if args.plot:
        _plot(robot, runs, rows, args.plot)
    if args.json:
        print_json(
            {
                "schema": SERVO_SCHEMA,
                "robot": robot_json(robot),
                "q": q0,
                "twist": twist,
                "task_rows": rows,
                "duration": args.duration,
                "dt": args.dt,
                "speed_limit": args.speed_limit,
                "class": analysis.classification,
                "sigma_ratio": ratio,
                "resolvers": [
                    {"name": name, **dataclasses.asdict(metrics)} for name, metrics, _ in runs
                ],
            },
            out,
        )
        return 0
    speed = float(np.linalg.norm(twist))
    print(
        f"Robot '{robot.name}' from q = {labelled(robot.joint_names, q0, 4)}: "
        f"{analysis.classification}, sigma_min/sigma_1 = {num(ratio, 2)}",
        file=out,
    )
    print(
        f"twist {labelled([ROWS[r] for r in rows], twist, 4)} ({num(speed, 3)} along it) for "
        f"{num(args.duration, 4)} s, dt {num(args.dt, 3)} s, joint speed limit "
        f"{num(args.speed_limit, 4)}",
        file=out,
    )
    print(file=out)
    print(scenarios.table([("command", name, metrics) for name, metrics, _ in runs]), file=out)
    if args.plot:
        print(f"\nwrote {args.plot}", file=out)
    if math.isnan(runs[0][1].to_1cm):
        print(
            "\nsingid's servo did not move the tool 1 cm along the command: see its statuses "
            "(blocked: the command points where the singularity does not let the tool go)",
            file=out,
        )
    return 0
