"""The referees side by side: every rectangle scenario's open-loop trajectories executed unperturbed on the planar
engine and on the 3D ribbon (docs/referee3d.md), sliding and fold per cell and their differences.

A disagreement is a finding (the mesh, MuJoCo's friction regularisation, inertia, the jaw's speed), not a
number to tune: the table reports it as measured (docs/referee3d.md explains each).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import pandas as pd

from paperfold.defaults import JAW_DEPTH_M, MU_S
from paperfold.experiments.grid import get_method
from paperfold.experiments.markdown import table_lines, write_md_csv
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import file_sha256
from paperfold.referee.core import InfeasibleTrajectory, TrajectoryError
from paperfold.referee.mujoco.engine import STRIP_WIDTH_M, MujocoSettings, execute_mujoco
from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet_simulator import ExecutionError

__all__ = ["AGREEMENT_COLUMNS", "agreement_markdown", "agreement_rows", "write_agreement"]

AGREEMENT_COLUMNS = ("scenario", "paper", "crease", "method", "target_fold_length_m", "planar_status",
                     "planar_sliding_m", "planar_fold_length_m", "planar_cpu_s", "mujoco_status", "mujoco_sliding_m",
                     "mujoco_fold_length_m", "mujoco_cpu_s", "sliding_diff_m", "fold_diff_m", "failure",
                     "trajectory_sha256")


def _run(fn):
    """``(status, sliding, fold, cpu_s, failure)`` of one engine's execution ``fn()``."""
    t0 = time.process_time()
    try:
        s = fn().summary()
    except InfeasibleTrajectory as e:
        return "infeasible", math.nan, math.nan, time.process_time() - t0, str(e)
    except (TrajectoryError, ExecutionError, ValueError) as e:
        return "error", math.nan, math.nan, time.process_time() - t0, f"{type(e).__name__}: {e}"
    return (s["status"], float(s["sliding_m"]), float(s["fold_length_m"]), float(s["cpu_seconds"]),
            s.get("no_fold_reason") or s.get("failure") or "")


def agreement_rows(scenario: Scenario, methods, root: str | Path = "results/trajectories", mu: float | None = None,
                   jaw_depth_m: float | None = None, mu_pp: float | None = None,
                   settings: MujocoSettings | None = None, log=print) -> list[dict]:
    """One row per method of ``scenario`` (a :class:`~paperfold.planning.scenarios.Scenario` of a rectangle):
    its trajectory executed unperturbed on both engines at friction ``mu`` (``mu_k = mu_s``, MuJoCo's one
    coefficient), the sheet's layers in contact with friction ``mu_pp`` in both (config ``robot.mu_pp``, as the
    grid's executions; None: the layers pass through each other in both). ``settings`` are the 3D engine's
    (:class:`~paperfold.referee.mujoco.engine.MujocoSettings`; its self-contact follows ``mu_pp``). A method without a
    trajectory is ``no_trajectory`` in both columns."""
    if scenario.profile != "uniform":
        raise ValueError(f"{scenario.name}: the 3D referee meshes rectangles only (profile {scenario.profile!r})")
    mu = MU_S if mu is None else float(mu)
    jaw = JAW_DEPTH_M if jaw_depth_m is None else float(jaw_depth_m)
    s3 = (MujocoSettings() if settings is None else settings).with_mu_pp(mu_pp)
    simulator = {} if mu_pp is None else {"mu_pp": float(mu_pp)}
    rows = []
    for name in methods:
        m = get_method(name)
        path = m.trajectory_path(scenario.plan, root)
        row = {"scenario": scenario.name, "paper": scenario.paper, "crease": scenario.crease, "method": m.name,
               "target_fold_length_m": 0.5 * scenario.c,
               "trajectory_sha256": file_sha256(path) if path.is_file() else ""}
        try:
            poses, meta = load_trajectory(path)
        except TrajectoryError as e:
            rows.append(row | {"planar_status": "no_trajectory", "mujoco_status": "no_trajectory", "failure": str(e)})
            continue
        lgb = float(meta["scenario"].get("lgb_m", scenario.lgb))
        p = _run(lambda: execute(poses, scenario.c, scenario.length, scenario.width, lgb, mu_s=mu, mu_k=mu,
                                 jaw_depth_m=jaw, simulator=simulator))
        q = _run(lambda: execute_mujoco(poses, scenario.c, scenario.length, STRIP_WIDTH_M, lgb, mu_s=mu,
                                        jaw_depth_m=jaw, settings=s3))
        row |= {"planar_status": p[0], "planar_sliding_m": p[1], "planar_fold_length_m": p[2], "planar_cpu_s": p[3],
                "mujoco_status": q[0], "mujoco_sliding_m": q[1], "mujoco_fold_length_m": q[2], "mujoco_cpu_s": q[3],
                "sliding_diff_m": q[1] - p[1], "fold_diff_m": q[2] - p[2],
                "failure": "; ".join(f for f in (p[4] and f"planar: {p[4]}", q[4] and f"3D: {q[4]}") if f)}
        log(f"{scenario.name} {m.name}: planar {p[0]} d = {1e3 * p[1]:.2f} mm, 3D {q[0]} d = {1e3 * q[1]:.2f} mm "
            f"({q[3]:.1f} CPU-s)")
        rows.append(row)
    return [{c: r.get(c, math.nan if c.endswith(("_m", "_s")) else "") for c in AGREEMENT_COLUMNS} for r in rows]


def _mm(v) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else f"{1e3 * float(v):.2f}"


def agreement_markdown(rows: list[dict], threshold_m: float = 2e-3) -> str:
    """The agreement table: per cell the sliding and fold of both engines [mm], the differences, the statuses;
    a difference above ``threshold_m`` is marked for its explanation (docs/referee3d.md)."""
    lines = table_lines("| scenario | method | planar d | 3D d | diff d | planar fold | 3D fold | diff fold | statuses "
                        "| 3D CPU-s |", [])
    for r in rows:
        diff = r.get("sliding_diff_m", math.nan)
        flag = " **>2 mm**" if isinstance(diff, float) and math.isfinite(diff) and abs(diff) > threshold_m else ""
        cpu = r.get("mujoco_cpu_s", math.nan)
        lines.append(f"| {r['scenario']} | {r['method']} | {_mm(r.get('planar_sliding_m'))} | "
                     f"{_mm(r.get('mujoco_sliding_m'))} | {_mm(diff)}{flag} | {_mm(r.get('planar_fold_length_m'))} | "
                     f"{_mm(r.get('mujoco_fold_length_m'))} | {_mm(r.get('fold_diff_m'))} | "
                     f"{r['planar_status']} / {r['mujoco_status']} | "
                     f"{'-' if not math.isfinite(float(cpu)) else f'{float(cpu):.1f}'} |")
    return ("Unperturbed executions on the planar engine and the 3D ribbon (docs/referee3d.md); lengths in mm, "
            "d the far edge's sliding, statuses planar / 3D.\n\n" + "\n".join(lines) + "\n")


def write_agreement(rows: list[dict], md_path, csv_path, provenance: dict | None = None) -> None:
    """The agreement table as markdown and csv, each written atomically; ``provenance`` goes into the markdown's
    closing line and the csv's sidecar (:func:`paperfold.provenance.write_sidecar`)."""
    write_md_csv(pd.DataFrame(rows, columns=list(AGREEMENT_COLUMNS)), md_path, csv_path,
                 "# The referees side by side: planar engine and 3D ribbon\n\n" + agreement_markdown(rows),
                 provenance)
