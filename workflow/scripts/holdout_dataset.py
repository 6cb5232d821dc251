import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.manifold.dataset import write_holdout

redirect(snakemake)
print(write_holdout(snakemake.output.holdout, dict(snakemake.params.sampling), dict(snakemake.params.simulation),
                    snakemake.params.every, progress=True))
