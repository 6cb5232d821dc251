import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.offline_times import measure_offline_times, write_offline_times
from paperfold.nfm.model import NFM
from paperfold.planning.liftoff import LiftoffLibrary
from paperfold.planning.scenarios import PlanningSettings
from paperfold.planning.sheet import SheetManifold
from paperfold.provenance import read_sidecar

redirect(snakemake)
planning = dict(snakemake.params.planning)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
libraries = {}
for path in snakemake.input.liftoff:  # the sheet planner's per-paper libraries (their CPU time: the sidecars')
    lib = LiftoffLibrary.load(path)
    libraries[lib.paper["name"]] = (lib, read_sidecar(path).get("cpu_seconds"))
sheet = {"manifold": SheetManifold.load(snakemake.input.sheet_manifold), "libraries": libraries,
         "config": dict(planning["sheet"]), "jaw": dict(snakemake.params.jaw)}
res = measure_offline_times(planning["scenarios"], papers, PlanningSettings.from_dict(planning),
                            model=NFM.load(snakemake.input.model), model_path=snakemake.input.model,
                            grid_path=snakemake.input.grid, threads=1, sheet=sheet)
write_offline_times(res, snakemake.output.table, snakemake.output.csv)
