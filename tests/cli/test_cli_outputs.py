"""Outputs never overwrite inputs, and plan's cache stays in a folder of its own.

Each refusal is exit status 2 with nothing written and no folder created (the folder's listing and the inputs'
hashes before and after).
"""

import hashlib
import os
import shutil

import pytest
from _cli import run_cli, tiny_checkpoint

from paperfold.trajectory import read_trajectory


def _tree(folder):
    return sorted((str(p.relative_to(folder)), p.read_bytes() if p.is_file() else None) for p in folder.rglob("*"))


def _sha(p):
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return tiny_checkpoint(tmp_path_factory.mktemp("outputs_model") / "nfm.pt")


@pytest.fixture
def traj(tmp_path):
    path = tmp_path / "A4_half_intuitive.csv"
    r = run_cli("baseline", "--method", "intuitive", "--paper", "A4", "--out", str(path))
    assert r.returncode == 0, r.stderr
    return path


def _refused(tmp_path, *args, message):
    before = _tree(tmp_path)
    r = run_cli(*args)
    assert r.returncode == 2, (args, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and message in r.stderr, (args, r.stderr)
    assert _tree(tmp_path) == before  # nothing written, nothing created, no input changed
    return r


@pytest.mark.parametrize("command", ["plan", "baseline"])
def test_a_trajectory_named_like_its_sidecar_is_refused(tmp_path, model, command):
    args = {"plan": ["plan", "--paper", "A4", "--model", str(model)],
            "baseline": ["baseline", "--method", "intuitive", "--paper", "A4"]}[command]
    _refused(tmp_path, *args, "--out", str(tmp_path / "A4_half.json"), message="its sidecar would be")


def test_verify_out_that_is_its_trajectory_or_sidecar_is_refused(tmp_path, model, traj):
    for out in (traj, traj.with_suffix(".json")):
        _refused(tmp_path, "verify", "--trajectory", str(traj), "--model", str(model), "--points", "2",
                 "--out", str(out), message="is the command's input --trajectory")
    read_trajectory(traj)  # still one pair


def test_query_output_that_is_its_input_is_refused(tmp_path, model):
    pts = tmp_path / "points.csv"
    pts.write_text("x_bar,z_bar\n0.6,0.4\n")
    _refused(tmp_path, "query", "--model", str(model), "--input", str(pts), "--output", str(pts),
             message="is the command's input --input")


def test_calibrate_camera_out_that_is_an_image_is_refused_through_a_link_too(tmp_path):
    img = tmp_path / "board.png"
    img.write_bytes(b"\x89PNG not really")
    link = tmp_path / "link.yaml"
    os.symlink(img, link)
    for out in (img, link):
        _refused(tmp_path, "calibrate-camera", "--images", str(img), "--board-origin-m", "0.25", "0.08",
                 "--out", str(out), message="is the command's input --images")


def test_dot_dot_in_out_creates_no_folder(tmp_path, model, traj):
    bad = str(tmp_path / "new" / ".." / "x.csv")
    _refused(tmp_path, "baseline", "--method", "intuitive", "--paper", "A4", "--out", bad,
             message="does not exist as written")
    _refused(tmp_path, "verify", "--trajectory", str(traj), "--model", str(model), "--points", "2",
             "--out", str(tmp_path / "new" / ".." / "rep.json"), message="does not exist as written")
    assert not (tmp_path / "new").exists()


def test_plan_keeps_its_table_in_its_cache_folder_only_and_only_after_success(tmp_path, model, monkeypatch):
    models = tmp_path / "model"
    models.mkdir()
    m = models / "nfm.pt"
    shutil.copyfile(model, m)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    cache = tmp_path / "xdg" / "paperfold"  # the default cache folder
    # a plan refused after the table was made (the start outside W): exit 2, nothing kept anywhere
    r = run_cli("plan", "--lgb", "0.001", "--length", "0.297", "--model", str(m))
    assert r.returncode == 2 and "start" in r.stderr, (r.stdout, r.stderr)
    assert sorted(p.name for p in models.iterdir()) == ["nfm.pt"] and not cache.exists()
    # a plan that succeeds: the table in the cache folder with its sidecar, nothing beside the model
    out = tmp_path / "A4_half.csv"
    r = run_cli("plan", "--paper", "A4", "--model", str(m), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in models.iterdir()) == ["nfm.pt"]
    (table,) = cache.glob("manifold_grid-*.npz")
    assert table.with_suffix(".prov.json").is_file()
    first = _sha(table)
    r = run_cli("plan", "--paper", "A4", "--model", str(m), "--out", str(out))
    assert r.returncode == 0 and _sha(table) == first  # read back, not made again
    # --cache-dir: another folder
    r = run_cli("plan", "--paper", "A4", "--model", str(m), "--out", str(out), "--cache-dir", str(tmp_path / "c2"))
    assert r.returncode == 0 and _sha(next((tmp_path / "c2").glob("manifold_grid-*.npz"))) == first
    assert sorted(p.name for p in models.iterdir()) == ["nfm.pt"]
