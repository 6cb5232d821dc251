"""One closed-loop trial (paperfold.online.trial.fold_trial) and `paperfold fold` around it: the same figures,
the annotated frames where the camera model puts the lines, the GIF, refused output paths, the jitter.

A small network trained on a made-up manifold, a short made-up sheet (12 cm, so that the real simulated
sheet folds in a few seconds) and the repository's config: nothing here needs the pipeline's results.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from _cli import run_cli

from paperfold.manifold.workspace import Workspace
from paperfold.online.camera import tilted_camera
from paperfold.online.camera_model import Calibration, CameraModel, Intrinsics, read_camera, write_camera
from paperfold.online.interfaces import RobotError
from paperfold.online.mpc import OnlineManifold
from paperfold.online.trial import fold_trial
from paperfold.planning.planner import plan
from paperfold.referee.core import draw_perturbation
from paperfold.referee.planar.execute import load_trajectory
from paperfold.trajectory import Trajectory, write_trajectory

ROOT = Path(__file__).resolve().parents[2]
LGB, LENGTH, WIDTH = 0.048, 0.12, 0.09
SEED = 5


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """The network, a trajectory planned on it, and a config with the made-up paper ``TS``."""
    from paperfold.nfm.train import TrainConfig, train

    d = tmp_path_factory.mktemp("trial")
    rng = np.random.default_rng(3)
    x, z = rng.uniform(0.0, 3.0, 1500), rng.uniform(0.05, 2.0, 1500)
    cols = {"x_bar": x, "z_bar": z, "fx_bar": 0.05 + 0.5 * (z - 0.8) ** 2, "fn_bar": np.ones_like(x),
            "alpha": 1.2 * x, "ls_bar": 1.0 + 0.5 * x}
    ws = Workspace.from_points(x, z, scale=0.5)
    cfg_t = TrainConfig(hidden=(32, 32), epochs=15, final_epochs=5, patience=5, threads=1, batch_start=64)
    model, _ = train(cols, cfg_t, workspace=ws.to_dict(), meta={"dataset_version": "nfm-synthetic"})
    model_path = d / "nfm.pt"
    model.save(model_path)
    mf = OnlineManifold.load(model_path, LGB)
    start, goal = (0.01 / LGB, 0.02 / LGB), ((LENGTH - 0.01) / LGB, 0.02 / LGB)
    r = plan(mf.table, mf.workspace, start, goal, delta_bar=0.002 / LGB, penalty_ls_bar=0.958, n_points=60)
    traj = Trajectory(r.x_bar, r.z_bar, mf.network(r.x_bar, r.z_bar)["alpha"], LGB,
                      meta={"scenario": {"paper": "TS", "crease": "half", "C_m": LENGTH, "lgb_m": LGB,
                                         "penalty_ls_bar": 0.958}})
    traj_path = d / "TS_half.csv"
    write_trajectory(traj_path, traj)
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["papers"]["TS"] = {"length": LENGTH, "width": WIDTH, "lgb": LGB}
    cfg_path = d / "config.yaml"
    cfg_path.write_text(yaml.safe_dump(cfg))
    return {"dir": d, "model": model_path, "manifold": mf, "traj": traj_path, "config": cfg, "config_path": cfg_path}


@pytest.fixture(scope="module")
def cli_run(setup):
    """`paperfold fold --json --frames --animation` on the seeded trial, run once for the tests below."""
    d = setup["dir"]
    p = run_cli("fold", "--paper", "TS", "--crease", "half", "--trajectory", str(setup["traj"]), "--model",
                str(setup["model"]), "--config", str(setup["config_path"]), "--seed", str(SEED), "--json",
                "--frames", str(d / "frames"), "--animation", str(d / "fold.gif"))
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_fold_trial_is_what_fold_json_reports(setup, cli_run):
    poses, meta = load_trajectory(setup["traj"])
    cfg = {k: setup["config"][k] for k in ("papers", "planning", "robot", "online")}
    pert = draw_perturbation(np.random.default_rng(SEED), len(poses), 0.12, 0.12)
    # the network loaded once and passed in, as a grid job does: the same trial as the CLI's own loading
    out = fold_trial(poses, meta, cfg["papers"]["TS"], setup["manifold"], closed_loop=True, perturbation=pert,
                     config=cfg, seed=SEED)
    assert out["status"] == cli_run["status"] == "completed", cli_run["message"]
    for k in ("fold_length_m", "fold_error_m", "sliding_m", "spin_error_deg", "max_gripper_force_over_weight",
              "fold_left_m", "fold_right_m", "sliding_left_m", "sliding_right_m", "sliding_measured_m"):
        assert out[k] == pytest.approx(cli_run[k], rel=1e-9, abs=1e-12), k
    for k in ("snap_events", "completed", "failure", "completed_waypoints", "waypoints", "target_fold_length_m"):
        assert out[k] == cli_run[k], k
    assert out["no_fold_reason"] is None  # a fold: the execution's reason for none reaches the grid's row
    assert len(out["steps"]) == len(cli_run["steps"]) == 6  # the reference frame, 4 replans, the final frame
    for a, b in zip(out["steps"], cli_run["steps"], strict=True):
        assert a["status"] == b["status"]
        for k in ("dx_measured_m", "dx_true_m", "delta_alpha_rad"):
            assert (a[k] is None) == (b[k] is None) and (a[k] is None or a[k] == pytest.approx(b[k], abs=1e-12)), k
        assert (a["replan_seconds"] is None) == (b["replan_seconds"] is None)
    # the trial's own figures hang together: the perturbation's halves slid differently, the fold is
    # (x_e - d) / 2 per half, the closed loop put the edge dx further along (within perception's error)
    assert out["sliding_left_m"] != out["sliding_right_m"] and out["perturbation"]["jitter"]
    x_end = poses[-1, 0] + out["steps"][-2]["dx_measured_m"] + (LENGTH - poses[-1, 0])
    assert out["fold_length_m"] == pytest.approx(0.5 * (x_end - out["sliding_m"]), abs=1e-3)
    for st in out["steps"][1:]:
        assert st["dx_measured_m"] == pytest.approx(st["dx_true_m"], abs=1e-3)


def _green_columns(img: np.ndarray, v: int) -> np.ndarray:
    b, g, r = (img[v, :, c].astype(int) for c in range(3))
    return np.flatnonzero((g > 140) & (r < 90) & (b < 90))


def test_frames_show_the_desired_line_where_the_camera_model_puts_it(setup, cli_run):
    d = setup["dir"]
    import cv2

    files = sorted((d / "frames").glob("frame_*.png"))
    assert [f.name for f in files] == [f"frame_{k:02d}.png" for k in range(len(cli_run["steps"]))]
    assert cli_run["frames"] == [str(f) for f in files]
    cam = CameraModel.from_config(setup["config"]["online"])
    dx = 0.0
    for f, st in zip(files, cli_run["steps"], strict=True):
        img = cv2.imread(str(f))
        assert img.shape == (480, 640, 3)
        dx = st["dx_measured_m"] if st["dx_measured_m"] is not None else dx
        for y in (-0.15, -0.1, 0.1, 0.15):  # rows away from the sheet (|y| <= 45 mm) and the captions
            (u, v), = cam.table_to_pixel([LENGTH + dx], [y])
            cols = _green_columns(img, int(round(v)))
            assert len(cols) >= 1 and abs(cols.mean() - u) <= 1.0, (f.name, y, u, cols)
            assert not np.any(np.abs(cols - u) > 3)  # one line only, nowhere else on that row
        # the dashed blue crease line at x = C/2: blue pixels at its column on some rows, none far from it
        (uc, _), = cam.table_to_pixel([0.5 * LENGTH], [0.0])
        b, g, r = (img[:, :, c].astype(int) for c in range(3))
        blue = (b > 180) & (g < 150) & (r < 60)
        rows_blue = np.flatnonzero(blue[:, int(round(uc))])
        assert 0.2 * 480 < len(rows_blue) < 0.9 * 480  # dashed: on some rows, off on others
        assert not blue[:, int(round(uc)) + 6:].any() and not blue[:, :int(round(uc)) - 5].any()


def test_the_animation_has_a_frame_per_capture(setup, cli_run):
    from PIL import Image

    with Image.open(setup["dir"] / "fold.gif") as im:
        assert im.format == "GIF" and im.size == (640, 480)
        assert im.n_frames == len(cli_run["steps"]) == len(cli_run["frames"])
    assert cli_run["animation"] == str(setup["dir"] / "fold.gif")


def test_bad_output_paths_are_refused_and_nothing_is_written(setup, tmp_path):
    common = ("fold", "--paper", "TS", "--trajectory", str(setup["traj"]), "--model", str(setup["model"]),
              "--config", str(setup["config_path"]))
    afile = tmp_path / "a_file"
    afile.write_text("x")
    for extra, msg in ((("--frames", str(tmp_path / "no" / "frames")), "does not exist"),
                       (("--animation", str(tmp_path / "no" / "fold.gif")), "does not exist"),
                       (("--frames", str(afile)), "not a folder"),
                       (("--animation", str(tmp_path)), "is a folder")):
        p = run_cli(*common, *extra)
        assert p.returncode == 2 and msg in p.stderr, (extra, p.returncode, p.stderr)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a_file"]  # nothing written, no temporary left


def test_a_manifold_for_another_lgb_is_refused(setup):
    poses, meta = load_trajectory(setup["traj"])
    mf = setup["manifold"]
    other = OnlineManifold(mf.table, mf.network, mf.workspace, 0.06, mf.penalty_ls_bar)
    with pytest.raises(ValueError, match="planned for L_gb = 0.048"):
        fold_trial(poses, meta, {"length": LENGTH, "width": WIDTH}, other, config=setup["config"])


def test_the_jitter_follows_the_nominal_waypoints(monkeypatch):
    """Part i's point j is missed by nominal waypoint b_i + j's jitter; the pose reported is the commanded one."""
    from paperfold.online.simulated import SimulatedRobot
    from paperfold.referee.core import Perturbation
    from paperfold.rod.sheet_simulator import ExecutionError, SheetSimulator

    sent, fail_at = [], [None]

    def move_to(sim, x_bar, z_bar, alpha):
        if fail_at[0] is not None and len(sent) == fail_at[0]:
            raise ExecutionError("no equilibrium")
        sent.append((x_bar * LGB, z_bar * LGB, alpha))

    monkeypatch.setattr(SheetSimulator, "move_to", move_to)
    bounds = np.array([0, 3, 6])
    jm = np.column_stack([np.arange(7) * 1e-3, -np.arange(7) * 1e-3])
    jr = np.arange(7) * 1e-2
    res = {"min_edges": 40, "max_edge_m": 0.01}
    robot = SimulatedRobot(LENGTH, WIDTH, LGB, perturbation=Perturbation(jitter_m=jm, jitter_rad=jr),
                           resolution=res, part_starts=bounds)
    part0 = np.zeros((4, 3)) + [0.0, 0.01, 0.0]
    part1 = np.ones((4, 3))
    robot.execute(part0)
    robot.execute(part1)
    got = np.array(sent)
    idx = np.array([0, 1, 2, 3, 3, 4, 5, 6])  # the shared point 3 twice, with the same jitter
    base = np.vstack([part0, part1])
    assert np.allclose(got[:, 0], base[:, 0] + jm[idx, 0]) and np.allclose(got[:, 2], base[:, 2] + jr[idx])
    assert np.allclose(got[:, 1], np.maximum(base[:, 1] + jm[idx, 1], 0.0))  # never below the table
    assert robot.pose() == (1.0, 1.0, 1.0) and robot.sheet.reached == [7]
    sent.clear()
    fail_at[0] = 2
    failing = SimulatedRobot(LENGTH, WIDTH, LGB, resolution=res, part_starts=bounds)
    with pytest.raises(RobotError, match="no equilibrium"):
        failing.execute(part0)
    assert failing.sheet.reached == [2] and failing.pose() == tuple(part0[1]) and "no equilibrium" in failing.failure


@pytest.mark.slow
def test_closed_loop_lands_nearer_the_target_on_the_trained_network():
    """A4 half on the pipeline's network (skipped without it): closed loop within 1 mm of C/2, open loop not."""
    model, traj = ROOT / "results/model/nfm.pt", ROOT / "results/trajectories/A4_half.csv"
    if not (model.is_file() and traj.is_file()):
        pytest.skip("results/model/nfm.pt and results/trajectories/A4_half.csv not built")
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    poses, meta = load_trajectory(traj)
    mf = OnlineManifold.load(model, meta["scenario"]["lgb_m"], meta["scenario"].get("penalty_ls_bar", 0.958),
                             model.with_name("manifold_grid.npz"), cfg["planning"].get("grid_spacing_bar", 0.01))
    out = {cl: fold_trial(poses, meta, cfg["papers"]["A4"], mf, closed_loop=cl, config=cfg) for cl in (False, True)}
    assert abs(out[True]["fold_error_m"]) < 1e-3 < abs(out[False]["fold_error_m"])
    assert all(s["replan_seconds"] is None for s in out[False]["steps"])


def test_the_closed_loop_with_a_tilted_calibrated_camera(setup, cli_run, tmp_path):
    """online.camera.calibration names a camera 30 deg from straight down: the trial renders and measures through
    it (not the inline straight-down keys) and folds the seeded trial as the straight-down camera does."""
    cam = tilted_camera(Intrinsics(), 30.0, 0.6, target_m=(0.15, 0.0))
    path = tmp_path / "camera.yaml"
    write_camera(path, Calibration(cam, 0.0, 0.0, ()), {"made": "by the test, not calibrated"}, [])
    cfg = {k: setup["config"][k] for k in ("papers", "planning", "robot", "online")}
    cfg["online"] = dict(cfg["online"]) | {"camera": dict(cfg["online"]["camera"]) | {"calibration": str(path)}}
    poses, meta = load_trajectory(setup["traj"])
    pert = draw_perturbation(np.random.default_rng(SEED), len(poses), 0.12, 0.12)
    out = fold_trial(poses, meta, cfg["papers"]["TS"], setup["manifold"], closed_loop=True, perturbation=pert,
                     config=cfg, seed=SEED, keep_frames=True)
    assert out["status"] == "completed", out["message"]
    assert abs(out["fold_length_m"] - cli_run["fold_length_m"]) < 1e-3, (out["fold_length_m"], cli_run["fold_length_m"])
    for st in out["steps"][1:]:
        assert st["dx_measured_m"] == pytest.approx(st["dx_true_m"], abs=1e-3)
    # the frames are the tilted camera's: the flat sheet's far corner where its model puts it
    (u, v), = read_camera(path).table_to_pixel([LENGTH], [WIDTH / 2])
    img = out["images"][0]
    assert img[int(round(v)) + 8, int(round(u)) - 8].mean() > 150  # paper inside the corner (beyond its red circle)
    assert img[int(round(v)) - 8, int(round(u)) + 8].mean() < 110  # table outside it
