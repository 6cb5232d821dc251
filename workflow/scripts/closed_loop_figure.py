"""Open against closed loop for one scenario on the simulated robot and camera: the trials and the figure."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
import numpy as np
from _log import redirect

from paperfold.defaults import PENALTY_LS_BAR
from paperfold.figures.closed_loop import plot_closed_loop
from paperfold.online.mpc import OnlineManifold
from paperfold.online.trial import fold_trial
from paperfold.provenance import atomic_write_text, dumps, provenance_record, write_sidecar
from paperfold.referee.core import Perturbation, draw_perturbation
from paperfold.referee.planar.execute import load_trajectory

redirect(snakemake)
config = {"papers": dict(snakemake.params.papers), "planning": dict(snakemake.params.planning),
          "online": dict(snakemake.params.online)}
fr = dict(snakemake.params.friction)
poses, meta = load_trajectory(snakemake.input.trajectory)
sc = meta["scenario"]
paper = snakemake.wildcards.paper
name = f"{paper}_{snakemake.wildcards.crease}"
entry = config["papers"][paper]
# the network and its tabulation once, for the four trials
mf = OnlineManifold.load(snakemake.input.model, float(sc["lgb_m"]), float(sc.get("penalty_ls_bar", PENALTY_LS_BAR)),
                         snakemake.input.grid, float(config["planning"]["grid_spacing_bar"]))
seed = int(snakemake.params.seed)
draws = [("unperturbed", Perturbation.nominal(fr["mu_s"], fr["mu_k"]), 0),
         (f"seed {seed}", draw_perturbation(np.random.default_rng(seed), len(poses), fr["mu_s"], fr["mu_k"]), seed)]
trials = []
for what, pert, cam_seed in draws:
    for closed in (False, True):
        t = fold_trial(poses, meta, entry, mf, closed_loop=closed, perturbation=pert, config=config, seed=cam_seed)
        label = f"{'closed' if closed else 'open'} loop, {what}"
        print(f"{label}: {t['status']}, fold {1e3 * t['fold_length_m']:.2f} mm (target "
              f"{1e3 * t['target_fold_length_m']:.2f}), sliding {1e3 * t['sliding_m']:.2f} mm, "
              f"{t['cpu_seconds']:.1f} CPU-s" + ("" if t["completed"] else f"; not completed: {t['failure']}"))
        trials.append((label, t))
plot_closed_loop(trials, name, snakemake.output.figure,
                 note=f"simulated sheet and camera; {len(poses)} waypoints in {config['online']['mpc']['n_parts']} "
                      f"parts; mu_s = {fr['mu_s']}, mu_k = {fr['mu_k']}; seed {seed}: paperfold fold --seed {seed}")
record = provenance_record({"scenario": name, "seed": seed, "friction": fr, **config},
                           inputs=[snakemake.input.model, snakemake.input.grid, snakemake.input.trajectory,
                                   *([snakemake.input.camera] if "camera" in snakemake.input.keys() else [])],
                           code=("paperfold.online.trial", "paperfold.figures.closed_loop"), kind="closed-loop")
timings = {label: {"cpu_seconds": t["cpu_seconds"],
                   "replan_seconds": [s["replan_seconds"] for s in t["steps"] if s["replan_seconds"] is not None]}
           for label, t in trials}
for _, t in trials:  # the run-dependent figures live in the sidecar, not in the data
    t.pop("cpu_seconds")
    for s in t["steps"]:
        s.pop("replan_seconds")
atomic_write_text(snakemake.output.trials, dumps({"scenario": name,
                                                  "trials": dict(trials), "provenance": record}))
write_sidecar(snakemake.output.trials, record, timings=timings)
