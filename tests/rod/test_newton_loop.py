"""The compiled Newton loop of :func:`paperfold.rod.statics.solve_equilibrium`
(:func:`paperfold.rod._kernels.newton_loop`) against the same loop written in Python and NumPy: every solve of
the rod's own cases (paths, clamps, the hanging
strip and its load stepping, failures) run through both from the same start gives the same verdict and the same
converged state; with the same arithmetic (the compiled Cholesky and turned trial in the Python loop), the same
iterates to round-off."""

import numpy as np
import pytest
from scipy.linalg import LinAlgError
from scipy.linalg.lapack import dpbtrs

from paperfold.rod import _kernels, cantilever, continuation, statics
from paperfold.rod.cantilever import hanging_strip_model, solve_hanging_strip
from paperfold.rod.model import Constraints, RodModel, clamp, pin
from paperfold.rod.statics import SolverOptions, solve_path

#: converged states agree to this (relative to the rod's extent)
RTOL = 1e-10


def _lapack_factor(system, shift):
    """The free-DOF Hessian's banded Cholesky factor with LAPACK (:meth:`paperfold.rod.statics.System.factor`)."""
    return system.factor(shift), lambda chol, b: dpbtrs(chol, b, lower=0)[0]


def _compiled_factor(system, shift):
    """The same with the compiled loop's banded Cholesky."""
    out = np.empty_like(system.band.ab)
    if not _kernels._band_cholesky(system.band.ab, system.mask, system.free, shift, out):
        raise LinAlgError("not positive definite")
    return out, _kernels._band_solve


def _compiled_polar_trial(q, d, step, c):
    free = np.ones(q.size, dtype=bool)
    free[2 * c.nodes] = False
    free[2 * c.nodes + 1] = False
    return _kernels.polar_trial(q, d, step, free)


def _python_loop(model, constraints, q0, options=SolverOptions(), factor=_lapack_factor,
                 polar=continuation.polar_predictor_numpy):
    """The free rod's Newton loop written in Python and NumPy (the reference): the turned trial from the full step
    down, then the plain one, with ``factor``'s Cholesky and ``polar``'s turned trial."""
    constraints = constraints.normalised(model.n_nodes)
    system = statics.System(model, constraints.nodes)
    free = system.free
    tol, xtol, e_scale = statics.tolerances(model, options)
    q = constraints.apply(q0)
    noise = _kernels.roundoff_noise(q, model.ks, model.dl)
    it, prev_dnorm, state = 0, 0.0, _kernels.NEWTON_MAXITER
    energy, grad = model.evaluate(q, system.band)
    res = statics.residual(grad, free)
    converged = res <= tol
    e_roundoff = 1e3 * np.finfo(float).eps * (abs(energy) + e_scale)
    shift_floor = 1e-12 * float(np.max(np.abs(system.band.ab[-1]))) + 1e-300
    trials = (polar, lambda q, d, step, c: q + step * d)
    while not converged and it < options.max_iter:
        it += 1
        shift = 0.0
        for _ in range(60):
            try:
                chol, solve = factor(system, shift)
                break
            except LinAlgError:
                shift = max(10.0 * shift, shift_floor * 1e6)
        else:
            state = _kernels.NEWTON_HESSIAN
            break
        g = grad.ravel() * free
        d = -solve(chol, g)
        dnorm = float(np.max(np.abs(d)))
        if shift == 0.0 and res <= noise and dnorm <= xtol:
            q = q + d.reshape(q.shape)
            energy, grad = model.evaluate(q, system.band)
            res = statics.residual(grad, free)
            converged = True
            break
        slope = float(g @ d)
        d2 = d.reshape(q.shape)
        accepted = False
        for trial in trials:
            step = 1.0
            while step >= options.min_step:
                qn = trial(q, d2, step, constraints)
                with np.errstate(all="ignore"):
                    en, gn = model.evaluate(qn, system.band if step == 1.0 else None)
                if np.isfinite(en):
                    rn = statics.residual(gn, free)
                    newton_ok = shift == 0.0 and step == 1.0 and rn < 0.5 * res and en <= energy + e_roundoff
                    if en <= energy + options.armijo * step * slope or newton_ok:
                        accepted = True
                        break
                step *= 0.5
            if accepted:
                break
        if not accepted:
            state = _kernels.NEWTON_LINESEARCH
            break
        if step != 1.0:
            en, gn = model.evaluate(qn, system.band)
            rn = statics.residual(gn, free)
        q, energy, grad, res = qn, en, gn, rn
        converged = res <= tol
        if shift == 0.0 and step == 1.0:
            if prev_dnorm and res <= noise and dnorm * dnorm * (dnorm / prev_dnorm**2) <= xtol:
                converged = True
            prev_dnorm = dnorm
        else:
            prev_dnorm = 0.0
    if converged:
        state = _kernels.NEWTON_DONE
    return statics.kernel_equilibrium(q, constraints, converged, it, state, model.max_strain(q), energy, grad, res,
                                      options, tol)


@pytest.fixture
def compared(monkeypatch):
    """Every ``solve_equilibrium`` of the case (the compiled loop) also run, from the same start, through the
    Python loop and through the Python loop with the compiled loop's arithmetic:
    ``(python, compiled, python with the same arithmetic)``."""
    compiled_loop = statics.solve_equilibrium
    triples = []

    def all_three(model, constraints, q0, options=SolverOptions(), _system=None):
        ours = compiled_loop(model, constraints, q0, options, _system)
        ref = _python_loop(model, constraints, q0, options)
        same = _python_loop(model, constraints, q0, options, _compiled_factor, _compiled_polar_trial)
        triples.append((ref, ours, same))
        return ref  # the case goes on from the reference's answer: every start is the Python loop's

    monkeypatch.setattr(statics, "solve_equilibrium", all_three)
    monkeypatch.setattr(cantilever, "solve_equilibrium", all_three)
    return triples


def _check(triples):
    """The compiled loop is the Python loop's algorithm: the same iterates to round-off with the same arithmetic (in
    all but at most one solve, where a knife-edge line search may go the other way). With LAPACK's
    Cholesky and NumPy's trial it gives the same verdicts and converged states; only where a solve starts far
    from its equilibrium can round-off decide a line search and so the iterations (one or two solves in the cases,
    by the CPU's SIMD path); the
    iterate where a solve stops unconverged is not pinned by the equations (its Newton steps solve the stiff,
    ill-conditioned system, ``k_s / k_b`` ~ 1e6, whose round-off the two Cholesky factorisations round
    differently), so only the verdicts are compared there."""
    assert triples
    same_iterations = same_steps = 0
    for ref, ours, same in triples:
        # the compiled loop and the Python loop with its arithmetic: every iterate is made by the same kernels, but
        # the Python loop's line-search slope is NumPy's BLAS dot product (its own kernel on each CPU), so a knife-edge
        # Armijo test may go the other way in a solve; where the steps are the same, so are the iterates, to a few
        # ULPs of the rod's extent (the kernels' arithmetic is the same; the test allows no more than round-off)
        assert (ours.converged, ours.physical) == (same.converged, same.physical)
        if ours.iterations == same.iterations:
            same_steps += 1
            np.testing.assert_allclose(ours.q, same.q, rtol=0, atol=4 * np.finfo(float).eps * np.max(np.abs(same.q)))
            assert ours.message == same.message
        assert ours.converged == ref.converged and ours.physical == ref.physical
        same_iterations += ours.iterations == ref.iterations
        if ref.converged:
            np.testing.assert_allclose(ours.q, ref.q, rtol=0, atol=RTOL * np.max(np.abs(ref.q)))
            np.testing.assert_allclose(ours.reactions, ref.reactions, rtol=0,
                                       atol=1e-6 * max(np.max(np.abs(ref.reactions)), 1.0))
            assert ours.energy == pytest.approx(ref.energy, rel=1e-9, abs=1e-12)
    assert same_steps >= len(triples) - max(1, len(triples) // 50)
    assert same_iterations >= len(triples) - max(2, len(triples) // 20)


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


def _random_rod(seed, n=40):
    """A wavy rod of ``n`` nodes with a friction anchor, weights and a viscous reference near it."""
    rng = np.random.default_rng(seed)
    model = hanging_strip_model(1.5, n - 1)
    q = model.straight() + 0.2 * model.dl * rng.normal(size=(n, 2))
    anchor = q[:, 0] + 1e-7 * rng.normal(size=n)
    weight = np.where(rng.random(n) < 0.5, rng.random(n), 0.0)
    sign = rng.choice([-1.0, 0.0, 1.0], size=n)
    ref = q + 1e-3 * rng.normal(size=q.shape)
    return model, q, anchor, weight, sign, ref


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("hess", [False, True])
def test_evaluation_into_buffers_is_the_allocating_one(smooth, hess):
    """The Newton loop's evaluation into its buffers (``_total_into``) computes what ``_total`` does (energy,
    gradient and Hessian, with friction and a viscous term), whatever the buffers held before."""
    model, q, anchor, weight, sign, ref = _random_rod(3)
    args = (q, model.dl, model.ks, model._kb_nodes, model.node_weights, anchor, weight, sign, smooth, 1e-7, 0.3, ref)
    ab = np.zeros((model.bandwidth + 1, model.n_dof))
    e, g = _kernels._total(*args, ab, hess)
    ab2 = np.full_like(ab, np.nan) if hess else ab.copy()
    g2 = np.full_like(q, np.nan)
    e2 = _kernels._total_into(*args, ab2, hess, g2, _kernels._Workspace(len(q)))
    np.testing.assert_allclose(e2, e, rtol=1e-15)
    np.testing.assert_allclose(g2, g, rtol=1e-15, atol=1e-15 * np.max(np.abs(g)))
    np.testing.assert_allclose(ab2, ab, rtol=1e-15, atol=1e-15 * np.max(np.abs(ab)))


def test_turned_trial_into_buffers_is_the_allocating_one():
    """``polar_trial_into`` (scratch arrays given, the trial point overwritten) gives ``polar_trial``'s point, with
    held heights inside the rod, at its start and none at all."""
    model, q, *_ = _random_rod(4)
    n = len(q)
    d = 0.05 * model.dl * np.random.default_rng(5).normal(size=q.shape)
    for held in ([0, 7, 8, 20, n - 1], [10, 25], []):
        free = np.ones(2 * n, dtype=bool)
        free[2 * np.asarray(held, dtype=int) + 1] = False
        qn = np.full_like(q, np.nan)
        _kernels.polar_trial_into(q, d, 0.5, free, qn, *(np.full(n, np.nan) for _ in range(4)))
        np.testing.assert_allclose(qn, _kernels.polar_trial(q, d, 0.5, free), rtol=1e-15, atol=1e-15)


def test_newton_loop_leaves_its_start_and_repeats_itself():
    """The loop works in its own buffers: its starting point is left as it was, and the same solve twice gives the
    same bits (answer, gradient, counts)."""
    model, q, *_ = _random_rod(6)
    c = clamp(0, (0.0, 0.0), (1.0, 0.0), model.dl)
    system = statics.System(model, c.normalised(model.n_nodes).nodes)
    q0 = np.ascontiguousarray(c.apply(model.straight()))
    start = q0.copy()
    tol, xtol, e_scale = statics.tolerances(model, SolverOptions())
    empty = np.zeros(0)
    runs = [_kernels.newton_loop(q0, model.dl, model.ks, model._kb_nodes, model.node_weights, empty, empty, empty,
                                 False, 0.0, 0.0, _kernels.NO_REF, system.band.ab, system.mask, system.free, tol, xtol,
                                 _kernels.roundoff_noise(q0, model.ks, model.dl), e_scale, 50, 1e-4, 1e-10, True)
            for _ in range(2)]
    assert np.array_equal(q0, start)
    assert runs[0][4] and runs[0][5] > 1  # converged, in several iterations
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
