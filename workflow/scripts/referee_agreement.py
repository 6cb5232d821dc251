import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.agreement import agreement_markdown, write_agreement
from paperfold.provenance import config_digest, file_sha256

redirect(snakemake)
rows = []
for p in snakemake.input.shards:
    shard = json.loads(Path(p).read_text())
    if shard["provenance"].get("code_version") != snakemake.params.shard_code:
        raise SystemExit(f"{p}: made by code version {shard['provenance'].get('code_version')}, "
                         f"not {snakemake.params.shard_code}")
    rows += shard["rows"]
config = {"scenarios": list(snakemake.params.scenarios)}
prov = {"code_version": snakemake.params.code, "shard_code_version": snakemake.params.shard_code, "config": config,
        "config_digest": config_digest(config), "inputs": {str(p): file_sha256(p) for p in snakemake.input.shards}}
write_agreement(rows, snakemake.output.table, snakemake.output.csv, provenance=prov)
print(agreement_markdown(rows))
