"""Throughput of ``singid.dask.grid_scan`` on a local cluster of 1, then 2 worker processes.

A UR5 grid of at least 10^7 configurations (joint 1 fixed, since it does not change the class;
40 × 40 × 25 × 25 × 10 values for joints 2–6 by default) is classified block by block on a
``distributed.LocalCluster`` of one-thread worker processes, and reduced on the workers to the
class fractions. Each cluster first runs a small warm-up scan, so that start-up and imports on
the workers are not timed. Printed: wall time, configurations per second in all and per
worker, the speedup from 1 to 2 workers, the single-thread in-process rate of
``Robot.classify`` for reference, and the load average before each timed run (the machine may
be shared with other work).

Run: ``.venv/bin/python scripts/bench_dask.py [--points 40 40 25 25 10] [--chunks N]
[--workers 1 2]``; build the extension in release first (``maturin develop --release``).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

import singid
import singid.dask


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"


def ur5_axes(points: list[int]) -> list[np.ndarray | float]:
    """Joint 1 fixed at 0; ``points[k]`` values of joint ``k + 2`` over ``[-π, π)``."""
    axes: list[np.ndarray | float] = [0.0]
    axes += [np.linspace(-math.pi, math.pi, count, endpoint=False) for count in points]
    return axes


def in_process_rate(robot: singid.Robot, axes: list[np.ndarray | float], count: int) -> float:
    """Configurations per second of one ``Robot.classify`` call on one thread."""
    scan = singid.dask.grid_scan(robot, axes)
    q = scan.configurations(np.arange(count))
    start = time.perf_counter()
    robot.classify(q, threads=1)
    return count / (time.perf_counter() - start)


def timed_scan(
    workers: int, robot: singid.Robot, axes: list[np.ndarray | float], chunks: int
) -> tuple[float, dict[str, float]]:
    """Wall time of a full scan reduced to class fractions on ``workers`` processes."""
    import distributed

    cluster = distributed.LocalCluster(
        n_workers=workers, processes=True, threads_per_worker=1, dashboard_address=None
    )
    with cluster, distributed.Client(cluster) as client:
        client.wait_for_workers(workers)
        warm_up = [0.0, *[np.linspace(-1.0, 1.0, 4)] * (robot.dof - 1)]
        singid.dask.grid_scan(robot, warm_up, chunks=256).class_fractions()
        print(f"  {workers} worker(s): {load()}")
        scan = singid.dask.grid_scan(robot, axes, chunks=chunks)
        start = time.perf_counter()
        fractions = scan.class_fractions()
        return time.perf_counter() - start, fractions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--points",
        type=int,
        nargs=5,
        default=[40, 40, 25, 25, 10],
        help="values of joints 2-6 (default 40 40 25 25 10: 10^7 configurations)",
    )
    parser.add_argument(
        "--chunks",
        type=int,
        default=singid.dask.DEFAULT_BLOCK_SIZE,
        help=f"configurations per block (default {singid.dask.DEFAULT_BLOCK_SIZE})",
    )
    parser.add_argument(
        "--workers", type=int, nargs="+", default=[1, 2], help="cluster sizes (default 1 2)"
    )
    args = parser.parse_args()

    robot = singid.Robot.catalog("ur5")
    axes = ur5_axes(args.points)
    size = math.prod(args.points)
    blocks = math.ceil(size / args.chunks)
    print(f"UR5 grid: {size:,} configurations in {blocks} blocks of up to {args.chunks:,}")
    rate = in_process_rate(robot, axes, min(size, args.chunks))
    print(f"in process, Robot.classify on 1 thread: {rate:,.0f} configs/s")

    results: dict[int, float] = {}
    for workers in args.workers:
        seconds, fractions = timed_scan(workers, robot, axes, args.chunks)
        results[workers] = seconds
        total = size / seconds
        print(
            f"  {workers} worker(s): {seconds:.2f} s, {total:,.0f} configs/s, "
            f"{total / workers:,.0f} configs/s per worker"
        )
    shown = ", ".join(f"{name} {value:.4f}" for name, value in fractions.items())
    print(f"class fractions: {shown}")
    if 1 in results:
        for workers, seconds in results.items():
            if workers != 1:
                print(f"speedup 1 -> {workers} workers: {results[1] / seconds:.2f}x")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
