import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.model import NFM
from paperfold.planning.scenarios import PlanningSettings, load_manifold_grid, plan_scenario, scenario
from paperfold.trajectory import RobotFrame

redirect(snakemake)
settings = PlanningSettings.from_dict(dict(snakemake.params.planning))
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
sc = scenario(snakemake.wildcards.paper, snakemake.wildcards.crease, papers, settings)
model = NFM.load(snakemake.input.model, code_version=snakemake.params.model_code)
grid, sha = load_manifold_grid(model, snakemake.input.model, snakemake.input.grid, settings.grid_spacing_bar)
config = {"papers": papers, "planning": dict(snakemake.params.planning), "robot": dict(snakemake.params.robot)}
_, summary = plan_scenario(sc, model, sha, grid, settings, out=snakemake.output.trajectory,
                           frame=RobotFrame.from_dict(dict(snakemake.params.robot)), config=config,
                           inputs=(snakemake.input.model, snakemake.input.grid))
print({k: summary[k] for k in ("points", "cost", "max_lambda", "share_above_mu_s", "plan_seconds")})
