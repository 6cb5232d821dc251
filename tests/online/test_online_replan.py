"""Replanning from windows cut out of one grid made before the loop gives what discretising each window gives.

The closed loop cuts each replan window out of one grid (``OnlineManifold.cells``, ``Grid.sub``) instead of
discretising the window again; these tests hold the two to the same numbers, on a made-up manifold whose
workspace has a hole and a penalty region, so that the mask, the costs and the searched path all matter.
"""

import numpy as np
import pytest

from paperfold.manifold.workspace import Workspace
from paperfold.online.mpc import ClosedLoop, MPCSettings, OnlineManifold
from paperfold.planning.planner import plan
from paperfold.planning.tabulation import GridManifold, discretise

LGB = 0.048


def field(x, z):
    x, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(z, float))
    return {"lambda": 0.05 + 0.5 * (z - 1.0) ** 2 + 0.2 * np.sin(3 * x) ** 2, "alpha": 0.45 * x + 0.1 * z,
            "ls_bar": 0.5 + x}


@pytest.fixture(scope="module")
def manifold():
    h = 0.1
    X, Z = np.meshgrid(np.arange(0.0, 7.0 + h / 2, h), np.arange(0.0, 3.0 + h / 2, h))
    keep = np.hypot(X - 3.5, Z - 1.2) > 0.5  # a hole in W the paths go round
    ws = Workspace.from_points(X[keep], Z[keep], scale=3 * h)
    table = GridManifold.from_function(field, (0.0, 7.2, 0.0, 3.2), 0.01)
    return OnlineManifold(table, field, ws, LGB, 0.958)


WINDOWS = [(0.3, 2.1, 0.0, 1.6), (2.2, 4.9, 0.4, 2.3), (-0.7, 1.0, 0.0, 0.9), (5.5, 7.6, 1.0, 3.5)]


@pytest.mark.parametrize("window", WINDOWS)
def test_a_window_cut_from_the_big_grid_is_the_discretised_window(manifold, window):
    d = 0.002 / LGB
    big = manifold.cells(d, 0.03 / LGB)
    cut = big.sub(window)
    ref = discretise(manifold.table, manifold.workspace, d, penalty_ls_bar=0.958, window=window)
    assert cut is not None and cut.shape == ref.shape and (cut.ix0, cut.iz0) == (ref.ix0, ref.iz0)
    assert cut.window == ref.window
    for k in ("x", "z", "lam", "alpha", "ls", "inside", "valid", "cost"):
        assert np.array_equal(getattr(cut, k), getattr(ref, k), equal_nan=True), k
    assert 0 < ref.valid.sum() < ref.valid.size  # the comparison covers valid and invalid cells
    assert big.sub((-5.0, 1.0, 0.0, 1.0)) is None  # outside what the big grid covers: not guessed


def test_plan_with_a_given_grid_is_the_plan_without(manifold):
    d = 0.002 / LGB
    start, goal, window = (2.4, 0.7), (4.6, 1.9), WINDOWS[1]
    grid = manifold.cells(d, 0.03 / LGB).sub(window)
    a = plan(manifold.table, manifold.workspace, start, goal, delta_bar=d, penalty_ls_bar=0.958, n_points=49,
             window=window)
    b = plan(manifold.table, manifold.workspace, start, goal, delta_bar=d, penalty_ls_bar=0.958, n_points=49,
             window=window, grid=grid)
    assert np.array_equal(a.x_bar, b.x_bar) and np.array_equal(a.z_bar, b.z_bar)
    assert np.array_equal(a.cell_path, b.cell_path) and a.cost == b.cost
    with pytest.raises(ValueError, match="not the one asked for"):
        plan(manifold.table, manifold.workspace, start, goal, delta_bar=d, penalty_ls_bar=0.958, n_points=49,
             window=WINDOWS[0], grid=grid)


def test_replan_equals_planning_the_window_from_scratch(manifold):
    """ClosedLoop.replan (cut windows) against the same steps with every window discretised anew."""
    st = MPCSettings()
    loop = ClosedLoop(manifold, st)
    d, m = st.delta_m / LGB, st.window_margin_m / LGB
    for start, goal in [((1.0, 0.6), (2.5, 1.4)), ((2.6, 0.8), (4.4, 1.6)), ((4.5, 1.7), (6.2, 1.0))]:
        part, info = loop.replan(start, goal, 40, 0.3)
        assert info["status"] == "ok", info
        win = (min(start[0], goal[0]) - m, max(start[0], goal[0]) + m, max(min(start[1], goal[1]) - m, 0.0),
               max(start[1], goal[1]) + m)
        ref = plan(manifold.table, manifold.workspace, start, goal, delta_bar=d, penalty_ls_bar=0.958, n_points=40,
                   window=win)
        # replan carries the cell path's ends onto the exact start and goal where that stays valid; the
        # planner's path already begins and ends there, so the two must agree to round-off
        assert np.allclose(part[:, 0], ref.x_bar, atol=1e-12) and np.allclose(part[:, 1], ref.z_bar, atol=1e-12)
