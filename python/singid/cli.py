"""The ``singid`` command.

``singid`` alone runs the default subcommand ``summary`` on the paper's robot: its joints,
then the tool pose and the Jacobian at a sample configuration. Errors in the input are reported
on stderr with exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TextIO

import numpy as np
import numpy.typing as npt

from ._singid import Robot, SingidError, __version__, catalog_names

COMMANDS = ("summary",)
ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def _floats(text: str) -> list[float]:
    """Parse ``"0.1, 0.2 0.3"`` into floats (commas and/or spaces)."""
    try:
        return [float(part) for part in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None


def _param(text: str) -> tuple[str, float]:
    """Parse a catalog parameter ``KEY=VALUE``."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"the value of {key!r} is not a number") from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``singid``."""
    parser = argparse.ArgumentParser(
        prog="singid",
        description="Kinematic singularity identification for serial robot arms.",
        epilog="Without a command, 'summary' runs (on the paper's robot unless told otherwise).",
    )
    parser.add_argument("--version", action="version", version=f"singid {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    summary = commands.add_parser(
        "summary",
        help="joints, tool pose and Jacobian of a robot at a sample configuration",
        description="Print a robot's joints, then its tool pose and Jacobian at a sample "
        "configuration.",
    )
    source = summary.add_argument_group("robot (a catalog robot, or a URDF chain)")
    source.add_argument(
        "--robot",
        default="paper",
        metavar="NAME",
        help=f"catalog robot, one of {', '.join(catalog_names())} (default: paper)",
    )
    source.add_argument(
        "--param",
        action="append",
        type=_param,
        default=[],
        metavar="KEY=VALUE",
        help="catalog parameter, e.g. a2=0.3 for the paper's robot (repeatable)",
    )
    source.add_argument("--urdf", metavar="PATH", help="load the robot from a URDF file instead")
    source.add_argument("--base", metavar="LINK", help="URDF base link (default: the root)")
    source.add_argument("--tip", metavar="LINK", help="URDF tip link (default: the only leaf)")
    summary.add_argument(
        "--q",
        type=_floats,
        metavar="Q",
        help="configuration, n numbers separated by commas or spaces (default: a sample one)",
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
    return parser


def load_robot(args: argparse.Namespace) -> Robot:
    """The robot that the options name."""
    if args.urdf is not None:
        if args.param:
            raise SingidError("--param applies to catalog robots, not to --urdf")
        return Robot.from_urdf(args.urdf, base=args.base, tip=args.tip)
    if args.base is not None or args.tip is not None:
        raise SingidError("--base and --tip apply to --urdf only")
    return Robot.catalog(args.robot, **dict(args.param))


def sample_configuration(robot: Robot) -> npt.NDArray[np.float64]:
    """A fixed, generic configuration inside the joint limits: ``0.3 + 0.1·i`` for joint ``i``,
    or, where that is outside the limits, the middle of a bounded range (0.3 inside a
    half-bounded one)."""
    q = np.arange(robot.dof, dtype=np.float64) * 0.1 + 0.3
    for i, (lower, upper) in enumerate(robot.limits):
        if lower <= q[i] <= upper:
            continue
        if np.isfinite(lower) and np.isfinite(upper):
            q[i] = 0.5 * (lower + upper)
        else:
            q[i] = lower + 0.3 if np.isfinite(lower) else upper - 0.3
    return q


def _matrix(m: npt.NDArray[np.float64], precision: int) -> str:
    return np.array2string(
        m, precision=precision, suppress_small=True, max_line_width=200, floatmode="fixed"
    )


def _bound(value: float) -> str:
    return "-" if np.isinf(value) else f"{value:.6g}"


def print_summary(
    robot: Robot, q: npt.NDArray[np.float64], args: argparse.Namespace, out: TextIO
) -> None:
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
    q = sample_configuration(robot) if args.q is None else np.asarray(args.q, dtype=float)
    print_summary(robot, q, args, out)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``singid`` with ``argv`` (default: the process arguments); return the exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if not args_list or (
        args_list[0] not in COMMANDS and args_list[0] not in ("-h", "--help", "--version")
    ):
        args_list.insert(0, "summary")
    args = build_parser().parse_args(args_list)
    try:
        status: int = args.run(args, sys.stdout)
    except SingidError as err:
        print(f"singid: error: {err}", file=sys.stderr)
        return 2
    return status


if __name__ == "__main__":
    sys.exit(main())
