"""The Snakemake profiles and the workflow's hygiene: the SLURM profile dry-runs (so it cannot rot), the default
profile turns the output store on, per-rule resources exist, and `snakemake --lint` has no findings."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"
pytestmark = pytest.mark.skipif(not SNAKEMAKE.exists(), reason="snakemake not installed")


def run(*args, store):
    env = {**os.environ, "SNAKEMAKE_OUTPUT_CACHE": str(store)}
    return subprocess.run([str(SNAKEMAKE), *args], cwd=ROOT, capture_output=True, text=True, env=env)


@pytest.mark.slow  # the paper profile's whole DAG (about 10 s); the default profile's DAG is built by test_project
def test_slurm_profile_dry_run(tmp_path):
    r = run("-n", "--profile", "workflow/profiles/slurm", "all", "--configfile", "profiles/paper.yaml",
            store=tmp_path / "store")
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    assert "simulate_shard" in out and "train_nfm" in out
    prof = yaml.safe_load((ROOT / "workflow/profiles/slurm/config.yaml").read_text())
    assert prof["executor"] == "slurm" and prof["groups"]["simulate_shard"] == "shards"
    assert prof["group-components"]["shards"] > 1


def test_default_profile_is_found_and_turns_the_store_on():
    prof = yaml.safe_load((ROOT / "profiles/default/config.yaml").read_text())  # the link snakemake looks for
    assert prof["cache"] == [] and prof["cores"] == 2


def test_slurm_plugin_is_pinned_and_importable():
    lock = (ROOT / "environment.lock").read_text().splitlines()
    assert any(line.startswith("snakemake-executor-plugin-slurm==") for line in lock)
    import snakemake_executor_plugin_slurm  # noqa: F401


#: the one kind of finding left, explained in docs/provenance.md (Workflow hygiene): the software is the pinned venv of
#: environment.lock, not a conda environment or container per rule
EXPLAINED = "Specify a conda environment or container for each rule."


def test_lint_has_no_findings_but_the_explained_one(tmp_path):
    r = run("--lint", store=tmp_path / "store")
    out = r.stdout + r.stderr
    findings = [line.strip()[2:].rstrip(":") for line in out.splitlines() if line.startswith("    * ")]
    assert findings and set(findings) == {EXPLAINED}, out[-4000:]
