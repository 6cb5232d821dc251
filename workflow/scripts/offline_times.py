import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.offline_times import measure_offline_times, write_offline_times
from paperfold.nfm import NFM
from paperfold.planning.scenarios import PlanningSettings

redirect(snakemake)
planning = dict(snakemake.params.planning)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
res = measure_offline_times(planning["scenarios"], papers, PlanningSettings.from_dict(planning),
                            model=NFM.load(snakemake.input.model), model_path=snakemake.input.model,
                            grid_path=snakemake.input.grid, threads=1)
write_offline_times(res, snakemake.output.table, snakemake.output.csv)
