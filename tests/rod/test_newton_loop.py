"""The compiled Newton loop (:func:`paperfold.rod._kernels.newton_loop`) against the Python loop of
:func:`paperfold.rod.statics.solve_equilibrium`: every solve of the rod's own cases (paths, clamps, the hanging
strip and its load stepping, failures) run through both from the same start gives the same verdict and the same
converged state; with the same arithmetic (the compiled Cholesky and turned trial in the Python loop), the same
iterates to the bit."""

import numpy as np
import pytest

from paperfold.rod import Constraints, RodModel, SolverOptions, _kernels, cantilever, clamp, pin, solve_path, statics
from paperfold.rod.cantilever import hanging_strip_model, solve_hanging_strip

#: converged states agree to this (relative to the rod's extent)
RTOL = 1e-10


def _compiled(model, constraints, q0, options=SolverOptions(), _system=None):
    """One solve through the compiled loop, turned trial first (the free rod's order)."""
    constraints = constraints.normalised(model.n_nodes)
    system = _system or statics._System(model, constraints.nodes)
    tol, xtol, e_scale = statics.tolerances(model, options)
    q = constraints.apply(np.asarray(q0, dtype=float))
    noise = _kernels.roundoff_noise(q, model.ks, model.dl)
    empty = np.zeros(0)
    q, energy, grad, res, converged, it, state, strain, evals = _kernels.newton_loop(
        q, model.dl, model.ks, model._kb_nodes, model.node_weights, empty, empty, empty, False, 0.0, 0.0,
        np.zeros((0, 2)), system.band.ab, system.mask, system.free, tol, xtol, noise, e_scale, options.max_iter,
        options.armijo, options.min_step, True)
    return statics.kernel_equilibrium(q, constraints, converged, it, state, strain, energy, grad, res, options,
                                      tol)


def _same_arithmetic(monkeypatch):
    """The Python loop with the compiled loop's banded Cholesky and turned trial (its arithmetic to the bit)."""
    from scipy.linalg import LinAlgError

    def factor(self, shift):
        out = np.empty_like(self.band.ab)
        if not _kernels._band_cholesky(self.band.ab, self.mask, self.free, shift, out):
            raise LinAlgError("not positive definite")
        return out

    def trial(q, d, step, c):
        free = np.ones(q.size, dtype=bool)
        free[2 * c.nodes] = False
        free[2 * c.nodes + 1] = False
        return _kernels.polar_trial(q, d, step, free)

    monkeypatch.setattr(statics._System, "factor", factor)
    monkeypatch.setattr(statics, "_cho_solve", lambda chol, b: _kernels._band_solve(chol, b))
    monkeypatch.setattr(statics, "_polar_trial", trial)


@pytest.fixture
def compared(monkeypatch):
    """Every ``solve_equilibrium`` of the case also run, from the same start, through the compiled loop and
    through the Python loop with the compiled loop's arithmetic: ``(python, compiled, python same arithmetic)``."""
    python_loop = statics.solve_equilibrium
    triples = []

    def all_three(model, constraints, q0, options=SolverOptions(), _system=None):
        ours = _compiled(model, constraints, q0, options)  # its own Hessian buffer: the path's stays as it was
        with monkeypatch.context() as m:
            _same_arithmetic(m)
            same = python_loop(model, constraints, q0, options)
        ref = python_loop(model, constraints, q0, options, _system)
        triples.append((ref, ours, same))
        return ref

    monkeypatch.setattr(statics, "solve_equilibrium", all_three)
    monkeypatch.setattr(cantilever, "solve_equilibrium", all_three)
    return triples


def _check(triples):
    """The compiled loop is the Python loop's algorithm: bit for bit with the same arithmetic. With LAPACK's
    Cholesky and NumPy's trial it gives the same verdicts and converged states; only where a solve starts far
    from its equilibrium can round-off decide a line search and so the iterations (one solve in the cases); the
    iterate where a solve stops unconverged is not pinned by the equations (its Newton steps solve the stiff,
    ill-conditioned system, ``k_s / k_b`` ~ 1e6, whose round-off the two Cholesky factorisations round
    differently), so only the verdicts are compared there."""
    assert triples
    same_iterations = 0
    for ref, ours, same in triples:
        np.testing.assert_array_equal(ours.q, same.q)
        assert (ours.iterations, ours.converged, ours.physical, ours.message) == (
            same.iterations, same.converged, same.physical, same.message)
        assert ours.converged == ref.converged and ours.physical == ref.physical
        same_iterations += ours.iterations == ref.iterations
        if ref.converged:
            np.testing.assert_allclose(ours.q, ref.q, rtol=0, atol=RTOL * np.max(np.abs(ref.q)))
            np.testing.assert_allclose(ours.reactions, ref.reactions, rtol=0,
                                       atol=1e-6 * max(np.max(np.abs(ref.reactions)), 1.0))
            assert ours.energy == pytest.approx(ref.energy, rel=1e-9, abs=1e-12)
    assert same_iterations >= len(triples) - max(1, len(triples) // 20)


def _clamped(length, n):
    m = hanging_strip_model(length, n)
    dl = m.dl
    return m, Constraints([0, 1], [[-dl / 2, 0], [dl / 2, 0]]), m.straight(start=(-dl / 2, 0))


@pytest.mark.parametrize("end", [(1.5, 1.2), (2.4, -0.8)])
def test_clamped_pinned_paths(compared, end):
    m, c, q = _clamped(3.0, 100)
    path = [c + pin(100, q[-1] + t * (np.asarray(end) - q[-1])) for t in np.linspace(0, 1, 31)]
    res = solve_path(m, path, q)
    assert all(r.success for r in res)
    _check(compared)


def test_moving_pinned_end(compared):
    m, c, q = _clamped(2.0, 100)
    path = [c + pin(100, q[-1] + t * (np.array([1.2, 1.0]) - q[-1])) for t in np.linspace(0, 1, 31)]
    path += [c + pin(100, (1.2 + 0.2 * np.sin(t), 1.0 - 0.1 * t)) for t in np.linspace(0, 1, 51)]
    solve_path(m, path, q)
    _check(compared)


def test_clamped_clamped_stretched_and_unconverged(compared):
    span, n = 1.0, 200
    dl = span / (n - 1)
    m = RodModel.uniform(span + dl, n, ks=1e9, kb=200.0, weight_per_length=1.0)
    c = clamp(0, (-dl / 2, 0), (1, 0), dl) + clamp(-1, (span + dl / 2, 0), (-1, 0), dl)
    statics.solve_equilibrium(m, c, m.straight(start=(-dl / 2, 0)))
    m2 = RodModel.uniform(1.0, 50, ks=1e4, kb=2.0, weight_per_length=1.0)
    statics.solve_equilibrium(m2, pin(0, (0, 0)) + pin(-1, (1.05, 0)), m2.straight())
    m3, c3, q3 = _clamped(3.0, 100)
    statics.solve_equilibrium(m3, c3, q3, SolverOptions(max_iter=2))
    _check(compared)


@pytest.mark.parametrize("length", [1.0, 3.0, 6.0, 15.0])
def test_hanging_strip_and_its_load_stepping(compared, length):
    solve_hanging_strip(length, 120)
    _check(compared)
