"""The sheet planner (paperfold.planning.sheet): the whole sheet's friction demand, the start at the flat grasp, the
peak demand minimised first, the jaw and curvature limits, on hand-made manifolds whose answers are known."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from paperfold.gripper import jaw_ok
from paperfold.manifold.workspace import Workspace
from paperfold.planning.planner import plan
from paperfold.planning.sheet import SheetLimits, SheetManifold, bottleneck_path, plan_sheet
from paperfold.planning.tabulation import GridManifold

H = 0.02  # tabulation spacing of the hand-made manifolds [L_gb]
LENGTH = 10.0  # the sheet [L_gb]; F_n = 1 and l_s = 1 everywhere, so D = |F_x| / 10


def _lift(ls_max=3.0):
    """A made-up lift curve from the grasp: nearly straight up, F_x = 0."""
    ls = np.arange(0.02, ls_max + 1e-9, 0.01)
    return {"ls_bar": ls, "x_bar": 0.05 * ls, "z_bar": 0.5 * ls, "alpha": 0.3 * ls, "fx_bar": 0 * ls,
            "fn_bar": 0.5 * ls, "kappa_bar_max": 0.1 + 0 * ls}


def _manifold(demand, alpha=None, kappa=None, box=(0.0, 5.0, 0.0, 3.0), lift_ls_max=3.0):
    """A SheetManifold on ``box`` whose whole-sheet demand is ``demand(x, z)`` (F_n = 1, l_s = 1, l = 10)."""
    x0, x1, z0, z1 = box
    xs, zs = np.arange(x0, x1 + 1e-9, H), np.arange(z0, z1 + 1e-9, H)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    fields = {"fx_bar": (LENGTH - 1.0 + 1.0) * demand(X, Z), "fn_bar": np.ones_like(X), "ls_bar": np.ones_like(X),
              "alpha": np.full_like(X, 1.0) if alpha is None else alpha(X, Z),
              "kappa_bar_max": np.full_like(X, 0.5) if kappa is None else kappa(X, Z)}
    ws = Workspace.from_rings([[[x0, z0], [x1, z0], [x1, z1], [x0, z1]]])
    return SheetManifold(GridManifold(xs[0], zs[0], H, H, fields), _lift(lift_ls_max), ws)


def _limits(kappa=np.inf, depth=0.0, clearance=0.0):
    return SheetLimits(length_bar=LENGTH, ls_max_bar=LENGTH - 0.5, kappa_max_bar=kappa, jaw_depth_bar=depth,
                       jaw_clearance_bar=clearance)


def test_the_bottleneck_is_the_smallest_largest_edge_of_any_path():
    rng = np.random.default_rng(3)
    n = 40
    dense = np.triu(rng.random((n, n)) * (rng.random((n, n)) < 0.12), 1) + 1e-6 * np.triu(np.ones((n, n)), 1) * 0
    w = sp.csr_matrix(dense + dense.T)
    for s, t in [(0, 1), (5, 17), (2, 39)]:
        vals = np.unique(dense[dense > 0])
        # brute force: the smallest threshold whose subgraph joins s and t
        best = np.inf
        for v in vals:
            sub = sp.csr_matrix(np.where((dense + dense.T) <= v, dense + dense.T, 0))
            _, lab = connected_components(sub, directed=False)
            if lab[s] == lab[t]:
                best = v
                break
        assert bottleneck_path(w, s, t) == pytest.approx(best, rel=0, abs=0)


def test_the_plan_starts_at_the_flat_grasp_and_lifts_along_the_lift_curve():
    sm = _manifold(lambda x, z: 0.01 + 0.0 * x)
    p = plan_sheet(sm, _limits(), 4.0, (0.5, 2.5), delta_bar=0.05, n_points=120)
    assert (p.x_bar[0], p.z_bar[0], p.alpha[0]) == (0.0, 0.0, 0.0)
    assert p.demand[0] == 0.0
    lift = sm.lift
    k = p.lift_points
    # the points after the grasp lie on the lift curve (interpolated along it) up to the departure
    for xi, zi in zip(p.x_bar[1:k], p.z_bar[1:k]):
        assert np.min(np.hypot(lift["x_bar"] - xi, lift["z_bar"] - zi)) < 0.01
    assert np.all(p.demand[1:k] == 0.0)  # F_x = 0 on the lift curve
    assert p.x_bar[-1] == pytest.approx(4.0, abs=1e-12) and 0.5 <= p.z_bar[-1] <= 2.5
    assert len(p.x_bar) == 120


def _ridge(x, z):
    """Demand 0.02 everywhere, a narrow ridge of 0.3 across the direct way (x in [2.0, 2.1], z < 2.4) and a pass
    of 0.08 over its top; the goal lies behind the ridge."""
    d = np.full(np.shape(x), 0.02)
    band = (x >= 2.0) & (x <= 2.1)
    d = np.where(band & (z < 2.4), 0.3, d)
    return np.where(band & (z >= 2.4), 0.08, d)


def test_the_peak_demand_path_goes_round_a_narrow_ridge_the_sum_of_lambda_path_crosses():
    sm = _manifold(_ridge, lift_ls_max=1.0)  # the lift ends low, at z = 0.5: the ridge stands between it and the goal
    lim = _limits()
    p = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240)
    # the paper's objective on the same manifold (lambda = D) between the same two points
    def f(x, z):
        return {"lambda": _ridge(x, z), "alpha": np.ones_like(np.asarray(x, float)),
                "ls_bar": np.ones_like(np.asarray(x, float))}
    start = np.array([p.x_bar[p.lift_points], p.z_bar[p.lift_points]])
    goal = np.array([p.x_bar[-1], p.z_bar[-1]])
    q = plan(f, sm.workspace, start, goal, delta_bar=0.05, penalty_ls_bar=0.0, n_points=240)
    peak_sum = float(np.max(_ridge(q.x_bar, q.z_bar)))
    assert peak_sum == pytest.approx(0.3)  # the sum of lambda crosses the ridge: 2 cells at 0.3 < the detour
    assert p.grid_bottleneck == pytest.approx(0.08)
    # the points sent read the bilinear table between its nodes, which blends the pass's 0.08 with the ridge's 0.3
    # within a node spacing of the ridge's edge: above the grid's bottleneck, far below the crossing
    assert p.peak_demand < 0.5 * peak_sum
    assert np.max(p.z_bar[p.lift_points:][(p.x_bar[p.lift_points:] >= 2.0) & (p.x_bar[p.lift_points:] <= 2.1)]) \
        >= 2.4 - 1e-9


def test_jaw_and_curvature_limits_hold_at_every_waypoint():
    # the cheapest way runs low, where the grip points down (alpha = 4) and the sheet is sharply bent (kappa 6)
    def demand(x, z):
        return np.where(z < 0.6, 0.001, 0.05)

    def alpha(x, z):
        return np.where(z < 0.6, 4.0, 2.0)

    def kappa(x, z):
        return np.where((z > 0.9) & (z < 1.3), 6.0, 1.0)

    sm = _manifold(demand, alpha, kappa)
    depth, clear, kmax = 0.5, 0.05, 4.0
    free = plan_sheet(sm, _limits(), 4.0, (0.2, 2.5), delta_bar=0.05, n_points=200)
    # without the limits the plan takes the low way, where the jaw would dig into the table
    assert not np.all(jaw_ok(free.z_bar, free.alpha, depth, clear))
    p = plan_sheet(sm, _limits(kmax, depth, clear), 4.0, (0.2, 2.5), delta_bar=0.05, n_points=200)
    assert np.all(jaw_ok(p.z_bar, p.alpha, depth, clear))
    assert np.all(p.jaw_tip_bar >= -1e-12)
    assert np.all(p.kappa_bar_max <= kmax)
    zg = p.z_bar[p.lift_points:]  # the grid part: where z < 0.6, alpha = 4 puts the jaw's tip 0.378 below the grip
    assert np.all((zg >= 0.6) | (zg + depth * np.sin(4.0) >= clear - 1e-12))
    # and the curvature limit bites: a departure from the lift curve inside the bent band (0.9 < z < 1.3) is refused
    bent = (p.z_bar > 0.9 + H) & (p.z_bar < 1.3 - H)
    assert not np.any(bent[p.lift_points:])


def test_plan_objective_sheet_writes_the_plan_and_warns_above_the_margin(tmp_path, capsys):
    """`paperfold plan --objective sheet` on a hand-made manifold whose demand is 0.5 everywhere off the lift curve:
    the plan is written from the grasp, and stderr names the waypoint and the value above mu_s - margin."""
    import json

    from paperfold.cli import main

    sm = _manifold(lambda x, z: 0.5 + 0.0 * x, box=(0.0, 7.0, 0.0, 3.5))
    path = tmp_path / "sheet_manifold.npz"
    sm.save(path)
    assert SheetManifold.load(path).lift["ls_bar"].shape == sm.lift["ls_bar"].shape
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("planning: {sheet: {flip_radius_bar: 0.0}}\n")
    out = tmp_path / "custom_sheet.csv"
    code = main(["plan", "--objective", "sheet", "--lgb", "0.05", "--length", "0.5", "--crease", "0.3",
                 "--sheet-manifold", str(path), "--config", str(cfg), "--out", str(out), "--json"])
    assert code == 0
    err = capsys.readouterr().err
    side = json.loads(out.with_suffix(".json").read_text())
    assert side["objective"] == "sheet" and side["margin"] == 0.02 and side["start"] == [0.0, 0.0]
    assert side["peak_demand"] == pytest.approx(0.5) and f"waypoint {side['peak_index']}" in err
    assert side["limits"]["kappa_bar_limit"] is None  # a paper given by L_gb and length: no thickness
    assert side["goal"][0] == pytest.approx(0.29, abs=1e-9)


def test_the_grid_knows_the_sheet_plan_open_and_closed_loop():
    from paperfold.experiments.grid import get_method

    assert get_method("sheet_open").trajectory == get_method("sheet_closed").trajectory == "{scenario}_sheet.csv"
    assert get_method("sheet_open").open_loop and not get_method("sheet_closed").open_loop


def test_a_plan_the_jaw_refuses_is_an_infeasible_row_of_the_prediction_table(tmp_path):
    """The referee refuses a plan whose jaw goes into the table before anything moves: the row says so and
    measures nothing (it does not stop the table)."""
    from paperfold.experiments.prediction import prediction_row, render_markdown
    from paperfold.trajectory import Trajectory, write_trajectory

    lgb = 0.048
    t = np.linspace(0, 1, 6)
    z_bar = 0.6 + 0.9 * t
    alpha = 0.4 + 0.6 * t
    z_bar[-1], alpha[-1] = 0.1, 4.0  # z = 4.8 mm at alpha 4: a 20 mm jaw's tip 10 mm into the table
    path = tmp_path / "A4_half.csv"
    write_trajectory(path, Trajectory(x_bar=0.2 + 0.6 * t, z_bar=z_bar, alpha=alpha, lgb=lgb,
                                      meta={"scenario": {"paper": "A4", "C_m": 0.297, "lgb_m": lgb,
                                                         "length_m": 0.297}}))

    class Fields:  # the dataset's fields, a constant demand 0.5 everywhere inside W
        class workspace:
            @staticmethod
            def contains(x, z):
                return np.ones_like(x, dtype=bool)

        @staticmethod
        def table(x, z):
            one = np.ones_like(x)
            return {"fx_bar": 0.5 * (1.0 + 6.1875 - 1.0) * one, "fn_bar": one, "ls_bar": one}

    row = prediction_row("A4_half", path, Fields, {"length": 0.297, "width": 0.21}, 0.12, 0.12)
    assert row["status"] == "infeasible" and "waypoint 5" in row["failure"] and not row["completed"]
    assert np.isnan(row["sliding_mm"]) and row["predicted_peak_demand"] == pytest.approx(0.5)
    md = render_markdown([row])
    assert "| infeasible |" in md and "| N/A |" in md


def _library(entries, peaks, kappas=None, ls_from=0.8, lift_ls_max=1.0, limits=None):
    """A hand-made lift-off library: flips from ``l_s = ls_from`` on :func:`_lift` to each entry, the move's demand
    rising linearly to the entry's peak."""
    from dataclasses import asdict

    from paperfold.planning.liftoff import SEGMENTS, LiftoffLibrary

    lift = _lift(lift_ls_max)
    k = int(np.searchsorted(lift["ls_bar"], ls_from))
    up_end = [float(lift["x_bar"][k]), float(lift["z_bar"][k]), float(lift["alpha"][k])]
    n = len(entries)
    ramp = np.arange(1, SEGMENTS + 1) / SEGMENTS
    kap = np.full(n, 0.5) if kappas is None else np.asarray(kappas, float)
    return LiftoffLibrary(
        paper={"name": "X", "length_m": 0.5, "lgb_m": 0.05, "profile": "uniform"},
        limits=asdict(limits or _limits()), ls_from=np.array([float(lift["ls_bar"][k])]),
        start=np.zeros(n, dtype=np.int64), entry=np.asarray(entries, float),
        move_demand=np.asarray(peaks, float)[:, None] * ramp[None, :],
        move_kappa=np.repeat(kap[:, None], SEGMENTS, axis=1), metadata={"up_end": [up_end]})


def test_a_flip_of_the_library_is_a_departure_judged_by_its_solved_peak(tmp_path):
    """The ridge manifold: from the lift curve the best way crosses the pass at 0.08. A flip whose solved peak is
    0.05 and whose entry lies behind the ridge is taken, and the plan sends the library's move with its demand; a
    flip at 0.5, or one bent past the curvature limit, is not taken (the pass is better / it is refused)."""
    from paperfold.planning.liftoff import SEGMENTS, LiftoffLibrary

    sm = _manifold(_ridge, lift_ls_max=1.0)
    lim = _limits(kappa=4.0)
    behind = [3.0, 0.5, 1.0]
    base = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240)
    assert base.departure["kind"] == "lift curve" and base.grid_bottleneck == pytest.approx(0.08)
    # a flip dearer than the pass, and one cheap but bent past the limit: neither is taken
    for lib in (_library([behind], [0.5]), _library([behind], [0.01], kappas=[6.0])):
        p = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240, library=lib)
        assert p.departure["kind"] == "lift curve" and p.grid_bottleneck == pytest.approx(0.08)
    lib = _library([behind, [3.0, 0.6, 1.0]], [0.05, 0.3])
    path = tmp_path / "X_liftoff.npz"
    lib.save(path)
    lib = LiftoffLibrary.load(path)
    p = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240, library=lib)
    assert p.departure["kind"] == "flip" and p.departure["library_entry"] == 0
    assert p.grid_bottleneck == pytest.approx(0.05)  # the flip's own peak, below the pass
    assert p.peak_demand == pytest.approx(0.05)
    m0 = p.departure["move_from_index"]
    sent = np.column_stack([p.x_bar, p.z_bar, p.alpha])[m0:m0 + SEGMENTS]
    np.testing.assert_allclose(sent, lib.move_poses(0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.demand[m0:m0 + SEGMENTS], lib.move_demand[0], rtol=0, atol=0)
    # before the move: the grasp, then up the lift curve to the flip's start
    assert (p.x_bar[0], p.z_bar[0], p.alpha[0]) == (0.0, 0.0, 0.0)
    assert np.all(p.demand[1:m0] == 0.0)
    assert len(p.x_bar) == 240


def test_a_library_for_another_paper_or_other_limits_is_refused():
    from paperfold.planning.search import PlanningError

    lib = _library([[3.0, 0.5, 1.0]], [0.05])
    lib.check({"name": "X", "length_m": 0.5, "lgb_m": 0.05, "profile": "uniform"}, _limits())
    with pytest.raises(PlanningError, match="lgb_m"):
        lib.check({"name": "X", "length_m": 0.5, "lgb_m": 0.06, "profile": "uniform"}, _limits())
    with pytest.raises(PlanningError, match="kappa_max_bar"):
        lib.check({"name": "X", "length_m": 0.5, "lgb_m": 0.05, "profile": "uniform"}, _limits(kappa=4.0))


def test_the_library_solves_each_flip_by_the_whole_sheet_der_and_refuses_a_bent_one():
    """A real (small) library: a 3 L_gb sheet, one start on the lift curve, the entries of a coarse lattice, each
    move solved by the DER of the whole sheet on a table of friction 10: the demand is the table's |F_x| / F_n, so it
    is never negative and never above that friction (where it reaches it the sheet slides: such a flip is never
    taken below mu_s); a flip is admissible exactly where it was solved to its entry within the curvature limit;
    with a limit of 0.5 every flip is refused and its move abandoned where the limit is passed."""
    from paperfold.planning.liftoff import SEGMENTS, STICK_MU, build_liftoff, entry_lattice
    from paperfold.planning.sheet import lift_curve

    lift = lift_curve(ls_max=2.0, ls_step=0.02)
    xs, zs = np.arange(0.0, 3.0 + 1e-9, H), np.arange(0.0, 2.0 + 1e-9, H)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    fields = {"fx_bar": np.zeros_like(X), "fn_bar": np.ones_like(X), "ls_bar": np.ones_like(X),
              "alpha": 1.0 + 0 * X, "kappa_bar_max": np.full_like(X, 0.5)}
    ws = Workspace.from_rings([[[0, 0], [3, 0], [3, 2], [0, 2]]])
    sm = SheetManifold(GridManifold(0.0, 0.0, H, H, fields), lift, ws)
    lim = SheetLimits(length_bar=3.0, ls_max_bar=2.8, kappa_max_bar=20.0, jaw_depth_bar=0.0, jaw_clearance_bar=0.0)
    paper = {"name": "X", "length_m": 0.15, "lgb_m": 0.05, "profile": "uniform"}
    ent = entry_lattice(sm, lim, 0.9, 0.4)
    assert len(ent) == 3 and np.all(np.hypot(ent[:, 0], ent[:, 1]) <= 0.9)  # (0.4, 0.4), (0.4, 0.8), (0.8, 0.4)
    lib = build_liftoff(sm, lim, paper, radius_bar=0.9, ls_from=[1.9], spacing_bar=0.4, demand_cap=2 * STICK_MU)
    assert lib.move_demand.shape == (3, SEGMENTS)
    np.testing.assert_allclose(lib.entry, ent)
    solved = np.isfinite(lib.move_demand).all(axis=1)
    assert solved.any()
    d = lib.move_demand[solved]
    assert np.all(d >= 0) and np.all(d <= STICK_MU * (1 + 1e-6))
    np.testing.assert_array_equal(lib.within, solved & (lib.kappa <= 20.0))
    # the demand cap: a move is abandoned at the first pose past it, the poses before it are the same solves
    cap = 0.5 * float(np.max(lib.move_demand[solved]))
    capped = build_liftoff(sm, lim, paper, radius_bar=0.9, ls_from=[1.9], spacing_bar=0.4, demand_cap=cap)
    for k in np.flatnonzero(solved):
        j = int(np.argmax(lib.move_demand[k] > cap)) if np.any(lib.move_demand[k] > cap) else SEGMENTS
        np.testing.assert_allclose(capped.move_demand[k, :j + 1][:SEGMENTS], lib.move_demand[k, :j + 1][:SEGMENTS])
        assert np.all(np.isinf(capped.move_demand[k, j + 1:]))
    bent = build_liftoff(sm, SheetLimits(3.0, 2.8, 0.5, 0.0, 0.0), paper, radius_bar=0.9, ls_from=[1.9],
                         spacing_bar=0.4)
    assert not bent.within.any() and np.isinf(bent.move_demand[:, -1]).all()


def test_the_sheet_closed_loop_replans_on_the_sheet_objective_and_carries_the_way_up_over():
    """Algorithm 2's replan in sheet_closed: a part on the grid goes round the ridge (its peak the pass's 0.08, not
    the ridge's 0.3 that the direct way crosses), from the shifted start to the part's goal; a part on the way up
    (before the plan's lift points) is the nominal part moved onto the grip, its angle blended onto the grip's."""
    from paperfold.online.mpc import MPCSettings, split_indices
    from paperfold.online.sheet_loop import SheetClosedLoop

    sm = _manifold(_ridge, lift_ls_max=1.0)
    lgb = 0.05
    loop = SheetClosedLoop(sm, _limits(), lgb, lift_points=30, settings=MPCSettings(n_parts=5, delta_m=0.05 * lgb,
                                                                                     window_margin_m=3.0 * lgb))
    n = 101
    nominal = np.column_stack([np.linspace(0.0, 4.0, n) * lgb, np.full(n, 0.6) * lgb, np.linspace(0.0, 1.0, n)])
    loop._nominal, loop._bounds, loop._part = nominal, split_indices(n, 5), 0
    b = loop._bounds
    start = nominal[b[1], :2] / lgb + np.array([-0.01, 0.0])  # the paper slid 0.01 L_gb since
    part, info = loop.replan(start, nominal[b[2], :2] / lgb, b[2] - b[1] + 1, 0.3)
    assert b[1] < 29 and info["status"] == "ok" and "way up" in info["message"]
    np.testing.assert_allclose(part[0, :2], start, atol=1e-12)
    np.testing.assert_allclose(part[-1, :2], nominal[b[2], :2] / lgb, atol=1e-12)
    assert part[0, 2] == pytest.approx(0.3) and part[-1, 2] == pytest.approx(nominal[b[2], 2])
    loop._part = 1  # the next part: from (1.6, 0.6) across the ridge at x = 2.0-2.1 to (2.4, 0.6)
    s2, g2 = nominal[b[2], :2] / lgb, nominal[b[3], :2] / lgb
    part, info = loop.replan(s2, g2, b[3] - b[2] + 1, 1.0)
    assert info["status"] == "ok" and "sheet replan" in info["message"], info
    np.testing.assert_allclose(part[0, :2], s2, atol=1e-12)
    np.testing.assert_allclose(part[-1, :2], g2, atol=1e-12)
    d = _ridge(part[:, 0], part[:, 1])
    assert np.max(d) <= 0.08 + 1e-12  # over the pass, not through the ridge
    assert np.max(part[:, 1]) >= 2.4


def test_each_cells_reach_is_the_bottleneck_from_the_grasp():
    """``sheet_cells``' reach against the two-stage answer of :func:`bottleneck_path` on the ridge manifold, cell by
    cell: 0.02 before the ridge, 0.08 (over the pass) behind it, the ridge's own cells 0.3 or 0.08."""
    from paperfold.planning.sheet import _GUARD, _cell_graph, sheet_cells

    sm = _manifold(_ridge, lift_ls_max=1.0)
    c = sheet_cells(sm, _limits(), 0.05)
    x, z = c.x, c.z
    i_before, i_behind = int(np.searchsorted(x, 1.0)), int(np.searchsorted(x, 3.0))
    j = int(np.searchsorted(z, 0.6))
    assert c.reach[i_before, j] == pytest.approx(0.02) and c.reach[i_behind, j] == pytest.approx(0.08)
    # brute force on a few cells: the bottleneck between a lift-curve cell and the cell, both as graph nodes
    u, v, node = _cell_graph(c.valid)
    Dn = c.D[c.valid]
    w = sp.coo_matrix((np.maximum(np.maximum(Dn[u], Dn[v]), _GUARD), (u, v)), shape=(len(Dn),) * 2).tocsr()
    w = w.maximum(w.T).tocsr()
    s = node[int(np.floor(sm.lift["x_bar"][60] / 0.05)), int(np.floor(sm.lift["z_bar"][60] / 0.05))]
    for i, jj in [(i_before, j), (i_behind, j), (int(np.searchsorted(x, 2.05)), 5)]:
        assert c.reach[i, jj] == pytest.approx(max(bottleneck_path(w, s, node[i, jj]), 0.02), rel=1e-12)


def _standup_library(entry, poses, demand, kappa=0.5, ls_from=0.8, lift_ls_max=1.0):
    """A hand-made library with no flips and one stand-up from ``l_s = ls_from`` on :func:`_lift` through ``poses``
    to ``entry``, each pose with its demand."""
    lib = _library(np.zeros((0, 3)), [], ls_from=ls_from, lift_ls_max=lift_ls_max)
    lift = _lift(lift_ls_max)
    k = int(np.searchsorted(lift["ls_bar"], ls_from))
    poses = np.asarray(poses, float)[None]
    lib.standup = {"ls_from": float(lift["ls_bar"][k]), "stand": (2.0, 1.5),
                   "up_end": [float(lift["x_bar"][k]), float(lift["z_bar"][k]), float(lift["alpha"][k])],
                   "entry": np.asarray(entry, float)[None], "poses": poses,
                   "demand": np.asarray(demand, float)[None], "kappa": np.full(poses.shape[:2], float(kappa))}
    return lib


def test_a_stand_up_of_the_library_is_a_departure_judged_by_its_solved_peak(tmp_path):
    """The ridge manifold, whose best way from the lift curve crosses the pass at 0.08: a stand-up (up high, over the
    ridge, down behind it) whose solved peak is 0.03 is taken, and the plan sends its poses with the DER's demand;
    the same stand-up bent past the curvature limit, or with the jaw below the table on one pose, is refused."""
    from paperfold.planning.liftoff import LiftoffLibrary

    sm = _manifold(_ridge, lift_ls_max=1.0)
    lim = _limits(kappa=4.0, depth=0.1)
    entry = [3.0, 0.6, 1.0]
    t = np.linspace(0.0, 1.0, 30)[1:, None]
    poses = np.hstack([0.4 + 2.6 * t, 0.5 + 2.5 * np.sin(np.pi * t) + 0.1 * t, 0.3 + 0.7 * t])  # over the ridge
    poses[-1] = entry
    dem = 0.03 * np.sin(np.pi * t[:, 0]) + 0.001
    for lib in (_standup_library(entry, poses, dem, kappa=6.0),
                _standup_library(entry, np.where(np.arange(29)[:, None] == 10, [1.5, 0.05, 4.0], poses), dem)):
        p = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240, library=lib)
        assert not lib.standup_admissible(lim).any()
        assert p.departure["kind"] == "lift curve" and p.grid_bottleneck == pytest.approx(0.08)
    lib = _standup_library(entry, poses, dem)
    path = tmp_path / "X_liftoff.npz"
    lib.save(path)
    lib = LiftoffLibrary.load(path)
    np.testing.assert_array_equal(lib.standup["poses"], poses[None])
    p = plan_sheet(sm, lim, 4.0, (0.5, 0.8), delta_bar=0.05, n_points=240, library=lib)
    assert p.departure["kind"] == "stand-up" and p.departure["standup_entry"] == 0
    assert p.grid_bottleneck == pytest.approx(float(np.max(dem)))  # the stand-up's own peak, below the pass
    assert p.peak_demand == pytest.approx(float(np.max(dem)))
    m0 = p.departure["move_from_index"]
    sent = np.column_stack([p.x_bar, p.z_bar, p.alpha])[m0:m0 + len(poses)]
    np.testing.assert_allclose(sent, poses, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.demand[m0:m0 + len(poses)], dem, rtol=0, atol=0)
    assert (p.x_bar[0], p.z_bar[0], p.alpha[0]) == (0.0, 0.0, 0.0) and np.all(p.demand[1:m0] == 0.0)
    assert len(p.x_bar) == 240


@pytest.mark.slow
def test_the_cardboard_stand_up_keeps_the_horizontal_force_zero_and_does_not_slide_on_the_robot():
    """The cardboard (0.2794 m, L_gb 0.132 m: 2.12 L_gb long), stood up on its far edge and rolled over to a state
    above the half fold's crease line, solved by :func:`build_standups` on the table of friction 10: its peak demand
    stays far below the experiments' mu_s = 0.12 (the flips and the lift curve need D >= 1.3 there). The referee: the
    same poses executed by the simulated robot at mu_s = mu_k = 0.12 (from the grasp up the lift curve, then the
    stand-up), where the sheet must stay on the table and not slide (0.1 mm)."""
    from paperfold.planning.liftoff import build_standups, flip_up_poses
    from paperfold.planning.sheet import lift_curve
    from paperfold.referee.planar.execute import execute

    lift = lift_curve(ls_max=2.0, ls_step=0.01)
    xs, zs = np.arange(0.0, 3.0 + 1e-9, 0.1), np.arange(0.0, 2.0 + 1e-9, 0.1)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    sm = SheetManifold(GridManifold(0.0, 0.0, 0.1, 0.1, {k: np.zeros_like(X) for k in
                                                          ("fx_bar", "fn_bar", "ls_bar", "alpha", "kappa_bar_max")}),
                       lift, Workspace.from_rings([[[0, 0], [3, 0], [3, 2], [0, 2]]]))
    length, lgb = 0.2794, 0.132
    lim = SheetLimits(length_bar=length / lgb, ls_max_bar=(length - 0.01) / lgb, kappa_max_bar=4.4,
                      jaw_depth_bar=0.02 / lgb, jaw_clearance_bar=0.002 / lgb)
    entry = [2.0, 0.8, 3.2476]  # the dataset's state there, D = 0.004 (benchmarks/cardboard_liftoff.py)
    su = build_standups(sm, lim, {"name": "CB", "length_m": length, "lgb_m": lgb, "profile": "uniform"},
                        ls_from=1.9, stand=(0.9 * lim.length_bar, 1.55), entries=[entry])
    assert su["failed"] is None
    peak = float(np.max(su["demand"]))
    assert np.all(np.isfinite(su["demand"])) and peak < 0.1
    assert float(np.max(su["kappa"])) <= 4.4
    np.testing.assert_allclose(su["poses"][0, -1], entry, atol=1e-12)
    up = flip_up_poses(lift, 1.9)
    poses = np.vstack([[0.0, 0.0, 0.0], up, su["poses"][0]])
    poses[:, :2] *= lgb
    ex = execute(poses, length, length, 0.2159, lgb, mu_s=0.12, mu_k=0.12)
    assert ex.status == "completed" and ex.snap_events == 0
    assert abs(ex.summary()["sliding_m"]) < 1e-4
