"""Scaling law: the nondimensional answer depends on (E, h, rho) only through L_gb (docs/design.md section 1)."""

import numpy as np
import pytest

from paperfold.rod.model import Constraints, RodModel, pin
from paperfold.rod.statics import solve_path
from paperfold.units import Material, gravito_bending_length


def _solve_dimensional(mat: Material, lbar: float, end_bar, n: int = 100):
    """Clamped strip of length lbar L_gb, its end pinned at end_bar L_gb, in SI units; nondim answer."""
    lgb = mat.lgb
    length = lbar * lgb
    dl = length / (n - 0.5)
    w = np.full(n + 1, mat.weight_per_length * dl)
    w[-1] *= 0.5
    w[:2] = 0
    m = RodModel(n_edges=n, dl=dl, ks=mat.ks, kb=mat.kb, node_weights=w)
    fixed = Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]])
    q = m.straight(start=(-dl / 2, 0))
    end = np.asarray(end_bar) * lgb
    path = [fixed + pin(n, q[-1] + t * (end - q[-1])) for t in np.linspace(0, 1, 21)]
    eq = solve_path(m, path, q)[-1].raise_if_failed()
    return eq.q / lgb, eq.reactions / mat.force_scale


A4 = Material(E=2.0e9, h=1.0e-4, rho=800.0, w=0.21)


def test_same_lgb_same_thickness_gives_identical_nondimensional_answer():
    # E and rho scaled together (and a different width, which cancels): same L_gb, same k_s / k_b
    other = Material(E=A4.E * 3.7, h=A4.h, rho=A4.rho * 3.7, w=0.025)
    assert other.lgb == pytest.approx(A4.lgb, rel=1e-14)
    q1, f1 = _solve_dimensional(A4, 3.0, (1.5, 1.2))
    q2, f2 = _solve_dimensional(other, 3.0, (1.5, 1.2))
    assert np.max(np.abs(q1 - q2)) / np.max(np.abs(q1)) < 1e-8
    assert np.max(np.abs(f1 - f2)) / np.max(np.abs(f1)) < 1e-8


def test_different_thickness_same_lgb_differs_only_by_stretching():
    # h changes k_s / k_b = 12 / h^2: the shapes then agree to O(1 / kbar_s), the rod's axial compliance
    thick = Material(E=A4.E / 4.0, h=2 * A4.h, rho=A4.rho, w=0.21)
    assert thick.lgb == pytest.approx(A4.lgb, rel=1e-14)
    q1, f1 = _solve_dimensional(A4, 3.0, (1.5, 1.2))
    q2, f2 = _solve_dimensional(thick, 3.0, (1.5, 1.2))
    ks_bar = thick.ks / thick.force_scale
    diff = np.max(np.abs(q1 - q2)) / np.max(np.abs(q1))
    assert diff < 20.0 / ks_bar
    assert np.max(np.abs(f1 - f2)) / np.max(np.abs(f1)) < 100.0 / ks_bar


def test_lgb_formula_and_nondimensional_stiffness():
    expected = (A4.E * A4.h**2 / (24 * A4.rho * 9.81)) ** (1 / 3)
    assert gravito_bending_length(A4.E, A4.h, A4.rho) == pytest.approx(expected)
    # L_gb^3 = k_b / (2 rho g A): in units of L_gb and rho g A, k_b = 2
    assert A4.kb / (A4.weight_per_length * A4.lgb**3) == pytest.approx(2.0)
    assert Material.from_lgb(0.048).lgb == pytest.approx(0.048)
    with pytest.raises(ValueError, match="positive"):
        gravito_bending_length(-1.0, 1e-4, 800.0)
