"""The baselines through the planner's pipeline: intuitive half circle, SOTA, CLI, failure records, Table I."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from _cli import run_cli

from paperfold.baselines import run as bl_run
from paperfold.baselines.intuitive import intuitive_path
from paperfold.baselines.run import METHODS, baseline_trajectory, record_baseline
from paperfold.cli import build_parser, main
from paperfold.experiments.offline_times import CSV_COLUMNS, measure_offline_times, render_markdown, write_offline_times
from paperfold.experiments.reference import TABLE_I, table_i
from paperfold.planning.scenarios import PlanningSettings, scenario
from paperfold.rod.elastica import BaselineError
from paperfold.trajectory import COLUMNS

ROOT = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
PAPERS = CONFIG["papers"]
SETTINGS = PlanningSettings.from_dict(CONFIG["planning"])
MODEL = ROOT / "results/model/nfm.pt"
GRID = ROOT / "results/model/manifold_grid.npz"
PAPER_TABLES = ROOT.parent / "shared/reference/paper_tables.md"
#: the summary keys every planner's JSON has (paperfold plan's, see paperfold.planning.scenarios.plan_scenario)
PLAN_KEYS = ("points", "cost", "max_lambda", "sum_lambda", "share_above_mu_s", "mu_s", "plan_seconds", "start",
             "goal", "out", "scenario", "method", "provenance")
A4_LENGTH = PAPERS["A4"]["length"]


def _cli_json(*args):
    r = run_cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


# -- intuitive ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("c", [0.25, 0.297, 0.3677])
def test_semicircle_from_the_grip_to_the_crease(c):
    p = intuitive_path(c)
    r = c / 2
    assert len(p) == 251 and p.radius == r
    assert (p.x[0], p.z[0], p.alpha[0]) == (0.0, 0.0, 0.0)
    assert p.x[-1] == pytest.approx(c, abs=1e-15) and p.z[-1] == 0.0 and p.alpha[-1] == pytest.approx(np.pi, 1e-15)
    assert np.abs(np.hypot(p.x - r, p.z) - r).max() < 1e-15  # every point on the circle about (R, 0)
    assert np.allclose(np.diff(p.alpha), np.pi / 250, rtol=0, atol=1e-15)
    assert np.all(p.z >= 0) and np.all(np.diff(p.x) > 0)
    # the paper's tau_B (centre at the origin) shifted by R along x: x = R - R cos(theta), z = R sin(theta)
    i = 100
    assert (p.x[i], p.z[i]) == pytest.approx((r - r * np.cos(i * np.pi / 250), r * np.sin(i * np.pi / 250)), abs=1e-15)
    assert p.alpha[125] == pytest.approx(np.pi / 2) and p.z[125] == pytest.approx(r, abs=1e-15)


@pytest.mark.parametrize("c, m", [(0.0, 250), (-0.1, 250), (np.nan, 250), (0.2, 0), (0.2, 2.5)])
def test_semicircle_bad_input_raises(c, m):
    with pytest.raises(BaselineError):
        intuitive_path(c, m)


def test_cli_methods_are_the_packages():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    method = next(a for a in sub.choices["baseline"]._actions if a.dest == "method")
    assert tuple(method.choices) == METHODS == ("intuitive", "sota")


# -- the command line ---------------------------------------------------------------------------------

def test_cli_intuitive_a4_half_writes_the_trajectory(tmp_path):
    out = tmp_path / "A4_half_intuitive.csv"
    j = _cli_json("baseline", "--method", "intuitive", "--paper", "A4", "--crease", "half", "--out", str(out))
    assert set(PLAN_KEYS) <= set(j) and list(j)[:7] == ["points", "cost", "max_lambda", "plan_seconds", "start",
                                                       "goal", "out"]
    assert j["method"] == "intuitive" and j["status"] == "ok" and j["out"] == str(out) and j["points"] == 251
    assert j["cost"] is None and j["max_lambda"] is None and j["share_above_mu_s"] is None
    assert j["start"] == [0.0, 0.0] and j["goal"] == pytest.approx([A4_LENGTH, 0.0], abs=1e-12)
    df = pd.read_csv(out)
    assert list(df.columns) == list(COLUMNS) and len(df) == 251
    assert df["lambda"].isna().all() and df["ls_bar"].isna().all()
    assert np.allclose(df["x"], df["x_bar"] * 0.048, atol=1e-9) and df["x"].iloc[-1] == pytest.approx(A4_LENGTH)
    assert np.abs(np.hypot(df["x"] - A4_LENGTH / 2, df["z"]) - A4_LENGTH / 2).max() < 1e-8
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["method"] == "intuitive" and side["status"] == "ok" and side["columns"] == list(COLUMNS)
    assert side["provenance"]["code_version"]


def test_cli_sota_a4_half_lands_on_the_crease(tmp_path):
    out = tmp_path / "A4_half_sota.csv"
    j = _cli_json("baseline", "--method", "sota", "--paper", "A4", "--crease", "half", "--out", str(out))
    assert set(PLAN_KEYS) <= set(j) and j["method"] == "sota" and j["points"] == 240
    df = pd.read_csv(out)
    assert list(df.columns) == list(COLUMNS) and len(df) == 240
    assert abs(df["x"].iloc[-1] - A4_LENGTH) < 1e-3 and abs(df["z"].iloc[-1]) < 1e-6  # within 1 mm of C, on the table
    assert np.hypot(df["x"].iloc[0], df["z"].iloc[0]) < 1e-5  # starts at the grasp
    # lambda = the SOTA model's own friction demand: 0 while lifting (F_x = 0), then positive; cost = its sum
    lam = df["lambda"].to_numpy()
    assert np.all(np.isfinite(lam)) and np.all(lam[:120] == 0) and np.all(lam[120:] > 0)
    assert j["cost"] == pytest.approx(lam.sum(), rel=1e-6) and j["max_lambda"] == pytest.approx(lam.max(), rel=1e-6)
    assert j["share_above_mu_s"] == pytest.approx(np.mean(lam > 0.12)) and j["mu_s"] == 0.12
    assert 0.2 < j["max_lambda"] < 1.0  # measured 0.4185 (bench_sota.py)
    ls = df["ls_bar"].to_numpy()
    assert np.all(np.diff(ls[:120]) > 0) and np.all(ls[120:] == ls[119]) and ls.max() * 0.048 < A4_LENGTH
    assert j["sota"]["l_star_m"] == pytest.approx(ls[-1] * 0.048)


@pytest.mark.parametrize("args, message", [
    (["--method", "straight", "--paper", "A4"], "invalid choice"),
    (["--method", "sota", "--paper", "A5"], "unknown paper 'A5'"),
    (["--method", "intuitive", "--paper", "A4", "--crease", "0.40"], "longer than the paper"),
])
def test_cli_errors_exit_2_and_write_nothing(tmp_path, args, message):
    out = tmp_path / "x.csv"
    r = run_cli("baseline", *args, "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not any(tmp_path.iterdir())


def _fail(*a, **kw):
    raise BaselineError("no l* in [0.2, 6] brings the end to c_bar = 6.2 (test)")


def test_cli_sota_failure_exits_2_with_the_reason(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(bl_run, "sota_path", _fail)
    out = tmp_path / "A4_half_sota.csv"
    rc = main(["baseline", "--method", "sota", "--paper", "A4", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot fold A4_half" in err and "brings the end to c_bar = 6.2 (test)" in err
    assert not any(tmp_path.iterdir())


def test_cli_custom_paper_by_lgb_and_length():
    j = _cli_json("baseline", "--method", "intuitive", "--lgb", "0.05", "--length", "0.2", "--crease", "0.15")
    assert j["out"] is None and j["scenario"]["lgb_m"] == 0.05 and j["goal"] == pytest.approx([0.15, 0.0])


# -- the pipeline's step ------------------------------------------------------------------------------

def test_pipeline_records_a_failure_instead_of_raising(tmp_path, monkeypatch):
    sc = scenario("A4", "half", PAPERS, SETTINGS)
    out = tmp_path / "A4_half_sota.csv"
    out.write_text("index\n0\n")  # a stale earlier result is replaced
    monkeypatch.setattr(bl_run, "sota_path", _fail)
    s = record_baseline(sc, "sota", out, mu_s=SETTINGS.mu_s)
    assert s["status"] == "failed" and "(test)" in s["reason"] and s["points"] == 0
    assert set(PLAN_KEYS) <= set(s) and s["cost"] is None and s["plan_seconds"] >= 0
    assert out.read_text() == ",".join(COLUMNS) + "\n"  # the header row, no made-up path
    df = pd.read_csv(out)
    assert list(df.columns) == list(COLUMNS) and len(df) == 0
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["status"] == "failed" and side["reason"] == s["reason"] and side["method"] == "sota"
    assert side["scenario"]["C_m"] == A4_LENGTH and side["provenance"]["code_version"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary files left


def test_pipeline_success_and_unknown_method(tmp_path):
    sc = scenario("US", "0.20", PAPERS, SETTINGS)
    s = record_baseline(sc, "intuitive", tmp_path / "US_0.20_intuitive.csv")
    assert s["status"] == "ok" and len(pd.read_csv(tmp_path / "US_0.20_intuitive.csv")) == 251
    with pytest.raises(ValueError, match="unknown baseline method 'petrik'"):  # a bug, not a method's failure
        record_baseline(sc, "petrik", tmp_path / "US_0.20_petrik.csv")
    assert not (tmp_path / "US_0.20_petrik.csv").exists()
    traj, _ = baseline_trajectory(sc, "intuitive")
    assert traj.lgb == 0.06 and traj.x_bar[-1] * 0.06 == pytest.approx(0.20)


def test_rule_patterns_do_not_overlap():
    """plan.smk's {paper}_{crease}.csv and baselines.smk's {paper}_{crease}_{method}.csv, as Snakemake matches."""
    paper, crease, method = r"[A-Za-z0-9]+", r"half|\d*\.?\d+", r"intuitive|sota"
    plan = re.compile(rf"(?P<paper>{paper})_(?P<crease>{crease})\.csv")
    base = re.compile(rf"(?P<paper>{paper})_(?P<crease>{crease})_(?P<method>{method})\.csv")
    for name in CONFIG["planning"]["scenarios"]:
        assert plan.fullmatch(f"{name}.csv") and not base.fullmatch(f"{name}.csv")
        for m in METHODS:
            g = base.fullmatch(f"{name}_{m}.csv")
            assert g and f"{g['paper']}_{g['crease']}" == name and not plan.fullmatch(f"{name}_{m}.csv")
    smk = (ROOT / "workflow/rules/baselines.smk").read_text()
    assert "{paper}_{crease}_{method}.csv" in smk and 'method=r"intuitive|sota"' in smk


# -- Table I ------------------------------------------------------------------------------------------

def _paper_table_i() -> dict:
    """Table I of reference/paper_tables.md as {scenario: {"sota": s, "nfm": s}}."""
    text = PAPER_TABLES.read_text()
    block = text.split("## Table I", 1)[1].split("\n## ", 1)[0]
    rows = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in block.splitlines() if ln.startswith("|")]
    head, body = rows[0], [r for r in rows[2:]]
    names = []
    for h in head[1:]:
        m = re.fullmatch(r"(\w+) (?:C=(\S+) m|half)", h)
        names.append(f"{m[1]}_{m[2] or 'half'}")
    out = {}
    for r in body:
        meth = "sota" if "SOTA" in r[0] else "nfm"
        for n, v in zip(names, r[1:]):
            out.setdefault(n, {})[meth] = float(v)
    return out


def test_reference_table_i_is_the_papers():
    if not PAPER_TABLES.exists():
        pytest.skip(f"{PAPER_TABLES} not here")
    assert _paper_table_i() == TABLE_I
    assert sorted(TABLE_I) == sorted(CONFIG["planning"]["scenarios"])


def test_table_i_lookup_matches_the_crease_by_value():
    assert table_i("US_0.2") == table_i("US_0.20") == {"sota": 68.14, "nfm": 1.80}
    assert table_i("CB_half") == {"sota": 77.28, "nfm": 4.19}
    assert table_i("A4_0.3") is None and table_i("XX_half") is None and table_i("A4_abc") is None


def test_offline_times_on_two_scenarios(tmp_path):
    res = measure_offline_times(["US_0.20", "CB_0.20"], PAPERS, SETTINGS, log=lambda *a: None)
    assert [r["scenario"] for r in res.rows] == ["US_0.20", "CB_0.20"]
    for r in res.rows:
        ref = table_i(r["scenario"])
        assert (r["sota_paper_s"], r["nfm_paper_s"]) == (ref["sota"], ref["nfm"])
        assert r["sota_status"] == "ok" and 0 < r["sota_s"] < 60
        assert r["sota_ratio"] == pytest.approx(ref["sota"] / r["sota_s"])
        assert r["speedup_paper"] == pytest.approx(ref["sota"] / ref["nfm"])
        assert r["nfm_status"] == "not run" and r["nfm_s"] is None and r["nfm_ratio"] is None
        assert r["sota_max_lambda"] > SETTINGS.mu_s  # the SOTA path asks for more friction than the table has
    assert res.rows[1]["sota_max_lambda"] > 2  # cardboard to 0.20 m: measured 3.30
    md, csv = tmp_path / "t.md", tmp_path / "t.csv"
    write_offline_times(res, md, csv)
    text = md.read_text()
    for v in ("68.14", "1.80", "80.07", "1.27", "148.21"):  # the paper's numbers and the total of its SOTA times
        assert v in text
    assert res.machine["processor"] in text and res.code_version in text and "i9-9900KF" in text
    assert "| US_0.20 | 0.2 | 68.14 |" in text and "N/A NFM CB_0.20: not run" in text
    df = pd.read_csv(csv)
    assert list(df.columns) == list(CSV_COLUMNS) and len(df) == 2 and df["nfm_s"].isna().all()


def test_offline_times_table_shows_na_for_a_failed_method(monkeypatch):
    monkeypatch.setattr(bl_run, "sota_path", _fail)
    res = measure_offline_times(["CB_half"], PAPERS, SETTINGS, log=lambda *a: None)
    r = res.rows[0]
    assert r["sota_status"] == "failed" and r["sota_s"] is None and r["sota_ratio"] is None
    text = render_markdown(res)
    assert "| CB_half | 0.2794 | 77.28 | N/A | N/A | 4.19 | N/A |" in text
    assert "N/A SOTA CB_half: failed: no l* in [0.2, 6] brings the end to c_bar = 6.2 (test)" in text


def test_offline_times_with_the_trained_network():
    if not MODEL.exists():
        pytest.skip(f"{MODEL} not trained")
    from paperfold.nfm.model import NFM
    from paperfold.planning.scenarios import load_manifold_grid, plan_scenario

    model = NFM.load(MODEL)
    res = measure_offline_times(["CB_0.20"], PAPERS, SETTINGS, model=model, model_path=MODEL, grid_path=GRID,
                                tabulate=False, log=lambda *a: None)
    r = res.rows[0]
    assert r["nfm_status"] == "ok" and 0 < r["nfm_s"] < r["nfm_total_s"] < 10
    assert r["nfm_ratio"] == pytest.approx(1.27 / r["nfm_s"]) and r["speedup_here"] == pytest.approx(
        r["sota_s"] / r["nfm_s"])
    assert r["nfm_max_lambda"] > 0 and 0 <= r["nfm_share_above_mu_s"] <= 1
    # the SOTA model and the network are the same statics: the network's lambda along the SOTA path agrees
    assert r["sota_vs_network_median_dlambda"] < 0.02  # measured 0.0014
    assert "not timed in this run" in render_markdown(res)
    # the key list the baselines promise is the planner's own
    grid, sha = load_manifold_grid(model, MODEL, GRID, SETTINGS.grid_spacing_bar)
    _, s = plan_scenario(scenario("CB", "0.20", PAPERS, SETTINGS), model, sha, grid, SETTINGS, out=None)
    assert set(PLAN_KEYS) - {"out"} <= set(s)


def test_offline_times_lists_the_sheet_planner_and_its_libraries_one_off_cost(monkeypatch):
    import paperfold.experiments.offline_times as times_mod

    seen = {}

    def fake(sc, sm, settings, cfg, paper, jaw, library=None, **kw):
        seen.update(scenario=sc.name, library=library)
        return None, {"plan_seconds": 0.0123, "peak_demand": 0.028}

    monkeypatch.setattr(bl_run, "sota_path", _fail)
    monkeypatch.setattr(times_mod, "plan_sheet_scenario", fake)
    lib = object()
    res = measure_offline_times(["CB_half"], PAPERS, SETTINGS, log=lambda *a: None,
                                sheet={"manifold": None, "libraries": {"CB": (lib, 344.4)}, "config": {}, "jaw": {}})
    r = res.rows[0]
    assert seen == {"scenario": "CB_half", "library": lib}
    assert (r["sheet_s"], r["sheet_peak_demand"], r["sheet_liftoff_cpu_s"]) == (0.0123, 0.028, 344.4)
    text = render_markdown(res)
    assert "plan time CB_half 12 ms" in text and "CB 344.40 CPU-s" in text
