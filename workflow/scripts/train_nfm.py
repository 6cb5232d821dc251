import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.train import train_from_dataset

redirect(snakemake)
# the config's thread count, not the job's allotment (snakemake lowers it to --cores): the sums' order, and
# so the weights' bytes, follow the thread count, and a shared store files them under the config alone
train_from_dataset(snakemake.input.dataset, snakemake.output.model, snakemake.output.metrics,
                   dict(snakemake.params.training), workspace_path=snakemake.input.workspace)
