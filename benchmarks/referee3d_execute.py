"""Execute one trajectory file on the 3D referee (and the planar engine) under chosen MuJoCo settings, and print
both engines' figures: the measurements of docs/referee3d.md.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/referee3d_execute.py TRAJECTORY.csv --paper A4 \
        [--set timestep=0.00125 --set selfcollide=False ...] [--mu-right 0.2] [--mu-pp 0.5]
"""

import argparse
import dataclasses
import json

from paperfold.config import paper
from paperfold.defaults import MU_S
from paperfold.referee.mujoco.engine import MujocoSettings, execute_mujoco
from paperfold.referee.planar.execute import execute, load_trajectory


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("trajectory")
    ap.add_argument("--paper", default="A4")
    ap.add_argument("--mu", type=float, default=MU_S)
    ap.add_argument("--mu-right", type=float, default=None)
    ap.add_argument("--mu-pp", type=float, default=0.5, help="the layers' friction in both engines (negative: none)")
    ap.add_argument("--set", action="append", default=[], help="a MujocoSettings field: name=value")
    ap.add_argument("--no-planar", action="store_true")
    a = ap.parse_args()
    kw = {}
    types = {f.name: f.type for f in dataclasses.fields(MujocoSettings)}
    for item in a.set:
        k, v = item.split("=", 1)
        kw[k] = (v == "True") if types[k] in (bool, "bool") else (v if types[k] in (str, "str") else float(v))
    mu_pp = None if a.mu_pp < 0 else a.mu_pp
    settings = MujocoSettings(**({"selfcollide": mu_pp is not None, "mu_pp": mu_pp or 0.0} | kw))
    poses, meta = load_trajectory(a.trajectory)
    p = paper(a.paper)
    sc = meta["scenario"]
    lgb, c = float(sc.get("lgb_m", p.lgb)), float(sc["C_m"])
    out = {"settings": dataclasses.asdict(settings), "mu": a.mu, "mu_right": a.mu_right, "mu_pp": mu_pp}
    if not a.no_planar:
        out["planar"] = {k: v for k, v in execute(poses, c, p.length, p.width, lgb, mu_s=a.mu, mu_k=a.mu,
                                                          simulator={} if mu_pp is None else {"mu_pp": mu_pp}).summary().items()
                         if k in ("status", "sliding_m", "fold_length_m", "cpu_seconds")}
    ex = execute_mujoco(poses, c, p.length, None if settings.mesh == "ribbon" else settings.across * settings.edge_m,
                        lgb, mu_s=a.mu, mu_right=a.mu_right, settings=settings)
    out["mujoco"] = {k: v for k, v in ex.summary().items() if k != "mesh"} | {"mesh": ex.mesh}
    print(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
