"""The planner core (paperfold.planning) on synthetic manifolds and point clouds; the dataset only if present."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from matplotlib.path import Path as MplPath
from scipy.sparse.csgraph import shortest_path as cs_shortest_path

from paperfold.manifold.workspace import Workspace
from paperfold.planning.planner import plan
from paperfold.planning.search import PlanningError, neighbour_graph, path_cost, shortest_path, ucs
from paperfold.planning.smooth import resample, smooth_banded, smooth_iterative, smooth_within
from paperfold.planning.tabulation import Grid, GridManifold, HeightPenalty, discretise

DATASET = Path(__file__).resolve().parents[2] / "results" / "dataset" / "nfm_dataset.parquet"


# ---------------------------------------------------------------- helpers
def rect_workspace(x1: float = 4.0, z1: float = 2.0, h: float = 0.05) -> Workspace:
    X, Z = np.meshgrid(np.arange(0, x1 + h / 2, h), np.arange(0, z1 + h / 2, h))
    return Workspace.from_points(X.ravel(), Z.ravel(), scale=3 * h)


def field_fn(lam, ls=None, alpha=None):
    """A manifold function from callables of (x, z) (ls default 10, alpha default x / 4)."""

    def f(x, z):
        x, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(z, float))
        return {"lambda": lam(x, z), "alpha": (x / 4.0) if alpha is None else alpha(x, z),
                "ls_bar": np.full(x.shape, 10.0) if ls is None else ls(x, z)}

    return f


def grid_from_arrays(cost: np.ndarray, valid: np.ndarray, delta: float = 1.0) -> Grid:
    nx, nz = cost.shape
    c = np.where(valid, cost, np.inf)
    lam = np.where(valid, cost, np.nan)
    return Grid(delta, 0, 0, (np.arange(nx) + 0.5) * delta, (np.arange(nz) + 0.5) * delta, lam, lam.copy(),
                np.where(valid, 10.0, np.nan), valid.copy(), valid.copy(), c, 0.0, (0, nx * delta, 0, nz * delta))


def reference_cost(cost: np.ndarray, valid: np.ndarray, s, g) -> float:
    """Independent: loops over cells, a COO graph and scipy.sparse.csgraph.shortest_path (Dijkstra)."""
    nx, nz = cost.shape
    rows, cols, w = [], [], []
    for i in range(nx):
        for j in range(nz):
            if not valid[i, j]:
                continue
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di or dj) and 0 <= a < nx and 0 <= b < nz and valid[a, b]:
                        rows.append(i * nz + j)
                        cols.append(a * nz + b)
                        w.append(cost[a, b])
    G = sp.coo_matrix((w, (rows, cols)), shape=(nx * nz, nx * nz)).tocsr()
    return float(cs_shortest_path(G, method="D", directed=True, indices=s[0] * nz + s[1])[g[0] * nz + g[1]])


def assert_connected(cells: np.ndarray, valid: np.ndarray) -> None:
    steps = np.abs(np.diff(cells, axis=0))
    assert np.all(steps.max(axis=1) == 1), "consecutive cells must be 8-neighbours"
    assert valid[cells[:, 0], cells[:, 1]].all()


# ---------------------------------------------------------------- workspace
def c_shape_cloud(h: float = 0.05) -> np.ndarray:
    X, Z = np.meshgrid(np.arange(-2, 2 + h / 2, h), np.arange(-2, 2 + h / 2, h))
    r, th = np.hypot(X, Z), np.arctan2(Z, X)
    keep = (r >= 1.0) & (r <= 2.0) & (np.abs(th) >= np.pi / 4)  # an annulus with a notch opening to +x
    return np.column_stack([X[keep], Z[keep]])


def test_workspace_is_concave_c_shape():
    pts = c_shape_cloud()
    ws = Workspace.from_points(pts[:, 0], pts[:, 1], scale=0.15)
    assert ws.contains(1.7, 0.0) == np.False_  # in the notch, inside the convex hull
    assert not ws.contains(0.0, 0.0)  # the hole of the C (connected to the notch)
    assert ws.contains(-1.5, 0.0) and ws.contains(0.0, 1.5) and ws.contains(0.0, -1.5)
    assert not ws.contains(2.5, 0.0)
    assert abs(ws.area - 0.75 * np.pi * 3.0) < 0.08 * 0.75 * np.pi * 3.0  # 3/4 of the annulus
    assert ws.outline.shape[1] == 2 and np.all(ws.outline[0] == ws.outline[-1])
    b = ws.bounds
    assert b[0] == pytest.approx(-2.0) and b[1] == pytest.approx(np.cos(np.pi / 4) * 2, abs=0.06)
    # the raster lookup agrees with the exact test everywhere, vectorised
    q = np.random.default_rng(1).uniform(-2.2, 2.2, (20000, 2))
    exact = np.zeros(len(q), dtype=bool)
    for r in ws.rings:
        exact ^= MplPath(np.vstack([r, r[:1]])).contains_points(q)
    got = ws.contains(q[:, 0], q[:, 1])
    assert got.shape == (20000,) and np.array_equal(got, exact)
    assert ws.contains(q[:6, 0].reshape(2, 3), q[:6, 1].reshape(2, 3)).shape == (2, 3)
    assert not ws.contains(np.nan, 0.0)


def test_workspace_dict_round_trip_and_nearest_inside():
    pts = c_shape_cloud()
    ws = Workspace.from_points(pts[:, 0], pts[:, 1], scale=0.15)
    ws2 = Workspace.from_dict(json.loads(json.dumps(ws.to_dict())))
    q = np.random.default_rng(2).uniform(-2.2, 2.2, (5000, 2))
    assert np.array_equal(ws.contains(q[:, 0], q[:, 1]), ws2.contains(q[:, 0], q[:, 1]))
    assert np.array_equal(ws.outline, ws2.outline) and ws2.scale == ws.scale
    # nearest point of W: inside points unchanged; the notch point goes to the notch's edge (theta = 45 deg)
    x, z = ws.nearest_inside(np.array([-1.5, 1.7]), np.array([0.0, 0.0]))
    assert (x[0], z[0]) == (-1.5, 0.0)
    assert ws.contains(x[1], z[1])
    exact = 1.7 * np.sin(np.pi / 4)  # distance to the 45-degree ray
    assert np.hypot(x[1] - 1.7, z[1]) == pytest.approx(exact, abs=0.06)


# ---------------------------------------------------------------- GridManifold, discretise
def test_grid_manifold_exact_on_bilinear_and_round_trip(tmp_path):
    def f(x, z):
        return {"lambda": 1.0 + 2 * x - 3 * z + 0.5 * x * z, "alpha": 0.1 * x, "ls_bar": 2.0 + z}

    gm = GridManifold.from_function(f, (0.0, 3.0, 0.0, 2.0), 0.07, metadata={"source": "test"})
    assert gm.bounds[1] >= 3.0 and gm.bounds[3] >= 2.0
    rng = np.random.default_rng(3)
    x, z = rng.uniform(0, 3, 1000), rng.uniform(0, 2, 1000)
    got, want = gm(x, z), f(x, z)
    for k in want:
        assert np.max(np.abs(got[k] - want[k])) < 1e-12
    assert np.isnan(gm(np.array([-0.1, 1.0]), np.array([1.0, 5.0]))["lambda"]).all()
    extra = GridManifold.from_function(lambda x, z: {**f(x, z), "psi": x}, (0.0, 1.0, 0.0, 1.0), 0.5)
    assert list(extra.fields) == ["lambda", "alpha", "ls_bar"]  # only the planner's outputs by default
    assert "psi" in GridManifold.from_function(lambda x, z: {**f(x, z), "psi": x}, (0, 1, 0, 1), 0.5, keys=None).fields
    path = tmp_path / "sub" / "manifold.npz"
    gm.save(path)
    assert sorted(p.name for p in path.parent.iterdir()) == ["manifold.npz"]  # no temporary left
    gm2 = GridManifold.load(path)
    assert gm2.metadata == {"source": "test"} and list(gm2.fields) == list(gm.fields)
    for k in gm.fields:
        assert np.array_equal(gm.fields[k], gm2.fields[k])
    assert np.array_equal(gm2(x, z)["lambda"], got["lambda"])


def test_discretise_midpoints_only_inside_and_penalty():
    ws = rect_workspace()
    calls = []
    base = field_fn(lambda x, z: 1.0 + x, ls=lambda x, z: np.hypot(x - 2, z - 1) * 2)

    def f(x, z):
        calls.append(np.column_stack([x, z]))
        return base(x, z)

    d = 0.1
    g = discretise(f, ws, d, penalty_ls_bar=1.0, window=(-0.5, 4.5, -0.5, 2.5))
    assert len(calls) == 1 and ws.contains(calls[0][:, 0], calls[0][:, 1]).all()
    assert g.inside.sum() == len(calls[0]) and (~g.inside).sum() > 0
    X, Z = np.meshgrid(g.x, g.z, indexing="ij")
    assert np.allclose(X[:, 0] / d % 1, 0.5) and np.allclose(g.lam[g.inside], 1.0 + X[g.inside])
    disc = np.hypot(X - 2, Z - 1) * 2 < 1.0
    assert np.array_equal(g.valid, g.inside & ~disc)
    assert np.isinf(g.cost[~g.valid]).all()
    # height penalty, off by default
    hp = HeightPenalty(0.5, 3.0)
    g2 = discretise(base, ws, d, penalty_ls_bar=1.0, height_penalty=hp)
    g1 = discretise(base, ws, d, penalty_ls_bar=1.0)
    X, Z = np.meshgrid(g1.x, g1.z, indexing="ij")
    v = g1.valid
    assert np.allclose(g2.cost[v] - g1.cost[v], 3.0 * np.maximum(0, 1 - Z[v] / 0.5))
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="delta_bar"):
            discretise(base, ws, bad, penalty_ls_bar=1.0)


# ---------------------------------------------------------------- search
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_search_costs_equal_csgraph_on_random_fields(seed):
    rng = np.random.default_rng(seed)
    nx, nz = 23, 17
    cost = rng.uniform(0.1, 5.0, (nx, nz)) ** 2
    valid = rng.uniform(size=(nx, nz)) > 0.25
    s, g = (0, 0), (nx - 1, nz - 1)
    valid[s] = valid[g] = True
    grid = grid_from_arrays(cost, valid)
    ref = reference_cost(cost, valid, s, g)
    if not np.isfinite(ref):
        with pytest.raises(PlanningError, match="no path"):
            ucs(grid, s, g)
        return
    c1, k1 = ucs(grid, s, g)
    c2, k2 = shortest_path(grid, s, g)
    assert k1 == pytest.approx(ref, rel=1e-12) and k2 == pytest.approx(ref, rel=1e-12)
    for cells in (c1, c2):
        assert tuple(cells[0]) == s and tuple(cells[-1]) == g
        assert_connected(cells, valid)
        assert path_cost(grid, cells) == pytest.approx(ref, rel=1e-12)


def test_zero_cost_cells_are_kept():
    nx, nz = 12, 9
    cost = np.full((nx, nz), 3.0)
    cost[:, 4] = 0.0  # a zero-lambda corridor
    valid = np.ones((nx, nz), dtype=bool)
    grid = grid_from_arrays(cost, valid)
    graph, _ = neighbour_graph(grid)
    n_edges = sum(1 for i in range(nx) for j in range(nz) for di in (-1, 0, 1) for dj in (-1, 0, 1)
                  if (di or dj) and 0 <= i + di < nx and 0 <= j + dj < nz)
    assert graph.nnz == n_edges and np.all(graph.data > 0)
    for fn in (ucs, shortest_path):
        cells, c = fn(grid, (0, 4), (nx - 1, 4))
        assert c == 0.0 and np.all(cells[:, 1] == 4)
        cells, c = fn(grid, (0, 0), (nx - 1, 0))  # 3 cells up to the corridor, 4 back down; along it for free
        assert c == 21.0 and np.any(cells[:, 1] == 4)


# ---------------------------------------------------------------- smoothing
def test_banded_smoother_is_the_iterative_fixed_point():
    rng = np.random.default_rng(4)
    p = np.cumsum(rng.normal(scale=0.1, size=(120, 2)), axis=0)  # coordinates of order 1
    y = smooth_banded(p, 0.02, 0.98)
    # the sweeps' change stalls at round-off (~1e-16 per update), so the tolerance must stay above ~1e-13
    y_it = smooth_iterative(p, 0.02, 0.98, tolerance=1e-11, max_sweeps=20_000)
    assert np.max(np.abs(y - y_it)) < 1e-9
    assert np.array_equal(y[[0, -1]], p[[0, -1]])
    res = 0.02 * (p[1:-1] - y[1:-1]) + 0.98 * (y[:-2] - 2 * y[1:-1] + y[2:])
    assert np.max(np.abs(res)) < 1e-12
    assert np.max(np.abs(y - p)) > 0.05  # it does smooth
    assert np.max(np.abs(smooth_iterative(p, tolerance=1e-6) - y)) < 1e-3  # the released code's tolerance


def test_resample_by_arc_length():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    r = resample(pts, 31)
    assert r.shape == (31, 2) and np.array_equal(r[0], pts[0]) and np.array_equal(r[-1], pts[-1])
    assert np.allclose(np.linalg.norm(np.diff(r, axis=0), axis=1)[[0, 5, 20, 29]], 0.1)
    assert np.array_equal(resample(pts[:1], 5), np.zeros((5, 2)))


def test_smooth_within_keeps_points_valid_around_a_corner():
    # an L-shaped valid strip 0.1 wide: smoothing with ws = 0.98 cuts the corner into the invalid part
    def is_valid(x, z):
        return ((x >= 0) & (x <= 3) & (z >= 0) & (z <= 0.1)) | ((x >= 2.9) & (x <= 3) & (z >= 0) & (z <= 3))

    path = np.array([[0.05, 0.05], [2.95, 0.05], [2.95, 2.95]])
    raw = resample(path, 240)
    plain = smooth_banded(raw)
    assert (~is_valid(plain[:, 0], plain[:, 1])).sum() >= 5
    y, info = smooth_within(raw, is_valid, fallback=path)
    assert is_valid(y[:, 0], y[:, 1]).all()
    assert info["boosted"] > 0 and info["pinned"] == 0
    assert np.max(np.abs(y - raw)) > 0.01  # still smoothed
    # an invalid raw point is replaced by the nearest fallback point first
    raw2 = raw.copy()
    raw2[100] = [1.5, 1.5]  # off the strip
    y2, info2 = smooth_within(raw2, is_valid, fallback=path)
    assert info2["replaced_targets"] == 1 and is_valid(y2[:, 0], y2[:, 1]).all()


# ---------------------------------------------------------------- the planner
def test_plan_follows_a_low_cost_corridor():
    ws = rect_workspace()

    def lam(x, z):
        corridor = ((x > 0.2) & (x < 0.4) & (z < 1.6)) | ((z > 1.4) & (z < 1.6)) | ((x > 3.6) & (x < 3.8) & (z < 1.6))
        return np.where(corridor, 0.01, 1.0)

    f = field_fn(lam)
    d = 0.1
    start, goal = np.array([0.31, 0.33]), np.array([3.72, 0.28])
    for search in ("dijkstra", "ucs"):
        r = plan(f, ws, start, goal, delta_bar=d, penalty_ls_bar=1.0, search=search)
        c = r.grid.centre(r.cell_path)
        assert np.all(r.grid.lam[r.cell_path[:, 0], r.cell_path[:, 1]] == 0.01)  # every cell in the corridor
        assert c[:, 1].max() > 1.4  # it went up and over
        assert r.cost == pytest.approx(0.01 * (len(r.cell_path) - 1), rel=1e-9)
        assert r.cost < 1.0  # the straight line would cost ~33
        assert np.max(np.abs(c[[0, -1]] - np.array([start, goal]))) <= d  # ends within one cell
        # the path begins and ends exactly at the requested points
        assert len(r.x_bar) == 240 and (r.x_bar[0], r.z_bar[0]) == tuple(start)
        assert (r.x_bar[-1], r.z_bar[-1]) == tuple(goal) and r.valid_until == 239 and r.goal_in_model
        assert np.allclose(r.alpha, r.x_bar / 4) and r.max_lambda == r.lam.max()
        assert set(r.timings) == {"discretise", "search", "smooth", "alpha", "total"}


def test_plan_points_stay_out_of_the_penalty_region():
    ws = rect_workspace()
    # penalty disc of radius 0.6 around (2, 0.5): the path from left to right must hug it
    f = field_fn(lambda x, z: 0.2 + 3.0 * z, ls=lambda x, z: 5 * np.hypot(x - 2.0, z - 0.5))
    r = plan(f, ws, (0.2, 0.3), (3.8, 0.3), delta_bar=0.05, penalty_ls_bar=3.0)
    assert ws.contains(r.x_bar, r.z_bar).all()
    assert np.all(r.ls_bar >= 3.0) and np.all(np.hypot(r.x_bar - 2.0, r.z_bar - 0.5) >= 0.6)
    assert r.smoothing["boosted"] > 0  # the smoother did cut into the disc and was pulled back
    c1 = plan(f, ws, (0.2, 0.3), (3.8, 0.3), delta_bar=0.05, penalty_ls_bar=3.0, search="ucs").cost
    assert c1 == pytest.approx(r.cost, rel=1e-12)


def test_plan_window_restricts_and_keeps_the_cells():
    ws = rect_workspace()
    f = field_fn(lambda x, z: 1.0 + np.sin(3 * x) * np.cos(2 * z) ** 2)
    full = plan(f, ws, (0.5, 0.5), (3.0, 1.0), delta_bar=0.1, penalty_ls_bar=1.0)
    win = plan(f, ws, (0.5, 0.5), (3.0, 1.0), delta_bar=0.1, penalty_ls_bar=1.0, window=(0.3, 3.2, 0.2, 1.3))
    assert win.cost >= full.cost - 1e-12
    wc = win.grid.centre(win.cell_path)
    assert wc[:, 0].min() > 0.3 - 0.1 and wc[:, 0].max() < 3.2 + 0.1 and wc[:, 1].max() < 1.3 + 0.1
    assert np.array_equal(win.grid.centre(win.start_cell), full.grid.centre(full.start_cell))  # same cells


def _nearest_from_message(msg: str) -> np.ndarray:
    m = re.search(r"nearest valid point: cell centre \(([-\d.]+), ([-\d.]+)\)", msg)
    assert m, msg
    return np.array([float(m.group(1)), float(m.group(2))])


def test_plan_errors_name_the_end_point_and_the_nearest_valid_point():
    ws = rect_workspace()
    f = field_fn(lambda x, z: 1.0 + 0 * x, ls=lambda x, z: np.where(np.abs(x - 2.0) < 0.2, 0.5, 2.0 + 0 * z))
    kw = {"delta_bar": 0.1, "penalty_ls_bar": 1.0}
    with pytest.raises(PlanningError, match=r"start \(4\.5000, 1\.0000\) lies outside the workspace") as e:
        plan(f, ws, (4.5, 1.0), (1.0, 1.0), **kw)
    near = _nearest_from_message(str(e.value))
    assert near[0] == pytest.approx(3.95) and abs(near[1] - 1.0) == pytest.approx(0.05)  # a cell centre at the edge
    with pytest.raises(PlanningError, match=r"goal \(2\.0500, 1\.0000\) lies in the penalty region") as e:
        plan(f, ws, (1.0, 1.0), (2.05, 1.0), **kw)
    near = _nearest_from_message(str(e.value))
    assert near[0] == pytest.approx(2.25) and abs(near[1] - 1.0) == pytest.approx(0.05)
    with pytest.raises(PlanningError, match="no path from start") as e:
        plan(f, ws, (1.0, 1.0), (3.0, 1.0), **kw)
    near = _nearest_from_message(str(e.value))
    assert near[0] == pytest.approx(1.75) and abs(near[1] - 1.0) <= 0.05 + 1e-9  # reachable side of the wall
    for bad in (0.0, -0.1, float("nan"), "x"):
        with pytest.raises(PlanningError, match="delta_bar"):
            plan(f, ws, (1.0, 1.0), (1.5, 1.0), delta_bar=bad, penalty_ls_bar=1.0)
    with pytest.raises(PlanningError, match="window"):
        plan(f, ws, (1.0, 1.0), (1.5, 1.0), window=(0.0, 1.2, 0.0, 2.0), **kw)


def test_plan_on_the_dataset_a4_half():
    if not DATASET.exists():
        pytest.skip(f"{DATASET} not built")
    from scipy.interpolate import NearestNDInterpolator

    from paperfold.manifold.dataset import read_dataset

    cols, _ = read_dataset(DATASET)
    ws = Workspace.from_points(cols["x_bar"], cols["z_bar"])
    near = NearestNDInterpolator(np.column_stack([cols["x_bar"], cols["z_bar"]]),
                                 np.column_stack([cols["lambda"], cols["alpha"], cols["ls_bar"]]))

    def f(x, z):
        v = near(np.column_stack([np.ravel(x), np.ravel(z)]))
        return {k: v[:, i].reshape(np.shape(x)) for i, k in enumerate(("lambda", "alpha", "ls_bar"))}

    x0, x1, z0, z1 = ws.bounds
    gm = GridManifold.from_function(f, (x0, x1, z0, z1), 0.04)
    lgb = 0.048
    r = plan(gm, ws, (0.01 / lgb, 0.03 / lgb), (0.287 / lgb, 0.03 / lgb), delta_bar=0.002 / lgb, penalty_ls_bar=0.958)
    assert ws.contains(r.x_bar, r.z_bar).all() and np.all(r.ls_bar >= 0.958)
    assert plan(gm, ws, (0.01 / lgb, 0.03 / lgb), (0.287 / lgb, 0.03 / lgb), delta_bar=0.002 / lgb,
                penalty_ls_bar=0.958, search="ucs").cost == pytest.approx(r.cost, rel=1e-12)


# ---------------------------------------------------------------- issue 14: penalty 0, the sheet's length
def test_penalty_zero_means_no_penalty_region():
    """A cheap corridor (z = 1) where l_s < 0.958: the default threshold keeps the path out, 0 lets it in."""
    ws = rect_workspace()
    corridor = lambda x, z: np.abs(z - 1.0) < 0.15  # noqa: E731
    f = field_fn(lambda x, z: np.where(corridor(x, z), 0.01, 1.0), ls=lambda x, z: np.where(corridor(x, z), 0.5, 2.0))
    start, goal = np.array([0.3, 0.4]), np.array([3.7, 0.4])
    d = 0.05
    # the threshold as a paper's config entry gives it (0 was silently replaced by 0.958 before)
    from paperfold.planning.scenarios import scenario

    sc = scenario("P", "half", {"P": {"length": 0.3, "width": 0.2, "lgb": 0.05, "penalty_ls_bar": 0}})
    assert sc.penalty_ls_bar == 0.0
    r0 = plan(f, ws, start, goal, delta_bar=d, penalty_ls_bar=sc.penalty_ls_bar)
    c0 = r0.grid.centre(r0.cell_path)
    assert np.any(np.abs(c0[:, 1] - 1.0) < 0.15)  # through the corridor, below 0.958
    assert r0.cost < 0.5 * np.hypot(*(goal - start)) / d
    assert r0.grid.valid.sum() == r0.grid.inside.sum()  # nothing excluded by l_s
    r1 = plan(f, ws, start, goal, delta_bar=d, penalty_ls_bar=0.958)
    c1 = r1.grid.centre(r1.cell_path)
    assert not np.any(np.abs(c1[:, 1] - 1.0) < 0.15) and r1.cost > 3 * r0.cost


def test_sheet_length_limit_and_a_goal_beyond_it():
    """l_s = 1 + x: with l_s <= 3.5 the model ends at x = 2.5; a goal at x = 3.5 is joined by a marked segment."""
    ws = rect_workspace()
    f = field_fn(lambda x, z: 0.05 + 0.1 * (z - 1.0) ** 2, ls=lambda x, z: 1.0 + x)
    start, goal = np.array([0.3, 0.7]), np.array([3.5, 0.7])
    r = plan(f, ws, start, goal, delta_bar=0.05, penalty_ls_bar=0.958, ls_max_bar=3.5)
    n, vu = len(r.x_bar), r.valid_until
    assert n == 240 and 0 < vu < n - 1 and not r.goal_in_model
    assert (r.x_bar[0], r.z_bar[0]) == tuple(start) and (r.x_bar[-1], r.z_bar[-1]) == tuple(goal)
    assert np.all(1.0 + r.x_bar[:vu + 1] <= 3.5 + 1e-12)  # the model's part stays within the sheet
    assert r.model_end[0] == pytest.approx(2.5 - 0.025, abs=0.03)  # the valid cell centre nearest the goal
    assert np.allclose([r.x_bar[vu], r.z_bar[vu]], r.model_end)
    seg = np.column_stack([r.x_bar[vu:], r.z_bar[vu:]])  # straight from model_end to the goal
    t = (seg[:, 0] - r.model_end[0]) / (goal[0] - r.model_end[0])
    assert np.allclose(seg, r.model_end + t[:, None] * (goal - r.model_end), atol=1e-12)
    assert np.all(np.diff(t) > 0)
    # without the limit the same goal is in the model
    free = plan(f, ws, start, goal, delta_bar=0.05, penalty_ls_bar=0.958)
    assert free.goal_in_model and free.valid_until == 239 and np.max(1.0 + free.x_bar) > 4.4
    # a start beyond the limit is refused, with the distance to the nearest valid point
    with pytest.raises(PlanningError, match="needs more sheet than there is") as e:
        plan(f, ws, np.array([3.0, 0.7]), goal, delta_bar=0.05, penalty_ls_bar=0.958, ls_max_bar=3.5)
    assert e.value.distance_bar == pytest.approx(0.5 + 0.025, abs=0.04) and "L_gb away" in str(e.value)


def test_workspace_is_the_union_of_the_kept_delaunay_triangles():
    """Independent of shapely's union: the area is the sum of the kept triangles' areas, every kept triangle's
    centroid is inside, every dropped one's (a long-edged triangle across the notch) outside."""
    from scipy.spatial import Delaunay

    pts = c_shape_cloud()
    scale = 0.15
    ws = Workspace.from_points(pts[:, 0], pts[:, 1], scale=scale)
    tri = Delaunay(np.unique(pts, axis=0))
    c = tri.points[tri.simplices]
    longest = np.max(np.linalg.norm(c - np.roll(c, -1, axis=1), axis=2), axis=1)
    area = 0.5 * np.abs((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                        - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))
    keep = (longest <= scale) & (area > 0)
    assert ws.area == pytest.approx(area[keep].sum(), rel=1e-12)
    cen = c.mean(axis=1)
    assert ws.contains(cen[keep, 0], cen[keep, 1]).all()
    dropped = ~keep & (area > 1e-6)  # slivers' centroids lie on a neighbour's edge
    assert dropped.sum() > 10 and not ws.contains(cen[dropped, 0], cen[dropped, 1]).any()
    # the rings of to_dict describe the same region (odd-even rule)
    ws2 = Workspace.from_dict(ws.to_dict())
    assert ws2.area == pytest.approx(ws.area, rel=1e-12) and ws2.geometry.equals(ws.geometry)
