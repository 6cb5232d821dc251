import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
import pyarrow as pa
import pyarrow.parquet as pq
from _log import redirect

from paperfold.experiments.friction import COLUMNS, sweep_scenario
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import atomic_path, config_digest, dumps, file_sha256

redirect(snakemake)
spec = Scenario(**dict(snakemake.params.spec))
ex = dict(snakemake.params.experiments)
clean = lambda d: {k: v for k, v in dict(d or {}).items() if v is not None}  # noqa: E731
methods = list(snakemake.params.methods)
rows = sweep_scenario(spec, methods, list(snakemake.params.sweep),
                      root=Path(snakemake.input[methods[0]]).parent if methods else "results/trajectories",
                      resolution=clean(ex.get("resolution")),
                      simulator=clean(ex.get("simulator")) | clean({"mu_pp": snakemake.params.mu_pp}),
                      jaw_depth_m=float(snakemake.params.jaw_depth_m), log=print)
config = {"scenario": vars(spec), "methods": methods, "friction_sweep": list(snakemake.params.sweep),
          "experiments": ex, "jaw_depth_m": snakemake.params.jaw_depth_m, "mu_pp": snakemake.params.mu_pp}
prov = {"code_version": snakemake.params.code, "config": config, "config_digest": config_digest(config),
        "inputs": {str(p): file_sha256(p) for p in snakemake.input}}
table = pa.Table.from_pylist(rows).select(list(COLUMNS)) if rows else pa.table({c: [] for c in COLUMNS})
table = table.replace_schema_metadata({"paperfold.provenance": dumps(prov)})
with atomic_path(snakemake.output.shard) as tmp:
    pq.write_table(table, tmp)
print(f"wrote {len(rows)} executions to {snakemake.output.shard}")
