"""The paper's Table I measured here: offline trajectory computation time per scenario [s], both planners.

One process times, one scenario after another, this project's NFM planner (:func:`paperfold.planning.scenarios.
plan_scenario`: its ``plan_seconds``, the planning from the tabulated network: discretise, uniform cost search,
smooth) and its SOTA baseline (:func:`paperfold.baselines.run.baseline_trajectory` with ``"sota"``: Petrik et
al.'s static planner, :mod:`paperfold.baselines.sota`), beside the paper's published times
(:data:`paperfold.experiments.reference.TABLE_I`) and the ratios paper / here. The one-off tabulation of the
network (one table serves every paper and crease) is timed on its own and reported in a note. With ``sheet``, the
sheet planner too (:func:`paperfold.planning.sheet.plan_sheet_scenario`, beyond the paper): its plan time, and
beside it the one-off CPU time of its paper's lift-off library (the flips solved by the DER, once per paper).

Columns that make the comparison mean something beyond the machine: the speed-up SOTA / NFM within each
source (machine-independent), and per path the largest ``lambda`` and the share of points with
``lambda > mu_s`` (NFM planner: the network's lambda along its smoothed path; SOTA: the friction demand
``|F_x| / F_n`` of its own model). A method that fails on a scenario gets N/A and its reason in a note.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from paperfold.baselines.run import baseline_trajectory
from paperfold.baselines.sota import BaselineError
from paperfold.experiments.markdown import table_lines, write_md_csv
from paperfold.experiments.reference import TABLE_I_MACHINE, table_i
from paperfold.planning.scenarios import (
    ScenarioError,
    build_manifold_grid,
    load_manifold_grid,
    plan_scenario,
    scenario,
    split_scenario_name,
)
from paperfold.planning.sheet import plan_sheet_scenario
from paperfold.provenance import code_version, file_sha256, utc_now

__all__ = ["CSV_COLUMNS", "OfflineTimes", "machine_info", "measure_offline_times", "render_markdown",
           "write_offline_times"]

#: columns of offline_times.csv (times in wall-clock seconds; ratios paper / here; N/A as empty)
CSV_COLUMNS = ("scenario", "paper", "crease", "C_m", "lgb_m",
               "sota_paper_s", "sota_s", "sota_cpu_s", "sota_ratio",
               "nfm_paper_s", "nfm_s", "nfm_total_s", "nfm_ratio",
               "speedup_paper", "speedup_here",
               "nfm_max_lambda", "nfm_max_lambda_index", "nfm_share_above_mu_s",
               "sota_max_lambda", "sota_share_above_mu_s", "mu_s",
               "sota_l_star_m", "sota_vs_network_median_dlambda", "nfm_tabulation_s",
               "nfm_status", "nfm_reason", "sota_status", "sota_reason", "nfm_goal_in_model", "nfm_length_note",
               "sheet_s", "sheet_peak_demand", "sheet_liftoff_cpu_s")


@dataclass
class OfflineTimes:
    """The measured table: one row (dict of :data:`CSV_COLUMNS`) per scenario, and how it was measured."""

    rows: list[dict]
    tabulation_seconds: float | None
    grid_nodes: tuple[int, int] | None
    grid_spacing_bar: float
    machine: dict
    code_version: str
    created_utc: str
    notes: list[str] = field(default_factory=list)

    def frame(self):
        """The rows as a :class:`pandas.DataFrame` with :data:`CSV_COLUMNS`."""
        return pd.DataFrame(self.rows, columns=list(CSV_COLUMNS))


def machine_info() -> dict:
    """Processor, CPU counts, OS and thread settings of this machine."""
    proc = platform.processor()
    try:
        with open("/proc/cpuinfo") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        proc = names[0] if names else proc
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = os.cpu_count()
    info = {"processor": proc or platform.machine(), "cpu_count": os.cpu_count(), "usable_cpus": usable,
            "platform": platform.platform(), "python": platform.python_version(),
            "omp_num_threads": os.environ.get("OMP_NUM_THREADS")}
    try:
        import torch

        info["torch_threads"] = torch.get_num_threads()
    except ImportError:
        pass
    return info


def _ratio(a, b):
    return None if a is None or b is None or not b > 0 else float(a) / float(b)


def measure_offline_times(names, papers: dict, settings, *, model=None, model_path=None, grid_path=None,
                          tabulate: bool = True, threads: int | None = None, sheet: dict | None = None,
                          log=print) -> OfflineTimes:
    """Time the NFM planner and the SOTA baseline on the scenarios ``names`` (``["A4_0.25", "A4_half"]``).

    ``papers`` and ``settings`` (:class:`~paperfold.planning.scenarios.PlanningSettings`) as in config.yaml. With
    ``model`` (an :class:`~paperfold.nfm.model.NFM` loaded from ``model_path``) the NFM planner is timed on a table
    of the network: with ``tabulate`` made (and its one-off cost timed) here, otherwise the one in
    ``grid_path`` (made anew where missing or stale); one untimed plan of the first scenario
    warms up the planner's imports before the timed plans. Without ``model`` only the SOTA baseline is timed
    (the NFM columns are N/A). ``threads``: torch threads (default: as set). ``sheet``: ``manifold`` (the
    :class:`~paperfold.planning.sheet.SheetManifold`), ``libraries`` (paper -> ``(LiftoffLibrary, its CPU
    seconds)``), ``config`` (``planning.sheet``), ``jaw`` (``robot.jaw``): the sheet planner is timed too.
    """
    names = list(names)
    if not names:
        raise ValueError("no scenarios to time")
    scen = [(name, scenario(*split_scenario_name(name), papers, settings)) for name in names]
    if threads is not None:
        import torch

        torch.set_num_threads(int(threads))
    tab_s = nodes = grid = sha = None
    notes = []
    if model is not None:
        sha = file_sha256(model_path)
        grid = None
        if tabulate:
            t0 = time.perf_counter()
            grid = build_manifold_grid(model, settings.grid_spacing_bar, sha)
            tab_s = time.perf_counter() - t0
            log(f"tabulated the network on {grid.shape[0]} x {grid.shape[1]} nodes in {tab_s:.2f} s")
        if grid is None:  # not tabulated here: the stored table (made anew if missing or stale)
            grid = load_manifold_grid(model, model_path, grid_path, settings.grid_spacing_bar)[0]
        nodes = tuple(int(n) for n in grid.shape)
        try:  # warm-up: the planner's lazy imports and first allocations are not planning time
            plan_scenario(scen[0][1], model, sha, grid, settings)
        except ScenarioError:
            pass
    rows = []
    for name, sc in scen:
        ref = table_i(name) or {}
        row = dict.fromkeys(CSV_COLUMNS)
        row.update(scenario=name, paper=sc.paper, crease=sc.crease, C_m=sc.c, lgb_m=sc.lgb, mu_s=settings.mu_s,
                   sota_paper_s=ref.get("sota"), nfm_paper_s=ref.get("nfm"), nfm_tabulation_s=tab_s)
        if model is None:
            row.update(nfm_status="not run", nfm_reason="no trained network given")
        else:
            t0 = time.perf_counter()
            try:
                nfm_traj, s = plan_scenario(sc, model, sha, grid, settings)
            except ScenarioError as e:
                row.update(nfm_status="failed", nfm_reason=str(e))
            else:
                row.update(nfm_status="ok", nfm_s=s["plan_seconds"], nfm_total_s=time.perf_counter() - t0,
                           nfm_max_lambda=s["max_lambda"],
                           nfm_max_lambda_index=int(np.nanargmax(nfm_traj.lam[:s["valid_until"] + 1])),
                           nfm_share_above_mu_s=s["share_above_mu_s"],
                           nfm_goal_in_model=s["length_limit"]["goal_in_model"],
                           nfm_length_note=s["length_limit"]["note"])
        c0 = time.process_time()
        try:
            traj, s = baseline_trajectory(sc, "sota", mu_s=settings.mu_s)
        except BaselineError as e:
            row.update(sota_status="failed", sota_reason=str(e), sota_cpu_s=time.process_time() - c0)
        else:
            row.update(sota_status="ok", sota_s=s["plan_seconds"], sota_cpu_s=time.process_time() - c0,
                       sota_max_lambda=s["max_lambda"], sota_share_above_mu_s=s["share_above_mu_s"],
                       sota_l_star_m=s["sota"]["l_star_m"])
            if model is not None:  # same statics, two models: the network's lambda along the SOTA path
                p = model.predict(traj.x_bar, traj.z_bar)
                inside = np.asarray(p["in_workspace"], bool)
                if inside.any():
                    row["sota_vs_network_median_dlambda"] = float(np.median(np.abs(p["lambda"][inside]
                                                                                   - traj.lam[inside])))
        row.update(sota_ratio=_ratio(row["sota_paper_s"], row["sota_s"]),
                   nfm_ratio=_ratio(row["nfm_paper_s"], row["nfm_s"]),
                   speedup_paper=_ratio(row["sota_paper_s"], row["nfm_paper_s"]),
                   speedup_here=_ratio(row["sota_s"], row["nfm_s"]))
        if sheet is not None:
            lib, cpu = sheet["libraries"].get(sc.paper, (None, None))
            try:
                _, s = plan_sheet_scenario(sc, sheet["manifold"], settings, sheet["config"], papers.get(sc.paper),
                                           sheet["jaw"], library=lib)
            except ScenarioError as e:
                notes.append(f"sheet planner {name}: {e}")
            else:
                row.update(sheet_s=s["plan_seconds"], sheet_peak_demand=s["peak_demand"], sheet_liftoff_cpu_s=cpu)
        log(f"{name}: NFM {row['nfm_status']} {row['nfm_s']}, SOTA {row['sota_status']} {row['sota_s']}")
        rows.append(row)
    return OfflineTimes(rows=rows, tabulation_seconds=tab_s, grid_nodes=nodes,
                        grid_spacing_bar=settings.grid_spacing_bar, machine=machine_info(),
                        code_version=code_version(),
                        created_utc=utc_now(), notes=notes)


# -- the report ----------------------------------------------------------------------------------------

def _s(v) -> str:
    """Seconds: two decimals from 1 s up, three significant digits below."""
    if v is None:
        return "N/A"
    return f"{v:.2f}" if v >= 1 else f"{v:.3g}"


def _g(v) -> str:
    """Three significant digits; whole numbers from 1000 up (no exponent)."""
    if v is None:
        return "N/A"
    return f"{v:.0f}" if abs(v) >= 1000 else f"{v:.3g}"


def _pct(v) -> str:
    return "N/A" if v is None else f"{100 * v:.0f} %"


def _sum(rows, key):
    vals = [r[key] for r in rows]
    return None if any(v is None for v in vals) else float(sum(vals))


def render_markdown(res: OfflineTimes) -> str:
    """``offline_times.md``: the table, the machine, the code version and what each number is."""
    rows = res.rows
    m = res.machine
    mu = rows[0]["mu_s"]
    head = ("| scenario | C [m] | SOTA paper [s] | SOTA here [s] | paper / here | NFM paper [s] | NFM here [s] "
            "| paper / here | SOTA / NFM paper | SOTA / NFM here | max λ NFM | max λ SOTA "
            "| λ > μ_s NFM | λ > μ_s SOTA |")
    lines = ["# Offline trajectory computation time (the paper's Table I), measured here", "",
             f"Measured in one process, the scenarios one after another, on {m['processor']} "
             f"({m['cpu_count']} logical CPUs, {m['usable_cpus']} usable; {m['platform']}; Python {m['python']}; "
             f"OMP_NUM_THREADS={m.get('omp_num_threads')}, torch threads {m.get('torch_threads', 'n/a')}), "
             f"paperfold {res.code_version}, {res.created_utc}. Wall-clock seconds. "
             f"The paper's times: {TABLE_I_MACHINE}, Table I of Choi, Tong et al. (IEEE T-ASE 2024).", "",
             *table_lines(head, [])]
    for r in rows:
        lines.append(f"| {r['scenario']} | {r['C_m']:.4g} | {_s(r['sota_paper_s'])} | {_s(r['sota_s'])} "
                     f"| {_g(r['sota_ratio'])} | {_s(r['nfm_paper_s'])} | {_s(r['nfm_s'])} | {_g(r['nfm_ratio'])} "
                     f"| {_g(r['speedup_paper'])} | {_g(r['speedup_here'])} | {_g(r['nfm_max_lambda'])} "
                     f"| {_g(r['sota_max_lambda'])} | {_pct(r['nfm_share_above_mu_s'])} "
                     f"| {_pct(r['sota_share_above_mu_s'])} |")
    tot = {k: _sum(rows, k) for k in ("sota_paper_s", "sota_s", "nfm_paper_s", "nfm_s")}
    lines.append(f"| **total** | | {_s(tot['sota_paper_s'])} | {_s(tot['sota_s'])} "
                 f"| {_g(_ratio(tot['sota_paper_s'], tot['sota_s']))} | {_s(tot['nfm_paper_s'])} | {_s(tot['nfm_s'])} "
                 f"| {_g(_ratio(tot['nfm_paper_s'], tot['nfm_s']))} "
                 f"| {_g(_ratio(tot['sota_paper_s'], tot['nfm_paper_s']))} "
                 f"| {_g(_ratio(tot['sota_s'], tot['nfm_s']))} | | | | |")
    ran = any(r["nfm_total_s"] is not None for r in rows)
    lines += ["",
              "- *NFM here*: `plan_scenario`'s planning time over the tabulated network (discretise the "
              "δ = 2 mm grid, uniform cost search, smooth)"
              + ("; one untimed plan of the first scenario before warms up the imports. " + _nfm_total_note(rows)
                 if ran else ": not run (no trained network given)."),
              "- *Tabulation* (one-off, not in the table: one table of the network serves every paper and crease): "
              + (f"{res.tabulation_seconds:.2f} s for {res.grid_nodes[0]} x {res.grid_nodes[1]} nodes at spacing "
                 f"{res.grid_spacing_bar} L_gb. The paper does not say whether its NFM times include evaluating "
                 "the network on the grid; with the tabulation they would be here "
                 + _tab_range(rows, res.tabulation_seconds) + "."
                 if res.tabulation_seconds is not None else "not timed in this run."),
              "- *SOTA here*: `paperfold.baselines.sota.sota_path` (Petrik et al.'s static heavy-elastica planner: "
              "lift with no friction demand, fold over at fixed `l*`, `l*` by Brent's method; 120 + 120 states, each "
              "solved with `solve_bvp`); the CPU seconds are in the CSV (`sota_cpu_s`).",
              "- *paper / here* > 1: faster here. *SOTA / NFM*: the speed-up of the NFM planner within each source "
              "(the machine cancels); the total row is the ratio of the summed times (the paper's \"15x on "
              "average\").",
              f"- *max λ*, *λ > μ_s* (μ_s = {mu}): NFM: the network's λ = F_t/F_n along the planner's smoothed path; "
              "SOTA: the friction demand |F_x|/F_n of the SOTA model along its own path (it ignores it when "
              "planning). The share is of the path's points."
              + (" The NFM path's largest λ is at its first point, the fixed start (config `planning.start_m`), "
                 "in every scenario; the SOTA path begins with its lift phase, where F_x = 0 (λ = 0) by construction."
                 if ran and all(r["nfm_max_lambda_index"] == 0 for r in rows if r["nfm_status"] == "ok") else ""),
              ]
    dl = [r["sota_vs_network_median_dlambda"] for r in rows if r["sota_vs_network_median_dlambda"] is not None]
    if dl:
        lines.append(f"- Cross-check: the SOTA model and the network describe the same statics; along the SOTA "
                     f"paths the network's λ differs from the SOTA model's own by a median of {min(dl):.2g} to "
                     f"{max(dl):.2g} (points inside the network's workspace; CSV `sota_vs_network_median_dlambda`).")
    for r in rows:
        if r.get("nfm_goal_in_model") is False:
            lines.append(f"- NFM {r['scenario']}: {r['nfm_length_note']}; its λ figures are of the model's part.")
    for r in rows:
        for meth, label in (("nfm", "NFM"), ("sota", "SOTA")):
            if r[f"{meth}_status"] != "ok":
                lines.append(f"- N/A {label} {r['scenario']}: {r[f'{meth}_status']}: {r[f'{meth}_reason']}")
    sheet = [r for r in rows if r.get("sheet_s") is not None]
    if sheet:
        libs = {r["paper"]: r["sheet_liftoff_cpu_s"] for r in sheet}
        lines.append("- *Sheet planner* (beyond the paper, `paperfold plan --objective sheet`, docs/planning.md): "
                     "plan time " + ", ".join(f"{r['scenario']} {1e3 * r['sheet_s']:.0f} ms" for r in sheet)
                     + " (the graph search on the sheet manifold, every flip of the paper's lift-off library a "
                       "departure; CSV `sheet_s`). Once per paper, not per crease and not in the plan time, the "
                       "lift-off library solves every flip by the DER of the whole sheet: "
                     + ", ".join(f"{p} {_s(c)} CPU-s" for p, c in libs.items()) + " (CSV `sheet_liftoff_cpu_s`).")
    lines += [f"- {n}" for n in res.notes]
    return "\n".join(lines) + "\n"


def _nfm_total_note(rows) -> str:
    tot = [r["nfm_total_s"] - r["nfm_s"] for r in rows if r["nfm_total_s"] is not None]
    return (f"Taking α, λ and l_s along the path from the network adds {1e3 * min(tot):.1f}–{1e3 * max(tot):.1f} ms "
            "(CSV `nfm_total_s`).")


def _tab_range(rows, tab: float) -> str:
    v = [r["nfm_s"] + tab for r in rows if r["nfm_s"] is not None]
    return "N/A" if not v else f"{min(v):.2f}–{max(v):.2f} s"


def write_offline_times(res: OfflineTimes, md_path, csv_path) -> None:
    """Write ``offline_times.md`` and ``offline_times.csv`` (atomically)."""
    write_md_csv(res.frame(), md_path, csv_path, render_markdown(res), float_format="%.6g")
