"""Reproduce section IV of Sharifi & Black with singid, and show where singid departs from it.

For each (a2, d4, epsilon) the paper's robot is put on its arm singularity
(theta3 = epsilon * pi/2, the other joints random), analysed with the paper's partition
(q_s = theta2) and the singular direction oriented along z3, and the paper's closed forms

    h = -(d4 + a2 eps) / (a2 d4 eps),    A = (a2 eps)^2 h = -a2 eps (d4 + a2 eps) / d4

are printed beside singid's A and class. Where the paper's A vanishes (a2 = d4, eps = -1) the
paper concludes "no feasible path"; singid reports the third-order terms of THEORY.md §6, which
make both sides reachable. The wrist branch (sin theta5 = 0), which the paper does not work out,
is shown last.

Run: ``.venv/bin/python scripts/reproduce_paper.py [--markdown]``.
"""

from __future__ import annotations

import argparse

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
    }


def verdict(analysis: singid.Analysis, orientation: float) -> str:
    if analysis.classification == "fold":
        side = float(np.sign(analysis.feasible_direction @ analysis.direction)) * orientation
        return "along u" if side > 0 else "against u"
    if analysis.classification == "two_sided":
        third = analysis.third_order
        assert third is not None
        return f"both sides (norm of c {np.linalg.norm(third['c']):.3f})"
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
    print(
        f"wrist branch (theta5 = 0, not worked out in the paper): {wrist_analysis.classification}"
        f", A_unit = {float(wrist_analysis.A_unit):+.2e}"
    )


if __name__ == "__main__":
    main()
