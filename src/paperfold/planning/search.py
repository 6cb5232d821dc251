"""Least-cost paths over the discretised manifold (paper Sec. IV-D, Algorithm 1).

The graph: the valid cells of a :class:`~paperfold.planning.tabulation.Grid`, each joined to its 8
neighbours; a step costs the ``cost`` (``λ``, plus an optional height penalty) of the cell it *enters*,
so the cost of a path is the sum over its cells after the start. Diagonal steps cost the same as
straight ones, as in the paper.

Two implementations that return the same optimal cost:

- :func:`ucs`, uniform cost search as in Algorithm 1: a binary heap (``heapq``) with lazy deletion (a
  popped cell that is already closed is skipped; a neighbour is pushed only when it improves its best
  cost so far), a boolean closed set, and a stop as soon as the goal is popped;
- :func:`shortest_path`, the same graph as a ``scipy.sparse`` CSR matrix built with numpy (no Python loop
  over cells) and :func:`scipy.sparse.csgraph.dijkstra` from the start. A sparse graph drops entries
  that are exactly zero in some operations, so a zero-cost step (``λ = 0``) is stored as the smallest
  positive normal float, which changes no sum; the returned cost is summed from the grid's own costs.

``shortest_path`` is the planner's default (``benchmarks/bench_planning.py``, 2-core laptop-class CPU): its
search runs in C, so although it explores the whole component of the start where ``ucs`` stops at the
goal, it is faster or level on the coarse grids (A4, origami: about 5-6 ms against 7-9 ms) and twice as
fast on the finest one (cardboard, 0.25 M cells: about 55 ms against 100-135 ms). ``ucs`` can win when the
goal is close to the start (few cells popped), e.g. for the short replans of the closed loop.
"""

from __future__ import annotations

import heapq

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from paperfold.planning.tabulation import Grid

__all__ = ["PlanningError", "ucs", "shortest_path", "path_cost", "SEARCHES", "neighbour_graph"]

# (dix, diz) of the 8 neighbours, in increasing flat-index order of an [ix, iz] array
_STEPS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
_ZERO_GUARD = np.finfo(float).tiny


class PlanningError(ValueError):
    """No plan: an end point outside the workspace or in the penalty region, bad parameters, or no path."""


def _check(grid: Grid, cell: tuple[int, int], what: str) -> tuple[int, int]:
    c = (int(cell[0]), int(cell[1]))
    if not grid.in_range(c):
        raise PlanningError(f"{what} cell {c} is outside the grid of {grid.shape[0]} x {grid.shape[1]} cells")
    if not grid.valid[c]:
        raise PlanningError(f"{what} cell {c} (centre {tuple(np.round(grid.centre(c), 4))}) is not a valid cell")
    return c


def path_cost(grid: Grid, cells: np.ndarray) -> float:
    """Sum of the costs of the cells entered along a cell path (all but the first)."""
    cells = np.asarray(cells)
    return float(np.sum(grid.cost[cells[1:, 0], cells[1:, 1]])) if len(cells) > 1 else 0.0


def _no_path(grid: Grid, s: tuple[int, int], g: tuple[int, int]) -> PlanningError:
    return PlanningError(
        f"no path between the start cell {s} (centre {tuple(np.round(grid.centre(s), 4))}) and the goal cell {g} "
        f"(centre {tuple(np.round(grid.centre(g), 4))}): they lie in different connected parts of W \\ L_s "
        f"(penalty l_s_bar < {grid.penalty_ls_bar:g}) within the window {tuple(np.round(grid.window, 4))}")


def ucs(grid: Grid, start_cell: tuple[int, int], goal_cell: tuple[int, int]) -> tuple[np.ndarray, float]:
    """Uniform cost search (Algorithm 1) from ``start_cell`` to ``goal_cell``.

    Returns
    -------
    cells : (k, 2) int array
        ``(ix, iz)`` of the path's cells, start and goal included.
    cost : float
        Sum of the entered cells' costs.
    """
    s, g = _check(grid, start_cell, "start"), _check(grid, goal_cell, "goal")
    nx, nz = grid.shape
    m = nz + 2  # padded by one cell all round: neighbours need no bounds check
    closed = np.ones((nx + 2, nz + 2), dtype=np.uint8)
    closed[1:-1, 1:-1] = ~grid.valid
    cost = np.full((nx + 2, nz + 2), np.inf)
    cost[1:-1, 1:-1] = grid.cost
    closed_l = bytearray(closed.ravel().tobytes())
    cost_l = cost.ravel().tolist()
    offs = [dx * m + dz for dx, dz in _STEPS]
    src, dst = (s[0] + 1) * m + s[1] + 1, (g[0] + 1) * m + g[1] + 1
    inf = float("inf")
    best = [inf] * len(cost_l)
    best[src] = 0.0
    parent = [-1] * len(cost_l)
    heap = [(0.0, src)]
    pop, push = heapq.heappop, heapq.heappush
    found = False
    while heap:
        d, u = pop(heap)
        if closed_l[u]:
            continue  # lazy deletion: a stale entry of a cell closed with a lower cost
        closed_l[u] = 1
        if u == dst:
            found = True
            break
        for o in offs:
            v = u + o
            if closed_l[v]:
                continue
            nd = d + cost_l[v]
            if nd < best[v]:
                best[v] = nd
                parent[v] = u
                push(heap, (nd, v))
    if not found:
        raise _no_path(grid, s, g)
    path = [dst]
    while parent[path[-1]] >= 0:
        path.append(parent[path[-1]])
    flat = np.array(path[::-1])
    return np.column_stack([flat // m - 1, flat % m - 1]), float(best[dst])


def neighbour_graph(grid: Grid) -> tuple[sp.csr_matrix, np.ndarray]:
    """The 8-connected graph of the valid cells as a CSR matrix (cached on the grid).

    Returns
    -------
    graph : (n, n) csr_matrix
        ``graph[u, v]`` = cost of entering ``v`` (zero costs stored as the smallest normal float).
    node_of : (nx, nz) int array
        Node number of each cell, -1 where not valid.
    """
    if "graph" in grid._cache:
        return grid._cache["graph"]
    nx, nz = grid.shape
    m = nz + 2
    node = np.full((nx + 2, nz + 2), -1, dtype=np.int32)
    vpad = np.zeros((nx + 2, nz + 2), dtype=bool)
    vpad[1:-1, 1:-1] = grid.valid
    flat = np.flatnonzero(vpad)  # row-major order = node order
    n = len(flat)
    node.ravel()[flat] = np.arange(n, dtype=np.int32)
    nb = node.ravel()[flat[:, None] + np.array([dx * m + dz for dx, dz in _STEPS])[None, :]]
    has = nb >= 0
    indices = nb[has]  # per row in increasing order (the steps are sorted by flat offset)
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.count_nonzero(has, axis=1), out=indptr[1:])
    w = np.maximum(grid.cost.ravel()[np.flatnonzero(grid.valid)][indices], _ZERO_GUARD)
    graph = sp.csr_matrix((w, indices, indptr), shape=(n, n))
    out = (graph, node[1:-1, 1:-1])
    grid._cache["graph"] = out
    return out


def shortest_path(grid: Grid, start_cell: tuple[int, int], goal_cell: tuple[int, int]) -> tuple[np.ndarray, float]:
    """Least-cost path by :func:`scipy.sparse.csgraph.dijkstra` on :func:`neighbour_graph`; as :func:`ucs`."""
    s, g = _check(grid, start_cell, "start"), _check(grid, goal_cell, "goal")
    graph, node_of = neighbour_graph(grid)
    ns, ng = int(node_of[s]), int(node_of[g])
    dist, pred = dijkstra(graph, directed=True, indices=ns, return_predecessors=True)
    if not np.isfinite(dist[ng]):
        raise _no_path(grid, s, g)
    path = [ng]
    while path[-1] != ns:
        path.append(int(pred[path[-1]]))
    cells_ix, cells_iz = np.nonzero(grid.valid)  # node k is the k-th valid cell in row-major order
    idx = np.array(path[::-1])
    cells = np.column_stack([cells_ix[idx], cells_iz[idx]])
    return cells, path_cost(grid, cells)


SEARCHES = {"ucs": ucs, "dijkstra": shortest_path}
