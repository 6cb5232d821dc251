"""The agreement table of the two referees (paperfold.experiments.agreement)."""

import math

import pytest

from paperfold.experiments.agreement import AGREEMENT_COLUMNS, agreement_markdown, agreement_rows


def _row(**kw):
    base = {c: math.nan if c.endswith(("_m", "_s")) else "" for c in AGREEMENT_COLUMNS}
    return base | {"scenario": "A4_half", "method": "nfm_open", "planar_status": "completed",
                   "mujoco_status": "completed"} | kw


def test_the_table_flags_a_disagreement_above_2_mm_and_shows_missing_figures_as_dashes():
    rows = [_row(planar_sliding_m=7.29e-3, mujoco_sliding_m=6.88e-3, sliding_diff_m=-0.41e-3, mujoco_cpu_s=32.6),
            _row(method="sota", planar_sliding_m=1e-3, mujoco_sliding_m=4.5e-3, sliding_diff_m=3.5e-3),
            _row(method="intuitive", planar_status="no_trajectory", mujoco_status="no_trajectory")]
    lines = agreement_markdown(rows).splitlines()
    nfm, sota, intuitive = (next(x for x in lines if f"| {m} |" in x) for m in ("nfm_open", "sota", "intuitive"))
    assert "| 7.29 | 6.88 | -0.41 |" in nfm and ">2 mm" not in nfm and "32.6" in nfm
    assert "3.50 **>2 mm**" in sota
    assert "| - | - | - |" in intuitive and "no_trajectory / no_trajectory" in intuitive


def test_the_diagonal_square_is_refused():
    class Square:  # the one attribute the refusal reads, before any file or engine
        name, profile = "OR_0.30", "diagonal"

    with pytest.raises(ValueError, match="rectangles only"):
        agreement_rows(Square(), ["sota"])


@pytest.mark.slow
def test_one_cell_runs_both_engines(tmp_path):
    import yaml

    from paperfold.cli import main
    from paperfold.experiments.grid import get_method
    from paperfold.planning.scenarios import PlanningSettings, experiment_scenario

    conf = yaml.safe_load(open("config.yaml"))
    spec = experiment_scenario("A4_half", conf["papers"], [], PlanningSettings.from_dict(conf["planning"]))
    path = get_method("intuitive").trajectory_path(spec.plan, tmp_path)
    assert main(["baseline", "--method", "intuitive", "--paper", "A4", "--out", str(path), "--json"]) == 0
    (row,) = agreement_rows(spec, ["intuitive"], root=tmp_path)
    assert row["planar_status"] == "completed" and row["mujoco_status"] in ("completed", "no_fold")
    assert row["sliding_diff_m"] == pytest.approx(row["mujoco_sliding_m"] - row["planar_sliding_m"])
    assert row["mujoco_cpu_s"] > 0 and row["trajectory_sha256"]
