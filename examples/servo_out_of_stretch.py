"""Servo a UR5 out of its stretched pose, where first-order resolvers cannot move it.

At ``q = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2]`` the elbow is straight (joint3 = 0): a fold, from
which the tool can leave only toward ``f = sign(A)·u``. This script commands 5 cm/s toward
``f`` for one second with :class:`singid.Servo` and, for comparison, with damped least
squares (:class:`singid.baselines.DampedLeastSquares`), integrates both with
:func:`singid.simulate`, and plots the distance travelled along ``f`` and ``sigma_min/sigma_1``
against time. It writes ``servo_out_of_stretch.png`` and ``servo_out_of_stretch.npz`` (times,
joint trajectories, ``f``) into the output directory.

    python examples/servo_out_of_stretch.py --out build/examples
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import singid
from singid.baselines import DampedLeastSquares

STRETCHED = np.array([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
SPEED = 0.05  # along f: m/s for the linear part, rad/s for the angular part
SPEED_LIMIT = math.pi  # rad/s, every joint


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("."), help="output directory")
    parser.add_argument("--duration", type=float, default=1.0, help="seconds (default 1)")
    parser.add_argument("--dt", type=float, default=0.002, help="time step, s (default 0.002)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    robot = singid.Robot.catalog("ur5")
    analysis = robot.analyze(STRETCHED)
    f = analysis.feasible_direction
    assert f is not None, "the stretched pose is a fold"
    print(f"{analysis.classification}: A_unit = {analysis.A_unit:+.4f}, f = {np.round(f, 3)}")

    runs = {
        "singid.Servo": singid.simulate(
            singid.Servo(robot, max_joint_speed=SPEED_LIMIT),
            STRETCHED,
            SPEED * f,
            args.duration,
            args.dt,
        ),
        "damped least squares": singid.simulate(
            DampedLeastSquares(robot, damping=0.05), STRETCHED, SPEED * f, args.duration, args.dt
        ),
    }
    for name, run in runs.items():
        along = run.displacement() @ f
        print(f"{name}: {1000 * along[-1]:.1f} mm along f after {run.times[-1]:.2f} s")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 5.0), dpi=100, sharex=True)
    for name, run in runs.items():
        along = run.displacement() @ f
        sigma = np.linalg.svd(robot.jacobian(run.q), compute_uv=False)
        top.plot(run.times, 1000 * along, label=name)
        bottom.semilogy(run.times, np.maximum(sigma[:, -1] / sigma[:, 0], 1e-17), label=name)
    top.plot(
        runs["singid.Servo"].times,
        1000 * SPEED * runs["singid.Servo"].times,
        "k:",
        label="commanded",
    )
    top.set_ylabel("distance along f (mm)")
    top.legend(fontsize=8)
    bottom.set_ylabel(r"$\sigma_{\min}/\sigma_1$")
    bottom.set_xlabel("time (s)")
    fig.suptitle("UR5 from the stretched elbow, commanded toward f = sign(A)·u", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out / "servo_out_of_stretch.png")
    plt.close(fig)
    np.savez(
        args.out / "servo_out_of_stretch.npz",
        times=runs["singid.Servo"].times,
        servo_q=runs["singid.Servo"].q,
        dls_q=runs["damped least squares"].q,
        f=f,
    )
    print(f"wrote {args.out / 'servo_out_of_stretch.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
