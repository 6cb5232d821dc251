"""The no-slip decision: the no-slip solution's friction demand against the dataset's equilibrium, and where a
very sticky table (mu = 10) lets the simulated sheet slide."""

import numpy as np
import pytest

from paperfold.referee.planar.noslip import no_slip_demand
from paperfold.rod.contact import Friction
from paperfold.rod.sheet import SheetSpec
from paperfold.rod.sheet_simulator import SheetSimulator


def test_no_slip_demand_equals_the_dataset_equilibrium():
    """Along the no-slip limit's path: with the lying part held, the lifted length is simulate-point's (within two
    edge) and the lying block's demand |F_x| / (F_n + weight lying) is the dataset's force ratio to 1 %."""
    from paperfold.manifold.sampling import simulate_point

    spec = SheetSpec(0.297, 0.048)
    dl = spec.length_bar / spec.n_edges
    x, z = 1.8, 0.9  # measured: lifted length 1.786 vs 1.812, demand 0.06929 vs 0.06952 (0.3 %)
    sp = simulate_point(x, z)
    path = no_slip_demand(spec, [(x, z, float(sp.alpha))])
    ls = (spec.n_edges + 1 - path.held[-1]) * dl
    assert ls == pytest.approx(sp.ls, abs=dl)
    expected = sp.ft / (sp.fn + spec.length_bar - sp.ls)
    assert path.demand[-1] == pytest.approx(expected, rel=0.01)
    assert abs(path.demand[-1] - sp.lam) > 0.02  # the block's demand is not the lift-off point's lambda


def test_a_sticky_table_slides_the_lift_only_where_no_slip_needs_more_friction():
    """A smooth lift from the flat grasp to (0.03, 0.04) m with alpha rising to 1.2 rad (A4). Its first millimetres
    push the barely lifted sheet forward: the no-slip state there needs a friction ratio above 10 (or compresses
    the sheet beyond its strain limit), so at mu = 10 the sheet may slide there. Beyond them the demand stays
    below 10, and the far edge moves by at most 0.01 mm over that part of the path."""
    spec = SheetSpec(0.297, 0.048)
    t = np.linspace(0, 1, 41)[1:]
    grips = np.column_stack([0.03 * t / 0.048, 0.04 * t / 0.048, 1.2 * t])
    path = no_slip_demand(spec, grips)
    demand = np.array(path.demand)
    above = np.flatnonzero(~(demand <= 10.0))
    assert above.size and np.array(path.grips)[above, 1].max() < 0.1  # only while the grip is below 5 mm
    last_hot = np.array(path.grips)[above[-1]]
    k = int(np.flatnonzero(grips[:, 1] >= last_hot[1] - 1e-12)[0])  # the first waypoint past the demand above 10
    assert (demand[above[-1] + 1:] <= 10.0).all() and demand[above[-1] + 1:].max() < 2.0
    sim = SheetSimulator(spec, Friction(10.0, 10.0))
    for g in grips[: k + 1]:
        sim.move_to(*g)
    before = sim.sliding
    for g in grips[k + 1:]:
        sim.move_to(*g)
    assert abs(sim.sliding - before) * spec.lgb_m <= 1e-5  # 0.01 mm
