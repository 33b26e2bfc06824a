"""``singid check-trajectory``: a CI gate for joint trajectories. Reading the file and
printing the report; the search and the verdict are the core's (``Robot.check_trajectory``)."""

from __future__ import annotations

import argparse
import sys
import textwrap
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np

from .._singid import Robot, TrajectoryEvent, TrajectoryReport
from .common import (
    DH_FORMAT,
    NEAR_SINGULAR,
    RANK_RTOL,
    CliError,
    FloatArray,
    JsonDict,
    add_analysis_options,
    add_robot_options,
    checked_options,
    labelled,
    load_robot,
    num,
    paragraph,
    parse_number,
    positive_float,
    positive_int,
    print_json,
    read_text,
    robot_json,
    split_fields,
    wrap,
)
from .describe import describe_direction

TRAJECTORY_SCHEMA = "singid-check-trajectory/2"


def add_parser(commands: Any) -> None:
    """Add the command to the subparsers ``commands``."""
    check = commands.add_parser(
        "check-trajectory",
        help="find singular crossings and near approaches along a joint trajectory (CI gate)",
        description=paragraph(
            "Read a joint trajectory and report its near approaches to singular "
            "configurations and its crossings of singular sets, with the class at each crossing "
            "and whether the tool path can pass through it. Exit status 0: no infeasible crossing; "
            "1: at least one, or a segment not searched to the resolution; 2: bad usage or "
            "input. The robot must be given (--robot, --urdf or --dh)."
        ),
        epilog=CHECK_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    check.add_argument("file", metavar="FILE", help="trajectory: .csv (or text) or .npy")
    add_robot_options(check, required=True)
    check.add_argument(
        "--time-column",
        action="store_true",
        help="the first column is time (also assumed when a CSV header names it t or time)",
    )
    add_analysis_options(
        check,
        threshold_help="near approach: a local minimum of sigma_min/sigma_1 under T (default 0.01)",
    )
    check.add_argument(
        "--resolution",
        type=positive_float,
        metavar="STEP",
        help="shortest joint step (Euclidean, radians and metres) the search between samples "
        "cuts a segment into (default: Robot.check_trajectory's, 0.001)",
    )
    check.add_argument(
        "--max-pieces",
        type=positive_int,
        metavar="N",
        help="most pieces per segment; a segment that needs more fails the check "
        "(default: Robot.check_trajectory's, 100000)",
    )
    check.add_argument("--json", action="store_true", help="machine-readable output")
    check.set_defaults(run=run_check_trajectory)


CHECK_HELP = """\
Input. CSV or whitespace-separated text: one row per sample, one column per joint (radians,
metres), optionally a time column first; a header line is optional (it is recognised by a
field that is not a number) and a first column named t or time is the time column; '#'
lines are comments. .npy: an (N, n) or, with --time-column, (N, n+1) array. Without a time
column t is the sample index. Samples are numbered from 0.

Events. Between samples the joints move on the straight segment joining them. Each segment
is cut into pieces until on every piece sigma_min stays above the rank tolerance by a bound
(Weyl's inequality from each end, with the slope of J from the kinematic Hessian and an
estimated allowance for its curvature: an estimate, not a proof), or the piece lies on the
singular set, or it is --resolution long: crossings between coarse samples are found, not
skipped. Two crossings closer than the resolution can still be missed. A segment that needs
more than --max-pieces pieces is reported unresolved and FAILS the check (exit status 1). A
crossing is a sign change of det J (square tasks), located by bisection; a touch reaches the
singular set without a located sign change (a stretch of points on it, or a local minimum of
sigma_min/sigma_1 that minimisation brings under the rank tolerance 1e-4; any task); a near
approach is a local minimum of sigma_min/sigma_1 under the threshold that is not singular.
Each crossing and touch is analysed at its located configuration q*. The search and the
verdict are Robot.check_trajectory's.

Feasibility (what exit status 1 means). At q* the trajectory's joint velocity qdot (the
difference quotient of the segment through q*) gives the regular task rates Ydot = K qdot.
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
not depend on the time scale. Exit status 0: no infeasible crossing and no unresolved
segment; 1: at least one; 2: bad usage or input (including a missing robot: the gate does not
guess which robot the file is for).

JSON (--json), schema "singid-check-trajectory/2" ("/1" had no search between samples and no
"resolution", "longest_segment", "evaluations", "unresolved"):
  {"schema", "file", "robot", "samples", "time_column", "threshold", "rank_rtol",
   "resolution", "longest_segment" (largest joint step between samples), "evaluations"
   (configurations evaluated by the search),
   "events": [{kind ("crossing", "touch", "near_approach"), index (fractional sample index),
               samples [first, last], time, q, class, corank, sigma_ratio, side ("+u"/"-u" for
               a fold: f = sign(A)*u), reading, verdict ("feasible",
               "infeasible", "undecided"; null for a near approach), ydot, coefficients
               [A, B, C], roots, trajectory_dddot (d'' of the trajectory itself along u),
               reason}],
   "crossings", "infeasible", "unresolved" [{samples, length, finest}], "outside_limits"
   [{index, joint, name, value, lower, upper}: the samples with a joint outside the robot's
   limits, the first such joint of each; also a warning on stderr, not a failure],
   "exit_status"}
"""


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
    text = read_text(path, "trajectory")
    header: list[str] | None = None
    values: list[list[float]] = []
    width: int | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = split_fields(line)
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
            row.append(parse_number(cell, f"{path}: line {number}, column {column}"))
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


def _event_json(robot: Robot, event: TrajectoryEvent) -> JsonDict:
    """One event as the JSON of the schema (and the text report's source)."""
    analysis = event.analysis
    f = analysis.feasible_direction
    return {
        "kind": event.kind,
        "index": event.index,
        "samples": list(event.samples),
        "time": event.time,
        "q": event.q,
        "class": analysis.classification,
        "corank": analysis.corank,
        "sigma_ratio": event.sigma_ratio,
        "side": None if f is None else ("+u" if f @ analysis.direction > 0 else "-u"),
        "reading": None if f is None else describe_direction(robot, analysis, f),
        "verdict": event.verdict,
        "ydot": event.ydot,
        "coefficients": event.coefficients,
        "roots": event.roots,
        "trajectory_dddot": event.trajectory_dddot,
        "reason": event.reason,
    }


def _require_robot(args: argparse.Namespace) -> None:
    """A gate must not guess the robot: without one every 6-column file would pass as the
    paper's robot."""
    if args.robot is None and args.urdf is None and args.dh is None:
        raise CliError(
            "check-trajectory needs the robot the trajectory is for: give --robot NAME, "
            "--urdf FILE or --dh FILE"
        )


def samples_outside_limits(robot: Robot, q: np.ndarray) -> list[JsonDict]:
    """The samples (rows of ``q``) with a joint outside the robot's limits: index, joint name,
    value and limits of the first such joint of each."""
    limits = robot.limits
    outside = (q < limits[:, 0]) | (q > limits[:, 1])
    found = []
    for index in np.flatnonzero(outside.any(axis=1)):
        joint = int(np.flatnonzero(outside[index])[0])
        found.append(
            {
                "index": int(index),
                "joint": joint,
                "name": robot.joint_names[joint],
                "value": float(q[index, joint]),
                "lower": float(limits[joint, 0]),
                "upper": float(limits[joint, 1]),
            }
        )
    return found


def _limits_warning(outside: list[JsonDict], samples: int) -> str | None:
    if not outside:
        return None
    first = outside[0]
    return (
        f"{len(outside)} of {samples} samples are outside the robot's joint limits (first: "
        f"sample {first['index']}, {first['name']} = {num(first['value'])}, limits "
        f"{num(first['lower'])} .. {num(first['upper'])})"
    )


def run_check_trajectory(args: argparse.Namespace, out: TextIO) -> int:
    """The ``check-trajectory`` command."""
    _require_robot(args)
    robot = load_robot(args)
    options = checked_options(robot, args)
    trajectory = load_trajectory(args.file, robot, args.time_column)
    threshold = args.threshold or NEAR_SINGULAR
    report: TrajectoryReport = robot.check_trajectory(
        trajectory.q,
        trajectory.t if trajectory.time_column else None,
        resolution=args.resolution,
        max_pieces=args.max_pieces,
        **options,
    )
    events = [_event_json(robot, event) for event in report.events]
    unresolved = report.unresolved
    status = 0 if report.passes else 1
    outside = samples_outside_limits(robot, trajectory.q)
    warning = _limits_warning(outside, report.samples)
    if warning is not None:
        print(f"singid: warning: {warning}", file=sys.stderr)
    if args.json:
        print_json(
            {
                "schema": TRAJECTORY_SCHEMA,
                "file": args.file,
                "robot": robot_json(robot),
                "samples": report.samples,
                "time_column": trajectory.time_column,
                "threshold": threshold,
                "rank_rtol": RANK_RTOL,
                "resolution": report.resolution,
                "longest_segment": report.longest_segment,
                "evaluations": report.evaluations,
                "events": events,
                "crossings": report.crossings,
                "infeasible": report.infeasible,
                "unresolved": unresolved,
                "outside_limits": outside,
                "exit_status": status,
            },
            out,
        )
        return status
    clock = "time column" if trajectory.time_column else "no time column: t = sample index"
    print(
        f"{args.file}: {report.samples} samples of robot '{robot.name}' "
        f"({robot.dof} joints; {clock})",
        file=out,
    )
    print(
        f"searched between samples to a joint step of {report.resolution:g} (longest segment "
        f"{num(report.longest_segment, 3)}; {report.evaluations} configurations evaluated)",
        file=out,
    )
    if warning is not None:
        print(f"warning: {warning}", file=out)
    names = robot.joint_names
    for event in events:
        where = f"t = {num(event['time'], 6)} (sample {num(event['index'], 6)})"
        if event["kind"] == "near_approach":
            print(
                f"near approach at {where}: sigma_min/sigma_1 = {num(event['sigma_ratio'], 3)},"
                f" {event['class']}",
                file=out,
            )
            continue
        verdict = str(event["verdict"]).upper()
        print(f"{event['kind']} at {where}: {event['class']}, {verdict}", file=out)
        for line in wrap("    q* = ", labelled(names, event["q"], 4), 6):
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
                f"    the trajectory's own tool path: d'' = {num(dddot, 3)} along u, {turn}",
                file=out,
            )
    for segment in unresolved:
        first, last = segment["samples"]
        print(
            f"segment between samples {first} and {last} (joint step "
            f"{num(segment['length'], 3)}) not searched to the resolution (finest piece "
            f"{num(segment['finest'], 3)} after --max-pieces {report.max_pieces}): FAILED; "
            "resample the trajectory more densely",
            file=out,
        )
    crossings = report.crossings
    print(
        f"{crossings} crossing(s) or touch(es), {report.infeasible} infeasible; "
        f"{len(events) - crossings} near approach(es) under sigma_min/sigma_1 = "
        f"{threshold:g}"
        + (f"; {len(unresolved)} segment(s) unresolved" if unresolved else "")
        + f" -> exit status {status}",
        file=out,
    )
    return status
