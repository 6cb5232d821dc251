# paperfold: neural force manifolds for robotic paper folding. See README.md and docs/design.md.
import os
from pathlib import Path

from snakemake.utils import min_version, validate

from paperfold.config import load_config
from paperfold.provenance import PINNED_NUMERIC_ENV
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


# the numeric paths every job takes (docs/provenance.md#pinned-numeric-paths): NumPy's SIMD dispatch, Numba's target
# CPU, PyTorch's kernels (ATen, oneDNN, MKL) and OpenBLAS on their AVX2 paths, so that one config gives the same
# bytes on any x86-64 machine with AVX2. Set here, when the workflow is read and before any job starts, where the
# environment leaves them unset (a value a user exports is kept, and a NUMBA_CPU_NAME of the user's own comes without
# the Haswell feature list); PAPERFOLD_PIN_NUMERIC=0 sets none of them. Each artifact's provenance records the values
# its job ran with (`numeric_env`).
PIN_NUMERIC = os.environ.get("PAPERFOLD_PIN_NUMERIC", "1") != "0"
if PIN_NUMERIC:
    _own_numba_cpu = "NUMBA_CPU_NAME" in os.environ
    for _name, _value in PINNED_NUMERIC_ENV.items():
        if not (_name == "NUMBA_CPU_FEATURES" and _own_numba_cpu):
            os.environ.setdefault(_name, _value)


# passed on to the jobs of cluster executors (workflow/profiles/slurm)
envvars:
    "SNAKEMAKE_OUTPUT_CACHE",
    *(name for name in PINNED_NUMERIC_ENV if PIN_NUMERIC and name in os.environ),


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


# the jobs that take seconds (merges, tables, figures, small JSON steps) run in the main process, not as
# cluster jobs (workflow/profiles/slurm)
localrules:
    all,
    lgb_figure,
    merge_dataset,
    dataset_coverage,
    workspace,
    evaluate_nfm,
    nfm_figures,
    trajectory_figure,
    trajectory_overview,
    plan_sheet_trajectory,
    method_figure,
    path_verification,
    merge_trials,
    fold_results,
    width_study,
    fold_boxplots,
    friction_sensitivity,
    referee_agreement,
    width_study_3d,
    experiments,
    closed_loop_figures,


rule all:
    default_target: True
    input:
        final_outputs(),
