import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.grid import TrialSettings, write_shard
from paperfold.experiments.width3d import width_trials
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import config_digest

redirect(snakemake)
experiments = dict(snakemake.params.experiments)
spec = Scenario(**dict(snakemake.params.spec))
method = snakemake.wildcards.method
shaping = {"experiments": {k: v for k, v in experiments.items() if k != "trials"}, "scenario": vars(spec),
           "engine": "mujoco"}
digest = config_digest(shaping)
rows = width_trials(spec, [method], int(experiments["trials"]), TrialSettings.from_config(experiments),
                    root=Path(snakemake.input.trajectory).parent, config_digest=digest,
                    code_version=snakemake.params.code, log=print)
write_shard(rows, snakemake.output.shard, {"code_version": snakemake.params.code, "config": shaping,
                                           "config_digest": digest, "scenario": spec.name, "method": method,
                                           "engine": "mujoco"})
print(f"wrote {len(rows)} 3D trials to {snakemake.output.shard}")
