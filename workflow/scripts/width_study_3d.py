import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import merge_trials, read_trials, write_width_study_3d
from paperfold.figures.width3d import plot_width_study_3d
from paperfold.provenance import file_sha256

redirect(snakemake)
mujoco = merge_trials(snakemake.input.shards, snakemake.output.trials3d,
                      {"code_version": snakemake.params.shard_code, "merge_code_version": snakemake.params.code,
                       "engine": "mujoco"}, code_version=snakemake.params.shard_code)
planar = read_trials(snakemake.input.trials)
prov = {"code_version": snakemake.params.code, "shard_code_version": snakemake.params.shard_code,
        "inputs": {str(p): file_sha256(p) for p in [snakemake.input.trials, *snakemake.input.shards]}}
write_width_study_3d(planar, mujoco, snakemake.output.table, snakemake.output.csv, provenance=prov)
plot_width_study_3d(planar, mujoco, snakemake.output.figure)
print(Path(snakemake.output.table).read_text())
