"""Benchmark: the closed loop's replanning time (one part of Algorithm 2) on the trained network.

Loads ``results/model/nfm.pt`` and its tabulation once (as the controller does, outside the loop), plans
the nominal trajectory of a scenario (default A4 half) with :func:`paperfold.planning.scenarios.plan_scenario`,
splits it into ``online.mpc.n_parts`` parts and replans each part after the first from its shifted start
``x̄_c = (x - Δx) / L_gb`` for slidings ``Δx`` of 0-10 mm, ``--repeat`` times, with
:meth:`paperfold.online.mpc.ClosedLoop.replan` (window, search, smoothing, exact ends, ``α`` from the
network, angle blend). Prints the median, 90th percentile and worst wall time per replan for each search,
the median CPU time of the replanning thread (which a loaded machine inflates less than the wall time), and
the time of the whole offline plan of the scenario for scale (the machine's load shows in both). The
controller's set-up (the cells every replan window is cut from, one network call) is made once, before
the loop, as in ``paperfold fold``.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_replan.py [--scenario A4_half] [--repeat 5]``
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from paperfold.online.mpc import ClosedLoop, MPCSettings, OnlineManifold, split_indices
from paperfold.planning.scenarios import PlanningSettings, plan_scenario, scenario, split_scenario_name

ROOT = Path(__file__).resolve().parents[1]
SLIDES_M = (0.0, 0.001, 0.002, 0.005, 0.01)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=ROOT / "results/model/nfm.pt")
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--scenario", default="A4_half")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    if not args.model.exists():
        sys.exit(f"no trained network at {args.model}: make one first (make run)")
    cfg = yaml.safe_load(args.config.read_text())
    settings = PlanningSettings.from_dict(cfg["planning"])
    sc = scenario(*split_scenario_name(args.scenario), cfg["papers"], settings)
    t = time.perf_counter()
    mf = OnlineManifold.load(args.model, sc.lgb, sc.penalty_ls_bar, args.model.with_name("manifold_grid.npz"),
                             settings.grid_spacing_bar)
    print(f"network + tabulation loaded once in {time.perf_counter() - t:.2f} s")
    from paperfold.nfm.model import NFM

    model = NFM.load(args.model)
    traj, _ = plan_scenario(sc, model, "", mf.table, settings)
    full = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        plan_scenario(sc, model, "", mf.table, settings)
        full.append(time.perf_counter() - t)
    print(f"for scale, the whole {sc.name} plan (plan_scenario; docs/benchmarks.md: 14.4 ms on an idle machine): "
          f"{1e3 * np.median(full):.1f} ms median now")
    poses = np.column_stack([traj.x_bar * sc.lgb, traj.z_bar * sc.lgb, traj.alpha])
    base = MPCSettings.from_config(cfg)
    b = split_indices(len(poses), base.n_parts)
    print(f"{sc.name}: L_gb = {sc.lgb} m, {len(poses)} points in {base.n_parts} parts of about "
          f"{int(np.median(np.diff(b))) + 1}, cells of {settings.delta_m * 1e3:g} mm, window margin "
          f"{base.window_margin_m * 1e3:g} mm; slidings {[1e3 * s for s in SLIDES_M]} mm")
    print(f"{'search':9s} {'replans':>7s} {'median ms':>9s} {'p90 ms':>7s} {'max ms':>7s} {'CPU ms':>6s} {'moved':>5s} "
          f"{'stopped':>7s}")
    for search in ("dijkstra", "ucs"):
        loop = ClosedLoop(mf, replace(base, search=search))
        times, cpu, moved, stopped = [], [], 0, 0
        for _ in range(args.repeat):
            for i in range(1, len(b) - 1):
                grip = poses[b[i]]
                goal = poses[b[i + 1], :2] / sc.lgb
                for dx in SLIDES_M:
                    t, c = time.perf_counter(), time.thread_time()
                    part, info = loop.replan(((grip[0] - dx) / sc.lgb, grip[1] / sc.lgb), goal, b[i + 1] - b[i] + 1,
                                             grip[2])
                    times.append(time.perf_counter() - t)
                    cpu.append(time.thread_time() - c)
                    moved += info["status"] == "start_moved"
                    stopped += part is None
        ms = 1e3 * np.array(times)
        print(f"{search:9s} {len(ms):7d} {np.median(ms):9.2f} {np.percentile(ms, 90):7.2f} {ms.max():7.2f} "
              f"{1e3 * np.median(cpu):6.2f} {moved:5d} {stopped:7d}")


if __name__ == "__main__":
    main()
