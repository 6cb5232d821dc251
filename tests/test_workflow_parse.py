"""The workflow as Snakemake reads it, in copies of its files in temporary folders: a dry run changes nothing (no
file mode in the store, no lock), and one set of wildcard patterns serves every rule.

Each copy is parsed with this checkout's ``src/paperfold`` (PYTHONPATH) and a store of its own."""

from __future__ import annotations

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from paperfold.config import SCENARIO_PATTERN

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"
pytestmark = pytest.mark.skipif(not SNAKEMAKE.exists(), reason="needs snakemake in the venv")

#: Python run before Snakemake in the subprocesses below: each workflow script's code version
#: (paperfold.provenance.module_closure) parses every module of its closure again; one parse per source text
#: gives the same versions in a third of the time
SPEEDUP = """
import functools
import paperfold.provenance as _prov
_prov._imported_modules = functools.cache(_prov._imported_modules)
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
    main = SPEEDUP + "import sys; from snakemake.cli import main; sys.argv[0] = 'snakemake'; sys.exit(main())"
    r = subprocess.run([sys.executable, "-c", main, "-n", "-q", "all"], cwd=repo, env=env_for(store),
                       capture_output=True, text=True)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    modes = {f.name: oct(stat.S_IMODE(f.stat().st_mode)) for f in files}
    locks = {p.name: p.read_text() for p in lock.parent.iterdir()}
    assert (modes, locks) == ({f.name: "0o666" for f in files}, {lock.name: str(repo / "results/model/nfm.pt")})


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
