"""``singid map``: sigma_min over a slice of two joints, the singular curves coloured by
class and the escaping joint motion on them (needs matplotlib)."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, TextIO

import numpy as np

from .._singid import Robot
from ..slices import UNRESOLVED, SliceCurve, SliceEscape, slice_singularities
from .common import (
    DH_FORMAT,
    NEAR_SINGULAR,
    CliError,
    add_analysis_options,
    add_robot_options,
    checked_options,
    configuration,
    floats,
    joint_range,
    load_robot,
    paragraph,
    positive_int,
    sample_configuration,
    seed_number,
)
from .describe import angle_text

#: Class colours of the map, by class name.
CLASS_COLOURS = {
    "fold": "#d62728",
    "two_sided": "#1f77b4",
    "degenerate": "#ff7f0e",
    "higher_corank": "#9467bd",
    "self_motion": "#2ca02c",
    "unresolved": "#7f7f7f",
}


def add_parser(commands: Any) -> None:
    """Add the command to the subparsers ``commands``."""
    map_ = commands.add_parser(
        "map",
        help="picture of sigma_min and the singular curves over two joints (needs matplotlib)",
        description=paragraph(
            "Draw sigma_min over a slice of joint space spanned by two joints (the "
            "others fixed), the singular curves coloured by class, and the escaping joint motion "
            "at points on them. Needs matplotlib: pip install 'singid[plot]'."
        ),
        epilog=MAP_HELP + "\n" + DH_FORMAT,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_robot_options(map_)
    map_.add_argument(
        "--joints",
        required=True,
        metavar="I,J",
        help="the two joints of the slice, numbered from 1 (joint1 is 1), e.g. 2,3",
    )
    map_.add_argument("--out", required=True, metavar="FILE", help="output image (PNG)")
    map_.add_argument(
        "--q",
        type=floats,
        metavar="Q",
        help="values of all n joints; the two plotted ones are ignored (default: the sample "
        "configuration 0.3 + 0.1*(i-1) of 'summary')",
    )
    map_.add_argument(
        "--resolution", type=positive_int, default=200, help="grid points per axis (default 200)"
    )
    map_.add_argument(
        "--samples",
        type=positive_int,
        default=200,
        help="sampled configurations of the singularity search that finds the one-joint "
        "singular sets (default 200)",
    )
    map_.add_argument("--seed", type=seed_number, default=0, help="seed of that search (default 0)")
    map_.add_argument(
        "--range",
        type=joint_range,
        metavar="LO,HI",
        help="range of both plotted joints (default: their limits, within [-pi, pi])",
    )
    add_analysis_options(
        map_,
        threshold_help="near-singular threshold sigma_min/sigma_1 (default 0.01)",
    )
    map_.set_defaults(run=run_map)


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
            value = angle_text(curve.value) if revolute else f"{curve.value:.6g}"
            print(
                f"  line {names[curve.joint]} = {value} (singularity search): "
                f"{', '.join(kinds) or 'not singular here'}",
                file=out,
            )
    return 0
