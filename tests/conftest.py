import sys
from pathlib import Path

# the tests' own independent reference solutions (tests/elastica.py)
sys.path.insert(0, str(Path(__file__).parent))

import pytest  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def _cache_folder_of_the_run(tmp_path_factory):
    """`paperfold plan` keeps the tables it makes in $XDG_CACHE_HOME/paperfold: the run's own folder, not the home's."""
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg_cache")))
    yield
    mp.undo()
