import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import merge_trials, read_trials, write_grid_sensitivity

redirect(snakemake)
nominal = read_trials(snakemake.input.trials)
nudged = merge_trials(snakemake.input.shards, snakemake.output.trials, {"code_version": snakemake.params.code})
out = write_grid_sensitivity(nominal, nudged, float(snakemake.params.rel), snakemake.output.table,
                             snakemake.output.csv, {"code_version": snakemake.params.code,
                                                    "sensitivity_rel": float(snakemake.params.rel)})
print(f"{int(out['status_changed'].sum())} of {len(out)} trials change their status")
