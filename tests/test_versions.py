"""Stage-level code versions, provenance records and the store's checks (fast; the pipeline-level proofs are in
test_pipeline.py)."""

import json
from pathlib import Path

import pytest

from paperfold.provenance import code_version, module_closure, provenance_record, script_code_version
from paperfold.store import StoreError, check_store, list_versions

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "workflow/scripts"


def names(files):
    return {f.relative_to(ROOT / "src/paperfold").as_posix() for f in files}


def test_stage_closures_hold_what_the_stage_runs_and_not_the_figures():
    def drawing(closure):
        return {n for n in closure if n.startswith("figures/")}

    shards = names(module_closure(str(SCRIPTS / "simulate_shard.py")))
    assert {"manifold/dataset.py", "manifold/sampling.py", "rod/statics.py", "units.py"} <= shards
    assert not drawing(shards) and "nfm/train.py" not in shards and "config.py" not in shards
    train = names(module_closure(str(SCRIPTS / "train_nfm.py")))
    assert "nfm/train.py" in train and not drawing(train)
    assert "figures/trajectories.py" in names(module_closure(str(SCRIPTS / "trajectory_figure.py")))


def test_recorded_code_versions_are_the_rules_stage_versions():
    """What an artifact records is what its rule keys on, so the lineage and the pipeline agree."""
    from paperfold.manifold.dataset import DATASET_CODE
    from paperfold.nfm.train import TRAIN_CODE
    from paperfold.planning.scenarios import PLAN_CODE

    assert code_version(*DATASET_CODE) == script_code_version(SCRIPTS / "simulate_shard.py") \
        == script_code_version(SCRIPTS / "merge_dataset.py")
    assert code_version(*TRAIN_CODE) == script_code_version(SCRIPTS / "train_nfm.py")
    assert code_version(*PLAN_CODE) == script_code_version(SCRIPTS / "plan_trajectory.py")
    assert code_version(*DATASET_CODE) != code_version()  # a stage's version is not the whole package's


def test_provenance_record_has_no_time_and_a_version_from_what_made_it(tmp_path):
    f = tmp_path / "in.bin"
    f.write_bytes(b"abc")
    def rec(cfg):
        return provenance_record(cfg, inputs=[f], code=("paperfold.manifold.dataset",), kind="dataset")

    a = rec({"x": 1})
    assert a == rec({"x": 1}) and "created_utc" not in a and a["version"].startswith("dataset-")
    assert rec({"x": 2})["version"] != a["version"]
    f.write_bytes(b"abd")
    assert rec({"x": 1})["version"] != a["version"]


def test_provenance_record_names_the_numeric_paths_it_ran_on(tmp_path, monkeypatch):
    from paperfold.provenance import PINNED_NUMERIC_ENV

    for name in PINNED_NUMERIC_ENV:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("NUMBA_CPU_NAME", "haswell")
    env = provenance_record({"x": 1})["numeric_env"]
    assert set(env) == set(PINNED_NUMERIC_ENV) and env["NUMBA_CPU_NAME"] == "haswell"
    assert env["ATEN_CPU_CAPABILITY"] is None  # unset is recorded as unset


def test_store_checks(tmp_path):
    assert check_store(tmp_path / "new").is_dir()
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(StoreError, match="read-only.*nothing was run"):
            check_store(ro)
    finally:
        ro.chmod(0o755)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(StoreError, match="cannot be created"):
        check_store(blocker / "store")
    with pytest.raises(StoreError, match="no output store"):
        list_versions(tmp_path / "absent")


def test_versions_show_config_differences(tmp_path):
    store = tmp_path / "store"
    store.mkdir()
    for key, epochs in (("aaa", 10), ("bbb", 12)):
        rec = {"version": f"model-{key}", "config": {"training": {"epochs": epochs, "seed": 0}}, "config_digest": key,
               "code_version": "0.1.0+x", "created_utc": "2026-01-01T00:00:00+00:00"}
        (store / f"{key}_prov.json").write_text(json.dumps(rec))
        (store / f"{key}_model.pt").write_bytes(b"")
    res = list_versions(store, tmp_path / "results")
    nets = res["kinds"]["network"]
    assert [v["config_differences"] for v in nets] == [{"training.epochs": 10}, {"training.epochs": 12}]


# -- switching versions and back: a restored link into the store makes nothing stale that was made from it ---------
_MINI = '''
rule make:
    output: "results/big.bin"
    params: seed=config["seed"]
    cache: True
    shell: "{PYTHON} -c 'import sys; sys.stdout.buffer.write(bytes([{params.seed}]) * 2_000_000)' > {output}"

rule use:
    input: "results/big.bin"
    output: "results/use.txt"
    shell: "{PYTHON} -c 'print(open(\\"{input}\\", \\"rb\\").read(1)[0])' > {output}"
'''


def _mini(folder: Path, seed: int, *targets: str, dry: bool = False) -> str:
    """A run of the two-rule workflow in ``folder`` under the project's default profile (its cache on, its store
    in ``folder/store``): ``make`` (cached) writes 2 MB, above Snakemake's default checksum limit, as the dataset
    and the tabulation are; ``use`` reads it."""
    import os
    import subprocess
    import sys

    snakemake = Path(sys.executable).parent / "snakemake"
    env = {**os.environ, "SNAKEMAKE_OUTPUT_CACHE": str(folder / "store")}
    r = subprocess.run([str(snakemake), "-s", str(folder / "Snakefile"), "-d", str(folder), "--workflow-profile",
                        str(ROOT / "workflow/profiles/default"), *(["-n"] if dry else []), "--config", f"seed={seed}",
                        "--", *targets],
                       cwd=folder, env=env, capture_output=True, text=True)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    return r.stdout + r.stderr


def test_switching_back_to_a_stored_version_leaves_nothing_stale(tmp_path):
    """Snakemake restores a cached output as a link into the store with a new mtime of its own (``os.utime(link,
    follow_symlinks=False)``), and takes an input's mtime as the later of the link's and its target's: the jobs made
    from the restored version look older than their input. With the profile's checksum limit above the artifacts'
    sizes, Snakemake compares the input's checksum with the one recorded when each job ran: a job made from the
    restored version is not redone, one made from the other version is."""
    import sys

    (tmp_path / "store").mkdir()
    (tmp_path / "Snakefile").write_text(_MINI.replace("{PYTHON}", sys.executable))
    _mini(tmp_path, 0, "results/use.txt")
    _mini(tmp_path, 1, "results/big.bin")  # another version of `make`, linked from results/
    out = _mini(tmp_path, 0, "results/big.bin")  # back: restored from the store
    assert "from cache" in out
    link = tmp_path / "results/big.bin"
    assert link.is_symlink() and link.lstat().st_mtime > (tmp_path / "results/use.txt").stat().st_mtime
    out = _mini(tmp_path, 0, "results/use.txt", dry=True)
    assert "Nothing to be done" in out, out[-2000:]

    # `use` made from the other version is redone once the first version is back
    _mini(tmp_path, 1, "results/use.txt")
    assert (tmp_path / "results/use.txt").read_text().strip() == "1"
    _mini(tmp_path, 0, "results/big.bin")
    out = _mini(tmp_path, 0, "results/use.txt", dry=True)
    assert "rule use:" in out and "Nothing to be done" not in out, out[-2000:]
