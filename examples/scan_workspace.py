"""Scan a UR5's joint space with Dask and plot where it is singular.

The grid varies joint2, joint3 and joint5 over [-π, π] (joint1, joint4 and joint6 fixed), is
classified block by block by :func:`singid.dask.grid_scan` (the Rust batch loop on each Dask
worker; here the threads of this process unless a ``distributed.Client`` exists), and is
reduced on the workers: class fractions, a histogram of ``sigma_min`` and the singular
configurations. The figure shows the class of every grid cell over (joint2, joint3) at the
joint5 value with the fewest wrist singularities, the histogram, and the tool positions of the
singular configurations. Outputs, in the output directory: ``scan_workspace.png``,
``scan_workspace.npz`` (the singular configurations, the class fractions).

    python examples/scan_workspace.py --points 33 --out build/examples
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import singid
import singid.dask

FIXED = {0: 0.0, 3: 0.4, 5: 0.0}  # joint1, joint4, joint6 (0-based)
COLOURS = {
    "regular": "#f0f0f0",
    "near_singular": "#bdbdbd",
    "fold": "#d62728",
    "two_sided": "#1f77b4",
    "degenerate": "#ff7f0e",
    "higher_corank": "#9467bd",
    "self_motion": "#2ca02c",
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("."), help="output directory")
    parser.add_argument(
        "--points", type=int, default=33, help="grid points per varying joint (default 33)"
    )
    parser.add_argument("--chunks", type=int, default=8192, help="configurations per block")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    robot = singid.Robot.catalog("ur5")
    line = np.linspace(-np.pi, np.pi, args.points)
    axes = [FIXED.get(k, line) for k in range(robot.dof)]
    scan = singid.dask.grid_scan(robot, axes, chunks=args.chunks).persist()
    fractions = scan.class_fractions()
    counts, edges = scan.sigma_histogram(40)
    singular = scan.singular_configurations()
    print(f"{scan.size} configurations in {scan.records.numblocks[0]} blocks")
    for name, fraction in fractions.items():
        print(f"  {name:>14}: {100 * fraction:5.1f}%")
    print(f"{len(singular)} singular configurations")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    codes = np.asarray(scan["class"].compute()).reshape(scan.shape)[0, :, :, 0, :, 0]
    # The joint5 slice with the fewest singular cells: the wrist (sin joint5 = 0) away.
    k5 = int(np.argmin((codes >= 2).sum(axis=(0, 1))))
    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(15, 4.4), dpi=100)
    cmap = ListedColormap([COLOURS[name] for name in singid.CLASS_NAMES])
    left.imshow(
        codes[:, :, k5].T,
        origin="lower",
        extent=(line[0], line[-1], line[0], line[-1]),
        cmap=cmap,
        vmin=-0.5,
        vmax=len(singid.CLASS_NAMES) - 0.5,
        interpolation="nearest",
        aspect="auto",
    )
    left.set_xlabel("joint2")
    left.set_ylabel("joint3")
    left.set_title(f"class per cell at joint5 = {line[k5]:.2f}", fontsize=9)
    present = [n for n in singid.CLASS_NAMES if fractions.get(n, 0.0) > 0]
    left.legend(
        handles=[Patch(color=COLOURS[n], label=n) for n in present], fontsize=7, loc="upper right"
    )
    middle.stairs(counts, edges)
    middle.set_xlabel(r"$\sigma_{\min}$")
    middle.set_ylabel("configurations")
    middle.set_title(r"histogram of $\sigma_{\min}$ (reduced on the workers)", fontsize=9)
    if len(singular):
        poses = robot.fk(singular)
        classes = robot.classify(singular)["class"]
        for code in np.unique(classes):
            name = singid.CLASS_NAMES[code]
            mask = classes == code
            right.scatter(
                poses[mask, 0, 3], poses[mask, 2, 3], s=6, color=COLOURS[name], label=name
            )
        right.legend(fontsize=7)
    right.set_xlabel("tool x (m)")
    right.set_ylabel("tool z (m)")
    right.set_aspect("equal", adjustable="datalim")
    right.set_title("tool positions of the singular configurations", fontsize=9)
    fig.suptitle(f"UR5: {scan.size} configurations classified with Dask", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out / "scan_workspace.png")
    plt.close(fig)
    np.savez(
        args.out / "scan_workspace.npz",
        singular=singular,
        class_names=np.array(list(fractions)),
        fractions=np.array(list(fractions.values())),
        axis=line,
    )
    print(f"wrote {args.out / 'scan_workspace.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
