import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.agreement import AGREEMENT_COLUMNS, agreement_rows
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import atomic_path, config_digest, dumps, file_sha256

redirect(snakemake)
spec = Scenario(**dict(snakemake.params.spec))
methods = list(snakemake.params.methods)
rows = agreement_rows(spec, methods, root=Path(snakemake.input[methods[0]]).parent, mu=float(snakemake.params.mu),
                      jaw_depth_m=float(snakemake.params.jaw_depth_m), mu_pp=snakemake.params.mu_pp, log=print)
config = {"scenario": vars(spec), "methods": methods, "mu": snakemake.params.mu,
          "jaw_depth_m": snakemake.params.jaw_depth_m, "mu_pp": snakemake.params.mu_pp}
prov = {"code_version": snakemake.params.code, "config": config, "config_digest": config_digest(config),
        "inputs": {str(p): file_sha256(p) for p in snakemake.input}}
with atomic_path(snakemake.output.shard) as tmp:
    Path(tmp).write_text(dumps({"provenance": prov, "columns": list(AGREEMENT_COLUMNS), "rows": rows}))
print(f"wrote {len(rows)} cells to {snakemake.output.shard}")
