"""Benchmark: planning time of every scenario of config.yaml on the trained network.

Loads ``results/model/nfm.pt`` and its tabulation ``results/model/manifold_grid.npz`` (made and timed here
when missing or stale: the one-off cost of a new model), then plans each scenario ``--repeat`` times with
:func:`paperfold.planning.scenarios.plan_scenario` and prints the median time of each phase: discretise (cells of
delta = 2 mm read from the tabulated network), search, smooth, alpha (the network along the smoothed
path), and the total. The paper reports 1.27-11.73 s per trajectory (4.13 s for A4 half).

With ``--objective sheet`` it times the sheet planner instead (:func:`paperfold.planning.sheet.plan_sheet_scenario`
on ``results/dataset/sheet_manifold.npz`` and each paper's lift-off library ``results/planning/{paper}_liftoff.npz``).
What depends on the paper only, not on the crease target, is computed once per paper and not timed here (rule
``sheet_liftoff``): the flips, each solved by the DER of the whole sheet, and the planner's cells of the paper with
every cell's reach from the grasp (the bottleneck stage for all cells at once). Their CPU time, from the library's
sidecar, is printed, and counted in ``results/tables/offline_times.md``. The plan time is the rest: the cells read
from the library (``discr``), the departures and the goal line's reach (``bneck``), the sum search among the cells
below that bottleneck (``sum``) and the smoothing; a paper without a library makes its cells and their reach in
``discr``/``bneck``, from the lift curve only.

Run: ``.venv/bin/python benchmarks/bench_plan_scenarios.py [--repeat 7] [--model results/model/nfm.pt]
[--objective sheet [--liftoff-dir results/planning]]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from paperfold.nfm.model import NFM
from paperfold.planning.scenarios import (
    PlanningSettings,
    load_manifold_grid,
    plan_scenario,
    scenario,
    split_scenario_name,
)

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=ROOT / "results/model/nfm.pt")
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--objective", choices=("paper", "sheet"), default="paper")
    ap.add_argument("--sheet-manifold", type=Path, default=ROOT / "results/dataset/sheet_manifold.npz")
    ap.add_argument("--liftoff-dir", type=Path, default=ROOT / "results/planning",
                    help="where the papers' lift-off libraries {paper}_liftoff.npz are (a paper without one: the "
                         "lift curve only, flagged in the table)")
    args = ap.parse_args()
    cfg = yaml.safe_load(args.config.read_text())
    settings = PlanningSettings.from_dict(cfg["planning"])
    if args.objective == "sheet":
        return sheet(args, cfg, settings)
    model = NFM.load(args.model)
    t = time.perf_counter()
    grid, sha = load_manifold_grid(model, args.model, args.model.with_name("manifold_grid.npz"),
                                   settings.grid_spacing_bar)
    print(f"network tabulation: {grid.shape[0]} x {grid.shape[1]} nodes, loaded/made in "
          f"{time.perf_counter() - t:.2f} s (once per model)")
    print(f"{'scenario':10s} {'delta_bar':>9s} {'cells':>8s} {'valid':>8s} {'discr':>7s} {'search':>7s} "
          f"{'smooth':>7s} {'alpha':>7s} {'total ms':>9s} {'cost':>8s} {'max lam':>8s}")
    for name in cfg["planning"]["scenarios"]:
        sc = scenario(*split_scenario_name(name), cfg["papers"], settings)
        runs = []
        for _ in range(args.repeat):
            _, s = plan_scenario(sc, model, sha, grid, settings)
            runs.append(s)
        med = {k: 1e3 * np.median([r["timings"][k] for r in runs]) for k in ("discretise", "search", "smooth")}
        alpha = 1e3 * np.median([r["network_alpha_seconds"] for r in runs])
        total = 1e3 * np.median([r["plan_seconds"] + r["network_alpha_seconds"] for r in runs])
        r = runs[0]
        print(f"{name:10s} {r['delta_bar']:9.4f} {r['grid_cells']:8d} {r['valid_cells']:8d} {med['discretise']:7.1f} "
              f"{med['search']:7.1f} {med['smooth']:7.1f} {alpha:7.1f} {total:9.1f} {r['cost']:8.3f} "
              f"{r['max_lambda']:8.3f}")


def sheet(args, cfg, settings) -> None:
    import json

    from paperfold.config import load_config
    from paperfold.planning.liftoff import LiftoffLibrary
    from paperfold.planning.sheet import SheetManifold, plan_sheet_scenario

    full = load_config(args.config).as_dict()
    sm = SheetManifold.load(args.sheet_manifold)
    libs = {}
    print(f"{'scenario':10s} {'discr':>7s} {'bneck':>7s} {'sum':>7s} {'smooth':>7s} {'plan ms':>8s} {'peak D':>8s} "
          f"{'departure':>10s} {'flips':>6s} {'library (once per paper)':>26s}")
    for name in full["planning"]["scenarios"]:
        paper, crease = split_scenario_name(name)
        if paper not in libs:
            path = args.liftoff_dir / f"{paper}_liftoff.npz"
            if path.is_file():
                side = path.with_suffix(".prov.json")
                cpu = json.loads(side.read_text()).get("cpu_seconds") if side.is_file() else None
                libs[paper] = (LiftoffLibrary.load(path), cpu)
            else:
                libs[paper] = (None, None)
        lib, cpu = libs[paper]
        sc = scenario(paper, crease, full["papers"], settings)
        runs = []
        for _ in range(args.repeat):
            _, s = plan_sheet_scenario(sc, sm, settings, full["planning"]["sheet"], full["papers"][paper],
                                       full["robot"]["jaw"], library=lib)
            runs.append(s)
        med = {k: 1e3 * np.median([r["timings"][k] for r in runs]) for k in ("discretise", "bottleneck", "sum",
                                                                             "smooth")}
        total = 1e3 * np.median([r["plan_seconds"] for r in runs])
        r = runs[0]
        n_su = 0 if lib is None or lib.standup is None else len(lib.standup["entry"])
        libtxt = "none: lift curve only" if lib is None else (
            f"{len(lib.start)}{f' + {n_su} stand-ups' if n_su else ''} solved"
            + (f", {cpu:.0f} CPU-s" if cpu is not None else ""))
        print(f"{name:10s} {med['discretise']:7.1f} {med['bottleneck']:7.1f} {med['sum']:7.1f} {med['smooth']:7.1f} "
              f"{total:8.1f} {r['peak_demand']:8.4f} {r['lift']['departure']['kind']:>10s} "
              f"{r['lift']['departure']['flip_candidates']:6d} {libtxt:>26s}")


if __name__ == "__main__":
    main()
