import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import merge_trials

redirect(snakemake)
df = merge_trials(snakemake.input.shards, snakemake.output.trials,
                  {"code_version": snakemake.params.code, "merge_code_version": snakemake.params.merge_code},
                  code_version=snakemake.params.code)
print(f"{len(df)} trials from {len(snakemake.input.shards)} shards; status: {df['status'].value_counts().to_dict()}")
