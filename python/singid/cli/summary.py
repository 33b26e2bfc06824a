"""``singid summary``: a robot's joints, then its tool pose and Jacobian at a configuration."""

from __future__ import annotations

import argparse
from typing import Any, TextIO

import numpy as np

from .._singid import Robot
from .common import (
    DH_FORMAT,
    ROWS,
    FloatArray,
    add_robot_options,
    configuration,
    floats,
    load_robot,
    paragraph,
    sample_configuration,
)


def add_parser(commands: Any) -> None:
    """Add the command to the subparsers ``commands``."""
    summary = commands.add_parser(
        "summary",
        help="joints, tool pose and Jacobian of a robot at a sample configuration",
        description=paragraph(
            "Print a robot's joints, then its tool pose and Jacobian at a sample configuration."
        ),
        epilog=DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_robot_options(summary)
    summary.add_argument(
        "--q",
        type=floats,
        metavar="Q",
        help="configuration, n numbers separated by commas or spaces, optionally in brackets "
        "(default: a sample one)",
    )
    summary.add_argument(
        "--frame",
        default="base",
        choices=("base", "tool", "spatial"),
        help="frame of the Jacobian (default: base)",
    )
    summary.add_argument(
        "--precision", type=int, default=4, metavar="DIGITS", help="digits shown (default: 4)"
    )
    summary.set_defaults(run=run_summary)


# --------------------------------------------------------------------------------------------
# summary
# --------------------------------------------------------------------------------------------


def _matrix(m: FloatArray, precision: int) -> str:
    return np.array2string(
        m, precision=precision, suppress_small=True, max_line_width=200, floatmode="fixed"
    )


def _bound(value: float) -> str:
    return "-" if np.isinf(value) else f"{value:.6g}"


def print_summary(robot: Robot, q: FloatArray, args: argparse.Namespace, out: TextIO) -> None:
    """Print the summary of ``robot`` at ``q``."""
    # Everything that can fail on bad input runs before anything is printed.
    pose = robot.fk(q)
    jacobian = robot.jacobian(q, frame=args.frame)
    letters = "".join(t[0].upper() for t in robot.joint_types)
    print(f"Robot '{robot.name}': {robot.dof} joints ({letters})", file=out)
    width = max(len("name"), *(len(n) for n in robot.joint_names))
    print(f"  {'#':>2}  {'name':<{width}}  {'type':<9}  {'lower':>9}  {'upper':>9}", file=out)
    for i, (name, kind, (lo, hi)) in enumerate(
        zip(robot.joint_names, robot.joint_types, robot.limits)
    ):
        print(
            f"  {i + 1:>2}  {name:<{width}}  {kind:<9}  {_bound(lo):>9}  {_bound(hi):>9}",
            file=out,
        )
    print(file=out)
    values = ", ".join(f"{v:.{args.precision}f}" for v in q)
    print(f"Configuration q = [{values}]", file=out)
    print("Tool pose T = fk(q), base frame:", file=out)
    print(_matrix(pose, args.precision), file=out)
    print(file=out)
    print(f"Jacobian J(q), frame '{args.frame}', rows [v; w] = {' '.join(ROWS)}:", file=out)
    print(_matrix(jacobian, args.precision), file=out)


def run_summary(args: argparse.Namespace, out: TextIO) -> int:
    """The ``summary`` command."""
    robot = load_robot(args)
    q = sample_configuration(robot) if args.q is None else configuration(robot, args.q, "--q")
    print_summary(robot, q, args, out)
    return 0
