"""The compiled bordered Newton solve of a grip line (:mod:`paperfold.rod._continuation_kernels`) against the same
iteration in NumPy and LAPACK (:func:`paperfold.rod.continuation.solve_augmented_numpy`): the same verdicts,
iteration counts and answers; and its parts (banded LU, polar predictor, unwrapped angles) against their
NumPy / SciPy counterparts."""

import numpy as np
import pytest
from scipy.linalg import solve_banded

from paperfold.manifold import sampling as sm
from paperfold.rod import _continuation_kernels as ck
from paperfold.rod import continuation
from paperfold.rod.statics import SolverOptions

CFG = sm.SampleConfig(min_edges=80, dl=0.05)


@pytest.fixture(scope="module")
def chain():
    """A short family of ls = 2 traced by the sampler: consecutive equilibria."""
    fam = sm.trace_family(2.0, CFG)
    assert len(fam.states) > 10
    return fam


def _grip_problems(fam):
    """Grip lines from each state towards the next one's grip, with the sampler's secant polar predictor."""
    model = sm.suspended_model(fam.ls, CFG)
    out = []
    for a, b, c in zip(fam.states[:-2], fam.states[1:-1], fam.states[2:]):
        t = (c.grip - b.grip) / np.linalg.norm(c.grip - b.grip)
        for h in (0.5, 1.0, 2.0):  # the family's step, and a short and a long one
            pred = b.grip + h * np.linalg.norm(c.grip - b.grip) * t
            line = sm._grip_line(fam.ls, CFG, pred, np.array([-t[1], t[0]]), model)
            d = (b.q - a.q) * h
            out.append((line, continuation.polar_predictor_numpy(b.q, d, 1.0, line.constraints(0.0))))
    return out


def test_compiled_grip_line_solve_is_the_numpy_iteration(chain):
    opts = SolverOptions(rtol=CFG.rtol, xtol=1e-8, max_iter=CFG.max_iter)
    problems = _grip_problems(chain)
    same_iterations = 0
    for line, guess in problems:
        a = continuation.solve_augmented(line, 0.0, guess, sm.Z2, opts, lambda mu: chain.ls)
        b = continuation.solve_augmented_numpy(line, 0.0, guess, sm.Z2, opts, lambda mu: chain.ls)
        # two implementations (compiled LU against LAPACK's, each CPU's SIMD path in NumPy): the same verdict, and
        # the same iteration count but where round-off decides whether one more Newton step is needed
        assert a.converged == b.converged and abs(a.iterations - b.iterations) <= 1
        same_iterations += a.iterations == b.iterations
        # to round-off after the same steps; one step more or less moves the answer by less than xtol
        tol = 1e-12 if a.iterations == b.iterations else opts.xtol
        assert abs(a.mu - b.mu) <= tol * chain.ls
        assert np.max(np.abs(a.q - b.q)) <= tol * chain.ls
        if a.iterations == b.iterations:
            assert np.max(np.abs(a.grad - b.grad)) <= 1e-6 * np.max(np.abs(b.grad))
            assert a.residual_norm == pytest.approx(b.residual_norm, rel=1e-6, abs=1e-9)
    assert same_iterations >= len(problems) - max(2, len(problems) // 20)
    assert sum(a.converged for a in (continuation.solve_augmented(ln, 0.0, g, sm.Z2, opts) for ln, g in problems))


def test_a_failed_solve_fails_in_both():
    """A guess far off the family (the grip pulled past the rod's length): neither converges."""
    ls = 2.0
    model = sm.suspended_model(ls, CFG)
    q = sm.seed_state(ls, CFG)
    line = sm._grip_line(ls, CFG, np.array([ls + 2.5 * ls, 0.5]), np.array([0.0, 1.0]), model)
    opts = SolverOptions(rtol=CFG.rtol, xtol=1e-8, max_iter=CFG.max_iter)
    a = continuation.solve_augmented(line, 0.0, q, sm.Z2, opts, lambda mu: ls)
    b = continuation.solve_augmented_numpy(line, 0.0, q, sm.Z2, opts, lambda mu: ls)
    assert not a.converged and not b.converged
    # two implementations: where the iteration gives up may move by one step with round-off
    assert abs(a.iterations - b.iterations) <= 1


def test_band_lu_solves_like_lapack():
    rng = np.random.default_rng(3)
    u = ck.BAND
    n = 60
    ab = rng.normal(size=(u + 1, n))  # a symmetric indefinite band (upper storage), some DOFs fixed
    free = np.ones(n, dtype=bool)
    free[[0, 1, 7, n - 2, n - 1]] = False
    from paperfold.rod._kernels import band_mask

    mask = band_mask(free, np.zeros(ab.shape, dtype=bool))
    lu = np.empty((n, 3 * u + 1))
    ck.general_band(ab, mask, free, lu)
    dense = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - 2 * u), min(n, j + u + 1)):
            dense[i, j] = lu[j, 2 * u + i - j]
    ref_band = continuation.general_band(_System(ab, mask, free))
    ref_dense = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - u), min(n, j + u + 1)):
            ref_dense[i, j] = ref_band[u + i - j, j]
    # copies and a boolean mask, no arithmetic: equal to the last bit in both implementations on any CPU
    assert np.array_equal(dense, ref_dense)
    b = rng.normal(size=(n, 2))
    ipiv = np.empty(n, dtype=np.int64)
    assert ck.band_lu_factor(lu, ipiv) == 0
    assert np.any(ipiv != np.arange(n))  # it pivots
    x = b.copy()
    ck.band_lu_solve(lu, ipiv, x)
    ref = solve_banded((u, u), ref_band, b)
    assert np.allclose(x, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))
    assert np.allclose(ref_dense @ x, b, atol=1e-10)


class _Band:
    def __init__(self, ab):
        self.ab, self.u, self.n = ab, ab.shape[0] - 1, ab.shape[1]


class _System:
    """What :func:`paperfold.rod.continuation.general_band` reads of a :class:`paperfold.rod.statics.System`."""

    def __init__(self, ab, mask, free):
        self.band, self.mask, self.free = _Band(ab), mask, free


@pytest.mark.parametrize("nodes", [[0, 1, -1], [3, -1], [5], []])
def test_compiled_polar_predictor_is_the_numpy_one(chain, nodes):
    a, b = chain.states[3], chain.states[4]
    d = b.q - a.q
    n = len(b.q)
    pos = b.q[nodes] + np.array([0.01, -0.02]) if nodes else np.zeros((0, 2))
    c = continuation.Constraints(nodes, pos)
    fast = continuation.polar_predictor(a.q, d, 0.8, c)
    ref = continuation.polar_predictor_numpy(a.q, d, 0.8, c)
    assert np.max(np.abs(fast - ref)) <= 1e-13 * chain.ls
    if nodes:
        assert np.array_equal(fast[np.mod(nodes, n)], pos)


def test_unwrapped_angle_range_is_numpy_unwrap():
    t = np.linspace(0.0, 5.0 * np.pi, 301)  # two and a half turns, both ways
    for sign in (1.0, -1.0):
        q = np.stack([np.cos(sign * t), np.sin(sign * t)], axis=1) * (1.0 + 0.1 * t[:, None])
        e = np.diff(q, axis=0)
        th = np.unwrap(np.arctan2(e[:, 1], e[:, 0]))
        th0, lo, hi = continuation.unwrapped_angle_range(q)
        # the compiled kernel's atan2 (libm) against NumPy's arctan2 (its own SIMD path on some CPUs, a few ULPs
        # apart): the same angles to round-off, the same 2 pi corrections
        np.testing.assert_allclose((th0, lo, hi), (th[0], th.min(), th.max()), rtol=1e-14, atol=1e-14)


def test_margins_are_the_tangent_angles(chain):
    for st in chain.states:
        th = st.tangent_angles()
        # the compiled margins against NumPy's angles: two implementations, equal to round-off (SIMD paths differ
        # between CPUs)
        np.testing.assert_allclose(st.margins, (st.q[2:, 1].min(), th.min(), th.max()), rtol=1e-14, atol=1e-14)


def _length_problems(fam):
    """Moves of l_s at a fixed grip (the sampler's and the path verification's free-length solves): from each
    state to grips a short way off its own, along and across the family."""
    out = []
    for a, b in zip(fam.states[:-1:3], fam.states[1::3]):
        n = len(a.q) - 2
        for h in (0.5, 1.0, 2.0):
            out.append((sm._free_length(a.grip + h * (b.grip - a.grip), CFG, n), a))
        out.append((sm._free_length(a.grip + 0.02 * np.array([1.0, -1.0]), CFG, n), a))
    return out


def test_the_scaled_rod_is_the_suspended_region():
    """ScaledRod's rod and constraints at any l_s are suspended_model's and the sampler's (to 2 ulps)."""
    grip = np.array([0.9, 0.55])
    for ls, n in ((1.3, 104), (2.7777, 223)):
        p = sm._free_length(grip, CFG, n)
        a, b = p.model(ls), sm.suspended_model(ls, CFG, n)
        assert isinstance(p, continuation.ScaledRod)
        assert a.n_edges == b.n_edges and a.kb == b.kb and a.ks == b.ks
        np.testing.assert_array_max_ulp(a.dl, b.dl, maxulp=2)
        np.testing.assert_array_max_ulp(a.node_weights, b.node_weights, maxulp=2)
        c = sm._constraints(ls, ls / n, grip)
        assert np.array_equal(p.constraints(ls).nodes, c.nodes)
        np.testing.assert_array_max_ulp(p.constraints(ls).positions, c.positions, maxulp=2)


def test_compiled_free_length_solve_is_the_numpy_iteration(chain):
    opts = SolverOptions(rtol=CFG.rtol, xtol=1e-8, max_iter=CFG.max_iter)
    problems = _length_problems(chain)
    verdicts = []
    for prob, st in problems:
        a = continuation.solve_augmented(prob, st.ls, st.q, sm.Z2, opts, lambda mu: mu)
        b = continuation.solve_augmented_numpy(prob, st.ls, st.q, sm.Z2, opts, lambda mu: mu)
        assert a.converged == b.converged and a.iterations == b.iterations
        assert abs(a.mu - b.mu) <= 1e-12 * st.ls
        assert np.max(np.abs(a.q - b.q)) <= 1e-12 * st.ls
        assert np.max(np.abs(a.grad - b.grad)) <= 1e-6 * np.max(np.abs(b.grad))
        assert a.residual_norm == pytest.approx(b.residual_norm, rel=1e-6, abs=1e-9)
        verdicts.append(a.converged)
    assert any(verdicts)


def test_a_free_length_solve_runs_compiled(chain, monkeypatch):
    """solve_augmented of the sampler's free-length problem takes the compiled kernel, not the NumPy loop."""
    opts = SolverOptions(rtol=CFG.rtol, xtol=1e-8, max_iter=CFG.max_iter)
    prob, st = _length_problems(chain)[0]
    expected = continuation.solve_augmented_numpy(prob, st.ls, st.q, sm.Z2, opts, lambda mu: mu)

    def refuse(*args, **kwargs):
        raise AssertionError("the NumPy loop ran")

    monkeypatch.setattr(continuation, "solve_augmented_numpy", refuse)
    got = continuation.solve_augmented(prob, st.ls, st.q, sm.Z2, opts, lambda mu: mu)
    assert got.converged == expected.converged and abs(got.mu - expected.mu) <= 1e-12 * st.ls


def test_the_numpy_loop_solves_like_solve_banded(chain):
    """The NumPy loop's factor-once solve of its two right-hand sides is scipy's solve_banded's (to round-off)."""
    from paperfold.rod.statics import System

    st = chain.states[len(chain.states) // 2]
    model = sm.suspended_model(chain.ls, CFG, len(st.q) - 2)
    system = System(model, np.array([0, 1, len(st.q) - 1]))
    model.evaluate(st.q, system.band)
    rng = np.random.default_rng(3)
    g, col = (rng.standard_normal(system.band.n) * system.free for _ in range(2))
    want = solve_banded((5, 5), continuation.general_band(system), np.stack([g, col], axis=1))
    got = continuation._band_solve(system, g, col)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.max(np.abs(want)))
