"""Speed and outcome of one execution on the simulated sheet, with the grid's settings.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_execute.py [--repeat N] [--bare] [--seed S]
        [results/trajectories/A4_half.csv ...]

Executes each trajectory as the grid's trials do (:func:`paperfold.referee.planar.execute.execute`): the sheet on
itself with the config's ``robot.mu_pp``, the gripper's jaw of ``robot.jaw.depth_m`` as a body, the config's
``experiments.resolution`` and ``experiments.simulator``; ``--bare`` without self-contact (the table alone, the jaw
only as the check of its tip). Unperturbed, or with trial ``S``'s drawn perturbation of the trajectory's scenario
(``--seed``: the seed itself, as a trial row records it). Prints, per trajectory, every run's CPU seconds (the
first run of a process also loads the compiled kernels from Numba's cache: run ``--repeat 3`` and read the later
ones), their minimum, the waypoints followed, sliding and fold length against ``C/2``, and where the simulation
stopped if it did.
"""

import argparse
import time

import numpy as np
import yaml

from paperfold.referee.core import draw_perturbation
from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet import sheet_profile


def _set(d):
    return {k: v for k, v in dict(d or {}).items() if v is not None}


def run(path, config, bare=False, seed=None):
    """Execute the trajectory file ``path`` on its paper with the grid's settings of ``config``:
    (summary, CPU seconds)."""
    poses, meta = load_trajectory(path)
    sc = meta["scenario"]
    entry = config["papers"][sc["paper"]]
    ex = config["experiments"]
    simulator = _set(ex.get("simulator")) | ({} if bare else _set({"mu_pp": config["robot"]["mu_pp"]}))
    pert = None
    if seed is not None:
        pert = draw_perturbation(np.random.default_rng(seed), len(poses), ex["mu_s"], ex["mu_k"],
                                 ex.get("spread") or None)
    t0 = time.process_time()
    res = execute(poses, sc["C_m"], entry["length"], entry["width"], sc["lgb_m"], profile=sheet_profile(sc["paper"]),
                  mu_s=ex["mu_s"], mu_k=ex["mu_k"], perturbation=pert, resolution=_set(ex.get("resolution")) or None,
                  simulator=simulator or None, jaw_depth_m=config["robot"]["jaw"]["depth_m"])
    return res.summary(), time.process_time() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trajectories", nargs="*", default=["results/trajectories/A4_half.csv"])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--bare", action="store_true", help="no self-contact")
    ap.add_argument("--seed", type=int, default=None, help="a trial's seed: its drawn perturbation")
    ap.add_argument("--config", default="config.yaml")
    args = ap.parse_args(argv)
    config = yaml.safe_load(open(args.config))
    for path in args.trajectories:
        cpus = []
        for _ in range(max(1, args.repeat)):
            s, cpu = run(path, config, args.bare, args.seed)
            cpus.append(cpu)
        print(f"{path}: {' '.join(f'{c:.2f}' for c in cpus)} CPU-s (min {min(cpus):.2f}), "
              f"{s['completed_waypoints']}/{s['waypoints']} waypoints, sliding {1e3 * s['sliding_m']:.1f} mm, fold "
              f"{1e3 * s['fold_length_m']:.1f} mm (C/2 = {1e3 * s['target_fold_length_m']:.1f} mm), {s['status']}"
              + ("" if s["completed"] else f"; stopped: {s['failure']}"))


if __name__ == "__main__":
    main()
