"""The rod on itself (paperfold.rod.selfcontact): a top layer sliding on a bottom layer at mu_pp times its weight,
a strip pressed onto another in the air without passing through it, the work balance with the layers' friction,
and nothing changed where no layers touch."""

import numpy as np
import pytest
from scipy.optimize import brentq

from paperfold.rod.contact import Friction, TableContact, TableState
from paperfold.rod.model import RodModel, fix, pin
from paperfold.rod.selfcontact import SelfContact, crossings, layer_gaps

DL, KS = 0.05, 5.5e6


def _stacked(mu_pp):
    """Two strips on a frictionless table, one on the other: a bottom strip of 40 edges (nodes 0..40, x = 2 .. 0)
    and a top strip of 30 edges lying on it (nodes 42..72, x = 0.05 .. 1.55), joined by a weightless tent of two
    edges on free hinges (node 41), which carries no force while it is slack. The bottom strip is held in place
    (every node: a rigid bottom layer), the top strip pinned at its far end (node 72): the top layer's whole
    weight, 1.45, rests on the bottom layer."""
    m, nt = 40, 30
    n = m + 1 + nt
    kb = np.full(n - 1, 2.0)
    kb[[m - 1, m, m + 1]] = 1e-9  # free hinges at both ends of the tent
    w = np.full(n + 1, DL)
    w[0] *= 0.5
    w[n] *= 0.5
    w[m + 1] = 0.0
    rod = RodModel(n_edges=n, dl=DL, ks=KS, kb=kb, node_weights=w)
    q = np.zeros((n + 1, 2))
    q[:m + 1, 0] = (m - np.arange(m + 1)) * DL
    q[m + 1] = (0.5 * DL, np.sqrt(0.75) * DL)
    q[m + 2:, 0] = DL * np.arange(1, n - m)
    tc = TableContact(rod, Friction(0.0, 0.0), gripped=tuple(range(m + 1)) + (n,))
    tc.self_contact = SelfContact(mu_pp, last=n - 1)
    hold = fix(np.arange(m + 1), q[:m + 1])
    first = tc.step(TableState.resting(q), hold + pin(n, q[n]))
    assert first.success, first.message
    return tc, first.state, hold, n, float(w[m + 2:n].sum())


@pytest.mark.parametrize("mu_pp", [0.3, 0.15])
def test_the_top_layer_holds_below_mu_pp_times_its_weight_and_slides_at_it(mu_pp):
    tc, st, hold, n, w_top = _stacked(mu_pp)
    p = st.pairs
    assert len(p) == 29 and p.stick.all()
    assert p.normal.sum() == pytest.approx(w_top, rel=1e-4)  # the top layer rests on the bottom one
    assert np.all(layer_gaps(st.q, p) >= -1e-10)
    x0, top0, tent0, bottom0 = st.q[n, 0], st.q[60, 0], st.q[42, 0], st.q[:41, 0].copy()
    pulls, held, slid, near_tent = [], [], [], []
    # the stretch that carries mu_pp W_top over the top layer is ~ mu_pp W_top L / (2 k_s) = 6e-8 at mu_pp = 0.3
    for u in np.concatenate([np.linspace(0, 1e-7, 11)[1:], 1e-3 * np.arange(1, 6), [0.015, 0.026]]):
        res = tc.step(st, hold + pin(n, (x0 + u, 0.0)))
        assert res.success, res.message
        st = res.state
        f = abs(res.equilibrium.reaction_at(n)[0]) / (mu_pp * w_top)  # the pull in units of mu_pp W_top
        p = st.pairs
        pulls.append((u, f, int(p.stick.sum())))
        for i, a in zip(p.slave[p.stick], p.anchor[p.stick]):  # exact stick: on the material point it holds
            j = int(np.floor(a))
            point = (1 - (a - j)) * st.q[j] + (a - j) * st.q[j + 1]
            held.append(float(np.hypot(*(st.q[i] - point))))
        slid.append((u, float(st.q[60, 0] - top0), float(np.max(np.abs(st.q[:41, 0] - bottom0)))))
        near_tent.append(float(st.q[42, 0] - tent0))
    u, f, stuck = np.array(pulls).T
    assert max(held, default=0.0) < 1e-12
    # holding: the pull stays below mu_pp W_top while the pairs near the tent stick, and the top layer's end
    # there has not moved at all ...
    holding = stuck > 0
    assert holding[:2].all() and np.all(f[holding] < 1.0)
    assert np.all(np.abs(np.array(near_tent)[holding]) < 1e-15)
    # ... sliding: every pair slips and the pull is mu_pp W_top (the tent carries nothing while slack)
    sliding = u >= 1e-3
    assert np.all(stuck[sliding] == 0)
    np.testing.assert_allclose(f[sliding], 1.0, rtol=1e-4)
    # the top layer slid with the pull
    u_last, top_moved, _ = slid[-1]
    assert top_moved == pytest.approx(u_last, rel=1e-3)


def test_the_work_balance_closes_with_the_layers_friction():
    tc, st, hold, n, w_top = _stacked(0.3)
    x0 = st.q[n, 0]
    e0 = tc.model.energy(st.q)
    work = dissipation = 0.0
    r_old, u_old = tc.step(st, hold + pin(n, (x0, 0.0))).equilibrium.reaction_at(n), 0.0
    for u in np.concatenate([np.linspace(0, 2e-7, 6)[1:], 2e-7 + 2e-3 * np.arange(1, 11)]):
        res = tc.step(st, hold + pin(n, (x0 + u, 0.0)))
        assert res.success, res.message
        r = res.equilibrium.reaction_at(n)
        work += 0.5 * (r_old[0] + r[0]) * (u - u_old)
        dissipation += res.dissipation
        st, r_old, u_old = res.state, r, u
    delta_e = tc.model.energy(st.q) - e0
    assert dissipation > 0.9 * work  # nearly all the work is the layers' friction
    assert abs(work - delta_e - dissipation) < 0.01 * abs(work)


def _arc(p0, p1, n):
    """``n`` edges of length DL on the circular arc from ``p0`` to ``p1`` that sags below its chord."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    c, length = np.hypot(*(p1 - p0)), n * DL
    th = brentq(lambda t: 2 * np.sin(t / 2) / t * length - c, 1e-9, 2 * np.pi - 1e-9)
    r = length / th
    u = (p1 - p0) / c
    nrm = np.array([-u[1], u[0]])
    nrm = -nrm if nrm[1] > 0 else nrm
    centre = 0.5 * (p0 + p1) - nrm * r * np.cos(th / 2)
    a0, a1 = (np.arctan2(*(p - centre)[::-1]) for p in (p0, p1))
    a = a0 + ((a1 - a0 + np.pi) % (2 * np.pi) - np.pi) * np.arange(n + 1) / n
    return centre + r * np.column_stack([np.cos(a), np.sin(a)])


def _press(mu_pp, steps=60, z_end=1.0):
    """A strip pinned at both ends in the air (a hammock, nodes 0..40) and a longer one above it (nodes 42..78,
    pinned at (0.05, 1.05) and at its far end), whose far end is lowered from (1.7, 1.6) to (1.7, z_end): the
    upper strip sags onto the hammock. Returns the largest number of crossing segment pairs, the smallest layer
    gap and the smallest normal force over the steps."""
    m, nt = 40, 36
    n = m + 2 + nt
    q = np.vstack([_arc((1.9, 1.0), (0.0, 1.0), m), [[0.0, 1.05]], _arc((0.05, 1.05), (1.7, 1.6), nt)])
    w = np.full(n + 1, DL)
    w[m + 1] = 0.0
    kb = np.full(n - 1, 2.0)
    kb[[m - 1, m, m + 1]] = 1e-9
    rod = RodModel(n_edges=n, dl=DL, ks=KS, kb=kb, node_weights=w)
    tc = TableContact(rod, Friction(0.5, 0.5), gripped=(0, m, m + 2, n))
    if mu_pp is not None:
        tc.self_contact = SelfContact(mu_pp, last=n - 1)
    fixed = pin(0, q[0]) + pin(m, q[m]) + pin(m + 2, q[m + 2])
    z0 = np.zeros(n + 1)
    st = TableState(q, z0 > 1, z0, z0, z0 > 1, z0, z0)
    res = tc.step(st, fixed + pin(n, q[n]))
    assert res.success, res.message
    st = res.state
    most, gap, normal, pairs = 0, np.inf, np.inf, 0
    for z in np.linspace(q[n, 1], z_end, steps + 1)[1:]:
        res = tc.step(st, fixed + pin(n, (1.7, z)))
        assert res.success, res.message
        st = res.state
        most = max(most, crossings(st.q, tol=1e-9))
        if st.pairs is not None and len(st.pairs):
            pairs = max(pairs, len(st.pairs))
            gap = min(gap, float(layer_gaps(st.q, st.pairs).min()))
            normal = min(normal, float(st.pairs.normal.min()))
    return most, gap, normal, pairs


def test_without_self_contact_the_pressed_strip_passes_through_the_other():
    assert _press(None)[0] > 0  # the upper strip sags through the hammock


@pytest.mark.parametrize("mu_pp", [0.0, 0.3])
def test_a_strip_pressed_onto_another_does_not_pass_through_it(mu_pp):
    most, gap, normal, pairs = _press(mu_pp)
    assert pairs >= 5  # it rests on the hammock over several nodes
    assert most == 0
    assert gap >= -1e-12
    assert normal >= 0.0


def test_self_contact_changes_nothing_where_no_layers_touch():
    from paperfold.rod.sheet import SheetSpec
    from paperfold.rod.sheet_simulator import SheetSimulator

    out = []
    for mu_pp, jaw in ((None, 0.0), (0.3, 0.0), (0.3, 0.02 / 0.048), (None, 0.02 / 0.048)):  # and the jaw's 20 mm
        sim = SheetSimulator(SheetSpec(0.297, 0.048), Friction(0.12, 0.12), mu_pp=mu_pp, jaw_depth=jaw)
        for g in [(0.2, 1.0, 0.6), (0.6, 2.0, 1.2), (1.5, 2.4, 1.8), (2.5, 2.0, 2.3)]:
            sim.move_to(*g)
        out.append((sim.state.q, [r.force for r in sim.records]))
    for q, forces in out[1:]:
        assert np.array_equal(out[0][0], q) and out[0][1] == forces


def test_robot_mu_pp_reaches_the_grid_s_executions():
    from paperfold.config import default_config
    from paperfold.experiments.grid import TrialSettings
    from paperfold.referee.planar.execute import SheetRobot

    cfg = default_config().as_dict()
    assert cfg["robot"]["mu_pp"] == 0.5
    on = TrialSettings.from_config({"mu_pp": cfg["robot"]["mu_pp"], "simulator": {"max_step": None}})
    off = TrialSettings.from_config({"mu_pp": None})
    assert on.simulator == {"mu_pp": 0.5} and off.simulator == {}
    robot = SheetRobot(0.297, 0.21, 0.048, simulator=on.simulator)
    assert robot.sims[0].contact.self_contact.mu == 0.5
    assert not SheetRobot(0.297, 0.21, 0.048).sims[0].contact.self_contact.layers  # only the jaw
