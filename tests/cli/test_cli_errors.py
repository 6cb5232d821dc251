"""Every error a clear one: the inputs that a user can give and that a library underneath cannot read (a file that
is not UTF-8, a truncated archive, a number beyond a float's range, a path that is a folder, a YAML alias bomb, a
size beyond what memory holds) end in one short message naming the file or the bound, exit status 2, no traceback
and nothing written; ``--json`` is strict JSON."""

import json
import math
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
import yaml
from _cli import run_cli, tiny_checkpoint

from paperfold.cli import MESSAGE_LIMIT, short_message
from paperfold.config import MAX_YAML_VALUES, ConfigError, load_config
from paperfold.provenance import atomic_write_text, dumps


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return tiny_checkpoint(tmp_path_factory.mktemp("errors") / "nfm.pt")


def refused(r, *words):
    """Exit status 2, one message naming ``words``, no traceback."""
    assert r.returncode == 2, (r.args, r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()  # argparse's usage may come first, a config's keys after
    assert "Traceback" not in r.stderr and any(ln.startswith(f"paperfold {r.args[1]}: error: ") for ln in lines), \
        r.stderr[-2000:]
    assert len(r.stderr) < MESSAGE_LIMIT + 400, len(r.stderr)
    for w in words:
        assert w in r.stderr, (w, r.stderr)
    return r.stderr


def tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_a_config_or_camera_file_that_is_not_utf8(tmp_path, model):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes("papers:\n  A4: {length: 0.297, width: 0.21, lgb: 0.048}  # r\xe9glage\n".encode("latin-1"))
    refused(run_cli("plan", "--paper", "A4", "--model", str(model), "--config", str(bad)), str(bad), "UTF-8")
    frame = tmp_path / "frame.png"
    cv2.imwrite(str(frame), np.zeros((480, 640, 3), np.uint8))
    refused(run_cli("measure", "--image", str(frame), "--camera", str(bad)), str(bad), "UTF-8")


def test_a_yaml_alias_bomb_is_refused_in_a_short_message(tmp_path):
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for prev, k in zip("abcd", "bcde"):
        lines.append(f"{k}: &{k} [{', '.join([f'*{prev}'] * 9)}]")
    bomb = tmp_path / "bomb.yaml"  # 9 ** 6 = 531441 strings once expanded
    bomb.write_text("\n".join(lines) + f"\nplanning: {{n_points: [{', '.join(['*e'] * 9)}]}}\n")
    assert len(bomb.read_bytes()) < 600
    err = refused(run_cli("baseline", "--method", "intuitive", "--paper", "A4", "--config", str(bomb)), str(bomb),
                  str(MAX_YAML_VALUES))
    assert len(err) < 400


def test_a_config_grid_beyond_memory_is_refused_with_its_bound():
    with pytest.raises(ConfigError, match="grid_spacing_bar.*0.001"):
        load_config({"planning": {"grid_spacing_bar": 1e-7}})
    with pytest.raises(ConfigError, match="n_edges.*100000"):
        load_config({"rod": {"n_edges": 10**8}})


def test_a_truncated_npz_or_checkpoint(tmp_path, model):
    trunc = tmp_path / "grid.npz"
    trunc.write_bytes(b"PK\x03\x04" + b"\0" * 40)
    refused(run_cli("plan", "--paper", "A4", "--model", str(model), "--grid", str(trunc)), str(trunc), "npz")
    refused(run_cli("plan", "--paper", "A4", "--objective", "sheet", "--sheet-manifold", str(trunc)), str(trunc))
    half = tmp_path / "half.pt"
    half.write_bytes(model.read_bytes()[:600])
    err = refused(run_cli("query", "--model", str(half), "--x-bar", "1", "--z-bar", "1"), str(half),
                  "not a paperfold model")
    assert "internal miniz error" not in err


def test_a_checkpoint_that_holds_code_is_not_a_model_and_gets_no_advice_to_run_it(tmp_path):
    import argparse

    import torch

    foreign = tmp_path / "foreign.pt"
    torch.save({"format": argparse.Namespace(x=1)}, foreign)
    err = refused(run_cli("query", "--model", str(foreign), "--x-bar", "1", "--z-bar", "1"), "not a paperfold model")
    assert "weights_only" not in err


@pytest.mark.parametrize("argv, option", [
    (["hang", "--lbar", "1e308"], "--lbar"),
    (["hang", "--lbar", "1e-300"], "--lbar"),
    (["simulate-point", "--x-bar", "1e308", "--z-bar", "0.4"], "--x-bar"),
    (["baseline", "--method", "intuitive", "--lgb", "1e308", "--length", "1e308"], "--lgb"),
    (["baseline", "--method", "intuitive", "--lgb", "1e-300", "--length", "0.2"], "--lgb"),
    (["plan", "--lgb", "0.05", "--length", "1e308"], "--length"),
    (["execute", "--trajectory", "{traj}", "--paper", "A4", "--width", "1e308"], "--width"),
    (["execute", "--trajectory", "{traj}", "--paper", "A4", "--width", "1e-300"], "--width"),
    (["hang", "--lbar", "1", "--n-edges", "100000000"], "100000"),
    (["calibrate-camera", "--images", "{traj}", "--board", "100000x100000", "--board-origin-m", "0", "0",
      "--out", "{tmp}/c.yaml"], "100 squares"),
    (["calibrate-camera", "--images", "{traj}", "--board-origin-m", "1e300", "0", "--out", "{tmp}/c.yaml"], "10 m"),
    (["verify", "--trajectory", "{traj}", "--points", "100000000"], "10000"),
])
def test_a_number_beyond_its_range_is_refused_with_the_bound(tmp_path, argv, option):
    traj = tmp_path / "t.csv"
    traj.write_text("x\n")
    r = run_cli(*(a.format(traj=traj, tmp=tmp_path) for a in argv))
    refused(r, option)
    assert tree(tmp_path) == ["t.csv"]


def test_numbers_in_messages_are_cut_and_a_message_is_capped():
    assert short_message("at (1.2345678e-07, 0.06230496847532489) in /tmp/run_0.123456/A4_0.25.csv") == \
        "at (1.235e-07, 0.0623) in /tmp/run_0.123456/A4_0.25.csv"
    assert short_message("got " + "1" * 309 + ".5") == "got 1.111e+308"
    assert len(short_message("x" * 10**6)) < MESSAGE_LIMIT + 60
    r = run_cli("simulate-point", "--x-bar", "0.0001234567891", "--z-bar", "0.0009876543219")
    assert r.returncode == 2 and "0.0001235" in r.stderr and "0.0001234567891" not in r.stderr, r.stderr


def test_a_sidecar_path_that_is_a_folder_writes_nothing(tmp_path):
    (tmp_path / "x.json").mkdir()
    before = tree(tmp_path)
    refused(run_cli("baseline", "--method", "intuitive", "--paper", "A4", "--out", str(tmp_path / "x.csv")),
            str(tmp_path / "x.json"))
    assert tree(tmp_path) == before  # no orphan CSV, no temporary


def test_a_camera_file_with_an_absurd_pose_is_refused(tmp_path):
    from paperfold.online.camera_model import Calibration, CameraModel, write_camera

    cam = tmp_path / "camera.yaml"
    write_camera(cam, Calibration(CameraModel(height_m=0.6), 0.1, 0.1, (20,)), {}, [])
    body = yaml.safe_load(cam.read_text())
    body["pose"]["centre_m"] = [1e300, -1e300, 0.6]
    cam.write_text(yaml.safe_dump(body))
    frame = tmp_path / "frame.png"
    cv2.imwrite(str(frame), np.full((480, 640, 3), 30, np.uint8))
    refused(run_cli("measure", "--image", str(frame), "--camera", str(cam)), str(cam), "100 m")


def test_json_is_strict(monkeypatch, capsys):
    text = dumps({"a": float("nan"), "b": [np.inf, np.float64(-np.inf), 1.5], "c": np.array([np.nan, 2.0])})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c}")) == \
        {"a": None, "b": [None, None, 1.5], "c": [None, 2.0]}
    import paperfold.cli.simulate as sim

    monkeypatch.setattr(sim, "_cmd_hang", lambda args: {"eps": math.nan, "tip": np.array([np.inf, 0.5])})
    r = run_cli("hang", "--lbar", "1", "--json")
    assert r.returncode == 0
    assert json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"bare {c}")) == {"eps": None,
                                                                                        "tip": [None, 0.5]}


def test_a_reused_frames_folder_is_refused(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "frame_07.png").write_bytes(b"an earlier run's")
    r = run_cli("fold", "--frames", str(frames), "--paper", "A4", "--trajectory", str(tmp_path / "missing.csv"))
    refused(r, "--frames", "earlier run")


def test_the_training_log_has_plain_lines(capsys):
    from paperfold.nfm.train import TrainConfig, train

    rng = np.random.default_rng(0)
    x, z = rng.uniform(0.0, 2.0, 200), rng.uniform(0.1, 1.0, 200)
    cols = {"x_bar": x, "z_bar": z, "fx_bar": 0.1 + z, "fn_bar": np.ones_like(x), "alpha": x + z, "ls_bar": 1 + x}
    from paperfold.manifold.workspace import Workspace

    train(cols, TrainConfig(hidden=(4,), epochs=30, final_epochs=2, patience=30, threads=1), progress=True,
          workspace=Workspace.from_points(x, z, scale=0.6).to_dict(), meta={})
    err = capsys.readouterr().err  # a file, not a terminal: as a Snakemake log
    assert "\r" not in err and 2 <= len(err.splitlines()) <= 12, err[:500]
    assert "train NFM: epoch 32/32" in err


def test_temporaries_go_with_a_failed_rename_and_a_killed_writers_are_swept(tmp_path):
    (tmp_path / "out.json").mkdir()
    with pytest.raises(OSError):
        atomic_write_text(tmp_path / "out.json", "{}")
    assert tree(tmp_path) == ["out.json"]
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    from paperfold.provenance import _host

    stale = tmp_path / f".a.json.{_host()}-{int(dead.stdout)}.k3j2.json"
    stale.write_text("half")
    live = tmp_path / f".a.json.{_host()}-{os.getppid()}.x9.json"  # a writer still running: kept
    live.write_text("half")
    atomic_write_text(tmp_path / "a.json", "{}")
    assert not stale.exists() and live.exists() and (tmp_path / "a.json").read_text() == "{}"


def test_a_bad_config_is_blamed_on_the_config_not_the_trajectory(tmp_path, model):
    traj = tmp_path / "t.csv"
    assert run_cli("baseline", "--method", "intuitive", "--paper", "A4", "--out", str(traj)).returncode == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("sampling: {dl: 5}\n")
    err = refused(run_cli("verify", "--trajectory", str(traj), "--model", str(model), "--config", str(bad)),
                  "sampling.dl")
    assert err.splitlines()[0] == f"paperfold verify: error: {bad}: invalid configuration", err
