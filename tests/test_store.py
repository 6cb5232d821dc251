"""A stored version is immutable: the store's files are sealed read-only, and the readers of the checkpoint, the
dataset and the tabulation check each file's bytes against the hash its sidecar recorded (root can write a
read-only file). Laid out as the pipeline leaves it: ``results/`` links into the store, sidecar beside artifact."""

import os
import stat
from pathlib import Path

import numpy as np
import pytest
from _cli import run_cli, tiny_checkpoint

from paperfold.provenance import ArtifactError, file_sha256, verify_artifact, write_sidecar
from paperfold.store import check_store, seal_store


def stored(results: Path, store: Path, key: str, name: str, make) -> Path:
    """``make(path)`` an artifact and its sidecar in ``store`` under ``key``, linked from ``results`` as
    Snakemake's cache links them (``<key>_<output>``)."""
    art, side = store / f"{key}_{name}{Path(name).suffix}", store / f"{key}_prov.json"
    made = make(store / f".tmp{Path(name).suffix}")
    os.replace(made, art)
    write_sidecar(art, {"version": f"test-{key}"})
    os.replace(art.with_suffix(".prov.json"), side)
    for src, dst in ((art, results / name), (side, (results / name).with_suffix(".prov.json"))):
        os.chmod(src, 0o666)  # as the cache files them
        dst.symlink_to(src)
    return results / name


def append_a_byte(path: Path) -> None:
    """Change a stored file in place (as root may, or its owner after a chmod)."""
    real = Path(os.path.realpath(path))
    mode = real.stat().st_mode
    real.chmod(mode | stat.S_IWUSR)
    with open(real, "ab") as f:
        f.write(b"\0")
    real.chmod(mode)


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    root = tmp_path_factory.mktemp("store_layout")
    store, results = root / "store", root / "results"
    store.mkdir()
    results.mkdir()
    model = stored(results, store, "aaaa", "nfm.pt", tiny_checkpoint)
    return {"store": store, "results": results, "model": model}


def test_a_sealed_store_has_no_write_bit_and_still_takes_versions(layout):
    store = layout["store"]
    (store / "sub").mkdir(exist_ok=True)
    (store / "sub" / "part.bin").write_bytes(b"x")
    assert seal_store(store)  # the cache's mode-666 files
    files = [p for p in store.rglob("*") if p.is_file()]
    assert files and all(p.stat().st_mode & 0o222 == 0 for p in files), [oct(p.stat().st_mode) for p in files]
    assert seal_store(store) == []  # nothing left to seal
    assert check_store(store) == store  # folders stay writable: new versions can be filed, old ones deleted
    new = store / "bbbb_new.bin"
    new.write_bytes(b"y")
    new.unlink()


def test_readers_check_the_bytes_against_the_sidecar(tmp_path):
    f = tmp_path / "a.npz"
    f.write_bytes(b"abc")
    assert verify_artifact(f) is None  # no sidecar: nothing to check against, not refused
    write_sidecar(f, {})
    assert verify_artifact(f) == file_sha256(f)
    f.write_bytes(b"abcd")
    with pytest.raises(ArtifactError, match=r"a\.npz: content hash .* is not the .* its sidecar"):
        verify_artifact(f)
    f.with_suffix(".prov.json").write_text("{not json")
    with pytest.raises(ArtifactError, match="records no content hash"):
        verify_artifact(f)


def test_a_changed_dataset_and_tabulation_are_refused(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from paperfold.manifold.dataset import read_dataset
    from paperfold.planning.scenarios import load_manifold_grid

    ds = tmp_path / "nfm_dataset.parquet"
    pq.write_table(pa.table({"x_bar": np.arange(3.0)}), ds)
    write_sidecar(ds, {})
    assert read_dataset(ds)[0]["x_bar"].tolist() == [0.0, 1.0, 2.0]
    append_a_byte(ds)
    with pytest.raises(ArtifactError, match="nfm_dataset.parquet"):
        read_dataset(ds)

    from paperfold.nfm.model import NFM

    model_file = tiny_checkpoint(tmp_path / "nfm.pt")
    model = NFM.load(model_file)
    grid_path = tmp_path / "manifold_grid.npz"
    load_manifold_grid(model, model_file, grid_path, spacing=0.1, cache=True)
    assert verify_artifact(grid_path)  # saved with its sidecar
    load_manifold_grid(model, model_file, grid_path, spacing=0.1)  # read back, checked
    append_a_byte(grid_path)
    with pytest.raises(ArtifactError, match="manifold_grid.npz"):
        load_manifold_grid(model, model_file, grid_path, spacing=0.1)


def test_a_checkpoint_changed_in_the_store_is_refused_by_plan_and_query(layout):
    model = layout["model"]
    seal_store(layout["store"])
    ok = run_cli("query", "--model", str(model), "--x-bar", "1.0", "--z-bar", "0.5", "--json")
    assert ok.returncode == 0, ok.stderr  # sealed and intact: read and checked
    append_a_byte(model)
    real = os.path.realpath(model)
    for args in (("query", "--model", str(model), "--x-bar", "1.0", "--z-bar", "0.5"),
                 ("plan", "--paper", "A4", "--model", str(model))):
        r = run_cli(*args)
        assert r.returncode == 2, (args, r.returncode, r.stderr)
        assert str(model) in r.stderr and real in r.stderr and "content hash" in r.stderr, r.stderr
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.slow  # the tiny pipeline once, then two switches of the training seed: about 90 CPU-s
def test_switching_the_training_seed_and_back_plans_no_job(tmp_path):
    """After the main job's downstream is made, another training seed's main job, then the first seed's again
    (restored from the store: new links, new mtimes), a dry run of the downstream plans no job. The tabulation is
    made finer than tiny.yaml's so that it is above Snakemake's default checksum limit of 1 MB, as the default
    config's (14 MB) is; a plan of another scenario is made from it."""
    import subprocess
    import sys

    from _clone import clone

    repo = clone(tmp_path / "repo")
    snakemake = Path(sys.executable).parent / "snakemake"
    env = {**os.environ, "PYTHONPATH": str(repo / "src"), "OMP_NUM_THREADS": "1",
           "SNAKEMAKE_OUTPUT_CACHE": str(repo / "store"), "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    main = "results/trajectories/TT_0.25.csv"
    downstream = [main, "results/trajectories/TT_0.2.csv", "results/model/accuracy.json",
                  "results/experiments/shards/TT_0.25/nfm_open.parquet"]

    def snake(seed, *targets, dry=False):
        cmd = [str(snakemake), "-j1", *(["-n"] if dry else []), "--configfile", "tests/data/tiny.yaml", "--config",
               "planning={grid_spacing_bar: 0.025}", f"training={{seed: {seed}}}", "--", *targets]
        r = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True)
        assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
        return r.stdout + r.stderr

    snake(0, *downstream)
    assert (repo / "results/model/manifold_grid.npz").stat().st_size > 1_000_000
    first = os.readlink(repo / main)
    snake(1, main)
    assert os.readlink(repo / main) != first
    out = snake(0, main)
    assert os.readlink(repo / main) == first and "from cache" in out
    out = snake(0, *downstream, dry=True)
    assert "Nothing to be done" in out, out[-3000:]
