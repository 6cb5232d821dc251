"""The workflow as Snakemake reads it, in copies of its files in temporary folders: a dry run changes nothing (no
file mode in the store, no lock), and each job's params hold the config values of its own job only, so that an edit
of one paper's entry changes the params of that paper's jobs (and of the tables over every paper), no other's.

Each copy is parsed with this checkout's ``src/paperfold`` (PYTHONPATH) and a store of its own."""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from paperfold.config import SCENARIO_PATTERN

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"
pytestmark = pytest.mark.skipif(not SNAKEMAKE.exists(), reason="needs snakemake in the venv")

#: every rule's jobs: `all` and the targets outside it
TARGETS = ("all", "closed_loop_figures", "results/tables/referee_agreement.md", "results/tables/width_study_3d.md")

#: run in a subprocess per call: every job of TARGETS (all jobs, as if nothing existed) and its params, per
#: workflow copy given, through Snakemake's API (the DAG a dry run builds, with the params each job would get)
JOB_PARAMS = r"""
import json, sys
from pathlib import Path
from snakemake.api import SnakemakeApi
from snakemake.settings.types import ConfigSettings, DAGSettings, OutputSettings, ResourceSettings

targets, out = set(json.loads(sys.argv[1])), {}
for root in map(Path, sys.argv[2:]):
    with SnakemakeApi(OutputSettings()) as api:
        wf_api = api.workflow(resource_settings=ResourceSettings(cores=1), config_settings=ConfigSettings(),
                              snakefile=root / "Snakefile", workdir=root)
        wf_api.dag(dag_settings=DAGSettings(targets=targets))
        wf = wf_api._workflow
        wf._prepare_dag(forceall=True, ignore_incomplete=True, lock_warn_only=True)
        wf._build_dag()
        out[str(root)] = {f"{job.rule.name}:" + ",".join(f"{k}={v}" for k, v in job.wildcards.items()):
                          json.loads(json.dumps(dict(job.params.items()), default=str)) for job in wf.dag.jobs}
print(json.dumps(out))
"""


def copy_workflow(dest: Path) -> Path:
    """The files Snakemake reads (Snakefile, config.yaml, workflow/, profiles/) copied to ``dest``."""
    dest.mkdir(parents=True)
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(ROOT / name, dest / name)
    for name in ("workflow", "profiles"):
        shutil.copytree(ROOT / name, dest / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", ".snakemake"))
    return dest


def env_for(store: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1",
            "SNAKEMAKE_OUTPUT_CACHE": str(store)}


def test_a_dry_run_changes_no_mode_in_the_store_and_no_lock(tmp_path):
    repo = copy_workflow(tmp_path / "repo")
    store = tmp_path / "store"
    (store / "sub").mkdir(parents=True)
    files = [store / "0a1b_model.pt", store / "sub" / "0a1b_shard.parquet"]
    for f in files:
        f.write_text("stored")
        f.chmod(0o666)  # as Snakemake's cache files them
    lock = repo / ".snakemake" / "locks" / "0.output.lock"
    lock.parent.mkdir(parents=True)
    lock.write_text(str(repo / "results/model/nfm.pt"))  # a run's lock: nothing tells whether it is alive
    # the snakemake command (its console script's main), as a user's dry run
    main = "import sys; from snakemake.cli import main; sys.argv[0] = 'snakemake'; sys.exit(main())"
    r = subprocess.run([sys.executable, "-c", main, "-n", "-q", "all"], cwd=repo, env=env_for(store),
                       capture_output=True, text=True)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    modes = {f.name: oct(stat.S_IMODE(f.stat().st_mode)) for f in files}
    locks = {p.name: p.read_text() for p in lock.parent.iterdir()}
    assert (modes, locks) == ({f.name: "0o666" for f in files}, {lock.name: str(repo / "results/model/nfm.pt")})


def job_params(*roots: Path, store: Path) -> list[dict[str, dict]]:
    r = subprocess.run([sys.executable, "-c", JOB_PARAMS, json.dumps(TARGETS), *map(str, roots)], cwd=roots[0],
                       env=env_for(store), capture_output=True, text=True)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    return [out[str(root)] for root in roots]


#: the rules with one job over every paper: a paper's edit changes theirs (each reads every paper's entry)
OVER_EVERY_PAPER = {"lgb_figure", "evaluate_nfm", "offline_times", "sliding_prediction"}


def paper_of(job: str) -> str | None:
    """The paper a job's wildcards name (``paper``, or the paper of ``scenario``), else None."""
    wildcards = dict(w.split("=", 1) for w in job.split(":", 1)[1].split(",") if w)
    if "paper" in wildcards:
        return wildcards["paper"]
    if "scenario" in wildcards:
        return wildcards["scenario"].split("_", 1)[0]
    return None


def test_editing_one_paper_changes_the_params_of_its_jobs_only(tmp_path):
    base = copy_workflow(tmp_path / "base")
    edited = copy_workflow(tmp_path / "edited")
    cfg = yaml.safe_load((edited / "config.yaml").read_text())
    assert not [n for n in cfg["experiments"]["narrow"] if n["paper"] == "US"]  # no strip cut from US
    assert cfg["planning"]["lgb_sweep"]["paper"] != "US"
    cfg["papers"]["US"]["lgb"] = 0.061  # US Letter's L_gb measured again
    (edited / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    before, after = job_params(base, edited, store=tmp_path / "store")
    assert before.keys() == after.keys()  # the same jobs
    changed = sorted(job for job in before if before[job] != after[job])
    per_paper = [job for job in changed if job.split(":")[0] not in OVER_EVERY_PAPER]
    assert {paper_of(job) for job in per_paper} == {"US"}, changed
    assert {job.split(":")[0] for job in changed} - {job.split(":")[0] for job in per_paper} == OVER_EVERY_PAPER
    # US_0.20 and US_half: plan, two baselines, sheet plan, six methods' grid trials, execution figure, friction and
    # referee shards, closed-loop figure; the paper's lift-off library; and the four jobs over every paper
    assert len(per_paper) == 2 * (1 + 2 + 1 + 6 + 1 + 1 + 1 + 1) + 1, per_paper
    assert len(changed) == len(per_paper) + len(OVER_EVERY_PAPER)
    # every job of US whose own config values are the paper's entry is among them
    us_jobs = {job for job in before if paper_of(job) == "US"}
    assert us_jobs - set(changed) <= {job for job in us_jobs
                                      if job.split(":")[0] in ("verify_trajectory", "trajectory_figure",
                                                               "method_figure")}


def test_one_scenario_pattern_for_every_rule():
    """The global constraints (workflow/rules/common.smk) accept the scenarios the config model accepts."""
    text = (ROOT / "workflow/rules/common.smk").read_text()
    paper = re.search(r'^PAPER = r"(.*)"$', text, re.M).group(1)
    crease = re.search(r'^CREASE = r"(.*)"$', text, re.M).group(1)
    scenario = re.compile(f"{paper}_({crease})")
    names = ["A4_half", "A4_0.25", "US_.2", "CB_3", "A4n_half", "OR_0.30", "A4_half_sota", "A4_", "A4-x_half",
             "_half", "A4_0.2.5", "A4_quarter", "A4_1e-3", "a4_HALF"]
    assert [bool(scenario.fullmatch(n)) for n in names] == [bool(re.match(SCENARIO_PATTERN, n)) for n in names]
    rules = "\n".join(p.read_text() for p in sorted((ROOT / "workflow/rules").glob("*.smk")))
    assert rules.count("wildcard_constraints:") == 2  # the global one, and the baselines' narrower `method`
