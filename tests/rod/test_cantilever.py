"""The hanging cantilever at large deflection against the continuous heavy elastica (tests/elastica.py)."""

import numpy as np
import pytest
from elastica import hanging_cantilever

from paperfold.rod.cantilever import solve_hanging_strip

# lbar = l / L_gb giving a free-end drop of ~30 % and ~80 % of the length
CASES = {"drop 30%": 1.75, "drop 80%": 3.3}


@pytest.fixture(scope="module")
def exact():
    return {k: hanging_cantilever(lb) for k, lb in CASES.items()}


@pytest.mark.parametrize("case", CASES)
def test_deflections_are_large(case, exact):
    drop = -exact[case][1] / CASES[case]
    assert drop == pytest.approx(float(case.split()[1].rstrip("%")) / 100, abs=0.03)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("n_edges", [100, 200])
def test_tip_within_0p1_percent_of_length(case, n_edges, exact):
    lb = CASES[case]
    hs = solve_hanging_strip(lb, n_edges)
    assert hs.equilibrium.success
    err = np.hypot(*(hs.tip - np.array(exact[case]))) / lb
    assert err < 1e-3


@pytest.mark.parametrize("case", CASES)
def test_second_order_convergence(case, exact):
    lb = CASES[case]
    errs = [np.hypot(*(solve_hanging_strip(lb, n).tip - np.array(exact[case]))) for n in (50, 100, 200, 400)]
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.6) & (ratios < 4.4)), ratios


@pytest.mark.parametrize("lbar", [0.1, 0.2, 0.3])
def test_small_deflection_limit(lbar):
    eps = solve_hanging_strip(lbar, 200).drop_ratio
    linear = lbar**3 / 16
    # the first nonlinear correction is O(lbar^6) relative: below 1 % for lbar <= 0.3
    assert eps == pytest.approx(linear, rel=1e-2)


def test_small_deflection_error_vanishes_as_lbar_goes_to_zero():
    rel = [abs(solve_hanging_strip(lb, 200).drop_ratio / (lb**3 / 16) - 1) for lb in (0.4, 0.2, 0.1)]
    assert rel[0] > rel[1] > rel[2]
