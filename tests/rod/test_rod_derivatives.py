"""Analytic gradient and Hessian of the DER energies against central finite differences."""

import numpy as np
import pytest

from paperfold.rod.energy import BandMatrix, BendingEnergy, GravityEnergy, StretchingEnergy, turning_angles
from paperfold.rod.model import RodModel


def _configs():
    rng = np.random.default_rng(42)
    straight = RodModel.uniform(1.0, 8, ks=50.0, kb=2.0, weight_per_length=1.0).straight()
    yield "noisy straight", straight + 0.03 * rng.standard_normal(straight.shape)
    s = np.linspace(0, 1, 9)
    # strongly bent (turning angles up to ~1.2 rad), stretched and compressed edges
    arc = np.stack([np.sin(4 * s) / 4, (1 - np.cos(4 * s)) / 4], axis=1) * (1 + 0.1 * rng.standard_normal((9, 1)))
    yield "tight arc", arc


@pytest.mark.parametrize("name,q", list(_configs()))
@pytest.mark.parametrize("term", [StretchingEnergy(50.0, 0.125), BendingEnergy(2.0, 0.125),
                                  GravityEnergy(np.linspace(0.1, 0.2, 9))], ids=["stretch", "bend", "gravity"])
def test_gradient_and_hessian_match_finite_differences(name, q, term):
    e0, g = term.evaluate(q)
    band = BandMatrix(q.size, 5)
    term.evaluate(q, band)
    H = band.to_dense()
    h = 1e-6
    gfd = np.zeros(q.size)
    Hfd = np.zeros((q.size, q.size))
    for k in range(q.size):
        d = np.zeros(q.size)
        d[k] = h
        dp, dm = d.reshape(q.shape), -d.reshape(q.shape)
        gfd[k] = (term.evaluate(q + dp)[0] - term.evaluate(q + dm)[0]) / (2 * h)
        Hfd[:, k] = (term.evaluate(q + dp)[1].ravel() - term.evaluate(q + dm)[1].ravel()) / (2 * h)
    scale_g = max(1.0, np.max(np.abs(g)))
    scale_h = max(1.0, np.max(np.abs(H)))
    assert np.max(np.abs(gfd - g.ravel())) < 1e-7 * scale_g
    assert np.max(np.abs(Hfd - H)) < 1e-6 * scale_h
    assert np.allclose(H, H.T)


def test_bending_energy_is_the_tangent_formula():
    q = np.array([[0, 0], [1, 0], [1 + np.cos(0.7), np.sin(0.7)]])
    phi = turning_angles(q)
    assert phi == pytest.approx([0.7])
    e, _ = BendingEnergy(3.0, 1.0).evaluate(q)
    assert e == pytest.approx(0.5 * 3.0 * (2 * np.tan(0.35)) ** 2)


def test_band_assembly_matches_dense_for_the_whole_model():
    model = RodModel.uniform(2.0, 12, ks=1e3, kb=2.0, weight_per_length=1.0)
    rng = np.random.default_rng(1)
    q = model.straight() + 0.05 * rng.standard_normal((13, 2))
    H = model.hessian_dense(q)
    # rebuild the dense Hessian from finite differences of the total gradient
    h = 1e-6
    Hfd = np.column_stack([
        (model.evaluate(q + h * np.eye(q.size)[k].reshape(q.shape))[1]
         - model.evaluate(q - h * np.eye(q.size)[k].reshape(q.shape))[1]).ravel() / (2 * h)
        for k in range(q.size)
    ])
    assert np.max(np.abs(H - Hfd)) < 1e-6 * np.max(np.abs(H))
    # banded: nothing beyond 2 nodes apart
    i, j = np.nonzero(H)
    assert np.max(np.abs(i - j)) <= model.bandwidth


@pytest.mark.parametrize("varying_kb", [False, True])
def test_compiled_kernel_equals_the_vectorised_terms(varying_kb):
    """RodModel.evaluate (the Numba kernel) and evaluate_terms (the NumPy classes) agree to round-off."""
    rng = np.random.default_rng(3)
    base = RodModel.uniform(2.5, 60, 4e5, 2.0, 1.0)
    kb = rng.uniform(0.5, 3.0, 59) if varying_kb else 2.0
    model = RodModel(60, base.dl, 4e5, kb, base.node_weights * rng.uniform(0.5, 1.5, 61))
    for _ in range(3):
        q = model.straight() + 0.02 * rng.standard_normal((61, 2))
        b1, b2 = BandMatrix(model.n_dof, model.bandwidth), BandMatrix(model.n_dof, model.bandwidth)
        b1.ab[:] = 7.0  # stale content must be overwritten
        e1, g1 = model.evaluate(q, b1)
        e2, g2 = model.evaluate_terms(q, b2)
        assert abs(e1 - e2) <= 1e-12 * abs(e2)
        np.testing.assert_allclose(g1, g2, rtol=0, atol=1e-12 * np.abs(g2).max())
        np.testing.assert_allclose(b1.ab, b2.ab, rtol=0, atol=1e-12 * np.abs(b2.ab).max())


def _table_rod():
    """A rod lying on the table (nodes 0..9) and lifted in an arc from node 9 on: held heights on the table."""
    s = np.linspace(0.0, 1.0, 12)
    arc = np.column_stack([0.9 + 0.5 * np.sin(2.0 * s), 0.5 * (1.0 - np.cos(2.0 * s))])
    q = np.vstack([np.column_stack([np.linspace(0.0, 0.9, 10), np.zeros(10)]), arc[1:]])
    free = np.ones(2 * len(q), dtype=bool)
    free[1:20:2] = False  # heights of the table nodes
    return q, free


def test_turned_trial_is_the_newton_step_to_first_order_and_keeps_held_coordinates():
    """_kernels.polar_trial (the line search's second trial on the table): the same step to first order
    (the Armijo test stays valid), the held coordinates untouched, a gripped end closed onto exactly."""
    from paperfold.rod._kernels import polar_trial

    q, free = _table_rod()
    free[-4:] = False  # a clamp: the last two nodes held
    rng = np.random.default_rng(3)
    d = 0.1 * rng.normal(size=q.shape)  # node moves of the order of the edge length (0.1) at step 1
    d.ravel()[~free] = 0.0
    errors = []
    for step in (1e-2, 5e-3, 2.5e-3):
        qn = polar_trial(q, d, step, free)
        np.testing.assert_array_equal(qn.ravel()[~free], q.ravel()[~free])
        np.testing.assert_allclose(qn[:10, 0], q[:10, 0] + step * d[:10, 0], rtol=0, atol=1e-15)
        errors.append(np.max(np.abs(qn - (q + step * d))))
    # second order: halving the step quarters the difference from the plain step
    assert errors[0] < 0.1 * 1e-2 * np.max(np.abs(d))  # far below the step itself
    assert 3.5 < errors[0] / errors[1] < 4.5 and 3.5 < errors[1] / errors[2] < 4.5


def test_turned_trial_turns_a_lifted_run_without_stretching_it():
    """A rigid turn of the lifted run about its lift-off node: the plain step stretches its edges at second
    order (what makes Newton crawl on a nearly inextensible rod), the turned trial keeps their lengths."""
    from paperfold.rod._kernels import polar_trial

    q, free = _table_rod()
    omega = 0.2
    d = np.zeros_like(q)
    r = q[10:] - q[9]
    d[10:, 0], d[10:, 1] = -omega * r[:, 1], omega * r[:, 0]
    lengths = np.hypot(*np.diff(q, axis=0).T)
    plain = np.hypot(*np.diff(q + d, axis=0).T)
    turned = np.hypot(*np.diff(polar_trial(q, d, 1.0, free), axis=0).T)
    assert np.max(np.abs(plain / lengths - 1.0)) > 1e-2  # ~ omega^2 / 2
    np.testing.assert_allclose(turned, lengths, rtol=1e-12)
