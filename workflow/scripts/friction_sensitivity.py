import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
import pandas as pd
import pyarrow.parquet as pq
from _log import redirect

from paperfold.experiments.friction import write_friction_report
from paperfold.figures.experiments import plot_friction_sensitivity
from paperfold.provenance import config_digest, file_sha256, write_sidecar

redirect(snakemake)
frames, code = [], set()
for p in snakemake.input.shards:
    t = pq.read_table(p)
    meta = json.loads((t.schema.metadata or {}).get(b"paperfold.provenance", b"{}"))
    if meta.get("code_version") != snakemake.params.shard_code:
        raise SystemExit(f"{p}: made by code version {meta.get('code_version')}, not {snakemake.params.shard_code}")
    frames.append(t.to_pandas())
df = pd.concat(frames, ignore_index=True)
config = {"scenarios": list(snakemake.params.scenarios), "friction_sweep": list(snakemake.params.sweep)}
prov = {"code_version": snakemake.params.code, "shard_code_version": snakemake.params.shard_code, "config": config,
        "config_digest": config_digest(config), "inputs": {str(p): file_sha256(p) for p in snakemake.input.shards}}
scenarios = list(snakemake.params.scenarios)
out = write_friction_report(df, snakemake.output.table, snakemake.output.csv, scenarios=scenarios, provenance=prov)
plot_friction_sensitivity(out, snakemake.output.figure, scenarios=scenarios)
write_sidecar(snakemake.output.figure, prov)
print(out.to_string())
