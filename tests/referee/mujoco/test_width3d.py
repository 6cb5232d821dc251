"""The width study in 3D (paperfold.experiments.width3d, docs/referee3d.md "The width study in 3D"): the full-width
strip mesh against the exact heavy elastica, its symmetry and clamp, and the grid's trial on the 3D sheet."""

import math

import numpy as np
import pandas as pd
import pytest
from elastica import hanging_cantilever

from paperfold.experiments.width3d import mujoco_method, width_settings
from paperfold.referee.mujoco.engine import MujocoSettings, MujocoSheet, execute_mujoco
from paperfold.referee.mujoco.model import MeshSpec, strip_mesh

LGB = 0.048  # A4


def _mirror_triangles(m) -> tuple[set, set]:
    key = {(round(x, 9), round(y, 9)): i for i, (x, y, _) in enumerate(m.vertices)}
    mirror = np.array([key[(round(x, 9), round(m.width_m - y, 9))] for x, y, _ in m.vertices])
    return {tuple(sorted(t)) for t in m.triangles}, {tuple(sorted(t)) for t in mirror[m.triangles]}


@pytest.mark.parametrize("across", [4, 5, 14, 21])
def test_the_strip_mesh_is_its_own_mirror_image(across):
    """Every triangle's mirror image about ``y = w/2`` is a triangle of the mesh (an asymmetric triangulation
    spins an unperturbed sheet: a 2.5 cm strip of 5 mm triangles turned 0.27 deg with its last quads split the
    same way on both sides)."""
    m = strip_mesh(0.297, 0.21, MeshSpec(0.21 / across, across, 3, True))
    tris, mirrored = _mirror_triangles(m)
    assert tris == mirrored


def test_the_hinge_clamp_holds_the_sheet_up_to_half_a_column_past_the_clamp_line():
    m = strip_mesh(0.297, 0.21, MeshSpec(0.015, 14, 3, True))
    x = m.vertices[:, 0]
    assert x[m.clamp_line] == pytest.approx(0.5 * m.dx) and x[m.clamped].max() == pytest.approx(0.5 * m.dx)
    assert x[~m.clamped].min() == pytest.approx(1.5 * m.dx) and x.max() == pytest.approx(0.297)
    assert len(np.unique(x[m.clamped].round(9))) == 3
    assert m.vertex_areas().sum() == pytest.approx((0.297 - x.min()) * 0.21, rel=1e-12)


def test_width_settings_mesh_a_strip_and_a_sheet():
    narrow, wide = width_settings(0.025), width_settings(0.21)
    assert (narrow.mesh, narrow.across, narrow.hinge_clamp) == ("strip", 5, True)
    assert narrow.edge_m == pytest.approx(0.005)
    assert (wide.across, wide.edge_m) == (14, pytest.approx(0.015))
    with pytest.raises(ValueError):
        width_settings(0.0)


def _drop_error(width: float, lbar: float, settings: MujocoSettings) -> float:
    s = MujocoSheet(lbar * LGB, width, LGB, table=False, settings=settings)
    s.step(3.0)
    r = float(-s.vertices()[s.far, 2].mean() / (lbar * LGB))
    return r / (-hanging_cantilever(lbar)[1] / lbar) - 1.0


@pytest.mark.parametrize("width", [0.025, 0.21])
def test_the_width_study_meshes_hang_within_3_percent_of_the_elastica(width):
    """The shortest hanging strip of the checks (l = 1.04 L_gb, the largest error), clamped horizontally, at the
    width study's own meshes: measured +2.8 % (2.5 cm, 5 mm triangles) and -2.2 % (21 cm, 1.5 cm); about 1 s
    each. The longer strips are the slow test below."""
    assert abs(_drop_error(width, 1.04, width_settings(width))) < 0.03


@pytest.mark.slow
@pytest.mark.parametrize("lbar", [2.08, 3.125])
@pytest.mark.parametrize("width", [0.025, 0.21])
def test_the_width_study_meshes_hang_within_3_percent_long(width, lbar):
    """Measured +0.9 / +0.2 % (2.5 cm) and -0.4 / -0.1 % (21 cm) at l = 2.08 / 3.125 L_gb."""
    assert abs(_drop_error(width, lbar, width_settings(width))) < 0.03


def test_the_column_clamp_is_half_a_column_too_soft():
    """The same 21 cm sheet held up to the column at ``x = 0`` (``hinge_clamp`` off): clamped half a column
    (6.5 mm) behind the clamp line, the short strip drops more than 10 % too far."""
    import dataclasses

    assert _drop_error(0.21, 1.04, dataclasses.replace(width_settings(0.21), hinge_clamp=False)) > 0.10


_FAST = MujocoSettings(timestep=0.005, settle_s=0.3, speed_m_s=0.04, turn_rad_s=0.5)


def _small_trial(tmp_path):
    from paperfold.planning.scenarios import Scenario
    from paperfold.trajectory import Trajectory, write_trajectory

    t = np.linspace(0, 1, 6)
    path = tmp_path / "S_0.1.csv"
    write_trajectory(path, Trajectory(x_bar=0.1 + 0.1 * t, z_bar=0.2 + 0.3 * t, alpha=0.3 + 0.5 * t, lgb=LGB,
                                      meta={"scenario": {"paper": "S", "C_m": 0.1, "lgb_m": LGB, "length_m": 0.1}}))
    sc = Scenario("S", "0.1", 0.1, LGB, 0.0, 0.1, (0.005, 0.01), (0.1, 0.0), width=0.05)
    return sc, path


def test_a_3d_trial_is_the_grid_trial_on_the_3d_sheet(tmp_path):
    """Trial k on the 3D sheet draws what the planar grid's trial k draws (seed, each half's friction, true
    L_gb), and its execution is :func:`execute_mujoco` of exactly that draw: the perturbation's L_gb, frictions
    and jittered poses given by hand give the same figures to the last bit."""
    from paperfold.experiments.grid import TrialSettings, run_trial
    from paperfold.referee.core import perturbed_poses
    from paperfold.referee.planar.execute import load_trajectory

    sc, path = _small_trial(tmp_path)
    st = TrialSettings(seed=3)
    planar = run_trial(sc, "nfm_open", 2, st, trajectory=path)
    row = run_trial(sc, mujoco_method("nfm_open", _FAST), 2, st, trajectory=path)
    for k in ("seed", "mu_s_left", "mu_s_right", "lgb_scale", "jitter_rms_m"):
        assert row[k] == planar[k]
    assert row["mu_s_left"] != row["mu_s_right"]
    assert row["status"] == "completed" and row["snap_events"] == -1 and math.isfinite(row["spin_error_deg"])
    poses, _ = load_trajectory(path)
    pert = st.perturbation(row["seed"], len(poses))
    jittered = perturbed_poses(poses, pert)
    by_hand = execute_mujoco(jittered, 0.1, 0.1, 0.05, LGB * pert.lgb_scale, mu_s=pert.mu_s[0],
                             mu_right=pert.mu_s[1], settings=width_settings(0.05, _FAST))
    assert by_hand.sliding_m != 0.0
    assert (row["sliding_m"], row["spin_error_deg"]) == (by_hand.sliding_m, by_hand.spin_error_deg)
    # the goal offset is the nominal trajectory's (as on the planar engine), by hand the jittered one's
    shift = 0.5 * (jittered[-1, 0] - poses[-1, 0])
    assert shift != 0.0 and row["fold_length_m"] == pytest.approx(by_hand.fold_length_m + shift, abs=1e-15)


def test_a_perturbation_brings_its_own_frictions_and_the_closed_loop_stays_planar(tmp_path):
    from paperfold.referee.core import Perturbation

    with pytest.raises(ValueError, match="perturbation"):
        execute_mujoco(np.array([[0.005, 0.01, 0.3]]), 0.1, 0.1, 0.05, LGB, mu_s=0.3,
                       perturbation=Perturbation(), settings=width_settings(0.05, _FAST))
    with pytest.raises(ValueError, match="open loop"):
        mujoco_method("closed_loop")


def _rows(scenario, width, method, folds, spins):
    return [{"scenario": scenario, "paper": "A4", "crease": "half", "width_m": width, "method": method,
             "target_fold_length_m": 0.1485, "status": "completed", "snap_events": 0, "snap_energy_max_m": np.nan,
             "snap_jump_max_m": np.nan, "cpu_seconds": 1.0, "fold_length_m": f, "fold_error_m": f - 0.1485,
             "sliding_m": 0.148 - f, "spin_error_deg": s, "no_fold_reason": "", "failure": ""}
            for f, s in zip(folds, spins)]


def test_the_width_table_puts_both_engines_beside_the_paper():
    from paperfold.experiments.tables import width_study_3d

    planar = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1449, 0.1449], [0.0, 0.0])
                          + _rows("A4_half", 0.21, "closed_loop", [0.1485, 0.1485], [0.0, 0.0]))
    mujoco = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1440, 0.1460], [0.5, 1.5]))
    out, md = width_study_3d(planar, mujoco)
    assert list(out["method"]) == ["nfm_open"]  # the closed loop has no 3D trials
    r = out.iloc[0]
    assert r["sim_fold_mean_cm_planar"] == pytest.approx(14.49) and r["sim_fold_mean_cm_3d"] == pytest.approx(14.50)
    assert r["sim_spin_mean_deg_3d"] == pytest.approx(1.0) and r["paper_fold_mean_cm"] == pytest.approx(14.74)
    assert "| A4 | 21 | open-loop | 2 (0) | 14.49 ± 0.00 | 14.50 ± 0.14 | 14.74 ± 0.05 |" in md


@pytest.mark.slow  # two executions at the engine's settings: about 5 s
def test_a_3d_trial_repeats_from_the_command_line(tmp_path, capsys):
    """`paperfold execute --engine mujoco --width W --seed S` is the 3D width study's trial of seed S: the same
    draw (each half's friction) and the same figures to the last bit."""
    import json

    import yaml

    from paperfold.cli import main
    from paperfold.config import default_config
    from paperfold.experiments.grid import TrialSettings, run_trial

    cfg = default_config().as_dict()
    cfg["papers"]["S"] = {"length": 0.1, "width": 0.05, "lgb": LGB, "thickness": 1e-4}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    sc, path = _small_trial(tmp_path)
    st = TrialSettings(seed=5, simulator={"mu_pp": cfg["robot"]["mu_pp"]}, jaw_depth_m=cfg["robot"]["jaw"]["depth_m"])
    row = run_trial(sc, mujoco_method("nfm_open"), 1, st, trajectory=path)
    assert row["status"] == "completed"
    assert main(["execute", "--engine", "mujoco", "--config", str(tmp_path / "c.yaml"), "--trajectory", str(path),
                 "--paper", "S", "--width", "0.05", "--seed", str(row["seed"]), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["mu_s"], out["mu_right"], out["width_m"]) == (row["mu_s_left"], row["mu_s_right"], 0.05)
    for k in ("fold_length_m", "sliding_m", "spin_error_deg", "fold_left_m", "fold_right_m"):
        assert out[k] == row[k], k


def test_the_width_figure_draws_both_engines_and_the_paper(tmp_path):
    from PIL import Image

    from paperfold.figures.width3d import plot_width_study_3d

    planar = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1449, 0.1449], [0.0, 0.0])
                          + _rows("A4n_half", 0.025, "nfm_open", [0.1449, 0.1449], [0.1, -0.1]))
    mujoco = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1440, 0.1460], [0.5, 1.5])
                          + [r | {"status": "no_fold", "fold_length_m": np.nan}
                             for r in _rows("A4n_half", 0.025, "nfm_open", [0.1449], [0.0])])
    plot_width_study_3d(planar, mujoco, tmp_path / "w.png")
    im = Image.open(tmp_path / "w.png")
    assert im.size[0] > 500 and im.size[1] > 500


def test_the_width_table_is_written_with_its_provenance(tmp_path):
    import json

    from paperfold.experiments.tables import write_width_study_3d

    planar = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1449, 0.1449], [0.0, 0.0]))
    mujoco = pd.DataFrame(_rows("A4_half", 0.21, "nfm_open", [0.1440, 0.1460], [0.5, 1.5]))
    prov = {"code_version": "abc", "config_digest": "def", "inputs": {"x": "1"}}
    write_width_study_3d(planar, mujoco, tmp_path / "w.md", tmp_path / "w.csv", provenance=prov)
    assert '"code_version": "abc"' in (tmp_path / "w.md").read_text()
    assert pd.read_csv(tmp_path / "w.csv")["sim_fold_mean_cm_3d"].iloc[0] == pytest.approx(14.50)
    side = [p for p in tmp_path.iterdir() if p.name.startswith("w.") and p.suffix == ".json"]
    assert len(side) == 1 and json.loads(side[0].read_text())["inputs"] == {"x": "1"}
