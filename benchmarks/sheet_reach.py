"""The lowest peak demand the sheet planner can reach, over every path it may take (docs/planning.md).

For one scenario, on the planner's own cells (``planning.delta_m``) and limits: the *minimax map*, for every valid
cell the smallest largest whole-sheet demand ``D`` over all paths from the grasp (the lift curve's cells, and each
flip and stand-up of the paper's lift-off library at its solved peak) to that cell, from the minimum spanning tree
of the cell graph with edge weights ``max(D_u, D_v)`` (the largest edge on a cell's tree path from the source is its
minimax value). Its smallest value on the goal line is the lowest peak any plan can have: no path within the limits does
better. Printed: that value per goal height, where the best path's peak sits (the cell, its ``l_s``, ``alpha``,
the lying part ``l - l_s``, ``F_x``, ``F_n``), the goal line's own demand, and the same minimax with the curvature
limit, the jaw, or both left out (which limit decides; the planner's limits are not changed by it). With
``--figure`` it draws the demand field and the minimax map.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/sheet_reach.py --scenario CB_half [--figure out.png]``
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

ROOT = Path(__file__).resolve().parents[1]


def minimax_map(sm, lim, sc, delta_bar, library):
    """``(x, z, D, valid, minimax, fields)`` on the planner's window of ``sc``."""
    from paperfold.planning.sheet import _GUARD, _cell_graph, _departures, _discretise

    d = float(delta_bar)
    goal_x = sc.goal[0] / sc.lgb
    wx0, wx1, wz0, wz1 = sm.workspace.bounds
    win = (max(wx0, 0.0), min(wx1, 2.0 * lim.ls_max_bar, goal_x + 0.5 * lim.ls_max_bar), max(wz0, 0.0),
           min(wz1, lim.ls_max_bar))
    f: dict = {}
    ix0, iz0, D, valid = _discretise(sm, lim, d, win, fields=f)
    nx, nz = valid.shape
    x = (ix0 + np.arange(nx) + 0.5) * d
    z = (iz0 + np.arange(nz) + 0.5) * d
    u, v, node = _cell_graph(valid)
    n = int(valid.sum())
    Dn = D[valid]
    S = n
    # the planner's own departures (the lift curve's cells, the flips' and stand-ups' entries), each at the larger
    # of its solved peak and its cell's D
    dep = _departures(sm, lim, library, d, ix0, iz0, valid)
    cells, peak = dep[0], dep[4]
    src = node[cells[:, 0], cells[:, 1]]
    src_w = np.maximum(peak, Dn[src])
    w = np.concatenate([np.maximum(np.maximum(Dn[u], Dn[v]), _GUARD), np.maximum(src_w, _GUARD)])
    g = sp.coo_matrix((w, (np.concatenate([u, np.full(len(src), S)]), np.concatenate([v, src]))),
                      shape=(n + 1, n + 1)).tocsr()
    g = g.maximum(g.T).tocsr()
    tree = minimum_spanning_tree(g)
    tree = (tree + tree.T).tocsr()
    order, pred = breadth_first_order(tree, S, directed=False, return_predecessors=True)
    mm = np.full(n + 1, np.inf)
    mm[S] = 0.0
    for a in order[1:]:
        b = pred[a]
        row = slice(tree.indptr[a], tree.indptr[a + 1])
        wa = tree.data[row][tree.indices[row] == b][0]
        mm[a] = max(mm[b], wa)
    grid = np.full((nx, nz), np.nan)
    grid[valid] = mm[:n]
    return x, z, D, valid, grid, f, (ix0, iz0)


def main() -> None:
    from paperfold.config import load_config
    from paperfold.planning.liftoff import LiftoffLibrary
    from paperfold.planning.scenarios import PlanningSettings, scenario, split_scenario_name
    from paperfold.planning.sheet import SheetManifold, sheet_limits

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="CB_half")
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--sheet-manifold", type=Path, default=ROOT / "results/dataset/sheet_manifold.npz")
    ap.add_argument("--liftoff", type=Path, default=None, help="default results/planning/{paper}_liftoff.npz")
    ap.add_argument("--figure", type=Path, default=None)
    args = ap.parse_args()
    cfg = load_config(args.config).as_dict()
    st = PlanningSettings.from_dict(cfg["planning"])
    paper, crease = split_scenario_name(args.scenario)
    sc = scenario(paper, crease, cfg["papers"], st)
    sm = SheetManifold.load(args.sheet_manifold)
    lib_path = args.liftoff or ROOT / f"results/planning/{paper}_liftoff.npz"
    lib = LiftoffLibrary.load(lib_path) if lib_path.is_file() else None
    lim, info = sheet_limits(sc, cfg["papers"][paper], cfg["planning"]["sheet"], cfg["robot"]["jaw"])
    z_lo, z_hi = (v / sc.lgb for v in cfg["planning"]["sheet"]["goal_z_m"])
    d = st.delta_m / sc.lgb
    goal_x = sc.goal[0] / sc.lgb
    libtxt = "none" if lib is None else (f"{len(lib.start)} flips, {int(lib.admissible(lim).sum())} within the limits"
                                         + ("" if lib.standup is None else f"; {len(lib.standup['entry'])} stand-ups, "
                                            f"{int(lib.standup_admissible(lim).sum())} within the limits, smallest "
                                            f"peak {np.min(lib.standup_peak(), initial=np.inf):.3g}"))
    print(f"{args.scenario}: l = {lim.length_bar:.3f} L_gb, l_s <= {lim.ls_max_bar:.3f}, kappa_bar <= "
          f"{lim.kappa_max_bar:.2f}, jaw {info['jaw_depth_m']} m; goal line x_bar = {goal_x:.3f}, z_bar "
          f"{z_lo:.3f}-{z_hi:.3f}; library: {libtxt}")
    if lib is not None and len(lib.start):
        adm = lib.admissible(lim)
        D, K = lib.move_demand, lib.move_kappa
        done = np.isfinite(D).all(axis=1)
        j = np.where(done, D.shape[1] - 1, np.argmax(~np.isfinite(D), axis=1) - 1)  # the last pose solved
        rows = np.arange(len(D))
        last_d = np.where(j >= 0, D[rows, np.maximum(j, 0)], np.nan)
        last_k = np.where(j >= 0, K[rows, np.maximum(j, 0)], np.nan)
        cap = float(lib.metadata.get("demand_cap", np.inf))
        why = np.where(done, "solved to the entry", np.where(j < 0, "no equilibrium at the first pose",
                       np.where(last_k > lim.kappa_max_bar, "bent past the limit",
                                np.where(last_d > cap, f"demand past the cap {cap:g}", "DER failed / sheet lost"))))
        print("  flips: " + ", ".join(f"{w}: {int(np.sum(why == w))}" for w in np.unique(why))
              + "; within the limits: " + (f"smallest peak {np.min(lib.peak[adm]):.3g}" if adm.any() else "none"))
        first = np.where(np.isfinite(D[:, 0]) & (K[:, 0] <= lim.kappa_max_bar), D[:, 0], np.nan)
        if np.isfinite(first).any():
            print(f"  every flip within the curvature limit at its first pose (1/{D.shape[1]} of its move) demands "
                  f"D >= {np.nanmin(first):.3g} there: no flip of the library can have a lower peak")
    cases = {"the planner's limits": lim, "no curvature limit": replace(lim, kappa_max_bar=np.inf),
             "no jaw": replace(lim, jaw_depth_bar=0.0, jaw_clearance_bar=0.0),
             "neither": replace(lim, kappa_max_bar=np.inf, jaw_depth_bar=0.0, jaw_clearance_bar=0.0)}
    first = None
    for label, L_ in cases.items():
        x, z, D, valid, mm, f, (ix0, iz0) = minimax_map(sm, L_, sc, d, lib)
        gi = int(np.floor(goal_x / d)) - ix0
        gz = np.flatnonzero((z >= z_lo) & (z <= z_hi) & valid[gi])
        if not len(gz):
            print(f"  {label}: no valid goal cell")
            continue
        best = gz[np.argmin(mm[gi, gz])]
        print(f"  {label}: lowest reachable peak on the goal line {mm[gi, best]:.4g} at z = "
              f"{z[best] * sc.lgb * 1e3:.0f} mm (goal line's own D there {D[gi, best]:.3g}; lowest own D on the "
              f"line {np.nanmin(D[gi, gz]):.3g} at z = {z[gz[np.nanargmin(D[gi, gz])]] * sc.lgb * 1e3:.0f} mm)")
        if first is None:
            first = (x, z, D, valid, mm, f, gi, gz, best)
    x, z, D, valid, mm, f, gi, gz, best = first
    # where the best path's peak sits: the valid cells whose demand equals the bottleneck, reachable below it
    B = mm[gi, best]
    at = np.argwhere(valid & np.isclose(D, B, rtol=1e-9, atol=0) & (mm <= B * (1 + 1e-12)))
    for i, j in at[:3]:
        print(f"  the peak cell: x = {x[i] * sc.lgb * 1e3:.0f} mm, z = {z[j] * sc.lgb * 1e3:.0f} mm (x_bar "
              f"{x[i]:.3f}, z_bar {z[j]:.3f}): D {D[i, j]:.3g}, l_s_bar {f['ls_bar'][i, j]:.3f} (lying "
              f"{lim.length_bar - f['ls_bar'][i, j]:.3f} L_gb), alpha {f['alpha'][i, j]:.2f} rad, F_x "
              f"{f['fx_bar'][i, j]:.3g}, F_n {f['fn_bar'][i, j]:.3g}, kappa_bar {f['kappa_bar_max'][i, j]:.2f}")
    print("  per goal height [mm]: lowest reachable peak / the line's own D: " + ", ".join(
        f"{z[j] * sc.lgb * 1e3:.0f}: {mm[gi, j]:.3g}/{D[gi, j]:.2g}" for j in gz[::max(1, len(gz) // 12)]))
    if args.figure is not None:
        from paperfold.figures import pyplot

        plt = pyplot()
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
        ext = [x[0] * sc.lgb, x[-1] * sc.lgb, z[0] * sc.lgb, z[-1] * sc.lgb]
        for ax, field, title in ((axes[0], np.where(valid, D, np.nan), "whole-sheet demand D (valid cells)"),
                                 (axes[1], mm, "lowest reachable peak (minimax from the grasp)")):
            im = ax.imshow(np.log10(np.clip(field.T, 1e-4, None)), origin="lower", extent=ext, aspect="equal",
                           cmap="viridis", vmin=-3, vmax=0.5)
            ax.plot(sm.lift["x_bar"] * sc.lgb, sm.lift["z_bar"] * sc.lgb, "w-", lw=1, label="lift curve")
            ax.plot([goal_x * sc.lgb] * 2, [z_lo * sc.lgb, z_hi * sc.lgb], "r-", lw=2, label="goal line")
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("x [m]")
            ax.set_xlim(ext[0], ext[1])
            ax.set_ylim(0, ext[3])
        axes[0].set_ylabel("z [m]")
        axes[0].legend(fontsize=7, loc="upper right")
        fig.colorbar(im, ax=axes, label="log10")
        fig.suptitle(f"{args.scenario}: lowest reachable peak on the goal line {B:.3g} (mu_s {st.mu_s})", fontsize=10)
        fig.savefig(args.figure, dpi=120)
        print(f"  figure: {args.figure}")


if __name__ == "__main__":
    main()
