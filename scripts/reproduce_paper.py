"""Reproduce section IV of Sharifi & Black with singid, and show where singid departs from it.

For each (a2, d4, epsilon) the paper's robot is put on its arm singularity
(theta3 = epsilon * pi/2, the other joints random), analysed with the paper's partition
(q_s = theta2) and the singular direction oriented along z3, and the paper's closed forms

    h = -(d4 + a2 eps) / (a2 d4 eps),    A = (a2 eps)^2 h = -a2 eps (d4 + a2 eps) / d4

are printed beside singid's A and class. Where the paper's A vanishes (a2 = d4, eps = -1) the
paper concludes "no feasible path". Locally that holds: singid finds a self-motion (THEORY.md
§6: the wrist centre is on the theta2 axis, the cubic coefficient kappa vanishes too, and the
fibre of the regular rows is a curve of singular configurations with one tool pose). What
singid adds is the way out: Robot.escape reconfigures along the self-motion with the tool at
rest (THEORY.md §8: theta2 turns by ±π/2) until u is in the range of J, after which both
sides of u are tracked. The joint travel printed is the one Robot.escape returns. The wrist
branch (sin theta5 = 0), which the paper does not work out, is shown last: a self-motion too.

Run: ``.venv/bin/python scripts/reproduce_paper.py [--markdown]``.
"""

from __future__ import annotations

import argparse
import textwrap

import numpy as np

import singid

CASES = [
    (0.5, 0.4, 1),
    (0.5, 0.4, -1),
    (0.3, 0.7, 1),
    (0.3, 0.7, -1),
    (0.4, 0.4, 1),
    (0.4, 0.4, -1),
    (1.0, 0.25, -1),
]


def arm_case(a2: float, d4: float, eps: int, rng: np.random.Generator) -> dict[str, object]:
    robot = singid.Robot.catalog("paper", a1=0.1, a2=a2, d4=d4)
    q = rng.uniform(-1.0, 1.0, robot.dof)
    q[2] = eps * np.pi / 2
    analysis = robot.analyze(q, partition=["theta2"])
    z3 = robot.joint_frames(q)[3][:3, 2]
    orientation = float(np.sign(analysis.direction[:3] @ z3))
    a_singid = orientation * float(analysis.A)
    h = -(d4 + a2 * eps) / (a2 * d4 * eps)
    return {
        "a2": a2,
        "d4": d4,
        "eps": eps,
        "h": h,
        "A_paper": (a2 * eps) ** 2 * h,
        "A_singid": a_singid,
        "class": analysis.classification,
        "paper_says": "no feasible path"
        if abs(h) < 1e-12
        else ("along u" if h > 0 else "against u"),
        "singid_says": verdict(analysis, orientation),
        "escapes": reconfigurations(robot, analysis),
    }


def _turn(value: float) -> str:
    """A joint travel in radians, with its multiple of pi/2 when it is one (to 1e-6)."""
    quarters = round(value / (np.pi / 2))
    exact = quarters != 0 and abs(value - quarters * np.pi / 2) <= 1e-6
    named = {1: "π/2", -1: "-π/2", 2: "π", -2: "-π"}.get(quarters, f"{quarters}π/2")
    return f"{value:+.4f}" + (f" (= {named})" if exact else "")


def reconfigurations(robot: singid.Robot, analysis: singid.Analysis) -> list[str]:
    """At a self-motion, what Robot.escape does toward +u and -u: the reconfiguration."""
    if analysis.classification != "self_motion":
        return []
    lines = []
    u = analysis.direction
    for side, sign in (("+u", 1.0), ("-u", -1.0)):
        escape = robot.escape(analysis.q, sign * u, partition=analysis.partition)
        moved = escape.reconfiguration
        if escape.feasibility != "after_reconfiguration" or moved is None:
            lines.append(f"toward {side}: {escape.feasibility}: {escape.reason}")
            continue
        travel = ", ".join(
            f"{name} {_turn(float(dq))}"
            for name, dq in zip(robot.joint_names, moved["joint_travel"])
            if abs(dq) > 1e-9
        )
        lines.append(
            f"toward {side}: {escape.feasibility}: joint travel {travel} "
            f"(arc length {float(moved['arc_length']):.4f}, tool pose drift "
            f"{float(moved['pose_drift']):.1e}); then tracked with every row exact"
        )
    return lines


def verdict(analysis: singid.Analysis, orientation: float) -> str:
    if analysis.classification == "fold":
        side = float(np.sign(analysis.feasible_direction @ analysis.direction)) * orientation
        return "along u" if side > 0 else "against u"
    if analysis.classification == "two_sided":
        third = analysis.third_order
        assert third is not None
        return f"both sides (a cusp, kappa {float(third['kappa']):+.3f})"
    if analysis.classification == "self_motion":
        return "none locally (self-motion); both sides after a reconfiguration"
    return analysis.classification


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    rows = [arm_case(a2, d4, eps, rng) for a2, d4, eps in CASES]
    header = [
        "a2",
        "d4",
        "eps",
        "h (paper)",
        "A (paper)",
        "A (singid)",
        "class",
        "paper: way out",
        "singid: way out",
    ]
    lines = [
        [
            f"{r['a2']:.2f}",
            f"{r['d4']:.2f}",
            f"{r['eps']:+d}",
            f"{r['h']:+.6f}",
            f"{r['A_paper']:+.6f}",
            f"{r['A_singid']:+.6f}",
            str(r["class"]),
            str(r["paper_says"]),
            str(r["singid_says"]),
        ]
        for r in rows
    ]
    worst = max(
        abs(float(r["A_singid"]) - float(r["A_paper"])) / max(1.0, abs(float(r["A_paper"])))
        for r in rows
    )
    wrist = singid.Robot.catalog("paper")
    q = rng.uniform(-1.0, 1.0, wrist.dof)
    q[4] = 0.0
    wrist_analysis = wrist.analyze(q)
    wrist_escapes = reconfigurations(wrist, wrist_analysis)
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for line in lines:
            print("| " + " | ".join(line) + " |")
    else:
        widths = [max(len(h), *(len(line[i]) for line in lines)) for i, h in enumerate(header)]
        print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
        for line in lines:
            print("  ".join(c.ljust(w) for c, w in zip(line, widths)))
    print(f"\nlargest relative difference between singid's A and the paper's: {worst:.2e}")
    for r in rows:
        if r["escapes"]:
            print()
            print(
                textwrap.fill(
                    f"a2 = {r['a2']:.2f}, d4 = {r['d4']:.2f}, eps = {r['eps']:+d}: the paper's "
                    f'"{r["paper_says"]}" holds locally (a self-motion: with the regular rows '
                    "held the tool cannot move along +u or -u); Robot.escape opens both sides "
                    "after a reconfiguration along the self-motion with the tool at rest:",
                    100,
                )
            )
            for line in r["escapes"]:
                print(textwrap.fill(line, 100, initial_indent="  ", subsequent_indent="    "))
    print(
        f"\nwrist branch (theta5 = 0, not worked out in the paper): {wrist_analysis.classification}"
        f", A_unit = {float(wrist_analysis.A_unit):+.2e}"
    )
    for line in wrist_escapes:
        print(textwrap.fill(line, 100, initial_indent="  ", subsequent_indent="    "))


if __name__ == "__main__":
    main()
