"""The simulated sheet on the table: Coulomb friction limits, frictionless lift, exact stick, work balance."""

import numpy as np
import pytest

from paperfold.referee.core import fold_length, spin_error
from paperfold.rod._contact_kernels import block_slip
from paperfold.rod.contact import Friction, TableContact, TableState
from paperfold.rod.model import RodModel, pin
from paperfold.rod.sheet import SheetSpec
from paperfold.rod.sheet_simulator import SheetSimulator


def _pull(mu_s, mu_k, n_steps=140):
    """A flat strip (3 L_gb, paper-like axial stiffness) pulled along the table at its end node."""
    length, n, ks = 3.0, 100, 5.5e6
    rod = RodModel.uniform(length, n, ks=ks, kb=2.0, weight_per_length=1.0)
    tc = TableContact(rod, Friction(mu_s, mu_k), gripped=(n,))
    st = tc.step(TableState.resting(rod.straight(start=(length, 0), direction=(-1, 0))), pin(n, (0, 0))).state
    weight_on_table = st.normal.sum()
    du = mu_s * weight_on_table * length / (2 * ks) / 50  # 50 steps to stretch the strip to mu_s W
    out = []
    # fine steps through the break-loose, then slide on by 20 weakening lengths
    pulls = np.concatenate([du * np.arange(1, n_steps + 1), n_steps * du + 2e-5 * np.arange(1, 11)])
    for u in pulls:
        res = tc.step(st, pin(n, (-u, 0)))
        assert res.success, res.message
        st = res.state
        out.append((-res.equilibrium.reaction_at(n)[0] / weight_on_table, st.q[0, 0] - length))
    return np.array(out)


def test_strip_holds_until_mu_s_weight_then_slides_at_mu_k():
    f, far = _pull(0.3, 0.2).T
    unmoved = far == 0.0  # exact stick: the far end has not moved at all
    assert unmoved[:10].all() and not unmoved[-1]
    assert f[unmoved].max() == pytest.approx(0.3, rel=0.01)
    assert f[unmoved].max() <= 0.3 * (1 + 1e-6)
    assert f[-1] == pytest.approx(0.2, rel=0.01)  # slid far beyond the weakening length


def test_block_slip_slips_a_run_that_cannot_hold_as_a_whole():
    stick = np.array([0, 1, 1, 1, 1, 0, 1, 1, 0], bool)
    cap = np.full(9, 1.0)
    # run 1..4 needs a net -4.2 > its capacity 4: all of it slips, along +x; run 6..7 (net 1.5 < 2) keeps the
    # per-node rule: only node 7, which asks for more than its own capacity, slips
    fx = np.array([0.0, -0.3, -0.3, -0.1, -3.5, 0.0, 0.0, 1.5, 0.0])
    viol = stick & (np.abs(fx) > cap)
    out, direction = block_slip(stick, viol, fx, cap, 1e-12)
    assert out.tolist() == [False, True, True, True, True, False, False, True, False]
    assert direction[1:5].tolist() == [1.0] * 4 and direction[7] == -1.0


def test_block_slip_changes_no_answer_and_saves_passes():
    """A stick run that cannot hold as a whole slips as a whole (_contact_kernels.block_slip): the sliding path of the
    work balance takes fewer active-set passes, with the same answer."""
    out = {}
    for block in (True, False):
        sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.12, 0.12))
        sim.contact.block_slip = block
        for g in [(0.2, 1.0, 0.6), (0.6, 2.0, 1.2), (1.5, 2.4, 1.8), (2.5, 2.0, 2.3)]:
            sim.move_to(*g)
        out[block] = (sim.state.q, sum(r.passes for r in sim.records), sim.sliding)
    np.testing.assert_allclose(out[True][0], out[False][0], rtol=0, atol=1e-9)
    assert out[True][2] > 0.3  # it slides (by 2.5 cm)
    assert out[True][1] < 0.95 * out[False][1]


def test_frictionless_lift_has_no_horizontal_table_force_and_no_gripper_pull():
    sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.0, 0.0))
    sim.move_to(0.3, 1.5, 0.9)
    rec = sim.records[-1]
    assert abs(rec.table_force[0]) < 1e-9
    assert abs(rec.force[0]) < 1e-7  # the gripper needs no horizontal force: F_x = 0 lift
    assert sim.sliding < -0.05  # the sheet was pulled towards the gripper instead


def test_the_push_at_mu_1_slides_because_no_slip_would_need_more_friction():
    """The grip moved in a straight line to (0.3, 0.3, alpha = 0.3) on a table with mu = 1 slides the whole sheet
    (0.26 L_gb). The no-slip decision (paperfold.referee.planar.noslip) says it must: before each of 15 parts of the push,
    from the simulator's state, holding the lying sheet where it lies needs a friction ratio above mu (1.9-5.3,
    or no no-slip state at all in the first 0.1 L_gb) -- the lifted region of a sheet that slid with the grip
    stays short, and a short lifted region takes up little of a push."""
    from paperfold.referee.planar.noslip import no_slip_demand

    spec = SheetSpec(0.297, 0.048)
    sim = SheetSimulator(spec, Friction(1.0, 1.0))
    for s in np.linspace(0, 0.3, 16)[1:]:
        need = min(no_slip_demand(spec, [(s, s, s)], start=sim).demand)
        before = sim.sliding
        sim.move_to(s, s, s)
        assert sim.sliding - before > 0.01  # it slides in every part ...
        assert need > 1.0  # ... where holding the lying sheet would need more than the table's friction
    assert sim.sliding == pytest.approx(0.26, abs=0.01)


def test_work_balance_over_a_sliding_path():
    sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.12, 0.12))
    path = [(0.2, 1.0, 0.6), (0.6, 2.0, 1.2), (1.5, 2.4, 1.8), (2.5, 2.0, 2.3)]
    for g in path:
        sim.move_to(*g)
    rec, first = sim.records[-1], sim.records[0]
    assert rec.dissipation > 0.05 * rec.work  # the path slides: dissipation is not negligible
    balance = rec.work - (rec.energy - first.energy) - rec.dissipation
    assert abs(balance) < 0.01 * abs(rec.work)


def test_a_branch_moves_on_as_a_deep_copy_does_and_leaves_its_parent_as_it_was():
    import copy

    sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.12, 0.12))
    sim.move_to(0.2, 1.0, 0.6)
    n, q, grip = len(sim.records), sim.sheet_q.copy(), sim.grip
    ways = [(0.6, 2.0, 1.2), (0.1, 1.5, 0.9)]
    copies = [copy.deepcopy(sim) for _ in ways]
    branches = [sim.branch() for _ in ways]
    for a, b, g in zip(copies, branches, ways):  # the branches moved in turn, each on the shared table contact
        a.move_to(*g)
        b.move_to(*g)
    for a, b in zip(copies, branches):
        assert len(b.records) == len(a.records) > n + 1 and b.grip == a.grip
        assert np.array_equal(b.sheet_q, a.sheet_q) and np.array_equal(b.state.contact, a.state.contact)
        assert [(r.force, r.energy, r.work, r.dissipation, r.table_force) for r in b.records] == \
            [(r.force, r.energy, r.work, r.dissipation, r.table_force) for r in a.records]
    assert not np.array_equal(branches[0].sheet_q, branches[1].sheet_q)
    assert len(sim.records) == n and sim.grip == grip and np.array_equal(sim.sheet_q, q)
    sim.move_to(*ways[0])  # the parent moves on as its branch did
    assert np.array_equal(sim.sheet_q, branches[0].sheet_q) and len(sim.records) == len(branches[0].records)


def test_no_fold_where_the_sheet_left_the_table_and_a_fold_otherwise():
    from types import SimpleNamespace

    from paperfold.referee.planar.execute import half_fold

    on, off = SimpleNamespace(lost=False, grip=(0.2 / 0.05, 0, 3.1)), SimpleNamespace(lost=True, grip=(0, 0, 0))
    assert half_fold(on, 0.297, 0.02, 0.297, 0.05, 2e-3)[0] == pytest.approx(0.1385)
    assert half_fold(on, 0.2, -0.05, 0.297, 0.05, 2e-3)[0] == pytest.approx(0.125)  # pushed back, still a fold
    # a perfect half fold (the edge put down exactly on the far edge, or 0.1 mm beyond it) is a fold
    assert half_fold(on, 0.297 + 0.006 + 1e-4, 0.006, 0.297, 0.05, 2e-3)[0] == pytest.approx(0.14855)
    assert np.isnan(half_fold(off, 0.297, 0.02, 0.297, 0.05, 2e-3)[0])


def test_fold_length_and_spin_error():
    assert fold_length(0.297, 0.0) == pytest.approx(0.1485)
    assert fold_length(0.297, 0.02) == pytest.approx(0.1385)
    assert spin_error(0.15, 0.15, 0.21) == 0.0
    assert spin_error(0.151, 0.149, 0.21) == pytest.approx(np.degrees(np.arctan(0.002 / 0.21)))


def _short_trajectory(path, lgb=0.048):
    from paperfold.trajectory import Trajectory, write_trajectory

    t = np.linspace(0, 1, 20)
    traj = Trajectory(x_bar=0.2 + 0.6 * t, z_bar=0.6 + 0.9 * t, alpha=0.4 + 0.6 * t, lgb=lgb,
                      meta={"scenario": {"paper": "A4", "C_m": 0.297, "lgb_m": lgb, "length_m": 0.297}})
    write_trajectory(path, traj)
    return path


def test_execute_cli_json_and_refusals(tmp_path, capsys):
    import json

    from paperfold.cli import main

    good = _short_trajectory(tmp_path / "short.csv")
    assert main(["execute", "--trajectory", str(good), "--paper", "A4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("fold_length_m", "sliding_m", "snap_events", "cpu_seconds"):
        assert key in out
    assert out["completed"] and out["snap_events"] == 0 and out["status"] == "completed"
    # the fold length is (x_e - d) / 2 with the edge put down at C: the formula, on the simulator's own sliding
    assert out["fold_length_m"] == pytest.approx(0.5 * (0.297 - out["sliding_m"]), abs=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["execute", "--trajectory", str(bad), "--paper", "A4"]) == 2
    assert main(["execute", "--trajectory", str(good), "--paper", "NOPE"]) == 2
    assert main(["execute", "--trajectory", str(good), "--paper", "A4", "--mu-s", "0.1", "--mu-k", "0.2"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    assert "error" in capsys.readouterr().err


def test_no_slip_limit_equals_the_dataset_equilibrium():
    """Very large friction: the suspended region along a path equals simulate-point's (issue 11's limit).

    At each grip position the sheet is clamped with the no-moment angle of the dataset's equilibrium; the
    flat part must not move, l_s must agree within 0.5 %, lambda within 0.01, and the gripper moment must be
    near zero, while the same grip turned by 0.2 rad needs a clearly larger moment (the check can fail).
    """
    from paperfold.manifold.sampling import simulate_point

    points = [(0.3, 0.8), (0.9, 1.0), (1.8, 0.9), (2.8, 0.9)]
    lgb = 0.048
    sim = SheetSimulator(SheetSpec(0.297, lgb), Friction(100.0, 100.0))
    for x, z in points:
        sp = simulate_point(x, z)
        alpha = float(sp.alpha)
        sim.move_to(x, z, alpha)
        rec = sim.records[-1]
        assert sim.sliding == 0.0
        # the flat part is where it was laid down (a node that lifted and landed again, up to 1e-4 L_gb)
        moved = np.abs(sim.state.q[:, 0] - sim.spec.flat()[:, 0])[sim.state.contact]
        assert moved.max() < 1e-4
        ls = rec.liftoff
        ft = abs(rec.table_force[0])
        fn = rec.table_force[1] - (sim.spec.length_bar - ls)  # normal force beyond the flat part's weight
        assert ls == pytest.approx(sp.ls, rel=5e-3)
        assert ft / fn == pytest.approx(sp.lam, abs=0.01)
        scale = np.hypot(*rec.force) * ls
        assert abs(rec.moment) < 0.01 * scale
        turned = SheetSimulator(SheetSpec(0.297, lgb), Friction(100.0, 100.0))
        turned.state, turned._grip = sim.state, np.array(sim.grip)
        turned.move_to(x, z, alpha + 0.2)
        assert abs(turned.records[-1].moment) > 0.05 * scale


_SLIDING_PATH = [(0.2, 1.0, 0.6), (0.6, 2.0, 1.2), (1.5, 2.4, 1.8), (2.5, 2.0, 2.3), (3.5, 1.2, 2.9), (4.0, 0.6, 3.1)]


def _slide_mm(spec, **settings):
    sim = SheetSimulator(spec, Friction(0.12, 0.12), **settings)
    for g in _SLIDING_PATH:
        sim.move_to(*g)
    return sim.sliding * spec.lgb_m * 1e3


def test_sliding_does_not_depend_on_the_load_steps():
    """Rate independence: halving the load steps moves the far edge's final sliding by < 0.2 mm (issue 11)."""
    spec = SheetSpec(0.297, 0.048)
    coarse = _slide_mm(spec)
    fine = _slide_mm(spec, max_step=0.025, max_turn=np.deg2rad(1.5))
    assert coarse > 30.0  # the path really slides (about 60 mm)
    assert abs(fine - coarse) < 0.2


@pytest.mark.slow
def test_sliding_converges_with_the_edges():
    """Halving the edges changes a 60 mm slide by less than 0.2 mm (issue 11; measured 0.03 mm with the ghost-edge
    clamp of sheet.py; clamping the last edge instead converged to first order: 0.6 mm)."""
    coarse = _slide_mm(SheetSpec(0.297, 0.048))
    fine = _slide_mm(SheetSpec(0.297, 0.048, min_edges=200, max_edge_m=0.001))
    assert coarse > 30.0
    assert abs(fine - coarse) < 0.2


def test_a_viscous_step_from_an_equilibrium_stays_there():
    """The viscous step of a snap (c / 2 |q - q_prev|^2 added) has the equilibrium it starts from as its answer:
    the viscous force vanishes there, so the term cannot move a sheet that is in equilibrium."""
    sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.12, 0.12))
    sim.move_to(0.3, 0.8, 1.0)
    for c in (1e-3, 1.0, 1e3):
        res = sim.contact.step(sim.state, sim._constraints(np.array(sim.grip)), viscosity=c)
        assert res.success
        assert np.max(np.abs(res.state.q - sim.state.q)) < 1e-9
    with pytest.raises(ValueError, match="viscosity"):
        sim.contact.step(sim.state, sim._constraints(np.array(sim.grip)), viscosity=-1.0)


@pytest.mark.slow
def test_cardboard_snaps_open_and_the_energy_it_releases_closes_the_work_balance():
    """A cardboard sheet (L_gb 13.2 cm) folded over with the grip turned beyond pi: near alpha = 3.48 its loop's
    equilibrium vanishes, the sheet snaps open into a cantilever on the gripper and leaves the table. The
    simulator must say so: one snap event that jumps by more than an L_gb, then SheetLost. The snap releases
    energy (its step's work minus energy gained minus friction is positive: what a real snap turns into motion);
    the snap's own balance is that definition, so the 1 % check below tests every other step of the path."""
    from paperfold.rod.sheet_simulator import ExecutionError, SheetLost

    sim = SheetSimulator(SheetSpec(0.2794, 0.132), Friction(0.12, 0.12))
    path = [(0.3, 0.6, 1.3), (0.9, 0.55, 2.8), (1.2, 0.5, 3.15), (1.5, 0.6, 3.2), (1.7, 0.55, 3.5), (1.8, 0.5, 3.8)]
    with pytest.raises(SheetLost, match="snap-through"):
        for g in path:
            sim.move_to(*g)
    assert issubclass(SheetLost, ExecutionError) and sim.lost
    assert len(sim.snaps) == 1
    snap = sim.snaps[0]
    assert snap.jump > 1.0 and 3.3 < snap.grip[2] < 3.7 and snap.energy_released > 0
    rec, first = sim.records[-1], sim.records[0]
    balance = rec.work - (rec.energy - first.energy) - rec.dissipation - snap.energy_released
    assert abs(balance) < 0.01 * abs(rec.work)
    assert rec.table_force[1] == 0.0 and rec.force[1] == pytest.approx(sim.model.total_weight, rel=1e-6)


# -- the gripper on the two halves (SheetRobot) ---------------------------------------------------------------

COARSE = {"min_edges": 40, "max_edge_m": 0.01}


@pytest.fixture()
def moves(monkeypatch):
    """``SheetSimulator.move_to`` recorded per half (by its mu_s), not simulated; ``fail[mu_s] = k`` makes that
    half's call ``k`` (from 1) raise ExecutionError."""
    from paperfold.rod.sheet_simulator import ExecutionError

    log = {"calls": {}, "fail": {}}

    def move_to(sim, x_bar, z_bar, alpha):
        calls = log["calls"].setdefault(sim.friction.mu_s, [])
        if log["fail"].get(sim.friction.mu_s) == len(calls) + 1:
            raise ExecutionError("no equilibrium (test)")
        calls.append((x_bar, z_bar, alpha))

    monkeypatch.setattr(SheetSimulator, "move_to", move_to)
    return log


def test_the_perturbation_reaches_the_gripper_per_nominal_waypoint():
    from paperfold.referee.core import Perturbation
    from paperfold.referee.planar.execute import SheetRobot

    jm = np.column_stack([np.arange(7) * 1e-3, -np.arange(7) * 1e-3])
    jr = np.arange(7) * 1e-2
    robot = SheetRobot(0.297, 0.21, 0.048, perturbation=Perturbation(lgb_scale=1.1, jitter_m=jm, jitter_rad=jr),
                       resolution=COARSE)
    assert robot.lgb_true_m == pytest.approx(0.048 * 1.1) and len(robot.sims) == 1  # one friction: one run
    poses = np.column_stack([np.full(3, 0.05), np.full(3, 0.0015), np.zeros(3)])
    got = robot.actual_poses(poses, index=5)  # waypoints 5, 6 and (beyond the draw) 6 again
    assert np.allclose(got[:, 0], 0.05 + jm[[5, 6, 6], 0]) and np.allclose(got[:, 2], jr[[5, 6, 6]])
    assert np.array_equal(got[:, 1], np.maximum(0.0015 + jm[[5, 6, 6], 1], 0.0)) and got[:, 1].min() == 0.0


def test_a_half_that_fails_stops_alone_in_execute_and_stops_the_gripper_on_a_robot(moves):
    from paperfold.referee.core import Perturbation
    from paperfold.referee.planar.execute import SheetRobot

    pert = Perturbation(mu_s=(0.10, 0.14), mu_k=(0.10, 0.14))
    poses = np.column_stack([np.linspace(0.01, 0.05, 5), np.linspace(0.01, 0.05, 5), np.linspace(0.1, 0.5, 5)])
    moves["fail"] = {0.14: 3}  # the right half cannot reach waypoint 2
    free = SheetRobot(0.297, 0.21, 0.048, perturbation=pert, resolution=COARSE)
    assert free.move(poses) == "no equilibrium (test)"
    assert (len(moves["calls"][0.10]), len(moves["calls"][0.14])) == (5, 2) and free.reached == [5, 2]
    ex = free.result(0.297, poses)
    assert ex.left.failure is None and ex.right.failure == "no equilibrium (test)" and not ex.completed
    assert ex.summary()["completed_waypoints"] == 2 and ex.waypoints == 5
    # the failed half's edge goes down at C; the other's at its grip plus the goal offset (C - the last x)
    assert ex.right.fold_length_m == 0.5 * (0.297 - ex.right.sliding_m)
    assert ex.left.fold_length_m == pytest.approx(0.5 * (free.sims[0].grip[0] * 0.048 + 0.297 - 0.05))

    moves["calls"].clear()
    robot = SheetRobot(0.297, 0.21, 0.048, perturbation=pert, resolution=COARSE, halt_on_failure=True)
    assert robot.move(poses) == "no equilibrium (test)"
    assert (len(moves["calls"][0.10]), len(moves["calls"][0.14])) == (3, 2) and robot.reached == [3, 2]
    assert robot.move(poses, 3) == "no equilibrium (test)" and len(moves["calls"][0.10]) == 3  # nothing moves
    stopped = robot.result(0.297, poses, stopped=True)
    assert stopped.left.fold_length_m == 0.5 * (0.297 - stopped.left.sliding_m)  # both edges go down at C
    never = SheetRobot(0.297, 0.21, 0.048, perturbation=pert, resolution=COARSE).result(0.297, poses, stopped=True)
    assert np.isnan(never.fold_length_m) and never.sliding_m == 0.0  # never moved: no fold


def test_a_records_liftoff_is_the_fit_of_its_own_equilibrium():
    """A step's record fits its lift-off point when it is read: the fit of the equilibrium accepted at that step
    (:func:`~paperfold.rod.sheet_simulator.liftoff_length` of that state, bit for bit: one function on the same
    nodes), however many steps later it is read; the simulator's work balance reads the recorded energy."""
    from paperfold.rod.sheet_simulator import liftoff_length

    sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.6, 0.5))
    fitted = []
    for g in [(0.3, 0.8, 0.6), (0.9, 1.0, 1.0), (1.8, 0.9, 1.6)]:
        sim.move_to(*g)
        st = sim.state
        fitted.append((len(sim.records) - 1, liftoff_length(st.q[:-1], st.contact[:-1], sim.model.dl,
                                                            *sim._liftoff_args)))
        assert sim.records[-1].energy == float(sim.model.energy(st.q))
    assert len({v for _, v in fitted}) == 3  # three different shapes: the fits differ
    for i, expected in fitted:
        assert sim.records[i].liftoff == expected
