"""The closed-loop controller against a scripted robot and a camera that renders a scripted sliding.

The doubles are the tests' own: the robot records what it is sent and slides the paper by a scripted
amount per part; the camera is the simulated camera rendering that paper. The manifold is a smooth
made-up one (tabulated as the planner reads it), so the controller's arithmetic can be checked exactly:
the shifted start, the execution in the moved paper's frame, the angle blend, the nearest valid start
and the stop.
"""

import numpy as np
import pytest
from _cli import toy_model

from paperfold.manifold.workspace import Workspace
from paperfold.online.camera import SimulatedCamera, lifted_centreline, rectangle_halves
from paperfold.online.camera_model import CameraModel
from paperfold.online.interfaces import Robot
from paperfold.online.mpc import (
    ClosedLoop,
    MPCSettings,
    OnlineManifold,
    blend_weights,
    nominal_poses,
    split_indices,
)
from paperfold.planning.planner import plan
from paperfold.planning.tabulation import GridManifold
from paperfold.trajectory import Trajectory, write_trajectory

LGB, LENGTH, WIDTH = 0.048, 0.297, 0.210  # A4


def field(x, z):
    x, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(z, float))
    return {"lambda": 0.05 + 0.5 * (z - 1.0) ** 2 + 0.01 * x, "alpha": 0.45 * x + 0.1 * z, "ls_bar": 1.0 + x}


@pytest.fixture(scope="module")
def manifold():
    h = 0.1
    X, Z = np.meshgrid(np.arange(0.0, 7.0 + h / 2, h), np.arange(0.0, 3.0 + h / 2, h))
    ws = Workspace.from_points(X.ravel(), Z.ravel(), scale=3 * h)
    table = GridManifold.from_function(field, (0.0, 7.2, 0.0, 3.2), 0.01)
    return OnlineManifold(table, field, ws, LGB, 0.958)


@pytest.fixture(scope="module")
def nominal(manifold, tmp_path_factory):
    """A4 half planned on the made-up manifold, through the trajectory file."""
    r = plan(manifold.table, manifold.workspace, (0.01 / LGB, 0.03 / LGB), ((LENGTH - 0.01) / LGB, 0.03 / LGB),
             delta_bar=0.002 / LGB, penalty_ls_bar=0.958, n_points=240)
    traj = Trajectory(r.x_bar, r.z_bar, field(r.x_bar, r.z_bar)["alpha"], LGB,
                      meta={"scenario": {"lgb_m": LGB}})
    path = tmp_path_factory.mktemp("traj") / "A4_half.csv"
    write_trajectory(path, traj)
    return nominal_poses(path)


class ScriptedRobot:
    """Goes where it is told; the paper slides by ``slides[k]`` [m] during the k-th ``execute``."""

    def __init__(self, slides):
        self.slides = list(slides)
        self.sent: list[np.ndarray] = []
        self.slide = 0.0
        self._pose = (0.0, 0.0, 0.0)

    def execute(self, poses):
        poses = np.asarray(poses, float)
        assert poses.ndim == 2 and poses.shape[1] == 3
        self.sent.append(poses.copy())
        if len(self.sent) <= len(self.slides):
            self.slide += self.slides[len(self.sent) - 1]
        self._pose = tuple(poses[-1])

    def pose(self):
        return self._pose

    def sheet(self):
        x, z, _ = lifted_centreline(LENGTH, 0.08, self.slide, np.pi)
        return rectangle_halves(x, z, WIDTH)


def camera_for(robot, seed=0):
    return SimulatedCamera(robot.sheet, CameraModel(), seed=seed)


def test_split_and_blend():
    b = split_indices(240, 5)
    assert b[0] == 0 and b[-1] == 239 and len(b) == 6 and np.all(np.diff(b) >= 47)
    w = blend_weights(5)
    assert np.allclose(w, [1, 0.75, 0.5, 0.25, 0])


def test_nominal_poses_read_the_trajectory_file(nominal):
    poses, lgb = nominal
    assert lgb == LGB and poses.shape == (240, 3)
    assert poses[0, :2] == pytest.approx((0.01, 0.03), abs=0.002)
    assert poses[-1, :2] == pytest.approx((LENGTH - 0.01, 0.03), abs=0.002)


def test_without_sliding_the_loop_follows_the_plan(manifold, nominal):
    poses, _ = nominal
    robot = ScriptedRobot([0.0] * 5)
    assert isinstance(robot, Robot)
    res = ClosedLoop(manifold).run(poses, robot, camera_for(robot))
    assert res.status == "completed" and len(robot.sent) == 5
    assert [s.status for s in res.steps] == ["reference", "ok", "ok", "ok", "ok", "final"]
    for s in res.steps[1:-1]:
        assert abs(s.dx_measured_m) < 3e-4 and abs(s.delta_alpha_rad) < 0.01
    # replanned parts end on the nominal part's end (pinned to the exact goal), the last on the goal
    b = split_indices(len(poses), 5)
    for part, k in zip(robot.sent, b[1:], strict=True):
        assert part[-1, :2] == pytest.approx(poses[k, :2], abs=4e-4)
    # and they stay close to the nominal path: same manifold, same cells
    sent = np.vstack(robot.sent)
    d = np.min(np.hypot(sent[:, None, 0] - poses[None, :, 0], sent[:, None, 1] - poses[None, :, 1]), axis=1)
    assert d.max() < 0.004


def test_sliding_shifts_the_start_and_the_fold(manifold, nominal):
    poses, _ = nominal
    slides = [0.004, 0.003, 0.002, 0.001, 0.0]
    robot = ScriptedRobot(slides)
    loop = ClosedLoop(manifold, MPCSettings(n_parts=5))
    res = loop.run(poses, robot, camera_for(robot, seed=3))
    assert res.status == "completed"
    cum = np.cumsum(slides)
    for i, s in enumerate(res.steps[1:-1], start=1):
        assert s.dx_measured_m == pytest.approx(cum[i - 1], abs=3e-4)  # perception's
        assert s.status == "ok" and s.replan_seconds < 1.0 and s.path_length_m > 0
        grip = robot.sent[i - 1][-1]
        # the start in the moved paper's frame, x_c = (x - dx) / L_gb, and no jump of the gripper
        assert s.start_bar == pytest.approx(((grip[0] - s.dx_measured_m) / LGB, grip[1] / LGB), abs=1e-12)
        part = robot.sent[i]
        assert np.hypot(*(part[0, :2] - grip[:2])) < 1e-6
        # the angle: continuous at the start, the network's at the (shifted) goal, blended in between
        assert part[0, 2] == pytest.approx(grip[2], abs=1e-9)
        goal_bar = ((part[-1, 0] - s.dx_measured_m) / LGB, part[-1, 1] / LGB)
        assert part[-1, 2] == pytest.approx(field(*goal_bar)["alpha"], abs=1e-9)
        alpha_nn = field((part[:, 0] - s.dx_measured_m) / LGB, part[:, 1] / LGB)["alpha"]
        assert np.allclose(part[:, 2] - alpha_nn, s.delta_alpha_rad * blend_weights(len(part)), atol=1e-9)
        # the grip angle was the network's in the paper's frame of the last frame: the error is the sliding since
        dx_before = res.steps[i - 1].dx_measured_m
        assert s.delta_alpha_rad == pytest.approx(0.45 * (s.dx_measured_m - dx_before) / LGB, abs=1e-3)
    # the fold ends where the slid paper needs it: the goal moved by the sliding measured before the last part
    assert robot.sent[-1][-1, 0] == pytest.approx(poses[-1, 0] + res.steps[-2].dx_measured_m, abs=4e-4)
    assert res.final.dx_m == pytest.approx(cum[-1], abs=3e-4)
    # the open loop: same parts, no replanning
    robot_o = ScriptedRobot(slides)
    res_o = ClosedLoop(manifold, MPCSettings(closed_loop=False)).run(poses, robot_o, camera_for(robot_o))
    assert np.array_equal(res_o.poses, np.vstack([poses[a:b + 1] for a, b in zip(split_indices(240, 5)[:-1],
                                                                                split_indices(240, 5)[1:])]))
    assert [s.status for s in res_o.steps[1:-1]] == ["open_loop"] * 4


def test_a_start_slid_out_of_the_workspace_moves_to_the_nearest_valid_one(manifold, nominal):
    poses, _ = nominal
    b = split_indices(len(poses), 5)
    over = 0.003  # the paper slides 3 mm more than the gripper has moved: the shifted start is at x = -3 mm
    robot = ScriptedRobot([poses[b[1], 0] + over, 0, 0, 0, 0])
    res = ClosedLoop(manifold).run(poses, robot, camera_for(robot))
    s = res.steps[1]
    assert res.status == "completed" and s.status == "start_moved"
    assert s.start_bar[0] * LGB == pytest.approx(-over, abs=4e-4)
    assert 0.003 <= s.start_shift_m <= 0.005 and s.start_used_bar[0] > 0
    assert "nearest valid cell" in s.message
    assert robot.sent[1][0, 0] == pytest.approx(s.start_used_bar[0] * LGB + s.dx_measured_m, abs=1e-9)


def test_a_start_beyond_the_allowed_shift_stops_the_run(manifold, nominal):
    poses, _ = nominal
    b = split_indices(len(poses), 5)
    robot = ScriptedRobot([poses[b[1], 0] + 0.02, 0, 0, 0, 0])
    res = ClosedLoop(manifold).run(poses, robot, camera_for(robot))
    assert res.status == "stopped" and res.steps[-1].status == "stopped"
    assert "at most 5 mm allowed" in res.message and len(robot.sent) == 1  # the robot was sent nothing more


def test_an_unreadable_first_frame_moves_nothing(manifold, nominal):
    poses, _ = nominal
    robot = ScriptedRobot([0.0] * 5)
    cam = SimulatedCamera(lambda: [], CameraModel())  # an empty table
    res = ClosedLoop(manifold).run(poses, robot, cam)
    assert res.status == "stopped" and "no paper" in res.message and robot.sent == []


def test_the_offline_pipeline_never_imports_the_online_module():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    online = root / "src" / "paperfold" / "online"
    files = [p for p in (root / "src" / "paperfold").rglob("*.py") if online not in p.parents]
    files += list((root / "workflow").rglob("*.py")) + list((root / "workflow").rglob("*.smk")) + [root / "Snakefile"]
    # front ends of the online module: the online stage's own rule and script (the closed-loop figures), their
    # drawing, the grid's closed-loop method (a plug-in the grid imports only when a config lists it) and the
    # command families of `paperfold fold`, `calibrate-camera` and `measure`
    front_ends = {root / "workflow/rules/online.smk", root / "workflow/scripts/closed_loop_figure.py",
                  root / "src/paperfold/figures/closed_loop.py", root / "src/paperfold/experiments/closed_loop.py",
                  root / "src/paperfold/cli/execute.py", root / "src/paperfold/cli/camera.py"}
    assert all(p.is_file() for p in front_ends)
    files = [p for p in files if p not in front_ends]
    offenders = [str(p.relative_to(root)) for p in files if "paperfold.online" in p.read_text()]
    assert len(files) > 20 and offenders == []


def test_a_trained_network_loads_once_and_closes_the_loop(tmp_path):
    """OnlineManifold.load on a small network trained on a made-up manifold (as test_scenarios.py does)."""
    from paperfold.nfm.train import TrainConfig, train

    rng = np.random.default_rng(3)
    x, z = rng.uniform(0.0, 7.0, 2000), rng.uniform(0.05, 3.0, 2000)
    cols = {"x_bar": x, "z_bar": z, "fx_bar": 0.05 + 0.5 * (z - 1.0) ** 2, "fn_bar": np.ones_like(x),
            "alpha": 0.3 * x, "ls_bar": 1.5 + 0.5 * x}
    ws = Workspace.from_points(x, z, scale=0.6)
    cfg = TrainConfig(hidden=(32, 32), epochs=15, final_epochs=5, patience=5, threads=1, batch_start=64)
    model, _ = train(cols, cfg, workspace=ws.to_dict(), meta={"dataset_version": "nfm-synthetic"})
    path = tmp_path / "nfm.pt"
    model.save(path)
    mf = OnlineManifold.load(path, LGB, grid_path=tmp_path / "grid.npz")
    assert isinstance(mf.table, GridManifold) and mf.lgb == LGB
    r = plan(mf.table, mf.workspace, (0.02 / LGB, 0.03 / LGB), ((LENGTH - 0.01) / LGB, 0.03 / LGB),
             delta_bar=0.002 / LGB, penalty_ls_bar=0.958, n_points=120)
    poses = np.column_stack([r.x_bar * LGB, r.z_bar * LGB, mf.network(r.x_bar, r.z_bar)["alpha"]])
    robot = ScriptedRobot([0.002, 0.002, 0.0])
    res = ClosedLoop(mf, MPCSettings(n_parts=3)).run(poses, robot, camera_for(robot))
    assert res.status == "completed", res.message
    assert [s.status for s in res.steps] == ["reference", "ok", "ok", "final"]
    assert res.final.dx_m == pytest.approx(0.004, abs=3e-4)
    assert robot.sent[-1][-1, 0] == pytest.approx(poses[-1, 0] + res.steps[-2].dx_measured_m, abs=4e-4)
    d = res.to_dict()
    assert len(d["replan_seconds"]) == 2 and d["steps"][1]["dx_measured_m"] == pytest.approx(0.002, abs=3e-4)
    import json

    assert json.loads(json.dumps(d))["status"] == "completed"  # JSON-ready


def test_network_alpha_is_the_networks(tmp_path):
    from paperfold.online.mpc import network_alpha

    model = toy_model()
    f = network_alpha(model)
    xq, zq = np.linspace(0.1, 3.9, 7).reshape(7, 1), np.linspace(0.1, 1.9, 3).reshape(1, 3)
    assert np.array_equal(f(xq, zq)["alpha"], model.predict(xq, zq)["alpha"])


def test_the_config_schema_checks_the_online_section():
    from pathlib import Path

    import jsonschema
    import yaml

    root = Path(__file__).resolve().parents[2]
    schema = yaml.safe_load((root / "workflow/schemas/config.schema.yaml").read_text())
    cfg = yaml.safe_load((root / "config.yaml").read_text())
    jsonschema.validate(cfg, schema)
    for section, key, bad in (("mpc", "n_parts", 0), ("camera", "height_m", -0.6), ("mpc", "n_prats", 5),
                              ("render", "table_bgr", [0, 0, 300])):
        broken = yaml.safe_load((root / "config.yaml").read_text())
        broken["online"][section][key] = bad
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(broken, schema)
