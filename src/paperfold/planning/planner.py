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

from paperfold.manifold.workspace import Workspace
from paperfold.planning.search import SEARCHES, PlanningError, neighbour_graph
from paperfold.planning.smooth import WEIGHT_DATA, WEIGHT_SMOOTH, resample, smooth_within
from paperfold.planning.tabulation import Grid, HeightPenalty, ManifoldFunction, discretise, ls_admissible

__all__ = ["PlanResult", "PlanningError", "plan", "DEFAULT_SEARCH"]

DEFAULT_SEARCH = "dijkstra"  # scipy Dijkstra: level with or faster than "ucs" on the benchmark grids, 2x on the finest


@dataclass(eq=False)
class PlanResult:
    """A planned trajectory (nondimensional).

    Attributes
    ----------
    x_bar, z_bar : (n,) arrays
        The smoothed path, from exactly the requested start to exactly the requested goal; every point up to
        ``valid_until`` lies in ``W \\ L_s`` within the sheet's length.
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
    valid_until : int
        Index of the last point inside the model (``n - 1`` when the whole path is); the points after it are the
        straight final segment to a goal that needs more sheet than there is.
    goal_in_model : bool
        Whether the goal itself is valid (then ``valid_until = n - 1``).
    model_end : (2,) array
        The last point inside the model: the goal, or the valid cell centre nearest to it.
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
    valid_until: int = -1
    goal_in_model: bool = True
    model_end: np.ndarray | None = None


def _fmt(p) -> str:
    return f"({float(p[0]):.4f}, {float(p[1]):.4f})"


def _nearest_valid(grid: Grid, point: np.ndarray,
                   mask: np.ndarray | None = None) -> tuple[tuple[int, int] | None, float]:
    """The cell of ``mask`` (default the valid cells) whose midpoint is nearest to ``point``, and that distance."""
    ix, iz = np.nonzero(grid.valid if mask is None else mask)
    if len(ix) == 0:
        return None, float("inf")
    d2 = (grid.x[ix] - point[0]) ** 2 + (grid.z[iz] - point[1]) ** 2
    k = int(np.argmin(d2))
    return (int(ix[k]), int(iz[k])), float(np.sqrt(d2[k]))


def _nearest_hint(grid: Grid, point: np.ndarray, mask: np.ndarray | None = None) -> tuple[str, float]:
    c, dist = _nearest_valid(grid, point, mask)
    if c is None:
        return "no cell of the window is valid", dist
    return f"nearest valid point: cell centre {_fmt(grid.centre(c))} (cell {c}), {dist:.4f} L_gb away", dist


def _refuse(msg: str, grid: Grid, point: np.ndarray, mask: np.ndarray | None = None) -> PlanningError:
    hint, dist = _nearest_hint(grid, point, mask)
    err = PlanningError(f"{msg}; {hint}")
    err.distance_bar = dist  # how far the requested point is from the nearest valid one [L_gb]
    return err


def _segment_valid(is_valid, a: np.ndarray, b: np.ndarray, n: int = 8) -> bool:
    t = np.linspace(0.0, 1.0, n)
    p = a[None, :] + t[:, None] * (b - a)[None, :]
    return bool(np.all(is_valid(p[:, 0], p[:, 1])))


def _point_state(f: ManifoldFunction, workspace: Workspace, grid: Grid, point: np.ndarray) -> str:
    """Why ``point`` is not a valid end point (``"ok"`` if it is): ``outside_window``, ``outside_w``,
    ``undefined``, ``penalty`` or ``beyond_length``."""
    if not workspace.contains(point[0], point[1]):
        return "outside_w"
    x0, x1, z0, z1 = grid.window
    if not (x0 <= point[0] <= x1 and z0 <= point[1] <= z1):
        return "outside_window"
    out = f(np.array([point[0]]), np.array([point[1]]))
    ls = float(np.asarray(out["ls_bar"]).ravel()[0])
    lam = float(np.asarray(out["lambda"]).ravel()[0])
    if not np.isfinite(ls) or not np.isfinite(lam):
        return "undefined"
    if grid.penalty_ls_bar > 0 and ls < grid.penalty_ls_bar:
        return "penalty"
    if ls > grid.ls_max_bar:
        return "beyond_length"
    return "ok"


def _snap(f: ManifoldFunction, workspace: Workspace, grid: Grid, point: np.ndarray, what: str,
          is_valid) -> tuple[int, int]:
    """The valid cell, among the one containing ``point`` and its 8 neighbours, nearest to ``point`` whose
    straight connection to ``point`` stays valid (so the path can begin or end exactly at ``point``)."""
    state = _point_state(f, workspace, grid, point)
    if state != "ok":
        ls = float(np.asarray(f(np.array([point[0]]), np.array([point[1]]))["ls_bar"]).ravel()[0])
        x0, x1, z0, z1 = grid.window
        msg = {"outside_w": "lies outside the workspace W (the dataset's outline)",
               "outside_window": f"lies outside the planning window (x_bar {x0:.4f}..{x1:.4f}, "
                                 f"z_bar {z0:.4f}..{z1:.4f})",
               "undefined": f"the manifold is undefined there (l_s_bar = {ls})",
               "penalty": f"lies in the penalty region L_s (l_s_bar = {ls:.4f} < {grid.penalty_ls_bar:g})",
               "beyond_length": f"needs more sheet than there is (l_s_bar = {ls:.4f} > {grid.ls_max_bar:.4f}, "
                                "the sheet's length less the margin)"}[state]
        raise _refuse(f"{what} {_fmt(point)} {msg}", grid, point)
    c = grid.cell_of(point[0], point[1])
    cand = [(c[0] + dx, c[1] + dz) for dx in (-1, 0, 1) for dz in (-1, 0, 1)]
    cand = [n for n in cand if grid.in_range(n) and grid.valid[n]]
    # the cell containing the point first, then the others nearest first (one vectorised distance)
    if cand:
        d2 = ((grid.centre(np.array(cand)) - point) ** 2).sum(axis=1).tolist()
        cand = [n for _, _, n in sorted(zip((n != c for n in cand), d2, cand), key=lambda t: (t[0], t[1]))]
    for n in cand:
        if _segment_valid(is_valid, point, grid.centre(n)):
            return n
    raise _refuse(f"{what} {_fmt(point)} is valid but no cell within one cell of it can be joined to it inside "
                  "W \\ L_s", grid, point)


def plan(f: ManifoldFunction, workspace: Workspace, start_bar, goal_bar, *, delta_bar: float, penalty_ls_bar: float,
         n_points: int = 240, window: tuple[float, float, float, float] | None = None,
         height_penalty: HeightPenalty | None = None, search: str = DEFAULT_SEARCH,
         weight_data: float = WEIGHT_DATA, weight_smooth: float = WEIGHT_SMOOTH,
         ls_max_bar: float | None = None, grid: Grid | None = None) -> PlanResult:
    """Plan a folding trajectory from ``start_bar`` to ``goal_bar`` over the force manifold ``f``.

    Parameters
    ----------
    f : manifold function
        ``f(x_bar, z_bar) -> {"lambda", "alpha", "ls_bar"}``; a :class:`~paperfold.planning.tabulation.GridManifold`
        avoids running a network per plan.
    workspace : Workspace
        ``W``.
    start_bar, goal_bar : (x̄, z̄)
        End points. The path begins exactly at ``start_bar`` and ends exactly at ``goal_bar``: each is joined
        by a straight valid segment to a valid cell next to it. Where ``goal_bar`` needs more sheet than
        there is (``l̄_s > ls_max_bar``), the path is planned to the valid cell centre nearest the goal
        (reachable from the start) and joined to the goal by a straight final segment that lies outside the
        model: ``valid_until`` is the index of its first point.
    delta_bar : float
        Cell size ``δ̄ = δ / L_gb``.
    penalty_ls_bar : float
        ``L_s = {l̄_s < penalty_ls_bar}`` is excluded; ``0``: no penalty region.
    n_points : int
        Points of the smoothed path (the final segment outside the model included).
    window : (x_min, x_max, z_min, z_max), optional
        Restrict the grid (default: the workspace bounds); the plan is optimal within the window only.
    height_penalty : HeightPenalty, optional
        Extra cell cost near the table (off by default).
    search : {"dijkstra", "ucs"}
        :func:`~paperfold.planning.search.shortest_path` or :func:`~paperfold.planning.search.ucs` (same cost).
    weight_data, weight_smooth : float
        Smoother weights (the released code's 0.02, 0.98).
    ls_max_bar : float, optional
        The largest suspended length the sheet allows (its length over ``L_gb`` less a margin); no limit if
        ``None``.
    grid : Grid, optional
        The discretised manifold to search, made beforehand: what :func:`discretise` makes of ``f`` with
        these ``delta_bar``, ``penalty_ls_bar``, ``window``, ``height_penalty`` and ``ls_max_bar`` (e.g.
        :meth:`Grid.sub` of a grid made once; the closed loop's replanning). Not checked beyond its cell size,
        penalty threshold and window; default: discretised now.

    Raises
    ------
    PlanningError
        Non-positive or NaN ``delta_bar``, the start outside the window or ``W``, in ``L_s`` or beyond the
        length limit, the goal outside the window or ``W`` or in ``L_s`` (the message names the end point,
        the nearest valid cell centre and its distance, also as the error's ``distance_bar``), or no path
        between them.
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
    lim = float("inf") if ls_max_bar is None else float(ls_max_bar)
    if np.isnan(lim) or not lim > max(penalty_ls_bar, 0.0):
        raise PlanningError(f"the sheet's length limit l_s_bar <= {ls_max_bar!r} leaves no room above the penalty "
                            f"threshold {penalty_ls_bar:g}: the sheet is too short for this model")
    if int(n_points) < 2:
        raise PlanningError(f"n_points must be >= 2, got {n_points}")
    if search not in SEARCHES:
        raise PlanningError(f"search must be one of {sorted(SEARCHES)}, got {search!r}")
    start = np.asarray(start_bar, dtype=float).reshape(-1)
    goal = np.asarray(goal_bar, dtype=float).reshape(-1)
    for what, p in (("start", start), ("goal", goal)):
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise PlanningError(f"{what} must be a finite (x_bar, z_bar) pair, got {p!r}")
    if grid is None:
        try:
            grid = discretise(f, workspace, d, penalty_ls_bar=penalty_ls_bar, window=window,
                              height_penalty=height_penalty, ls_max_bar=ls_max_bar)
        except ValueError as e:
            raise PlanningError(str(e)) from None
    else:
        want = tuple(map(float, workspace.bounds if window is None else window))
        if not (abs(grid.delta - d) <= 1e-12 * d and grid.penalty_ls_bar == float(penalty_ls_bar)
                and np.allclose(grid.window, want, rtol=0, atol=1e-12)):
            raise PlanningError(f"the grid passed (cells {grid.delta:g}, penalty {grid.penalty_ls_bar:g}, window "
                                f"{grid.window}) is not the one asked for (cells {d:g}, penalty {penalty_ls_bar:g}, "
                                f"window {want})")
    t1 = time.perf_counter()

    def is_valid(x: np.ndarray, z: np.ndarray) -> np.ndarray:
        ok = workspace.contains(x, z)
        out = f(x, z)
        with np.errstate(invalid="ignore"):
            return ok & np.isfinite(out["lambda"]) & np.isfinite(out["alpha"]) & ls_admissible(
                out["ls_bar"], penalty_ls_bar, lim)

    def reachable(cell) -> np.ndarray:
        graph, node_of = neighbour_graph(grid)
        nodes = breadth_first_order(graph, int(node_of[cell]), return_predecessors=False)
        vix, viz = np.nonzero(grid.valid)  # node k is the k-th valid cell
        reach = np.zeros(grid.shape, dtype=bool)
        reach[vix[nodes], viz[nodes]] = True
        return reach

    s = _snap(f, workspace, grid, start, "start", is_valid)
    end = goal
    beyond = _point_state(f, workspace, grid, goal) == "beyond_length"
    if beyond:  # plan to the valid point nearest the goal; the last stretch lies outside the model
        g, _ = _nearest_valid(grid, goal, reachable(s))
        end = grid.centre(g)
    else:
        g = _snap(f, workspace, grid, goal, "goal", is_valid)
    try:
        cells, cost = SEARCHES[search](grid, s, g)
    except PlanningError as e:
        raise _refuse(f"no path from start {_fmt(start)} to goal {_fmt(goal)}: {e}; for the goal", grid, goal,
                      reachable(s)) from None
    t2 = time.perf_counter()

    centres = grid.centre(cells)
    poly = np.vstack([start, centres, end])
    n_total = int(n_points)
    n_out = 0
    if beyond:
        l_in = float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1)))
        l_out = float(np.linalg.norm(goal - end))
        n_out = int(np.clip(round(n_total * l_out / max(l_in + l_out, 1e-300)), 1, n_total - 2))
    n_in = n_total - n_out
    raw = resample(poly, n_in)
    y, info = smooth_within(raw, is_valid, fallback=np.vstack([start, centres, end]), weight_data=weight_data,
                            weight_smooth=weight_smooth)
    y[0], y[-1] = start, end  # exactly (the smoother keeps its end points; no round-off either)
    if n_out:
        t = np.arange(1, n_out + 1) / n_out
        y = np.vstack([y, end[None, :] + t[:, None] * (goal - end)[None, :]])
        y[-1] = goal
    t3 = time.perf_counter()

    out = f(y[:, 0], y[:, 1])
    lam = np.asarray(out["lambda"], dtype=float)
    t4 = time.perf_counter()
    valid_until = n_in - 1
    timings = {"discretise": t1 - t0, "search": t2 - t1, "smooth": t3 - t2, "alpha": t4 - t3, "total": t4 - t0}
    return PlanResult(x_bar=y[:, 0].copy(), z_bar=y[:, 1].copy(), alpha=np.asarray(out["alpha"], dtype=float),
                      lam=lam, ls_bar=np.asarray(out["ls_bar"], dtype=float), cell_path=cells, cost=float(cost),
                      max_lambda=float(np.nanmax(lam[:valid_until + 1])), timings=timings, start_cell=s, goal_cell=g,
                      grid=grid, smoothing=info, valid_until=valid_until, goal_in_model=not beyond,
                      model_end=np.asarray(end, dtype=float).copy())
