"""The same config, data and thread count give the same checkpoint bytes, whatever else the CPUs are doing.

Each training runs in a fresh interpreter (its own hash seed and allocations), one on quiet CPUs and one
while busy loops occupy every core, so the kernels' threads are descheduled and resumed at other moments.
A training whose sums depended on which thread finished first would give other bytes here.
"""

import hashlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

TRAIN = textwrap.dedent("""
    import sys
    sys.path[:0] = {paths!r}
    from test_nfm import synthetic_columns
    from paperfold.nfm.train import TrainConfig, train

    cfg = TrainConfig(hidden=(64, 64), epochs=6, final_epochs=6, batch_start=256, batch_max=1024, threads=2)
    model, _ = train(synthetic_columns(4000), cfg, meta={{"dataset_version": "nfm-synthetic"}})
    model.save(sys.argv[1])
""")


def _train(path: Path, hash_seed: str) -> str:
    here = Path(__file__).parent
    code = TRAIN.format(paths=[str(here), str(here.parent)])
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    env.pop("OMP_NUM_THREADS", None)  # the config's two threads, not the test run's one
    subprocess.run([sys.executable, "-c", code, str(path)], check=True, env=env, timeout=300)
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def busy_cpus():
    """A busy loop on every core for the duration of the test."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 2)]
    try:
        yield
    finally:
        for p in hogs:
            p.kill()
            p.wait()


@pytest.mark.slow  # two trainings in fresh interpreters, one under load: about 26 s (tests/nfm/test_nfm.py checks
#                   that two trainings in one process give the same weights)
def test_two_trainings_give_the_same_bytes_quiet_and_under_load(tmp_path, request):
    quiet = _train(tmp_path / "quiet.pt", "1")
    request.getfixturevalue("busy_cpus")
    loaded = _train(tmp_path / "loaded.pt", "2")
    assert loaded == quiet
