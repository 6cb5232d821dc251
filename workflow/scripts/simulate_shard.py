import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.manifold.dataset import write_shard

redirect(snakemake)
summary = write_shard(snakemake.output.shard, snakemake.params.index, dict(snakemake.params.sampling),
                      dict(snakemake.params.simulation), progress=True)
print(summary)
