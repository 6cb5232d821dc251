"""Speed and outcome of one execution on the simulated sheet (the aim: at most 1 CPU-second
for the A4 half-fold NFM trajectory of 240 waypoints).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_execute.py [results/trajectories/A4_half.csv ...]

Prints, per trajectory: CPU seconds, waypoints followed, sliding, fold length against C/2, and where the
simulation stopped if it did.
"""

import sys
import time

import yaml

from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet import sheet_profile


def run(path, papers, resolution=None, simulator=None):
    """Execute the trajectory file ``path`` unperturbed on its paper of ``papers``: (summary, CPU seconds)."""
    poses, meta = load_trajectory(path)
    sc = meta["scenario"]
    entry = papers[sc["paper"]]
    t0 = time.process_time()
    ex = execute(poses, sc["C_m"], entry["length"], entry["width"], sc["lgb_m"],
                 profile=sheet_profile(sc["paper"]), resolution=resolution, simulator=simulator)
    return ex.summary(), time.process_time() - t0


def main(paths):
    papers = yaml.safe_load(open("config.yaml"))["papers"]
    for path in paths:
        s, cpu = run(path, papers)
        print(f"{path}: {cpu:.2f} CPU-s, {s['completed_waypoints']}/{s['waypoints']} waypoints, sliding "
              f"{1e3 * s['sliding_m']:.1f} mm, fold {1e3 * s['fold_length_m']:.1f} mm (C/2 = "
              f"{1e3 * s['target_fold_length_m']:.1f} mm)" + ("" if s["completed"] else f"; stopped: {s['failure']}"))

if __name__ == "__main__":
    main(sys.argv[1:] or ["results/trajectories/A4_half.csv"])
