# Helpers shared by the rules: the code version (so that edits in src/paperfold rerun what they shape).
from paperfold.provenance import code_version

CODE_VERSION = code_version()


def shard_ids():
    """Shard names of the config's sampling grid: shard_000, shard_001, ..."""
    return [f"shard_{i:03d}" for i in range(config["sampling"]["n_shards"])]


def shard_index(wildcards):
    return int(wildcards.shard.split("_")[1])


def penalty_levels():
    """The l_s penalty thresholds of the config's papers, labelled by the papers that use each."""
    levels = {}
    for name, p in config["papers"].items():
        levels.setdefault(float(p.get("penalty_ls_bar", 0.958)), []).append(name)
    return {", ".join(names): thr for thr, names in sorted(levels.items())}
