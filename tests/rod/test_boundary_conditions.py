"""Boundary conditions, reactions, failure reporting and load stepping of the Newton solver."""

import numpy as np
import pytest
from elastica import clamped_pinned

from paperfold.rod.cantilever import hanging_strip_model
from paperfold.rod.model import Constraints, RodModel, clamp, pin
from paperfold.rod.statics import SolveError, solve_equilibrium, solve_path


def _clamped_pinned_der(length, end, n):
    m = hanging_strip_model(length, n)
    dl = m.dl
    fixed = Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]])
    q = m.straight(start=(-dl / 2, 0))
    path = [fixed + pin(n, q[-1] + t * (np.asarray(end) - q[-1])) for t in np.linspace(0, 1, 31)]
    res = solve_path(m, path, q)
    assert all(r.success for r in res), res[-1].message
    return m, res[-1]


@pytest.mark.parametrize("end", [(1.5, 1.2), (2.4, -0.8)])
def test_clamped_pinned_rod_matches_elastica_shape_and_pin_force(end):
    length = 3.0
    errs, ferrs = [], []
    for n in (100, 200):
        m, eq = _clamped_pinned_der(length, end, n)
        s, y = clamped_pinned(length, end, guess_q=eq.q[1:])
        sk = (np.arange(1, n + 1) - 0.5) * m.dl
        shape_err = np.max(np.hypot(eq.q[1:, 0] - np.interp(sk, s, y[0]), eq.q[1:, 1] - np.interp(sk, s, y[1])))
        errs.append(shape_err / length)
        ferrs.append(np.linalg.norm(eq.reaction_at(n) - y[4:6, -1]))
    assert errs[0] < 1e-4 and errs[1] < errs[0] / 3.5
    assert ferrs[0] < 5e-3 and ferrs[1] < ferrs[0] / 3.5  # second order in the pin force as well


def test_reactions_balance_the_weight():
    m, eq = _clamped_pinned_der(3.0, (1.5, 1.2), 100)
    total = eq.reactions.sum(axis=0)
    assert total == pytest.approx([0.0, m.total_weight], abs=1e-7)


def test_clamped_clamped_small_deflection():
    # beam clamped at both ends under its own weight: midspan sag w L^4 / (384 k_b). DER's clamp acts at
    # the midpoint of the clamped edge, so the clamped edges straddle s = 0 and s = L.
    span, kb, w, n = 1.0, 200.0, 1.0, 200
    dl = span / (n - 1)
    m = RodModel.uniform(span + dl, n, ks=1e9, kb=kb, weight_per_length=w)
    c = clamp(0, (-dl / 2, 0), (1, 0), dl) + clamp(-1, (span + dl / 2, 0), (-1, 0), dl)
    eq = solve_equilibrium(m, c, m.straight(start=(-dl / 2, 0))).raise_if_failed()
    sag = -eq.q[n // 2, 1] if n % 2 == 0 else -0.5 * (eq.q[n // 2, 1] + eq.q[n // 2 + 1, 1])
    assert sag == pytest.approx(w * span**4 / (384 * kb), rel=1e-3)


def test_pulling_ends_apart_beyond_the_length_is_reported_not_answered():
    m = RodModel.uniform(1.0, 50, ks=1e4, kb=2.0, weight_per_length=1.0)
    c = pin(0, (0, 0)) + pin(-1, (1.05, 0))
    eq = solve_equilibrium(m, c, m.straight())
    assert not eq.success
    assert "strain" in eq.message
    with pytest.raises(SolveError, match="strain"):
        eq.raise_if_failed()


def test_unconverged_solve_is_flagged():
    m = hanging_strip_model(3.0, 100)
    dl = m.dl
    c = Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]])
    from paperfold.rod.statics import SolverOptions

    eq = solve_equilibrium(m, c, m.straight(start=(-dl / 2, 0)), SolverOptions(max_iter=2))
    assert not eq.converged and not eq.success
    assert "no convergence" in eq.message
    assert eq.residual_norm > 1e-6


def test_moving_pinned_end_warm_started_path():
    m = hanging_strip_model(2.0, 100)
    dl = m.dl
    c0 = Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]])
    _, start = _clamped_pinned_der(2.0, (1.2, 1.0), 100)
    path = [c0 + pin(100, (1.2 + 0.2 * np.sin(t), 1.0 - 0.1 * t)) for t in np.linspace(0, 1, 51)]
    res = solve_path(m, path, start.q)
    assert all(r.success for r in res)
    # warm starts: a few Newton iterations per small step
    assert np.median([r.iterations for r in res[1:]]) <= 4
    assert np.allclose(res[-1].q[-1], path[-1].positions[-1])


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="n_edges"):
        RodModel.uniform(1.0, 1, ks=1.0, kb=1.0, weight_per_length=1.0)
    m = RodModel.uniform(1.0, 10, ks=1.0, kb=1.0, weight_per_length=1.0)
    with pytest.raises(ValueError, match="outside"):
        solve_equilibrium(m, pin(11, (0, 0)), m.straight())
    with pytest.raises(ValueError, match="twice"):
        pin(0, (0, 0)) + pin(0, (1, 0))
