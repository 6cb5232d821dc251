"""The grid's round-off sensitivity: every trial's inputs nudged by a relative amount
(:func:`paperfold.experiments.grid.nudge_inputs`, config ``experiments.input_perturbation_rel``) and the table that
puts the nudged grid beside the nominal one (:func:`paperfold.experiments.tables.grid_sensitivity`)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from paperfold.config import ConfigError, load_config
from paperfold.experiments.grid import COLUMNS, RESULT_FIELDS, Method, TrialSettings, nudge_inputs, run_trial
from paperfold.experiments.tables import TrialsError, grid_sensitivity
from paperfold.planning.scenarios import experiment_scenario
from paperfold.referee.core import draw_perturbation

PAPERS = {"A4": {"length": 0.297, "width": 0.21, "lgb": 0.048}}


def test_the_nudge_moves_every_input_by_at_most_rel_and_repeats():
    sc = experiment_scenario("A4_half", PAPERS)
    poses = np.column_stack([np.linspace(0.01, 0.3, 7), np.linspace(0.02, 0.1, 7), np.linspace(0.1, 3.0, 7)])
    pert = draw_perturbation(3, len(poses))
    rel = 1e-9
    p2, q2, sc2 = nudge_inputs(rel, 42, poses, pert, sc)
    for a, b in ((poses, p2), (pert.jitter_m, q2.jitter_m), (pert.jitter_rad, q2.jitter_rad),
                 (pert.mu_s, q2.mu_s), (pert.mu_k, q2.mu_k), (pert.lgb_scale, q2.lgb_scale),
                 (sc.length, sc2.length), (sc.width, sc2.width)):
        a, b = np.asarray(a, float), np.asarray(b, float)
        d = np.abs(b / a - 1.0)
        assert np.all(d <= rel * (1 + 1e-6)) and np.all(d > 0), (a, b)
    assert q2.mu_k[0] / q2.mu_s[0] == pytest.approx(pert.mu_k[0] / pert.mu_s[0], rel=1e-15)  # one factor a half
    equal = nudge_inputs(1e-12, 7, poses, draw_perturbation(3, len(poses), 0.12, 0.12), sc)[1]
    assert equal.mu_k == equal.mu_s  # mu_k = mu_s (the config's) stays so: a referee refuses mu_k > mu_s
    assert sc2.c == sc.c and sc2.lgb == sc.lgb  # the target, and the plan's L_gb (the draw's scale nudges the sheet's)
    again = nudge_inputs(rel, 42, poses, pert, sc)
    assert np.array_equal(again[0], p2) and again[1].mu_s == q2.mu_s and again[2] == sc2
    assert not np.array_equal(nudge_inputs(rel, 43, poses, pert, sc)[0], p2)  # each trial its own nudge
    same = nudge_inputs(0.0, 42, poses, pert, sc)
    assert same[0] is poses and same[1] is pert and same[2] is sc


def test_a_trial_executes_its_nudged_inputs_and_the_row_keeps_the_nominal_scenario(tmp_path):
    from paperfold.trajectory import Trajectory, write_trajectory

    seen = {}

    def runner(inp):
        seen["poses"], seen["length"], seen["mu_s"] = inp.poses.copy(), inp.scenario.length, inp.perturbation.mu_s
        return {k: 0.0 for k in RESULT_FIELDS} | {"fold_length_m": 0.1485, "completed": True,
                                                  "completed_waypoints": len(inp.poses), "waypoints": len(inp.poses),
                                                  "failure": None, "snap_events": 0}

    t = np.linspace(0, 1, 12)
    path = tmp_path / "A4_half.csv"
    write_trajectory(path, Trajectory(x_bar=0.2 + 0.6 * t, z_bar=0.6 + 0.9 * t, alpha=0.4 + 0.6 * t, lgb=0.048,
                                      meta={"scenario": {"paper": "A4", "C_m": 0.297, "lgb_m": 0.048,
                                                         "length_m": 0.297}}))
    sc = experiment_scenario("A4_half", PAPERS)
    m = Method("probe", "{scenario}.csv", runner, open_loop=True)
    nominal = run_trial(sc, m, 0, TrialSettings(seed=5), trajectory=path)
    poses0, mu0 = seen["poses"], seen["mu_s"]
    nudged = run_trial(sc, m, 0, TrialSettings(seed=5, input_perturbation_rel=1e-12), trajectory=path)
    assert not np.array_equal(seen["poses"], poses0) and np.allclose(seen["poses"], poses0, rtol=2e-12, atol=0)
    assert seen["length"] != sc.length and seen["mu_s"] != mu0
    assert nudged["width_m"] == nominal["width_m"] == sc.width and nudged["C_m"] == sc.c
    assert nudged["seed"] == nominal["seed"] and set(nudged) == set(COLUMNS)


def test_the_config_keys_and_their_bounds(tmp_path):
    cfg = load_config(None)
    assert cfg.experiments.input_perturbation_rel == 0.0 and cfg.experiments.sensitivity_rel == 1e-12
    assert TrialSettings.from_config({}).input_perturbation_rel == 0.0
    assert TrialSettings.from_config({"input_perturbation_rel": 1e-12}).input_perturbation_rel == 1e-12
    for text in ("experiments: {input_perturbation_rel: -1.0e-12}", "experiments: {input_perturbation_rel: 0.5}",
                 "experiments: {sensitivity_rel: 0}"):
        p = tmp_path / "bad.yaml"
        p.write_text(text + "\n")
        with pytest.raises(ConfigError, match="perturbation_rel|sensitivity_rel"):
            load_config(p)


def _grid(statuses, folds):
    return pd.DataFrame([{"scenario": "CB_half", "method": "sheet_closed", "trial": k, "status": s,
                          "fold_length_m": f, "fold_error_m": f - 0.1397, "completed_waypoints": 40, "waypoints": 40,
                          "no_fold_reason": "" if s == "completed" else "the top layer is longer by 2.1 mm",
                          "failure": ""} for k, (s, f) in enumerate(zip(statuses, folds))])


def test_the_sensitivity_table_lists_each_trial_whose_status_or_fold_changes():
    a = _grid(["completed", "completed", "no_fold", "completed"], [0.1406, 0.1406, math.nan, 0.1406])
    b = _grid(["completed", "no_fold", "no_fold", "completed"], [0.1406 + 1e-13, math.nan, math.nan, 0.1416])
    out, md = grid_sensitivity(a, b, 1e-12)
    assert out["status_changed"].tolist() == [False, True, False, False]
    assert out["fold_moved"].tolist() == [False, True, False, True]
    assert "1 of 4 trials change their status, 2 move their fold" in md
    assert "| CB_half | sheet_closed | 1 | completed → no_fold |" in md
    assert "| CB_half | sheet_closed | 3 | completed → completed | 140.600 → 141.600 |" in md
    with pytest.raises(TrialsError, match="only one of the two grids"):
        grid_sensitivity(a, b.iloc[:3], 1e-12)


def _probe_trajectory(tmp_path):
    from paperfold.trajectory import Trajectory, write_trajectory

    t = np.linspace(0, 1, 12)
    path = tmp_path / "A4_half.csv"
    write_trajectory(path, Trajectory(x_bar=0.2 + 0.6 * t, z_bar=0.6 + 0.9 * t, alpha=0.4 + 0.6 * t, lgb=0.048,
                                      meta={"scenario": {"paper": "A4", "C_m": 0.297, "lgb_m": 0.048,
                                                         "length_m": 0.297}}))
    return path


def _knife_edge(flip: bool, calls: list, completed: bool = False):
    """A runner that stops at waypoint 5 on its nominal inputs; nudged (the sheet's length no longer the scenario's
    0.297 m), it completes when ``flip``."""

    def runner(inp):
        nudged = inp.scenario.length != 0.297
        calls.append(nudged)
        done = completed or (flip and nudged)
        n = len(inp.poses)
        return {k: 0.0 for k in RESULT_FIELDS} | {
            "fold_length_m": 0.1484 if done else 0.1512, "completed": done, "completed_waypoints": n if done else 5,
            "waypoints": n, "snap_events": 0,
            "failure": None if done else "no equilibrium at grip ... (residual 1.3e-03, tol 2.0e-10)"}

    return runner


@pytest.mark.parametrize("flip", [True, False])
def test_an_incomplete_trial_is_run_again_nudged_and_marked_sensitive_where_its_status_flips(tmp_path, flip):
    path = _probe_trajectory(tmp_path)
    sc = experiment_scenario("A4_half", PAPERS)
    calls = []
    m = Method("probe", "{scenario}.csv", _knife_edge(flip, calls), open_loop=True)
    r = run_trial(sc, m, 3, TrialSettings(seed=5, sensitivity_rel=1e-12), trajectory=path)
    assert calls == [False, True]  # the nominal run, then the nudged one
    assert r["status"] == "incomplete" and r["completed_waypoints"] == 5 and r["fold_length_m"] == 0.1512
    assert r["sensitive"] is flip
    assert r["nudged_status"] == ("completed" if flip else "incomplete")
    assert r["nudged_fold_length_m"] == (0.1484 if flip else 0.1512)
    # no second run: without a sensitivity_rel, on the nudged grid itself, or for a completed trial
    for settings, completed in ((TrialSettings(seed=5), False),
                                (TrialSettings(seed=5, input_perturbation_rel=1e-12, sensitivity_rel=1e-12), False),
                                (TrialSettings(seed=5, sensitivity_rel=1e-12), True)):
        calls.clear()
        m2 = Method("probe", "{scenario}.csv", _knife_edge(True, calls, completed), open_loop=True)
        r2 = run_trial(sc, m2, 3, settings, trajectory=path)
        assert len(calls) == 1 and r2["sensitive"] is False and r2["nudged_status"] == ""
        assert math.isnan(r2["nudged_fold_length_m"])
    assert TrialSettings.from_config({"sensitivity_rel": 1e-12}).sensitivity_rel == 1e-12


def test_the_fold_results_mark_the_sensitive_trials_with_what_decided_them(tmp_path):
    from paperfold.experiments.tables import fold_results

    path = _probe_trajectory(tmp_path)
    sc = experiment_scenario("A4_half", PAPERS)
    rows = []
    for k, flip in enumerate((True, False, True)):
        m = Method("sheet_open", "{scenario}.csv", _knife_edge(flip, []), open_loop=True)
        rows.append(run_trial(sc, m, k, TrialSettings(seed=5, sensitivity_rel=1e-12), trajectory=path))
    summ, md = fold_results(pd.DataFrame(rows))
    assert summ["n_incomplete"].tolist() == [3] and summ["n_sensitive"].tolist() == [2]
    assert "| 3 (2 sensitive) |" in md
    marked = [line for line in md.splitlines() if line.startswith("- Sensitive: ")]
    assert len(marked) == 2 and "trial 0" in marked[0] and "trial 2" in marked[1]
    assert "nudged completed (fold 148.40 mm)" in marked[0] and "residual 1.3e-03, tol 2.0e-10" in marked[0]
    # a table without the column (a grid of an older schema read back) marks nothing
    _, plain = fold_results(pd.DataFrame(rows).drop(columns=["sensitive"]))
    assert "| 3 |" in plain and "- Sensitive: " not in plain
