"""The sheet planner: a fold planned on the whole sheet's friction demand, from the flat grasp (docs/planning.md).

Beside the paper's objective (the sum of ``lambda = |F_x| / F_n`` over the cells, :mod:`paperfold.planning.planner`)
this planner looks at what decides whether the sheet slides: the part still lying on the table is one
inextensible block, pressed down by the suspended region's ``F_n`` and by its own weight, and pulled by ``F_x``.
Its friction demand, nondimensional (forces in ``rho g A L_gb``, lengths in ``L_gb``), is

    D = |F_x| / (F_n + l - l_s)

with ``l`` the sheet's length. The fields are the network's (:class:`SheetManifold`: ``fx_bar, fn_bar, ls_bar,
alpha`` from the neural force manifold, tabulated on a grid; ``kappa_bar_max``, a limit, from the DER dataset's rows
by linear interpolation on their Delaunay triangulation), so ``D`` is computed for any sheet at plan time.

The plan (:func:`plan_sheet`):

1. **Lift-off.** It starts at the flat grasp ``(0, 0)``, ``alpha = 0``, and lifts along the zero-horizontal-force
   lift curve (the heavy elastica with ``F_x = 0`` and no moment at either end, solved by the DER's continuous
   twin, :mod:`paperfold.rod.elastica`): ``D = 0`` there. Where it leaves the curve is the planner's choice:
   every valid cell the curve passes through is a departure. The *flips* (up the lift curve, then a straight
   move of position and grip angle down to an entry near the grasp), solved once per paper by the DER of the whole
   sheet (:mod:`paperfold.planning.liftoff`), are departures too, each with its solved peak demand, and so are the
   *stand-ups* of a short, stiff sheet (stood up on its far edge like a plank and rolled over onto the manifold, the
   grip's angle keeping the horizontal force at zero: :func:`~paperfold.planning.liftoff.build_standups`).
2. **Limits** in place of the paper's ``l_s`` penalty: the largest curvature ``kappa_bar_max <= L_gb / r_min``,
   the jaw's tip ``z + d sin(alpha) >= 0`` (and ``>= clearance`` where ``alpha > pi``), ``l_s <= l - margin``.
3. **Goal.** Any valid cell on the line ``x = C - goal offset`` with a height in ``[z_min, z_max]``.
4. **Search.** The path's largest ``D`` first: the bottleneck value between the departures and the goal line is
   the largest edge on the path between them in the minimum spanning tree of the cell graph with edge weights
   ``max(D_u, D_v)`` (:func:`scipy.sparse.csgraph.minimum_spanning_tree`); then, among the cells with ``D`` at most
   that value, the least ``sum (D + step_weight)`` (:func:`scipy.sparse.csgraph.dijkstra`).
5. **Smooth.** The grid part is smoothed as the paper's plans are (:func:`~paperfold.planning.smooth.smooth_within`),
   with every point kept valid and its ``D`` no larger than the unsmoothed path's peak; the peak reported is the
   one of the points actually sent.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import LinearNDInterpolator
from scipy.sparse.csgraph import breadth_first_order, dijkstra, minimum_spanning_tree

from paperfold.gripper import jaw_ok, jaw_tip_height
from paperfold.manifold.quantities import grip_angle, sheet_demand
from paperfold.manifold.workspace import Workspace
from paperfold.planning.scenarios import ScenarioError
from paperfold.planning.search import PlanningError
from paperfold.planning.smooth import resample, smooth_within
from paperfold.planning.tabulation import GridManifold
from paperfold.provenance import atomic_path, provenance_record, utc_now, write_npz
from paperfold.rod.elastica import BaselineError, Lift
from paperfold.rod.sheet import sheet_profile
from paperfold.trajectory import Trajectory, finish_plan, path_summary
from paperfold.units import KB_BAR

__all__ = ["SHEET_FIELDS", "SheetManifold", "SheetLimits", "SheetPlan", "build_sheet_manifold", "plan_sheet",
           "bottleneck_path", "lift_curve", "liftoff_paper", "sheet_path", "SheetCells", "sheet_cells"]

#: the fields the sheet planner reads (the network's forces, l_s and alpha; the dataset's curvature; nondimensional;
#: ``fx_bar`` signed, ``fn_bar`` the table's upward force on the suspended region at the lift-off point)
SHEET_FIELDS = ("fx_bar", "fn_bar", "ls_bar", "alpha", "kappa_bar_max")
_GUARD = np.finfo(float).tiny  # a sparse graph drops exact zeros: a zero weight is stored as this


@dataclass(frozen=True)
class SheetLimits:
    """One sheet's limits, nondimensional (lengths in its ``L_gb``).

    ``length_bar``: ``l / L_gb``; ``ls_max_bar``: the suspended length allowed (``(l - margin) / L_gb``);
    ``kappa_max_bar``: ``L_gb / r_min`` (``inf``: no bending limit); ``jaw_depth_bar``, ``jaw_clearance_bar``.
    """

    length_bar: float
    ls_max_bar: float
    kappa_max_bar: float
    jaw_depth_bar: float
    jaw_clearance_bar: float

    def valid(self, fields: dict, z_bar) -> np.ndarray:
        """Where the fields at grip heights ``z_bar`` satisfy every limit (NaN -> False)."""
        ls, kap, a = (np.asarray(fields[k], dtype=float) for k in ("ls_bar", "kappa_bar_max", "alpha"))
        d = sheet_demand(fields["fx_bar"], fields["fn_bar"], ls, self.length_bar)
        with np.errstate(invalid="ignore"):
            return (np.isfinite(d) & (ls <= self.ls_max_bar) & (kap <= self.kappa_max_bar)
                    & jaw_ok(z_bar, a, self.jaw_depth_bar, self.jaw_clearance_bar))


def lift_curve(ls_max: float = 6.84, ls_step: float = 0.01, ls_start: float = 0.02) -> dict[str, np.ndarray]:
    """The zero-horizontal-force lift curve from the flat grasp: one heavy-elastica state per ``l_s`` of
    ``ls_start:ls_step:`` up to ``ls_max`` or where it leaves the primary branch (``F_x = 0``, no moment at the
    lift-off point nor at the grip). Columns ``ls_bar, x_bar, z_bar, alpha, fx_bar, fn_bar, kappa_bar_max``."""
    lift = Lift(ls_start, ls_max)
    rows = []
    for ls in np.arange(ls_start, lift.l_max + 1e-9, ls_step):
        try:
            st = lift.at(float(ls))
        except BaselineError:
            break
        y = st.dense(401)
        rows.append((st.ls, *st.grip, grip_angle(st.theta_grip), 0.0, st.fn, float(np.max(np.abs(y[3]))) / KB_BAR))
    a = np.array(rows, dtype=float)
    keys = ("ls_bar", "x_bar", "z_bar", "alpha", "fx_bar", "fn_bar", "kappa_bar_max")
    return {k: a[:, i].copy() for i, k in enumerate(keys)}


class SheetManifold:
    """The sheet planner's fields on a regular grid (:class:`~paperfold.planning.tabulation.GridManifold`,
    bilinear), the lift curve from the flat grasp, and the workspace ``W``; callable like a manifold function."""

    def __init__(self, table: GridManifold, lift: dict[str, np.ndarray], workspace: Workspace,
                 metadata: dict | None = None):
        self.table, self.lift, self.workspace = table, {k: np.asarray(v, float) for k, v in lift.items()}, workspace
        self.metadata = dict(metadata or {})

    def __call__(self, x_bar, z_bar) -> dict[str, np.ndarray]:
        out = self.table(x_bar, z_bar)
        out["lambda"] = np.abs(out["fx_bar"]) / np.where(out["fn_bar"] > 0, out["fn_bar"], np.nan)
        return out

    def save(self, path) -> None:
        t = self.table
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            write_npz(fh, {"_grid": np.array([t.x0, t.z0, t.hx, t.hz]), "_keys": np.array(list(t.fields), dtype=str),
                           "_lift_keys": np.array(list(self.lift), dtype=str),
                           "_metadata": np.array(json.dumps(self.metadata, sort_keys=True, default=str)),
                           "_workspace": np.array(json.dumps(self.workspace.to_dict())),
                           **{f"field_{i}": v for i, v in enumerate(t.fields.values())},
                           **{f"lift_{i}": v for i, v in enumerate(self.lift.values())}})

    @classmethod
    def load(cls, path) -> SheetManifold:
        with np.load(path, allow_pickle=False) as d:
            x0, z0, hx, hz = d["_grid"].tolist()
            fields = {str(k): d[f"field_{i}"] for i, k in enumerate(d["_keys"])}
            lift = {str(k): d[f"lift_{i}"] for i, k in enumerate(d["_lift_keys"])}
            meta = json.loads(str(d["_metadata"]))
            ws = Workspace.from_dict(json.loads(str(d["_workspace"])))
        return cls(GridManifold(x0, z0, hx, hz, fields), lift, ws, meta)


def build_sheet_manifold(cols: dict, workspace: Workspace, spacing: float = 0.01, lift: dict | None = None,
                         metadata: dict | None = None, model=None) -> SheetManifold:
    """Tabulate :data:`SHEET_FIELDS` on a grid of ``spacing`` over ``W``'s bounds, with the :func:`lift_curve`
    (computed here unless given).

    With ``model`` (a trained :class:`~paperfold.nfm.model.NFM`, the pipeline's way) the forces ``fx_bar, fn_bar``,
    ``ls_bar`` and ``alpha`` are the network's, NaN where it is outside its workspace outline; ``kappa_bar_max``
    (a limit, not part of the demand; the network does not predict it) is the dataset's, linear on the Delaunay
    triangles of its grip positions (:class:`scipy.interpolate.LinearNDInterpolator`). Without ``model`` every
    field is the dataset's, so interpolated, NaN outside their hull.
    """
    missing = [k for k in SHEET_FIELDS if k not in cols]
    if missing:
        raise KeyError(f"the dataset has no {missing} (rebuild it: the sheet planner needs {list(SHEET_FIELDS)})")
    pts = np.column_stack([cols["x_bar"], cols["z_bar"]])
    from_data = SHEET_FIELDS if model is None else ("kappa_bar_max",)
    interp = LinearNDInterpolator(pts, np.column_stack([cols[k] for k in from_data]))
    x0, x1, z0, z1 = workspace.bounds
    h = float(spacing)
    xs = np.arange(max(0.0, x0 - 2 * h), x1 + 2 * h, h)
    zs = np.arange(max(0.0, z0 - 2 * h), z1 + 2 * h, h)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    vals = interp(X.ravel(), Z.ravel()).reshape(len(xs), len(zs), len(from_data))
    fields = {k: vals[..., i] for i, k in enumerate(from_data)}
    if model is not None:
        pred = model.predict(X, Z)
        outside = ~pred["in_workspace"] | np.isnan(fields["kappa_bar_max"])
        for k in ("fx_bar", "fn_bar", "ls_bar", "alpha"):
            fields[k] = np.where(outside, np.nan, pred[k])
        fields["kappa_bar_max"] = np.where(outside, np.nan, fields["kappa_bar_max"])
    table = GridManifold(xs[0], zs[0], h, h, {k: fields[k] for k in SHEET_FIELDS})
    source = "dataset" if model is None else "network (kappa_bar_max: dataset)"
    return SheetManifold(table, lift_curve() if lift is None else lift, workspace,
                         {"spacing": h, "rows": int(len(pts)), "source": source, **(metadata or {})})


def bottleneck_path(weights: sp.csr_matrix, source: int, target: int) -> float:
    """The smallest possible largest edge weight over the paths between two nodes of an undirected graph
    (symmetric ``weights``, no zero weights): the largest edge on their path in the minimum spanning tree.
    ``inf`` when they are not connected."""
    tree = minimum_spanning_tree(weights)
    tree = (tree + tree.T).tocsr()
    _, pred = breadth_first_order(tree, source, directed=False, return_predecessors=True)
    if target != source and pred[target] < 0:
        return float("inf")
    path = [target]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    if len(path) < 2:
        return 0.0
    # the weight of each path edge (child a, its predecessor b), read from a's row of the tree
    a, b = np.asarray(path[:-1]), np.asarray(path[1:])
    start, count = tree.indptr[a], tree.indptr[a + 1] - tree.indptr[a]
    owner = np.repeat(np.arange(len(a)), count)
    idx = np.arange(int(count.sum())) + np.repeat(start - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
    hit = tree.indices[idx] == b[owner]
    return float(np.max(tree.data[idx[hit]]))


@dataclass(eq=False)
class SheetPlan:
    """A sheet plan (nondimensional): the points sent (the grasp first), their fields, the peak ``D``."""

    x_bar: np.ndarray
    z_bar: np.ndarray
    alpha: np.ndarray
    demand: np.ndarray
    lam: np.ndarray
    ls_bar: np.ndarray
    kappa_bar_max: np.ndarray
    jaw_tip_bar: np.ndarray
    lift_points: int  # points 0..lift_points-1 are the grasp and the lift curve
    departure: dict
    goal: dict
    grid_bottleneck: float
    peak_demand: float
    peak_index: int
    cost: float
    cells: np.ndarray
    timings: dict
    smoothing: dict = field(default_factory=dict)
    valid_cells: int = 0
    grid_cells: int = 0


def _cell_graph(valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 8-connected neighbour pairs ``(u, v)`` of the ``valid`` cells (node ``k`` = the ``k``-th valid cell in
    row-major order), each pair once, and the node number of each cell (-1 where not valid)."""
    nx, nz = valid.shape
    node = np.full((nx, nz), -1, dtype=np.int64)
    node[valid] = np.arange(int(valid.sum()))
    us, vs = [], []
    for dx, dz in ((1, -1), (1, 0), (1, 1), (0, 1)):
        a = node[0:nx - dx, max(0, -dz):nz - max(0, dz)]
        b = node[dx:nx, max(0, dz):nz - max(0, -dz)]
        ok = (a >= 0) & (b >= 0)
        us.append(a[ok])
        vs.append(b[ok])
    return np.concatenate(us), np.concatenate(vs), node


@dataclass(eq=False)
class SheetCells:
    """The planner's cells of one paper (all of them that any crease may use, the window ``x <= 2 l_s_max``,
    ``z <= l_s_max``): cell ``(i, j)`` is centred at ``((ix0 + i + 0.5) d, (iz0 + j + 0.5) d)``; ``D`` and ``valid``
    per cell, and ``reach``: the smallest largest ``D`` over every path from the grasp (the lift curve's cells and
    the library's flips, at their solved peaks) to the cell, ``inf`` where none, NaN where not valid. What depends on
    the paper only: solved once with its lift-off library (:func:`sheet_cells`)."""

    d: float
    ix0: int
    iz0: int
    D: np.ndarray
    valid: np.ndarray
    reach: np.ndarray

    @property
    def x(self) -> np.ndarray:
        return (self.ix0 + np.arange(self.D.shape[0]) + 0.5) * self.d

    @property
    def z(self) -> np.ndarray:
        return (self.iz0 + np.arange(self.D.shape[1]) + 0.5) * self.d


def _paper_window(sm: SheetManifold, limits: SheetLimits) -> tuple[float, float, float, float]:
    wx0, wx1, wz0, wz1 = sm.workspace.bounds
    return (max(wx0, 0.0), min(wx1, 2.0 * limits.ls_max_bar), max(wz0, 0.0), min(wz1, limits.ls_max_bar))


def _discretise(sm, limits, d, win, fields: dict | None = None):
    """The cells of size ``d`` over the window ``win = (x0, x1, z0, z1)``: the first cell's indices, each cell's
    ``D`` and whether it is valid (inside ``W`` and within the limits); ``fields`` (a dict) receives the sheet
    manifold's fields at the cell centres."""
    ix0, iz0 = int(np.floor(win[0] / d)), int(np.floor(win[2] / d))
    nx, nz = max(int(np.ceil(win[1] / d)) - ix0, 1), max(int(np.ceil(win[3] / d)) - iz0, 1)
    x = (ix0 + np.arange(nx) + 0.5) * d
    z = (iz0 + np.arange(nz) + 0.5) * d
    X, Z = np.meshgrid(x, z, indexing="ij")
    inside = sm.workspace.contains(X, Z)
    f = {k: np.full((nx, nz), np.nan) for k in SHEET_FIELDS}
    out = sm.table(X[inside], Z[inside])
    for k in SHEET_FIELDS:
        f[k][inside] = out[k]
    D = sheet_demand(f["fx_bar"], f["fn_bar"], f["ls_bar"], limits.length_bar)
    valid = inside & limits.valid(f, Z)
    if fields is not None:
        fields.update(f)
    return ix0, iz0, D, valid


def _departures(sm, limits, library, d, ix0, iz0, valid):
    """The departures' cells, way lengths from the grasp, references (lift index / library entry / stand-up), kinds
    (0: lift curve, 2: flip, 3: stand-up), peak demands and summed demands, and the lift curve's arc length and
    valid prefix."""
    nx, nz = valid.shape
    L = sm.lift
    lz_ok = limits.valid(L, L["z_bar"]) & (L["ls_bar"] <= limits.ls_max_bar)
    n_ok = int(np.argmin(lz_ok)) if not lz_ok.all() else len(lz_ok)
    lcx = np.floor(L["x_bar"][:n_ok] / d).astype(int) - ix0
    lcz = np.floor(L["z_bar"][:n_ok] / d).astype(int) - iz0
    inr = (lcx >= 0) & (lcx < nx) & (lcz >= 0) & (lcz < nz)
    lift_idx = np.flatnonzero(inr)
    lift_idx = lift_idx[valid[lcx[lift_idx], lcz[lift_idx]]]
    _, first = np.unique(lcx[lift_idx] * nz + lcz[lift_idx], return_index=True)  # the earliest lift point per cell
    lift_idx = lift_idx[np.sort(first)]
    larc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(L["x_bar"]), np.diff(L["z_bar"])))])
    dep_cell = [np.column_stack([lcx[lift_idx], lcz[lift_idx]])]
    dep_len = [larc[lift_idx]]
    dep_ref = [lift_idx]
    dep_kind = [np.zeros(len(lift_idx), dtype=int)]
    dep_peak, dep_sum = [np.zeros(len(lift_idx))], [np.zeros(len(lift_idx))]
    if library is not None and len(library.start):
        within = np.flatnonzero(library.admissible(limits))
        ent = library.entry[within]
        ecx = np.floor(ent[:, 0] / d).astype(int) - ix0
        ecz = np.floor(ent[:, 1] / d).astype(int) - iz0
        inr = (ecx >= 0) & (ecx < nx) & (ecz >= 0) & (ecz < nz)
        inr[inr] = valid[ecx[inr], ecz[inr]]
        within, ecx, ecz = within[inr], ecx[inr], ecz[inr]
        up_end = np.asarray(library.metadata["up_end"], dtype=float).reshape(-1, 3)[library.start[within]]
        ks = np.searchsorted(L["ls_bar"], library.ls_from[library.start[within]])
        l_move = np.hypot(*(library.entry[within, :2] - up_end[:, :2]).T)
        dep_cell.append(np.column_stack([ecx, ecz]))
        dep_len.append(larc[np.minimum(ks, len(larc) - 1)] + l_move)
        dep_ref.append(within)
        dep_kind.append(np.full(len(within), 2, dtype=int))
        dep_peak.append(library.peak[within])
        dep_sum.append(np.mean(library.move_demand[within], axis=1) * l_move / d)
    su = getattr(library, "standup", None)
    if su is not None and len(su["entry"]):
        within = np.flatnonzero(library.standup_admissible(limits))
        ent = su["entry"][within]
        ecx = np.floor(ent[:, 0] / d).astype(int) - ix0
        ecz = np.floor(ent[:, 1] / d).astype(int) - iz0
        inr = (ecx >= 0) & (ecx < nx) & (ecz >= 0) & (ecz < nz)
        inr[inr] = valid[ecx[inr], ecz[inr]]
        within, ecx, ecz = within[inr], ecx[inr], ecz[inr]
        ks = int(min(np.searchsorted(L["ls_bar"], su["ls_from"]), len(larc) - 1))
        mv = np.concatenate([np.broadcast_to(np.asarray(su["up_end"], float)[None, None, :], (len(within), 1, 3)),
                             su["poses"][within]], axis=1)
        l_move = np.sum(np.hypot(*np.diff(mv[..., :2], axis=1).transpose(2, 0, 1)), axis=1)
        dep_cell.append(np.column_stack([ecx, ecz]))
        dep_len.append(larc[ks] + l_move)
        dep_ref.append(within)
        dep_kind.append(np.full(len(within), 3, dtype=int))
        dep_peak.append(library.standup_peak()[within])
        dep_sum.append(np.mean(su["demand"][within], axis=1) * l_move / d)
    return (np.vstack(dep_cell), np.concatenate(dep_len), np.concatenate(dep_ref), np.concatenate(dep_kind),
            np.concatenate(dep_peak), np.concatenate(dep_sum), larc, n_ok)


def sheet_cells(sm: SheetManifold, limits: SheetLimits, delta_bar: float, library=None) -> SheetCells:
    """The paper's cells and their ``reach`` (:class:`SheetCells`): the bottleneck stage of the search, from the
    grasp to every cell at once, the largest edge on each cell's path in the minimum spanning tree of the cell graph
    with edge weights ``max(D_u, D_v)`` and a virtual source joined to the departures
    (:func:`scipy.sparse.csgraph.minimum_spanning_tree`)."""
    d = float(delta_bar)
    ix0, iz0, D, valid = _discretise(sm, limits, d, _paper_window(sm, limits))
    dep_cell, _, _, _, dep_peak, _, _, _ = _departures(sm, limits, library, d, ix0, iz0, valid)
    u, v, node = _cell_graph(valid)
    n = int(valid.sum())
    S = n
    Dn = D[valid]
    reach = np.full(valid.shape, np.nan)
    if n == 0 or len(dep_cell) == 0:
        reach[valid] = np.inf
        return SheetCells(d, ix0, iz0, D, valid, reach)
    src = node[dep_cell[:, 0], dep_cell[:, 1]]
    w_src = np.maximum(Dn[src], dep_peak)
    order = np.lexsort((w_src, src))  # one edge per source cell: its smallest weight (coo would sum duplicates)
    first = np.ones(len(order), dtype=bool)
    first[1:] = src[order][1:] != src[order][:-1]
    uniq = order[first]
    w = np.concatenate([np.maximum(np.maximum(Dn[u], Dn[v]), _GUARD), np.maximum(w_src[uniq], _GUARD)])
    g = sp.coo_matrix((w, (np.concatenate([u, np.full(len(uniq), S)]), np.concatenate([v, src[uniq]]))),
                      shape=(n + 1, n + 1)).tocsr()
    tree = minimum_spanning_tree(g.maximum(g.T).tocsr())
    tree = (tree + tree.T).tocsr()
    order, pred = breadth_first_order(tree, S, directed=False, return_predecessors=True)
    # the largest edge from S along the tree, level by level (a node's predecessor comes before it in BFS order)
    wpred = np.zeros(n + 1)
    a = order[1:]
    cnt = tree.indptr[a + 1] - tree.indptr[a]
    owner = np.repeat(np.arange(len(a)), cnt)
    idx = np.arange(int(cnt.sum())) + np.repeat(tree.indptr[a] - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
    hit = tree.indices[idx] == pred[a][owner]
    wpred[a[owner[hit]]] = tree.data[idx[hit]]
    mm = np.full(n + 1, np.inf)
    mm[S] = 0.0
    depth = np.zeros(n + 1, dtype=np.int64)
    for k in a:  # depth in BFS order
        depth[k] = depth[pred[k]] + 1
    for lev in range(1, int(depth[a].max(initial=0)) + 1):
        at = a[depth[a] == lev]
        mm[at] = np.maximum(mm[pred[at]], wpred[at])
    reach[valid] = mm[:n]
    return SheetCells(d, ix0, iz0, D, valid, reach)


def plan_sheet(sm: SheetManifold, limits: SheetLimits, goal_x_bar: float, goal_z_bar: tuple[float, float], *,
               delta_bar: float, n_points: int = 240, step_weight: float = 0.01,
               library=None, cells: SheetCells | None = None) -> SheetPlan:
    """Plan from the flat grasp to the goal line ``x = goal_x_bar``, ``z`` in ``goal_z_bar`` (module docstring).

    ``library``: the paper's solved flips and stand-ups (:class:`~paperfold.planning.liftoff.LiftoffLibrary`); each
    entry within the limits is a departure whose demand is its solved peak. ``None``: the lift curve only.
    ``cells``: the paper's :class:`SheetCells` for these limits, library and ``delta_bar`` (solved with the library);
    made here (the bottleneck stage for every cell) where not given.

    Raises :class:`~paperfold.planning.search.PlanningError` where no valid cell of the goal line is reachable
    from the lift curve (the message says which limits leave it out)."""
    t0 = time.perf_counter()
    d = float(delta_bar)
    if not (np.isfinite(d) and d > 0):
        raise PlanningError(f"delta_bar must be a positive number, got {delta_bar!r}")
    if int(n_points) < 8:
        raise PlanningError(f"n_points must be >= 8, got {n_points}")
    z_lo, z_hi = map(float, goal_z_bar)
    ws = sm.workspace
    if cells is None:
        cells = sheet_cells(sm, limits, d, library)
    elif not np.isclose(cells.d, d, rtol=1e-12, atol=0):
        raise PlanningError(f"the cells given are of {cells.d} L_gb, the plan's of {d}")
    ix0, iz0, D, valid = cells.ix0, cells.iz0, cells.D, cells.valid
    nx, nz = valid.shape
    x, z = cells.x, cells.z
    win = (x[0] - 0.5 * d, x[-1] + 0.5 * d, z[0] - 0.5 * d, z[-1] + 0.5 * d)
    t1 = time.perf_counter()

    # departures: the valid cells the lift curve passes through (a prefix of it that keeps every limit), and the
    # library's flips within the limits, entering the grid at their entry's cell with the flip's solved peak demand
    L = sm.lift
    dep_cell, dep_len, dep_ref, dep_kind, dep_peak, dep_sum, larc, n_ok = _departures(sm, limits, library, d, ix0,
                                                                                     iz0, valid)
    n_flips = int(np.count_nonzero(dep_kind == 2))
    # goal cells: the column of the goal line, heights in range, the goal point itself valid
    gix = int(np.floor(goal_x_bar / d)) - ix0
    if not 0 <= gix < nx:
        raise PlanningError(f"the goal line x_bar = {goal_x_bar:.4f} lies outside the planning window {win}")
    gz = np.flatnonzero((z >= z_lo) & (z <= z_hi) & valid[gix])
    if len(gz):
        gp = sm.table(np.full(len(gz), goal_x_bar), z[gz])
        gz = gz[limits.valid(gp, z[gz])]
    if len(dep_cell) == 0:
        raise PlanningError(f"no departure: no valid cell on the lift curve (valid cells: {int(valid.sum())} of "
                            f"{valid.size}; {limits})")
    if len(gz) == 0:
        raise PlanningError(f"no goal: no valid cell on the line x_bar = {goal_x_bar:.4f} with z_bar in "
                            f"[{z_lo:.4f}, {z_hi:.4f}] (valid cells: {int(valid.sum())} of {valid.size}; {limits})")

    # stage 1: the bottleneck, the smallest reach over the goal cells (the cells' reach: the paper's, solved once)
    u, v, node = _cell_graph(valid)
    n = int(valid.sum())
    S, G = n, n + 1
    Dn = D[valid]
    src_nodes = node[dep_cell[:, 0], dep_cell[:, 1]]
    goal_nodes = node[gix, gz]
    w_src = np.maximum(Dn[src_nodes], dep_peak)
    B = float(np.min(cells.reach[gix, gz]))
    if not np.isfinite(B):
        raise PlanningError(f"no path from the lift curve to the goal line x_bar = {goal_x_bar:.4f} (z_bar "
                            f"{z_lo:.4f}..{z_hi:.4f}) within the limits (valid cells: {n})")
    t2 = time.perf_counter()

    # stage 2: the least sum of (D + step_weight) over the cells with D <= B (a directed graph: entering v costs)
    keep = np.concatenate([Dn <= B, [True, True]])
    ok = keep[u] & keep[v]
    cu, cv = u[ok], v[ok]
    cost_n = Dn + float(step_weight)
    # the way from the grasp at the sum stage's cost per cell (a flip's: its solved demand, on average, too)
    lift_cost = float(step_weight) * dep_len / d + dep_sum
    sok = keep[src_nodes] & (w_src <= B)
    gok = keep[goal_nodes]
    # one source edge per cell: the departure of least cost among those within the bottleneck
    cand = np.flatnonzero(sok)
    order = cand[np.lexsort((lift_cost[cand], src_nodes[cand]))]
    first = np.ones(len(order), dtype=bool)
    first[1:] = src_nodes[order][1:] != src_nodes[order][:-1]
    best_dep = order[first]
    rows = np.concatenate([cu, cv, np.full(len(best_dep), S), goal_nodes[gok]])
    cols_ = np.concatenate([cv, cu, src_nodes[best_dep], np.full(int(gok.sum()), G)])
    w = np.concatenate([cost_n[cv], cost_n[cu], lift_cost[best_dep] + cost_n[src_nodes[best_dep]],
                        np.zeros(int(gok.sum()))])
    graph = sp.csr_matrix((np.maximum(w, _GUARD), (rows, cols_)), shape=(n + 2, n + 2))
    dist, pred = dijkstra(graph, directed=True, indices=S, return_predecessors=True)
    if not np.isfinite(dist[G]):  # cannot happen: stage 1 found a path within B
        raise PlanningError("no path within the bottleneck (internal error)")
    path = [int(pred[G])]
    while pred[path[-1]] != S:
        path.append(int(pred[path[-1]]))
    path = np.array(path[::-1])
    vix, viz = np.nonzero(valid)
    cells = np.column_stack([vix[path], viz[path]])
    j_dep = int(best_dep[np.flatnonzero(src_nodes[best_dep] == path[0])[0]])
    kind, k_dep = int(dep_kind[j_dep]), int(dep_ref[j_dep])
    g_cell = cells[-1]
    goal_pt = np.array([goal_x_bar, z[g_cell[1]]])
    t3 = time.perf_counter()

    # the points sent: the grasp, the way to the departure (the lift curve, or a flip), the smoothed grid part
    centres = np.column_stack([x[cells[:, 0]], z[cells[:, 1]]])
    move_from, flip = None, None
    if kind == 0:
        dep_pt = np.array([L["x_bar"][k_dep], L["z_bar"][k_dep]])
    elif kind == 2:
        dep_pt = library.entry[k_dep, :2].copy()
    else:
        dep_pt = library.standup["entry"][k_dep, :2].copy()
    poly = np.vstack([dep_pt, centres, goal_pt])
    l_grid = float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1)))
    l_lift = float(dep_len[j_dep])
    if kind == 0:
        n_lift = int(np.clip(round((n_points - 1) * l_lift / max(l_lift + l_grid, 1e-12)), 4, n_points - 5))
        s_l = np.linspace(0.0, l_lift, n_lift)
        lift_pts = np.column_stack([np.interp(s_l, larc[:k_dep + 1], L["x_bar"][:k_dep + 1]),
                                    np.interp(s_l, larc[:k_dep + 1], L["z_bar"][:k_dep + 1])])
        lift_fields = {k: np.interp(s_l, larc[:k_dep + 1], L[k][:k_dep + 1]) for k in L}
    else:  # a flip or a stand-up: up the lift curve to its start, then the library's poses (the ones the DER solved)
        if kind == 2:
            mv = library.move_poses(k_dep)
            ls_up = library.ls_from[library.start[k_dep]]
        else:
            mv = library.standup["poses"][k_dep]
            ls_up = library.standup["ls_from"]
        kf = int(min(np.searchsorted(L["ls_bar"], ls_up), len(larc) - 1))
        l_up = float(larc[kf])
        n_up = int(np.clip(round((n_points - 1 - len(mv)) * l_up / max(l_lift + l_grid, 1e-12)), 4,
                           n_points - len(mv) - 5))
        s_u = np.linspace(0.0, l_up, n_up)
        up = {k: np.interp(s_u, larc[:kf + 1], L[k][:kf + 1]) for k in L}
        lift_pts = np.vstack([np.column_stack([up["x_bar"], up["z_bar"]]), mv[:, :2]])
        lift_fields = {k: np.concatenate([up[k], np.full(len(mv), np.nan)]) for k in L}
        lift_fields["alpha"] = np.concatenate([up["alpha"], mv[:, 2]])
        n_lift = len(lift_pts)
        move_from = 1 + n_up  # the first pose of the library's move (waypoint 0 is the grasp)
        flip = ((library.move_demand[k_dep], library.move_kappa[k_dep]) if kind == 2 else
                (library.standup["demand"][k_dep], library.standup["kappa"][k_dep]))
    lift_alpha = lift_fields["alpha"]
    raw = resample(poly, n_points - n_lift)
    raw_vals = sm.table(raw[:, 0], raw[:, 1])
    cap = max(B, float(np.nanmax(sheet_demand(raw_vals["fx_bar"], raw_vals["fn_bar"], raw_vals["ls_bar"],
                                              limits.length_bar)[1:])))

    def is_valid(px, pz):
        vals = sm.table(px, pz)
        dd = sheet_demand(vals["fx_bar"], vals["fn_bar"], vals["ls_bar"], limits.length_bar)
        with np.errstate(invalid="ignore"):
            return ws.contains(px, pz) & limits.valid(vals, pz) & (dd <= cap)

    y, info = smooth_within(raw, is_valid, fallback=poly)
    y[0], y[-1] = dep_pt, goal_pt
    gv = sm.table(y[:, 0], y[:, 1])
    if flip is not None:
        gv["alpha"][0] = (library.entry if kind == 2 else library.standup["entry"])[k_dep, 2]
    if kind == 0:  # the departure point is on the lift curve: its values are the lift's (the table's interpolate)
        for k in SHEET_FIELDS:
            gv[k][0] = L[k][k_dep]
    xs = np.concatenate([[0.0], lift_pts[:, 0], y[1:, 0]])
    zs = np.concatenate([[0.0], lift_pts[:, 1], y[1:, 1]])
    al = np.concatenate([[0.0], lift_alpha, gv["alpha"][1:]])
    fx = np.concatenate([[0.0], lift_fields["fx_bar"], gv["fx_bar"][1:]])
    fn = np.concatenate([[0.0], lift_fields["fn_bar"], gv["fn_bar"][1:]])
    ls = np.concatenate([[0.0], lift_fields["ls_bar"], gv["ls_bar"][1:]])
    kap = np.concatenate([[0.0], lift_fields["kappa_bar_max"], gv["kappa_bar_max"][1:]])
    dem = sheet_demand(fx, fn, ls, limits.length_bar)
    dem[0] = 0.0  # the flat grasp: nothing lifted, no force
    if flip is not None:  # the flip's move: the DER's solved demand and curvature at the poses sent
        dem[move_from:move_from + len(flip[0])] = flip[0]
        kap[move_from:move_from + len(flip[1])] = flip[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(fn > 0, np.abs(fx) / np.where(fn > 0, fn, 1.0), np.nan)
    lam[0] = np.nan
    k_peak = int(np.nanargmax(dem))
    t4 = time.perf_counter()
    return SheetPlan(
        x_bar=xs, z_bar=zs, alpha=al, demand=dem, lam=lam, ls_bar=ls, kappa_bar_max=kap,
        jaw_tip_bar=jaw_tip_height(zs, al, limits.jaw_depth_bar), lift_points=1 + n_lift,
        departure={"kind": {0: "lift curve", 2: "flip", 3: "stand-up"}[kind],
                   "lift_index": k_dep if kind == 0 else None,
                   "ls_bar": float(gv["ls_bar"][0]), "x_bar": float(dep_pt[0]), "z_bar": float(dep_pt[1]),
                   "candidates": int(len(dep_cell)), "flip_candidates": n_flips, "move_from_index": move_from,
                   **({} if kind != 3 else {
                       "standup_entry": k_dep, "standup_from_ls_bar": float(library.standup["ls_from"]),
                       "standup_stand": [float(v) for v in library.standup["stand"]],
                       "standup_peak_demand_der": float(np.max(flip[0])),
                       "standup_kappa_bar_max_der": float(np.max(flip[1]))}),
                   **({} if kind != 2 else {
                       "library_entry": k_dep, "flip_from_ls_bar": float(library.ls_from[library.start[k_dep]]),
                       "flip_peak_demand_der": float(np.max(flip[0])),
                       "flip_kappa_bar_max_der": float(np.max(flip[1]))})},
        goal={"x_bar": float(goal_pt[0]), "z_bar": float(goal_pt[1]), "candidates": int(len(gz)),
              "range_bar": [z_lo, z_hi]},
        grid_bottleneck=float(B), peak_demand=float(dem[k_peak]), peak_index=k_peak, cost=float(dist[G]),
        cells=cells, timings={"discretise": t1 - t0, "bottleneck": t2 - t1, "sum": t3 - t2, "smooth": t4 - t3,
                              "total": t4 - t0},
        smoothing=info, valid_cells=n, grid_cells=int(valid.size))


def sheet_path(sm: SheetManifold, limits: SheetLimits, start_bar, goal_bar, *, delta_bar: float, n_points: int,
               window: tuple[float, float, float, float], step_weight: float = 0.01) -> tuple[np.ndarray, dict]:
    """A path between two points of the dataset's manifold on the sheet objective (the closed loop's replan,
    the sheet_closed method, docs/planning.md): the cells of ``delta_bar`` in ``window``, the least largest ``D``
    between the start's cell and the goal's first (:func:`bottleneck_path`), then the least sum of ``D + step_weight``
    among the cells with ``D`` at most that, smoothed within the valid cells and that peak, its ends carried to
    the exact start and goal. Returns ``((n, 2) x_bar, z_bar)`` and ``{"peak_demand", "bottleneck"}``.

    Raises :class:`~paperfold.planning.search.PlanningError` where the start's or the goal's cell is not valid or
    no path joins them within the window."""
    d = float(delta_bar)
    x0, x1, z0, z1 = window
    ix0, iz0, D, valid = _discretise(sm, limits, d, (x0, x1, max(z0, 0.0), z1))
    nx, nz = valid.shape
    x = (ix0 + np.arange(nx) + 0.5) * d
    z = (iz0 + np.arange(nz) + 0.5) * d
    cell = []
    for name, pt in (("start", start_bar), ("goal", goal_bar)):
        i, j = int(np.floor(pt[0] / d)) - ix0, int(np.floor(pt[1] / d)) - iz0
        if not (0 <= i < nx and 0 <= j < nz and valid[i, j]):
            raise PlanningError(f"the {name} ({pt[0]:.4f}, {pt[1]:.4f}) is not in a valid cell of the window")
        cell.append((i, j))
    u, v, node = _cell_graph(valid)
    Dn = D[valid]
    s_node, g_node = int(node[cell[0]]), int(node[cell[1]])
    n = int(valid.sum())
    w = np.maximum(np.maximum(Dn[u], Dn[v]), _GUARD)
    sym = sp.coo_matrix((w, (u, v)), shape=(n, n)).tocsr()
    sym = sym.maximum(sym.T).tocsr()
    B = max(float(Dn[s_node]), float(Dn[g_node]), bottleneck_path(sym, s_node, g_node) if s_node != g_node else 0.0)
    if not np.isfinite(B):
        raise PlanningError("no path joins the start and the goal within the window and the limits")
    keep = Dn <= B
    ok = keep[u] & keep[v]
    cu, cv = u[ok], v[ok]
    cost_n = Dn + float(step_weight)
    graph = sp.csr_matrix((np.maximum(np.concatenate([cost_n[cv], cost_n[cu]]), _GUARD),
                           (np.concatenate([cu, cv]), np.concatenate([cv, cu]))), shape=(n, n))
    _, pred = dijkstra(graph, directed=True, indices=s_node, return_predecessors=True)
    path = [g_node]
    while path[-1] != s_node:
        path.append(int(pred[path[-1]]))
    vix, viz = np.nonzero(valid)
    path = np.array(path[::-1])
    centres = np.column_stack([x[vix[path]], z[viz[path]]])
    poly = np.vstack([np.asarray(start_bar, float), centres, np.asarray(goal_bar, float)])
    raw = resample(poly, int(n_points))
    cap = max(B, float(np.nanmax(sheet_demand(*(sm.table(raw[:, 0], raw[:, 1])[k] for k in ("fx_bar", "fn_bar",
                                                                                            "ls_bar")),
                                              limits.length_bar))))

    def is_valid(px, pz):
        vals = sm.table(px, pz)
        dd = sheet_demand(vals["fx_bar"], vals["fn_bar"], vals["ls_bar"], limits.length_bar)
        with np.errstate(invalid="ignore"):
            return np.asarray(sm.workspace.contains(px, pz), bool) & limits.valid(vals, pz) & (dd <= cap)

    y, _ = smooth_within(raw, is_valid, fallback=poly)
    y[0], y[-1] = start_bar, goal_bar
    vals = sm.table(y[:, 0], y[:, 1])
    dem = sheet_demand(vals["fx_bar"], vals["fn_bar"], vals["ls_bar"], limits.length_bar)
    return y, {"peak_demand": float(np.nanmax(dem)), "bottleneck": float(B)}


#: the code that plans a sheet scenario (its code version, recorded in the sidecar)
SHEET_CODE = ("paperfold.planning.sheet", "paperfold.planning.liftoff", "paperfold.planning.scenarios",
              "paperfold.trajectory")


def sheet_limits(sc, paper: dict | None, sheet_cfg: dict, jaw: dict) -> tuple[SheetLimits, dict]:
    """The limits of scenario ``sc`` (:class:`~paperfold.planning.scenarios.Scenario`) and where each comes from:
    the bending radius from the paper's ``r_min_m`` or ``thickness / (2 yield_strain)`` (none where the paper gives
    neither), the jaw from ``robot.jaw``, the suspended length from the sheet's length less its margin."""
    paper = dict(paper or {})
    eps = float(sheet_cfg["yield_strain"])
    if paper.get("r_min_m") is not None:
        r_min, source = float(paper["r_min_m"]), "papers.r_min_m"
    elif paper.get("thickness") is not None:
        r_min = float(paper["thickness"]) / (2.0 * eps)
        source = f"thickness {paper['thickness']} m / (2 x yield strain {eps})"
    else:
        r_min, source = None, "no thickness or r_min_m for this paper: no bending limit"
    lim = SheetLimits(length_bar=sc.length / sc.lgb, ls_max_bar=sc.ls_max_bar,
                      kappa_max_bar=float("inf") if r_min is None else sc.lgb / r_min,
                      jaw_depth_bar=float(jaw["depth_m"]) / sc.lgb,
                      jaw_clearance_bar=float(jaw["clearance_m"]) / sc.lgb)
    info = {"r_min_m": r_min, "r_min_source": source, "kappa_bar_limit": lim.kappa_max_bar if r_min else None,
            "jaw_depth_m": float(jaw["depth_m"]), "jaw_clearance_m": float(jaw["clearance_m"]),
            "ls_max_bar": sc.ls_max_bar, "length_bar": lim.length_bar}
    return lim, info


def liftoff_paper(sc, paper: dict | None) -> dict:
    """What a lift-off library is solved for (:func:`paperfold.planning.liftoff.build_liftoff`): the scenario's
    paper, its length, ``L_gb`` and outline profile."""
    width = (paper or {}).get("width")
    return {"name": sc.paper, "length_m": float(sc.length), "lgb_m": float(sc.lgb),
            "profile": sheet_profile(sc.paper) if width is not None else "uniform"}


def plan_sheet_scenario(sc, sm: SheetManifold, settings, sheet_cfg: dict, paper: dict | None, jaw: dict, out=None,
                        frame=None, config: dict | None = None, inputs: tuple = (), library=None):
    """Plan ``sc`` with the sheet objective and (with ``out``) write its trajectory; returns ``(Trajectory,
    summary)``. ``library``: the paper's solved flips (:class:`~paperfold.planning.liftoff.LiftoffLibrary`, checked
    to be this paper's under these limits), ``None``: the lift curve only. A plan whose peak demand exceeds
    ``mu_s - margin`` is written all the same, with a warning on stderr naming the waypoint and the value (the
    sidecar's ``peak_warning``)."""
    lgb = sc.lgb
    lim, lim_info = sheet_limits(sc, paper, sheet_cfg, jaw)
    z_lo, z_hi = (float(v) / lgb for v in sheet_cfg["goal_z_m"])
    goal_x = sc.goal[0] / lgb
    want = liftoff_paper(sc, paper) if library is not None else None
    t0 = time.perf_counter()
    try:
        if library is not None:
            library.check(want, lim)
        d_bar = settings.delta_m / lgb
        cells = getattr(library, "cells", None)
        if cells is not None and not np.isclose(cells.d, d_bar, rtol=1e-12, atol=0):
            raise PlanningError(f"the lift-off library's cells are of {cells.d} L_gb, the plan's of {d_bar} "
                                "(planning.delta_m changed: rebuild it)")
        res = plan_sheet(sm, lim, goal_x, (z_lo, z_hi), delta_bar=d_bar, n_points=settings.n_points,
                         step_weight=float(sheet_cfg["step_weight"]), library=library, cells=cells)
    except PlanningError as e:
        raise ScenarioError(f"{sc.name} (L_gb = {lgb} m), sheet objective: {e}") from None
    t1 = time.perf_counter()
    mu_s, margin = float(settings.mu_s), float(sheet_cfg["margin"])
    goal_m = [float(res.goal["x_bar"] * lgb), float(res.goal["z_bar"] * lgb)]
    scd = sc.as_dict() | {"start_m": [0.0, 0.0], "start_bar": [0.0, 0.0], "goal_m": goal_m,
                          "goal_bar": [res.goal["x_bar"], res.goal["z_bar"]]}
    traj = Trajectory(res.x_bar, res.z_bar, res.alpha, lgb, lam=res.lam, ls_bar=res.ls_bar)
    summary = path_summary(traj, scd, "sheet", mu_s, t1 - t0)
    k = res.peak_index
    warning = None
    if res.peak_demand > mu_s - margin:
        warning = (f"{sc.name}: the plan's peak demand D = {res.peak_demand:.4f} at waypoint {k} (x = "
                   f"{res.x_bar[k] * lgb:.4f} m, z = {res.z_bar[k] * lgb:.4f} m) exceeds mu_s - margin = "
                   f"{mu_s - margin:.4f}: the sheet may slide there")
        print(f"paperfold plan: warning: {warning}", file=sys.stderr)
    tip = res.jaw_tip_bar * lgb
    summary.update(
        objective="sheet",
        peak_demand=res.peak_demand, peak_index=k, margin=margin, demand_limit=mu_s - margin, peak_warning=warning,
        grid_bottleneck=res.grid_bottleneck, sum_demand=float(np.nansum(res.demand)), cost=res.cost,
        demand=[float(v) for v in res.demand],
        max_kappa_bar=float(np.nanmax(res.kappa_bar_max)), min_jaw_tip_m=float(np.min(tip)),
        limits=lim_info,
        lift={"points": res.lift_points, "departure": res.departure,
              "library": None if library is None else {
                  "flips": int(len(library.start)), "within_limits": int(np.count_nonzero(library.within)),
                  "standups": 0 if library.standup is None else int(len(library.standup["entry"])),
                  "standups_within_limits": int(np.count_nonzero(library.standup_admissible(lim))),
                  **library.metadata.get("provenance", {})},
              "note": "points 0..lift_points-1: the flat grasp, then the zero-horizontal-force lift curve (heavy "
                      "elastica, F_x = 0, no moment at either end) up to the departure the planner chose, and on a "
                      "flip the library's straight move, on a stand-up the library's stand and roll-over (their "
                      "demand and curvature the DER's, solved once per paper); the DER's simulate-point cannot re-solve the lift within 0.1 L_gb of the flat "
                      "state: their figures are the lift curve's own"},
        goal_choice={"z_m": goal_m[1], "x_m": goal_m[0], "range_m": list(map(float, sheet_cfg["goal_z_m"])),
                     "candidates": res.goal["candidates"],
                     "reason": "of the valid heights on the line x = C - goal offset within range_m, the one whose "
                               "path has the smallest peak demand, then the smallest sum of (D + step_weight)"},
        timings=res.timings, delta_bar=settings.delta_m / lgb, grid_cells=res.grid_cells, valid_cells=res.valid_cells,
        smoothing=res.smoothing,
        provenance={"sheet_manifold": sm.metadata,
                    **provenance_record({"scenario": sc.name, "objective": "sheet", **(config or {})}, inputs=inputs,
                                        code=SHEET_CODE, kind="trajectory"),
                    "created_utc": utc_now()},
    )
    return finish_plan(traj, summary, out, frame)
