"""Throughput of ``Robot.classify`` against what a Python user does today.

The baseline is Pinocchio's frame Jacobian per configuration (a Python loop over
``computeFrameJacobian``) followed by one vectorised ``numpy.linalg.svd`` over the stacked
Jacobians; Robotics Toolbox's ``jacob0`` is timed too when ``roboticstoolbox`` imports. Then one
configuration per call: ``Classifier.classify`` against ``Robot.classify`` of a one-row batch and
``Robot.analyze``. All paths run on the same configurations of the UR5 URDF shipped with
``example-robot-data``, and every ratio is read from one run.

Run: ``.venv/bin/python scripts/bench_python.py [--count N] [--repeat R]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import singid


def best_of(repeat: int, call) -> float:
    """Smallest wall time of ``repeat`` calls, in seconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def ur5_urdf() -> Path:
    """The UR5 URDF inside the installed example-robot-data distribution."""
    import importlib.metadata

    dist = importlib.metadata.distribution("example-robot-data")
    share = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    return Path(str(dist.locate_file(share)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=20000, help="configurations (default 20000)")
    parser.add_argument("--repeat", type=int, default=3, help="timed repetitions (default 3)")
    args = parser.parse_args()

    import pinocchio as pin

    urdf = ur5_urdf()
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId("tool0")
    robot = singid.Robot.from_urdf(urdf, base="world", tip="tool0")
    names = [model.names[i] for i in range(1, model.njoints)]
    assert names == robot.joint_names, (names, robot.joint_names)

    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(args.count, robot.dof))

    def pinocchio_svd() -> np.ndarray:
        jac = np.empty((len(q), 6, robot.dof))
        for i, qi in enumerate(q):
            jac[i] = pin.computeFrameJacobian(model, data, qi, frame, pin.LOCAL_WORLD_ALIGNED)
        return np.linalg.svd(jac, compute_uv=False)[:, -1]

    results = {}
    results["singid classify, all threads"] = best_of(args.repeat, lambda: robot.classify(q))
    results["singid classify, 1 thread"] = best_of(
        args.repeat, lambda: robot.classify(q, threads=1)
    )
    results["pinocchio jacobian + numpy svd"] = best_of(args.repeat, pinocchio_svd)

    sigma_singid = robot.classify(q)["sigma_min"]
    sigma_pin = pinocchio_svd()
    max_diff = float(np.max(np.abs(sigma_singid - sigma_pin)))

    try:
        import roboticstoolbox as rtb

        rtb_robot = rtb.models.DH.UR5()
        count = min(len(q), 2000)

        def rtb_svd() -> np.ndarray:
            jac = np.stack([rtb_robot.jacob0(qi) for qi in q[:count]])
            return np.linalg.svd(jac, compute_uv=False)[:, -1]

        results["roboticstoolbox jacob0 + numpy svd"] = (
            best_of(args.repeat, rtb_svd) * len(q) / count
        )
    except ImportError:
        print("roboticstoolbox is not installed: its baseline is skipped")

    base = results["pinocchio jacobian + numpy svd"]
    print(f"{len(q)} UR5 configurations, best of {args.repeat}")
    print(f"{'path':40s} {'ns/config':>12s} {'configs/s':>14s} {'speed-up vs pinocchio':>22s}")
    for name, seconds in results.items():
        per = seconds / len(q)
        print(f"{name:40s} {per * 1e9:12.1f} {1 / per:14.3e} {base / seconds:22.1f}")
    print(f"max |sigma_min(singid) - sigma_min(pinocchio+numpy)| = {max_diff:.3e}")

    # One configuration per call, as a planner or a control loop asks.
    single = q[: min(len(q), 2000)]
    classifier = singid.Classifier(robot)
    one_at_a_time = {
        "Classifier.classify": lambda: [classifier.classify(qi) for qi in single],
        "Robot.classify of one row": lambda: [robot.classify(qi[None], threads=1) for qi in single],
        "Robot.analyze": lambda: [robot.analyze(qi) for qi in single],
    }
    print(f"\none configuration per call ({len(single)} calls), best of {args.repeat}")
    print(f"{'path':40s} {'us/call':>12s} {'speed-up vs analyze':>22s}")
    times = {name: best_of(args.repeat, call) / len(single) for name, call in one_at_a_time.items()}
    for name, per in times.items():
        print(f"{name:40s} {per * 1e6:12.2f} {times['Robot.analyze'] / per:22.1f}")


if __name__ == "__main__":
    main()
