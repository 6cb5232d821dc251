"""The manifold quantities in one place (paperfold.manifold.quantities) and the share of a path above mu_s."""

import numpy as np
import pytest

from paperfold.manifold.quantities import (
    force_direction,
    friction_demand,
    grip_angle,
    grip_angle_of_edge,
    lambda_from_direction,
    share_above,
    sheet_demand,
)


def test_lambda_two_ways_agree_and_no_normal_force_is_infinite():
    rng = np.random.default_rng(0)
    fx, fn = rng.normal(size=1000), rng.uniform(0.01, 5.0, 1000)
    lam = friction_demand(fx, fn)
    assert np.allclose(lam, np.abs(fx) / fn, rtol=1e-15)
    assert np.allclose(lambda_from_direction(force_direction(fx, fn)), lam, rtol=1e-9)
    assert friction_demand(0.3, 0.0) == np.inf and friction_demand(-0.3, -1.0) == np.inf
    assert isinstance(friction_demand(0.1, 0.5), float) and friction_demand(-0.1, 0.5) == pytest.approx(0.2)
    assert np.isfinite(lambda_from_direction(np.pi / 2))  # clipped inside +-pi/2


def test_grip_angle_flat_and_folded_over():
    assert grip_angle_of_edge([-1.0, 0.0]) == pytest.approx(0.0, abs=1e-15)  # flat: the sheet runs back along -x
    assert grip_angle_of_edge([1.0, 0.0]) == pytest.approx(np.pi)  # folded over pointing +x
    assert grip_angle_of_edge([0.0, 1.0]) == pytest.approx(np.pi / 2)
    assert np.allclose(grip_angle(np.array([np.pi, 0.0])), [0.0, np.pi])


def test_share_above_counts_points_outside_w_as_unknown_not_below():
    # 2 points above mu_s, 2 below, 4 outside W (whatever the network says there)
    lam = np.array([0.5, 0.3, 0.05, 0.01, 0.02, 0.03, 0.04, 0.06])
    inside = np.array([True, True, True, True, False, False, False, False])
    assert share_above(lam, 0.12, known=inside) == pytest.approx(0.5)
    # NaN is unknown too (the old figure's nanmean of a boolean array counted it as below: 2 / 8)
    assert share_above(np.where(inside, lam, np.nan), 0.12) == pytest.approx(0.5)
    assert share_above(np.full(3, np.nan), 0.12) is None
    assert share_above(lam, 0.12) == pytest.approx(2 / 8)


def test_method_figure_share_leaves_points_outside_w_unknown():
    """The method figure's share (figures.network_lambda_along): half of the path outside W."""
    from paperfold.figures.trajectories import network_lambda_along

    class Model:  # lambda 0.5 inside W (x < 1), anything outside
        def predict(self, x, z):
            return {"lambda": np.where(x < 1, 0.5, 0.01), "in_workspace": x < 1}

    x = np.linspace(0, 2, 100, endpoint=False)
    lam, share, outside = network_lambda_along(Model(), x, np.ones_like(x), 0.12)
    assert share == pytest.approx(1.0) and outside == pytest.approx(0.5)
    assert np.all(np.isnan(lam[x >= 1])) and np.all(lam[x < 1] == 0.5)


def test_demand_is_the_horizontal_force_over_all_the_normal_force_on_the_lying_part():
    # F_x = 0.3, F_n = 0.5 pressing down, 6.19 - 2.19 = 4 of sheet lying: 0.3 / 4.5
    assert sheet_demand(0.3, 0.5, 2.19, 6.19) == pytest.approx(0.3 / 4.5, rel=1e-12)
    assert sheet_demand(-0.3, 0.5, 2.19, 6.19) == sheet_demand(0.3, 0.5, 2.19, 6.19)
    assert sheet_demand(0.1, 0.0, 3.0, 3.0) == np.inf  # nothing presses the lying part: it cannot hold any force
    assert np.isnan(sheet_demand(np.nan, 0.5, 1.0, 6.0))
