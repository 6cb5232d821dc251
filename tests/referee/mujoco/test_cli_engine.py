"""`paperfold execute --engine mujoco`: what the 3D engine refuses (exit 2, nothing run) and, slow, the planar
engine's JSON keys from a real execution."""

import json

import pytest

from paperfold.cli import main


@pytest.fixture(scope="module")
def traj(tmp_path_factory):
    path = tmp_path_factory.mktemp("engine") / "A4_half_intuitive.csv"
    assert main(["baseline", "--method", "intuitive", "--paper", "A4", "--out", str(path), "--json"]) == 0
    return path


@pytest.mark.parametrize("extra, word", [(["--seed", "1", "--mu-right", "0.2"], "--mu-right"),
                                         (["--paper", "OR"], "rectangles")])
def test_the_3d_engine_refuses_what_it_does_not_model(traj, tmp_path, capsys, extra, word):
    extra = [e.format(tmp=tmp_path) for e in extra]
    paper = [] if "--paper" in extra else ["--paper", "A4"]
    assert main(["execute", "--engine", "mujoco", "--trajectory", str(traj), *paper, *extra]) == 2
    err = capsys.readouterr().err
    assert word in err and "Traceback" not in err


@pytest.mark.slow
def test_the_3d_engine_reports_the_planar_engines_keys(traj, capsys):
    assert main(["execute", "--trajectory", str(traj), "--paper", "A4", "--json"]) == 0
    planar = json.loads(capsys.readouterr().out)
    assert main(["execute", "--engine", "mujoco", "--trajectory", str(traj), "--paper", "A4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("fold_length_m", "sliding_m", "spin_error_deg", "cpu_seconds", "status"):
        assert key in out and key in planar
    assert out["engine"] == "mujoco" and out["status"] in ("completed", "no_fold", "incomplete")


def test_per_half_friction_is_the_3d_engines(traj, capsys):
    assert main(["execute", "--trajectory", str(traj), "--paper", "A4", "--mu-right", "0.2"]) == 2
    err = capsys.readouterr().err
    assert "--mu-right" in err and "mujoco" in err and "Traceback" not in err


@pytest.mark.slow
def test_the_3d_engine_writes_its_animation(traj, tmp_path, capsys):
    gif = tmp_path / "a.gif"
    assert main(["execute", "--engine", "mujoco", "--trajectory", str(traj), "--paper", "A4", "--animation", str(gif),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert gif.stat().st_size > 1000 and out["animation_frames"] > 10
