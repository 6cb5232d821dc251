"""The planner: discretise the force manifold, search the least-``λ`` path, smooth it, take ``α`` along it.

Paper Sec. IV-C/D and Algorithm 1, in nondimensional units (lengths in ``L_gb``). The plan is optimal
among the 8-connected cell paths that stay in the valid cells (``W`` minus the penalty region ``L_s``)
*of the window*: a path that would have to leave the window to be cheaper is not found.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from paperfold.planning.manifold import Grid, HeightPenalty, ManifoldFunction, discretise
from paperfold.planning.search import SEARCHES, PlanningError, neighbour_graph
from paperfold.planning.smooth import WEIGHT_DATA, WEIGHT_SMOOTH, resample, smooth_within
from paperfold.planning.workspace import Workspace

__all__ = ["PlanResult", "PlanningError", "plan", "DEFAULT_SEARCH"]

DEFAULT_SEARCH = "dijkstra"  # scipy Dijkstra: level with or faster than "ucs" on the benchmark grids, 2x on the finest


@dataclass(eq=False)
class PlanResult:
    """A planned trajectory (nondimensional).

    Attributes
    ----------
    x_bar, z_bar : (n,) arrays
        The smoothed path; every point lies in ``W \\ L_s``.
    alpha, lam, ls_bar : (n,) arrays
        The manifold function at the smoothed points.
    cell_path : (k, 2) int array
        The grid path, ``(ix, iz)`` array indices of ``grid``.
    cost : float
        Sum of the costs of the cells entered along ``cell_path``.
    max_lambda : float
        Largest ``λ`` along the smoothed path.
    timings : dict
        Seconds: ``discretise``, ``search`` (snapping the end points included), ``smooth``, ``alpha``,
        ``total``.
    start_cell, goal_cell : (int, int)
        Cells the requested end points were snapped to.
    grid : Grid
        The discretised manifold the path was searched on.
    smoothing : dict
        What :func:`~paperfold.planning.smooth.smooth_within` had to do to keep the points valid.
    """

    x_bar: np.ndarray
    z_bar: np.ndarray
    alpha: np.ndarray
    lam: np.ndarray
    ls_bar: np.ndarray
    cell_path: np.ndarray
    cost: float
    max_lambda: float
    timings: dict[str, float]
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    grid: Grid = field(repr=False)
    smoothing: dict = field(default_factory=dict)


def _fmt(p) -> str:
    return f"({float(p[0]):.4f}, {float(p[1]):.4f})"


def _nearest_hint(grid: Grid, point: np.ndarray, mask: np.ndarray | None = None) -> str:
    if mask is None:
        c = grid.nearest_valid_cell(point[0], point[1])
    else:
        ix, iz = np.nonzero(mask)
        c = None
        if len(ix):
            k = int(np.argmin((grid.x[ix] - point[0]) ** 2 + (grid.z[iz] - point[1]) ** 2))
            c = (int(ix[k]), int(iz[k]))
    if c is None:
        return "no cell of the window is valid"
    return f"nearest valid point: cell centre {_fmt(grid.centre(c))} (cell {c})"


def _snap(f: ManifoldFunction, workspace: Workspace, grid: Grid, point: np.ndarray, what: str) -> tuple[int, int]:
    """The valid cell containing ``point`` or, failing that, the nearest valid cell within one cell of it."""
    if not workspace.contains(point[0], point[1]):
        raise PlanningError(f"{what} {_fmt(point)} lies outside the workspace W (the dataset's outline); "
                            f"{_nearest_hint(grid, point)}")
    x0, x1, z0, z1 = grid.window
    if not (x0 <= point[0] <= x1 and z0 <= point[1] <= z1):
        raise PlanningError(f"{what} {_fmt(point)} lies outside the planning window "
                            f"(x_bar {x0:.4f}..{x1:.4f}, z_bar {z0:.4f}..{z1:.4f}); {_nearest_hint(grid, point)}")
    out = f(np.array([point[0]]), np.array([point[1]]))
    ls = float(np.asarray(out["ls_bar"]).ravel()[0])
    lam = float(np.asarray(out["lambda"]).ravel()[0])
    if not np.isfinite(ls) or not np.isfinite(lam):
        raise PlanningError(f"{what} {_fmt(point)}: the manifold is undefined there (l_s_bar = {ls}, lambda = {lam}); "
                            f"{_nearest_hint(grid, point)}")
    if ls < grid.penalty_ls_bar:
        raise PlanningError(f"{what} {_fmt(point)} lies in the penalty region L_s (l_s_bar = {ls:.4f} < "
                            f"{grid.penalty_ls_bar:g}); {_nearest_hint(grid, point)}")
    c = grid.cell_of(point[0], point[1])
    if grid.in_range(c) and grid.valid[c]:
        return c
    best, best_d = None, np.inf
    for dx in (-1, 0, 1):
        for dz in (-1, 0, 1):
            n = (c[0] + dx, c[1] + dz)
            if grid.in_range(n) and grid.valid[n]:
                d = float(np.sum((grid.centre(n) - point) ** 2))
                if d < best_d:
                    best, best_d = n, d
    if best is None:
        raise PlanningError(f"{what} {_fmt(point)} is valid but no cell within one cell of it is (the cells' "
                            f"midpoints leave W \\ L_s there); {_nearest_hint(grid, point)}")
    return best


def plan(f: ManifoldFunction, workspace: Workspace, start_bar, goal_bar, *, delta_bar: float, penalty_ls_bar: float,
         n_points: int = 240, window: tuple[float, float, float, float] | None = None,
         height_penalty: HeightPenalty | None = None, search: str = DEFAULT_SEARCH,
         weight_data: float = WEIGHT_DATA, weight_smooth: float = WEIGHT_SMOOTH) -> PlanResult:
    """Plan a folding trajectory from ``start_bar`` to ``goal_bar`` over the force manifold ``f``.

    Parameters
    ----------
    f : manifold function
        ``f(x_bar, z_bar) -> {"lambda", "alpha", "ls_bar"}``; a :class:`~paperfold.planning.manifold.GridManifold`
        avoids running a network per plan.
    workspace : Workspace
        ``W``.
    start_bar, goal_bar : (x̄, z̄)
        End points; each is snapped to the valid cell that contains it (or the nearest valid cell next
        to it), so the path's end points lie within one cell of them.
    delta_bar : float
        Cell size ``δ̄ = δ / L_gb``.
    penalty_ls_bar : float
        ``L_s = {l̄_s < penalty_ls_bar}`` is excluded.
    n_points : int
        Points of the smoothed path.
    window : (x_min, x_max, z_min, z_max), optional
        Restrict the grid (default: the workspace bounds); the plan is optimal within the window only.
    height_penalty : HeightPenalty, optional
        Extra cell cost near the table (off by default).
    search : {"dijkstra", "ucs"}
        :func:`~paperfold.planning.search.shortest_path` or :func:`~paperfold.planning.search.ucs` (same cost).
    weight_data, weight_smooth : float
        Smoother weights (the released code's 0.02, 0.98).

    Raises
    ------
    PlanningError
        Non-positive or NaN ``delta_bar``, an end point outside the window or ``W`` or in ``L_s`` (the
        message names the end point and the nearest valid cell centre), or no path between them.
    """
    t0 = time.perf_counter()
    try:
        d = float(delta_bar)
    except (TypeError, ValueError):
        raise PlanningError(f"delta_bar must be a positive number, got {delta_bar!r}") from None
    if not np.isfinite(d) or d <= 0:
        raise PlanningError(f"delta_bar must be a positive number, got {delta_bar!r}")
    if not np.isfinite(penalty_ls_bar):
        raise PlanningError(f"penalty_ls_bar must be a number, got {penalty_ls_bar!r}")
    if int(n_points) < 2:
        raise PlanningError(f"n_points must be >= 2, got {n_points}")
    if search not in SEARCHES:
        raise PlanningError(f"search must be one of {sorted(SEARCHES)}, got {search!r}")
    start = np.asarray(start_bar, dtype=float).reshape(-1)
    goal = np.asarray(goal_bar, dtype=float).reshape(-1)
    for what, p in (("start", start), ("goal", goal)):
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise PlanningError(f"{what} must be a finite (x_bar, z_bar) pair, got {p!r}")
    try:
        grid = discretise(f, workspace, d, penalty_ls_bar=penalty_ls_bar, window=window, height_penalty=height_penalty)
    except ValueError as e:
        raise PlanningError(str(e)) from None
    t1 = time.perf_counter()

    s = _snap(f, workspace, grid, start, "start")
    g = _snap(f, workspace, grid, goal, "goal")
    try:
        cells, cost = SEARCHES[search](grid, s, g)
    except PlanningError as e:
        graph, node_of = neighbour_graph(grid)
        nodes = breadth_first_order(graph, int(node_of[s]), return_predecessors=False)
        vix, viz = np.nonzero(grid.valid)  # node k is the k-th valid cell
        reach = np.zeros(grid.shape, dtype=bool)
        reach[vix[nodes], viz[nodes]] = True
        raise PlanningError(f"no path from start {_fmt(start)} to goal {_fmt(goal)}: {e}; "
                            f"for the goal, {_nearest_hint(grid, goal, reach)} reachable from the start") from None
    t2 = time.perf_counter()

    centres = grid.centre(cells)

    def is_valid(x: np.ndarray, z: np.ndarray) -> np.ndarray:
        ok = workspace.contains(x, z)
        out = f(x, z)
        with np.errstate(invalid="ignore"):
            return ok & np.isfinite(out["lambda"]) & np.isfinite(out["alpha"]) & (out["ls_bar"] >= penalty_ls_bar)

    raw = resample(centres, int(n_points))
    y, info = smooth_within(raw, is_valid, fallback=centres, weight_data=weight_data, weight_smooth=weight_smooth)
    t3 = time.perf_counter()

    out = f(y[:, 0], y[:, 1])
    lam = np.asarray(out["lambda"], dtype=float)
    t4 = time.perf_counter()
    timings = {"discretise": t1 - t0, "search": t2 - t1, "smooth": t3 - t2, "alpha": t4 - t3, "total": t4 - t0}
    return PlanResult(x_bar=y[:, 0].copy(), z_bar=y[:, 1].copy(), alpha=np.asarray(out["alpha"], dtype=float),
                      lam=lam, ls_bar=np.asarray(out["ls_bar"], dtype=float), cell_path=cells, cost=float(cost),
                      max_lambda=float(np.max(lam)), timings=timings, start_cell=s, goal_cell=g, grid=grid,
                      smoothing=info)
