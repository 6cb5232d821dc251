"""The experiment grid's tables: trials merged into ``results/experiments/trials.parquet``, the fold results per
scenario and method (``results/tables/fold_results.{md,csv}``), the paper's Table II beside the simulated
numbers (``results/tables/width_study.{md,csv}``) and beside both engines' (``results/tables/width_study_3d.{md,csv}``,
docs/referee3d.md, "The width study in 3D"), each a markdown table and its csv (:mod:`paperfold.experiments.markdown`).

Statistics: mean and *sample* standard deviation (``ddof = 1``; NaN below two values) over the trials that have a
figure, i.e. every trial except those with no trajectory (a failed plan), an execution that could not start, one
that ended without a fold (``no_fold``: the sheet lifted off the table, its far edge behind the grip, a top layer
longer than the bottom one) and one refused because a waypoint puts the gripper's jaw below the table
(``infeasible``); those count as failed, ``no_fold`` and ``infeasible`` each in a column of its own as well, and
never enter a fold length. Trials that stopped before the last waypoint (``incomplete``) keep their figure (the
edge put at ``C`` from where the sheet was left, :mod:`paperfold.referee.planar.execute`) and are counted in their own
column. Snaps: their count over all trials, and the largest energy one released (over the sheet's weight: the
drop of the sheet's weight that releases as much) and the largest jump of any trial.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from paperfold.experiments.grid import schema
from paperfold.experiments.markdown import cell, table_lines, write_md_csv
from paperfold.experiments.reference import TABLE_II, TABLE_II_METHODS
from paperfold.provenance import atomic_path, dumps, file_sha256
from paperfold.referee.core import FAILED

__all__ = ["METHOD_ORDER", "QUANTITIES", "TrialsError", "fold_results", "grid_sensitivity", "merge_trials", "plus_minus", "read_trials",
           "strip_scenario", "summarise", "width_study", "width_study_3d", "write_fold_results",
           "write_grid_sensitivity", "write_width_study", "write_width_study_3d"]

#: the figures summarised, with their unit scale for the markdown table
QUANTITIES = {"fold_length": ("fold_length_m", 100.0, "cm"), "fold_error": ("fold_error_m", 1e3, "mm"),
              "sliding": ("sliding_m", 1e3, "mm"), "spin_error": ("spin_error_deg", 1.0, "deg")}
METHOD_ORDER = ("intuitive", "sota", "nfm_open", "closed_loop", "sheet_open", "sheet_closed")


class TrialsError(ValueError):
    """A shard of the grid that does not belong to this merge (schema, code version, duplicate trials)."""


def merge_trials(shards, out_path, provenance: dict, code_version: str | None = None) -> pd.DataFrame:
    """One row per trial from the grid's shards, sorted by scenario, method and trial, written atomically with
    the shards' hashes in its metadata. A shard of another schema or code version, or a trial twice: an error
    naming the file, and nothing is written."""
    sch = schema()
    tables, hashes = [], {}
    for p in shards:
        try:
            t = pq.read_table(p)
        except (OSError, pa.ArrowInvalid) as e:
            raise TrialsError(f"{p}: not a readable trial shard ({e})") from None
        if t.schema.remove_metadata() != sch:
            raise TrialsError(f"{p}: a trial shard of another schema (columns {t.column_names})")
        meta = json.loads((t.schema.metadata or {}).get(b"paperfold.provenance", b"{}"))
        if code_version is not None and meta.get("code_version") != code_version:
            raise TrialsError(f"{p}: made by code version {meta.get('code_version')}, not {code_version}; rerun it")
        tables.append(t.replace_schema_metadata(None))
        hashes[str(p)] = file_sha256(p)
    table = pa.concat_tables(tables) if tables else sch.empty_table()
    df = table.to_pandas()
    dup = df.duplicated(["scenario", "method", "trial"])
    if dup.any():
        r = df[dup].iloc[0]
        raise TrialsError(f"trial {r['trial']} of {r['scenario']} / {r['method']} is in more than one shard")
    df = df.sort_values(["scenario", "method", "trial"], kind="stable").reset_index(drop=True)
    out = pa.Table.from_pandas(df, schema=sch, preserve_index=False).replace_schema_metadata(
        {"paperfold.provenance": dumps({**provenance, "shards": hashes})})
    with atomic_path(out_path) as tmp:
        pq.write_table(out, tmp)
    return df


def _stats(v: pd.Series) -> tuple[float, float]:
    v = pd.to_numeric(v, errors="coerce").to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    mean = float(np.mean(v)) if v.size else math.nan
    std = float(np.std(v, ddof=1)) if v.size >= 2 else math.nan
    return mean, std


def _order(df: pd.DataFrame, scenarios=None) -> list[tuple[str, str]]:
    seen = list(dict.fromkeys(df["scenario"])) if scenarios is None else list(scenarios)
    meth = [m for m in METHOD_ORDER if m in set(df["method"])] + sorted(set(df["method"]) - set(METHOD_ORDER))
    pairs = set(zip(df["scenario"], df["method"]))
    return [(s, m) for s in seen for m in meth if (s, m) in pairs]


def summarise(df: pd.DataFrame, scenarios=None) -> pd.DataFrame:
    """Mean and sample sigma of fold length, fold error, sliding and spin error per scenario and method, with the
    counts of trials, failed trials (no figure) and incomplete ones, the snap events and the CPU time."""
    rows = []
    for s, m in _order(df, scenarios):
        g = df[(df["scenario"] == s) & (df["method"] == m)]
        ok = g[~g["status"].isin(FAILED)]
        row = {"scenario": s, "method": m, "paper": g["paper"].iloc[0], "crease": g["crease"].iloc[0],
               "width_m": float(g["width_m"].iloc[0]), "target_fold_length_m": float(g["target_fold_length_m"].iloc[0]),
               "n_trials": len(g), "n_failed": int(g["status"].isin(FAILED).sum()),
               "n_incomplete": int((g["status"] == "incomplete").sum()),
               "n_no_fold": int((g["status"] == "no_fold").sum()),
               "n_infeasible": int((g["status"] == "infeasible").sum()),
               "n_sensitive": int(g["sensitive"].fillna(False).astype(bool).sum()) if "sensitive" in g else 0,
               "snap_events": int(g["snap_events"].fillna(0).sum()),
               "snap_energy_max_m": _max(g, "snap_energy_max_m"), "snap_jump_max_m": _max(g, "snap_jump_max_m"),
               "cpu_seconds_mean": _stats(g["cpu_seconds"])[0]}
        for q, (col, _, _) in QUANTITIES.items():
            row[f"{q}_mean"], row[f"{q}_std"] = _stats(ok[col])
        bad = g[g["status"].isin(FAILED) | (g["status"] == "incomplete")]
        why = bad["no_fold_reason"] if "no_fold_reason" in bad else pd.Series("", index=bad.index)
        reasons = sorted(set(np.where(why.fillna("") != "", "no fold: " + why.fillna(""), bad["failure"].fillna("")))
                         - {""})
        row["failures"] = " | ".join(r[:160] for r in reasons[:3])
        rows.append(row)
    return pd.DataFrame(rows)


def _max(g: pd.DataFrame, col: str) -> float:
    """The largest finite value of a column of the trials (NaN where none has one, or the column is absent)."""
    if col not in g:
        return math.nan
    v = pd.to_numeric(g[col], errors="coerce").to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def _snaps(n: int, energy_m: float, jump_m: float) -> str:
    if not n:
        return "0"
    if not (math.isfinite(energy_m) and math.isfinite(jump_m)):
        return str(n)
    return f"{n} (≤ {1e3 * energy_m:.2f} / {1e3 * jump_m:.0f})"


def plus_minus(mean: float, std: float, scale: float, digits: int) -> str:
    """``scale * mean ± scale * std`` with ``digits`` decimals (the mean alone where ``std`` is NaN, N/A where the
    mean is)."""
    if not math.isfinite(mean):
        return "N/A"
    s = f"{scale * mean:.{digits}f}"
    return s + (f" ± {scale * std:.{digits}f}" if math.isfinite(std) else "")


def fold_results(df: pd.DataFrame, scenarios=None) -> tuple[pd.DataFrame, str]:
    """The summary (:func:`summarise`) and its markdown table."""
    summ = summarise(df, scenarios)
    head = ("| scenario | method | trials | failed | no fold | infeasible | incomplete | C/2 [cm] | fold length [cm] | "
            "fold error [mm] | sliding [mm] | spin error [deg] | snaps (largest energy [mm] / jump [mm]) | "
            "CPU-s / trial |")
    lines = table_lines(head, [])
    for r in summ.itertuples():
        lines.append(
            f"| {r.scenario} | {r.method} | {r.n_trials} | {r.n_failed} | {r.n_no_fold} | {r.n_infeasible} | "
            f"{r.n_incomplete}{f' ({r.n_sensitive} sensitive)' if r.n_sensitive else ''} | "
            f"{100 * r.target_fold_length_m:.2f} | {plus_minus(r.fold_length_mean, r.fold_length_std, 100, 2)} | "
            f"{plus_minus(r.fold_error_mean, r.fold_error_std, 1e3, 1)} | "
            f"{plus_minus(r.sliding_mean, r.sliding_std, 1e3, 1)} | "
            f"{plus_minus(r.spin_error_mean, r.spin_error_std, 1, 2)} | "
            f"{_snaps(r.snap_events, r.snap_energy_max_m, r.snap_jump_max_m)} | {r.cpu_seconds_mean:.2f} |")
    notes = [
        "",
        "- Mean ± sample σ over the trials with a figure; *failed*: every trial without one: no trajectory (a "
        "failed plan), an execution that could not start, *no fold* (the sheet lifted off the table, e.g. sprung "
        "up after a snap-through; its far edge ended behind the grip; or the top layer would be longer than the "
        "bottom one) and *infeasible* (a waypoint puts the gripper's jaw, robot.jaw.depth_m, below the table: "
        "refused, not executed), these two also counted in their own columns and never averaged into a fold "
        "length; *incomplete*: the sheet could not follow the trajectory to its end, the fold length puts the edge "
        "at C from where it stopped (counted in the mean).",
        "- *Snaps*: snap-through events in all trials; in brackets the largest energy one released, as the drop "
        "of the sheet's weight that releases as much [mm], and the largest node jump [mm] (a tiny jump of the "
        "lift-off front releases far less than a snap-through).",
        "- Fold error = fold length − C/2; sliding = the far edge's displacement along +x (mean of the two halves); "
        "spin error = atan((fold_left − fold_right) / w), the two halves simulated as two rods with their own "
        "friction (this project's model of the paper's uneven table). In an incomplete trial the two halves may "
        "have stopped at different waypoints; its spin error then compares unlike states and can be large.",
    ]
    notes.append("- *Sensitive*: an incomplete trial run a second time with every input nudged by "
                 "experiments.sensitivity_rel (paperfold.experiments.grid.run_trial) whose status then differs: its "
                 "verdict is one of round-off (the rule grid_sensitivity nudges every trial).")
    bad = summ[summ["failures"] != ""]
    for r in bad.itertuples():
        notes.append(f"- {r.scenario} / {r.method}: {r.failures}")
    if "sensitive" in df:
        flipped = df[df["sensitive"].fillna(False).astype(bool)]
        for r in flipped.sort_values(["scenario", "method", "trial"], kind="stable").itertuples():
            notes.append(f"- Sensitive: {r.scenario} / {r.method} trial {r.trial}: {r.status} "
                         f"({r.completed_waypoints} of {r.waypoints} waypoints, fold {cell(1e3 * r.fold_length_m, '{:.2f}')} "
                         f"mm), nudged {r.nudged_status} (fold {cell(1e3 * r.nudged_fold_length_m, '{:.2f}')} mm); "
                         f"decided by: {str(r.failure)[:240]}")
    return summ, "\n".join(lines + notes) + "\n"


def write_fold_results(df: pd.DataFrame, md_path, csv_path, scenarios=None) -> pd.DataFrame:
    """:func:`fold_results` as markdown and csv, each written atomically."""
    summ, md = fold_results(df, scenarios)
    write_md_csv(summ, md_path, csv_path, "# Fold results (simulated robot)\n\n" + md)
    return summ


def strip_scenario(df: pd.DataFrame, paper: str, width_cm: float) -> str | None:
    """The grid's half-fold scenario of ``paper`` whose width is that of the reference row: the paper itself
    (``{paper}_half``) for the full width, else the narrow strip nearest ``width_cm`` (within 0.5 cm)."""
    half = df[(df["paper"] == paper) & (df["crease"] == "half")]
    if half.empty:
        return None
    own = f"{paper}_half"
    if width_cm > 10:
        return own if own in set(half["scenario"]) else None
    strips = half[half["scenario"] != own].groupby("scenario")["width_m"].first()
    if strips.empty:
        return None
    d = (100 * strips - width_cm).abs()
    return d.idxmin() if d.min() <= 0.5 else None


def width_study(df: pd.DataFrame, reference: dict | None = None) -> tuple[pd.DataFrame, str]:
    """Table II: per paper, width and method the simulated fold length and spin error beside the paper's."""
    reference = TABLE_II if reference is None else reference
    summ = summarise(df)
    rows = []
    extra = [m for m in METHOD_ORDER if m in set(summ["method"])]  # the grid's methods the paper did not run
    for (paper, w_cm), by_method in reference.items():
        sc = strip_scenario(df, paper, w_cm)
        for m, ref in list(by_method.items()) + [(m, {}) for m in extra if m not in by_method]:
            got = summ[(summ["scenario"] == sc) & (summ["method"] == m)] if sc else summ.iloc[0:0]
            r = got.iloc[0] if len(got) else None
            fold_ref, spin_ref = ref.get("fold_cm"), ref.get("spin_deg")
            rows.append({
                "paper": paper, "width_cm": w_cm, "method": m, "label": TABLE_II_METHODS.get(m, m),
                "scenario": sc or "", "sim_width_cm": 100 * float(r["width_m"]) if r is not None else math.nan,
                "target_cm": 100 * float(r["target_fold_length_m"]) if r is not None else math.nan,
                "n_trials": int(r["n_trials"]) if r is not None else 0,
                "n_failed": int(r["n_failed"]) if r is not None else 0,
                "n_no_fold": int(r["n_no_fold"]) if r is not None else 0,
                "n_infeasible": int(r["n_infeasible"]) if r is not None else 0,
                "sim_fold_mean_cm": 100 * r["fold_length_mean"] if r is not None else math.nan,
                "sim_fold_std_cm": 100 * r["fold_length_std"] if r is not None else math.nan,
                "paper_fold_mean_cm": fold_ref[0] if fold_ref else math.nan,
                "paper_fold_std_cm": fold_ref[1] if fold_ref else math.nan,
                "sim_spin_mean_deg": r["spin_error_mean"] if r is not None else math.nan,
                "sim_spin_std_deg": r["spin_error_std"] if r is not None else math.nan,
                "paper_spin_mean_deg": spin_ref[0] if spin_ref else math.nan,
                "paper_spin_std_deg": spin_ref[1] if spin_ref else math.nan,
            })
    out = pd.DataFrame(rows)
    head = ("| paper | w [cm] | method | scenario | trials (failed) | fold sim [cm] | fold paper [cm] | "
            "sim − paper [cm] | spin sim [deg] | spin paper [deg] |")
    lines = table_lines(head, [])
    for r in out.itertuples():
        ran = "not run" if not r.scenario or r.n_trials == 0 else f"{r.n_trials} ({r.n_failed})"
        if r.n_no_fold or r.n_infeasible:
            ran += f": {r.n_no_fold} no fold, {r.n_infeasible} infeasible"
        diff = r.sim_fold_mean_cm - r.paper_fold_mean_cm
        diff_s = f"{diff:+.2f}" if math.isfinite(diff) else "-"
        lines.append(
            f"| {r.paper} | {r.width_cm:g} | {r.label} | {r.scenario or '-'} | {ran} | "
            f"{plus_minus(r.sim_fold_mean_cm, r.sim_fold_std_cm, 1, 2)} | "
            f"{plus_minus(r.paper_fold_mean_cm, r.paper_fold_std_cm, 1, 2)} | {diff_s} | "
            f"{plus_minus(r.sim_spin_mean_deg, r.sim_spin_std_deg, 1, 2)} | "
            f"{plus_minus(r.paper_spin_mean_deg, r.paper_spin_std_deg, 1, 2)} |")
    notes = ["", "- Paper: Choi, Tong et al., IEEE T-ASE 2024, Table II (real robot, 10 trials each; "
             "`paperfold.experiments.reference.TABLE_II`). N/A in the paper: the SOTA baseline failed to fold "
             "cardboard. "
             "Simulated: mean ± sample σ of this grid's trials (results/experiments/trials.parquet).",
             "- sheet_open, sheet_closed: this project's sheet planner (docs/planning.md), open loop and in "
             "Algorithm 2 with its own objective's replans; the paper has no such rows (N/A).",
             "- In this simulation the sheet is width-free in its nondimensional units (the width cancels from "
             "L_gb), so a narrow strip folds like the wide sheet and only the spin error, "
             "atan((fold_left − fold_right) / w), grows as 1/w. The same trials on a 3D sheet of the true width: "
             "results/tables/width_study_3d.md (docs/referee3d.md; not part of `all`)."]
    return out, "\n".join(lines + notes) + "\n"


def write_width_study(df: pd.DataFrame, md_path, csv_path) -> pd.DataFrame:
    """:func:`width_study` as markdown and csv, each written atomically."""
    out, md = width_study(df)
    write_md_csv(out, md_path, csv_path, "# Influence of the paper's width (Table II), simulated beside the paper\n\n"
                 + md)
    return out


def read_trials(path) -> pd.DataFrame:
    """The merged trials (:func:`merge_trials`)."""
    return pd.read_parquet(Path(path))


def width_study_3d(planar: pd.DataFrame, mujoco: pd.DataFrame,
                   reference: dict | None = None) -> tuple[pd.DataFrame, str]:
    """Table II's width study with both engines: per paper, width and method of ``mujoco`` (the 3D trial rows)
    the fold length and spin error of the planar grid's trials (``planar``), of the 3D trials and of the paper.
    Returns ``(DataFrame, markdown)``."""
    p, _ = width_study(planar, reference)
    q, _ = width_study(mujoco, reference)
    keys = ["paper", "width_cm", "method"]
    q = q[q["n_trials"] > 0]  # the cells the 3D trials ran
    cols = ["n_trials", "n_failed", "n_no_fold", "n_infeasible", "sim_fold_mean_cm", "sim_fold_std_cm",
            "sim_spin_mean_deg", "sim_spin_std_deg"]
    out = p.merge(q[keys + cols], on=keys, how="inner", suffixes=("_planar", "_3d"))
    for df, tag in ((planar, "planar"), (mujoco, "3d")):  # the far edge's sliding over the trials that folded
        sm = summarise(df)[["scenario", "method", "sliding_mean", "sliding_std"]]
        out = out.merge(sm.rename(columns={"sliding_mean": f"sliding_{tag}_mean_m",
                                           "sliding_std": f"sliding_{tag}_std_m"}), on=["scenario", "method"],
                        how="left")
    head = ("| paper | w [cm] | method | 3D trials (failed) | fold planar [cm] | fold 3D [cm] | fold paper [cm] | "
            "spin planar [deg] | spin 3D [deg] | spin paper [deg] | sliding planar [mm] | sliding 3D [mm] |")
    lines = table_lines(head, [])
    for r in out.itertuples():
        ran_s = f"{r.n_trials_3d} ({r.n_failed_3d})"
        if r.n_no_fold_3d or r.n_infeasible_3d:
            ran_s += f": {r.n_no_fold_3d} no fold, {r.n_infeasible_3d} infeasible"
        lines.append(
            f"| {r.paper} | {r.width_cm:g} | {r.label} | {ran_s} | "
            f"{plus_minus(r.sim_fold_mean_cm_planar, r.sim_fold_std_cm_planar, 1, 2)} | "
            f"{plus_minus(r.sim_fold_mean_cm_3d, r.sim_fold_std_cm_3d, 1, 2)} | "
            f"{plus_minus(r.paper_fold_mean_cm, r.paper_fold_std_cm, 1, 2)} | "
            f"{plus_minus(r.sim_spin_mean_deg_planar, r.sim_spin_std_deg_planar, 1, 2)} | "
            f"{plus_minus(r.sim_spin_mean_deg_3d, r.sim_spin_std_deg_3d, 1, 2)} | "
            f"{plus_minus(r.paper_spin_mean_deg, r.paper_spin_std_deg, 1, 2)} | "
            f"{plus_minus(r.sliding_planar_mean_m, r.sliding_planar_std_m, 1e3, 2)} | "
            f"{plus_minus(r.sliding_3d_mean_m, r.sliding_3d_std_m, 1e3, 2)} |")
    notes = ["", "- Planar: the grid's trials (results/experiments/trials.parquet). 3D: the same trials (seeds, "
             "frictions per half, true L_gb, jitter) on the MuJoCo sheet of the true width (docs/referee3d.md, "
             "\"The width study in 3D\"). Paper: Choi, Tong et al., IEEE T-ASE 2024, Table II (real robot). "
             "Mean ± sample σ over the trials that folded.",
             "- The closed-loop methods run on the planar engine only; they are not in this table."]
    return out, "\n".join(lines + notes) + "\n"


def write_width_study_3d(planar: pd.DataFrame, mujoco: pd.DataFrame, md_path, csv_path,
                         provenance: dict | None = None) -> pd.DataFrame:
    """:func:`width_study_3d` as markdown and csv, each written atomically, ``provenance`` in the markdown's last
    line and the csv's sidecar."""
    out, md = width_study_3d(planar, mujoco)
    write_md_csv(out, md_path, csv_path,
                 "# Influence of the paper's width (Table II) on both engines: planar rod and 3D sheet\n\n" + md,
                 provenance)
    return out


#: a fold length that moves by more than this under the nudge is listed (a continuous figure moves by round-off,
#: about rel times the sheet's length; a jump of a millimetre is a different branch)
SENSITIVITY_FOLD_TOL_M = 1e-6


def grid_sensitivity(nominal: pd.DataFrame, nudged: pd.DataFrame, rel: float,
                     fold_tol_m: float = SENSITIVITY_FOLD_TOL_M) -> tuple[pd.DataFrame, str]:
    """Every trial of the nominal grid beside the same trial with its inputs nudged by ``rel``
    (:func:`paperfold.experiments.grid.nudge_inputs`): both statuses, both fold lengths, and whether the status
    changed (``status_changed``) or the fold length moved by more than ``fold_tol_m`` (``fold_moved``). Returns the
    per-trial frame and its markdown (a summary per scenario and method, then every changed trial)."""
    keys = ["scenario", "method", "trial"]
    cols = keys + ["status", "fold_length_m", "fold_error_m", "completed_waypoints", "waypoints", "no_fold_reason",
                   "failure"]
    m = nominal[cols].merge(nudged[cols], on=keys, how="outer", suffixes=("_nominal", "_nudged"), indicator=True)
    missing = m[m["_merge"] != "both"]
    if len(missing):
        r = missing.iloc[0]
        raise TrialsError(f"trial {r['trial']} of {r['scenario']} / {r['method']} is in only one of the two grids")
    m = m.drop(columns="_merge")
    a, b = m["fold_length_m_nominal"].to_numpy(float), m["fold_length_m_nudged"].to_numpy(float)
    both = np.isfinite(a) & np.isfinite(b)
    m["fold_change_m"] = np.where(both, b - a, np.where(np.isfinite(a) == np.isfinite(b), 0.0, np.nan))
    m["status_changed"] = m["status_nominal"] != m["status_nudged"]
    m["fold_moved"] = ~(np.abs(m["fold_change_m"].fillna(np.inf)) <= fold_tol_m)
    m = m.sort_values(keys, kind="stable").reset_index(drop=True)
    head = "| scenario | method | trials | status changed | fold moved > 1 µm | largest fold change [mm] |"
    lines = table_lines(head, [])
    for (s, meth), g in m.groupby(["scenario", "method"], sort=False):
        ch = g["fold_change_m"].abs()
        big = "N/A" if not np.isfinite(ch).any() else f"{1e3 * np.nanmax(ch.where(np.isfinite(ch))):.3g}"
        lines.append(f"| {s} | {meth} | {len(g)} | {int(g['status_changed'].sum())} | {int(g['fold_moved'].sum())} "
                     f"| {big} |")
    changed = m[m["status_changed"] | m["fold_moved"]]
    notes = ["", f"- Every trial's inputs nudged by a relative {rel:g} (experiments.sensitivity_rel: the waypoints, "
             "the drawn perturbation, the sheet's length and width; paperfold.experiments.grid.nudge_inputs). "
             f"{int(m['status_changed'].sum())} of {len(m)} trials change their status, "
             f"{int(m['fold_moved'].sum())} move their fold by more than {1e6 * fold_tol_m:g} µm."]
    if len(changed):
        notes += ["", "| scenario | method | trial | status (nominal → nudged) | fold [mm] (nominal → nudged) | "
                  "waypoints followed | reason (nominal / nudged) |", "|---|---|---|---|---|---|---|"]
        for r in changed.itertuples():
            why = " / ".join(str(x or "-")[:90] for x in (r.no_fold_reason_nominal or r.failure_nominal,
                                                          r.no_fold_reason_nudged or r.failure_nudged))
            notes.append(f"| {r.scenario} | {r.method} | {r.trial} | {r.status_nominal} → {r.status_nudged} | "
                         f"{cell(1e3 * r.fold_length_m_nominal, '{:.3f}')} → {cell(1e3 * r.fold_length_m_nudged, '{:.3f}')} | "
                         f"{r.completed_waypoints_nominal} → {r.completed_waypoints_nudged} of {r.waypoints_nominal} | "
                         f"{why} |")
    return m, "\n".join(lines + notes) + "\n"


def write_grid_sensitivity(nominal: pd.DataFrame, nudged: pd.DataFrame, rel: float, md_path, csv_path,
                           provenance: dict | None = None) -> pd.DataFrame:
    """:func:`grid_sensitivity` as markdown and csv, each written atomically."""
    out, md = grid_sensitivity(nominal, nudged, rel)
    write_md_csv(out, md_path, csv_path, "# The grid under a nudge of its inputs (round-off sensitivity)\n\n" + md,
                 provenance)
    return out
