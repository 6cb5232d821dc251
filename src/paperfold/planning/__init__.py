"""Path planning over the neural force manifold (paper Sec. IV-C/D, Algorithm 1), nondimensional.

``workspace``: the concave outline ``W`` of the dataset's inputs; ``manifold``: a manifold function
tabulated on a grid and the planner's ``δ̄``-grid; ``search``: least-cost cell paths (uniform cost search
and ``scipy.sparse.csgraph``); ``smooth``: resampling and smoothing that keeps the path valid;
``planner``: :func:`plan`, the whole pipeline. No dependency on the network: the planner takes any
manifold function ``f(x_bar, z_bar) -> {"lambda", "alpha", "ls_bar"}``.
"""

from __future__ import annotations

from paperfold.planning.tabulation import MANIFOLD_KEYS, Grid, GridManifold, HeightPenalty, discretise
from paperfold.planning.planner import DEFAULT_SEARCH, PlanResult, plan
from paperfold.planning.search import PlanningError, path_cost, shortest_path, ucs
from paperfold.planning.smooth import resample, smooth_banded, smooth_iterative, smooth_within
from paperfold.planning.workspace import Workspace

__all__ = [
    "DEFAULT_SEARCH",
    "MANIFOLD_KEYS",
    "Grid",
    "GridManifold",
    "HeightPenalty",
    "PlanResult",
    "PlanningError",
    "Workspace",
    "discretise",
    "path_cost",
    "plan",
    "resample",
    "shortest_path",
    "smooth_banded",
    "smooth_iterative",
    "smooth_within",
    "ucs",
]
