"""Prediction against the referee: each plan's predicted peak whole-sheet demand beside the sliding the simulated
robot measures when it executes the plan (``results/tables/sliding_prediction.{md,csv}``, docs/planning.md).

The prediction is :func:`paperfold.manifold.quantities.sheet_demand` along the plan's points: for a sheet plan its
sidecar's ``peak_demand`` (the points sent, a flip's checked by the whole-sheet DER), for any other plan the dataset's
fields (:class:`~paperfold.planning.sheet.SheetManifold`) read at its points (points outside ``W`` are not
predicted; the share of them is a column). The measurement is :func:`paperfold.referee.planar.execute.execute`,
unperturbed.
"""

from __future__ import annotations

import numpy as np

from paperfold.experiments.markdown import cell, table_lines
from paperfold.manifold.quantities import sheet_demand
from paperfold.referee.core import InfeasibleTrajectory
from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet import sheet_profile
from paperfold.trajectory import read_trajectory

__all__ = ["COLUMNS", "predicted_peak", "prediction_row", "render_markdown"]

COLUMNS = ("scenario", "method", "predicted_peak_demand", "peak_index", "points_outside_w", "mu_s",
           "predicted_to_slide", "status", "sliding_mm", "fold_error_mm", "completed", "sheet_lost", "failure")


def predicted_peak(traj_path, sm, length_m: float) -> tuple[float, int, int, str]:
    """``(peak D, its row, points outside W, method)`` of a trajectory file."""
    df, meta = read_trajectory(traj_path)
    method = str(meta.get("method", "nfm"))
    if meta.get("objective") == "sheet":
        return float(meta["peak_demand"]), int(meta["peak_index"]), 0, method
    lgb = float(meta["scenario"]["lgb_m"])
    x, z = df["x_bar"].to_numpy(float), df["z_bar"].to_numpy(float)
    f = sm.table(x, z)
    d = sheet_demand(f["fx_bar"], f["fn_bar"], f["ls_bar"], length_m / lgb)
    d = np.where(sm.workspace.contains(x, z), d, np.nan)
    if not np.isfinite(d).any():
        return float("nan"), -1, int(len(d)), method
    k = int(np.nanargmax(d))
    return float(d[k]), k, int(np.count_nonzero(~np.isfinite(d))), method


def prediction_row(scenario: str, traj_path, sm, paper: dict, mu_s: float, mu_k: float) -> dict:
    """One row of the table: the prediction and the unperturbed execution of ``traj_path`` on ``paper``."""
    peak, k, outside, method = predicted_peak(traj_path, sm, float(paper["length"]))
    poses, meta = load_trajectory(traj_path)
    sc = meta["scenario"]
    row = {"scenario": scenario, "method": method, "predicted_peak_demand": peak, "peak_index": k,
           "points_outside_w": outside, "mu_s": mu_s,
           "predicted_to_slide": bool(peak > mu_s) if np.isfinite(peak) else None}
    try:
        ex = execute(poses, float(sc["C_m"]), float(paper["length"]), float(paper["width"]), float(sc["lgb_m"]),
                     profile=sheet_profile(sc["paper"]), mu_s=mu_s, mu_k=mu_k)
    except InfeasibleTrajectory as e:  # the jaw refuses the plan before anything moves: nothing is measured
        return row | {"status": "infeasible", "sliding_mm": float("nan"), "fold_error_mm": float("nan"),
                      "completed": False, "sheet_lost": False, "failure": str(e)}
    s = ex.summary()
    lost = not np.isfinite(s["fold_length_m"])
    return row | {"status": s["status"], "sliding_mm": 1e3 * s["sliding_m"], "fold_error_mm": 1e3 * s["fold_error_m"],
                  "completed": bool(s["completed"]), "sheet_lost": bool(lost), "failure": s["failure"]}


def render_markdown(rows: list[dict], note: str = "") -> str:
    """``sliding_prediction.md``: the table and what each column is."""
    head = ("| scenario | method | predicted peak D | at row | points outside W | predicted to slide (D > μ_s) "
            "| status | measured sliding [mm] | fold - C/2 [mm] | sheet on the table |")
    body = []
    for r in rows:
        pred = "N/A" if r["predicted_to_slide"] is None else ("yes" if r["predicted_to_slide"] else "no")
        flag = " **(predicted below μ_s, slid more than 0.5 mm)**" if (
            r["predicted_to_slide"] is False and abs(r["sliding_mm"]) > 0.5) else ""
        body.append(f"| {r['scenario']} | {r['method']} | {cell(r['predicted_peak_demand'], '{:.4f}')} "
                     f"| {r['peak_index']} | {r['points_outside_w']} | {pred} | {r['status']} "
                     f"| {cell(r['sliding_mm'], '{:.3f}')}{flag} | {cell(r['fold_error_mm'], '{:.3f}')} "
                     f"| {'N/A' if r['status'] == 'infeasible' else ('no' if r['sheet_lost'] else 'yes')} |")
    lines = ["# Sliding: predicted peak whole-sheet demand against the simulated robot", "",
             *table_lines(head, body), "",
             "- *predicted peak D*: the largest whole-sheet friction demand `|F_x| / (F_n + l̄ - l̄_s)` along the "
             "plan: the sheet plans' own (`peak_demand` of the sidecar), the other plans' read from the DER "
             "dataset's fields at their points inside `W` (*points outside W*: not predicted).",
             "- *measured*: `paperfold.referee.planar.execute.execute` unperturbed, μ_s = μ_k as in the column; "
             "sliding of the far edge, fold length after the ideal crease minus C/2; *status* `infeasible`: the "
             "gripper's jaw refuses the plan before anything moves, so nothing is measured.",
             ]
    if note:
        lines.append(f"- {note}")
    return "\n".join(lines) + "\n"
