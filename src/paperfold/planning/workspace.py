"""The workspace W: the region of the (x̄, z̄) plane covered by the dataset's inputs, as a concave outline.

Outline method: an *alpha shape* of the input points by edge length. Delaunay-triangulate the points
(:class:`scipy.spatial.Delaunay`), keep the triangles whose longest edge is at most ``scale`` and take
the boundary of their union. Why this one:

- it is what the released code of the paper does (an alpha shape from a Delaunay triangulation), with
  no raster in between, so the outline runs through data points and does not depend on a pixel size;
- its one parameter has a direct meaning: a gap in the data wider than ``scale`` is cut out of W (a
  notch, or a hole), a gap narrower than ``scale`` is bridged. Pick it a few times the sample spacing
  (the default is 2.5 times the 90th percentile of the nearest-neighbour distances);
- the longest-edge test (rather than the classic circumradius test) never punches holes into the
  interior through slivers of nearly collinear points, which a curve-by-curve sampling is full of.

The boundary is kept as rings (outer boundaries counter-clockwise, holes clockwise); a point is in W if
it lies inside an odd number of rings. :meth:`Workspace.contains` is a raster lookup, exact: a raster
of about 1000 pixels across is filled once by scanlines at the pixel centres; pixels that an edge of a
ring passes through (and their neighbours) are answered by :meth:`matplotlib.path.Path.contains_points`
instead, all others by the raster. The rings are plain lists of floats in :meth:`Workspace.to_dict`, so
the workspace travels in a JSON sidecar or a model checkpoint.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from matplotlib.path import Path
from scipy import ndimage
from scipy.spatial import Delaunay, cKDTree

__all__ = ["Workspace", "alpha_shape_rings"]

_RASTER_PIXELS = 1024  # raster pixels along the longer side of the bounds


def _signed_area(ring: np.ndarray) -> float:
    x, z = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(z, -1)) - np.dot(np.roll(x, -1), z))


def alpha_shape_rings(points: np.ndarray, scale: float) -> list[np.ndarray]:
    """Boundary rings of the union of the Delaunay triangles whose longest edge is at most ``scale``.

    Parameters
    ----------
    points : (n, 2) array
    scale : float
        Longest triangle edge kept.

    Returns
    -------
    list of (m, 2) arrays, not closed (first point not repeated); outer rings counter-clockwise, holes
    clockwise, largest area first.
    """
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) < 3:
        raise ValueError("a workspace needs at least 3 distinct points")
    tri = Delaunay(pts)
    s = tri.simplices.copy()
    nb = tri.neighbors.copy()
    a, b, c = pts[s[:, 0]], pts[s[:, 1]], pts[s[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    cw = cross < 0  # orient every triangle counter-clockwise (swap vertices 1, 2 and their opposite neighbours)
    s[cw, 1], s[cw, 2] = s[cw, 2].copy(), s[cw, 1].copy()
    nb[cw, 1], nb[cw, 2] = nb[cw, 2].copy(), nb[cw, 1].copy()
    longest = np.max(np.linalg.norm(pts[s] - pts[np.roll(s, -1, axis=1)], axis=2), axis=1)
    keep = (longest <= scale) & (np.abs(cross) > 0)
    if not keep.any():
        raise ValueError(f"no Delaunay triangle has all edges <= scale = {scale:g}; increase scale")
    # boundary edges: edge k of a kept triangle (opposite vertex k) whose neighbour is missing or dropped;
    # directed along the counter-clockwise triangle, so W lies on the left
    starts, ends = [], []
    for k in range(3):
        n = nb[:, k]
        bnd = keep & ((n < 0) | ~keep[np.maximum(n, 0)])
        starts.append(s[bnd, (k + 1) % 3])
        ends.append(s[bnd, (k + 2) % 3])
    e0, e1 = np.concatenate(starts), np.concatenate(ends)
    out: dict[int, list[int]] = {}
    for i, v in enumerate(e0.tolist()):
        out.setdefault(v, []).append(i)
    used = np.zeros(len(e0), dtype=bool)
    rings = []
    for first in range(len(e0)):
        if used[first]:
            continue
        ring = [int(e0[first])]
        e = first
        while True:
            used[e] = True
            v = int(e1[e])
            cand = [j for j in out[v] if not used[j] or j == first]
            if len(cand) > 1:  # a pinch vertex: stay on the same wedge (first edge clockwise from the way back)
                back = pts[int(e0[e])] - pts[v]
                ang_back = np.arctan2(back[1], back[0])
                d = pts[e1[cand]] - pts[v]
                cw_turn = np.mod(ang_back - np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
                cw_turn[cw_turn == 0] = 2 * np.pi
                cand = [cand[int(np.argmin(cw_turn))]]
            if not cand:  # cannot happen for a triangulated region; guard against an endless loop
                break
            e = cand[0]
            if e == first:
                break
            ring.append(v)
        r = pts[np.array(ring)]
        if len(r) >= 3 and abs(_signed_area(r)) > 0:
            rings.append(r)
    rings.sort(key=lambda r: -abs(_signed_area(r)))
    return rings


@dataclass(eq=False)
class Workspace:
    """The workspace W as a set of boundary rings (see the module docstring).

    Attributes
    ----------
    rings : list of (m, 2) arrays
        Outer boundaries counter-clockwise, holes clockwise, largest first; not closed.
    scale : float
        The alpha-shape length scale the rings were made with (informative).
    """

    rings: list[np.ndarray]
    scale: float = float("nan")
    _raster: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.rings = [np.ascontiguousarray(r, dtype=float).reshape(-1, 2) for r in self.rings]
        if not self.rings:
            raise ValueError("a workspace needs at least one ring")
        self._paths = [Path(np.vstack([r, r[:1]]), closed=True) for r in self.rings]
        self._raster = self._build_raster()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_points(cls, x_bar: np.ndarray, z_bar: np.ndarray, *, scale: float | None = None) -> Workspace:
        """Concave outline of a point cloud (alpha shape by longest Delaunay edge ``<= scale``).

        ``scale=None``: 2.5 times the 90th percentile of the nearest-neighbour distances.
        """
        pts = np.column_stack([np.ravel(x_bar), np.ravel(z_bar)]).astype(float)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if scale is None:
            d, _ = cKDTree(pts).query(pts, k=2)
            scale = 2.5 * float(np.percentile(d[:, 1], 90))
        if not (scale > 0):
            raise ValueError(f"scale must be positive, got {scale}")
        return cls(alpha_shape_rings(pts, float(scale)), float(scale))

    def to_dict(self) -> dict:
        """JSON-serialisable form (rings as lists of [x̄, z̄])."""
        return {"kind": "paperfold.planning.Workspace", "version": 1,
                "scale": self.scale if np.isfinite(self.scale) else None, "rings": [r.tolist() for r in self.rings]}

    @classmethod
    def from_dict(cls, d: dict) -> Workspace:
        """Inverse of :meth:`to_dict`."""
        if d.get("kind", "paperfold.planning.Workspace") != "paperfold.planning.Workspace":
            raise ValueError(f"not a workspace dict: kind = {d.get('kind')!r}")
        scale = d.get("scale")
        return cls([np.asarray(r, dtype=float) for r in d["rings"]], float("nan") if scale is None else float(scale))

    # ------------------------------------------------------------------ geometry
    @property
    def outline(self) -> np.ndarray:
        """The largest ring, closed (first point repeated at the end), shape (n, 2)."""
        r = self.rings[0]
        return np.vstack([r, r[:1]])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, z_min, z_max) of all rings."""
        allp = np.vstack(self.rings)
        return (float(allp[:, 0].min()), float(allp[:, 0].max()), float(allp[:, 1].min()), float(allp[:, 1].max()))

    @property
    def area(self) -> float:
        return float(sum(_signed_area(r) for r in self.rings))

    def _exact(self, pts: np.ndarray) -> np.ndarray:
        odd = np.zeros(len(pts), dtype=bool)
        for p in self._paths:
            odd ^= p.contains_points(pts)
        return odd

    def _build_raster(self) -> dict:
        x0, x1, z0, z1 = self.bounds
        px = max(x1 - x0, z1 - z0) / _RASTER_PIXELS
        px = px if px > 0 else 1.0
        ox, oz = x0 - 2 * px, z0 - 2 * px
        nx = int(np.ceil((x1 - ox) / px)) + 3
        nz = int(np.ceil((z1 - oz) / px)) + 3
        # scanline parity at the pixel centres (half-open crossing rule)
        zc = oz + (np.arange(nz) + 0.5) * px
        toggles = np.zeros((nz, nx + 1), dtype=np.int32)
        for r in self.rings:
            a, b = r, np.roll(r, -1, axis=0)
            lo, hi = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
            j0 = np.ceil((lo - oz) / px - 0.5).astype(int)  # rows with lo <= zc < hi
            j1 = np.ceil((hi - oz) / px - 0.5).astype(int)
            cnt = np.maximum(j1 - j0, 0)
            if cnt.sum() == 0:
                continue
            e = np.repeat(np.arange(len(a)), cnt)
            j = np.repeat(j0, cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
            t = (zc[j] - a[e, 1]) / (b[e, 1] - a[e, 1])
            xcross = a[e, 0] + t * (b[e, 0] - a[e, 0])
            k = np.clip(np.floor((xcross - ox) / px - 0.5).astype(int) + 1, 0, nx)
            np.add.at(toggles, (j, k), 1)
        inside = (np.cumsum(toggles[:, :nx], axis=1) % 2).astype(bool)
        # pixels an edge passes through, grown by one pixel: answered exactly
        band = np.zeros((nz, nx), dtype=bool)
        for r in self.rings:
            a, b = r, np.roll(r, -1, axis=0)
            n = np.ceil(np.linalg.norm(b - a, axis=1) / (0.25 * px)).astype(int) + 1
            e = np.repeat(np.arange(len(a)), n)
            t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
            p = a[e] + t[:, None] * (b[e] - a[e])
            band[np.floor((p[:, 1] - oz) / px).astype(int), np.floor((p[:, 0] - ox) / px).astype(int)] = True
        band = ndimage.binary_dilation(band, structure=np.ones((3, 3), dtype=bool))
        return {"ox": ox, "oz": oz, "px": px, "inside": inside, "band": band}

    def contains(self, x_bar: np.ndarray | float, z_bar: np.ndarray | float) -> np.ndarray:
        """Whether points lie in W (vectorised; NaN -> False); same shape as the broadcast inputs."""
        x, z = np.broadcast_arrays(np.asarray(x_bar, dtype=float), np.asarray(z_bar, dtype=float))
        R = self._raster
        inside, band = R["inside"], R["band"]
        xf, zf = x.ravel(), z.ravel()
        with np.errstate(invalid="ignore"):
            i = np.floor((xf - R["ox"]) / R["px"])
            j = np.floor((zf - R["oz"]) / R["px"])
        ok = np.isfinite(i) & np.isfinite(j) & (i >= 0) & (j >= 0) & (i < inside.shape[1]) & (j < inside.shape[0])
        res = np.zeros(xf.shape, dtype=bool)
        ii, jj = i[ok].astype(int), j[ok].astype(int)
        res[ok] = inside[jj, ii]
        amb = np.flatnonzero(ok)[band[jj, ii]]
        if len(amb):
            res[amb] = self._exact(np.column_stack([xf[amb], zf[amb]]))
        return res.reshape(x.shape)

    def nearest_inside(self, x_bar: np.ndarray | float, z_bar: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point of W to each query point (points in W are returned unchanged).

        A point outside is projected onto the nearest boundary segment and nudged inside by a tiny step.
        """
        x, z = np.broadcast_arrays(np.asarray(x_bar, dtype=float), np.asarray(z_bar, dtype=float))
        xo, zo = x.astype(float).ravel().copy(), z.astype(float).ravel().copy()
        out = np.flatnonzero(~self.contains(xo, zo) & np.isfinite(xo) & np.isfinite(zo))
        if len(out):
            a = np.vstack(self.rings)
            b = np.vstack([np.roll(r, -1, axis=0) for r in self.rings])
            ab = b - a
            L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            x0, x1, z0, z1 = self.bounds
            tiny = 1e-9 * max(x1 - x0, z1 - z0, 1.0)
            for q in out:
                p = np.array([xo[q], zo[q]])
                t = np.clip(np.einsum("ij,ij->i", p - a, ab) / L2, 0, 1)
                proj = a + t[:, None] * ab
                k = int(np.argmin(np.einsum("ij,ij->i", proj - p, proj - p)))
                normal = np.array([-ab[k, 1], ab[k, 0]]) / np.sqrt(L2[k])  # W is on the left of each edge
                best = proj[k]
                for step in tiny * 10.0 ** np.arange(0, 8):
                    cand = proj[k] + step * normal
                    if self.contains(cand[0], cand[1]):
                        best = cand
                        break
                xo[q], zo[q] = best
        return xo.reshape(x.shape), zo.reshape(x.shape)
