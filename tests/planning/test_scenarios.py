"""Scenarios, the trajectory file and `paperfold plan`, on a small network trained on a synthetic manifold.

The planner's own proofs (cost = scipy.sparse.csgraph's, validity of the smoothed path, errors naming the
nearest valid point) are in test_planning.py; here the layer a user touches: metres in, metres and robot
poses out, provenance, clear errors and no partial files.
"""

import json
import re

import numpy as np
import pandas as pd
import pytest
from _cli import run_cli
from scipy.spatial.transform import Rotation

from paperfold.config import default_config
from paperfold.manifold.workspace import Workspace
from paperfold.nfm.model import NFM
from paperfold.nfm.train import TrainConfig, train
from paperfold.planning.scenarios import ScenarioError, parse_crease, scenario
from paperfold.planning.search import shortest_path
from paperfold.planning.tabulation import discretise
from paperfold.trajectory import COLUMNS, RobotFrame, Trajectory, read_trajectory, write_trajectory

LGB, LENGTH = 0.048, 0.297  # A4


def synthetic_columns(n=2500, seed=3):
    """A smooth made-up manifold over a region containing A4's start and goal, a low-lambda valley at z = 1."""
    rng = np.random.default_rng(seed)
    x, z = rng.uniform(0.0, 7.0, n), rng.uniform(0.05, 3.0, n)
    fn = np.ones(n)
    fx = 0.05 + 0.5 * (z - 1.0) ** 2  # cheapest along z = 1
    return {"x_bar": x, "z_bar": z, "fx_bar": fx, "fn_bar": fn, "alpha": 0.3 * x, "ls_bar": 1.5 + 0.5 * x}


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    cols = synthetic_columns()
    ws = Workspace.from_points(cols["x_bar"], cols["z_bar"], scale=0.6)
    cfg = TrainConfig(hidden=(48, 48), epochs=40, final_epochs=10, patience=5, threads=1, batch_start=64)
    model, _ = train(cols, cfg, workspace=ws.to_dict(), meta={"dataset_version": "nfm-synthetic"})
    path = tmp_path_factory.mktemp("model") / "nfm.pt"
    model.save(path)
    return path


def test_crease_parsing():
    assert parse_crease("half", 0.297) == ("half", 0.297)
    assert parse_crease("0.25", 0.297) == ("0.25", 0.25)
    for bad, msg in (("0.35", "longer than the paper"), ("-1", "positive"), ("fold", "'half' or a distance")):
        with pytest.raises(ScenarioError, match=msg):
            parse_crease(bad, 0.297)


def test_scenario_resolution():
    papers = {"A4": {"length": LENGTH, "width": 0.21, "lgb": LGB}, "CB": {"length": 0.2794, "width": 0.2159,
                                                                           "lgb": 0.132, "start_m": [0.005, 0.029]}}
    sc = scenario("A4", "half", papers)
    assert sc.c == LENGTH and sc.start == (0.01, 0.03) and sc.goal == pytest.approx((LENGTH - 0.01, 0.03))
    assert sc.penalty_ls_bar == 0.958 and sc.name == "A4_half"
    assert scenario("CB", "0.20", papers).start == (0.005, 0.029)  # a paper's own start
    assert scenario(None, "0.25", papers, lgb=0.05, length=0.3).c == 0.25
    with pytest.raises(ScenarioError, match="unknown paper 'XX'"):
        scenario("XX", "half", papers)
    with pytest.raises(ScenarioError, match="L_gb must be a positive"):
        scenario(None, "half", papers, lgb=-0.05, length=0.3)


def test_robot_frame_poses():
    x, z = np.array([0.0, 0.1]), np.array([0.0, 0.05])
    alpha = np.array([0.0, np.pi / 2])
    pos, quat = RobotFrame().poses(x, z, alpha)
    assert np.allclose(pos, [[0, 0, 0], [0.1, 0, 0.05]])
    assert np.allclose(quat[0], [0, 0, 0, 1])
    # at alpha the sheet's direction at the grip, -x when flat, is (-cos alpha, 0, sin alpha)
    assert np.allclose(Rotation.from_quat(quat[1]).apply([-1.0, 0, 0]), [0, 0, 1], atol=1e-12)
    frame = RobotFrame(base_position=(0.5, 0.1, 0.02), base_rotation_deg=(0, 0, 90))
    pos, quat = frame.poses(x, z, alpha)
    assert np.allclose(pos[1], [0.5, 0.1 + 0.1, 0.02 + 0.05])  # paper x along the base's y
    assert np.allclose(Rotation.from_quat(quat[1]).apply([-1.0, 0, 0]), [0, 0, 1], atol=1e-12)


def test_trajectory_round_trip_and_atomic(tmp_path):
    t = np.linspace(0, 1, 5)
    traj = Trajectory(t, 0.5 + 0 * t, np.pi * t, LGB, lam=0.1 + t, meta={"cost": 1.0})
    side = write_trajectory(tmp_path / "a.csv", traj)
    df, meta = read_trajectory(tmp_path / "a.csv")
    assert list(df.columns) == list(COLUMNS) and side.name == "a.json"
    assert np.allclose(df["x"], t * LGB, rtol=1e-8) and np.allclose(df["lambda"], 0.1 + t)
    assert meta["cost"] == 1.0 and meta["columns"] == list(COLUMNS)
    with pytest.raises(ValueError, match="finite"):
        Trajectory(t, t * np.nan, t, LGB)


def test_plan_cli_end_to_end(model_path, tmp_path):
    out = tmp_path / "A4_like.csv"
    r = run_cli("plan", "--lgb", str(LGB), "--length", str(LENGTH), "--crease", "half", "--model", str(model_path),
                "--out", str(out), "--json", "--cache-dir", str(tmp_path / "cache"))
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert list(res)[:7] == ["points", "cost", "max_lambda", "plan_seconds", "start", "goal", "out"]
    df, meta = read_trajectory(out)
    assert len(df) == res["points"] == 240
    delta = default_config().planning.delta_m
    # end points exactly the requested ones (issue 14: to 1e-9 m; before, the path ran between cell centres)
    assert np.hypot(df["x"].iloc[0] - 0.01, df["z"].iloc[0] - 0.03) <= 1e-9
    assert np.hypot(df["x"].iloc[-1] - (LENGTH - 0.01), df["z"].iloc[-1] - 0.03) <= 1e-9
    assert meta["valid_until"] == len(df) - 1 and meta["length_limit"]["goal_in_model"]
    # the planner follows the synthetic valley (z_bar = 1) between the end points
    mid = df.iloc[60:180]
    assert np.all(np.abs(mid["z_bar"] - 1.0) < 0.1)
    model = NFM.load(model_path)
    assert np.all(model.in_workspace(df["x_bar"], df["z_bar"]))
    net = model.predict(df["x_bar"].to_numpy(), df["z_bar"].to_numpy())
    assert np.allclose(df["alpha"], net["alpha"], atol=1e-8)  # alpha from the network itself
    # the reported cost is the shortest-path cost on the same grid
    from paperfold.planning.tabulation import GridManifold

    assert not model_path.with_name("manifold_grid.npz").exists()  # nothing beside the model: the cache folder's
    (cached,) = (tmp_path / "cache").glob("manifold_grid-*.npz")
    grid = GridManifold.load(cached)
    g = discretise(grid, model.workspace_outline(), delta / LGB, penalty_ls_bar=0.958)
    s, e = g.cell_of(0.01 / LGB, 0.03 / LGB), g.cell_of((LENGTH - 0.01) / LGB, 0.03 / LGB)
    assert shortest_path(g, s, e)[1] == pytest.approx(res["cost"], rel=1e-9)
    assert meta["provenance"]["dataset_version"] == "nfm-synthetic" and len(meta["provenance"]["model_sha256"]) == 64


def test_plan_cli_errors(model_path, tmp_path):
    out = tmp_path / "x.csv"
    base = ["plan", "--model", str(model_path), "--out", str(out)]
    cases = [
        (["--paper", "XX"], "unknown paper"),
        (["--lgb", "-0.05", "--length", "0.3"], "L_gb must be a positive"),
        (["--lgb", "0.048", "--length", "0.297", "--crease", "0.5"], "longer than the paper"),
        (["--lgb", "0.048"], "give --paper NAME, or --lgb and --length"),
        (["--lgb", "0.01", "--length", "0.297"], "start"),  # start (1, 3) L_gb: outside W
    ]
    for args, msg in cases:
        r = run_cli(*base, *args)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert msg in r.stderr and "Traceback" not in r.stderr, (args, r.stderr)
        assert not out.exists() and not list(tmp_path.glob(".x*"))
    cfg = tmp_path / "c.yaml"
    cfg.write_text("planning: {start_m: [0.1, 0.2], snap_start: false}\nrobot: {}\n")
    r = run_cli(*base, "--lgb", "0.048", "--length", "0.297", "--config", str(cfg))
    assert r.returncode == 2 and "outside" in r.stderr and "nearest valid" in r.stderr, r.stderr
    # the refusal says how far the nearest valid point is, in L_gb and in mm
    m = re.search(r"([0-9.]+) L_gb away.*the nearest valid point is ([0-9.]+) mm away", r.stderr)
    assert m and float(m.group(2)) == pytest.approx(1e3 * LGB * float(m.group(1)), rel=2e-3, abs=0.06)


def test_robot_pose_columns(model_path, tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("planning: {}\nrobot: {base_position: [0.4, 0.0, 0.1], base_rotation_deg: [0, 0, 0]}\n")
    out = tmp_path / "p.csv"
    r = run_cli("plan", "--lgb", str(LGB), "--length", str(LENGTH), "--model", str(model_path), "--out", str(out),
                "--config", str(cfg))
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert np.allclose(df["px"], df["x"] + 0.4) and np.allclose(df["pz"], df["z"] + 0.1)
    assert np.allclose(np.linalg.norm(df[["qx", "qy", "qz", "qw"]].to_numpy(), axis=1), 1.0)


def test_penalty_zero_is_kept_and_custom_papers_can_set_it():
    assert scenario(None, "half", lgb=LGB, length=LENGTH, penalty_ls_bar=0.0).penalty_ls_bar == 0.0
    assert scenario(None, "half", lgb=LGB, length=LENGTH).penalty_ls_bar == 0.958
    papers = {"P": {"length": LENGTH, "width": 0.2, "lgb": LGB, "penalty_ls_bar": 0.0}}
    assert scenario("P", "half", papers).penalty_ls_bar == 0.0
    with pytest.raises(ScenarioError, match="penalty"):
        scenario(None, "half", lgb=LGB, length=LENGTH, penalty_ls_bar=-1.0)


def test_cardboard_half_stays_within_the_sheet(model_path, tmp_path):
    """Cardboard (L_gb 0.132 m, 0.2794 m long: 2.12 L_gb). The synthetic manifold has l_s = 1.5 + 0.5 x, so its
    half-fold goal needs l_s = 2.5 > 2.12: the plan stops at the valid point nearest the goal, joins the goal by
    a marked final segment and warns."""
    lgb, length = 0.132, 0.2794
    out = tmp_path / "CB_like.csv"
    r = run_cli("plan", "--lgb", str(lgb), "--length", str(length), "--crease", "half", "--model", str(model_path),
                "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    assert "warning" in r.stderr and "outside the model" in r.stderr
    df, meta = read_trajectory(out)
    vu = meta["valid_until"]
    lim = meta["length_limit"]
    assert 0 < vu < len(df) - 1 and not lim["goal_in_model"] and lim["outside_points"] == len(df) - 1 - vu
    assert lim["ls_max_bar"] == pytest.approx((length - 0.01) / lgb)
    assert df["ls_bar"].iloc[:vu + 1].max() <= length / lgb  # never more suspended than the sheet is long
    assert df["ls_bar"].iloc[:vu + 1].max() <= lim["ls_max_bar"] + 0.02
    assert np.hypot(df["x"].iloc[0] - 0.01, df["z"].iloc[0] - 0.03) <= 1e-9
    assert np.hypot(df["x"].iloc[-1] - (length - 0.01), df["z"].iloc[-1] - 0.03) <= 1e-9
def test_invalid_start_is_snapped_at_plan_time_and_recorded(model_path, tmp_path):
    """planning.snap_start: a start the trained network cannot serve moves to its nearest valid cell, logged."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text("planning: {start_m: [0.01, 0.001]}\n")  # z = 1 mm: below the synthetic workspace (z_bar >= 0.05)
    out = tmp_path / "s.csv"
    r = run_cli("plan", "--lgb", str(LGB), "--length", str(LENGTH), "--model", str(model_path), "--out", str(out),
                "--config", str(cfg))
    assert r.returncode == 0, r.stderr
    assert "is not valid on this network; planning from the nearest valid cell centre" in r.stderr
    df, meta = read_trajectory(out)
    snap = meta["start_snapped"]
    assert snap["requested_m"] == [0.01, 0.001] and "outside the workspace" in snap["reason"]
    used = np.array(snap["used_m"])
    assert used[1] > 0.05 * LGB - 1e-9 and np.linalg.norm(used - [0.01, 0.001]) < 0.01
    assert np.hypot(df["x"].iloc[0] - used[0], df["z"].iloc[0] - used[1]) <= np.sqrt(2) * 0.002
