# paperfold: neural force manifolds for robotic paper folding. See README.md and docs/design.md.
import os
from pathlib import Path

from snakemake.utils import min_version, validate

from paperfold.config import load_config
from paperfold.store import check_store, seal_store

min_version("9.0")


configfile: "config.yaml"


# one config model (src/paperfold/config.py): a bad key gets one message naming it; defaults are filled in here,
# so every rule's params carry every value that shapes its output. The schema below is generated from the model.
config.update(load_config(config).as_dict())
validate(config, "workflow/schemas/config.schema.yaml")


# the versioned-artifact store: Snakemake's between-workflow output cache, keyed by each job's provenance hash
# (its script, params with the stage's code version and config values, and its inputs' provenance). A local
# folder by default; point SNAKEMAKE_OUTPUT_CACHE at a shared one to share versions between clones and users.
os.environ.setdefault("SNAKEMAKE_OUTPUT_CACHE", str(Path(workflow.basedir) / "store"))


envvars:
    "SNAKEMAKE_OUTPUT_CACHE",


# a stored version is immutable: the cache files each output with mode 666, so every file in the store is made
# read-only when a run ends, and when one starts (a run killed with SIGKILL never reaches its end). The readers of
# the checkpoint, the dataset and the tabulation also check each file's hash against its sidecar (root can write).
# Hooks, not parse-time code: a dry run, --lint, --report or --unlock changes nothing in the store. A run killed
# with SIGKILL leaves its directory locks in .snakemake/locks: `snakemake --unlock` releases them (README.md).
onstart:
    if workflow.enable_cache:
        check_store(os.environ["SNAKEMAKE_OUTPUT_CACHE"])
        seal_store(os.environ["SNAKEMAKE_OUTPUT_CACHE"])


onsuccess:
    if workflow.enable_cache:
        seal_store(os.environ["SNAKEMAKE_OUTPUT_CACHE"])


onerror:
    if workflow.enable_cache:
        seal_store(os.environ["SNAKEMAKE_OUTPUT_CACHE"])


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/dataset.smk"
include: "workflow/rules/train.smk"
include: "workflow/rules/plan.smk"
include: "workflow/rules/baselines.smk"
include: "workflow/rules/verify.smk"
include: "workflow/rules/experiments.smk"
include: "workflow/rules/friction.smk"
include: "workflow/rules/referee3d.smk"
include: "workflow/rules/online.smk"


rule all:
    input:
        "results/calibration/lgb_curve.parquet",
        "results/figures/lgb_calibration.png",
        "results/dataset/nfm_dataset.parquet",
        "results/figures/dataset_coverage.png",
        "results/dataset/workspace.json",
        "results/figures/workspace.png",
        "results/model/nfm.pt",
        "results/model/accuracy.json",
        "results/figures/force_manifold.png",
        "results/figures/alpha_manifold.png",
        "results/figures/nfm_loss.png",
        expand("results/trajectories/{s}.csv", s=config["planning"]["scenarios"]),
        expand("results/figures/trajectories/{s}.png", s=config["planning"]["scenarios"]),
        "results/figures/trajectories_half_manifolds.png",
        "results/figures/trajectories_lgb_sweep.png",
        expand("results/trajectories/{s}_{m}.csv", s=config["planning"]["scenarios"], m=["intuitive", "sota"]),
        expand("results/trajectories/{s}_sheet.csv", s=config["planning"]["scenarios"]),
        "results/tables/sliding_prediction.md",
        "results/tables/sliding_prediction.csv",
        expand("results/figures/methods/{s}.png", s=config["planning"]["scenarios"]),
        "results/tables/offline_times.md",
        "results/tables/offline_times.csv",
        "results/tables/path_verification.md",
        "results/tables/path_verification.csv",
        "results/experiments/trials.parquet",
        "results/tables/fold_results.md",
        "results/tables/fold_results.csv",
        "results/tables/width_study.md",
        "results/tables/width_study.csv",
        "results/figures/fold_boxplots.png",
        expand("results/figures/executions/{s}.png", s=experiment_base_scenarios()),
        "results/tables/friction_sensitivity.md",
