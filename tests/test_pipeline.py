"""The pipeline as a lab uses it, at CI size (tests/data/tiny.yaml), in copies of this repository in temporary
folders: versions in the output store, a rerun that does nothing, switching configs back and forth, a second
clone sharing the first one's store, stage-level code versions, byte-identical reruns, a kill -9 mid-shards,
lineage, and the faults that must give a clear message and leave nothing half-written.

Each copy runs the copy's own ``src/paperfold`` (PYTHONPATH), so editing a module there is what a user's edit is.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from _clone import clone

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SNAKEMAKE = BIN / "snakemake"
TINY = "tests/data/tiny.yaml"
TARGET = "results/trajectories/TT_0.25.csv"
#: a second scenario of the same rule: the store must keep the two apart (they differ only in wildcards)
OTHER = "results/trajectories/TT_0.2.csv"
#: the artifacts whose bytes must not depend on when, where or how often the pipeline ran
HASHED = ["results/dataset/shards/shard_000.parquet", "results/dataset/shards/shard_001.parquet",
          "results/dataset/nfm_dataset.parquet", "results/model/nfm.pt", "results/model/metrics.csv",
          "results/model/manifold_grid.npz", TARGET]

pytestmark = pytest.mark.skipif(not SNAKEMAKE.exists() or shutil.which("git") is None,
                                reason="needs snakemake in the venv and git")


def env_for(repo: Path, store: Path | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(repo / "src"), "OMP_NUM_THREADS": "1"}
    env["SNAKEMAKE_OUTPUT_CACHE"] = str(store or repo / "store")
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    return env


def snake(repo: Path, *args: str, store: Path | None = None, config: str = TINY, check: bool = True):
    cmd = [str(SNAKEMAKE), "-j2", *args, "--configfile", config]
    r = subprocess.run(cmd, cwd=repo, env=env_for(repo, store), capture_output=True, text=True)
    if check:
        assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return r


def cli(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paperfold.cli", *args], cwd=repo, env=env_for(repo),
                          capture_output=True, text=True)


def digests(repo: Path) -> dict[str, str]:
    from paperfold.provenance import file_sha256

    return {f: file_sha256(repo / f) for f in HASHED}


def planned_rules(dry_run_output: str) -> set[str]:
    """Rule names of the jobs a ``snakemake -n`` would run."""
    return {line.split("rule ", 1)[1].rstrip(":").strip() for line in dry_run_output.splitlines()
            if line.startswith(("rule ", "localrule "))}


@pytest.fixture(scope="module")
def repo_a(tmp_path_factory):
    """Clone A: the tiny pipeline run once to the trajectory, its versions in its own store."""
    repo = clone(tmp_path_factory.mktemp("clone_a"))
    t0 = time.perf_counter()
    snake(repo, TARGET, OTHER)
    repo.joinpath("run_seconds").write_text(f"{time.perf_counter() - t0:.1f}")
    return repo


def test_versions_live_in_the_store_and_a_rerun_does_nothing(repo_a):
    for f in HASHED:
        p = repo_a / f
        assert p.is_symlink() and Path(os.readlink(p)).parent == repo_a / "store", f
    r = snake(repo_a, TARGET, OTHER, "-n")
    assert "Nothing to be done" in r.stdout + r.stderr
    # two jobs of one rule are two versions, not one
    assert os.readlink(repo_a / TARGET) != os.readlink(repo_a / OTHER)
    goals = [json.loads((repo_a / t).with_suffix(".json").read_text())["scenario"]["C_m"] for t in (TARGET, OTHER)]
    assert goals == [0.25, 0.2]
    trajectories = json.loads(cli(repo_a, "versions", "--json").stdout)["kinds"]["trajectory"]
    assert len({v["version"] for v in trajectories}) == 2
    assert sorted(v["config_differences"]["scenario"] for v in trajectories) == ["TT_0.2", "TT_0.25"]


def test_every_job_runs_on_the_pinned_numeric_paths(repo_a):
    """The Snakefile pins NumPy's, Numba's, PyTorch's and OpenBLAS's numeric paths for every job where the
    environment leaves them unset (a value set there is kept), and each artifact records the values it was made
    with: the dataset, the network and the trajectory."""
    import pyarrow.parquet as pq
    import torch

    from paperfold.provenance import PINNED_NUMERIC_ENV

    want = {name: os.environ.get(name, value) for name, value in PINNED_NUMERIC_ENV.items()}
    if "NUMBA_CPU_NAME" in os.environ:  # a CPU name of the user's own keeps its own feature list
        want["NUMBA_CPU_FEATURES"] = os.environ.get("NUMBA_CPU_FEATURES")
    dataset = json.loads(pq.read_schema(repo_a / "results/dataset/nfm_dataset.parquet").metadata[
        b"paperfold.provenance"])
    model = torch.load(repo_a / "results/model/nfm.pt", map_location="cpu", weights_only=True)["meta"]
    trajectory = json.loads((repo_a / TARGET).with_suffix(".json").read_text())["provenance"]
    for record in (dataset, model, trajectory):
        assert record["numeric_env"] == want


def test_lineage_of_a_trajectory(repo_a, tmp_path):
    r = cli(repo_a, "lineage", TARGET, "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    kinds = [lk["kind"] for lk in res["links"]]
    assert kinds == ["trajectory", "manifold tabulation", "network", "dataset", "shard", "shard"]
    for lk in res["links"]:
        assert lk["ok"] and lk["version"].split("-")[0] in ("trajectory", "grid", "model", "dataset", "shard")
        assert lk["code_version"] and lk["config_digest"] and lk["created_utc"] and len(lk["sha256"]) == 64
    # the shards' code version is the sampling stage's, not the planner's
    assert res["links"][4]["code_version"] == res["links"][3]["code_version"] != res["links"][0]["code_version"]

    # a copy of the results with one changed link: the lineage says which, and exits 1
    broken = tmp_path / "broken"
    shutil.copytree(repo_a / "results", broken / "results", symlinks=False)
    assert cli(broken, "lineage", "results/trajectories/TT_0.25.csv").returncode == 0
    (broken / "results/dataset/shards/shard_001.parquet").unlink()
    r = cli(broken, "lineage", "results/trajectories/TT_0.25.csv", "--json")
    links = json.loads(r.stdout)["links"]
    assert r.returncode == 1 and links[-1]["problems"] == ["missing"] and all(lk["ok"] for lk in links[:-1])
    ds = broken / "results/dataset/nfm_dataset.parquet"
    ds.write_bytes(ds.read_bytes()[:-100] + b"\0" * 100)
    r = cli(broken, "lineage", "results/trajectories/TT_0.25.csv")
    assert r.returncode == 1, r.stdout
    assert "BROKEN" in r.stdout and "[BAD] dataset" in r.stdout and "is not the" in r.stdout

    # a trajectory whose network is no longer the one it was planned with (retrained or replaced)
    other = tmp_path / "other"
    shutil.copytree(repo_a / "results", other / "results", symlinks=False)
    model = other / "results/model/nfm.pt"
    model.write_bytes(model.read_bytes() + b"\0")
    r = cli(other, "lineage", "results/trajectories/TT_0.25.csv", "--json")
    bad = [lk for lk in json.loads(r.stdout)["links"] if not lk["ok"]]
    assert r.returncode == 1 and [lk["kind"] for lk in bad] == ["network"]
    assert any("its child was made from" in p for p in bad[0]["problems"])


@pytest.mark.slow  # two more pipeline runs (a second network, then back): about a minute on 2 idle cores
def test_switching_configs_keeps_both_versions(repo_a, tmp_path):
    """Another config's model coexists with the first; switching back recomputes nothing."""
    first = {f: os.readlink(repo_a / f) for f in HASHED}
    other = repo_a / "tests/data/tiny_other.yaml"
    other.write_text(Path(repo_a / TINY).read_text().replace("epochs: 12", "epochs: 10"))
    r = snake(repo_a, TARGET, config=str(other))
    assert {"train_nfm", "manifold_grid", "plan_trajectory"} <= planned_rules(r.stdout + r.stderr)
    assert "simulate_shard" not in planned_rules(r.stdout + r.stderr)  # the same shards: already in the store
    assert os.readlink(repo_a / "results/model/nfm.pt") != first["results/model/nfm.pt"]
    res = json.loads(cli(repo_a, "versions", "--json").stdout)
    nets = res["kinds"]["network"]
    assert len(nets) == 2 and sorted(v["config_differences"]["training.epochs"] for v in nets) == [10, 12]
    assert sum(v["in_use"] for v in nets) == 1

    t0 = time.perf_counter()
    r = snake(repo_a, TARGET)  # back to the first config
    back = time.perf_counter() - t0
    out = r.stdout + r.stderr
    assert {f: os.readlink(repo_a / f) for f in HASHED} == first
    made = [line for line in out.splitlines() if "Moving output file" in line or "reason:" in line]
    assert "from cache" in out and not any("Moving" in line for line in made), made  # fetched, none made
    print(f"switch back: {back:.1f} s")


def test_second_clone_shares_the_first_ones_store(repo_a, tmp_path):
    """Another user's clone, pointed at clone A's store: same bytes, nothing computed."""
    b = clone(tmp_path / "clone_b")
    venv = BIN.parent  # this venv stands for the clone's own (-o: do not reinstall into it)
    t0 = time.perf_counter()
    make = ["make", "run", f"VENV={venv}", f"TARGET={TARGET}", f"CONFIG={TINY}", "-o", f"{venv}/.installed"]
    r = subprocess.run(make, cwd=b, env=env_for(b, repo_a / "store"), capture_output=True, text=True)
    took = time.perf_counter() - t0
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert "Moving output file" not in r.stdout + r.stderr and "from cache" in r.stdout + r.stderr
    assert digests(b) == digests(repo_a)
    # nothing computed is what is asserted; the time is printed, not asserted (docs/benchmarks.md has the figure)
    print(f"second clone: {took:.1f} s (first run: {(repo_a / 'run_seconds').read_text()} s)")


@pytest.mark.slow  # two dry runs of the tiny pipeline after edits: about 30 s (tests/test_versions.py checks the
#                   stages' module closures that decide it)
def test_editing_a_figure_module_reruns_no_upstream_stage(repo_a):
    fig = repo_a / "src/paperfold/figures/trajectories.py"
    text = fig.read_text()
    targets = (TARGET, "results/figures/trajectories/TT_0.25.png")
    try:
        fig.write_text(text + "\n# an edit of a figure module\n")
        rules = planned_rules(snake(repo_a, *targets, "-n").stdout)
        assert rules == {"trajectory_figure"}, rules
    finally:
        fig.write_text(text)
    # the same dry run after an edit of the sampling code reruns the shards: the test can tell them apart
    sampling = repo_a / "src/paperfold/manifold/sampling.py"
    text = sampling.read_text()
    try:
        sampling.write_text(text + "\n# an edit of the sampling code\n")
        rules = planned_rules(snake(repo_a, TARGET, "-n").stdout)
        assert {"simulate_shard", "merge_dataset", "train_nfm", "plan_trajectory"} <= rules, rules
    finally:
        sampling.write_text(text)


@pytest.mark.slow  # a third pipeline from scratch: about a minute on 2 idle cores
def test_same_bytes_from_scratch_and_after_kill_9_mid_shards(repo_a, tmp_path):
    """A fresh clone with its own empty store: killed (SIGKILL, the whole process group) while the shards run,
    unlocked (snakemake --unlock), the same command again completes, and every hashed artifact has clone A's bytes."""
    c = clone(tmp_path / "clone_c", kernels_from=repo_a)
    cmd = [str(SNAKEMAKE), "-j2", TARGET, "--configfile", TINY]
    p = subprocess.Popen(cmd, cwd=c, env=env_for(c), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    logs = c / "results/logs/simulate"
    deadline = time.time() + 120
    while time.time() < deadline and not (logs.is_dir() and any(logs.iterdir())):
        time.sleep(0.2)
    time.sleep(1.0)  # in the middle of the shard jobs
    assert p.poll() is None, "the run ended before it could be killed"
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    assert not (c / "results/dataset/nfm_dataset.parquet").exists()
    snake(c, "--unlock")  # the killed run's locks: the workflow removes none by itself
    snake(c, TARGET)
    assert digests(c) == digests(repo_a)


def test_faults_give_a_message_and_leave_nothing(repo_a, tmp_path):
    # a read-only store: refused before any job runs
    ro = tmp_path / "ro_store"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        d = clone(tmp_path / "clone_ro")
        r = snake(d, TARGET, store=ro, check=False)
        assert r.returncode != 0 and "read-only" in r.stdout + r.stderr
        assert not (d / "results").exists() and not list(ro.iterdir())
    finally:
        ro.chmod(0o755)


def test_nonexistent_profile_or_config_is_named(repo_a):
    r = subprocess.run(["make", "-s", "run", "CONFIG=profiles/nope.yaml"], cwd=repo_a, capture_output=True,
                       text=True, env=env_for(repo_a))
    assert r.returncode != 0 and "profiles/nope.yaml" in r.stderr and "paper.yaml" in r.stderr, r.stderr
    r = subprocess.run(["make", "-s", "run", "PROFILE=nope"], cwd=repo_a, capture_output=True, text=True,
                       env=env_for(repo_a))
    assert r.returncode != 0 and "nope" in r.stderr and "slurm" in r.stderr, r.stderr
