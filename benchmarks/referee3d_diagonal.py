"""The diagonal fold OR_0.30 on the 3D referee's true square (docs/referee3d.md, "The diagonal fold"): every
open-loop method's trajectory executed unperturbed on the planar engine (the tapered rod) and on the square gripped
at a corner (MujocoSettings(mesh="square")), sliding, fold, the two side corners' slides, spin, cost.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/referee3d_diagonal.py [--methods nfm_open,...] [--jaw-depth 0]
        [--set edge_m=0.01 --set corner_jaw_m=0.02 ...]
"""

import argparse
import dataclasses
import json
import math

from paperfold.config import paper
from paperfold.defaults import JAW_DEPTH_M, MU_S
from paperfold.experiments.grid import get_method
from paperfold.referee.core import InfeasibleTrajectory
from paperfold.referee.mujoco.engine import MujocoSettings, execute_mujoco
from paperfold.referee.planar.execute import execute, load_trajectory

KEYS = ("status", "sliding_m", "fold_length_m", "fold_left_m", "fold_right_m", "sliding_left_m", "sliding_right_m",
        "spin_error_deg", "cpu_seconds", "no_fold_reason")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="OR_0.30")
    ap.add_argument("--paper", default="OR")
    ap.add_argument("--methods", default="intuitive,sota,nfm_open,sheet_open")
    ap.add_argument("--root", default="results/trajectories")
    ap.add_argument("--mu", type=float, default=MU_S)
    ap.add_argument("--mu-pp", type=float, default=0.5)
    ap.add_argument("--jaw-depth", type=float, default=JAW_DEPTH_M, help="the jaw's depth in both engines [m] (0: the "
                    "jaw check refuses only a grip below the table)")
    ap.add_argument("--set", action="append", default=[], help="a MujocoSettings field: name=value")
    a = ap.parse_args()
    kw = {"mesh": "square", "edge_m": 0.01}
    types = {f.name: f.type for f in dataclasses.fields(MujocoSettings)}
    for item in a.set:
        k, v = item.split("=", 1)
        kw[k] = (v == "True") if types[k] in (bool, "bool") else (v if types[k] in (str, "str") else float(v))
    settings = MujocoSettings(**kw, mu_pp=a.mu_pp)
    p = paper(a.paper)
    for name in a.methods.split(","):
        path = get_method(name).trajectory_path(a.scenario, a.root)
        poses, meta = load_trajectory(path)
        lgb, c = float(meta["scenario"].get("lgb_m", p.lgb)), float(meta["scenario"]["C_m"])
        out = {"method": name, "settings": {k: v for k, v in dataclasses.asdict(settings).items() if k in kw}}
        try:
            pl = execute(poses, c, p.length, p.width, lgb, profile="diagonal", mu_s=a.mu, mu_k=a.mu,
                         simulator={"mu_pp": a.mu_pp}, jaw_depth_m=a.jaw_depth).summary()
            out["planar"] = {k: pl.get(k) for k in KEYS}
        except InfeasibleTrajectory as e:
            out["planar"] = {"status": "infeasible", "failure": str(e)}
        try:
            ex = execute_mujoco(poses, c, p.length, None, lgb, mu_s=a.mu, settings=settings,
                                jaw_depth_m=a.jaw_depth)
            out["mujoco"] = {k: ex.summary().get(k) for k in KEYS} | {"mesh": ex.mesh}
        except InfeasibleTrajectory as e:
            out["mujoco"] = {"status": "infeasible", "failure": str(e)}
        print(json.dumps(out, default=lambda x: None if isinstance(x, float) and math.isnan(x) else float(x)),
              flush=True)


if __name__ == "__main__":
    main()
