import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.train import train_from_dataset

redirect(snakemake)
train_from_dataset(snakemake.input.dataset, snakemake.output.model, snakemake.output.metrics,
                   dict(snakemake.params.training), threads=snakemake.threads,
                   workspace_path=snakemake.input.workspace)
