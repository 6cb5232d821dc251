import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.model import NFM
from paperfold.planning.scenarios import PLAN_CODE, build_manifold_grid
from paperfold.provenance import file_sha256, provenance_record, write_sidecar

redirect(snakemake)
model = NFM.load(snakemake.input.model, code_version=snakemake.params.model_code)
grid = build_manifold_grid(model, snakemake.params.spacing, file_sha256(snakemake.input.model))
prov = provenance_record({"spacing": snakemake.params.spacing}, inputs=[snakemake.input.model], code=PLAN_CODE,
                         kind="grid")
grid.metadata.update(prov)
grid.save(snakemake.output.grid)
write_sidecar(snakemake.output.grid, prov)
print("tabulated the network on", grid.shape, "nodes over", grid.bounds)
