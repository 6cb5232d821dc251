"""The no-slip decision on whole trajectories (docs/experiments.md, "the no-slip decision"): each trajectory
executed on a sticky table (mu_s = mu_k = MU, default 10), the grip moved waypoint by waypoint (the approach from
the flat grasp, then the waypoints); before each move, from the simulator's state, the no-slip solution of that
move (paperfold.referee.planar.noslip.no_slip_demand, the lying run held where it lies) and its largest friction demand.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/noslip_decision.py [--mu 10] results/trajectories/*.csv

Prints per trajectory: the far edge's whole sliding, the sliding in moves whose no-slip demand stays at or below
mu (a sliding answer there is the simulator's error; the decision's bound: 0.01 mm), the sliding in moves that
need more (or have no no-slip state), and the first such waypoints. The jaw is not checked here: the question is
the table's physics, not the gripper's.
"""

import argparse
import time

import numpy as np
import yaml

from paperfold.referee.planar.execute import load_trajectory
from paperfold.referee.planar.noslip import no_slip_demand
from paperfold.rod.contact import Friction
from paperfold.rod.sheet import SheetSpec, sheet_profile
from paperfold.rod.sheet_simulator import ExecutionError, SheetSimulator


def decide(path, papers, mu: float, mu_pp: float | None = None):
    poses, meta = load_trajectory(path)
    sc = meta["scenario"]
    entry = papers[sc["paper"]]
    lgb = float(sc["lgb_m"])
    spec = SheetSpec(float(entry["length"]), lgb, sheet_profile(sc["paper"]))
    sim = SheetSimulator(spec, Friction(mu, mu), mu_pp=mu_pp)
    grips = np.column_stack([poses[:, 0] / lgb, np.maximum(poses[:, 1], 0.0) / lgb, poses[:, 2]])
    ok_slide, hot_slide, hot, stopped = 0.0, 0.0, [], None
    for k, g in enumerate(grips):
        need = no_slip_demand(spec, [g], start=sim).max_demand
        before = sim.sliding
        try:
            sim.move_to(*g)
        except ExecutionError as e:
            stopped = f"waypoint {k}: {str(e)[:100]}"
            break
        slid = abs(sim.sliding - before) * lgb
        if need <= mu:
            ok_slide += slid
        else:
            hot_slide += slid
            hot.append(k)
    return {"sliding_mm": 1e3 * sim.sliding * lgb, "slide_where_no_slip_holds_mm": 1e3 * ok_slide,
            "slide_where_no_slip_needs_more_mm": 1e3 * hot_slide, "moves_needing_more": hot, "stopped": stopped,
            "waypoints": len(grips)}


def _ranges(idx):
    """Consecutive waypoint indices as ranges: 0-3, 7, 9-12 (the first six)."""
    runs, i = [], 0
    while i < len(idx):
        j = i
        while j + 1 < len(idx) and idx[j + 1] == idx[j] + 1:
            j += 1
        runs.append(f"{idx[i]}" if i == j else f"{idx[i]}-{idx[j]}")
        i = j + 1
    return ", ".join(runs[:6]) + (" ..." if len(runs) > 6 else "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mu", type=float, default=10.0)
    ap.add_argument("paths", nargs="+")
    a = ap.parse_args()
    cfg = yaml.safe_load(open("config.yaml"))
    papers, mu_pp = cfg["papers"], (cfg.get("robot") or {}).get("mu_pp")  # the sheet on itself, as executions
    print(f"| trajectory | sliding at mu = {a.mu:g} [mm] | of it where no-slip holds [mm] | where it needs more "
          f"[mm] | waypoints needing more | CPU-s |")
    print("|---|---|---|---|---|---|")
    for p in a.paths:
        t0 = time.process_time()
        try:
            r = decide(p, papers, a.mu, mu_pp)
        except Exception as e:  # a failed plan's file: say so and go on
            print(f"| {p} | {type(e).__name__}: {str(e)[:80]} | | | | |")
            continue
        extra = f" (stopped at {r['stopped']})" if r["stopped"] else ""
        print(f"| {p.rsplit('/', 1)[-1]} | {r['sliding_mm']:.3f}{extra} | {r['slide_where_no_slip_holds_mm']:.4f} | "
              f"{r['slide_where_no_slip_needs_more_mm']:.3f} | {_ranges(r['moves_needing_more']) or '-'} of "
              f"{r['waypoints']} | {time.process_time() - t0:.1f} |", flush=True)


if __name__ == "__main__":
    main()
