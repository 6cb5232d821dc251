import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.grid import TrialSettings, get_method, run_trials, write_shard
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import config_digest

redirect(snakemake)
experiments = dict(snakemake.params.experiments)
spec = Scenario(**dict(snakemake.params.spec))
method = get_method(snakemake.wildcards.method)
shaping = {"experiments": {k: v for k, v in experiments.items() if k != "trials"}, "scenario": vars(spec),
           **dict(snakemake.params.method_config)}
digest = config_digest(shaping)
extra = {k: v for k, v in dict(snakemake.input).items() if k not in ("trajectory", "sidecar")}
rows = run_trials(spec, method.name, int(experiments["trials"]), TrialSettings.from_config(experiments),
                  trajectory=snakemake.input.trajectory, extra=extra,
                  config={**dict(snakemake.params.method_config), "experiments": experiments},
                  config_digest=digest, code_version=snakemake.params.code, log=print)
write_shard(rows, snakemake.output.shard, {"code_version": snakemake.params.code, "config": shaping,
                                           "config_digest": digest, "scenario": spec.name, "method": method.name})
print(f"wrote {len(rows)} trials to {snakemake.output.shard}")
