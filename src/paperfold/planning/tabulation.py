"""Manifold functions on grids: a precomputed, bilinearly interpolated manifold and the planner's δ̄-grid.

A *manifold function* maps grip positions to the force manifold's outputs,
``f(x_bar, z_bar) -> {"lambda": ..., "alpha": ..., "ls_bar": ...}`` (vectorised, arrays of the input
shape; nondimensional, lengths in units of ``L_gb``). The network supplies one; :class:`GridManifold`
tabulates one on a regular grid once so that a plan does not run the network again.

:func:`discretise` turns a manifold function into the planner's grid (paper Sec. IV-C): ``δ̄ x δ̄`` cells,
one value per cell taken at the cell's midpoint, and a ``valid`` mask = inside the workspace ``W``, not
in the penalty region ``L_s`` (``l̄_s < penalty_ls_bar``; none where ``penalty_ls_bar <= 0``) and within the
sheet's own length (``l̄_s <= ls_max_bar``, where given: a sheet of length ``l`` cannot lift more than
``l / L_gb``). Cell ``(ix, iz)`` spans
``[ix δ̄, (ix + 1) δ̄] x [iz δ̄, (iz + 1) δ̄]``: the cells are anchored at the origin for every window, so
that plans over different windows (e.g. the replanning of the closed loop) share the same cells. Arrays
are indexed ``[ix, iz]`` (x first), shape ``(nx, nz)``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from paperfold.manifold.workspace import Workspace
from paperfold.provenance import atomic_path, write_npz

__all__ = ["ManifoldFunction", "GridManifold", "HeightPenalty", "Grid", "discretise", "ls_admissible", "MANIFOLD_KEYS"]

ManifoldFunction = Callable[[np.ndarray, np.ndarray], dict[str, np.ndarray]]
MANIFOLD_KEYS = ("lambda", "alpha", "ls_bar")


class GridManifold:
    """A manifold function tabulated at the nodes of a regular grid, bilinear in between.

    Parameters
    ----------
    x0, z0 : float
        Coordinates of node ``[0, 0]``.
    hx, hz : float
        Node spacings.
    fields : dict of str -> (nx, nz) array
        Values at the nodes, ``fields[k][i, j]`` at ``(x0 + i hx, z0 + j hz)``.
    metadata : dict, optional
        JSON-serialisable provenance (saved with the table).

    Calling it returns NaN outside the node range; bilinear interpolation is exact on functions
    ``a + b x + c z + d x z``.
    """

    def __init__(self, x0: float, z0: float, hx: float, hz: float, fields: dict[str, np.ndarray],
                 metadata: dict | None = None):
        self.x0, self.z0, self.hx, self.hz = float(x0), float(z0), float(hx), float(hz)
        self.fields = {k: np.ascontiguousarray(v, dtype=float) for k, v in fields.items()}
        shapes = {v.shape for v in self.fields.values()}
        if len(shapes) != 1 or len(next(iter(shapes))) != 2 or min(next(iter(shapes))) < 2:
            raise ValueError(f"fields must share one 2-D shape with at least 2 nodes per axis, got {shapes}")
        if not (self.hx > 0 and self.hz > 0):
            raise ValueError(f"spacings must be positive, got {hx}, {hz}")
        self.shape = next(iter(shapes))
        self.metadata = dict(metadata or {})

    @classmethod
    def from_function(cls, f: ManifoldFunction, bounds: tuple[float, float, float, float], spacing: float,
                      *, keys: tuple[str, ...] | None = MANIFOLD_KEYS, chunk: int = 1 << 16,
                      metadata: dict | None = None) -> GridManifold:
        """Tabulate ``f`` on nodes ``x_min + i h`` (up to at least ``x_max``), same for ``z``.

        Keeps the outputs named in ``keys`` (all of them if ``None``); ``f`` is called on chunks of at
        most ``chunk`` points (a network's batch).
        """
        x_min, x_max, z_min, z_max = map(float, bounds)
        h = float(spacing)
        if not (h > 0) or not (x_max > x_min and z_max > z_min):
            raise ValueError(f"need spacing > 0 and x_min < x_max, z_min < z_max; got {spacing}, {bounds}")
        nx = max(int(np.ceil((x_max - x_min) / h - 1e-9)) + 1, 2)
        nz = max(int(np.ceil((z_max - z_min) / h - 1e-9)) + 1, 2)
        X, Z = np.meshgrid(x_min + h * np.arange(nx), z_min + h * np.arange(nz), indexing="ij")
        xs, zs = X.ravel(), Z.ravel()
        parts: dict[str, list[np.ndarray]] = {}
        for s in range(0, len(xs), chunk):
            out = f(xs[s:s + chunk], zs[s:s + chunk])
            if keys is not None:
                missing = [k for k in keys if k not in out]
                if missing:
                    raise KeyError(f"the manifold function returned no {missing} (keys: {sorted(out)})")
                out = {k: out[k] for k in keys}
            for k, v in out.items():
                parts.setdefault(k, []).append(np.asarray(v, dtype=float).ravel())
        fields = {k: np.concatenate(v).reshape(nx, nz) for k, v in parts.items()}
        return cls(x_min, z_min, h, h, fields, metadata)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        nx, nz = self.shape
        return (self.x0, self.x0 + (nx - 1) * self.hx, self.z0, self.z0 + (nz - 1) * self.hz)

    def __call__(self, x_bar: np.ndarray | float, z_bar: np.ndarray | float) -> dict[str, np.ndarray]:
        x, z = np.broadcast_arrays(np.asarray(x_bar, dtype=float), np.asarray(z_bar, dtype=float))
        nx, nz = self.shape
        u = (x.ravel() - self.x0) / self.hx
        v = (z.ravel() - self.z0) / self.hz
        eps = 1e-9  # a point on the last node (up to round-off) is inside
        bad = ~((u >= -eps) & (u <= nx - 1 + eps) & (v >= -eps) & (v <= nz - 1 + eps))
        u[bad] = 0.0  # u and v are new arrays (made by the arithmetic above)
        v[bad] = 0.0
        # np.minimum/np.maximum, not np.clip: the same indices at a fraction of the call overhead (a replan of
        # the closed loop reads the table ten times on a few points each)
        i = np.minimum(np.maximum(np.floor(u).astype(np.intp), 0), nx - 2)
        j = np.minimum(np.maximum(np.floor(v).astype(np.intp), 0), nz - 2)
        tu, tv = u - i, v - j
        w00, w10, w01, w11 = (1 - tu) * (1 - tv), tu * (1 - tv), (1 - tu) * tv, tu * tv
        k00 = i * nz + j
        out = {}
        for k, a in self.fields.items():
            fa = a.ravel()
            r = w00 * fa[k00] + w10 * fa[k00 + nz] + w01 * fa[k00 + 1] + w11 * fa[k00 + nz + 1]
            r[bad] = np.nan
            out[k] = r.reshape(x.shape)
        return out

    def save(self, path: str | Path) -> None:
        """Write a ``.npz`` (atomic: a temporary file beside ``path`` renamed onto it)."""
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            write_npz(fh, {"_grid": np.array([self.x0, self.z0, self.hx, self.hz]),
                           "_keys": np.array(list(self.fields), dtype=str),
                           "_metadata": np.array(json.dumps(self.metadata, sort_keys=True, default=str)),
                           **{f"field_{i}": v for i, v in enumerate(self.fields.values())}})

    @classmethod
    def load(cls, path: str | Path) -> GridManifold:
        """Read a table written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as d:
            x0, z0, hx, hz = d["_grid"].tolist()
            keys = [str(k) for k in d["_keys"]]
            fields = {k: d[f"field_{i}"] for i, k in enumerate(keys)}
            metadata = json.loads(str(d["_metadata"]))
        return cls(x0, z0, hx, hz, fields, metadata)


@dataclass(frozen=True)
class HeightPenalty:
    """Soft cost that keeps the gripper off the table: ``weight * max(0, 1 - z̄ / z_min_bar)`` per cell.

    Added to ``λ`` of every cell below ``z_min_bar`` (largest, ``weight``, at the table). Off unless passed.
    """

    z_min_bar: float
    weight: float

    def __post_init__(self) -> None:
        if not (self.z_min_bar > 0) or not (self.weight >= 0):
            raise ValueError(f"HeightPenalty needs z_min_bar > 0 and weight >= 0, got {self}")

    def __call__(self, z_bar: np.ndarray) -> np.ndarray:
        return self.weight * np.maximum(0.0, 1.0 - np.asarray(z_bar, dtype=float) / self.z_min_bar)


@dataclass(eq=False)
class Grid:
    """The discretised manifold: ``δ̄ x δ̄`` cells, arrays indexed ``[ix, iz]``.

    Attributes
    ----------
    delta : float
        Cell size ``δ̄``.
    ix0, iz0 : int
        Global index of the first cell (cell ``(ix, iz)`` of the arrays is global cell ``(ix0 + ix, iz0 + iz)``
        with midpoint ``((ix0 + ix + 1/2) δ̄, (iz0 + iz + 1/2) δ̄)``).
    x, z : (nx,), (nz,) arrays
        Cell midpoints.
    lam, alpha, ls : (nx, nz) arrays
        Manifold at the midpoints; NaN outside ``W`` (not evaluated there).
    inside : (nx, nz) bool array
        Midpoint in ``W``.
    valid : (nx, nz) bool array
        ``inside``, finite values, ``ls >= penalty_ls_bar`` (where ``penalty_ls_bar > 0``) and
        ``ls <= ls_max_bar``.
    cost : (nx, nz) array
        Cost of entering the cell: ``max(λ, 0)`` plus the height penalty; ``inf`` where not valid.
    """

    delta: float
    ix0: int
    iz0: int
    x: np.ndarray
    z: np.ndarray
    lam: np.ndarray
    alpha: np.ndarray
    ls: np.ndarray
    inside: np.ndarray
    valid: np.ndarray
    cost: np.ndarray
    penalty_ls_bar: float
    window: tuple[float, float, float, float]
    height_penalty: HeightPenalty | None = None
    ls_max_bar: float = float("inf")
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def shape(self) -> tuple[int, int]:
        return self.valid.shape

    def cell_of(self, x_bar: float, z_bar: float) -> tuple[int, int]:
        """Array index ``(ix, iz)`` of the cell containing a point (may lie outside the arrays)."""
        return (int(np.floor(x_bar / self.delta)) - self.ix0, int(np.floor(z_bar / self.delta)) - self.iz0)

    def in_range(self, cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < self.shape[0] and 0 <= cell[1] < self.shape[1]

    def centre(self, cell: tuple[int, int] | np.ndarray) -> np.ndarray:
        """Midpoint(s) of cell(s) ``(ix, iz)``; an (k, 2) array of cells gives (k, 2) points."""
        c = np.asarray(cell)
        return np.stack([(self.ix0 + c[..., 0] + 0.5) * self.delta, (self.iz0 + c[..., 1] + 0.5) * self.delta], -1)

    def sub(self, window: tuple[float, float, float, float]) -> Grid | None:
        """The grid :func:`discretise` would make over ``window`` with the same function and settings, cut
        out of this one (``None`` where this grid does not cover every cell of the window).

        The cells are anchored at the origin for every window, so the window's cells are a block of this
        grid's, with the same midpoints (computed the same way) and so the same values, mask and costs, for a
        manifold function evaluated point by point (a :class:`GridManifold`). The closed loop cuts its replan
        windows out of one grid made before the loop instead of discretising every window again.
        """
        d = self.delta
        win = tuple(map(float, window))
        if len(win) != 4 or not all(np.isfinite(win)) or not (win[1] > win[0] and win[3] > win[2]):
            raise ValueError(f"window must be (x_min, x_max, z_min, z_max) with x_min < x_max, z_min < z_max; "
                             f"got {window}")
        ix0, iz0 = int(np.floor(win[0] / d)), int(np.floor(win[2] / d))
        nx = max(int(np.ceil(win[1] / d)) - ix0, 1)
        nz = max(int(np.ceil(win[3] / d)) - iz0, 1)
        a, c = ix0 - self.ix0, iz0 - self.iz0
        if a < 0 or c < 0 or a + nx > self.shape[0] or c + nz > self.shape[1]:
            return None
        blk = (slice(a, a + nx), slice(c, c + nz))
        x = (ix0 + np.arange(nx) + 0.5) * d
        z = (iz0 + np.arange(nz) + 0.5) * d
        return Grid(d, ix0, iz0, x, z, self.lam[blk].copy(), self.alpha[blk].copy(), self.ls[blk].copy(),
                    self.inside[blk].copy(), self.valid[blk].copy(), self.cost[blk].copy(), self.penalty_ls_bar, win,
                    self.height_penalty, self.ls_max_bar)

    def nearest_valid_cell(self, x_bar: float, z_bar: float) -> tuple[int, int] | None:
        """The valid cell whose midpoint is nearest to a point (``None`` when no cell is valid)."""
        ix, iz = np.nonzero(self.valid)
        if len(ix) == 0:
            return None
        d2 = (self.x[ix] - x_bar) ** 2 + (self.z[iz] - z_bar) ** 2
        k = int(np.argmin(d2))
        return int(ix[k]), int(iz[k])


def ls_admissible(ls: np.ndarray, penalty_ls_bar: float, ls_max_bar: float = float("inf")) -> np.ndarray:
    """Where a suspended length is admissible: not in the penalty region ``L_s`` (``l̄_s < penalty_ls_bar``;
    a threshold ``<= 0`` means no penalty region) and within the sheet (``l̄_s <= ls_max_bar``); NaN -> False."""
    ls = np.asarray(ls, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(ls) & (ls <= ls_max_bar)
        if penalty_ls_bar > 0:
            ok &= ls >= penalty_ls_bar
    return ok


def discretise(f: ManifoldFunction, workspace: Workspace, delta_bar: float, *, penalty_ls_bar: float,
               window: tuple[float, float, float, float] | None = None,
               height_penalty: HeightPenalty | None = None, ls_max_bar: float | None = None) -> Grid:
    """Discretise a manifold function on the ``δ̄ x δ̄`` cells covering ``window``.

    Parameters
    ----------
    f : manifold function
        Called once, on the midpoints of the cells inside ``W`` only.
    workspace : Workspace
    delta_bar : float
        Cell size ``δ̄ = δ / L_gb``.
    penalty_ls_bar : float
        Cells with ``l̄_s < penalty_ls_bar`` form the penalty region ``L_s`` (not valid); ``0``: none.
    window : (x_min, x_max, z_min, z_max), optional
        Area covered by the cells (every cell that overlaps it); default the workspace bounds.
    height_penalty : HeightPenalty, optional
        Extra cost near the table (off by default).
    ls_max_bar : float, optional
        Cells with ``l̄_s > ls_max_bar`` are not valid (the sheet's length, less a margin; default no limit).

    Returns
    -------
    Grid
    """
    d = float(delta_bar)
    if not np.isfinite(d) or d <= 0:
        raise ValueError(f"delta_bar must be a positive number, got {delta_bar!r}")
    win = tuple(map(float, workspace.bounds if window is None else window))
    if len(win) != 4 or not all(np.isfinite(win)) or not (win[1] > win[0] and win[3] > win[2]):
        raise ValueError(f"window must be (x_min, x_max, z_min, z_max) with x_min < x_max, z_min < z_max; got {window}")
    ix0, iz0 = int(np.floor(win[0] / d)), int(np.floor(win[2] / d))
    nx = max(int(np.ceil(win[1] / d)) - ix0, 1)
    nz = max(int(np.ceil(win[3] / d)) - iz0, 1)
    if nx * nz > 50_000_000:
        raise ValueError(f"a {nx} x {nz} grid is too large; increase delta_bar or narrow the window")
    x = (ix0 + np.arange(nx) + 0.5) * d
    z = (iz0 + np.arange(nz) + 0.5) * d
    X, Z = np.meshgrid(x, z, indexing="ij")
    inside = workspace.contains(X, Z)
    lam = np.full((nx, nz), np.nan)
    alpha = np.full((nx, nz), np.nan)
    ls = np.full((nx, nz), np.nan)
    if inside.any():
        out = f(X[inside], Z[inside])
        missing = [k for k in MANIFOLD_KEYS if k not in out]
        if missing:
            raise KeyError(f"the manifold function returned no {missing} (keys: {sorted(out)})")
        lam[inside] = np.asarray(out["lambda"], dtype=float).ravel()
        alpha[inside] = np.asarray(out["alpha"], dtype=float).ravel()
        ls[inside] = np.asarray(out["ls_bar"], dtype=float).ravel()
    ls_max = float("inf") if ls_max_bar is None else float(ls_max_bar)
    valid = inside & np.isfinite(lam) & np.isfinite(alpha) & ls_admissible(ls, penalty_ls_bar, ls_max)
    cost = np.full((nx, nz), np.inf)
    c = np.maximum(lam[valid], 0.0)
    if height_penalty is not None:
        c = c + height_penalty(Z[valid])
    cost[valid] = c
    return Grid(d, ix0, iz0, x, z, lam, alpha, ls, inside, valid, cost, float(penalty_ls_bar), win, height_penalty,
                ls_max)
