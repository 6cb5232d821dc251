"""The experiment stage: seeding of trials, failure rows, the tables' statistics, the no-slide fold, the animation
refusals, and the grid's rules end to end at CI size (tests/data/tiny.yaml, hand-made trajectories)."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from _cli import toy_model
from _clone import clone
from _pair import reseal

from paperfold.config import default_config, load_config
from paperfold.experiments.grid import (
    COLUMNS,
    METHODS,
    RESULT_FIELDS,
    Method,
    TrialSettings,
    register_method,
    run_trial,
    trial_seed,
    write_shard,
)
from paperfold.experiments.tables import fold_results, merge_trials, summarise, width_study
from paperfold.planning.scenarios import experiment_scenario
from paperfold.referee.core import draw_perturbation

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SNAKEMAKE = BIN / "snakemake"
PAPERS = {"A4": {"length": 0.297, "width": 0.21, "lgb": 0.048}}


def _trajectory(path: Path, c_m: float = 0.297, lgb: float = 0.048, n: int = 20) -> Path:
    """A short lift in the project's trajectory format (a CSV and its sidecar)."""
    from paperfold.trajectory import Trajectory, write_trajectory

    t = np.linspace(0, 1, n)
    traj = Trajectory(x_bar=0.2 + 0.6 * t, z_bar=0.6 + 0.9 * t, alpha=0.4 + 0.6 * t, lgb=lgb,
                      meta={"scenario": {"paper": "A4", "C_m": c_m, "lgb_m": lgb, "length_m": 0.297}})
    write_trajectory(path, traj)
    return path


def _failed_sota(path: Path, reason: str = "the fold-over does not reach C") -> Path:
    from paperfold.baselines.run import write_failure
    from paperfold.planning.scenarios import scenario

    sc = scenario("A4", "half", PAPERS)
    write_failure(path, sc, "sota", reason)
    return path


def _stub(inp) -> dict:
    """A runner that simulates nothing: its figures are the perturbation's (to test the plumbing)."""
    return {k: 0.0 for k in RESULT_FIELDS} | {
        "fold_length_m": 0.1 + inp.perturbation.mu_s[0], "fold_left_m": 0.1, "fold_right_m": 0.1,
        "completed": True, "completed_waypoints": len(inp.poses), "waypoints": len(inp.poses), "failure": None,
        "snap_events": 0}


@pytest.fixture()
def stub_methods():
    added = [register_method(Method(f"stub_{k}", "{scenario}.csv", _stub, open_loop=True)) for k in "ab"]
    yield [m.name for m in added]
    for m in added:
        METHODS.pop(m.name, None)


def _lost(inp) -> dict:
    """A runner whose sheet left the table after a snap: no fold (what SheetLost gives)."""
    return _stub(inp) | {"fold_length_m": math.nan, "fold_left_m": math.nan, "fold_right_m": math.nan,
                         "completed": False, "completed_waypoints": 3, "snap_events": 1,
                         "failure": "the sheet left the table at grip ...: its far edge is off the table"}


def test_a_sheet_that_left_the_table_is_a_no_fold_row_counted_as_failed_with_its_snap(tmp_path):
    m = register_method(Method("stub_lost", "{scenario}.csv", _lost, open_loop=True))
    try:
        traj = _trajectory(tmp_path / "A4_half.csv")
        sc = experiment_scenario("A4_half", PAPERS)
        r = run_trial(sc, m.name, 0, TrialSettings(), trajectory=traj)
    finally:
        METHODS.pop(m.name, None)
    assert r["status"] == "no_fold" and math.isnan(r["fold_length_m"]) and "left the table" in r["failure"]
    df = pd.DataFrame([r] + _rows("A4_half", "nfm_open", [0.14, 0.15]))
    df.loc[0, "method"] = "sota"
    s = summarise(df).set_index("method")
    assert (s.loc["sota", "n_trials"], s.loc["sota", "n_failed"], s.loc["sota", "snap_events"]) == (1, 1, 1)
    assert math.isnan(s.loc["sota", "fold_length_mean"])


def _refused(inp) -> dict:
    """A controller stopped by the jaw's refusal of its third pose (as the closed loop reports it: text)."""
    from paperfold.referee.core import INFEASIBLE_PREFIX

    return _stub(inp) | {"completed": False, "completed_waypoints": 2,
                         "failure": f"the simulated sheet cannot follow the gripper: {INFEASIBLE_PREFIX} 2 ..."}


def test_the_jaws_refusal_is_an_infeasible_row_from_any_runner(tmp_path):
    """The open loop refuses before anything moves (no figures); a controller stopped part way keeps the text."""
    traj = _trajectory(tmp_path / "A4_half.csv", n=6)
    df = pd.read_csv(traj)
    df.loc[5, ["z_bar", "z", "alpha"]] = [0.1, 0.0048, 4.0]  # the last waypoint: the jaw 10 mm into the table
    reseal(df.to_csv(traj, index=False) or traj)  # a hand edit, its sidecar made to record it
    sc = experiment_scenario("A4_half", PAPERS)
    r = run_trial(sc, "nfm_open", 0, TrialSettings(), trajectory=traj)
    assert r["status"] == "infeasible" and "waypoint 5" in r["failure"] and math.isnan(r["fold_length_m"])
    m = register_method(Method("stub_refused", "{scenario}.csv", _refused, open_loop=False))
    try:
        r = run_trial(sc, m.name, 0, TrialSettings(), trajectory=_trajectory(tmp_path / "ok.csv"))
    finally:
        METHODS.pop(m.name, None)
    assert r["status"] == "infeasible" and np.isfinite(r["fold_length_m"])
    s = summarise(pd.DataFrame([r])).set_index("method")
    assert s.loc["stub_refused", "n_infeasible"] == 1 and math.isnan(s.loc["stub_refused", "fold_length_mean"])


# -- seeding -----------------------------------------------------------------------------------------------

def test_trial_k_meets_the_same_table_and_paper_in_every_method(tmp_path, stub_methods):
    traj = _trajectory(tmp_path / "A4_half.csv")
    sc = experiment_scenario("A4_half", PAPERS)
    st = TrialSettings(seed=7)
    rows = {(m, k): run_trial(sc, m, k, st, trajectory=traj) for m in stub_methods for k in range(3)}
    keys = ("seed", "mu_s_left", "mu_s_right", "mu_k_left", "mu_k_right", "lgb_scale")
    for k in range(3):
        a, b = rows[(stub_methods[0], k)], rows[(stub_methods[1], k)]
        assert {x: a[x] for x in keys} == {x: b[x] for x in keys}
    # and another draw for another trial (a spread of 5 % makes equal draws practically impossible)
    draws = {tuple(rows[(stub_methods[0], k)][x] for x in keys[1:]) for k in range(3)}
    assert len(draws) == 3
    r = rows[(stub_methods[0], 1)]
    assert r["mu_s_left"] != r["mu_s_right"]  # the halves differ: a spin error is possible
    # the recorded seed repeats the trial's draw (what `paperfold execute --seed` draws)
    p = draw_perturbation(np.random.default_rng(r["seed"]), 20, 0.12, 0.12)
    assert (p.mu_s[0], p.mu_s[1], p.lgb_scale) == (r["mu_s_left"], r["mu_s_right"], r["lgb_scale"])
    assert set(r) == set(COLUMNS)


def test_trial_seed_is_stable_across_processes_and_depends_on_scenario_and_trial():
    code = "from paperfold.experiments.grid import trial_seed; print(trial_seed(0, 'A4_half', 3))"
    outs = set()
    for hashseed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hashseed, "PYTHONPATH": str(ROOT / "src")}
        outs.add(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                check=True).stdout.strip())
    assert outs == {str(trial_seed(0, "A4_half", 3))}
    seeds = {trial_seed(b, s, k) for b in (0, 1) for s in ("A4_half", "A4n_half") for k in range(4)}
    assert len(seeds) == 16 and all(0 <= v < 2 ** 63 for v in seeds)


def test_config_spreads_are_the_documented_ones_and_the_draws_default():
    ex = default_config().experiments
    assert ex.spread.model_dump() == {"mu_rel": 0.05, "lgb_rel": 0.035, "jitter_m": 1e-4, "jitter_deg": 0.2}
    # no spread given is the config's: the same draw to the last bit
    a, b = (draw_perturbation(np.random.default_rng(11), 5, 0.12, 0.11, sp) for sp in (None, ex.spread))
    assert (a.mu_s, a.mu_k, a.lgb_scale) == (b.mu_s, b.mu_k, b.lgb_scale)
    assert np.array_equal(a.jitter_m, b.jitter_m) and np.array_equal(a.jitter_rad, b.jitter_rad)
    assert ex.trials == 10 and set(ex.methods) == {"intuitive", "sota", "nfm_open", "closed_loop", "sheet_open",
                                                   "sheet_closed"}
    assert [(n.name, n.paper, n.width, n.crease) for n in ex.narrow] == [("A4n", "A4", 0.025, "half"),
                                                                         ("CBn", "CB", 0.025, "half")]
    # null resolution / simulator keys are the simulator's own defaults: nothing is passed on
    st = TrialSettings.from_config(default_config().as_dict()["experiments"])
    assert st.resolution == {} and st.simulator == {}


@pytest.mark.parametrize("text, phrase", [
    ("experiments: {narrow: [{name: XXn, paper: XX, width: 0.02}]}", "which is not under papers"),
    ("experiments: {narrow: [{name: A4n, paper: A4, width: 0.5}]}", "wider than paper A4"),
    ("experiments: {narrow: [{name: A4, paper: A4, width: 0.02}]}", "already a paper's name"),
    ("experiments: {methods: [nfm_open, nfm_open]}", "listed twice"),
    ("experiments: {methods: [nfm_closed]}", "Input should be"),
    ("experiments: {mu_s: 0.1, mu_k: 0.2}", "exceeds mu_s"),
    ("experiments: {scenarios: [XX_half]}", "not under papers"),
])
def test_bad_experiments_config_is_refused(tmp_path, text, phrase):
    from paperfold.config import ConfigError

    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=phrase):
        load_config(ROOT / "config.yaml", overlays=(f,))


def test_a_config_without_the_default_strips_papers_leaves_them_out(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("papers: {TT: {length: 1.0, width: 0.2, lgb: 0.1}}\nplanning: {scenarios: [TT_0.25]}\n")
    cfg = load_config(f)  # the default strips name A4 and CB, which this config does not have: no error
    assert cfg.experiments.narrow[0].paper == "A4"


# -- failure rows --------------------------------------------------------------------------------------------

def test_a_failed_sota_file_is_a_failure_row_not_a_crash(tmp_path):
    _failed_sota(tmp_path / "A4_half_sota.csv", "high-energy snap on the way")
    sc = experiment_scenario("A4_half", PAPERS)
    r = run_trial(sc, "sota", 0, TrialSettings(), trajectory=tmp_path / "A4_half_sota.csv")
    assert r["status"] == "no_trajectory" and not r["completed"]
    assert "high-energy snap on the way" in r["failure"]
    assert math.isnan(r["fold_length_m"]) and math.isnan(r["fold_error_m"]) and math.isnan(r["spin_error_deg"])
    assert r["target_fold_length_m"] == pytest.approx(0.1485) and len(r["trajectory_sha256"]) == 64
    # the row carries the trial's draw all the same (the table was there; the method had no path)
    assert r["mu_s_left"] > 0 and r["lgb_scale"] > 0
    write_shard([r], tmp_path / "s.parquet", {"code_version": "x"})  # and it fits the schema
    assert pd.read_parquet(tmp_path / "s.parquet")["status"].tolist() == ["no_trajectory"]


def test_an_execution_that_cannot_start_is_an_error_row(tmp_path):
    path = _trajectory(tmp_path / "A4_half.csv")
    df = pd.read_csv(path)
    df["x"] = df["x"] + 5.0  # beyond the sheet's reach (execute refuses it)
    reseal(df.to_csv(path, index=False) or path)
    sc = experiment_scenario("A4_half", PAPERS)
    r = run_trial(sc, "nfm_open", 0, TrialSettings(), trajectory=path)
    assert r["status"] == "error" and "reach" in r["failure"] and math.isnan(r["fold_length_m"])


# -- the no-slide fold ---------------------------------------------------------------------------------------

def test_no_slide_execution_folds_to_half_the_crease(tmp_path):
    """On a sticky table (mu = 5) a gentle lift does not slide at all (at the default resolution); the fold length
    is then C/2 (the edge put down at C, ``(x_e - d) / 2``). The same lift on the paper's table (mu = 0.12) slides
    millimetres, and costs half of it."""
    from paperfold.experiments.grid import TrialInputs, run_open_loop
    from paperfold.referee.core import Perturbation
    from paperfold.referee.planar.execute import load_trajectory

    path = _trajectory(tmp_path / "A4_half.csv")
    sc = experiment_scenario("A4_half", PAPERS)
    poses, meta = load_trajectory(path)
    sticky = TrialInputs(sc, "nfm_open", 0, poses, meta, Perturbation((5.0, 5.0), (5.0, 5.0)), TrialSettings())
    res = run_open_loop(sticky)
    assert res["completed"] and abs(res["sliding_m"]) < 1e-6
    assert abs(res["fold_length_m"] - 0.1485) < 1e-6 and abs(res["spin_error_deg"]) < 1e-9
    coarse = TrialSettings(resolution={"min_edges": 60, "max_edge_m": 0.01})
    slick = run_open_loop(TrialInputs(sc, "nfm_open", 0, poses, meta, Perturbation(), coarse))
    assert slick["sliding_m"] > 1e-3
    assert slick["fold_length_m"] == pytest.approx(0.5 * (0.297 - slick["sliding_m"]), abs=1e-12)


# -- tables ------------------------------------------------------------------------------------------------

def _rows(scenario, method, folds, status=None, width=0.21, paper="A4", spins=None):
    out = []
    for k, f in enumerate(folds):
        st = (status or ["completed"] * len(folds))[k]
        out.append({c: None for c in COLUMNS} | {
            "scenario": scenario, "paper": paper, "crease": "half", "C_m": 0.297, "width_m": width, "method": method,
            "trial": k, "status": st, "target_fold_length_m": 0.1485, "fold_length_m": f,
            "fold_error_m": f - 0.1485, "sliding_m": 0.297 - 2 * f, "spin_error_deg": (spins or [0.0] * 9)[k],
            "snap_events": 0, "cpu_seconds": 1.0, "failure": "" if st == "completed" else f"{st} reason"})
    return out


def test_table_maths_on_a_hand_made_frame():
    df = pd.DataFrame(_rows("A4_half", "nfm_open", [0.14, 0.15, 0.16], spins=[1.0, 2.0, 6.0])
                      + _rows("A4_half", "sota", [math.nan, 0.12, 0.13, 0.11],
                              status=["no_trajectory", "completed", "incomplete", "completed"])
                      + _rows("A4_half", "intuitive", [0.05, 0.30, 0.40, math.nan],
                              status=["completed", "no_fold", "infeasible", "no_fold"]))
    s = summarise(df).set_index("method")
    assert s.loc["nfm_open", "fold_length_mean"] == pytest.approx(0.15, abs=1e-12)
    assert s.loc["nfm_open", "fold_length_std"] == pytest.approx(0.01, abs=1e-12)  # sample sigma (ddof = 1)
    assert s.loc["nfm_open", "spin_error_mean"] == pytest.approx(3.0)
    assert s.loc["nfm_open", "spin_error_std"] == pytest.approx(math.sqrt(7.0))
    assert s.loc["nfm_open", "fold_error_mean"] == pytest.approx(0.0015, abs=1e-12)
    # the failed trial is counted, not averaged; the incomplete one is averaged and counted
    assert (s.loc["sota", "n_trials"], s.loc["sota", "n_failed"], s.loc["sota", "n_incomplete"]) == (4, 1, 1)
    assert s.loc["sota", "fold_length_mean"] == pytest.approx(0.12, abs=1e-12)
    assert s.loc["sota", "fold_length_std"] == pytest.approx(0.01, abs=1e-12)
    # no fold and infeasible trials are counted in their own columns and never averaged, whatever figure they carry
    assert math.isnan(s.loc["intuitive", "fold_length_std"])  # one value: no sigma
    assert s.loc["intuitive", "fold_length_mean"] == pytest.approx(0.05, abs=1e-12)
    assert (s.loc["intuitive", "n_failed"], s.loc["intuitive", "n_no_fold"], s.loc["intuitive", "n_infeasible"]) \
        == (3, 2, 1)
    _, md = fold_results(df)
    assert "| A4_half | nfm_open | 3 | 0 | 0 | 0 | 0 | 14.85 | 15.00 ± 1.00 | 1.5 ± 10.0 |" in md
    assert "| A4_half | sota | 4 | 1 | 0 | 0 | 1 |" in md and "no_trajectory reason" in md
    assert "| A4_half | intuitive | 4 | 3 | 2 | 1 | 0 | 14.85 | 5.00 |" in md
    assert list(s.index) == ["intuitive", "sota", "nfm_open"]  # the methods in their fixed order


def test_width_study_puts_the_strip_and_the_sheet_beside_the_paper():
    df = pd.DataFrame(_rows("A4_half", "nfm_open", [0.147, 0.148]) + _rows("A4n_half", "nfm_open", [0.146, 0.149],
                                                                           width=0.025))
    out, md = width_study(df)
    row = out[(out["paper"] == "A4") & (out["width_cm"] == 2.5) & (out["method"] == "nfm_open")].iloc[0]
    assert row["scenario"] == "A4n_half" and row["paper_fold_mean_cm"] == 14.88
    assert row["sim_fold_mean_cm"] == pytest.approx(14.75)
    full = out[(out["paper"] == "A4") & (out["width_cm"] == 21) & (out["method"] == "nfm_open")].iloc[0]
    assert full["scenario"] == "A4_half" and full["sim_fold_mean_cm"] == pytest.approx(14.75)
    assert "| CB | 2.5 | SOTA | - | not run | N/A | N/A |" in md  # the paper's N/A and a scenario not run


def test_the_sheet_planners_methods_stand_in_table_ii_without_paper_values():
    df = pd.DataFrame(_rows("A4_half", "nfm_open", [0.147, 0.148]) + _rows("A4_half", "sheet_open", [0.1485, 0.1486])
                      + _rows("A4_half", "sheet_closed", [0.1484, 0.1485]))
    out, md = width_study(df)
    rows = out[(out["paper"] == "A4") & (out["width_cm"] == 21)]
    assert list(rows["method"]) == ["intuitive", "sota", "nfm_open", "closed_loop", "sheet_open", "sheet_closed"]
    sheet = rows[rows["method"] == "sheet_open"].iloc[0]
    assert sheet["scenario"] == "A4_half" and sheet["sim_fold_mean_cm"] == pytest.approx(14.855)
    assert np.isnan(sheet["paper_fold_mean_cm"]) and "| A4 | 21 | sheet_open | A4_half | 2 (0) |" in md
    # fold_results orders them after the paper's four
    assert list(summarise(df)["method"].drop_duplicates()) == ["nfm_open", "sheet_open", "sheet_closed"]


def test_merge_refuses_a_shard_of_another_code_version_and_duplicates(tmp_path):
    from paperfold.experiments.tables import TrialsError

    rows = [{c: None for c in COLUMNS} | r for r in _rows("A4_half", "nfm_open", [0.14, 0.15])]
    for r in rows:
        r.update(completed=True, snap_events=0, trial=int(r["trial"]))
    write_shard(rows, tmp_path / "a.parquet", {"code_version": "v1"})
    write_shard(rows[:1], tmp_path / "b.parquet", {"code_version": "v1"})
    write_shard(rows, tmp_path / "c.parquet", {"code_version": "v2"})
    out = tmp_path / "trials.parquet"
    assert len(merge_trials([tmp_path / "a.parquet"], out, {}, code_version="v1")) == 2
    out.unlink()
    with pytest.raises(TrialsError, match="more than one shard"):
        merge_trials([tmp_path / "a.parquet", tmp_path / "b.parquet"], out, {}, code_version="v1")
    with pytest.raises(TrialsError, match="code version v2"):
        merge_trials([tmp_path / "c.parquet"], out, {}, code_version="v1")
    assert not out.exists() and not list(tmp_path.glob(".trials*"))  # nothing half-written


# -- the animation --------------------------------------------------------------------------------------------

def test_execute_animation_refusals_and_a_gif(tmp_path, capsys):
    from paperfold.cli import main

    good = _trajectory(tmp_path / "short.csv", n=8)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["execute", "--trajectory", str(good), "--paper", "A4",
                 "--animation", str(tmp_path / "nope" / "fold.gif")]) == 2
    assert main(["execute", "--trajectory", str(good), "--paper", "A4", "--animation", str(tmp_path / "f.mp4")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == before and not (tmp_path / "nope").exists()
    assert "no such directory" in capsys.readouterr().err
    gif = tmp_path / "fold.gif"
    assert main(["execute", "--trajectory", str(good), "--paper", "A4", "--mu-s", "5", "--mu-k", "5", "--animation",
                 str(gif), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    from PIL import Image

    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == out["animation_frames"] >= 8
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["fold.gif"])  # no temporary left


# -- the grid's rules end to end ---------------------------------------------------------------------------

@pytest.mark.skipif(not SNAKEMAKE.exists() or shutil.which("git") is None, reason="needs snakemake and git")
def test_experiment_rules_end_to_end_on_the_tiny_config(tmp_path):
    """tests/data/tiny.yaml's grid (TT_0.25 and its strip TTn_0.25, three methods, two trials) on hand-made
    trajectories: the first half of the real semicircle, a failed SOTA and a short lift as the plan. No network is
    trained, no trajectory planned."""
    from paperfold.baselines.run import run_baseline, write_failure
    from paperfold.planning.scenarios import scenario

    repo = clone(tmp_path / "repo")
    tt = {"TT": {"length": 1.0, "width": 0.2, "lgb": 0.1}}
    trj = repo / "results/trajectories"
    trj.mkdir(parents=True)
    sc = scenario("TT", "0.25", tt)
    run_baseline(sc, "intuitive", out=trj / "TT_0.25_intuitive.csv")
    semi = pd.read_csv(trj / "TT_0.25_intuitive.csv")  # its first half: the last quarter circle is the slow part
    semi.iloc[: len(semi) // 2].to_csv(trj / "TT_0.25_intuitive.csv", index=False)
    reseal(trj / "TT_0.25_intuitive.csv")
    write_failure(trj / "TT_0.25_sota.csv", sc, "sota", "made to fail by the test")
    _trajectory(trj / "TT_0.25.csv", c_m=0.25, lgb=0.1, n=12)
    # this process's numeric paths, not the pipeline's pinned ones (tests/test_pipeline.py checks those): the jobs
    # reuse the kernels the tests compiled instead of compiling every referee kernel again for the pinned CPU
    env = {**os.environ, "PYTHONPATH": str(repo / "src"), "OMP_NUM_THREADS": "1", "PAPERFOLD_PIN_NUMERIC": "0",
           "SNAKEMAKE_OUTPUT_CACHE": str(repo / "store"), "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    targets = ["results/tables/fold_results.md", "results/tables/width_study.md", "results/figures/fold_boxplots.png",
               "results/figures/executions/TT_0.25.png", "results/figures/friction_sensitivity.png",
               "results/tables/friction_sensitivity.md"]
    t0 = time.perf_counter()
    r = subprocess.run([str(SNAKEMAKE), "-j2", *targets, "--configfile", "tests/data/tiny.yaml"], cwd=repo, env=env,
                       capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    assert "rule train_nfm" not in r.stdout + r.stderr  # only the experiment stage ran
    df = pd.read_parquet(repo / "results/experiments/trials.parquet")
    assert len(df) == 2 * 3 * 2 and list(df.columns) == list(COLUMNS)
    assert set(df["scenario"]) == {"TT_0.25", "TTn_0.25"} and set(df["trial"]) == {0, 1}
    sota = df[df["method"] == "sota"]
    assert (sota["status"] == "no_trajectory").all() and sota["fold_length_m"].isna().all()
    plan = df[df["method"] == "nfm_open"]
    assert (plan["status"] == "completed").all() and np.isfinite(plan["fold_length_m"]).all()
    # trial k of every method met the same draw
    for (s, k), g in df.groupby(["scenario", "trial"]):
        assert g["mu_s_left"].nunique() == 1 and g["lgb_scale"].nunique() == 1, (s, k)
    # the strip folds like its sheet (same trajectory, the width cancels), with its own seeds
    assert set(df.loc[df["scenario"] == "TTn_0.25", "width_m"]) == {0.05}
    assert df.loc[df["scenario"] == "TTn_0.25", "seed"].iloc[0] != df.loc[df["scenario"] == "TT_0.25", "seed"].iloc[0]
    md = (repo / "results/tables/fold_results.md").read_text()
    assert "| TT_0.25 | sota | 2 | 2 | 0 |" in md and "made to fail by the test" in md
    summ = pd.read_csv(repo / "results/tables/fold_results.csv")
    assert len(summ) == 6
    for f in targets[2:5]:
        assert (repo / f).stat().st_size > 10_000
    # the friction report: every open-loop method at each coefficient of the sweep, the failed plan as such
    fr = pd.read_csv(repo / "results/tables/friction_sensitivity.csv")
    assert len(fr) == 3 * 2 and set(fr["mu"]) == {0.12, 0.5}
    assert (fr.loc[fr["method"] == "sota", "status"] == "no_trajectory").all()
    plan_fr = fr[fr["method"] == "nfm_open"].set_index("mu")
    assert plan_fr.loc[0.12, "sliding_m"] > plan_fr.loc[0.5, "sliding_m"]
    assert (repo / "results/tables/friction_sensitivity.prov.json").is_file()
    assert not list((repo / "results").rglob(".*.parquet"))  # no temporary left
    log = (repo / "results/logs/experiments/TT_0.25/nfm_open.log").read_text()
    assert "[2/2] TT_0.25 nfm_open trial 1: completed" in log
    # a rerun does nothing
    r2 = subprocess.run([str(SNAKEMAKE), "-j2", "-n", *targets, "--configfile", "tests/data/tiny.yaml"], cwd=repo,
                        env=env, capture_output=True, text=True)
    assert "Nothing to be done" in r2.stdout + r2.stderr
    print(f"experiment grid at CI size: {seconds:.1f} s")


def test_the_closed_loop_registers_on_demand_with_its_strip_camera():
    from paperfold.experiments.grid import get_method

    m = get_method("closed_loop")  # imports paperfold.experiments.closed_loop through PLUGIN_MODULES
    from paperfold.experiments.closed_loop import _camera_config, run_closed_loop

    assert m.runner is run_closed_loop and not m.open_loop and m.trajectory == "{scenario}.csv"
    cfg = default_config().as_dict()
    spec = experiment_scenario("A4n_half", cfg["papers"], cfg["experiments"]["narrow"])
    assert spec.width == 0.025 and spec.camera_height_m == 0.45 and spec.plan == "A4_half"
    assert spec.name == "A4n_half" and spec.length == 0.297 and spec.c == 0.297  # the paper's plan, the strip's width
    sheet = experiment_scenario("A4_half", cfg["papers"])
    assert sheet.camera_height_m is None and sheet.width == cfg["papers"]["A4"]["width"] and sheet.name == "A4_half"
    moved = _camera_config({"online": cfg["online"]}, spec.camera_height_m)
    assert moved["online"]["camera"]["height_m"] == 0.45 and cfg["online"]["camera"]["height_m"] == 0.6
    assert moved["online"]["camera"]["fx"] == cfg["online"]["camera"]["fx"]


def test_the_closed_loop_uses_the_tabulation_it_declares(tmp_path, monkeypatch):
    """The method's ``grid`` input (manifold_grid.npz, made from this network at the config's spacing) is the
    table the closed loop plans on: the network is not tabulated again."""
    import paperfold.experiments.closed_loop
    import paperfold.planning.scenarios
    from paperfold.experiments.closed_loop import run_closed_loop
    from paperfold.experiments.grid import TrialInputs
    from paperfold.planning.scenarios import build_manifold_grid
    from paperfold.planning.tabulation import GridManifold
    from paperfold.provenance import file_sha256
    from paperfold.referee.core import Perturbation
    from paperfold.referee.planar.execute import load_trajectory

    model = toy_model()
    model.save(tmp_path / "nfm.pt")
    spacing = 0.05
    build_manifold_grid(model, spacing, file_sha256(tmp_path / "nfm.pt")).save(tmp_path / "manifold_grid.npz")

    def no_tabulation(*a, **k):
        raise AssertionError("the network was tabulated again")

    seen = {}

    def trial(poses, meta, paper, manifold, **kw):
        seen["manifold"] = manifold
        return {k: 0.0 for k in RESULT_FIELDS}

    monkeypatch.setattr(paperfold.planning.scenarios, "build_manifold_grid", no_tabulation)
    monkeypatch.setattr(paperfold.experiments.closed_loop, "fold_trial", trial)
    poses, meta = load_trajectory(_trajectory(tmp_path / "A4_half.csv"))
    inp = TrialInputs(experiment_scenario("A4_half", PAPERS), "closed_loop", 0, poses, meta, Perturbation(),
                      TrialSettings(), {"model": str(tmp_path / "nfm.pt"), "grid": str(tmp_path / "manifold_grid.npz")},
                      {"planning": {"grid_spacing_bar": spacing}})
    run_closed_loop(inp)
    table, saved = seen["manifold"].table, GridManifold.load(tmp_path / "manifold_grid.npz")
    assert table.shape == saved.shape and table.hx == saved.hx == spacing
    assert all(np.array_equal(table.fields[k], saved.fields[k], equal_nan=True) for k in saved.fields)


def test_a_closed_loop_row_carries_why_there_is_no_fold_and_the_snaps_energies():
    from paperfold.experiments.closed_loop import _row
    from paperfold.experiments.grid import RESULT_FIELDS

    out = {k: 0.0 for k in RESULT_FIELDS} | {"status": "completed", "no_fold_reason": "the top layer is longer",
                                             "snap_energy_max_m": 0.01, "snap_energy_total_m": 0.02,
                                             "snap_jump_max_m": 0.1, "steps": []}
    row = _row(out)
    assert row["no_fold_reason"] == "the top layer is longer" and row["snap_energy_total_m"] == 0.02
    assert "status" not in row and "steps" not in row  # the loop's word is not the execution's status


# -- one trajectory on a chosen engine (what `paperfold execute` calls) ---------------------------------------

def test_a_seeded_execution_repeats_the_grid_trial_with_the_config_spreads(tmp_path):
    """A grid row's seed draws that row's table and paper again (with the spreads the grid had), and the planar
    execution of the draw is the grid's open loop to the last bit."""
    from paperfold.experiments.execution import execute_seeded, seeded_perturbation
    from paperfold.referee.core import Perturbation
    from paperfold.referee.planar.execute import load_trajectory

    path = _trajectory(tmp_path / "A4_half.csv")
    sc = experiment_scenario("A4_half", PAPERS)
    spread = {"mu_rel": 0.2, "lgb_rel": 0.01, "jitter_m": 1e-4, "jitter_deg": 0.2}
    coarse = {"min_edges": 60, "max_edge_m": 0.01}
    st = TrialSettings(seed=4, spread=spread, resolution=coarse)
    row = run_trial(sc, "nfm_open", 1, st, trajectory=path)
    poses, meta = load_trajectory(path)
    p = seeded_perturbation(row["seed"], len(poses), st.mu_s, st.mu_k, spread)
    assert (p.mu_s[0], p.mu_s[1], p.lgb_scale) == (row["mu_s_left"], row["mu_s_right"], row["lgb_scale"])
    assert seeded_perturbation(None, len(poses), 0.2, 0.1) == Perturbation.nominal(0.2, 0.1)
    ex, drawn = execute_seeded("planar", poses, sc.c, sc.length, meta["scenario"]["lgb_m"], width_m=sc.width,
                               seed=row["seed"], spread=spread, resolution=coarse)
    assert drawn.mu_s == p.mu_s and ex.summary()["status"] == row["status"]
    assert (ex.sliding_m, ex.fold_length_m, ex.spin_error_deg) == (row["sliding_m"], row["fold_length_m"],
                                                                    row["spin_error_deg"])
    for engine, kw, phrase in (("rod", {}, "unknown engine"), ("planar", {"mu_right": 0.2}, "mu_right"),
                               ("planar", {}, "width"), ("mujoco", {"profile": "diagonal"}, "rectangles"),
                               ("mujoco", {"seed": 1, "mu_right": 0.2}, "mu_right")):
        with pytest.raises(ValueError, match=phrase):
            execute_seeded(engine, poses, sc.c, sc.length, 0.048, **kw)
