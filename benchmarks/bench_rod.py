"""Benchmark: warm-started equilibrium solves per core-second for a 100-edge rod under a moving pinned end.

A strip of length 3 L_gb, clamped horizontally at one end, has its other end pinned and carried along an
arc (the kind of path a gripper follows while folding) in small steps; each step is one equilibrium solve
warm-started from the previous one. Prints solves per CPU-second, Newton iterations per solve, and the
time of a cold hanging-strip solve. Run: `make bench` or `.venv/bin/python benchmarks/bench_rod.py`.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from paperfold.rod.cantilever import hanging_strip_model, solve_hanging_strip
from paperfold.rod.model import Constraints, pin
from paperfold.rod.statics import solve_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-edges", type=int, default=100)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--step", type=float, default=0.002, help="pinned-end displacement per step [L_gb]")
    args = ap.parse_args()

    length, n = 3.0, args.n_edges
    m = hanging_strip_model(length, n)
    dl = m.dl
    clamp = Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]])
    # bring the end to the start of the arc (not timed)
    centre, radius = np.array([1.0, 0.0]), 1.4
    arc0 = centre + radius * np.array([1.0, 0.4]) / np.hypot(1.0, 0.4)
    q = m.straight(start=(-dl / 2, 0))
    warm = solve_path(m, [clamp + pin(n, q[-1] + t * (arc0 - q[-1])) for t in np.linspace(0, 1, 40)], q)
    assert warm[-1].success, warm[-1].message
    a0 = np.arctan2(arc0[1] - centre[1], arc0[0] - centre[0])
    angles = a0 + args.step / radius * np.arange(1, args.steps + 1)
    ends = centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    path = [clamp + pin(n, e) for e in ends]

    c0, w0 = time.process_time(), time.perf_counter()
    res = solve_path(m, path, warm[-1].q)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    ok = sum(r.success for r in res)
    its = np.array([r.iterations for r in res])
    print(f"threads: OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    print(f"moving pinned end, {n} edges, {len(res)} warm-started solves ({ok} converged), "
          f"step {args.step} L_gb")
    print(f"  {len(res) / cpu:8.0f} solves per CPU-second   ({len(res) / wall:.0f} per wall-second)")
    print(f"  {its.mean():8.2f} Newton iterations per solve (max {its.max()})")
    for lb in (1.75, 3.3):
        c0 = time.process_time()
        reps = 20
        for _ in range(reps):
            solve_hanging_strip(lb, n)
        print(f"  cold hanging-strip solve, lbar = {lb}: {1e3 * (time.process_time() - c0) / reps:.1f} ms CPU")


if __name__ == "__main__":
    main()
