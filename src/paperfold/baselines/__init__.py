"""Baseline folding planners the paper compares against (paper Sec. VI-B, docs/design.md section 3).

``intuitive``: the half circle of radius ``C / 2`` (:mod:`paperfold.baselines.intuitive`).
``sota``: Petrik et al.'s static heavy-elastica planner, the paper's "SOTA baseline" (:mod:`.sota`).
:mod:`.run` puts either through the planner's trajectory format (CSV + sidecar); :mod:`.offline_times`
measures the paper's Table I.
"""

from paperfold.baselines.intuitive import M_POINTS, IntuitivePath, intuitive_path
from paperfold.baselines.run import METHODS, baseline_trajectory, record_baseline, run_baseline, write_failure
from paperfold.baselines.sota import BaselineError, SotaPath, scenario_path, sota_path

__all__ = ["METHODS", "M_POINTS", "BaselineError", "IntuitivePath", "SotaPath", "baseline_trajectory",
           "intuitive_path", "record_baseline", "run_baseline", "scenario_path", "sota_path", "write_failure"]
