"""Grip paths that fold the cardboard without sliding: each family's candidates, their whole-sheet demand and the
simulated robot's sliding (docs/planning.md, "The sheet planner", cardboard).

The cardboard is 2.12 ``L_gb`` long: from the zero-horizontal-force lift curve onto the zero-moment manifold every
path needs ``D >= 1.3`` (``benchmarks/sheet_reach.py``). Off that manifold the grip's angle is a control. For each
family, from the flat grasp, the grip path is driven through the DER of the whole sheet on a table of friction 10
(:data:`paperfold.planning.liftoff.STICK_MU`, so that nothing slides; ``D`` = the table's ``|F_x| / F_n`` over every
load step, the largest curvature over the poses), and executed by the simulated robot
(:func:`paperfold.referee.planar.execute.execute`) at ``mu_s = mu_k = 0.12``, unperturbed: its sliding, status and fold
error. Every path ends at the same state above the half fold's crease line, ``(x, z) = (2.0, 0.8) L_gb`` with the
dataset's ``alpha`` there (``D`` = 0.004 on the manifold), except where it fails before.

- ``plank``: the grip on the circle of a rigid plank rotating about the sheet's far edge, at the plank's angle.
- ``peel``: the grip turned up first near ``x = 0`` while it rises, then forward to the goal state.
- ``back``: the grip moving back (``x < 0``) while it rises and turns, then forward to the goal state.
- ``stand-up``: up the lift curve to ``l_s = 0.93`` of the limit, then ``(z, alpha)`` along a line to the stand
  ``(0.9 l, 1.55 rad)`` and on to the goal's ``(z, alpha)``, the grip's ``x`` solved at every pose so that the
  horizontal force is zero (:func:`paperfold.planning.liftoff.build_standups`, the lift-off library's family).

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/cardboard_liftoff.py [--family stand-up]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LENGTH_M, WIDTH_M, LGB_M = 0.2794, 0.2159, 0.132
GOAL = (2.0, 0.8)


def der_path(poses):
    """``(D, kappa, failure)`` per pose of ``poses`` ``(n, 3)`` on the table of friction STICK_MU."""
    from paperfold.planning.liftoff import STICK_MU, _kappa
    from paperfold.rod.contact import Friction
    from paperfold.rod.sheet import SheetSpec
    from paperfold.rod.sheet_simulator import ExecutionError, SheetSimulator

    sim = SheetSimulator(SheetSpec(LENGTH_M, LGB_M), Friction(STICK_MU, STICK_MU))
    sim.keep_shapes = True
    D, K = [], []
    for p in poses:
        n0 = len(sim.records)
        sim.shapes = []
        try:
            sim.move_to(*p)
        except ExecutionError as e:
            return np.array(D), np.array(K), f"at pose {len(D)} ({type(e).__name__})"
        tf = np.array([r.table_force for r in sim.records[n0:]]).reshape(-1, 2)
        D.append(float(np.max(np.abs(tf[:, 0]) / np.maximum(tf[:, 1], 1e-300))) if len(tf) else 0.0)
        K.append(max((_kappa(q, sim.model.dl) for q in sim.shapes), default=0.0))
    return np.array(D), np.array(K), None


def robot(poses):
    from paperfold.referee.planar.execute import execute

    pm = np.array(poses, dtype=float)
    pm[:, :2] *= LGB_M
    ex = execute(pm, LENGTH_M, LENGTH_M, WIDTH_M, LGB_M, mu_s=0.12, mu_k=0.12)
    s = ex.summary()
    return s["status"], s["sliding_m"], s["fold_error_m"]


def line(a, b, n):
    t = np.linspace(0.0, 1.0, int(n) + 1)[1:, None]
    return np.asarray(a, float) + t * (np.asarray(b, float) - np.asarray(a, float))


def families(sm, lim, goal):
    """``{family: [(label, poses or None, precomputed (D, kappa) or None), ...]}``."""
    from paperfold.planning.liftoff import flip_up_poses

    l = lim.length_bar
    out = {"plank": [], "peel": [], "back": []}
    for r in (1.0, 0.97, 0.93):  # the circle's radius as a share of the sheet's length
        th = np.linspace(0.0, np.pi / 2, 31)[1:]
        out["plank"].append((f"radius {r:.2f} l", np.column_stack([l - r * l * np.cos(th), r * l * np.sin(th), th]),
                             None))
    for z1, a1 in ((0.3, 0.6), (0.6, 1.2), (1.0, 1.55)):
        p = np.vstack([line([0, 0, 0], [0.0, z1, a1], 20), line([0.0, z1, a1], goal, 40)])
        out["peel"].append((f"x = 0 to z {z1}, alpha {a1}", p, None))
    for xb, z1, a1 in ((-0.2, 0.3, 0.3), (-0.4, 0.6, 0.6), (-0.6, 1.0, 1.0)):
        p = np.vstack([line([0, 0, 0], [xb, z1, a1], 20), line([xb, z1, a1], goal, 40)])
        out["back"].append((f"back to x {xb}, z {z1}, alpha {a1}", p, None))
    return out, flip_up_poses


def main() -> None:
    from paperfold.config import load_config
    from paperfold.planning.liftoff import build_standups, flip_up_poses
    from paperfold.planning.scenarios import PlanningSettings, scenario
    from paperfold.planning.sheet import SheetManifold, liftoff_paper, sheet_limits

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--sheet-manifold", type=Path, default=ROOT / "results/dataset/sheet_manifold.npz")
    ap.add_argument("--family", action="append", choices=["plank", "peel", "back", "stand-up"], default=None)
    args = ap.parse_args()
    cfg = load_config(args.config).as_dict()
    st = PlanningSettings.from_dict(cfg["planning"])
    sc = scenario("CB", "half", cfg["papers"], st)
    sheet = cfg["planning"]["sheet"]
    lim, _ = sheet_limits(sc, cfg["papers"]["CB"], sheet, cfg["robot"]["jaw"])
    sm = SheetManifold.load(args.sheet_manifold)
    goal = np.array([*GOAL, float(sm.table(np.array([GOAL[0]]), np.array([GOAL[1]]))["alpha"][0])])
    want = args.family or ["plank", "peel", "back", "stand-up"]
    fam, _ = families(sm, lim, goal)
    print(f"cardboard: l = {lim.length_bar:.3f} L_gb, kappa_bar <= {lim.kappa_max_bar:.2f}; goal state (x, z, alpha) "
          f"= ({goal[0]:.2f}, {goal[1]:.2f}, {goal[2]:.3f}); demand on the table of friction 10, sliding at 0.12")
    for name in want:
        rows = []
        if name == "stand-up":
            t0 = time.process_time()
            su = build_standups(sm, lim, liftoff_paper(sc, cfg["papers"]["CB"]),
                                ls_from=float(sheet["standup_ls_fraction"]) * lim.ls_max_bar,
                                stand=(float(sheet["standup_height_fraction"]) * lim.length_bar,
                                       float(sheet["standup_alpha"])), entries=[goal])
            cpu = time.process_time() - t0
            up = flip_up_poses(sm.lift, su["ls_from"])
            poses = np.vstack([[0.0, 0.0, 0.0], up, su["poses"][0]])
            D, K, fail = der_path(poses)  # the whole path again, the lift curve's poses included
            n_up = 1 + len(up)
            print(f"  stand-up: solved in {cpu:.1f} CPU-s, its own peak D {np.max(su['demand'][0]):.4g} (the library's "
                  f"figure); on the lift curve before it (poses 1-{n_up - 1}) the DER's peak is "
                  f"{np.max(D[:n_up]):.4g} at pose {int(np.argmax(D[:n_up]))} (the discretised lift's first steps)")
            rows.append((f"stand ({su['stand'][0]:.2f}, {su['stand'][1]:.2f})", poses, D[n_up:], K, fail or su["failed"]))
        else:
            for label, poses, _ in fam[name]:
                D, K, fail = der_path(poses)
                rows.append((label, poses, D, K, fail))
        for label, poses, D, K, fail in rows:
            status, slide, ferr = robot(poses) if fail is None else ("-", np.nan, np.nan)
            jaw = np.min(poses[:, 1] + lim.jaw_depth_bar * np.sin(poses[:, 2])) * LGB_M
            print(f"  {name:8s} {label:38s} peak D {np.max(D) if len(D) else np.nan:8.4g}  kappa_bar "
                  f"{np.max(K) if len(K) else np.nan:5.2f}  jaw tip >= {1e3 * jaw:6.1f} mm  DER "
                  f"{'solved' if fail is None else 'failed ' + fail}; robot at 0.12: {status}, sliding "
                  f"{1e3 * slide:.3f} mm, fold error {1e3 * ferr:.3f} mm", flush=True)


if __name__ == "__main__":
    main()
