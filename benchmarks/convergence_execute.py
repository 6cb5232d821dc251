"""Convergence of one execution: the far edge's sliding and the fold length at the default
resolution, with the edges halved, and with the load steps halved.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/convergence_execute.py [results/trajectories/A4_half_sota.csv ...]

Prints, per trajectory and variant: waypoints followed, sliding, fold length, CPU seconds, and the changes
against the default. The issue's criterion is a change below 0.2 mm.
"""

import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_execute import run  # noqa: E402

VARIANTS = {
    "default": ({}, {}),
    "edges / 2": ({"min_edges": 200, "max_edge_m": 0.001}, {}),
    "steps / 2": ({}, {"max_step": 0.025, "max_turn": float(np.deg2rad(1.5))}),
}


def main(paths):
    papers = yaml.safe_load(open("config.yaml"))["papers"]
    for path in paths:
        base = None
        for name, (resolution, simulator) in VARIANTS.items():
            s, cpu = run(path, papers, resolution, simulator)
            base = base or s
            print(f"{path} [{name}]: {s['completed_waypoints']}/{s['waypoints']} waypoints, sliding "
                  f"{1e3 * s['sliding_m']:.2f} mm ({1e3 * (s['sliding_m'] - base['sliding_m']):+.2f}), fold "
                  f"{1e3 * s['fold_length_m']:.2f} mm ({1e3 * (s['fold_length_m'] - base['fold_length_m']):+.2f}), "
                  f"{cpu:.1f} CPU-s")


if __name__ == "__main__":
    main(sys.argv[1:] or ["results/trajectories/A4_half_sota.csv"])
