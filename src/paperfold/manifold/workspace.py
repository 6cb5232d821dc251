"""The workspace W: the region of the (x̄, z̄) plane covered by the dataset's inputs, as a concave outline.

Outline method: an *alpha shape* of the input points by edge length. Delaunay-triangulate the points
(:class:`scipy.spatial.Delaunay`), keep the triangles whose longest edge is at most ``scale`` and take
their union (``shapely.coverage_union_all``: the kept triangles tile the region without overlaps). Why
this one:

- it is what the released code of the paper does (an alpha shape from a Delaunay triangulation), with
  no raster in between, so the outline runs through data points and does not depend on a pixel size;
- its one parameter has a direct meaning: a gap in the data wider than ``scale`` is cut out of W (a
  notch, or a hole), a gap narrower than ``scale`` is bridged. Pick it a few times the sample spacing
  (the default is 2.5 times the 90th percentile of the nearest-neighbour distances);
- the longest-edge test (rather than the classic circumradius test) never punches holes into the
  interior through slivers of nearly collinear points, which a curve-by-curve sampling is full of.

The geometry is a ``shapely`` (2.x) polygon or multipolygon: :meth:`Workspace.contains` is
``shapely.contains_xy`` on the prepared geometry (vectorised; a point on the outline counts as outside),
:meth:`Workspace.nearest_inside` uses ``shapely.shortest_line`` (the nearest points). The boundary rings
(outer boundaries counter-clockwise, holes clockwise; a point is in W if it lies inside an odd number of
them) are plain lists of floats in :meth:`Workspace.to_dict`, so the workspace travels as a JSON artifact
of the dataset (``results/dataset/workspace.json``, :func:`paperfold.manifold.workspace_file.write_workspace`)
and in a model checkpoint.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from scipy.spatial import Delaunay, cKDTree


__all__ = ["Workspace", "alpha_shape", "read_workspace"]

#: the workspace's format in to_dict / workspace.json
WORKSPACE_KIND = "paperfold.planning.Workspace"


def alpha_shape(points: np.ndarray, scale: float):
    """The union (a shapely polygon or multipolygon) of the Delaunay triangles whose longest edge is at most
    ``scale``.

    Parameters
    ----------
    points : (n, 2) array
    scale : float
        Longest triangle edge kept.
    """
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) < 3:
        raise ValueError("a workspace needs at least 3 distinct points")
    tri = Delaunay(pts)
    s = tri.simplices
    corners = pts[s]  # (m, 3, 2)
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    longest = np.max(np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2), axis=1)
    keep = (longest <= scale) & (np.abs(cross) > 0)
    if not keep.any():
        raise ValueError(f"no Delaunay triangle has all edges <= scale = {scale:g}; increase scale")
    tris = shapely.polygons(corners[keep])
    return shapely.normalize(shapely.coverage_union_all(tris))


def _polygons(geom) -> list:
    return list(geom.geoms) if hasattr(geom, "geoms") else [geom]


@dataclass(eq=False)
class Workspace:
    """The workspace W as a shapely (multi)polygon (see the module docstring).

    Attributes
    ----------
    geometry : shapely Polygon or MultiPolygon
    scale : float
        The alpha-shape length scale it was made with (informative).
    """

    geometry: object
    scale: float = float("nan")

    def __post_init__(self) -> None:
        g = self.geometry
        if g is None or g.is_empty or g.geom_type not in ("Polygon", "MultiPolygon"):
            raise ValueError(f"a workspace needs a non-empty polygon, got {getattr(g, 'geom_type', g)!r}")
        shapely.prepare(g)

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
        return cls(alpha_shape(pts, float(scale)), float(scale))

    @classmethod
    def from_rings(cls, rings, scale: float = float("nan")) -> Workspace:
        """The region inside an odd number of the rings (each an (m, 2) array, closed or not)."""
        polys = [shapely.Polygon(np.asarray(r, dtype=float)) for r in rings]
        if not polys:
            raise ValueError("a workspace needs at least one ring")
        g = polys[0]
        for p in polys[1:]:
            g = shapely.symmetric_difference(g, p)
        return cls(shapely.normalize(g), scale)

    @property
    def rings(self) -> list[np.ndarray]:
        """Boundary rings, not closed: outer boundaries counter-clockwise, holes clockwise, largest area first."""
        out = []
        for p in _polygons(shapely.orient_polygons(self.geometry)):
            out.append(np.asarray(p.exterior.coords)[:-1])
            out += [np.asarray(h.coords)[:-1] for h in p.interiors]
        areas = [abs(shapely.Polygon(r).area) for r in out]
        return [out[i] for i in np.argsort(areas)[::-1]]

    def to_dict(self) -> dict:
        """JSON-serialisable form (rings as lists of [x̄, z̄])."""
        return {"kind": WORKSPACE_KIND, "version": 1,
                "scale": self.scale if np.isfinite(self.scale) else None, "rings": [r.tolist() for r in self.rings]}

    @classmethod
    def from_dict(cls, d: dict) -> Workspace:
        """Inverse of :meth:`to_dict`."""
        if d.get("kind", WORKSPACE_KIND) != WORKSPACE_KIND:
            raise ValueError(f"not a workspace dict: kind = {d.get('kind')!r}")
        scale = d.get("scale")
        return cls.from_rings(d["rings"], float("nan") if scale is None else float(scale))

    # ------------------------------------------------------------------ geometry
    @property
    def outline(self) -> np.ndarray:
        """The largest outer boundary, closed (first point repeated at the end), shape (n, 2)."""
        big = max(_polygons(self.geometry), key=lambda p: p.area)
        return np.asarray(shapely.orient_polygons(big).exterior.coords)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, z_min, z_max)."""
        x0, z0, x1, z1 = self.geometry.bounds
        return (float(x0), float(x1), float(z0), float(z1))

    @property
    def area(self) -> float:
        return float(self.geometry.area)

    def contains(self, x_bar: np.ndarray | float, z_bar: np.ndarray | float) -> np.ndarray:
        """Whether points lie in W (vectorised; NaN -> False); same shape as the broadcast inputs."""
        x, z = np.broadcast_arrays(np.asarray(x_bar, dtype=float), np.asarray(z_bar, dtype=float))
        return np.asarray(shapely.contains_xy(self.geometry, x, z), dtype=bool)

    def nearest_inside(self, x_bar: np.ndarray | float, z_bar: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point of W to each query point (points in W are returned unchanged).

        A point outside goes to its nearest point on the outline (``shapely.shortest_line``), nudged inside
        by a tiny step along the same direction.
        """
        x, z = np.broadcast_arrays(np.asarray(x_bar, dtype=float), np.asarray(z_bar, dtype=float))
        xo, zo = x.astype(float).ravel().copy(), z.astype(float).ravel().copy()
        out = np.flatnonzero(~self.contains(xo, zo) & np.isfinite(xo) & np.isfinite(zo))
        if len(out):
            lines = shapely.shortest_line(self.geometry, shapely.points(xo[out], zo[out]))
            near = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0]  # first point: on W
            q = np.column_stack([xo[out], zo[out]])
            d = near - q
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
            x0, x1, z0, z1 = self.bounds
            tiny = 1e-9 * max(x1 - x0, z1 - z0, 1.0)
            best = near.copy()
            todo = np.ones(len(out), dtype=bool)
            for step in tiny * 10.0 ** np.arange(0, 8):
                cand = near + step * d
                ok = todo & self.contains(cand[:, 0], cand[:, 1])
                best[ok] = cand[ok]
                todo &= ~ok
                if not todo.any():
                    break
            xo[out], zo[out] = best[:, 0], best[:, 1]
        return xo.reshape(x.shape), zo.reshape(x.shape)


# ---------------------------------------------------------------------- the JSON artifact
def read_workspace(path) -> tuple[Workspace, dict]:
    """``(Workspace, the file's dict)`` of a ``workspace.json``."""
    d = json.loads(Path(path).read_text())
    return Workspace.from_dict(d), d


