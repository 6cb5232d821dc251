"""What the two referees share (paperfold.referee.core): the statuses, the fold judgement, the jaw and the draw."""

import math

import numpy as np
import pytest

from paperfold.config import PerturbationSpreadConfig
from paperfold.referee.core import (
    EXECUTION_STATUSES,
    FAILED,
    SHEET_LOST,
    STATUSES,
    InfeasibleTrajectory,
    Perturbation,
    TrajectoryError,
    check_jaw,
    check_reach,
    draw_perturbation,
    fold_length,
    no_fold_reason,
    perturbed_poses,
    spin_error,
)


def test_the_status_words_and_those_without_a_figure():
    assert STATUSES == ("completed", "incomplete", "no_fold", "infeasible", "no_trajectory", "error")
    assert FAILED == ("no_fold", "infeasible", "no_trajectory", "error")
    assert "no_trajectory" not in EXECUTION_STATUSES and set(EXECUTION_STATUSES) < set(STATUSES)


def test_the_ideal_crease_and_the_spin():
    assert fold_length(0.2, 0.0) == pytest.approx(0.1)
    assert fold_length(0.2, 0.01) == pytest.approx(0.095)  # a millimetre of sliding costs half a millimetre
    assert spin_error(0.1, 0.1, 0.21) == 0.0
    assert spin_error(0.101, 0.1, 0.2) == pytest.approx(math.degrees(math.atan(0.005)))


def test_each_no_fold_and_its_message():
    length, tol = 0.3, 2e-3
    assert no_fold_reason(0.15, length, 0.3, 0.15, tol) is None  # the perfect half fold
    assert no_fold_reason(0.15, length, 0.3, 0.15, tol, lost=True) == SHEET_LOST
    far = no_fold_reason(0.15, length, 0.1, 0.15, tol)
    assert far == "the far edge ends at x = 100.0 mm, behind the grip at 150.0 mm"
    assert no_fold_reason(0.15, length, 0.1485, 0.15, tol) is None  # within one tolerance of the grip
    top = no_fold_reason(0.16, length, 0.3, 0.15, tol)
    assert top == "the top layer (160.0 mm) is longer than the bottom one (140.0 mm) by 20.0 mm"
    assert no_fold_reason(0.16, length, 0.3, 0.15, tol, excess=False) == ("the top layer (160.0 mm) is longer than the "
                                                                     "bottom one (140.0 mm)")
    assert no_fold_reason(0.1505, length, 0.3, 0.15, tol) is None


def test_the_jaw_below_the_table_is_refused_with_its_waypoint():
    poses = np.array([[0.05, 0.01, 0.0], [0.1, 0.005, -0.5], [0.1, 0.05, 1.0]])
    check_jaw(poses[[0, 2]], 0.02, 1e-3)
    with pytest.raises(InfeasibleTrajectory) as e:
        check_jaw(poses, 0.02, 1e-3, index=4)
    assert e.value.waypoint == 5 and str(e.value).startswith("infeasible: waypoint 5 ")
    assert e.value.depth_m == pytest.approx(-(0.005 + 0.02 * math.sin(-0.5)))
    assert isinstance(e.value, TrajectoryError)


def test_a_pose_beyond_the_sheets_reach_cannot_start():
    check_reach(np.array([[0.5, 0.1, 0.0]]), 0.3)
    with pytest.raises(TrajectoryError, match="beyond the sheet's reach"):
        check_reach(np.array([[0.7, 0.0, 0.0]]), 0.3)


def test_the_nominal_perturbation_and_the_jitter():
    assert Perturbation.nominal() == Perturbation()
    p = Perturbation.nominal(0.2, 0.1)
    assert p.mu_s == (0.2, 0.2) and p.mu_k == (0.1, 0.1) and p.lgb_scale == 1.0 and p.symmetric
    poses = np.array([[0.1, 0.0, 0.1], [0.2, 0.01, 0.2]])
    assert np.array_equal(perturbed_poses(poses, None), poses)
    jit = Perturbation(jitter_m=np.array([[1e-3, -1e-3]]), jitter_rad=np.array([0.01]))
    q = perturbed_poses(poses, jit, index=3)  # beyond the jitter's rows: its last row
    assert q[0, 0] == pytest.approx(0.101) and q[0, 1] == 0.0 and q[1, 1] == pytest.approx(0.009)
    assert q[1, 2] == pytest.approx(0.21)


def test_one_draw_a_seed_repeats_and_the_config_spreads_scale():
    a = draw_perturbation(np.random.default_rng(5), 4, 0.12, 0.1)
    b = draw_perturbation(5, 4, 0.12, 0.1, PerturbationSpreadConfig())
    assert (a.mu_s, a.mu_k, a.lgb_scale) == (b.mu_s, b.mu_k, b.lgb_scale)
    assert np.array_equal(a.jitter_m, b.jitter_m) and np.array_equal(a.jitter_rad, b.jitter_rad)
    assert a.jitter_m.shape == (4, 2) and a.jitter_rad.shape == (4,)
    assert a.mu_s[0] / 0.12 == pytest.approx(a.mu_k[0] / 0.1)  # one scale per half for both coefficients
    flat = draw_perturbation(5, 4, 0.12, 0.1, {"mu_rel": 0.0, "lgb_rel": 0.0, "jitter_m": 0.0, "jitter_deg": 0.0})
    assert flat.mu_s == (0.12, 0.12) and flat.lgb_scale == 1.0 and not flat.jitter_m.any()
    wide = draw_perturbation(5, 4, 0.12, 0.1, {"jitter_m": 1e-3})  # the other spreads stay the defaults
    assert wide.mu_s == a.mu_s and np.allclose(wide.jitter_m, 10 * a.jitter_m)
