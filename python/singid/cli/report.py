"""``singid report``: the robot's singular families, or one configuration (``--q``)."""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Sequence
from typing import Any, TextIO

from .._singid import Family, Robot
from .common import (
    DH_FORMAT,
    NEAR_SINGULAR,
    RANK_RTOL,
    ROWS,
    JsonDict,
    ProgressBar,
    add_analysis_options,
    add_robot_options,
    checked_options,
    configuration,
    floats,
    labelled,
    limit_warning,
    load_robot,
    num,
    paragraph,
    positive_int,
    print_json,
    robot_json,
    sample_configuration,
    seed_number,
    wrap,
)
from .describe import CLASS_WORDS, angle_text, describe, render, status_line

REPORT_SCHEMA = "singid-report/3"


def add_parser(commands: Any) -> None:
    """Add the command to the subparsers ``commands``."""
    report = commands.add_parser(
        "report",
        help="the robot's singular families: class, feasible direction, escape motion",
        description=paragraph(
            "Search the robot's singular configurations (seeded sampling and Newton "
            "projection onto sigma_min = 0) and print, per family, the defining condition, the "
            "class, which way the tool can leave and the joint motion that does it. With --q, "
            "analyse that one configuration instead."
        ),
        epilog=REPORT_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_robot_options(report)
    report.add_argument(
        "--q",
        type=floats,
        metavar="Q",
        help="analyse this configuration instead of searching: n numbers separated by commas or "
        "spaces, optionally in brackets, e.g. '[-1.57, 0, 0, 0, 0, 0]'",
    )
    report.add_argument(
        "--samples", type=positive_int, default=200, help="sampled configurations (default 200)"
    )
    report.add_argument(
        "--seed", type=seed_number, default=0, help="seed of the sampling (default 0)"
    )
    add_analysis_options(
        report,
        threshold_help="near-singular threshold sigma_min/sigma_1 (default 0.01)",
    )
    report.add_argument("--json", action="store_true", help="machine-readable output")
    report.set_defaults(run=run_report)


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

JSON (--json), schema "singid-report/3" ("singid-report/2" measured an escape's "predicted"
along u, so a feasible escape toward f = -u read negative; "singid-report/1" had per-basis
"verdicts" where "cone" is now):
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
                         predicted (the tool's acceleration, or jerk at order 3, along
                         "direction"), reason, reconfiguration {q, joint_travel, arc_length,
                         pose_drift, qdot_after, residual_alignment} or null}
                        (toward f for a fold, +u otherwise; null when not singular and at
                        corank >= 2),
                 escapes [each side], branches [per value of a one-joint family: value, q and
                 the same per-configuration fields]}]}
  With --q, "configuration" (the per-configuration fields, plus q, rank, singular_values)
  replaces "search" and "families". Absent numbers are null.
"""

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
        warning = limit_warning(analysis.limit_violations)
        if warning is not None:
            print(f"singid: warning: --q is {warning}", file=sys.stderr)
        if args.json:
            print_json(
                {
                    "schema": REPORT_SCHEMA,
                    "robot": robot_json(robot),
                    "task": {"rows": analysis.task_rows, "row_names": rows},
                    "configuration": entry,
                },
                out,
            )
            return 0
        _header(robot, rows, out)
        print(file=out)
        for line in wrap("Configuration q = ", labelled(robot.joint_names, analysis.q, 4), 4):
            print(line, file=out)
        for line in textwrap.wrap(
            CLASS_WORDS[entry["class"]], 100, initial_indent="  ", subsequent_indent="    "
        ):
            print(line, file=out)
        print(f"  {status_line(entry, rows)}", file=out)
        sigma = ", ".join(num(s, 4) for s in analysis.singular_values)
        print(f"  singular values {sigma}", file=out)
        print(
            f"  manipulability {num(analysis.manipulability, 4)}, "
            f"condition number {num(analysis.condition_number, 4)}",
            file=out,
        )
        if warning is not None:
            for line in textwrap.wrap(
                warning, 98, initial_indent="  warning: ", subsequent_indent="    "
            ):
                print(line, file=out)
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
        print_json(
            {
                "schema": REPORT_SCHEMA,
                "robot": robot_json(robot),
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
        for line in wrap("     q = ", labelled(robot.joint_names, entry["representative"], 4), 10):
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
                shown = angle_text(value) if revolute else f"{value:.6g}"
                heading = f"   {entry['joint_names'][0]} = {shown}"
            print(f"{heading}: {status_line(branch, rows)}", file=out)
            for line in render(branch, robot, rows, "     "):
                print(line, file=out)
    return 0
