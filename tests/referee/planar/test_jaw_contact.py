"""The gripper's jaw as a body (paperfold.rod.selfcontact): the sheet cannot pass through it, its push is part of
the gripper's force and work, and it changes nothing where the sheet does not reach it."""

import numpy as np
import pytest

from paperfold.rod.contact import Friction
from paperfold.rod.selfcontact import SelfContact, layer_gaps
from paperfold.rod.sheet import SheetSpec
from paperfold.rod.sheet_simulator import SheetSimulator

JAW = 1.2  # [L_gb]: a long jaw, so that the sheet's loop reaches it
#: the grip turned over until the jaw points down beside the loop the sheet makes above its lying part, then moved
#: back against the loop's descending side (friction 2 holds the lying part)
PATH = [(0.3, 0.8, 0.8), (0.8, 1.4, 1.8), (1.2, 1.6, np.pi), (1.3, 1.6, 1.25 * np.pi), (1.3, 1.6, 1.5 * np.pi),
        (1.2, 1.6, 1.5 * np.pi)]


def _jaw_crossings(q, grip, depth):
    """How many of the sheet's segments ``q`` (``q_0 .. q_N``) go through the jaw of the grip ``(x, z, alpha)``
    properly (each through the other's interior by more than 1e-9 of its length)."""
    x, z, a = grip
    p0 = np.array([x, z])
    u = depth * np.array([-np.cos(a), np.sin(a)])
    s0, r = q[:-1], np.diff(q, axis=0)
    den = r[:, 0] * u[1] - r[:, 1] * u[0]
    d = p0 - s0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (d[:, 0] * u[1] - d[:, 1] * u[0]) / den
        v = (d[:, 0] * r[:, 1] - d[:, 1] * r[:, 0]) / den
    tol = 1e-9
    return int(np.sum((den != 0) & (t > tol) & (t < 1 - tol) & (v > tol) & (v < 1 - tol)))


def _run(jaw_depth):
    sim = SheetSimulator(SheetSpec(0.297, 0.048, min_edges=40, max_edge_m=1.0), Friction(2.0, 2.0), mu_pp=0.5,
                         jaw_depth=jaw_depth, keep_shapes=True)
    start = None
    for k, g in enumerate(PATH):
        sim.move_to(*g)
        if k == 2:
            start = len(sim.records) - 1
    return sim, start


@pytest.fixture(scope="module")
def runs():
    return {d: _run(d) for d in (0.0, JAW)}


def test_without_the_jaw_the_sheet_passes_through_where_the_jaw_would_be(runs):
    sim, _ = runs[0.0]
    assert max(_jaw_crossings(q, r.grip, JAW) for q, r in zip(sim.shapes, sim.records)) > 0


def test_the_sheet_does_not_pass_through_the_jaw(runs):
    sim, _ = runs[JAW]
    assert all(_jaw_crossings(q, r.grip, JAW) == 0 for q, r in zip(sim.shapes, sim.records))
    p = sim.state.pairs
    on_jaw = p.sigma >= sim.spec.n_edges  # the jaw's pairs: master coordinates on the clamp's extended ghost edge
    assert on_jaw.sum() >= 1
    assert np.all(layer_gaps(sim.state.q, p)[on_jaw] >= -1e-12)
    assert np.all(p.normal[on_jaw] > 0) and np.all(p.tangential[on_jaw] == 0)  # pressed, and smooth


def test_the_jaw_s_push_is_the_gripper_s_force_and_work(runs):
    sim, start = runs[JAW]
    r = sim.records[-1]
    weight = float(sim.model.node_weights.sum())
    # the sheet's equilibrium: gripper (clamp and jaw) + table = weight, to the solver's tolerance
    assert abs(r.force[0] + r.table_force[0]) < 1e-6 * weight
    assert abs(r.force[1] + r.table_force[1] - weight) < 1e-6 * weight
    # the work balance over the part of the path where the jaw presses on the loop
    r0 = sim.records[start]
    work, de, diss = r.work - r0.work, r.energy - r0.energy, r.dissipation - r0.dissipation
    assert not sim.snaps
    assert abs(work - de - diss) < 0.01 * abs(work)
    # the jaw changed the answer: without it the same grip holds the sheet with another force
    other = runs[0.0][0].records[-1]
    assert abs(other.force[0] - r.force[0]) > 1e-3


def test_a_jaw_shorter_than_the_clamp_s_ghost_edge_is_refused():
    with pytest.raises(ValueError, match="jaw_length"):
        SelfContact(0.5, last=10, jaw_edge=11, jaw_length=0.5)
    with pytest.raises(ValueError, match="depth"):
        SheetSimulator(SheetSpec(0.297, 0.048, min_edges=40, max_edge_m=1.0), jaw_depth=-0.1)


def test_the_robot_s_sheet_has_the_config_s_jaw():
    from paperfold.referee.planar.execute import SheetRobot

    robot = SheetRobot(0.297, 0.21, 0.048, jaw_depth_m=0.02)
    sc = robot.sims[0].contact.self_contact
    assert sc is not None and not sc.layers  # no paper-on-paper friction given: only the jaw
    assert sc.jaw_edge == robot.spec.n_edges
    assert sc.jaw_length * robot.sims[0].model.dl == pytest.approx(0.02 / 0.048)
    assert SheetRobot(0.297, 0.21, 0.048, jaw_depth_m=0.0).sims[0].contact.self_contact is None
