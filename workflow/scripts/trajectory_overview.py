import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.trajectories import plot_half_folds, plot_lgb_sweep
from paperfold.nfm.model import NFM
from paperfold.planning.scenarios import PlanningSettings, plan_lgb_sweep
from paperfold.planning.tabulation import GridManifold
from paperfold.provenance import file_sha256
from paperfold.trajectory import read_trajectory

redirect(snakemake)
model = NFM.load(snakemake.input.model)
grid = GridManifold.load(snakemake.input.grid)
plot_half_folds([read_trajectory(p) for p in snakemake.input.half], grid, model.workspace_outline(),
                snakemake.output.manifolds)
# the same real start for every L_gb of the sweep: not moved to each one's nearest valid cell (snap_start)
sweep = dict(snakemake.params.sweep)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
settings = replace(PlanningSettings.from_dict(dict(snakemake.params.planning)), snap_start=False)
results, sc = plan_lgb_sweep(sweep["paper"], str(sweep["crease"]), sweep["lgb_m"], papers, settings, model,
                             file_sha256(snakemake.input.model), grid)
plot_lgb_sweep(results, snakemake.output.lgb_sweep, sc.start, sc.goal)
