"""The package's layers, as written in pyproject.toml's import-linter contracts (docs/design.md section 3).

import-linter reads every import, at module level or inside a function, so a layer that points the wrong way
fails here before review does. The layering is also each stage's cache key (a stage's code version is its script's
import closure), so the stages below keep out of their closures what they do not run.
"""

import subprocess
import sys
from pathlib import Path

import pytest

from paperfold.provenance import module_closure

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "workflow/scripts"
LINT = Path(sys.executable).parent / "lint-imports"


@pytest.mark.skipif(not LINT.exists(), reason="needs import-linter in the venv (environment.lock)")
def test_the_import_contracts_hold():
    """Every contract of pyproject.toml is kept: the layers, the referees over their core, the two contact solvers
    over shared kernels, and no cycle between the modules or packages of any package."""
    r = subprocess.run([str(LINT), "--config", str(ROOT / "pyproject.toml"), "--no-cache"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    assert "BROKEN" not in r.stdout and "0 broken" in r.stdout, r.stdout[-3000:]


def _closure(script):
    return {f.relative_to(ROOT / "src/paperfold").as_posix() for f in module_closure(str(SCRIPTS / script))}


def test_training_does_not_rerun_for_the_planner():
    """The network's training runs no planning code: an edit of the path smoother retrains nothing."""
    train = _closure("train_nfm.py")
    assert "nfm/train.py" in train
    assert not {f for f in train if f.startswith("planning/")}, sorted(train)


def test_the_tabulation_does_not_rerun_for_the_referees():
    """The network's tabulation runs no contact solver and no referee: an edit of the friction solver re-tabulates
    nothing."""
    grid = _closure("manifold_grid.py")
    assert "planning/tabulation.py" in grid
    solvers = ("rod/contact.py", "rod/selfcontact.py", "rod/_contact_kernels.py")
    assert not {f for f in grid if f in solvers or f.startswith("referee/")}, sorted(grid)
