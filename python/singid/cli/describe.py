"""Describing one configuration: the per-configuration fields of the report (text and JSON),
and plain words for a task direction."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._singid import Analysis, Escape, ReachableCone, Robot
from .common import FloatArray, JsonDict, labelled, num, violations_json, wrap

COVERAGE_SAMPLES = 400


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
        "manipulability": analysis.manipulability,
        "condition_number": analysis.condition_number,
        "limit_violations": violations_json(analysis.limit_violations),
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


def angle_text(value: float) -> str:
    """``value`` as ``pπ/q`` (q <= 12) when within 1e-9 of one, else in 6 digits."""
    for den in range(1, 13):
        count = round(value * den / math.pi)
        if abs(value - count * math.pi / den) <= 1e-9:
            if count == 0:
                return "0"
            sign = "-" if count < 0 else ""
            top = "π" if abs(count) == 1 else f"{abs(count)}π"
            return f"{sign}{top}" if den == 1 else f"{sign}{top}/{den}"
    return f"{value:.6g}"


def status_line(entry: JsonDict, rows: Sequence[str]) -> str:
    return (
        f"{entry['class']}, rank {entry['rank']} of {len(rows)}, "
        f"sigma_min/sigma_1 = {num(entry['sigma_ratio'], 2)}"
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
        f"{deeper}{where} the half-space axis·y > 0 (margin {num(margin, 3)});",
        f"{deeper}covers {100 * cone['coverage']:.0f}% of the lost directions "
        f"({cone['coverage_samples']} samples)",
    ]
    lines += wrap(f"{deeper}axis = ", labelled(rows, cone["axis"]), len(deeper) + 8)
    lines.append(
        f"{indent}along the lost basis (arbitrary: any rotation of it is an equally valid SVD;"
    )
    lines.append(f"{indent}only the cone is a property of the robot):")
    for k, sides in enumerate(cone["basis"], start=1):
        lead = f"{deeper}+u{k} {sides['plus']}, -u{k} {sides['minus']}; u{k} = "
        lines += wrap(lead, labelled(rows, sides["u"]), len(lead) + 1)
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
            f"{deeper}(|joint travel| = {num(float(np.linalg.norm(travel)), 4)}, arc length "
            f"{num(moved['arc_length'], 4)} in joint space):"
        )
        lines += wrap(f"{deeper}joint travel = ", labelled(names, travel), len(deeper) + 15)
        lead = f"{deeper}then qdot = {sign}"
        lines += wrap(lead, labelled(names, moved["qdot_after"]), len(lead) + 1)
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
        lines += wrap(f"{indent}about to lose u = ", labelled(rows, u), len(deeper))
        if entry["reading"]:
            lines.append(f"{deeper}(the line ±u {entry['reading']})")
    if cls in ("regular", "near_singular"):
        return lines
    partition = ", ".join(entry["secondary_joints"] or [])
    a, a_unit = entry["A"], entry["A_unit"]
    zero = entry["zero_tolerance"]
    if isinstance(a, float) and isinstance(a_unit, float):
        vanishes = (
            f", zero within {num(zero, 2)}" if zero is not None and abs(a_unit) <= zero else ""
        )
        lines.append(
            f"{indent}A = {num(a)} (qs = {partition}, qs_dot = 1), "
            f"A_unit = {num(a_unit)} (unit null vector{vanishes})"
        )
    elif entry["A_eigenvalues"] is not None:
        eig = ", ".join(num(float(e)) for e in np.asarray(entry["A_eigenvalues"]).ravel())
        lines.append(f"{indent}A_unit eigenvalues {eig} (qs = {partition})")
    if cls == "fold":
        f = entry["feasible_direction"]
        lines += wrap(f"{indent}f = {entry['side']} = ", labelled(rows, f), len(deeper))
        reading = f": it {entry['reading']}" if entry["reading"] else ", never toward -f"
        lines.append(f"{deeper}only toward f{reading}")
    elif cls == "two_sided":
        third = entry["third_order"]
        if entry["two_sided_cause"] == "cusp" and third is not None:
            lines.append(
                f"{indent}cusp: kappa = T0 + 3 c.w0 = {num(third['kappa'], 4)} on the fibre of "
                "the regular rows:"
            )
            lines.append(f"{deeper}d ~ kappa s^3/6 changes sign with s")
        else:
            lines.append(f"{indent}A is indefinite: d'' takes both signs")
        lines += wrap(f"{indent}u = ", labelled(rows, u), len(deeper))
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
            lines += wrap(lead, labelled(names, tangent), len(lead) + 1)
        lines += wrap(f"{indent}u = ", labelled(rows, u), len(deeper))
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
        lines += wrap(f"{deeper}qdot  {pad}= ±", labelled(names, esc["qdot"]), width)
        lines += wrap(f"{deeper}qddot {pad}=  ", labelled(names, esc["qddot"]), width)
        if order == 3:
            lines += wrap(f"{deeper}qdddot = ±", labelled(names, esc["qdddot"]), width)
        return lines
    for esc in escapes:
        side = esc["side"]
        if esc["feasibility"] != "feasible":
            lines.append(f"{indent}escape toward {side}: {esc['feasibility']}: {esc['reason']}")
            continue
        amount = ("d''" if esc["order"] == 2 else "d'''") + " = 1"
        lines.append(f"{indent}escape toward {side}, order {esc['order']} ({amount} along {side}):")
        lines += wrap(f"{deeper}qdot  = ", labelled(names, esc["qdot"]), len(deeper) + 9)
        lines += wrap(f"{deeper}qddot = ", labelled(names, esc["qddot"]), len(deeper) + 9)
        if esc["order"] == 3:
            lines += wrap(f"{deeper}qdddot = ", labelled(names, esc["qdddot"]), len(deeper) + 10)
    return lines
