# Helpers shared by the rules: the code versions (so that edits in src/paperfold rerun what they shape).
from pathlib import Path

from paperfold.provenance import code_version, script_code_version

#: the whole package's code version (for a rule whose code cannot be told apart; prefer stage_code)
CODE_VERSION = code_version()


def stage_code(script):
    """The code version of what the workflow script ``script`` runs: a hash of only the ``paperfold`` modules
    it imports, transitively (paperfold.provenance.module_closure). An edit of a figure module changes the
    figure rules' version and nothing upstream, so no shard or training job reruns."""
    return script_code_version(Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py")


def job_wildcards(wildcards):
    """A job's wildcards as a param. The output store keys a job by its script, params and inputs, not by its
    wildcards. A cached rule (``cache`` set to True) whose output depends on a wildcard must carry it in its
    params, or two of its jobs (A4_half, CB_half) would share one version."""
    return dict(wildcards.items())


def shard_ids():
    """Shard names of the config's sampling grid: shard_000, shard_001, ..."""
    return [f"shard_{i:03d}" for i in range(config["sampling"]["n_shards"])]


def shard_index(wildcards):
    return int(wildcards.shard.split("_")[1])


def penalty_levels():
    """The l_s penalty thresholds of the config's papers, labelled by the papers that use each."""
    levels = {}
    for name, p in config["papers"].items():
        levels.setdefault(float(p["penalty_ls_bar"]), []).append(name)  # filled in by paperfold.config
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
