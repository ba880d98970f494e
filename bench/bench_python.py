#!/usr/bin/env python3
"""The Python module's cost over the C++ plan(): the 300 k-point door (as BM_PlanDoor/1 makes it:
`synth door --yaw 30 --noise 0.1`, 1 mm pitch) planned from a float64 numpy array, the array read
into a PointCloud (its one copy) included, the document not asked for; median of N runs, ms.

    PYTHONPATH=build/release/python python3 bench/bench_python.py SCAN [N]
"""

import statistics
import sys
import time

import numpy as np

import spraypath


def main() -> None:
    scan, runs = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 5
    points = np.array(spraypath.read(scan).points, dtype=np.float64)  # as Open3D hands them over
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        plan = spraypath.plan(spraypath.PointCloud(points))
        n = len(plan.passes)
        times.append(1000 * (time.perf_counter() - t))
    print(f"{statistics.median(times):.1f} ms median of {runs} ({len(points)} points, {n} passes)")


if __name__ == "__main__":
    main()
