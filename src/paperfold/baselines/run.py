"""The baselines through the planner's pipeline: scenario -> :class:`~paperfold.trajectory.Trajectory` + summary.

A baseline's trajectory file has the planner's columns (:mod:`paperfold.trajectory`) and its sidecar JSON the
planner's summary keys (``points, cost, max_lambda, sum_lambda, share_above_mu_s, mu_s, plan_seconds, start,
goal, out, scenario, method, provenance``), so that everything downstream reads the three methods alike.

- ``intuitive`` (:mod:`paperfold.baselines.intuitive`): the half circle of radius ``C / 2``, ``M = 250`` steps.
  It has no mechanics: the ``lambda`` and ``ls_bar`` columns are NaN, ``cost`` and the lambda figures null.
- ``sota`` (:mod:`paperfold.baselines.sota`): Petrik et al.'s static heavy-elastica planner for ``c_bar =
  C / L_gb``, first lift ``0.01 m / L_gb``, the sheet's ``length / L_gb``. ``lambda`` = the friction demand
  ``|F_x| / F_n`` *of the SOTA model itself* along its path (what it ignores when planning), ``ls_bar`` = its
  suspended length; ``cost`` = the sum of that column.

Where a method cannot fold a scenario it raises :class:`~paperfold.rod.elastica.BaselineError`;
:func:`run_baseline` passes it on (the CLI exits 2) and :func:`record_baseline` (the pipeline) writes a failure
record instead: the CSV with only its header row (no made-up path) and a sidecar with ``"status": "failed"``
and the ``"reason"``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from paperfold.baselines.intuitive import M_POINTS, intuitive_path
from paperfold.baselines.sota import sota_path
from paperfold.defaults import MU_S
from paperfold.provenance import provenance_record, utc_now
from paperfold.rod.elastica import BaselineError
from paperfold.trajectory import (
    COLUMNS,
    RobotFrame,
    Trajectory,
    path_summary,
    write_trajectory,
    write_trajectory_record,
)

__all__ = ["METHODS", "SOTA_START_M", "SOTA_POINTS", "baseline_trajectory", "run_baseline", "record_baseline",
           "write_failure"]

#: the baselines, as named in file names (``{paper}_{crease}_{method}.csv``) and on the command line
METHODS = ("intuitive", "sota")
#: suspended length of the SOTA baseline's first state [m] (a 1 cm lift)
SOTA_START_M = 0.01
#: points of the SOTA baseline's lift and fold-over phases
SOTA_POINTS = (120, 120)

_REFERENCES = {
    "intuitive": "Choi, Tong et al., IEEE T-ASE 2024, Sec. VI-B (half circle of radius C/2, M = 250)",
    "sota": "Petrik et al., IROS 2016 / 2020 (static heavy-elastica folding), as in paperfold.baselines.sota",
}
#: what the lambda column of each method's trajectory holds
LAMBDA_SOURCE = {"intuitive": None, "sota": "friction demand |F_x|/F_n of the SOTA model along its own path"}


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ValueError(f"unknown baseline method {method!r}; choose one of {', '.join(METHODS)}")


def _provenance(method: str, config: dict | None, scenario: str) -> dict:
    # the scenario and the method are in what the version keys on: one config makes many trajectories
    rec = provenance_record({"scenario": scenario, "method": method, **(config or {})},
                            code=("paperfold.baselines.run",), kind="trajectory")
    return {**rec,
            "method_reference": _REFERENCES[method], "created_utc": utc_now()}


def baseline_trajectory(sc, method: str, *, mu_s: float = MU_S, config: dict | None = None):
    """``(Trajectory, summary)`` of baseline ``method`` for the :class:`~paperfold.planning.scenarios.Scenario` ``sc``.

    ``plan_seconds`` is the wall time of the path computation alone. Raises
    :class:`~paperfold.rod.elastica.BaselineError` where the method cannot fold ``sc`` and
    :class:`ValueError` for an unknown ``method``.
    """
    _check_method(method)
    lgb = sc.lgb
    t0 = time.perf_counter()
    if method == "intuitive":
        p = intuitive_path(sc.c, M_POINTS)
        seconds = time.perf_counter() - t0
        traj = Trajectory(p.x / lgb, p.z / lgb, p.alpha, lgb)
        details = {"radius_m": p.radius, "arc_steps": M_POINTS}
    else:
        n_lift, n_fold = SOTA_POINTS
        p = sota_path(sc.c / lgb, l_start_bar=SOTA_START_M / lgb, length_bar=sc.length / lgb, n_lift=n_lift,
                      n_fold=n_fold)
        seconds = time.perf_counter() - t0
        traj = Trajectory(p.x_bar, p.z_bar, p.alpha, lgb, lam=p.friction_demand, ls_bar=p.ls_bar)
        details = {"l_star_bar": p.l_star, "l_star_m": p.l_star * lgb, "c_bar": p.c_bar,
                   "landing_error_m": float((p.x_bar[-1] - p.c_bar) * lgb), "first_lift_m": SOTA_START_M,
                   "lift_points": int(np.sum(p.phase == 1)), "fold_points": int(np.sum(p.phase == 2)),
                   "max_fn_bar": float(p.fn_bar.max())}
    summary = path_summary(traj, sc.as_dict(), method, mu_s, seconds)
    summary.update({"status": "ok", "cost": summary["sum_lambda"], "lambda_source": LAMBDA_SOURCE[method],
                    method: details, "provenance": _provenance(method, config, sc.name)})
    traj.meta = summary
    return traj, summary


def run_baseline(sc, method: str, *, mu_s: float = MU_S, out=None, frame=None, config: dict | None = None) -> dict:
    """Compute baseline ``method`` for ``sc`` and (with ``out``) write its trajectory CSV + sidecar; the summary.

    Raises :class:`~paperfold.rod.elastica.BaselineError` where the method fails; nothing is written then.
    """
    traj, summary = baseline_trajectory(sc, method, mu_s=mu_s, config=config)
    summary["out"] = None if out is None else str(out)
    if out is not None:
        write_trajectory(out, traj, frame or RobotFrame())
    return summary


def write_failure(out, sc, method: str, reason: str, *, mu_s: float = MU_S, seconds: float | None = None,
                  config: dict | None = None) -> dict:
    """The failure record of ``method`` on ``sc``: ``out`` with the header row only and a sidecar; its summary.

    ``seconds``: how long the method ran before it gave up (``plan_seconds``; null if not known).
    """
    _check_method(method)
    out = Path(out)
    summary = {"scenario": sc.as_dict(), "method": method, "status": "failed", "reason": str(reason), "points": 0,
               "cost": None, "max_lambda": None, "sum_lambda": None, "share_above_mu_s": None, "mu_s": mu_s,
               "plan_seconds": seconds, "start": None, "goal": None, "out": str(out),
               "lambda_source": LAMBDA_SOURCE[method], "columns": list(COLUMNS),
               "provenance": _provenance(method, config, sc.name)}
    write_trajectory_record(out, ",".join(COLUMNS) + "\n", summary)  # the header and its sidecar, as one pair
    return summary


def record_baseline(sc, method: str, out, *, mu_s: float = MU_S, frame=None, config: dict | None = None) -> dict:
    """The pipeline's step: :func:`run_baseline`, or :func:`write_failure` where the method fails (no raise)."""
    t0 = time.perf_counter()
    try:
        return run_baseline(sc, method, mu_s=mu_s, out=out, frame=frame, config=config)
    except BaselineError as e:
        return write_failure(out, sc, method, str(e), mu_s=mu_s, seconds=time.perf_counter() - t0, config=config)
