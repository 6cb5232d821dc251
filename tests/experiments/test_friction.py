"""The friction-sensitivity report: one unperturbed execution per scenario, method and coefficient, the paper's
Table II beside the half folds, and at which coefficients a cell is reproduced."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from paperfold.experiments.friction import (
    COLUMNS,
    friction_table,
    paper_fold,
    reproduced_at,
    sweep_scenario,
)
from paperfold.planning.scenarios import experiment_scenario

PAPERS = {"A4": {"length": 0.297, "width": 0.21, "lgb": 0.048}}
COARSE = {"min_edges": 40, "max_edge_m": 0.01}


def _write(path, x_bar, z_bar, alpha, c_m=0.297, lgb=0.048):
    from paperfold.trajectory import Trajectory, write_trajectory

    traj = Trajectory(x_bar=x_bar, z_bar=z_bar, alpha=alpha, lgb=lgb,
                      meta={"scenario": {"paper": "A4", "C_m": c_m, "lgb_m": lgb, "length_m": 0.297}})
    write_trajectory(path, traj)
    return path


def test_paper_values_and_the_reproduction_rule():
    assert paper_fold("A4", "half", "sota") == (13.51, 0.13)  # Table II, 21 cm wide
    assert paper_fold("A4", "half", "nfm_open") == (14.74, 0.05)
    assert paper_fold("CB", "half", "sota") is None  # the paper's N/A
    assert paper_fold("A4", "0.25", "sota") is None and paper_fold("US", "half", "sota") is None
    # within max(sigma, 0.3 cm): sigma 0.13 -> 0.3 cm counts; sigma 0.69 -> 0.69 cm counts
    mus = [0.1, 0.2, 0.3, 0.4]
    assert reproduced_at(mus, [13.0, 13.25, 13.79, math.nan], (13.51, 0.13)) == [0.2, 0.3]
    assert reproduced_at(mus, [10.1, 10.5, 11.55, 12.0], (10.89, 0.69)) == [0.2, 0.3]
    assert reproduced_at(mus, [1.0, 2.0, 3.0, 4.0], None) == []


def _row(scenario, method, mu, status, fold=math.nan, sliding=math.nan, crease="half", c=0.297):
    return {c_: None for c_ in COLUMNS} | {
        "scenario": scenario, "paper": scenario.split("_")[0], "crease": crease, "C_m": c, "method": method,
        "mu": mu, "status": status, "fold_length_m": fold, "target_fold_length_m": 0.5 * c, "sliding_m": sliding,
        "snap_events": 0, "failure": "" if status == "completed" else status}


def test_table_cells_statuses_and_reproduction_on_hand_made_rows():
    rows = [_row("A4_half", "sota", 0.12, "completed", 0.1010, 0.094),
            _row("A4_half", "sota", 0.25, "completed", 0.1375, 0.022),
            _row("A4_half", "intuitive", 0.12, "no_fold"),
            _row("A4_half", "intuitive", 0.25, "completed", 0.1222, 0.052),
            _row("A4_0.25", "sota", 0.12, "infeasible", crease="0.25", c=0.25),
            _row("A4_0.25", "sota", 0.25, "infeasible", crease="0.25", c=0.25)]
    df, md = friction_table(rows, scenarios=["A4_half", "A4_0.25"])
    assert len(df) == 6 and list(df["scenario"].unique()) == ["A4_half", "A4_0.25"]
    sota = df[(df["scenario"] == "A4_half") & (df["method"] == "sota")].set_index("mu")
    assert not sota.loc[0.12, "reproduces_paper"] and sota.loc[0.25, "reproduces_paper"]  # 13.75 vs 13.51 +- 0.3
    assert sota["paper_fold_cm"].eq(13.51).all()
    intu = df[(df["scenario"] == "A4_half") & (df["method"] == "intuitive")].set_index("mu")
    assert intu.loc[0.25, "reproduces_paper"] and not intu.loc[0.12, "reproduces_paper"]  # no fold never does
    assert "| A4_half (14.85 cm) | intuitive | no fold | 12.22 / 52 | 12.31 ± 0.63 (INT) | 0.25 |" in md
    assert "| A4_half (14.85 cm) | sota | 10.10 / 94 | 13.75 / 22 | 13.51 ± 0.13 (SOTA) | 0.25 |" in md
    assert "| A4_0.25 (12.50 cm) | sota | infeasible | infeasible | - | - |" in md
    assert "mu = 0.12 (paper's)" in md
    # the files and the figure: the rules end to end (tests/experiments/test_experiments.py, tiny config)


def test_sweep_executes_each_method_at_each_coefficient(tmp_path):
    """A push-and-lift on a coarse sheet: the far edge slides less on a stickier table (and not at all on a very
    sticky one); a method without a trajectory file is no_trajectory at every coefficient; a trajectory that puts
    the jaw into the table is infeasible at every coefficient."""
    t = np.linspace(0, 1, 12)
    _write(tmp_path / "A4_half.csv", 0.2 + 0.6 * t, 0.6 + 0.9 * t, 0.4 + 0.6 * t)  # the network's plan's file
    _write(tmp_path / "A4_half_sota.csv", 0.5 + 3 * t, 0.5 - 0.48 * t, 0.5 + 3.5 * t)  # ends at alpha 4, z 1 mm
    sc = experiment_scenario("A4_half", PAPERS)
    rows = sweep_scenario(sc, ["nfm_open", "sota", "intuitive"], [0.05, 0.12, 5.0], root=tmp_path,
                          resolution=COARSE, log=lambda *_: None)
    df = pd.DataFrame(rows)
    assert len(df) == 9 and list(df.columns) == list(COLUMNS)
    plan = df[df["method"] == "nfm_open"].set_index("mu")
    assert (plan["status"] == "completed").all()
    assert plan.loc[0.05, "sliding_m"] > plan.loc[0.12, "sliding_m"] > 2 * abs(plan.loc[5.0, "sliding_m"])
    assert plan.loc[0.12, "fold_length_m"] == pytest.approx(0.5 * (0.297 - plan.loc[0.12, "sliding_m"]), abs=1e-12)
    assert (df.loc[df["method"] == "sota", "status"] == "infeasible").all()
    assert (df.loc[df["method"] == "intuitive", "status"] == "no_trajectory").all()
