"""Physics re-checks of planned paths: the DER solved again at points along a trajectory.

The network is trained and tested on DER families; this asks the question a robot needs answered: *where
this path goes*, does the network say what the physics says? :func:`verify_trajectory` takes a trajectory
file (any method's: the planner's, the SOTA baseline's, the semicircle's), picks ``points`` rows evenly
along it, solves the suspended region there with the DER (:func:`paperfold.manifold.sampling.simulate_along`:
:func:`~paperfold.manifold.sampling.simulate_point`, warm-started from the previous point of the path) and reports:

- the network's errors there, ``|network - DER|`` of ``lambda``, ``alpha`` and ``l_s_bar`` (median and
  worst), over the solved points inside the workspace W (the only points the network answers for), and
  inside the model's part of the path (up to the sidecar's ``valid_until``);
- the error of the trajectory's own ``alpha`` column (what the robot is sent) against the DER;
- the physics' own ``lambda`` profile along the path (each point's DER ``lambda``), its largest value and
  the share above ``mu_s`` (:func:`paperfold.manifold.quantities.share_above`);
- the DER's ``l_s`` against the sheet: the points that would need more sheet than there is;
- the points with no valid DER equilibrium (with the reason): the path leaves the force manifold there.

:func:`verification_table` gathers the per-trajectory reports into ``path_verification.{md,csv}``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from paperfold.defaults import MU_S
from paperfold.experiments.markdown import cell, table_lines, write_md_csv
from paperfold.gripper import TABLE_TOLERANCE_M, jaw_ok, jaw_tip_height, table_violations
from paperfold.manifold.quantities import share_above, sheet_demand
from paperfold.manifold.sampling import PointError, SampleConfig, simulate_along
from paperfold.provenance import code_version, utc_now
from paperfold.trajectory import COLUMNS, read_trajectory

__all__ = ["QUANTITIES", "verify_trajectory", "verification_table", "render_verification_markdown",
           "write_verification_table", "TABLE_COLUMNS"]

#: the network's outputs that are checked against the DER
QUANTITIES = ("lambda", "alpha", "ls_bar")


def _stats(err: np.ndarray) -> dict:
    err = np.asarray(err, dtype=float)
    if err.size == 0:
        return {"median": None, "worst": None, "worst_index": None}
    k = int(np.argmax(err))
    return {"median": float(np.median(err)), "worst": float(err[k]), "worst_index": k}


def verify_trajectory(trajectory_path, model, *, points: int = 16, sample_config=None, mu_s: float | None = None,
                      progress: bool = False, jaw: tuple[float, float] | None = None) -> dict:
    """Re-solve the DER at ``points`` rows spread evenly along a trajectory; the report (a JSON-able dict).

    ``model`` is an :class:`~paperfold.nfm.model.NFM`; ``sample_config`` the DER resolution
    (:class:`~paperfold.manifold.sampling.SampleConfig`, default the dataset's); ``mu_s`` defaults to the sidecar's.
    A trajectory with no rows (a baseline that failed) gives ``status: "no path"``.

    Beside the paper's figures it reports what the sheet planner limits: the whole sheet's friction demand
    ``D = |F_x| / (F_n + l - l_s)`` and the largest curvature ``kappa_bar_max`` of each DER solution, and the jaw's
    tip ``z + d sin(alpha)`` [m] at every row (``jaw = (depth_m, clearance_m)``, default the sidecar's limits; no jaw
    figures without either). Its ``violations`` are the rows that break the table rule every command applies
    (:func:`paperfold.gripper.table_violations`: the tip below the table), the rows ``paperfold execute`` refuses;
    ``within_clearance`` counts those (and the rows above the table closer than ``clearance_m`` where the jaw points
    down, the planners' margin), which no command refuses.
    """
    t0 = time.perf_counter()
    df, meta = read_trajectory(trajectory_path)
    if not isinstance(meta, dict):
        raise ValueError(f"its sidecar {Path(trajectory_path).with_suffix('.json')} is not a JSON object")
    sc = meta.get("scenario", {})
    mu = float(meta.get("mu_s", MU_S) if mu_s is None else mu_s)
    name = f"{sc['paper']}_{sc['crease']}" if "paper" in sc and "crease" in sc else Path(trajectory_path).stem
    report: dict = {"trajectory": str(trajectory_path), "scenario": name, "method": meta.get("method"), "mu_s": mu}
    if df.empty:
        report.update(status="no path", reason=meta.get("reason", "the trajectory has no rows"))
        return report
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points}")
    text = [c for c in df.columns if c in COLUMNS and df[c].dtype.kind not in "biuf"]
    if text:  # every column of the format is a number: text in one is not a trajectory this code wrote
        raise ValueError(f"text in its number column(s) {', '.join(text)}")
    n = len(df)
    idx = np.unique(np.round(np.linspace(0, n - 1, min(points, n))).astype(int))
    x, z = df["x_bar"].to_numpy(float)[idx], df["z_bar"].to_numpy(float)[idx]
    valid_until = int(meta.get("valid_until", n - 1))
    length_bar = sc.get("length_bar") or (sc["length_m"] / sc["lgb_m"] if "length_m" in sc else None)
    results = simulate_along(x, z, sample_config or SampleConfig())
    net = model.predict(x, z)
    rows = []
    for k, (i, r) in enumerate(zip(idx, results)):
        row = {"index": int(i), "x_bar": float(x[k]), "z_bar": float(z[k]),
               "in_workspace": bool(net["in_workspace"][k]),
               "in_model": bool(i <= valid_until),
               "network": {q: float(net[q][k]) for q in QUANTITIES},
               "path_alpha": float(df["alpha"].iloc[i])}
        if isinstance(r, PointError):
            row.update(der=None, reason=str(r))
        else:
            row["der"] = {"lambda": float(r.lam), "alpha": float(r.alpha), "ls_bar": float(r.ls),
                          "kappa_bar_max": float(r.kappa_max),
                          "demand": None if length_bar is None else float(
                              sheet_demand(r.fc[0], r.fc[1], r.ls, length_bar))}
        rows.append(row)
    solved = [r for r in rows if r["der"] is not None]
    judged = [r for r in solved if r["in_workspace"] and r["in_model"]]
    errors = {q: _stats([abs(r["network"][q] - r["der"][q]) for r in judged]) for q in QUANTITIES}
    for q in QUANTITIES:  # worst_index: the trajectory row, not the position in the list
        if errors[q]["worst_index"] is not None:
            errors[q]["worst_index"] = judged[errors[q]["worst_index"]]["index"]
    der_lam = np.array([r["der"]["lambda"] if r["der"] is not None else np.nan for r in rows])
    path_alpha = _stats([abs(r["path_alpha"] - r["der"]["alpha"]) for r in solved if r["in_model"]])
    if path_alpha["worst_index"] is not None:
        path_alpha["worst_index"] = [r for r in solved if r["in_model"]][path_alpha["worst_index"]]["index"]
    der_ls = np.array([r["der"]["ls_bar"] for r in solved]) if solved else np.zeros(0)
    der_d = np.array([r["der"]["demand"] for r in solved if r["der"]["demand"] is not None], dtype=float)
    der_k = np.array([r["der"]["kappa_bar_max"] for r in solved], dtype=float)
    lim = meta.get("limits") or {}
    if jaw is None and "jaw_depth_m" in lim:
        jaw = (float(lim["jaw_depth_m"]), float(lim["jaw_clearance_m"]))
    jaw_rep = None
    if jaw is not None:
        zs, al = df["z"].to_numpy(float), df["alpha"].to_numpy(float)
        tip = jaw_tip_height(zs, al, jaw[0])
        # violations: the table rule every command applies (paperfold.gripper.table_violations, as execute);
        # within_clearance: rows inside the planners' margin where the jaw points down, reported, not refused
        within = np.flatnonzero(~jaw_ok(zs, al, jaw[0], jaw[1], tol=TABLE_TOLERANCE_M))
        jaw_rep = {"depth_m": jaw[0], "clearance_m": jaw[1], "min_tip_m": float(np.min(tip)),
                   "min_tip_index": int(np.argmin(tip)), "violations": int(table_violations(zs, al, jaw[0]).size),
                   "within_clearance": int(within.size)}
    report.update(
        status="ok",
        points=len(rows),
        solved=len(solved),
        no_equilibrium=[{"index": r["index"], "reason": r["reason"]} for r in rows if r["der"] is None],
        judged=len(judged),
        outside_workspace=int(sum(not r["in_workspace"] for r in rows)),
        valid_until=valid_until,
        network_error=errors,
        path_alpha_error=path_alpha,
        der_lambda={"max": None if not np.isfinite(der_lam).any() else float(np.nanmax(der_lam)),
                    "share_above_mu_s": share_above(der_lam, mu),
                    "profile": [[r["index"], None if r["der"] is None else r["der"]["lambda"]] for r in rows]},
        der_ls_bar_max=None if der_ls.size == 0 else float(der_ls.max()),
        der_demand={"max": None if not np.isfinite(der_d).any() else float(np.nanmax(der_d)),
                    "profile": [[r["index"], None if r["der"] is None else r["der"]["demand"]] for r in rows]},
        der_kappa_bar_max=None if der_k.size == 0 else float(der_k.max()),
        kappa_bar_limit=lim.get("kappa_bar_limit"),
        jaw=jaw_rep,
        sheet_length_bar=length_bar,
        beyond_sheet=None if length_bar is None else int(np.count_nonzero(der_ls > length_bar)),
        rows=rows,
        seconds=time.perf_counter() - t0,
    )
    return report


#: columns of path_verification.csv
TABLE_COLUMNS = ("scenario", "method", "status", "points", "solved", "judged", "outside_workspace",
                 "lambda_median", "lambda_worst", "alpha_median", "alpha_worst", "ls_bar_median", "ls_bar_worst",
                 "path_alpha_median", "path_alpha_worst", "der_lambda_max", "der_share_above_mu_s",
                 "der_ls_bar_max", "sheet_length_bar", "beyond_sheet", "valid_until", "trajectory_points",
                 "der_demand_max", "der_kappa_bar_max", "kappa_bar_limit", "jaw_min_tip_m", "jaw_violations")


def _table_row(rep: dict, trajectory_points: int | None = None) -> dict:
    row = dict.fromkeys(TABLE_COLUMNS)
    row.update(scenario=rep.get("scenario"), method=rep.get("method"), status=rep.get("status"))
    if rep.get("status") != "ok":
        return row
    row.update(points=rep["points"], solved=rep["solved"], judged=rep["judged"],
               outside_workspace=rep["outside_workspace"], der_lambda_max=rep["der_lambda"]["max"],
               der_share_above_mu_s=rep["der_lambda"]["share_above_mu_s"], der_ls_bar_max=rep["der_ls_bar_max"],
               sheet_length_bar=rep["sheet_length_bar"], beyond_sheet=rep["beyond_sheet"],
               valid_until=rep["valid_until"], trajectory_points=trajectory_points,
               path_alpha_median=rep["path_alpha_error"]["median"], path_alpha_worst=rep["path_alpha_error"]["worst"],
               der_demand_max=(rep.get("der_demand") or {}).get("max"), der_kappa_bar_max=rep.get("der_kappa_bar_max"),
               kappa_bar_limit=rep.get("kappa_bar_limit"),
               jaw_min_tip_m=(rep.get("jaw") or {}).get("min_tip_m"),
               jaw_violations=(rep.get("jaw") or {}).get("violations"))
    for q in QUANTITIES:
        row[f"{q}_median"] = rep["network_error"][q]["median"]
        row[f"{q}_worst"] = rep["network_error"][q]["worst"]
    return row


def verification_table(reports: list[dict]):
    """The reports as a :class:`pandas.DataFrame` with :data:`TABLE_COLUMNS` (one row per trajectory)."""
    rows = []
    for rep in reports:
        n = None
        if rep.get("status") == "ok":
            n = rep["rows"][-1]["index"] + 1
        rows.append(_table_row(rep, n))
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def _mm(v) -> str:
    return "N/A" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{1e3 * v:.1f}"


def render_verification_markdown(df, accuracy: dict | None = None, note: str = "") -> str:
    """``path_verification.md``: the table, what each column is, and the held-out accuracy beside it."""
    head = ("| scenario | method | DER solved | in W | λ err median | λ err worst | α err median [rad] "
            "| α err worst [rad] | l̄_s err median | l̄_s err worst | path α err worst [rad] | DER max λ "
            "| DER λ > μ_s | DER max l̄_s / sheet | DER max D | DER max κ̄ / limit | jaw tip min [mm] |")
    body = []
    for r in df.to_dict("records"):
        if r["status"] != "ok":
            body.append(f"| {r['scenario']} | {r['method']} | {r['status']} |" + " |" * 14)
            continue
        pct = "N/A" if r["der_share_above_mu_s"] is None or r["der_share_above_mu_s"] != r["der_share_above_mu_s"] \
            else f"{100 * r['der_share_above_mu_s']:.0f} %"
        body.append(
            f"| {r['scenario']} | {r['method']} | {int(r['solved'])}/{int(r['points'])} | {int(r['judged'])} "
            f"| {cell(r['lambda_median'])} | {cell(r['lambda_worst'])} | {cell(r['alpha_median'])} "
            f"| {cell(r['alpha_worst'])} "
            f"| {cell(r['ls_bar_median'])} | {cell(r['ls_bar_worst'])} | {cell(r['path_alpha_worst'])} "
            f"| {cell(r['der_lambda_max'])} | {pct} "
            f"| {cell(r['der_ls_bar_max'], '{:.2f}')} / {cell(r['sheet_length_bar'], '{:.2f}')} "
            f"| {cell(r.get('der_demand_max'))} | {cell(r.get('der_kappa_bar_max'), '{:.2f}')} / "
            f"{cell(r.get('kappa_bar_limit'), '{:.2f}')} | {_mm(r.get('jaw_min_tip_m'))} |")
    lines = ["# Path verification: the DER re-solved along every trajectory", "", *table_lines(head, body), "",
              "- *DER solved*: the points (evenly spread over the path's rows) with a valid DER equilibrium on the "
              "primary branch (`paperfold.manifold.sampling.simulate_along`: `simulate_point`, warm-started along the "
              "path); "
              "the others leave the force manifold (reasons in the per-trajectory JSON).",
              "- *in W*: solved points inside the network's workspace and inside the model's part of the path "
              "(up to the sidecar's `valid_until`); the network's errors |network - DER| are over these.",
              "- *path α err*: the trajectory's own `alpha` column (what the robot is sent: the network's for the "
              "planner, the SOTA model's, the semicircle's tangent) against the DER's no-moment grip angle.",
              "- *DER max λ*, *DER λ > μ_s*: the physics' own friction demand along the path (share of the solved "
              "points). *DER max l̄_s / sheet*: the largest suspended length the DER needs, against the sheet's "
              "`l / L_gb` (above it the path needs more paper than there is).",
              "- *DER max D*: the whole sheet's friction demand `|F_x| / (F_n + l̄ - l̄_s)` of the solved points. "
              "*DER max κ̄ / limit*: their largest curvature `κ_max L_gb`, against the sheet planner's bending limit "
              "`L_gb / r_min` (N/A: a plan that sets none). *jaw tip min*: the lowest height of the gripper jaw's tip "
              "`z + d_jaw sin α` over every row of the path (`robot.jaw`).",
              ]
    if accuracy:
        lines.append(f"- For comparison, the network on held-out DER families (results/model/accuracy.json, "
                     f"λ < {accuracy.get('lambda_below', 1)}): median error λ {cell(accuracy['lambda']['median'])}, "
                     f"α {cell(accuracy['alpha']['median'])} rad, l̄_s {cell(accuracy['ls_bar']['median'])}; worst "
                     f"λ {cell(accuracy['lambda']['max'])}, α {cell(accuracy['alpha']['max'])} rad, "
                     f"l̄_s {cell(accuracy['ls_bar']['max'])}.")
    if note:
        lines.append(f"- {note}")
    return "\n".join(lines) + "\n"


def write_verification_table(report_paths, md_path, csv_path, accuracy_path=None) -> None:
    """Gather per-trajectory reports (JSON files) into ``path_verification.{md,csv}`` (atomic)."""
    reports = [json.loads(Path(p).read_text()) for p in report_paths]
    df = verification_table(reports)
    acc = json.loads(Path(accuracy_path).read_text()) if accuracy_path else None
    text = render_verification_markdown(df, acc, f"paperfold {code_version()}, {utc_now()}.")
    write_md_csv(df, md_path, csv_path, text, float_format="%.6g")
