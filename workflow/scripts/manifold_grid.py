import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm import NFM
from paperfold.provenance import file_sha256
from paperfold.scenarios import build_manifold_grid

redirect(snakemake)
model = NFM.load(snakemake.input.model)
grid = build_manifold_grid(model, snakemake.params.spacing, file_sha256(snakemake.input.model))
grid.save(snakemake.output.grid)
print("tabulated the network on", grid.shape, "nodes over", grid.bounds)
