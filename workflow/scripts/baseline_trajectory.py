import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.baselines.run import record_baseline
from paperfold.planning.scenarios import PlanningSettings, scenario
from paperfold.trajectory import RobotFrame

redirect(snakemake)
settings = PlanningSettings.from_dict(dict(snakemake.params.planning))
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
sc = scenario(snakemake.wildcards.paper, snakemake.wildcards.crease, papers, settings)
config = {"papers": papers, "planning": dict(snakemake.params.planning), "robot": dict(snakemake.params.robot)}
summary = record_baseline(sc, snakemake.wildcards.method, snakemake.output.trajectory, mu_s=settings.mu_s,
                          frame=RobotFrame.from_dict(dict(snakemake.params.robot)), config=config)
print({k: summary.get(k) for k in ("status", "reason", "points", "cost", "max_lambda", "share_above_mu_s",
                                   "plan_seconds")})
