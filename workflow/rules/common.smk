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


def scenario_names():
    """The scenarios of the config (planning.scenarios): {paper}_{crease}."""
    return list(config["planning"]["scenarios"])


def half_fold_scenarios():
    """The config's half-fold scenarios (crease `half`), in the config's order."""
    return [s for s in scenario_names() if s.split("_", 1)[1] == "half"]


def verification_reports():
    """One physics re-check per trajectory: every scenario, the planner and both baselines."""
    return [f"results/verification/{s}{m}.json" for s in scenario_names() for m in ("", "_intuitive", "_sota")]
