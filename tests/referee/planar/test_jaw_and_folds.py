"""The gripper's jaw as a body, and folds that are not folds: refusals and statuses of the simulated robot."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from paperfold.gripper import jaw_tip_heights
from paperfold.referee.core import InfeasibleTrajectory, check_jaw
from paperfold.referee.planar.execute import SheetRobot, execute, half_fold

COARSE = {"min_edges": 40, "max_edge_m": 0.01}


def _lowering(z_end=0.005, alpha_end=4.0, n=30):
    """A lift from the flat grasp over the sheet, the grip then lowered to ``z_end`` [m] at ``alpha_end``."""
    t = np.linspace(0, 1, n)
    return np.column_stack([0.02 + 0.18 * t, 0.04 + (z_end - 0.04) * t, 0.3 + (alpha_end - 0.3) * t])


def _write(path, poses, c=0.2, lgb=0.048):
    from paperfold.trajectory import Trajectory, write_trajectory

    traj = Trajectory(x_bar=poses[:, 0] / lgb, z_bar=poses[:, 1] / lgb, alpha=poses[:, 2], lgb=lgb,
                      meta={"scenario": {"paper": "A4", "C_m": c, "lgb_m": lgb, "length_m": 0.297}})
    write_trajectory(path, traj)
    return path


def test_jaw_tip_height_and_the_allowed_touches():
    d = 0.02
    # the flat grasp and a landing at alpha = pi put the jaw on the table: allowed
    check_jaw(np.array([[0.0, 0.0, 0.0], [0.2, 0.0, np.pi]]), d, 1e-3)
    assert jaw_tip_heights(np.array([[0.1, 0.01, np.pi / 2]]), d)[0] == pytest.approx(0.03)
    # the boundary: a tip 0.9 tolerances below passes, 1.1 tolerances below is refused (the check can fail)
    tol = 2e-3
    a = 4.0
    z_ok, z_bad = -d * np.sin(a) - 0.9 * tol, -d * np.sin(a) - 1.1 * tol
    check_jaw(np.array([[0.1, z_ok, a]]), d, tol)
    with pytest.raises(InfeasibleTrajectory) as e:
        check_jaw(np.array([[0.1, 0.05, 1.0], [0.1, z_bad, a]]), d, tol, index=7)
    assert e.value.waypoint == 8 and e.value.depth_m == pytest.approx(1.1 * tol)
    check_jaw(np.array([[0.1, 0.0, a]]), 0.0, tol)  # no jaw: nothing to refuse


def test_a_grip_lowered_to_5_mm_at_alpha_4_is_refused_before_anything_moves(tmp_path, capsys):
    from paperfold.cli import main

    poses = _lowering()
    tip = jaw_tip_heights(poses[-1:], 0.02)[0]
    assert tip == pytest.approx(0.005 + 0.02 * np.sin(4.0)) and tip < -0.01  # 10 mm into the table
    with pytest.raises(InfeasibleTrajectory) as e:  # the default rod (edges of 2 mm: the tolerance)
        execute(poses, 0.2, 0.297, 0.21, 0.048)
    assert e.value.waypoint >= 20 and "waypoint" in str(e.value) and "20.0 mm" in str(e.value)
    first = int(np.flatnonzero(jaw_tip_heights(poses, 0.02) < -0.297 / 149)[0])
    assert e.value.waypoint == first
    path = _write(tmp_path / "low.csv", poses)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["execute", "--trajectory", str(path), "--paper", "A4", "--json"]) == 2
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    # the command refuses by the table rule every command applies (paperfold.gripper.table_violations, as verify's
    # violations): the first waypoint whose jaw tip is below the table, before the referee's one-edge tolerance
    from paperfold.gripper import table_violations

    rule = int(table_violations(poses[:, 1], poses[:, 2], 0.02)[0])
    assert rule <= e.value.waypoint
    assert out["status"] == "infeasible" and out["waypoint"] == rule
    assert f"waypoint {rule}" in cap.err and "below the table" in cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    # the same path with the grip kept at 30 mm keeps the jaw's tip above the table: it is executed
    ok = execute(_lowering(z_end=0.03), 0.2, 0.297, 0.21, 0.048, resolution=COARSE)
    assert ok.status in ("completed", "no_fold", "incomplete") and ok.infeasible is None


def test_the_robot_stops_at_the_first_pose_that_puts_the_jaw_into_the_table():
    poses = _lowering(n=12)
    bad = int(np.flatnonzero(jaw_tip_heights(poses, 0.02) < -0.01)[0])
    robot = SheetRobot(0.297, 0.21, 0.048, resolution=COARSE)
    failure = robot.move(poses)
    assert robot.infeasible is not None and failure == robot.infeasible and f"waypoint {bad}" in failure
    assert robot.commanded == bad and robot.reached == [bad]  # the poses before it were followed, not it
    assert robot.move(poses[:1], index=bad + 1) == failure and robot.commanded == bad  # nothing moves after it
    ex = robot.result(0.2, poses)
    assert ex.status == "infeasible" and ex.summary()["status"] == "infeasible"


def test_folds_that_are_not_folds():
    length, lgb, tol = 0.297, 0.05, 2e-3
    grip = 0.2 / lgb

    def sim(lost=False, x_grip=grip):
        return SimpleNamespace(lost=lost, grip=(x_grip, 0.0, np.pi))

    fold, why = half_fold(sim(), 0.2, 0.02, length, lgb, tol)
    assert fold == pytest.approx(0.09) and why is None
    # the far edge pushed back behind the grip (US semicircle: edge at 155 mm, grip at 200 mm)
    fold, why = half_fold(sim(), 0.2, 0.155 - length, length, lgb, tol)
    assert np.isnan(fold) and "behind the grip" in why
    # ... but a far edge within the tolerance of the grip is a (perfect half) fold
    fold, why = half_fold(sim(x_grip=length / lgb), length + 0.001, 0.001 - 0.5 * tol, length, lgb, tol)
    assert np.isfinite(fold) and why is None
    # a top layer longer than the bottom one: the edge put down beyond the far edge (a goal offset past it)
    fold, why = half_fold(sim(x_grip=0.25 / lgb), 0.31, 0.0, length, lgb, tol)
    assert np.isnan(fold) and "longer than the bottom" in why
    fold, why = half_fold(sim(lost=True), 0.2, 0.02, length, lgb, tol)
    assert np.isnan(fold) and "left the table" in why


def test_the_semicircle_on_us_letter_is_no_fold_or_near_its_target():
    """The intuitive half circle for US Letter at C = 0.20 m: its end pushes the loop back under the gripper; the
    ideal-crease figure (x_e - d) / 2 then said 16.2 cm for a 10 cm target. Either no fold, or within 5 cm."""
    from paperfold.baselines.run import baseline_trajectory
    from paperfold.config import load_config
    from paperfold.planning.scenarios import PlanningSettings, scenario

    cfg = load_config(None).as_dict()
    sc = scenario("US", "0.20", cfg["papers"], PlanningSettings.from_dict(cfg["planning"]))
    traj, _ = baseline_trajectory(sc, "intuitive")
    poses = np.column_stack([traj.x_bar * traj.lgb, traj.z_bar * traj.lgb, traj.alpha])
    ex = execute(poses, sc.c, sc.length, sc.width, traj.lgb)
    assert ex.status == "no_fold" or abs(ex.fold_length_m - 0.5 * sc.c) <= 0.05, (ex.status, ex.fold_length_m)
    if ex.status == "no_fold":
        assert ex.no_fold_reason and np.isnan(ex.fold_length_m)
