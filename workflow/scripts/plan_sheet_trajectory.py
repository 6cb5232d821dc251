import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.planning.liftoff import LiftoffLibrary
from paperfold.planning.scenarios import PlanningSettings, scenario
from paperfold.planning.sheet import SheetManifold, plan_sheet_scenario
from paperfold.trajectory import RobotFrame

redirect(snakemake)
planning = dict(snakemake.params.planning)
settings = PlanningSettings.from_dict(planning)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
robot = dict(snakemake.params.robot)
sc = scenario(snakemake.wildcards.paper, snakemake.wildcards.crease, papers, settings)
sm = SheetManifold.load(snakemake.input.manifold)
library = LiftoffLibrary.load(snakemake.input.library)
config = {"papers": papers, "planning": planning, "robot": robot}
_, summary = plan_sheet_scenario(sc, sm, settings, dict(planning["sheet"]), papers[sc.paper], dict(robot["jaw"]),
                                 out=snakemake.output.trajectory, frame=RobotFrame.from_dict(robot), config=config,
                                 inputs=(snakemake.input.manifold, snakemake.input.library), library=library)
print({k: summary[k] for k in ("points", "peak_demand", "peak_index", "margin", "max_kappa_bar", "min_jaw_tip_m",
                               "plan_seconds")})
