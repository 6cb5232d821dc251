import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures import plot_half_folds, plot_lgb_sweep
from paperfold.nfm import NFM
from paperfold.planning.manifold import GridManifold
from paperfold.provenance import file_sha256
from paperfold.scenarios import PlanningSettings, ScenarioError, plan_scenario, scenario
from paperfold.trajectory import read_trajectory

redirect(snakemake)
model = NFM.load(snakemake.input.model)
grid = GridManifold.load(snakemake.input.grid)
ws = model.workspace_outline()
plot_half_folds([read_trajectory(p) for p in snakemake.input.half], grid, ws, snakemake.output.manifolds)

# several L_gb between the same real start and goal (paper Fig. 5(d)): a 0.297 m sheet, C = 0.25 m
# the same real start for every L_gb: not moved to each network cell's nearest valid one (planning.snap_start)
settings = replace(PlanningSettings.from_dict(dict(snakemake.params.planning)), snap_start=False)
sha = file_sha256(snakemake.input.model)
results = []
for lgb in (0.03, 0.04, 0.048, 0.06, 0.075):
    sc = scenario(None, "0.25", {}, settings, lgb=lgb, length=0.297)
    try:
        traj, _ = plan_scenario(sc, model, sha, grid, settings)
        results.append((lgb, traj, None))
    except ScenarioError as e:
        print("no plan:", e)
        results.append((lgb, None, str(e)))
plot_lgb_sweep(results, snakemake.output.lgb_sweep, sc.start, sc.goal)
