"""Benchmark: the planner (discretise + search + smooth + alpha) on the paper's folding scenarios.

The manifold function is a stand-in for the network: the DER dataset
(``results/dataset/nfm_dataset.parquet``, or its shards when it is absent) interpolated linearly
(nearest sample outside its convex hull), tabulated once on a GridManifold of spacing 0.01 (precompute
time printed, not part of the plan timings).
Per scenario (δ = 2 mm, start (0.01 m, 0.03 m), goal (C - 0.01 m, 0.03 m)) it prints the grid size,
the valid cells, the median time of each phase over a few repetitions, the cost and the largest ``λ``,
and times both searches on the same grid. An end point that is not valid is reported, and the plan is
then timed from the nearest valid cell centre instead (said so in the output).

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_planning.py [--repeat 5] [--dataset PATH]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.workspace import Workspace
from paperfold.planning.planner import DEFAULT_SEARCH, plan
from paperfold.planning.search import PlanningError, shortest_path, ucs
from paperfold.planning.tabulation import GridManifold, discretise

DATASET = Path(__file__).resolve().parents[1] / "results" / "dataset" / "nfm_dataset.parquet"
DELTA = 0.002  # m
PENALTY = 0.958
# name, L_gb (m), crease C (m), penalty l_s_bar
SCENARIOS = [
    ("A4 half", 0.048, 0.297, PENALTY),
    ("A4 C=0.25", 0.048, 0.25, PENALTY),
    ("US C=0.20", 0.060, 0.20, PENALTY),
    ("US half", 0.060, 0.2794, PENALTY),
    ("CB C=0.20", 0.132, 0.20, PENALTY),
    ("CB half", 0.132, 0.2794, PENALTY),
    ("OR C=0.30", 0.043, 0.30, 1.137),
]
KEYS = ("lambda", "alpha", "ls_bar")


def read_samples(path: Path) -> tuple[dict[str, np.ndarray], str]:
    """Columns of the merged dataset, or of its shards (a folder, or the merged file's shards/ when it is absent)."""
    if path.is_file():
        return read_dataset(path)[0], str(path)
    folder = path if path.is_dir() else path.parent / "shards"
    shards = sorted(folder.glob("*.parquet"))
    if not shards:
        raise FileNotFoundError(f"neither {path} nor shards in {folder}")
    parts = [read_dataset(s)[0] for s in shards]
    cols = {k: np.concatenate([p[k] for p in parts]) for k in ("x_bar", "z_bar", *KEYS)}
    return cols, f"{len(shards)} shards in {folder}"


def dataset_standin(path: Path):
    """Manifold function interpolating the dataset, the dataset's workspace and a description of the source."""
    cols, source = read_samples(path)
    pts = np.column_stack([cols["x_bar"], cols["z_bar"]])
    vals = np.column_stack([cols[k] for k in KEYS])
    lin = LinearNDInterpolator(pts, vals)
    near = NearestNDInterpolator(pts, vals)

    def f(x_bar, z_bar):
        x, z = np.broadcast_arrays(np.asarray(x_bar, float), np.asarray(z_bar, float))
        q = np.column_stack([x.ravel(), z.ravel()])
        v = lin(q)
        miss = np.isnan(v).any(axis=1)
        if miss.any():
            v[miss] = near(q[miss])
        return {k: v[:, i].reshape(x.shape) for i, k in enumerate(KEYS)}

    return f, Workspace.from_points(cols["x_bar"], cols["z_bar"]), f"{source}, {len(cols['x_bar'])} samples"


def _median_timings(runs: list[dict]) -> dict:
    return {k: float(np.median([r[k] for r in runs])) for k in runs[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", type=Path, default=DATASET)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--spacing", type=float, default=0.01, help="GridManifold node spacing")
    args = ap.parse_args()

    t = time.perf_counter()
    f_data, ws, source = dataset_standin(args.dataset)
    t_ws = time.perf_counter() - t
    x0, x1, z0, z1 = ws.bounds
    t = time.perf_counter()
    gm = GridManifold.from_function(f_data, (x0 - 0.05, x1 + 0.05, max(z0 - 0.05, 0.0), z1 + 0.05), args.spacing)
    t_gm = time.perf_counter() - t
    print(f"stand-in: {source}; workspace (alpha shape, scale {ws.scale:.3f}, {len(ws.outline) - 1} "
          f"vertices) {t_ws:.2f} s; GridManifold {gm.shape[0]} x {gm.shape[1]} nodes, h = {args.spacing} "
          f"precomputed in {t_gm:.2f} s (not in the timings below)")
    print(f"default search: {DEFAULT_SEARCH}; median of {args.repeat} runs; times in ms\n")
    head = (f"{'scenario':<10} {'delta_bar':>9} {'grid':>10} {'valid':>7} {'discr':>6} {'search':>6} {'smooth':>6} "
            f"{'alpha':>6} {'total':>6} | {'ucs':>6} {'dijk':>6} | {'cost':>8} {'max_lam':>7}  cells")
    print(head)
    print("-" * len(head))
    notes = []
    for name, lgb, crease, pen in SCENARIOS:
        db = DELTA / lgb
        start = np.array([0.01, 0.03]) / lgb
        goal = np.array([crease - 0.01, 0.03]) / lgb
        label = name
        try:
            plan(gm, ws, start, goal, delta_bar=db, penalty_ls_bar=pen)
        except PlanningError as e:
            notes.append(f"{name}: {e}")
            grid = discretise(gm, ws, db, penalty_ls_bar=pen)
            for what, p in (("start", start), ("goal", goal)):
                try:
                    plan(gm, ws, p, p, delta_bar=db, penalty_ls_bar=pen)
                except PlanningError:
                    c = grid.nearest_valid_cell(*p)
                    q = grid.centre(c)
                    notes.append(f"{name}: timed from the nearest valid cell centre to the {what} instead: "
                                 f"({q[0]:.4f}, {q[1]:.4f}) = ({q[0] * lgb * 1e3:.1f} mm, {q[1] * lgb * 1e3:.1f} mm)")
                    if what == "start":
                        start = q
                    else:
                        goal = q
                    label = name + "*"
        runs = [plan(gm, ws, start, goal, delta_bar=db, penalty_ls_bar=pen) for _ in range(args.repeat)]
        r = runs[-1]
        tm = _median_timings([x.timings for x in runs])
        st = {}
        for sname, fn in (("ucs", ucs), ("dijkstra", shortest_path)):
            ts, costs = [], []
            for _ in range(args.repeat):
                r.grid._cache.clear()  # time the graph build too
                t = time.perf_counter()
                _, c = fn(r.grid, r.start_cell, r.goal_cell)
                ts.append(time.perf_counter() - t)
                costs.append(c)
            st[sname] = (float(np.median(ts)), costs[-1])
        if abs(st["ucs"][1] - st["dijkstra"][1]) > 1e-9 * max(1.0, st["ucs"][1]):
            notes.append(f"{name}: ucs cost {st['ucs'][1]!r} != dijkstra cost {st['dijkstra'][1]!r}")
        nx, nz = r.grid.shape
        ms = {k: 1e3 * v for k, v in tm.items()}
        print(f"{label:<10} {db:9.5f} {f'{nx}x{nz}':>10} {int(r.grid.valid.sum()):7d} {ms['discretise']:6.1f} "
              f"{ms['search']:6.1f} {ms['smooth']:6.1f} {ms['alpha']:6.2f} {ms['total']:6.1f} | "
              f"{1e3 * st['ucs'][0]:6.1f} {1e3 * st['dijkstra'][0]:6.1f} | {r.cost:8.3f} {r.max_lambda:7.3f}  "
              f"{len(r.cell_path)}  smoothing {r.smoothing}")
    print("\n* an end point was replaced, see below")
    for n in notes:
        print("  " + n)


if __name__ == "__main__":
    main()
