import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.manifold.dataset import merge_shards

redirect(snakemake)
version = merge_shards(snakemake.input.shards, snakemake.output.dataset, snakemake.output.summary,
                       config={"sampling": dict(snakemake.params.sampling),
                               "simulation": dict(snakemake.params.simulation)})
print("dataset version", version)
