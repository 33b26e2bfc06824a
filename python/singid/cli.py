"""The ``singid`` command.

``singid`` alone runs ``report`` on the paper's robot: where it is singular, which kind of
singularity each family is, which way the tool can leave it and with which joint motion.
The other commands: ``map`` (a picture of sigma_min over two joints), ``check-trajectory`` (a
CI gate for joint trajectories) and ``summary`` (joints, tool pose and Jacobian). Errors in
the input are reported on stderr as ``singid: error: <message>`` with exit status 2, never
as a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from ._singid import (
    AmbiguousTipError,
    Analysis,
    Escape,
    Family,
    InvalidParameterError,
    NoPathError,
    ReachableCone,
    Robot,
    SingidError,
    UnknownLinkError,
    UnknownRobotError,
    __version__,
    catalog_names,
)
from .slices import (
    UNRESOLVED,
    SliceCurve,
    SliceEscape,
    determinant,
    slice_singularities,
)

COMMANDS = ("report", "map", "check-trajectory", "summary")
ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
REPORT_SCHEMA = "singid-report/2"
TRAJECTORY_SCHEMA = "singid-check-trajectory/1"

#: Default relative rank tolerance of the analysis (``Robot.analyze``'s ``rank_rtol``).
RANK_RTOL = 1e-4
#: Default near-singular threshold relative to sigma_1 (``Robot.analyze``'s ``threshold``).
NEAR_SINGULAR = 1e-2
#: Class colours of the map, by class name.
CLASS_COLOURS = {
    "fold": "#d62728",
    "two_sided": "#1f77b4",
    "degenerate": "#ff7f0e",
    "higher_corank": "#9467bd",
    "self_motion": "#2ca02c",
    "unresolved": "#7f7f7f",
}
#: Samples of ``ReachableCone.coverage`` in the report.
COVERAGE_SAMPLES = 400

FloatArray = npt.NDArray[np.float64]
JsonDict = dict[str, Any]


class CliError(Exception):
    """Bad input to a command: reported as ``singid: error: ...`` with exit status 2."""


# --------------------------------------------------------------------------------------------
# Argument parsing
# --------------------------------------------------------------------------------------------


#: Options whose value is a list of numbers, which may start with a minus sign.
VECTOR_OPTIONS = ("--q", "--range")


def _floats(text: str) -> list[float]:
    """Parse ``"0.1, 0.2 0.3"`` or ``"[-0.1, 0.2, 0.3]"`` into floats (commas and/or spaces,
    optionally in square brackets)."""
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    try:
        values = [float(part) for part in body.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}")
    return values


def _attach_vector_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--q -1.5,0`` written as ``--q=-1.5,0``.

    argparse takes a separate value that starts with ``-`` for an option unless it is a single
    number; joining it to its option keeps vectors with a negative first entry.
    """
    out: list[str] = []
    k = 0
    while k < len(argv):
        token = argv[k]
        if token in VECTOR_OPTIONS and k + 1 < len(argv) and argv[k + 1].startswith("-"):
            try:
                _floats(argv[k + 1])
            except argparse.ArgumentTypeError:
                pass
            else:
                out.append(f"{token}={argv[k + 1]}")
                k += 2
                continue
        out.append(token)
        k += 1
    return out


def _param(text: str) -> tuple[str, float]:
    """Parse a catalog parameter ``KEY=VALUE``."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"the value of {key!r} is not a number") from None


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"must be in 0 .. 2**64 - 1, got {value}")
    return value


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {value}")
    return value


def _range(text: str) -> tuple[float, float]:
    values = _floats(text)
    if len(values) != 2 or not all(math.isfinite(v) for v in values) or values[0] >= values[1]:
        raise argparse.ArgumentTypeError(f"expected LO,HI with LO < HI, got {text!r}")
    return values[0], values[1]


DH_FORMAT = """\
DH table files (--dh FILE): one header line, then one line per joint, base to tip. Fields are
separated by commas or by whitespace. Columns, named in the header in any order (case does not
matter):
  type      R (revolute) or P (prismatic); 'revolute'/'prismatic' also work
  a, alpha, d, theta
            the DH parameters; for a revolute joint theta is the offset added to q, for a
            prismatic joint d is
  name      optional: joint names (default joint1, joint2, ...)
  lower, upper
            optional, together: joint limits; an empty field or '-' means unlimited
Lines starting with '#' are comments, except two settings:
  # convention: standard | modified   (default standard: Rz(theta) Tz(d) Tx(a) Rx(alpha);
                                        modified (Craig): Rx(alpha) Tx(a) Rz(theta) Tz(d), row i
                                        holding a_(i-1) and alpha_(i-1))
  # angles: radians | degrees         (default radians; applies to alpha, theta and the limits
                                        of revolute joints)
Lengths are in metres. Example (the UR5):
  type, a, alpha, d, theta
  R, 0, 1.5707963, 0.089159, 0
  R, -0.425, 0, 0, 0
  R, -0.39225, 0, 0, 0
  R, 0, 1.5707963, 0.10915, 0
  R, 0, -1.5707963, 0.09465, 0
  R, 0, 0, 0.0823, 0
"""


def _paragraph(text: str) -> str:
    """``text`` wrapped for a help screen (the raw formatter keeps line breaks as written)."""
    return textwrap.fill(text, 92)


def _add_robot_options(parser: argparse.ArgumentParser) -> None:
    source = parser.add_argument_group(
        "robot (one of --robot, --urdf, --dh; default: --robot paper)"
    )
    choice = source.add_mutually_exclusive_group()
    choice.add_argument(
        "--robot",
        metavar="NAME",
        help=f"catalog robot, one of {', '.join(catalog_names())} (default: paper)",
    )
    choice.add_argument("--urdf", metavar="FILE", help="load the robot from a URDF file")
    choice.add_argument(
        "--dh", metavar="FILE", help="load the robot from a DH table file (format below)"
    )
    source.add_argument(
        "--param",
        action="append",
        type=_param,
        default=[],
        metavar="KEY=VALUE",
        help="catalog parameter, e.g. a2=0.3 for the paper's robot (repeatable)",
    )
    source.add_argument("--base", metavar="LINK", help="URDF base link (default: the root)")
    source.add_argument("--tip", metavar="LINK", help="URDF tip link (default: the only leaf)")


def _add_analysis_options(parser: argparse.ArgumentParser, *, threshold_help: str) -> None:
    parser.add_argument(
        "--task",
        choices=("full", "position", "orientation"),
        help="task rows of the tool point's twist [v; w]: all six, the linear three or the "
        "angular three (default: the robot's task, full for spatial arms)",
    )
    parser.add_argument("--threshold", type=_fraction, metavar="T", help=threshold_help)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``singid``."""
    parser = argparse.ArgumentParser(
        prog="singid",
        description=_paragraph(
            "Kinematic singularity identification for serial robot arms: where a "
            "manipulator is singular, which kind of singularity, and which way the tool can "
            "move out."
        ),
        epilog="Without a command, 'report' runs (on the paper's robot unless told "
        "otherwise). 'singid COMMAND --help' describes each command.",
    )
    parser.add_argument("--version", action="version", version=f"singid {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    _build_report(commands)
    _build_map(commands)
    _build_check(commands)
    _build_summary(commands)
    return parser


def _build_report(commands: Any) -> None:
    report = commands.add_parser(
        "report",
        help="the robot's singular families: class, feasible direction, escape motion",
        description=_paragraph(
            "Search the robot's singular configurations (seeded sampling and Newton "
            "projection onto sigma_min = 0) and print, per family, the defining condition, the "
            "class, which way the tool can leave and the joint motion that does it. With --q, "
            "analyse that one configuration instead."
        ),
        epilog=REPORT_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_robot_options(report)
    report.add_argument(
        "--q",
        type=_floats,
        metavar="Q",
        help="analyse this configuration instead of searching: n numbers separated by commas or "
        "spaces, optionally in brackets, e.g. '[-1.57, 0, 0, 0, 0, 0]'",
    )
    report.add_argument(
        "--samples", type=_positive_int, default=200, help="sampled configurations (default 200)"
    )
    report.add_argument("--seed", type=_seed, default=0, help="seed of the sampling (default 0)")
    _add_analysis_options(
        report,
        threshold_help="near-singular threshold sigma_min/sigma_1 (default 0.01)",
    )
    report.add_argument("--json", action="store_true", help="machine-readable output")
    report.set_defaults(run=run_report)


def _build_map(commands: Any) -> None:
    map_ = commands.add_parser(
        "map",
        help="picture of sigma_min and the singular curves over two joints (needs matplotlib)",
        description=_paragraph(
            "Draw sigma_min over a slice of joint space spanned by two joints (the "
            "others fixed), the singular curves coloured by class, and the escaping joint motion "
            "at points on them. Needs matplotlib: pip install 'singid[plot]'."
        ),
        epilog=MAP_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_robot_options(map_)
    map_.add_argument(
        "--joints",
        required=True,
        metavar="I,J",
        help="the two joints of the slice, numbered from 1 (joint1 is 1), e.g. 2,3",
    )
    map_.add_argument("--out", required=True, metavar="FILE", help="output image (PNG)")
    map_.add_argument(
        "--q",
        type=_floats,
        metavar="Q",
        help="values of all n joints; the two plotted ones are ignored (default: the sample "
        "configuration 0.3 + 0.1*(i-1) of 'summary')",
    )
    map_.add_argument(
        "--resolution", type=_positive_int, default=200, help="grid points per axis (default 200)"
    )
    map_.add_argument(
        "--samples",
        type=_positive_int,
        default=200,
        help="sampled configurations of the singularity search that finds the one-joint "
        "singular sets (default 200)",
    )
    map_.add_argument("--seed", type=_seed, default=0, help="seed of that search (default 0)")
    map_.add_argument(
        "--range",
        type=_range,
        metavar="LO,HI",
        help="range of both plotted joints (default: their limits, within [-pi, pi])",
    )
    _add_analysis_options(
        map_,
        threshold_help="near-singular threshold sigma_min/sigma_1 (default 0.01)",
    )
    map_.set_defaults(run=run_map)


def _build_check(commands: Any) -> None:
    check = commands.add_parser(
        "check-trajectory",
        help="find singular crossings and near approaches along a joint trajectory (CI gate)",
        description=_paragraph(
            "Read a joint trajectory and report its near approaches to singular "
            "configurations and its crossings of singular sets, with the class at each crossing "
            "and whether the tool path can pass through it. Exit status 0: no infeasible crossing; "
            "1: at least one; 2: bad usage or input."
        ),
        epilog=CHECK_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    check.add_argument("file", metavar="FILE", help="trajectory: .csv (or text) or .npy")
    _add_robot_options(check)
    check.add_argument(
        "--time-column",
        action="store_true",
        help="the first column is time (also assumed when a CSV header names it t or time)",
    )
    _add_analysis_options(
        check,
        threshold_help="near approach: a local minimum of sigma_min/sigma_1 under T (default 0.01)",
    )
    check.add_argument("--json", action="store_true", help="machine-readable output")
    check.set_defaults(run=run_check_trajectory)


def _build_summary(commands: Any) -> None:
    summary = commands.add_parser(
        "summary",
        help="joints, tool pose and Jacobian of a robot at a sample configuration",
        description=_paragraph(
            "Print a robot's joints, then its tool pose and Jacobian at a sample configuration."
        ),
        epilog=DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_robot_options(summary)
    summary.add_argument(
        "--q",
        type=_floats,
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


REPORT_HELP = """\
What the report says (THEORY.md). "Toward a side" always means with the regular task rows
held (at rest, as in the paper):
  condition   the joints that define the singular set and, for one joint, its values
  class       fold: the tool can leave the singularity only toward f = sign(A)*u, never
              toward -f (u: the lost task direction, in singid's canonical sign); two_sided:
              both sides of u reachable (A indefinite, or A = 0 at a cusp: the cubic
              coefficient kappa = T0 + 3 c.w0 of d on the fibre of the regular rows is not
              0); self_motion: A = 0, kappa = 0 and the fibre is a curve of singular
              configurations with one tool pose (every wrist singularity of the common 6R
              arms): the tool cannot move along +u or -u locally, and both sides open after
              a reconfiguration along the self-motion with the tool at rest; degenerate:
              A = 0, kappa = 0 and no self-motion: undecided; higher_corank: rank lost by 2
              or more, reported as the cone of lost directions reachable at second order
  A, A_unit   d'' = A qs_dot^2 along u for the chosen secondary joint qs (qs_dot = 1, as in
              the paper), and A for a unit null vector (A / |N|^2)
  kappa       (cusps) d ~ kappa s^3/6 on the fibre q0 + s N + s^2 w0/2 of the regular rows
  escape      the joint rate qdot = N qs_dot and acceleration qddot that start the tool along
              the direction with d'' = 1 (order 2) or d''' = 1 (order 3, a cusp), from
              Robot.escape; qdot and -qdot both work at order 2. At a self-motion: the
              reconfiguration with the tool at rest (joint travel, arc length in joint
              space), then the joint rate that tracks the direction at unit speed with every
              task row exact
  cone        (higher_corank) margin > 0: the reachable cone lies strictly inside the
              half-space axis.y > 0 (margin = max over unit v of lambda_min(sum v_k A_k));
              coverage: the fraction of the lost directions inside it; then, for each +u_k
              and -u_k, inside, outside or undecided (on the boundary). The basis u_k of the
              lost subspace is arbitrary (any rotation of it is an equally valid SVD): only
              the cone is a property of the robot
Task vectors are labelled vx vy vz (linear velocity of the tool point) wx wy wz (angular
velocity), base frame.

JSON (--json), schema "singid-report/2" ("singid-report/1" had per-basis "verdicts" where
"cone" is now):
  {"schema", "robot": {name, dof, joint_names, joint_types},
   "task": {rows, row_names}, "search": {samples, seed, threshold, rank_rtol},
   "families": [{condition, joints (0-based), joint_names, values, count, class, corank,
                 representative, sigma_min, sigma_ratio, u, A, A_unit, A_eigenvalues,
                 feasible_direction (fold, else null), side ("+u"/"-u"/null), reading,
                 third_order {kappa, T0, c_norm} (where A vanishes, else null),
                 two_sided_cause ("indefinite_A", "cusp" or null), self_motion_tangent,
                 cone {margin, axis, in_half_space, coverage, coverage_samples, degenerate,
                       lost_directions, basis [{u, plus, minus, plus_null_rate,
                       minus_null_rate}]} (higher_corank, else null),
                 escape {side, direction, feasibility ("feasible", "infeasible",
                         "undecided", "after_reconfiguration"), order, qdot, qddot, qdddot,
                         predicted, reason, reconfiguration {q, joint_travel, arc_length,
                         pose_drift, qdot_after, residual_alignment} or null}
                        (toward f for a fold, +u otherwise; null when not singular and at
                        corank >= 2),
                 escapes [each side], branches [per value of a one-joint family: value, q and
                 the same per-configuration fields]}]}
  With --q, "configuration" (the per-configuration fields, plus q, rank, singular_values)
  replaces "search" and "families". Absent numbers are null.
"""

MAP_HELP = """\
The picture: sigma_min of the task Jacobian (grey scale, from Robot.classify) over the grid of
the two joints, and the singular curves of the slice, coloured by the class there (fold red,
two-sided blue, degenerate orange, higher corank purple, self-motion green, grey where det J
= 0 but the point is not singular to the rank tolerance). The curves come from three places:
  lines     q_k = value of the one-joint singular sets that the singularity search finds
            (--samples, --seed: sampling and Newton projection onto sigma_min = 0, as in
            'report'), for k one of the plotted joints. Where two singular sets meet, det J
            has a double root and keeps its sign; the search still finds each set
  det J     for a square task, its zero contour where it changes sign between grid points,
            refined onto det J = 0 by Newton steps
  valleys   local minima of sigma_min along a grid line at near-singular points with the same
            sign of det J on both sides (two roots within a cell, or a touch): the cell is
            sampled finely, with det J divided by the known lines' factors so that a curve
            next to a line still shows a sign change, and each change is refined as above
            (dots). A valley where nothing is located is marked x
Arrows: at points sampled along each curve, the escaping joint motion qdot = N qs_dot of
Robot.escape restricted to the two plotted joints, toward f = sign(A)*u at a fold (toward +u
at a two-sided singularity). At order 2 qdot and -qdot both start the tool toward f, so two
arrows leave the point; at order 3 (a cusp) only qdot does. A self-motion has no local escape
(the robot first reconfigures along it with the tool at rest), so no arrows are drawn on it.
A non-square task has no det J: the lines, the dashed contour sigma_min/sigma_1 = threshold
and the singular grid points are drawn. Joints are numbered from 1, like the catalog's joint1
... joint6.
"""

CHECK_HELP = """\
Input. CSV or whitespace-separated text: one row per sample, one column per joint (radians,
metres), optionally a time column first; a header line is optional (it is recognised by a
field that is not a number) and a first column named t or time is the time column; '#'
lines are comments. .npy: an (N, n) or, with --time-column, (N, n+1) array. Without a time
column t is the sample index. Samples are numbered from 0.

Events. A near approach is a local minimum of sigma_min/sigma_1 under the threshold. A
crossing is a sign change of det J between two samples (square tasks), located by bisection
on the straight joint segment between them; a touch is a local minimum of sigma_min/sigma_1
under the rank tolerance (1e-4) without a sign change (any task), located by minimisation.
Each crossing and touch is analysed at its located configuration q*.

Feasibility (what exit status 1 means). At q* the trajectory's joint velocity qdot (the
difference quotient of the samples around q*) gives the regular task rates Ydot = K qdot.
Since u^T J(q*) = 0, the tool's rate along the lost direction u is zero there: the tool
path is tangent to the singular surface's image. To pass through it, from one side of that
tangent plane to the other, d = u^T x must change sign, which needs d'' = 0 at q*. So the
crossing is FEASIBLE when A qs_dot^2 + B qs_dot + C = 0 has a real root qs_dot (THEORY.md
section 4; Robot.feasible_acceleration(q*, Ydot, 0)) and INFEASIBLE when it has none: then
every joint motion through q* with these Ydot turns the tool back toward f = sign(A)*u. At
a fold the tool touches the boundary of its reachable region instead of crossing it, and a
task-space controller cannot follow a tool path through q*. (A joint-space controller can
still run the joint trajectory; the check is about its tool path.) Redundant arms: the same
with qs_dot a vector (a root exists unless A is definite and C - B A^-1 B^T / 4 has the sign
of A). Two-sided crossings are feasible (both sides reachable). Self-motion crossings (every
wrist singularity of the common 6R arms) are undecided: with the regular rows held no side of
u is reachable there, so a task-space controller cannot follow +u or -u at that configuration
without first reconfiguring along the self-motion with the tool at rest (a joint-space
controller can still run the joint trajectory). Degenerate and corank >= 2 crossings are
undecided too. Undecided crossings do not fail the check; nor does a crossing at which the
tool stops (Ydot = 0, the paper's case: it can only leave toward f). The verdict does
not depend on the time scale. The samples must be dense enough that no two sign changes of
det J fall between two samples.

JSON (--json), schema "singid-check-trajectory/1":
  {"schema", "file", "robot", "samples", "time_column", "threshold", "rank_rtol",
   "events": [{kind ("crossing", "touch", "near_approach"), index (fractional sample index),
               samples [first, last], time, q, class, corank, sigma_ratio, side ("+u"/"-u" for
               a fold: f = sign(A)*u), reading, verdict ("feasible",
               "infeasible", "undecided"; null for a near approach), ydot, coefficients
               [A, B, C], roots, trajectory_dddot (d'' of the trajectory itself along u),
               reason}],
   "crossings", "infeasible", "exit_status"}
"""


# --------------------------------------------------------------------------------------------
# Robots and files
# --------------------------------------------------------------------------------------------


def _read_text(path: str, what: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CliError(f"cannot read {what} {path}: no such file") from None
    except IsADirectoryError:
        raise CliError(f"cannot read {what} {path}: it is a directory") from None
    except (OSError, UnicodeDecodeError) as err:
        raise CliError(f"cannot read {what} {path}: {err}") from None


def _split_fields(line: str) -> list[str]:
    """Fields of a line: comma-separated when it holds a comma, else whitespace-separated."""
    if "," in line:
        return [part.strip() for part in line.split(",")]
    return line.split()


def _number(text: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CliError(f"{where}: {text!r} is not a number") from None


DH_REQUIRED = ("type", "a", "alpha", "d", "theta")
DH_OPTIONAL = ("name", "lower", "upper")


def load_dh(path: str) -> Robot:
    """Read a DH table file (format: :data:`DH_FORMAT`)."""
    text = _read_text(path, "DH file")
    convention = "standard"
    degrees = False
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            key, value = key.strip().lower(), value.strip().lower()
            if sep and key == "convention":
                if value not in ("standard", "modified"):
                    raise CliError(
                        f"{path}: line {number}: convention {value!r} is not standard or modified"
                    )
                convention = value
            elif sep and key == "angles":
                if value not in ("radians", "degrees", "rad", "deg"):
                    raise CliError(
                        f"{path}: line {number}: angles {value!r} is not radians or degrees"
                    )
                degrees = value.startswith("deg")
            continue
        fields = _split_fields(line)
        if header is None:
            header = [f.lower() for f in fields]
            unknown = [f for f in header if f not in DH_REQUIRED + DH_OPTIONAL]
            missing = [c for c in DH_REQUIRED if c not in header]
            if unknown:
                raise CliError(
                    f"{path}: line {number}: unknown column {unknown[0]!r} in the header "
                    f"(columns: {', '.join(DH_REQUIRED + DH_OPTIONAL)})"
                )
            if missing:
                raise CliError(
                    f"{path}: line {number}: the header lacks column(s) {', '.join(missing)} "
                    f"(it must name {', '.join(DH_REQUIRED)})"
                )
            if len(set(header)) != len(header):
                raise CliError(f"{path}: line {number}: a column is named twice in the header")
            if ("lower" in header) != ("upper" in header):
                raise CliError(f"{path}: line {number}: give both lower and upper, or neither")
            continue
        if len(fields) != len(header):
            raise CliError(
                f"{path}: line {number}: expected {len(header)} fields "
                f"({', '.join(header)}), got {len(fields)}"
            )
        rows.append((number, fields))
    if header is None or not rows:
        raise CliError(f"{path}: no DH rows (expected a header line, then one line per joint)")
    column = {name: i for i, name in enumerate(header)}
    scale = math.pi / 180.0 if degrees else 1.0
    a: list[float] = []
    alpha: list[float] = []
    d: list[float] = []
    theta: list[float] = []
    types: list[str] = []
    names: list[str] = []
    limits: list[list[float]] = []
    for number, fields in rows:
        where = f"{path}: line {number}"
        kind = fields[column["type"]].lower()
        if kind not in ("r", "p", "revolute", "prismatic"):
            raise CliError(f"{where}: type {fields[column['type']]!r} is not R or P")
        revolute = kind.startswith("r")
        types.append("revolute" if revolute else "prismatic")
        a.append(_number(fields[column["a"]], f"{where}, column a"))
        alpha.append(_number(fields[column["alpha"]], f"{where}, column alpha") * scale)
        d.append(_number(fields[column["d"]], f"{where}, column d"))
        theta.append(_number(fields[column["theta"]], f"{where}, column theta") * scale)
        if "name" in column:
            names.append(fields[column["name"]])
        if "lower" in column:
            bounds = []
            for key, unlimited in (("lower", -math.inf), ("upper", math.inf)):
                cell = fields[column[key]]
                bound = unlimited if cell in ("", "-") else _number(cell, f"{where}, column {key}")
                bounds.append(bound * scale if revolute and math.isfinite(bound) else bound)
            limits.append(bounds)
    return Robot.from_dh(
        a,
        alpha,
        d,
        theta,
        joint_types=types,
        convention="modified" if convention == "modified" else "standard",
        names=names or None,
        limits=limits or None,
        name=Path(path).stem,
    )


def _load_urdf(args: argparse.Namespace) -> Robot:
    """``Robot.from_urdf`` with its errors told in terms of ``--urdf``, ``--base`` and ``--tip``."""
    try:
        return Robot.from_urdf(args.urdf, base=args.base, tip=args.tip)
    except AmbiguousTipError as err:
        message = str(err).replace("`tip`", "--tip LINK")
        raise CliError(f"{args.urdf}: {message}") from None
    except UnknownLinkError as err:
        named = [f"{flag} {link}" for flag, link in _link_flags(args) if f"'{link}'" in str(err)]
        raise CliError(f"{', '.join(named) or '--urdf'} ({args.urdf}): {err}") from None
    except NoPathError as err:
        flags = ", ".join(f"{flag} {link}" for flag, link in _link_flags(args)) or "--urdf"
        raise CliError(f"{flags} ({args.urdf}): {err}") from None
    except SingidError as err:
        raise CliError(f"--urdf {args.urdf}: {err}") from None


def _link_flags(args: argparse.Namespace) -> list[tuple[str, str]]:
    """The ``--base`` and ``--tip`` options given, with their links."""
    return [(flag, link) for flag, link in (("--base", args.base), ("--tip", args.tip)) if link]


def load_robot(args: argparse.Namespace) -> Robot:
    """The robot that the options name; errors name the options."""
    if (args.urdf is not None or args.dh is not None) and args.param:
        raise CliError("--param applies to catalog robots, not to --urdf or --dh")
    if args.urdf is None and (args.base is not None or args.tip is not None):
        raise CliError("--base and --tip apply to --urdf only")
    if args.urdf is not None:
        return _load_urdf(args)
    if args.dh is not None:
        return load_dh(args.dh)
    name = args.robot or "paper"
    try:
        return Robot.catalog(name, **dict(args.param))
    except UnknownRobotError as err:
        raise CliError(f"--robot {name}: {err}") from None
    except InvalidParameterError as err:
        given = " ".join(f"--param {key}={value:g}" for key, value in args.param)
        raise CliError(f"{given}: {err}") from None


def configuration(robot: Robot, values: Sequence[float], flag: str) -> FloatArray:
    """The joint values given with ``flag``, checked against ``robot``."""
    q = np.asarray(values, dtype=np.float64)
    if q.shape != (robot.dof,):
        raise CliError(
            f"{flag} has {q.size} value(s), expected {robot.dof} (one per joint of '{robot.name}')"
        )
    bad = np.flatnonzero(~np.isfinite(q))
    if bad.size:
        raise CliError(f"{flag} must be finite, but entry {bad[0] + 1} is {q[bad[0]]}")
    return q


def checked_options(robot: Robot, args: argparse.Namespace) -> dict[str, Any]:
    """The analysis options of ``--task`` and ``--threshold``, checked against ``robot``."""
    options = _options(args)
    try:
        robot.analyze(sample_configuration(robot), **options)
    except InvalidParameterError as err:
        message = str(err)
        if message.startswith("invalid task"):
            raise CliError(f"--task {args.task}: {message}") from None
        if "threshold" in message:
            raise CliError(f"--threshold {args.threshold:g}: {message}") from None
        raise
    return options


def sample_configuration(robot: Robot) -> FloatArray:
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


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments shared by the analysis calls."""
    return {"task": args.task, "threshold": args.threshold}


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------


def _clean(x: float) -> float:
    """``x`` without a negative zero or a rounding residue below 5e-13 of scale 1."""
    return 0.0 if abs(x) < 5e-13 else float(x)


def _num(x: float, digits: int = 4) -> str:
    """A number in ``digits`` significant digits."""
    if not math.isfinite(x):
        return str(x)
    return f"{x + 0.0:.{digits}g}"


def _labelled(names: Sequence[str], values: Sequence[float] | FloatArray, digits: int = 3) -> str:
    parts = [f"{name} {_clean(v):+.{digits}f}" for name, v in zip(names, values)]
    return "[" + ", ".join(parts) + "]"


def _wrap(prefix: str, text: str, indent: int, width: int = 100) -> list[str]:
    """``prefix + text`` wrapped at ", " boundaries, continuation lines indented."""
    lines: list[str] = []
    current = prefix
    for i, part in enumerate(text.split(", ")):
        piece = part if i == 0 else ", " + part
        if len(current) + len(piece) > width and current.strip():
            lines.append(current.rstrip() + ("," if i else ""))
            current = " " * indent + part
        else:
            current += piece
    lines.append(current)
    return lines


def _jsonable(value: Any) -> Any:
    """``value`` with arrays as lists and non-finite floats as ``None``."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _print_json(document: JsonDict, out: TextIO) -> None:
    print(json.dumps(_jsonable(document), indent=2, ensure_ascii=False), file=out)


class ProgressBar:
    """A progress bar on a terminal stream: ``progress(done, total)`` redraws it."""

    def __init__(self, stream: TextIO, label: str, width: int = 30) -> None:
        self.stream = stream
        self.label = label
        self.width = width
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total}")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """Erase the bar."""
        if self.drawn:
            self.stream.write("\r" + " " * (len(self.label) + self.width + 24) + "\r")
            self.stream.flush()


# --------------------------------------------------------------------------------------------
# Describing one configuration
# --------------------------------------------------------------------------------------------


def _point_name(robot: Robot, q: FloatArray) -> str:
    """``"wrist centre"`` when the last three joints are revolute with axes through the tool
    point, else ``"tool point"``."""
    if robot.dof >= 3 and all(t == "revolute" for t in robot.joint_types[-3:]):
        jacobian = robot.jacobian(q)
        scale = max(float(np.abs(jacobian[:3]).max()), 1e-12)
        if all(np.linalg.norm(jacobian[:3, k]) <= 1e-9 * scale for k in range(-3, 0)):
            return "wrist centre"
    return "tool point"


def describe_direction(
    robot: Robot, analysis: Analysis, f: FloatArray, *, signed: bool = True
) -> str | None:
    """Plain words for the task direction ``f``: how it moves the tool point with respect to
    the nearest-to-radial joint axis, or which way it rotates the tool. ``None`` when nothing
    simple is true. With ``signed=False`` only the line of ``f`` is described."""
    q = analysis.q
    f6 = np.zeros(6)
    f6[analysis.task_rows] = f
    norm = float(np.linalg.norm(f6))
    if norm == 0.0:
        return None
    v, w = f6[:3] / norm, f6[3:] / norm
    words = []
    if np.linalg.norm(v) >= 0.5:
        jacobian = robot.jacobian(q)
        vhat = v / np.linalg.norm(v)
        scale = max(float(np.abs(jacobian[:3]).max()), 1e-12)
        best: tuple[float, int] | None = None
        for k, kind in enumerate(robot.joint_types):
            vk, wk = jacobian[:3, k], jacobian[3:, k]
            distance = float(np.linalg.norm(vk))
            if kind != "revolute" or distance <= 1e-6 * scale:
                continue
            # v_k = w_k × r with r from the axis to the tool point: r_perp = v_k × w_k.
            radial = np.cross(vk, wk) / distance
            cosine = float(radial @ vhat)
            if best is None or abs(cosine) > abs(best[0]) + 1e-9:
                best = (cosine, k)
        point = _point_name(robot, q)
        if best is not None and abs(best[0]) >= 0.9:
            cosine, k = best
            mainly = "" if abs(cosine) >= 0.99 else "mainly "
            axis_name = robot.joint_names[k]
            if not signed:
                words.append(f"moves the {point} {mainly}radially to the axis of {axis_name}")
            else:
                way = "toward" if cosine < 0 else "away from"
                sense = "inward" if cosine < 0 else "outward"
                words.append(f"moves the {point} {mainly}{way} the axis of {axis_name} ({sense})")
        else:
            axis = int(np.argmax(np.abs(vhat)))
            sign = ("+" if vhat[axis] > 0 else "-") if signed else "±"
            words.append(f"moves the {point} mostly along {sign}{'xyz'[axis]} (base frame)")
    if np.linalg.norm(w) >= 0.5:
        what = np.array2string(w / np.linalg.norm(w), precision=2, suppress_small=True)
        words.append(f"turns the tool about {'' if signed else '±'}{what} (base frame)")
    return "; ".join(words) if words else None


def _matrix_or_scalar(value: float | FloatArray | None) -> Any:
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return value.tolist()
    return float(value)


def _escape_entry(
    robot: Robot, q: FloatArray, side: str, direction: FloatArray, options: dict[str, Any]
) -> JsonDict:
    escape: Escape = robot.escape(q, direction, **options)
    return {
        "side": side,
        "direction": direction,
        "feasibility": escape.feasibility,
        "order": escape.order,
        "qdot": escape.qdot,
        "qddot": escape.qddot,
        "qdddot": escape.qdddot,
        "predicted": escape.predicted,
        "reason": escape.reason,
        "reconfiguration": escape.reconfiguration,
    }


def _cone_entry(cone: ReachableCone) -> JsonDict:
    """The reachable cone of a corank >= 2 configuration, and where each ±u_k of the
    (arbitrary) SVD basis stands against it."""
    margin, axis = cone.half_space()
    lost = cone.lost_directions
    basis = []
    for k in range(lost.shape[1]):
        sides: JsonDict = {"u": lost[:, k]}
        for key, sign in (("plus", 1.0), ("minus", -1.0)):
            where, null_rate = cone.reach(sign * lost[:, k])
            sides[key] = where
            sides[f"{key}_null_rate"] = null_rate
        basis.append(sides)
    return {
        "margin": margin,
        "axis": axis,
        "in_half_space": margin > 0,
        "coverage": cone.coverage(COVERAGE_SAMPLES),
        "coverage_samples": COVERAGE_SAMPLES,
        "degenerate": cone.is_degenerate,
        "lost_directions": lost,
        "basis": basis,
    }


def describe(robot: Robot, analysis: Analysis, options: dict[str, Any]) -> JsonDict:
    """The per-configuration fields of the report (text and JSON)."""
    sigma = analysis.singular_values
    entry: JsonDict = {
        "q": analysis.q,
        "class": analysis.classification,
        "rank": analysis.rank,
        "corank": analysis.corank,
        "singular_values": sigma,
        "sigma_min": analysis.sigma_min,
        "sigma_ratio": analysis.sigma_min / sigma[0] if sigma[0] > 0 else math.nan,
        "u": analysis.direction,
        "A": _matrix_or_scalar(analysis.A),
        "A_unit": _matrix_or_scalar(analysis.A_unit),
        "A_eigenvalues": analysis.A_eigenvalues,
        "zero_tolerance": analysis.zero_tolerance,
        "secondary_joints": analysis.partition,
        "feasible_direction": analysis.feasible_direction,
        "side": None,
        "reading": None,
        "third_order": None,
        "two_sided_cause": analysis.two_sided_cause,
        "degenerate_terms": analysis.degenerate_terms,
        "self_motion_tangent": analysis.self_motion_tangent,
        "cone": None,
        "escape": None,
        "escapes": [],
    }
    u = analysis.direction
    if analysis.classification == "near_singular":
        entry["reading"] = describe_direction(robot, analysis, u, signed=False)
    if not analysis.is_singular:
        return entry
    q = analysis.q
    third = analysis.third_order
    if third is not None:
        c = np.asarray(third["c"], dtype=np.float64)
        entry["third_order"] = {
            "kappa": float(third["kappa"]),
            "T0": float(third["T0"]),
            "c_norm": float(np.linalg.norm(c)),
        }
    f = analysis.feasible_direction
    if f is not None:
        entry["side"] = "+u" if float(f @ u) > 0 else "-u"
        entry["reading"] = describe_direction(robot, analysis, f)
        entry["escapes"] = [
            _escape_entry(robot, q, "f", f, options),
            _escape_entry(robot, q, "-f", -f, options),
        ]
    elif analysis.classification in ("two_sided", "degenerate", "self_motion"):
        entry["escapes"] = [
            _escape_entry(robot, q, "+u", u, options),
            _escape_entry(robot, q, "-u", -u, options),
        ]
    elif analysis.cone is not None:
        entry["cone"] = _cone_entry(analysis.cone)
    if entry["escapes"]:
        entry["escape"] = entry["escapes"][0]
    return entry


CLASS_WORDS = {
    "regular": "regular: full rank",
    "near_singular": "near singular: full rank, sigma_min/sigma_1 under the threshold",
    "fold": "fold: the tool can leave only toward f = sign(A)·u, never toward -f",
    "two_sided": "two-sided: the tool can leave toward both sides of u",
    "degenerate": "degenerate: undecided at third order",
    "higher_corank": "higher corank: rank lost in several directions",
    "self_motion": "self-motion: the tool cannot move along ±u with the regular rows held; "
    "both sides open after a reconfiguration along the self-motion (tool at rest)",
}


def _angle(value: float) -> str:
    """``value`` as ``pπ/q`` (q <= 12) when within 1e-9 of one, else in 6 digits."""
    for den in range(1, 13):
        num = round(value * den / math.pi)
        if abs(value - num * math.pi / den) <= 1e-9:
            if num == 0:
                return "0"
            sign = "-" if num < 0 else ""
            top = "π" if abs(num) == 1 else f"{abs(num)}π"
            return f"{sign}{top}" if den == 1 else f"{sign}{top}/{den}"
    return f"{value:.6g}"


def _status_line(entry: JsonDict, rows: Sequence[str]) -> str:
    return (
        f"{entry['class']}, rank {entry['rank']} of {len(rows)}, "
        f"sigma_min/sigma_1 = {_num(entry['sigma_ratio'], 2)}"
    )


def _mirrored(plus: JsonDict, minus: JsonDict) -> bool:
    """Whether two feasible escapes of the same order differ only in the sign of qdot (and of
    the jerk qdddot of a cusp's path)."""
    if plus["feasibility"] != "feasible" or minus["feasibility"] != "feasible":
        return False
    if plus["order"] != minus["order"]:
        return False
    scale = max(float(np.abs(plus["qdot"]).max()), float(np.abs(plus["qddot"]).max()), 1.0)
    return bool(
        np.allclose(plus["qdot"], -minus["qdot"], atol=1e-9 * scale)
        and np.allclose(plus["qddot"], minus["qddot"], atol=1e-9 * scale)
        and np.allclose(plus["qdddot"], -minus["qdddot"], atol=1e-9 * scale)
    )


def _render_cone(cone: JsonDict, rows: Sequence[str], indent: str) -> list[str]:
    """The reachable cone of a corank >= 2 configuration, in words."""
    deeper = indent + "  "
    if cone["degenerate"]:
        return [f"{indent}reachable cone: {{0}} at second order (every form vanishes): undecided"]
    margin = cone["margin"]
    where = "strictly inside" if margin > 0 else "not strictly inside"
    lines = [
        f"{indent}reachable cone of the lost directions (THEORY.md §7), the regular rows held:",
        f"{deeper}{where} the half-space axis·y > 0 (margin {_num(margin, 3)});",
        f"{deeper}covers {100 * cone['coverage']:.0f}% of the lost directions "
        f"({cone['coverage_samples']} samples)",
    ]
    lines += _wrap(f"{deeper}axis = ", _labelled(rows, cone["axis"]), len(deeper) + 8)
    lines.append(
        f"{indent}along the lost basis (arbitrary: any rotation of it is an equally valid SVD;"
    )
    lines.append(f"{indent}only the cone is a property of the robot):")
    for k, sides in enumerate(cone["basis"], start=1):
        lead = f"{deeper}+u{k} {sides['plus']}, -u{k} {sides['minus']}; u{k} = "
        lines += _wrap(lead, _labelled(rows, sides["u"]), len(lead) + 1)
    return lines


def _same_reconfiguration(plus: JsonDict, minus: JsonDict) -> bool:
    """Whether two escapes after a reconfiguration take the same walk and leave with opposite
    joint rates."""
    a, b = plus["reconfiguration"], minus["reconfiguration"]
    if a is None or b is None:
        return False
    return bool(
        np.allclose(a["joint_travel"], b["joint_travel"], rtol=0, atol=1e-9)
        and np.allclose(a["qdot_after"], -b["qdot_after"], rtol=0, atol=1e-9)
    )


def _render_reconfigurations(
    escapes: list[JsonDict], names: Sequence[str], indent: str
) -> list[str]:
    """The escapes of a self-motion: the reconfiguration (tool at rest), then the tracking."""
    deeper = indent + "  "
    lines: list[str] = []
    if len(escapes) == 2 and _same_reconfiguration(escapes[0], escapes[1]):
        shown, sides, sign = [escapes[0]], "+u or -u", "±"
    else:
        shown, sides, sign = escapes, "", ""
    for esc in shown:
        side = sides or esc["side"]
        moved = esc["reconfiguration"]
        if esc["feasibility"] != "after_reconfiguration" or moved is None:
            lines.append(f"{indent}escape toward {side}: {esc['feasibility']}: {esc['reason']}")
            continue
        travel = np.asarray(moved["joint_travel"], dtype=np.float64)
        lines.append(
            f"{indent}escape toward {side} after a reconfiguration along the self-motion, tool "
            "at rest"
        )
        lines.append(
            f"{deeper}(|joint travel| = {_num(float(np.linalg.norm(travel)), 4)}, arc length "
            f"{_num(moved['arc_length'], 4)} in joint space):"
        )
        lines += _wrap(f"{deeper}joint travel = ", _labelled(names, travel), len(deeper) + 15)
        lead = f"{deeper}then qdot = {sign}"
        lines += _wrap(lead, _labelled(names, moved["qdot_after"]), len(lead) + 1)
        lines.append(f"{deeper}tracks {side} at unit speed, every task row exact")
    return lines


def render(entry: JsonDict, robot: Robot, rows: Sequence[str], indent: str) -> list[str]:
    """The text lines of one configuration's description, after its heading."""
    names = robot.joint_names
    lines: list[str] = []
    cls = entry["class"]
    u = entry["u"]
    deeper = indent + "  "
    if cls == "near_singular":
        lines += _wrap(f"{indent}about to lose u = ", _labelled(rows, u), len(deeper))
        if entry["reading"]:
            lines.append(f"{deeper}(the line ±u {entry['reading']})")
    if cls in ("regular", "near_singular"):
        return lines
    partition = ", ".join(entry["secondary_joints"] or [])
    a, a_unit = entry["A"], entry["A_unit"]
    zero = entry["zero_tolerance"]
    if isinstance(a, float) and isinstance(a_unit, float):
        vanishes = (
            f", zero within {_num(zero, 2)}" if zero is not None and abs(a_unit) <= zero else ""
        )
        lines.append(
            f"{indent}A = {_num(a)} (qs = {partition}, qs_dot = 1), "
            f"A_unit = {_num(a_unit)} (unit null vector{vanishes})"
        )
    elif entry["A_eigenvalues"] is not None:
        eig = ", ".join(_num(float(e)) for e in np.asarray(entry["A_eigenvalues"]).ravel())
        lines.append(f"{indent}A_unit eigenvalues {eig} (qs = {partition})")
    if cls == "fold":
        f = entry["feasible_direction"]
        lines += _wrap(f"{indent}f = {entry['side']} = ", _labelled(rows, f), len(deeper))
        reading = f": it {entry['reading']}" if entry["reading"] else ", never toward -f"
        lines.append(f"{deeper}only toward f{reading}")
    elif cls == "two_sided":
        third = entry["third_order"]
        if entry["two_sided_cause"] == "cusp" and third is not None:
            lines.append(
                f"{indent}cusp: kappa = T0 + 3 c.w0 = {_num(third['kappa'], 4)} on the fibre of "
                "the regular rows:"
            )
            lines.append(f"{deeper}d ~ kappa s^3/6 changes sign with s")
        else:
            lines.append(f"{indent}A is indefinite: d'' takes both signs")
        lines += _wrap(f"{indent}u = ", _labelled(rows, u), len(deeper))
    elif cls == "degenerate":
        lines.append(f"{indent}vanishing: {entry['degenerate_terms']}")
    elif cls == "self_motion":
        lines.append(
            f"{indent}A = 0 and kappa = 0: the fibre of the regular rows is a curve of singular"
        )
        lines.append(f"{deeper}configurations with one tool pose")
        tangent = entry["self_motion_tangent"]
        if tangent is not None:
            lead = f"{deeper}self-motion along "
            lines += _wrap(lead, _labelled(names, tangent), len(lead) + 1)
        lines += _wrap(f"{indent}u = ", _labelled(rows, u), len(deeper))
    elif cls == "higher_corank" and entry["cone"] is not None:
        lines += _render_cone(entry["cone"], rows, indent)
    escapes = [e for e in entry["escapes"] if not (cls == "fold" and e["side"] == "-f")]
    if cls == "self_motion":
        return lines + _render_reconfigurations(escapes, names, indent)
    if len(escapes) == 2 and _mirrored(escapes[0], escapes[1]):
        esc = escapes[0]
        order = esc["order"]
        amount = ("d''" if order == 2 else "d'''") + " = ±1"
        lines.append(f"{indent}escape toward +u or -u, order {order} ({amount} along u):")
        pad = " " if order == 3 else ""
        width = len(deeper) + 10 + len(pad)
        lines += _wrap(f"{deeper}qdot  {pad}= ±", _labelled(names, esc["qdot"]), width)
        lines += _wrap(f"{deeper}qddot {pad}=  ", _labelled(names, esc["qddot"]), width)
        if order == 3:
            lines += _wrap(f"{deeper}qdddot = ±", _labelled(names, esc["qdddot"]), width)
        return lines
    for esc in escapes:
        side = esc["side"]
        if esc["feasibility"] != "feasible":
            lines.append(f"{indent}escape toward {side}: {esc['feasibility']}: {esc['reason']}")
            continue
        amount = ("d''" if esc["order"] == 2 else "d'''") + " = 1"
        lines.append(f"{indent}escape toward {side}, order {esc['order']} ({amount} along {side}):")
        lines += _wrap(f"{deeper}qdot  = ", _labelled(names, esc["qdot"]), len(deeper) + 9)
        lines += _wrap(f"{deeper}qddot = ", _labelled(names, esc["qddot"]), len(deeper) + 9)
        if esc["order"] == 3:
            lines += _wrap(f"{deeper}qdddot = ", _labelled(names, esc["qdddot"]), len(deeper) + 10)
    return lines


# --------------------------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------------------------


def _branches(
    robot: Robot, family: Family, options: dict[str, Any]
) -> list[tuple[float, JsonDict]]:
    """Per value of a one-joint family: the representative with that joint set to the value."""
    if len(family.joints) != 1 or len(family.values) < 2:
        return []
    k = family.joints[0]
    out = []
    for value in family.values:
        q = family.representative.copy()
        q[k] = value
        analysis = robot.analyze(q, **options)
        out.append((value, describe(robot, analysis, options)))
    return out


def _robot_json(robot: Robot) -> JsonDict:
    return {
        "name": robot.name,
        "dof": robot.dof,
        "joint_names": robot.joint_names,
        "joint_types": robot.joint_types,
    }


def _header(robot: Robot, rows: Sequence[str], out: TextIO) -> None:
    letters = "".join(t[0].upper() for t in robot.joint_types)
    print(
        f"Robot '{robot.name}': {robot.dof} joints ({letters}: {' '.join(robot.joint_names)})",
        file=out,
    )
    print(
        f"Task: rows {' '.join(rows)} of the tool point's twist (base frame)",
        file=out,
    )


def run_report(args: argparse.Namespace, out: TextIO) -> int:
    """The ``report`` command."""
    robot = load_robot(args)
    options = checked_options(robot, args)
    if args.q is not None:
        analysis = robot.analyze(configuration(robot, args.q, "--q"), **options)
        rows = [ROWS[r] for r in analysis.task_rows]
        entry = describe(robot, analysis, options)
        if args.json:
            _print_json(
                {
                    "schema": REPORT_SCHEMA,
                    "robot": _robot_json(robot),
                    "task": {"rows": analysis.task_rows, "row_names": rows},
                    "configuration": entry,
                },
                out,
            )
            return 0
        _header(robot, rows, out)
        print(file=out)
        for line in _wrap("Configuration q = ", _labelled(robot.joint_names, analysis.q, 4), 4):
            print(line, file=out)
        for line in textwrap.wrap(
            CLASS_WORDS[entry["class"]], 100, initial_indent="  ", subsequent_indent="    "
        ):
            print(line, file=out)
        print(f"  {_status_line(entry, rows)}", file=out)
        sigma = ", ".join(_num(s, 4) for s in analysis.singular_values)
        print(f"  singular values {sigma}", file=out)
        for line in render(entry, robot, rows, "  "):
            print(line, file=out)
        return 0
    bar = ProgressBar(sys.stderr, "singid: searching") if sys.stderr.isatty() else None
    try:
        families = robot.find_singularities(
            samples=args.samples, seed=args.seed, progress=bar, **options
        )
    finally:
        if bar is not None:
            bar.close()
    task_rows = robot.analyze(sample_configuration(robot), **options).task_rows
    rows = [ROWS[r] for r in task_rows]
    entries = []
    for family in families:
        entry = describe(robot, family.analysis, options)
        entry.update(
            {
                "condition": family.condition,
                "joints": family.joints,
                "joint_names": family.joint_names,
                "values": family.values,
                "count": family.count,
                "representative": family.representative,
            }
        )
        entry["branches"] = [
            {"value": value, **branch} for value, branch in _branches(robot, family, options)
        ]
        entries.append(entry)
    if args.json:
        _print_json(
            {
                "schema": REPORT_SCHEMA,
                "robot": _robot_json(robot),
                "task": {"rows": task_rows, "row_names": rows},
                "search": {
                    "samples": args.samples,
                    "seed": args.seed,
                    "threshold": args.threshold or NEAR_SINGULAR,
                    "rank_rtol": RANK_RTOL,
                },
                "families": entries,
            },
            out,
        )
        return 0
    _header(robot, rows, out)
    found = sum(e["count"] for e in entries)
    print(
        f"Search: {args.samples} samples (seed {args.seed}), {found} projected onto singular "
        f"sets, {len(entries)} families",
        file=out,
    )
    for number, entry in enumerate(entries, start=1):
        print(file=out)
        print(f"{number}. {entry['condition']}", file=out)
        for line in textwrap.wrap(
            CLASS_WORDS[entry["class"]], 100, initial_indent="   ", subsequent_indent="     "
        ):
            print(line, file=out)
        print(f"   found by {entry['count']} samples; representative", file=out)
        for line in _wrap(
            "     q = ", _labelled(robot.joint_names, entry["representative"], 4), 10
        ):
            print(line, file=out)
        branches = entry["branches"] or [{"value": None, **entry}]
        revolute = len(entry["joints"]) == 1 and robot.joint_types[entry["joints"][0]] == (
            "revolute"
        )
        for branch in branches:
            if branch["value"] is None:
                heading = "   at the representative"
            else:
                value = branch["value"]
                shown = _angle(value) if revolute else f"{value:.6g}"
                heading = f"   {entry['joint_names'][0]} = {shown}"
            print(f"{heading}: {_status_line(branch, rows)}", file=out)
            for line in render(branch, robot, rows, "     "):
                print(line, file=out)
    return 0


# --------------------------------------------------------------------------------------------
# map
# --------------------------------------------------------------------------------------------


def _parse_joints(text: str, dof: int) -> tuple[int, int]:
    values = text.replace(",", " ").split()
    try:
        numbers = [int(v) for v in values]
    except ValueError:
        numbers = []
    if len(numbers) != 2 or numbers[0] == numbers[1] or not all(1 <= v <= dof for v in numbers):
        raise CliError(f"--joints must name two different joints numbered 1 to {dof}, got {text!r}")
    return numbers[0] - 1, numbers[1] - 1


def _axis_range(robot: Robot, k: int) -> tuple[float, float]:
    lower, upper = (float(x) for x in robot.limits[k])
    if robot.joint_types[k] == "revolute":
        lower, upper = max(lower, -math.pi), min(upper, math.pi)
    else:
        lower = lower if math.isfinite(lower) else -1.0
        upper = upper if math.isfinite(upper) else 1.0
    return lower, upper


def _det(robot: Robot, q: FloatArray, rows: Sequence[int]) -> FloatArray:
    return determinant(robot, q, rows)


def _draw_curve(ax: Any, curve: SliceCurve) -> None:
    """A singular curve, coloured by class: a polyline in runs of one class, or points."""
    colours = [CLASS_COLOURS[name] for name in curve.classes]
    if not curve.connected:
        ax.scatter(curve.points[:, 0], curve.points[:, 1], s=4, c=colours, zorder=2)
        return
    start = 0
    count = len(curve.classes)
    for k in range(1, count + 1):
        if k == count or curve.classes[k] != curve.classes[start]:
            segment = curve.points[start : k + 1] if k < count else curve.points[start:k]
            if len(segment) >= 2:
                ax.plot(segment[:, 0], segment[:, 1], color=colours[start], linewidth=2.0)
            start = k


def _draw_escapes(
    ax: Any, escapes: list[SliceEscape], i: int, j: int, length: float
) -> list[tuple[float, float, float, float]]:
    """Arrows from each escape point along the plotted part of its joint rate: ``qdot`` and
    ``-qdot`` at order 2 (both leave toward the escape direction), ``qdot`` alone at order 3.
    Returns the arrows drawn as ``(x, y, dx, dy)``."""
    arrows: list[tuple[float, float, float, float]] = []
    for escape in escapes:
        planar = np.array([escape.qdot[i], escape.qdot[j]])
        norm = float(np.linalg.norm(planar))
        if norm <= 1e-9 * max(float(np.linalg.norm(escape.qdot)), 1e-300):
            continue  # the escape moves only the fixed joints
        planar *= length / norm
        signs = (1.0, -1.0) if escape.order == 2 else (1.0,)
        for sign in signs:
            arrows.append((escape.point[0], escape.point[1], sign * planar[0], sign * planar[1]))
    if arrows:
        a = np.array(arrows)
        ax.quiver(
            a[:, 0],
            a[:, 1],
            a[:, 2],
            a[:, 3],
            angles="xy",
            scale_units="xy",
            scale=1.0,
            pivot="tail",
            width=0.004,
            headwidth=4,
            headlength=5,
            headaxislength=4.5,
            color="black",
            zorder=3,
        )
    return arrows


def run_map(args: argparse.Namespace, out: TextIO) -> int:
    """The ``map`` command."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.lines import Line2D
    except ImportError:
        print(
            "singid: error: 'singid map' needs matplotlib; install it with "
            "pip install 'singid[plot]'",
            file=sys.stderr,
        )
        return 2
    robot = load_robot(args)
    options = checked_options(robot, args)
    i, j = _parse_joints(args.joints, robot.dof)
    base = sample_configuration(robot) if args.q is None else configuration(robot, args.q, "--q")
    (xlo, xhi) = args.range or _axis_range(robot, i)
    (ylo, yhi) = args.range or _axis_range(robot, j)
    res = args.resolution
    if res < 3:
        raise CliError("--resolution must be at least 3")
    xs, ys = np.linspace(xlo, xhi, res), np.linspace(ylo, yhi, res)
    threshold = args.threshold or NEAR_SINGULAR
    found = slice_singularities(
        robot,
        base,
        i,
        j,
        xs,
        ys,
        options,
        samples=args.samples,
        seed=args.seed,
    )
    names = robot.joint_names
    square = len(robot.analyze(base, **options).task_rows) == robot.dof

    fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=100)
    image = ax.imshow(
        found.sigma_min,
        origin="lower",
        extent=(xlo, xhi, ylo, yhi),
        aspect="auto",
        cmap="gray",
        interpolation="nearest",
    )
    fig.colorbar(image, ax=ax, label=r"$\sigma_{\min}$ of the task Jacobian")
    legend: list[Any] = []
    if found.whole_slice_singular:
        note = (
            "the whole slice is singular (sigma_min/sigma_1 <= 1e-4 everywhere, from the fixed "
            "joints): choose another --q"
        )
        ax.text(
            0.5,
            0.5,
            "the whole slice is singular:\nchoose other values of the fixed joints (--q)",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="white",
            fontsize=9,
        )
    elif square:
        note = "singular curves, coloured by class"
    else:
        ax.contour(xs, ys, found.ratio, levels=[threshold], colors="#7f7f7f", linestyles="dashed")
        legend.append(
            Line2D(
                [],
                [],
                color="#7f7f7f",
                linestyle="dashed",
                label=rf"$\sigma_{{\min}}/\sigma_1$ = {threshold:g}",
            )
        )
        note = (
            "non-square task: no det J; family lines, near-singular contour, singular grid points"
        )
    for curve in found.curves:
        _draw_curve(ax, curve)
    if len(found.not_located):
        ax.scatter(
            found.not_located[:, 0],
            found.not_located[:, 1],
            s=10,
            marker="x",
            color=CLASS_COLOURS[UNRESOLVED],
            zorder=2,
        )
        legend.append(
            Line2D(
                [],
                [],
                color=CLASS_COLOURS[UNRESOLVED],
                marker="x",
                linestyle="none",
                label=r"$\sigma_{\min}$ valley, not located",
            )
        )
    arrows = _draw_escapes(ax, found.escapes, i, j, 0.06 * min(xhi - xlo, yhi - ylo))
    if arrows:
        legend.append(
            Line2D(
                [],
                [],
                color="black",
                marker=r"$\rightarrow$",
                markersize=10,
                linestyle="none",
                label=r"escape toward $f=\mathrm{sign}(A)\,u$: $\pm\dot q = N\dot q_s$ "
                + f"on ({names[i]}, {names[j]})"
                + (
                    " (+u at two-sided)"
                    if any(e.classification == "two_sided" for e in found.escapes)
                    else ""
                ),
            )
        )
    counts = found.counts()
    for name in reversed(
        ("fold", "two_sided", "degenerate", "higher_corank", "self_motion", UNRESOLVED)
    ):
        if name in counts:
            label = name if name != UNRESOLVED else "det J = 0, not resolved"
            legend.insert(0, Line2D([], [], color=CLASS_COLOURS[name], linewidth=2, label=label))
    if legend:
        ax.legend(handles=legend, loc="upper right", fontsize=7, framealpha=0.85)
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(ylo, yhi)
    ax.set_xlabel(f"{names[i]} (joint {i + 1})")
    ax.set_ylabel(f"{names[j]} (joint {j + 1})")
    fixed = ", ".join(f"{names[k]}={base[k]:.2f}" for k in range(robot.dof) if k not in (i, j))
    ax.set_title(
        rf"{robot.name}: $\sigma_{{\min}}$ over {names[i]}, {names[j]}" + f"\n({fixed})", fontsize=9
    )
    fig.tight_layout()
    try:
        fig.savefig(args.out)
    except (OSError, ValueError) as err:
        raise CliError(f"--out {args.out}: cannot write it: {err}") from None
    finally:
        plt.close(fig)
    summary = ", ".join(f"{name} {count}" for name, count in sorted(counts.items()))
    print(f"wrote {args.out}: {note}" + (f" (points: {summary})" if summary else ""), file=out)
    for curve in found.curves:
        if curve.joint is not None and curve.value is not None:
            kinds = sorted(set(curve.classes) - {UNRESOLVED})
            revolute = robot.joint_types[curve.joint] == "revolute"
            value = _angle(curve.value) if revolute else f"{curve.value:.6g}"
            print(
                f"  line {names[curve.joint]} = {value} (singularity search): "
                f"{', '.join(kinds) or 'not singular here'}",
                file=out,
            )
    return 0


# --------------------------------------------------------------------------------------------
# check-trajectory
# --------------------------------------------------------------------------------------------


@dataclass
class Trajectory:
    """Joint samples (N, n) and their times (N,)."""

    q: FloatArray
    t: FloatArray
    time_column: bool


def _csv_table(path: str) -> tuple[list[str] | None, FloatArray]:
    """Header (if any) and values of a CSV or whitespace-separated table."""
    text = _read_text(path, "trajectory")
    header: list[str] | None = None
    values: list[list[float]] = []
    width: int | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = _split_fields(line)
        if width is None:
            width = len(fields)
            try:
                [float(f) for f in fields]
            except ValueError:
                header = fields
                continue
        if len(fields) != width:
            raise CliError(
                f"{path}: line {number}: expected {width} values like the "
                f"{'header' if header else 'first row'}, got {len(fields)}"
            )
        row = []
        for column, cell in enumerate(fields, start=1):
            row.append(_number(cell, f"{path}: line {number}, column {column}"))
        values.append(row)
    if not values:
        raise CliError(f"{path}: no samples")
    return header, np.asarray(values, dtype=np.float64)


def load_trajectory(path: str, robot: Robot, time_column: bool) -> Trajectory:
    """Read a trajectory file for ``robot``."""
    header: list[str] | None = None
    if path.endswith(".npy"):
        try:
            raw = np.load(path, allow_pickle=False)
        except FileNotFoundError:
            raise CliError(f"cannot read trajectory {path}: no such file") from None
        except (OSError, ValueError) as err:
            raise CliError(f"cannot read trajectory {path}: {err}") from None
        if raw.ndim == 1 and robot.dof == 1 and not time_column:
            raw = raw[:, None]
        if raw.ndim != 2 or not np.issubdtype(raw.dtype, np.number):
            raise CliError(
                f"{path}: expected a numeric (N, {robot.dof}) array, got shape {raw.shape} "
                f"of {raw.dtype}"
            )
        table = raw.astype(np.float64)
    else:
        header, table = _csv_table(path)
    if header is not None and header[0].strip().lower() in ("t", "time"):
        time_column = True
    n = robot.dof
    columns = table.shape[1]
    expected = n + 1 if time_column else n
    if columns != expected:
        if time_column:
            raise CliError(
                f"{path} has {columns} columns, expected {n + 1}: the time, then one per joint "
                f"of '{robot.name}' ({n} joints)"
            )
        hint = (
            "; if the first column is time, pass --time-column or name it t or time in a header"
            if columns == n + 1
            else f", or {n + 1} with a time column first (--time-column)"
        )
        raise CliError(
            f"{path} has {columns} columns, expected {n} (one per joint of '{robot.name}'){hint}"
        )
    if len(table) < 2:
        raise CliError(f"{path}: a trajectory needs at least 2 samples, got {len(table)}")
    bad = np.argwhere(~np.isfinite(table))
    if len(bad):
        row, column = bad[0]
        raise CliError(f"{path}: sample {row}, column {column + 1} is not finite")
    if time_column:
        t = table[:, 0].copy()
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise CliError(
                f"{path}: the time column must increase strictly (samples {k} and {k + 1})"
            )
        q = table[:, 1:].copy()
    else:
        t = np.arange(len(table), dtype=np.float64)
        q = table.copy()
    return Trajectory(q=q, t=t, time_column=time_column)


def _bisect_det(robot: Robot, rows: Sequence[int], qa: FloatArray, qb: FloatArray) -> float:
    """The parameter ``s`` in [0, 1] where det J changes sign on ``qa + s (qb - qa)``."""
    lo, hi = 0.0, 1.0
    d_lo = _det(robot, qa[None, :], rows)[0]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        d_mid = _det(robot, (qa + mid * (qb - qa))[None, :], rows)[0]
        if d_mid == 0.0:
            return mid
        if (d_mid > 0) == (d_lo > 0):
            lo, d_lo = mid, d_mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


def _ratio(robot: Robot, q: FloatArray, rows: Sequence[int]) -> FloatArray:
    jacobian = robot.jacobian(np.atleast_2d(q))[:, list(rows), :]
    s = np.linalg.svd(jacobian, compute_uv=False)
    return np.asarray(s[:, -1] / np.maximum(s[:, 0], 1e-300), dtype=np.float64)


def _minimise_ratio(
    robot: Robot, rows: Sequence[int], qa: FloatArray, qb: FloatArray
) -> tuple[float, float]:
    """Golden-section minimum of sigma_min/sigma_1 on ``qa + s (qb - qa)``: ``(s, ratio)``."""
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    lo, hi = 0.0, 1.0

    def at(s: float) -> float:
        return float(_ratio(robot, qa + s * (qb - qa), rows)[0])

    x1, x2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
    f1, f2 = at(x1), at(x2)
    for _ in range(60):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - golden * (hi - lo)
            f1 = at(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + golden * (hi - lo)
            f2 = at(x2)
    s = 0.5 * (lo + hi)
    return s, at(s)


def crossing_verdict(
    robot: Robot, analysis: Analysis, qdot: FloatArray, options: dict[str, Any]
) -> JsonDict:
    """Whether the tool path can pass through the singular configuration of ``analysis``
    with the joint velocity ``qdot`` (the rule of ``singid check-trajectory --help``)."""
    cls = analysis.classification
    out: JsonDict = {
        "verdict": "undecided",
        "ydot": None,
        "coefficients": None,
        "roots": None,
        "trajectory_dddot": None,
        "reason": "",
    }
    if not analysis.is_singular:
        out["reason"] = "not singular at the located configuration"
        return out
    theta = analysis.Theta
    if theta is not None and analysis.corank == 1:
        sym = 0.5 * (theta[0] + theta[0].T)
        out["trajectory_dddot"] = float(qdot @ sym @ qdot)
    if cls == "two_sided":
        out["verdict"] = "feasible"
        out["reason"] = "two-sided: both sides of u are reachable"
        return out
    if cls == "self_motion":
        out["reason"] = (
            "self-motion: with the regular rows held no side of u is reachable here; a "
            "task-space controller cannot follow ±u at this configuration without first "
            "reconfiguring along the self-motion (tool at rest)"
        )
        return out
    if cls != "fold":
        out["reason"] = f"{cls.replace('_', ' ')}: not decided by the terms singid computes"
        return out
    K = analysis.K
    assert K is not None
    ydot = K @ qdot
    out["ydot"] = ydot
    sigma1 = float(analysis.singular_values[0])
    if np.linalg.norm(ydot) <= 1e-9 * sigma1 * max(float(np.linalg.norm(qdot)), 1e-300):
        out["reason"] = (
            "the tool stops here (Ydot = 0): it can only leave toward f, as in the paper"
        )
        return out
    A = analysis.A
    if isinstance(A, float):
        roots = robot.feasible_acceleration(analysis.q, ydot, 0.0, **options)
        out["coefficients"] = list(roots.coefficients)
        out["roots"] = roots.roots
        feasible = roots.feasible
        detail = (
            f"A qs_dot^2 + B qs_dot + C = 0 with A = {_num(roots.coefficients[0])}, "
            f"B = {_num(roots.coefficients[1])}, C = {_num(roots.coefficients[2])}"
        )
    else:
        matrix = np.atleast_2d(np.asarray(A, dtype=np.float64))
        (b, c) = analysis.coefficients(ydot.tolist())[0]
        value = float(c - 0.25 * b @ np.linalg.solve(matrix, b))
        sign = 1.0 if np.all(np.linalg.eigvalsh(matrix) > 0) else -1.0
        feasible = sign * value <= 0.0
        out["coefficients"] = [matrix.tolist(), b, float(c)]
        detail = f"min of sign(A) (qs_dot^T A qs_dot + B qs_dot + C) = {_num(sign * value)}"
    out["verdict"] = "feasible" if feasible else "infeasible"
    out["reason"] = f"{detail}: {'a real root' if feasible else 'no real root'}; " + (
        "the tool path can pass through with d'' = 0"
        if feasible
        else "every joint motion through here with this Ydot turns the tool back toward f"
    )
    return out


def trajectory_events(
    robot: Robot, trajectory: Trajectory, options: dict[str, Any], threshold: float
) -> list[JsonDict]:
    """Crossings, touches and near approaches of ``trajectory``, in sample order."""
    q, t = trajectory.q, trajectory.t
    rows = robot.analyze(q[0], **options).task_rows
    ratio = _ratio(robot, q, rows)
    count = len(q)
    events: list[JsonDict] = []
    claimed = np.zeros(count, dtype=bool)

    def velocity(a: int, b: int) -> FloatArray:
        return np.asarray((q[b] - q[a]) / (t[b] - t[a]), dtype=np.float64)

    def located(
        kind: str, index: float, first: int, last: int, qstar: FloatArray, qdot: FloatArray
    ) -> JsonDict:
        analysis = robot.analyze(qstar, **options)
        sigma = analysis.singular_values
        event: JsonDict = {
            "kind": kind,
            "index": index,
            "samples": [first, last],
            "time": float(np.interp(index, np.arange(count), t)),
            "q": qstar,
            "class": analysis.classification,
            "corank": analysis.corank,
            "sigma_ratio": float(sigma[-1] / sigma[0]),
        }
        event.update(crossing_verdict(robot, analysis, qdot, options))
        f = analysis.feasible_direction
        event["reading"] = None if f is None else describe_direction(robot, analysis, f)
        event["side"] = None if f is None else ("+u" if f @ analysis.direction > 0 else "-u")
        claimed[max(first - 1, 0) : min(last + 2, count)] = True
        return event

    if len(rows) == robot.dof:
        det = _det(robot, q, rows)
        on_set = ratio <= 1e-10
        signs = np.where(on_set, 0.0, np.sign(det))
        nonzero = [k for k in range(count) if signs[k] != 0]
        for a, b in zip(nonzero, nonzero[1:]):
            if b == a + 1 and signs[a] != signs[b]:
                s = _bisect_det(robot, rows, q[a], q[b])
                qstar = q[a] + s * (q[b] - q[a])
                events.append(located("crossing", a + s, a, b, qstar, velocity(a, b)))
            elif b > a + 1:
                k = (a + b) // 2
                kind = "crossing" if signs[a] != signs[b] else "touch"
                events.append(located(kind, float(k), a + 1, b - 1, q[k], velocity(a, b)))
        if nonzero:
            stretches = [list(range(0, nonzero[0])), list(range(nonzero[-1] + 1, count))]
        else:
            stretches = [list(range(count))]
        for ends in stretches:
            if ends:
                k = ends[len(ends) // 2]
                a, b = max(k - 1, 0), min(k + 1, count - 1)
                events.append(located("touch", float(k), ends[0], ends[-1], q[k], velocity(a, b)))
    # Touches of any task: local minima of the ratio under the rank tolerance.
    for k in range(count):
        if claimed[k] or ratio[k] > RANK_RTOL:
            continue
        left = ratio[k - 1] if k > 0 else math.inf
        right = ratio[k + 1] if k < count - 1 else math.inf
        if not (ratio[k] <= left and ratio[k] < right):
            continue
        a, b = max(k - 1, 0), min(k + 1, count - 1)
        best = (float(k), q[k], float(ratio[k]))
        for lo, hi in ((a, k), (k, b)):
            if lo == hi:
                continue
            s, value = _minimise_ratio(robot, rows, q[lo], q[hi])
            if value < best[2]:
                best = (lo + s, q[lo] + s * (q[hi] - q[lo]), value)
        events.append(located("touch", best[0], a, b, best[1], velocity(a, b)))
    # Near approaches: local minima of the ratio under the threshold, away from other events.
    for k in range(count):
        if claimed[k] or ratio[k] >= threshold:
            continue
        left = ratio[k - 1] if k > 0 else math.inf
        right = ratio[k + 1] if k < count - 1 else math.inf
        if not (ratio[k] <= left and ratio[k] < right):
            continue
        analysis = robot.analyze(q[k], **options)
        events.append(
            {
                "kind": "near_approach",
                "index": float(k),
                "samples": [k, k],
                "time": float(t[k]),
                "q": q[k],
                "class": analysis.classification,
                "corank": analysis.corank,
                "sigma_ratio": float(ratio[k]),
                "verdict": None,
                "ydot": None,
                "coefficients": None,
                "roots": None,
                "trajectory_dddot": None,
                "reason": "",
                "reading": None,
                "side": None,
            }
        )
    events.sort(key=lambda e: float(e["index"]))
    return events


def run_check_trajectory(args: argparse.Namespace, out: TextIO) -> int:
    """The ``check-trajectory`` command."""
    robot = load_robot(args)
    options = checked_options(robot, args)
    trajectory = load_trajectory(args.file, robot, args.time_column)
    threshold = args.threshold or NEAR_SINGULAR
    events = trajectory_events(robot, trajectory, options, threshold)
    crossings = [e for e in events if e["kind"] != "near_approach"]
    infeasible = [e for e in crossings if e["verdict"] == "infeasible"]
    status = 1 if infeasible else 0
    if args.json:
        _print_json(
            {
                "schema": TRAJECTORY_SCHEMA,
                "file": args.file,
                "robot": _robot_json(robot),
                "samples": len(trajectory.q),
                "time_column": trajectory.time_column,
                "threshold": threshold,
                "rank_rtol": RANK_RTOL,
                "events": events,
                "crossings": len(crossings),
                "infeasible": len(infeasible),
                "exit_status": status,
            },
            out,
        )
        return status
    clock = "time column" if trajectory.time_column else "no time column: t = sample index"
    print(
        f"{args.file}: {len(trajectory.q)} samples of robot '{robot.name}' "
        f"({robot.dof} joints; {clock})",
        file=out,
    )
    names = robot.joint_names
    for event in events:
        where = f"t = {_num(event['time'], 6)} (sample {_num(event['index'], 6)})"
        if event["kind"] == "near_approach":
            print(
                f"near approach at {where}: sigma_min/sigma_1 = {_num(event['sigma_ratio'], 3)},"
                f" {event['class']}",
                file=out,
            )
            continue
        verdict = str(event["verdict"]).upper()
        print(f"{event['kind']} at {where}: {event['class']}, {verdict}", file=out)
        for line in _wrap("    q* = ", _labelled(names, event["q"], 4), 6):
            print(line, file=out)
        if event.get("reading"):
            print(f"    f {event['reading']}", file=out)
        for line in textwrap.wrap(event["reason"], 96):
            print(f"    {line}", file=out)
        dddot = event["trajectory_dddot"]
        if event["class"] == "fold" and dddot is not None:
            toward_f = (dddot > 0) == (event["side"] == "+u")
            turn = "turning back toward f" if toward_f else "not toward f"
            print(
                f"    the trajectory's own tool path: d'' = {_num(dddot, 3)} along u, {turn}",
                file=out,
            )
    print(
        f"{len(crossings)} crossing(s) or touch(es), {len(infeasible)} infeasible; "
        f"{len(events) - len(crossings)} near approach(es) under sigma_min/sigma_1 = "
        f"{threshold:g} -> exit status {status}",
        file=out,
    )
    return status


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


# --------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------

Runner = Callable[[argparse.Namespace, TextIO], int]


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``singid`` with ``argv`` (default: the process arguments); return the exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if not args_list or (
        args_list[0] not in COMMANDS and args_list[0] not in ("-h", "--help", "--version")
    ):
        args_list.insert(0, "report")
    args = build_parser().parse_args(_attach_vector_values(args_list))
    run: Runner = args.run
    try:
        status = run(args, sys.stdout)
    except (SingidError, CliError) as err:
        print(f"singid: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (``singid report | head``) has gone: nothing more to say, and nothing
        # left for the interpreter to flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return status


if __name__ == "__main__":
    sys.exit(main())
