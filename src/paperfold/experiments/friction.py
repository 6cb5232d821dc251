"""How every open-loop result moves with the table's friction: the friction-sensitivity report.

The paper measured the table's static friction once (:data:`~paperfold.defaults.MU_S`, "using an empirical
method") and the experiment grid uses that value. This report executes each scenario's open-loop trajectories
(the methods of :data:`paperfold.experiments.grid.METHODS` with ``open_loop``) unperturbed at each coefficient of
``experiments.friction_sweep`` (``mu_k = mu_s = mu``), one execution per scenario, method and coefficient, and
puts the paper's Table II (the A4 and cardboard half folds, 21 cm wide) beside the half folds. It is a report,
not a fit: the grid keeps the paper's coefficient.

A cell is *reproduced* at ``mu`` where the simulated fold length is within ``max(sigma, 0.3 cm)`` of the
paper's mean (``sigma`` the paper's standard deviation over its 10 trials, :func:`reproduced_at`).

- :func:`sweep_scenario`: the rows of one scenario (one Snakemake job, ``results/experiments/friction/{scenario}``).
- :func:`friction_table`: the long table (one row per scenario, method and coefficient) and its markdown.
- :func:`write_friction_report`: the table's ``.md`` and ``.csv``, each written atomically (the figure of the long
  table is :func:`paperfold.figures.experiments.plot_friction_sensitivity`).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from paperfold.defaults import JAW_DEPTH_M, MU_S
from paperfold.experiments.grid import get_method
from paperfold.experiments.markdown import table_lines, write_md_csv
from paperfold.experiments.reference import TABLE_II, TABLE_II_METHODS
from paperfold.experiments.tables import METHOD_ORDER
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import file_sha256
from paperfold.referee.core import InfeasibleTrajectory, TrajectoryError
from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet_simulator import ExecutionError

__all__ = ["COLUMNS", "REPRODUCE_FLOOR_CM", "friction_table", "paper_fold", "reproduced_at", "sweep_scenario",
           "write_friction_report"]

#: the smallest agreement that counts as reproducing a Table II cell [cm] (or the paper's sigma, if larger)
REPRODUCE_FLOOR_CM = 0.3
#: one execution's row
COLUMNS = ("scenario", "paper", "crease", "C_m", "method", "mu", "status", "fold_length_m", "target_fold_length_m",
           "sliding_m", "snap_events", "snap_energy_max_m", "completed_waypoints", "waypoints", "failure",
           "cpu_seconds", "trajectory_sha256")


def sweep_scenario(scenario: Scenario, methods, coefficients, root: str | Path = "results/trajectories",
                   resolution: dict | None = None, simulator: dict | None = None,
                   jaw_depth_m: float | None = None, log=print) -> list[dict]:
    """One unperturbed execution of each method's trajectory for ``scenario`` (a
    :class:`~paperfold.planning.scenarios.Scenario`) at each friction coefficient (``mu_k = mu_s``).

    A method without a trajectory (a failed plan) is ``no_trajectory`` at every coefficient; one refused by the
    jaw (:class:`~paperfold.referee.core.InfeasibleTrajectory`) ``infeasible``; one that cannot start ``error``.
    """
    jaw = JAW_DEPTH_M if jaw_depth_m is None else float(jaw_depth_m)
    rows = []
    for name in methods:
        m = get_method(name)
        path = m.trajectory_path(scenario.plan, root)
        base = {"scenario": scenario.name, "paper": scenario.paper, "crease": scenario.crease, "C_m": scenario.c,
                "method": m.name, "target_fold_length_m": 0.5 * scenario.c,
                "trajectory_sha256": file_sha256(path) if path.is_file() else ""}
        try:
            poses, meta = load_trajectory(path)
        except TrajectoryError as e:
            for mu in coefficients:
                rows.append(_row(base, mu, "no_trajectory", failure=str(e)))
            continue
        lgb = float(meta["scenario"].get("lgb_m", scenario.lgb))
        for mu in coefficients:
            t0 = time.process_time()
            try:
                ex = execute(poses, scenario.c, scenario.length, scenario.width, lgb, profile=scenario.profile,
                             mu_s=float(mu), mu_k=float(mu), resolution=resolution or None,
                             simulator=simulator or None, jaw_depth_m=jaw)
            except InfeasibleTrajectory as e:
                r = _row(base, mu, "infeasible", failure=str(e), waypoints=len(poses))
            except (TrajectoryError, ExecutionError, ValueError) as e:
                r = _row(base, mu, "error", failure=f"{type(e).__name__}: {e}", waypoints=len(poses))
            else:
                s = ex.summary()
                r = _row(base, mu, s["status"], fold_length_m=s["fold_length_m"], sliding_m=s["sliding_m"],
                         snap_events=s["snap_events"], snap_energy_max_m=s["snap_energy_max_m"],
                         completed_waypoints=s["completed_waypoints"], waypoints=s["waypoints"],
                         failure=s["no_fold_reason"] or s["failure"] or "")
            r["cpu_seconds"] = time.process_time() - t0
            rows.append(r)
            log(f"{scenario.name} {m.name} mu = {mu:g}: {r['status']}, fold {1e3 * r['fold_length_m']:.1f} mm "
                f"(target {1e3 * r['target_fold_length_m']:.1f}), sliding {1e3 * r['sliding_m']:.1f} mm, "
                f"{r['cpu_seconds']:.1f} CPU-s" + (f"; {r['failure'][:120]}" if r["failure"] else ""))
    return rows


def _row(base: dict, mu: float, status: str, **figures) -> dict:
    nan = math.nan
    r = {"fold_length_m": nan, "sliding_m": nan, "snap_events": 0, "snap_energy_max_m": nan,
         "completed_waypoints": 0, "waypoints": 0, "failure": "", "cpu_seconds": 0.0}
    r |= figures
    return {k: ({**base, "mu": float(mu), "status": status} | r)[k] for k in COLUMNS}


def paper_fold(paper: str, crease: str, method: str, reference: dict | None = None) -> tuple[float, float] | None:
    """Table II's fold length ``(mean, sigma)`` [cm] of ``method`` on the full-width ``paper`` folded in half, or
    ``None`` (not a half fold, a paper or method the table does not have, or the paper's N/A)."""
    reference = TABLE_II if reference is None else reference
    if crease != "half":
        return None
    widths = [w for (p, w) in reference if p == paper]
    if not widths:
        return None
    cell = reference[(paper, max(widths))].get(method) or {}
    return tuple(cell["fold_cm"]) if cell.get("fold_cm") else None


def reproduced_at(mus, folds_cm, paper: tuple[float, float] | None) -> list[float]:
    """The coefficients at which the simulated fold ``folds_cm`` is within ``max(sigma, 0.3 cm)`` of the paper's
    ``(mean, sigma)`` (none without a paper value; a missing fold never reproduces one)."""
    if paper is None:
        return []
    tol = max(float(paper[1]), REPRODUCE_FLOOR_CM)
    return [float(m) for m, f in zip(mus, folds_cm) if np.isfinite(f) and abs(f - paper[0]) <= tol]


def _cell(r) -> str:
    if r.status in ("completed", "incomplete") and math.isfinite(r.fold_length_m):
        s = f"{100 * r.fold_length_m:.2f} / {1e3 * r.sliding_m:.0f}"
        return s + (" (inc.)" if r.status == "incomplete" else "")
    return r.status.replace("_", " ")


def friction_table(rows, scenarios=None, reference: dict | None = None) -> tuple[pd.DataFrame, str]:
    """The long table (one row per scenario, method and coefficient, with the paper's Table II value and whether
    the cell reproduces it) and its markdown (one row per scenario and method, one column per coefficient)."""
    df = pd.DataFrame(list(rows), columns=list(COLUMNS)) if not isinstance(rows, pd.DataFrame) else rows.copy()
    order = list(dict.fromkeys(df["scenario"])) if scenarios is None else [s for s in scenarios
                                                                           if s in set(df["scenario"])]
    methods = [m for m in METHOD_ORDER if m in set(df["method"])] + sorted(set(df["method"]) - set(METHOD_ORDER))
    mus = sorted(set(df["mu"]))
    df["paper_fold_cm"], df["paper_sigma_cm"], df["reproduces_paper"] = math.nan, math.nan, False
    for (s, m), g in df.groupby(["scenario", "method"]):
        ref = paper_fold(g["paper"].iloc[0], g["crease"].iloc[0], m, reference)
        if ref is None:
            continue
        hit = set(reproduced_at(g["mu"], 100 * g["fold_length_m"].where(g["status"].isin(("completed", "incomplete"))),
                                ref))
        df.loc[g.index, "paper_fold_cm"], df.loc[g.index, "paper_sigma_cm"] = ref
        df.loc[g.index, "reproduces_paper"] = g["mu"].isin(hit)
    df["scenario"] = pd.Categorical(df["scenario"], order)
    df["method"] = pd.Categorical(df["method"], methods)
    df = df.sort_values(["scenario", "method", "mu"], kind="stable").reset_index(drop=True)
    df["scenario"], df["method"] = df["scenario"].astype(str), df["method"].astype(str)

    head = ("| scenario (C/2) | method | " + " | ".join(f"mu = {m:g}" + (" (paper's)" if m == MU_S else "")
                                                      for m in mus)
            + " | Table II [cm] | reproduced at mu |")
    lines = table_lines(head, [])
    for (s, m), g in df.groupby(["scenario", "method"], sort=False):
        g = g.set_index("mu")
        cells = [_cell(g.loc[mu]) if mu in g.index else "-" for mu in mus]
        ref = g["paper_fold_cm"].iloc[0]
        ref_s = (f"{ref:.2f} ± {g['paper_sigma_cm'].iloc[0]:.2f} ({TABLE_II_METHODS.get(m, m)})"
                 if math.isfinite(ref) else "-")
        hits = [f"{mu:g}" for mu in g.index[g["reproduces_paper"].to_numpy(dtype=bool)]]
        rep = ", ".join(hits) if hits else ("none" if math.isfinite(ref) else "-")
        lines.append(f"| {s} ({100 * g['target_fold_length_m'].iloc[0]:.2f} cm) | {m} | " + " | ".join(cells)
                     + f" | {ref_s} | {rep} |")
    notes = [
        "",
        "- Each cell: fold length [cm] / sliding of the far edge [mm] of one unperturbed execution at the table's "
        "friction mu (mu_k = mu_s); or its status: *no fold* (the sheet left the table, its far edge ended "
        "behind the grip, or the top layer would be longer than the bottom one), *infeasible* (a waypoint puts "
        "the gripper's jaw below the table: refused at every mu), *no trajectory* (a failed plan), *error*; "
        "*(inc.)*: stopped before the last waypoint, the edge put at C.",
        f"- Table II: the paper's real-robot fold length (mean ± σ over 10 trials, 21 cm wide half folds; Choi, Tong "
        f"et al., IEEE T-ASE 2024); *reproduced at mu*: the coefficients at which the simulated fold is within "
        f"max(σ, {REPRODUCE_FLOOR_CM} cm) of the paper's mean. The paper measured mu_s = {MU_S}; the experiment "
        "grid uses that value. This is a report of the sensitivity, not a fit.",
    ]
    return df, "\n".join(lines + notes) + "\n"


def write_friction_report(rows, md_path, csv_path, scenarios=None, provenance: dict | None = None) -> pd.DataFrame:
    """The friction-sensitivity table (``.md``, ``.csv``), each written atomically (:func:`write_md_csv`);
    ``provenance`` (config values, code version, input hashes) goes into the markdown's closing line (its code
    version, config digest and version) and the csv's sidecar. Returns the long table."""
    df, md = friction_table(rows, scenarios)
    write_md_csv(df, md_path, csv_path, "# Friction sensitivity of the open-loop methods (simulated robot)\n\n" + md,
                 provenance, inline=("code_version", "config_digest", "version"))
    return df
