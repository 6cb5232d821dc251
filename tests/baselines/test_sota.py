"""The SOTA baseline (Petrik et al.) against the DER solver, an independent shooting and its own claims."""

import numpy as np
import pytest

from paperfold.baselines.sota import scenario_path, sota_path
from paperfold.config import paper
from paperfold.manifold.sampling import _shoot, simulate_point
from paperfold.rod.elastica import BaselineError
from paperfold.units import Material, gravito_bending_length

A4 = paper("A4")
CB = paper("CB")
#: static friction coefficient of the paper's table (Sec. VI-D)
MU_S = 0.12


@pytest.fixture(scope="module")
def a4_half():
    return scenario_path("A4", "half")


def test_a4_half_starts_at_the_grasp_and_ends_at_the_crease(a4_half):
    p = a4_half
    # first point: the barely lifted end of a 1 cm lift, z = l_s^4 / 48 (2 um); within 0.01 mm of the grasp
    assert np.hypot(p.x_bar[0], p.z_bar[0]) * A4.lgb < 1e-5
    assert p.ls_bar[0] * A4.lgb == pytest.approx(0.01, rel=1e-12)
    # last point: on the table at C = half (the issue: within 1 mm; the planner's tol_bar is 1e-4 L_gb)
    assert abs(p.x_bar[-1] * A4.lgb - A4.length) < 1e-3
    assert abs(p.x_bar[-1] - p.c_bar) < 1e-4 and abs(p.z_bar[-1]) < 1e-6
    assert p.c_bar == pytest.approx(A4.length / A4.lgb)
    assert len(p) == 240 and np.all(p.phase[:120] == 1) and np.all(p.phase[120:] == 2)


def test_phases_are_what_the_method_says(a4_half):
    p = a4_half
    one, two = p.phase == 1, p.phase == 2
    assert np.all(p.fx_bar[one] == 0.0)  # lift: no friction demand
    assert np.all(np.diff(p.ls_bar[one]) > 0) and p.ls_bar[one][-1] == p.l_star
    assert np.all(p.ls_bar[two] == p.l_star)  # fold over: the lift-off point stays put
    assert np.all(np.diff(p.fn_bar[two]) > 0) and p.fn_bar[two][0] > p.fn_bar[one][-1]
    assert 0 < p.l_star < A4.length / A4.lgb
    assert np.all(p.z_bar >= -1e-6)
    # evenly spaced within each phase, and no jump where they meet
    for ph in (one, two):
        d = np.hypot(np.diff(p.x_bar[ph]), np.diff(p.z_bar[ph]))
        assert d.max() < 1.03 * d.min()  # measured 1.002 (lift), 1.018 (fold over)
    d1 = np.hypot(np.diff(p.x_bar[one]), np.diff(p.z_bar[one]))[-1]
    d2 = np.hypot(np.diff(p.x_bar[two]), np.diff(p.z_bar[two]))[0]
    i = int(np.flatnonzero(two)[0])
    assert np.hypot(p.x_bar[i] - p.x_bar[i - 1], p.z_bar[i] - p.z_bar[i - 1]) < 1.05 * max(d1, d2)


def test_every_point_is_an_elastica_equilibrium(a4_half):
    """Independent initial-value shooting from q_C with the path's (l_s, F_x, F_n): end moment 0, end = grip."""
    p = a4_half
    for i in range(0, len(p), 6):
        sol = _shoot(p.ls_bar[i], p.fx_bar[i], p.fn_bar[i])
        assert abs(sol.y[3, -1]) < 1e-6  # zero gripper moment (measured <= 4e-8)
        assert np.hypot(sol.y[0, -1] - p.x_bar[i], sol.y[1, -1] - p.z_bar[i]) < 1e-6  # measured <= 2e-8
        assert abs(np.pi - sol.y[2, -1] - p.alpha[i]) < 1e-6


@pytest.mark.parametrize("phase", [1, 2])
def test_mid_path_state_matches_der(a4_half, phase):
    """The DER equilibrium of DESIGN section 2 at the SOTA gripper position is the SOTA state.

    Measured: l_s 1e-5 relative, alpha 2e-5 rad, F_x 5e-5 (phase 1: |F_x| / F_n = 3.5e-5).
    """
    p = a4_half
    idx = np.flatnonzero(p.phase == phase)
    i = int(idx[len(idx) // 2])
    st = simulate_point(p.x_bar[i], p.z_bar[i])
    assert abs(st.ls - p.ls_bar[i]) / p.ls_bar[i] < 5e-3
    assert abs(st.alpha - p.alpha[i]) < 2e-3
    assert abs(st.fn - p.fn_bar[i]) / p.fn_bar[i] < 5e-3
    if phase == 1:
        assert st.ft / st.fn < 2e-3  # the lift needs no friction
    else:
        assert abs(p.fx_bar[i]) > 0.5  # a real friction demand (F_x = -1.18 here) ...
        assert abs(st.fc[0] - p.fx_bar[i]) < 5e-3 * abs(p.fx_bar[i])  # ... that DER agrees with


def test_nondimensional_path_is_the_same_for_papers_of_equal_lgb():
    lgb = paper("US").lgb
    m1 = Material.from_lgb(lgb, h=1.0e-4, rho=800.0)
    m2 = Material.from_lgb(lgb, h=5.0e-4, rho=1200.0)
    assert m1.E / m2.E > 10 or m2.E / m1.E > 10  # really different papers
    paths = []
    for m in (m1, m2):
        lg = gravito_bending_length(m.E, m.h, m.rho)
        paths.append(sota_path(0.20 / lg, l_start_bar=0.01 / lg, length_bar=0.2794 / lg, n_lift=25, n_fold=25))
    a, b = paths
    assert a.l_star == pytest.approx(b.l_star, abs=1e-6)
    for f in ("x_bar", "z_bar", "alpha", "ls_bar", "fx_bar", "fn_bar"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-6, err_msg=f)
    assert abs(a.x_bar[-1] * lgb - 0.20) < 1e-3  # and it folds to C = 0.20 m


def test_cardboard_half_fold_is_planned_but_needs_far_more_friction_than_the_table_has(a4_half):
    """Cardboard (L_gb = 0.132 m) in half: the static planner does find a path -- that is the right outcome.

    In this model the landing point x(l*) grows continuously with l* (x ~ 1.04 l* near l* = 2), so
    l* = 2.03 L_gb, just short of the 2.12 L_gb sheet, lands the end on C, and no state leaves the primary
    branch. What the paper saw fail is the execution: the plan assumes no sliding, but during the fold-over
    the table would have to hold |F_x| up to 1.34 F_n (0.63 F_n at the landing, where it pushes up with
    F_n = 4.5 l*: the gripper presses the end down with 3.4 times the sheet's weight). That is eleven times
    what mu_s = 0.12 supplies (A4 half needs 0.42, itself above mu_s: the paper's A4 SOTA folds fall short
    too), with only 1.1 cm of the sheet left lying on the table to anchor it: the sheet slides and
    snaps through (the paper's Fig. 10(b)). So: a path, its friction demand recorded, no BaselineError.
    """
    p = scenario_path("CB", "half", n_lift=30, n_fold=30)
    assert abs(p.x_bar[-1] * CB.lgb - CB.length) < 1e-3 and abs(p.z_bar[-1]) < 1e-6
    assert p.l_star < CB.length / CB.lgb
    assert p.friction_demand.max() > 8 * MU_S
    assert p.friction_demand.max() > 2.5 * a4_half.friction_demand.max()
    assert p.fn_bar[-1] > 4 * p.l_star


@pytest.mark.parametrize("c_bar", [0.0, -1.0, float("nan"), float("inf"), "half", None])
def test_bad_crease_target_raises(c_bar):
    with pytest.raises(BaselineError, match="c_bar"):
        sota_path(c_bar, l_start_bar=0.2, length_bar=6.0)


@pytest.mark.parametrize("kw, match", [
    ({"l_start_bar": 0.0}, "l_start_bar"), ({"l_start_bar": float("nan")}, "l_start_bar"),
    ({"l_start_bar": 0.2, "length_bar": 4.0}, "beyond the sheet"),
    ({"l_start_bar": 0.2, "length_bar": float("nan")}, "length_bar"),
    ({"l_start_bar": 0.2, "n_lift": 1}, "n_lift"),
])
def test_bad_arguments_raise(kw, match):
    with pytest.raises(ValueError, match=match):  # BaselineError is a ValueError
        sota_path(5.0, **({"length_bar": 6.0} | kw))


def test_target_closer_than_the_shortest_lift_raises():
    with pytest.raises(BaselineError, match="even the shortest lift"):
        sota_path(0.15, l_start_bar=0.2, length_bar=1.0)


def test_target_beyond_every_valid_fold_raises():
    """Beyond l* ~ 5.9 a part of the loop touches the table before the end: C = 9.5 L_gb is out of reach."""
    with pytest.raises(BaselineError, match=r"no l\* .* lands at most at x_bar = 9\.0"):
        sota_path(9.5, l_start_bar=0.2, length_bar=10.0, n_lift=10, n_fold=10)
