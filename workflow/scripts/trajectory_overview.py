import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures import plot_half_folds, plot_lgb_sweep
from paperfold.nfm import NFM
from paperfold.planning.manifold import GridManifold
from paperfold.provenance import file_sha256
from paperfold.scenarios import PlanningSettings, plan_lgb_sweep
from paperfold.trajectory import read_trajectory

redirect(snakemake)
model = NFM.load(snakemake.input.model)
grid = GridManifold.load(snakemake.input.grid)
plot_half_folds([read_trajectory(p) for p in snakemake.input.half], grid, model.workspace_outline(),
                snakemake.output.manifolds)
sweep = dict(snakemake.params.sweep)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
results, sc = plan_lgb_sweep(sweep["paper"], str(sweep["crease"]), sweep["lgb_m"], papers,
                             PlanningSettings.from_dict(dict(snakemake.params.planning)), model,
                             file_sha256(snakemake.input.model), grid)
plot_lgb_sweep(results, snakemake.output.lgb_sweep, sc.start, sc.goal)
