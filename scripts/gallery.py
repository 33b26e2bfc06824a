"""The gallery of the documentation site: ``singid map`` of every catalog arm.

Writes ``docs/gallery/<arm>.png`` (100 dpi) for each arm of :func:`singid.catalog_names`, on a
slice through its characteristic singular sets, and ``docs/ur5_map.png`` (the README's
figure), and prints the page ``docs/gallery.md`` would list. Run from anywhere:

    .venv/bin/python scripts/gallery.py            # all arms
    .venv/bin/python scripts/gallery.py ur5 panda  # some

The servo plot of the gallery, ``docs/servo.png``, is made by ``scripts/bench_servo.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import time
from pathlib import Path

import singid
from singid.cli import main as singid_main

ROOT = Path(__file__).resolve().parent.parent
GALLERY = ROOT / "docs" / "gallery"

#: Per arm: the two plotted joints (numbered from 1), the values of all joints (None: the
#: sample configuration of `singid summary`), and what the slice shows.
SLICES: dict[str, tuple[str, str | None, str]] = {
    "paper": ("3,5", None, "the arm set theta3 = ±π/2 (folds) and the wrist theta5 = 0, π"),
    "ur5": (
        "3,5",
        "0,-1.57,0,-1.57,0,0",
        "the stretched elbow joint3 = 0 with the shoulder set 0.0016 rad beside it (det J keeps "
        "its sign across both), and the wrist joint5 = 0",
    ),
    "ur10": ("2,3", None, "the elbow joint3 = 0, π and the shoulder curves"),
    "puma560": ("2,3", None, "the elbow joint3 = -1.5238, 1.6178 and the shoulder curves"),
    "stanford": ("2,5", None, "joint2 = 0 (folds) and the wrist joint5 = 0"),
    "panda": ("4,6", None, "a redundant arm: no det J; singular grid points by class"),
    "iiwa14": ("2,4", None, "a redundant arm: joint4 = 0 and the curves with joint2"),
    "planar2r": ("1,2", None, "the stretched joint2 = 0 (fold) and folded joint2 = π"),
    "planar3r": ("2,3", None, "joint2 = 0 and π with the position task of the plane"),
}
#: The README's figure.
README_MAP = ("ur5", "2,3", None, ROOT / "docs" / "ur5_map.png")


def draw(name: str, joints: str, q: str | None, out: Path, resolution: int) -> str:
    """Run ``singid map`` and return what it printed."""
    argv = ["map", "--robot", name, "--joints", joints, "--out", str(out)]
    argv += ["--resolution", str(resolution)]
    if q is not None:
        argv.append(f"--q={q}")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = singid_main(argv)
    if status != 0:
        raise SystemExit(f"singid map failed for {name}: exit status {status}")
    return printed.getvalue()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arms", nargs="*", help="catalog arms (default: all)")
    parser.add_argument("--resolution", type=int, default=150, help="grid points per axis")
    args = parser.parse_args(argv)
    arms = args.arms or singid.catalog_names()
    unknown = [a for a in arms if a not in SLICES]
    if unknown:
        parser.error(f"no slice chosen for {', '.join(unknown)}; known: {', '.join(SLICES)}")
    GALLERY.mkdir(parents=True, exist_ok=True)
    for name in arms:
        joints, q, what = SLICES[name]
        start = time.perf_counter()
        printed = draw(name, joints, q, GALLERY / f"{name}.png", args.resolution)
        took = time.perf_counter() - start
        print(f"{name}: joints {joints}, {what} ({took:.1f} s)")
        print("  " + printed.strip().replace("\n", "\n  "))
    if not args.arms:
        name, joints, q, out = README_MAP
        draw(name, joints, q, out, 200)
        print(f"README figure: {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
