"""Continuation of rod equilibria in one extra unknown: a bordered Newton system.

A rod under constraints that depend on a parameter ``mu`` (the grip moved along a line, the rod's rest length)
gets one extra equation, ``q[dof] = 0`` for one coordinate ``dof``, and ``mu`` as its extra unknown. Along a
family of equilibria that makes each point a well-posed solve (pseudo-arclength continuation when ``mu`` moves
the grip normal to the family's tangent). The equilibria need not be energy minima of the problem with ``mu``
fixed, so the linear systems are banded LU solves, not the Cholesky factors of the Newton loop; the force and
position tolerances are the loop's (:func:`paperfold.rod.statics.tolerances`' ``rtol`` and ``xtol``).

A :class:`GripLine` on a rod with only its own three energies is solved by the compiled kernel
(:func:`paperfold.rod._continuation_kernels.grip_line_solve`, the force-manifold sampler's hot loop), a
:class:`ScaledRod` (the suspended region's length moved at a fixed grip: the sampler's and the path verification's
second move) by :func:`paperfold.rod._continuation_kernels.scaled_rod_solve`; every other problem by the same
iteration in NumPy (:func:`solve_augmented_numpy`, also the kernels' reference).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np
from scipy.linalg import LinAlgError, solve_banded

from paperfold.rod import _continuation_kernels
from paperfold.rod.model import Constraints, RodModel
from paperfold.rod.statics import SolverOptions, System, band_matvec, residual, tolerances

_EPS = float(np.finfo(float).eps)

#: ``(theta_0, theta_min, theta_max)`` [rad] of a shape's edge angles unwrapped as ``np.unwrap`` does (compiled)
unwrapped_angle_range = _continuation_kernels.unwrapped_angle_range

__all__ = ["Augmented", "ContinuationProblem", "FreeLength", "GripLine", "family_tangent", "general_band",
           "polar_predictor", "polar_predictor_numpy", "ScaledRod", "solve_augmented", "solve_augmented_numpy",
           "unwrapped_angle_range"]


class ContinuationProblem(Protocol):
    """How the rod and its constraints depend on the extra unknown ``mu``."""

    def model(self, mu: float) -> RodModel: ...

    def constraints(self, mu: float) -> Constraints: ...

    def column(self, q: np.ndarray, mu: float, model: RodModel, band) -> np.ndarray:
        """``d grad / d mu`` (flat) at ``q`` with the free nodes held; ``band`` holds the Hessian at ``q``."""
        ...


class GripLine:
    """Extra unknown ``mu`` = offset of the grip (the last node) along ``direction`` from ``point``; the rod and
    its other constraints fixed (``constraints(grip)`` builds them all)."""

    def __init__(self, model: RodModel, constraints: Callable[[np.ndarray], Constraints], point, direction):
        self._model = model
        self._constraints = constraints
        self.point = np.asarray(point, dtype=float)
        self.direction = np.asarray(direction, dtype=float)
        self._last: tuple[float, Constraints] | None = None

    def model(self, mu: float) -> RodModel:
        return self._model

    def constraints(self, mu: float) -> Constraints:
        """The constraints with the grip at ``point + mu direction`` (the last ``mu``'s kept: a predictor and
        the solve after it ask for the same)."""
        if self._last is None or self._last[0] != mu:
            self._last = (mu, self._constraints(self.point + mu * self.direction))
        return self._last[1]

    def column(self, q, mu, model, band) -> np.ndarray:
        """The Hessian's grip columns times the direction (exact)."""
        v = np.zeros(q.size)
        v[-2:] = self.direction
        return band_matvec(band, v)


class FreeLength:
    """Extra unknown ``mu`` = a length the rod itself depends on (its rest length, weights, constraints: built
    by ``model(mu)`` and ``constraints(mu)``, with the same node count for every ``mu``)."""

    def __init__(self, model: Callable[[float], RodModel], constraints: Callable[[float], Constraints]):
        self._model = model
        self._constraints = constraints

    def model(self, mu: float) -> RodModel:
        return self._model(mu)

    def constraints(self, mu: float) -> Constraints:
        return self._constraints(mu)

    def column(self, q, mu, model, band) -> np.ndarray:
        """Central difference in ``mu`` (the rod's rest length, weights and constraints all change)."""
        h = 1e-5 * mu
        out = []
        for m in (mu + h, mu - h):
            out.append(self.model(m).evaluate(self.constraints(m).apply(q))[1].ravel())
        return (out[0] - out[1]) / (2 * h)


class ScaledRod(FreeLength):
    """A :class:`FreeLength` whose rod is one of fixed ``n_edges`` and stiffnesses, scaled by ``mu``: edge length
    ``dl = mu / divisor``, node weights ``(weight_per_length dl) weight_factors`` and the constrained ``nodes`` at
    ``(base + per_mu mu) + per_dl dl`` (``(k, 2)`` arrays each). :func:`solve_augmented` solves it compiled
    (:func:`paperfold.rod._continuation_kernels.scaled_rod_solve`, the NumPy loop's arithmetic); :meth:`model`
    and :meth:`constraints` build the same rod and constraints for the NumPy loop and the callers."""

    def __init__(self, n_edges: int, divisor: float, ks: float, kb: float, weight_per_length: float,
                 weight_factors, nodes, base, per_mu, per_dl):
        self.n_edges = int(n_edges)
        self.divisor = float(divisor)
        self.ks, self.kb, self.weight_per_length = float(ks), float(kb), float(weight_per_length)
        self.weight_factors = np.ascontiguousarray(weight_factors, dtype=float)
        if self.weight_factors.shape != (self.n_edges + 1,):
            raise ValueError(f"weight_factors must have {self.n_edges + 1} entries, got {self.weight_factors.shape}")
        self.nodes = np.asarray(nodes, dtype=int).reshape(-1)
        self.base, self.per_mu, self.per_dl = (np.ascontiguousarray(np.reshape(a, (-1, 2)), dtype=float)
                                               for a in (base, per_mu, per_dl))
        if not len(self.nodes) == len(self.base) == len(self.per_mu) == len(self.per_dl):
            raise ValueError("nodes, base, per_mu and per_dl must have one entry per constrained node")
        super().__init__(self._model, self._constraints)

    def _model(self, mu: float) -> RodModel:
        dl = mu / self.divisor
        return RodModel(n_edges=self.n_edges, dl=dl, ks=self.ks, kb=self.kb,
                        node_weights=(self.weight_per_length * dl) * self.weight_factors)

    def _constraints(self, mu: float) -> Constraints:
        dl = mu / self.divisor
        return Constraints(self.nodes, (self.base + self.per_mu * mu) + self.per_dl * dl)


class Augmented(NamedTuple):
    """The answer of :func:`solve_augmented`."""

    q: np.ndarray
    mu: float
    #: the energy's gradient at ``q``: the reactions at the constrained nodes
    grad: np.ndarray
    converged: bool
    iterations: int
    residual_norm: float


def general_band(system: System) -> np.ndarray:
    """The free-DOF Hessian (identity on fixed DOFs) in LAPACK general band storage for ``solve_banded``."""
    band = system.band
    u = band.u
    sym = band.ab * system.mask
    sym[-1, ~system.free] = 1.0
    n = band.n
    ab = np.zeros((2 * u + 1, n))
    ab[: u + 1] = sym  # upper triangle: ab[u + i - j, j] = H[i, j] for i <= j
    for k in range(1, u + 1):  # lower triangle from symmetry: ab[u + k, j] = H[j + k, j] = H[j, j + k]
        ab[u + k, : n - k] = sym[u - k, k:]
    return ab


def _band_solve(system: System, g: np.ndarray, col: np.ndarray) -> np.ndarray:
    """``solve_banded((u, u), general_band(system), np.stack([g, col], axis=1))``, the matrix factored once for
    both right-hand sides. At the rod's own bandwidth by the compiled LU
    (:func:`paperfold.rod._continuation_kernels.band_lu_factor` and ``band_lu_solve``: LAPACK's ``dgbtf2`` and
    ``dgbtrs`` written out, which agree with ``solve_banded`` to round-off and, on the x86-64 machines measured,
    to the last bit; SciPy's checks of its arguments cost more than a LAPACK solve of a few hundred DOFs);
    at any other by ``solve_banded``. Raises :class:`~scipy.linalg.LinAlgError` for a singular matrix, as
    ``solve_banded`` does."""
    band = system.band
    u, n = band.u, band.n
    if u != _continuation_kernels.BAND:
        return solve_banded((u, u), general_band(system), np.stack([g, col], axis=1), check_finite=False)
    lu = np.empty((n, 3 * u + 1))
    _continuation_kernels.general_band(band.ab, system.mask, system.free, lu)
    ipiv = np.empty(n, dtype=np.int64)
    if _continuation_kernels.band_lu_factor(lu, ipiv) != 0:
        raise LinAlgError("singular matrix")
    rhs = np.empty((n, 2))
    rhs[:, 0] = g
    rhs[:, 1] = col
    _continuation_kernels.band_lu_solve(lu, ipiv, rhs)
    return rhs


def solve_augmented(problem: ContinuationProblem, mu0: float, q0: np.ndarray, dof: int,
                    options: SolverOptions, length: Callable[[float], float] | None = None) -> Augmented:
    """Bordered Newton on ``(free DOFs, mu)`` with the extra equation ``q.ravel()[dof] = 0``.

    ``problem`` gives the rod and its constraints at ``mu`` and the column ``d grad / d mu``; it must be
    accurate: the augmented system's condition number is ~1e12 (stiff stretching), which amplifies a forward
    difference's error into a visibly wrong ``mu`` step. ``options``: ``rtol`` and ``xtol`` as in the Newton
    loop (:func:`paperfold.rod.statics.tolerances`), ``max_iter``, ``max_strain``; ``length(mu)`` (default: the
    rod's length) is the length ``xtol`` and the round-off floor of the answer's residual are relative to.

    A :class:`GripLine` on a rod without ``extra_terms`` runs compiled
    (:func:`paperfold.rod._continuation_kernels.grip_line_solve`); any other problem in NumPy
    (:func:`solve_augmented_numpy`). Both give the same answers to round-off.
    """
    if (isinstance(problem, GripLine) and not problem.model(mu0).extra_terms
            and problem.model(mu0).bandwidth == _continuation_kernels.BAND):
        return _solve_grip_line(problem, mu0, q0, dof, options, length)
    if isinstance(problem, ScaledRod):
        return _solve_scaled_rod(problem, mu0, q0, dof, options, length)
    return solve_augmented_numpy(problem, mu0, q0, dof, options, length)


def _rod_length(problem: ContinuationProblem) -> Callable[[float], float]:
    def length(mu: float) -> float:
        model = problem.model(mu)
        return model.n_edges * model.dl
    return length


def _residual_floor(model: RodModel, size: float) -> float:
    """The residual a converged answer may keep: a margin of the force scale for the round-off of the bordered
    LU solve, and the round-off floor of the stiff stretching over the rod's extent ``size`` (from the length
    and the unit of length, not from the node coordinates as in the Newton loop's floor: the answers' residuals
    lie between the two)."""
    return 1e-4 * model.force_scale + 1e3 * _EPS * model.ks * (size + 1.0) / model.dl


def _kernel_inputs(problem, model, options: SolverOptions, length: Callable[[float], float] | None, mu0: float,
                   q0: np.ndarray) -> tuple:
    """What a compiled solve of ``problem`` at ``mu0`` takes beside the rod: ``(tol, length, size, q0)``, the
    tolerance, the length function and its value at ``mu0``, ``q0`` contiguous and of the rod's shape."""
    tol, _, _ = tolerances(model, options)
    length = length or _rod_length(problem)
    size = float(length(mu0))
    q0 = np.ascontiguousarray(q0, dtype=float)
    if q0.shape != (model.n_nodes, 2):
        raise ValueError(f"q0 must have shape {(model.n_nodes, 2)}, got {q0.shape}")
    return tol, length, size, q0


def _solve_grip_line(problem: GripLine, mu0: float, q0: np.ndarray, dof: int, options: SolverOptions,
                     length: Callable[[float], float] | None) -> Augmented:
    """:func:`solve_augmented` of a :class:`GripLine` by the compiled kernel."""
    mu0 = float(mu0)
    model = problem.model(mu0)
    c = problem.constraints(mu0)
    c.check(model.n_nodes)
    nodes = np.mod(c.nodes, model.n_nodes)
    last = model.n_nodes - 1
    grip_k = np.flatnonzero(nodes == last)
    if not grip_k.size:
        raise ValueError(f"a GripLine's constraints must hold the last node ({last}), got nodes {c.nodes.tolist()}")
    tol, length, size, q0 = _kernel_inputs(problem, model, options, length, mu0, q0)
    q, mu, grad, converged, it, res, strain = _continuation_kernels.grip_line_solve(
        q0, model.dl, model.ks, model._kb_nodes, model.node_weights, nodes, c.positions,
        int(grip_k[0]), problem.point, problem.direction, mu0, int(dof), tol, options.xtol * size, size,
        int(options.max_iter))
    # a non-finite q has an infinite strain
    converged = converged and res <= _residual_floor(model, float(length(mu))) and strain <= options.max_strain
    return Augmented(q, float(mu), grad, bool(converged), int(it), float(res))


def _solve_scaled_rod(problem: ScaledRod, mu0: float, q0: np.ndarray, dof: int, options: SolverOptions,
                      length: Callable[[float], float] | None) -> Augmented:
    """:func:`solve_augmented` of a :class:`ScaledRod` by the compiled kernel."""
    mu0 = float(mu0)
    model = problem.model(mu0)
    tol, length, size, q0 = _kernel_inputs(problem, model, options, length, mu0, q0)
    problem.constraints(mu0).check(model.n_nodes)
    q, mu, grad, converged, it = _continuation_kernels.scaled_rod_solve(
        q0, problem.divisor, problem.ks, model._kb_nodes, problem.weight_per_length, problem.weight_factors,
        np.mod(problem.nodes, model.n_nodes), problem.base, problem.per_mu, problem.per_dl, mu0, int(dof), tol,
        options.xtol * size, size, int(options.max_iter))
    final = problem.model(float(mu))
    free = np.ones(q.size, dtype=bool)
    nodes = np.mod(problem.nodes, model.n_nodes)
    free[2 * nodes] = False
    free[2 * nodes + 1] = False
    res = residual(grad, free)
    converged = (converged and bool(np.all(np.isfinite(q))) and res <= _residual_floor(final, float(length(mu)))
                 and final.max_strain(q) <= options.max_strain)
    return Augmented(q, float(mu), grad, bool(converged), int(it), res)


def solve_augmented_numpy(problem: ContinuationProblem, mu0: float, q0: np.ndarray, dof: int,
                          options: SolverOptions, length: Callable[[float], float] | None = None) -> Augmented:
    """:func:`solve_augmented` in NumPy and LAPACK, for any :class:`ContinuationProblem` (the compiled
    kernel's reference)."""
    mu = float(mu0)
    model = problem.model(mu)
    c = problem.constraints(mu)
    system = System(model, c.nodes)
    system_nodes = c.nodes
    free = system.free
    tol, _, _ = tolerances(model, options)
    if length is None:
        length = _rod_length(problem)
    size = float(length(mu))
    xtol = options.xtol * size
    prev_step = 0.0
    q = c.apply(q0)
    converged = False
    it = 0
    for it in range(1, options.max_iter + 1):
        with np.errstate(all="ignore"):
            _, grad = model.evaluate(q, system.band)
        res = residual(grad, free)
        if res <= tol and abs(q.ravel()[dof]) <= 1e-5 * xtol:
            converged = True
            it -= 1
            break
        g = grad.ravel() * free
        col = problem.column(q, mu, model, system.band) * free
        try:
            sol = _band_solve(system, -g, col)
        except (LinAlgError, ValueError):
            break
        a, b = sol[:, 0], sol[:, 1]
        # H dq + col dmu = -g and q_dof + dq_dof = 0, with dq = a - b dmu
        dmu = (q.ravel()[dof] + a[dof]) / b[dof]
        dq_free = (a - b * dmu).reshape(q.shape)
        step_norm = max(float(np.max(np.abs(dq_free))), abs(dmu))
        if not (np.isfinite(dmu) and np.isfinite(step_norm)) or step_norm > 0.5 * size:
            break
        # The force residual of a stiff rod stalls at the round-off of the linear solve long before the
        # positions stop changing, so convergence is judged on the Newton correction: done once it, or
        # its quadratic-convergence forecast M |d|^2 (M from the last two corrections), is below xtol.
        forecast = step_norm**3 / prev_step**2 if prev_step else np.inf
        done = step_norm <= xtol or forecast <= xtol  # the force residual is checked after the loop
        prev_step = step_norm
        mu = mu + dmu
        new_model = problem.model(mu)
        c = problem.constraints(mu)
        # corrections after the shape predictor are small: a plain update, constrained nodes moved
        q = c.apply(q + dq_free)
        if new_model is not model:
            # a rod of the same size and bandwidth under the same nodes keeps the system (its Hessian is
            # written afresh by every evaluation)
            same = (new_model.n_dof == model.n_dof and new_model.bandwidth == model.bandwidth
                    and np.array_equal(c.nodes, system_nodes))
            model = new_model
            if same:
                system.model = model
            else:
                system = System(model, c.nodes)
                system_nodes = c.nodes
        if done:
            converged = True
            break
    with np.errstate(all="ignore"):
        _, grad = model.evaluate(q)
    res = residual(grad, free)
    floor = _residual_floor(model, float(length(mu)))
    converged = converged and bool(np.all(np.isfinite(q))) and res <= floor
    converged = converged and model.max_strain(q) <= options.max_strain
    return Augmented(q, mu, grad, bool(converged), it, res)


def family_tangent(model: RodModel, constraints: Constraints, q: np.ndarray, dof: int) -> np.ndarray:
    """Tangent in the grip plane (the last node) of the family of equilibria with ``q.ravel()[dof] = 0``, at
    the equilibrium ``q`` (unoriented, unit length).

    The family is the kernel of the linearised equations with both grip coordinates free:
    ``H dq + c_x dx + c_z dz = 0`` and ``dq_dof = 0``. With ``a = H^-1 c`` the second gives
    ``a_x,dof dx + a_z,dof dz = 0``, so the tangent is ``(a_z,dof, -a_x,dof)``: exact, and free of any choice of
    a correction direction (which is tangent to the family somewhere).
    """
    system = System(model, constraints.nodes)
    model.evaluate(q, system.band)
    cols = []
    for k in (0, 1):
        v = np.zeros(q.size)
        v[-2 + k] = 1.0
        cols.append(band_matvec(system.band, v) * system.free)
    u = system.band.u
    sol = solve_banded((u, u), general_band(system), np.stack(cols, axis=1), check_finite=False)
    t = np.array([sol[dof, 1], -sol[dof, 0]])
    return t / np.linalg.norm(t)


def polar_predictor(q: np.ndarray, d: np.ndarray, step: float, c: Constraints) -> np.ndarray:
    """The shape ``q`` moved by ``step d`` applied to its edge lengths and angles, each run between constrained
    nodes closed onto ``c``'s positions (the turned trial of :func:`paperfold.rod._kernels.polar_trial`, with the
    constrained nodes placed at positions of their own: a secant predictor along a family whose grip moves to
    a predicted point). Compiled (:func:`paperfold.rod._continuation_kernels.polar_predictor`); the same as
    :func:`polar_predictor_numpy` up to the order of a few sums."""
    nodes = np.mod(c.nodes, len(q))
    order = np.argsort(nodes)
    return _continuation_kernels.polar_predictor(np.ascontiguousarray(q, dtype=float),
                                                 np.ascontiguousarray(d, dtype=float), float(step), nodes[order],
                                                 np.ascontiguousarray(c.positions[order]))


def polar_predictor_numpy(q: np.ndarray, d: np.ndarray, step: float, c: Constraints) -> np.ndarray:
    """:func:`polar_predictor` in NumPy (the reference of the compiled one and of the Newton loop's tests)."""
    e = np.diff(q, axis=0)
    de = np.diff(d, axis=0)
    ex0, ez0 = e[:, 0], e[:, 1]
    r2 = ex0 * ex0 + ez0 * ez0
    r = np.sqrt(r2)
    th = np.arctan2(ez0, ex0) + step * (ex0 * de[:, 1] - ez0 * de[:, 0]) / r2
    rn = r + step * (ex0 * de[:, 0] + ez0 * de[:, 1]) / r
    ex, ez = rn * np.cos(th), rn * np.sin(th)
    qn = np.empty_like(q)
    nodes = c.nodes
    if not len(nodes):
        qn[0] = q[0] + step * d[0]
        qn[1:, 0] = qn[0, 0] + np.cumsum(ex)
        qn[1:, 1] = qn[0, 1] + np.cumsum(ez)
        return qn
    nodes = np.mod(nodes, len(q))
    order = np.argsort(nodes)
    nodes, targets = nodes[order], c.positions[order]
    first = nodes[0]
    qn[first] = targets[0]
    if first > 0:
        qn[:first, 0] = targets[0, 0] - np.cumsum(ex[:first][::-1])[::-1]
        qn[:first, 1] = targets[0, 1] - np.cumsum(ez[:first][::-1])[::-1]
    last = len(q) - 1
    for k in range(len(nodes)):
        a = nodes[k]
        closed = k + 1 < len(nodes)
        b = nodes[k + 1] if closed else last
        if b == a:
            continue
        sx, sz = ex[a:b], ez[a:b]
        if closed and b - a >= 2:
            mx = targets[k, 0] + sx.sum() - targets[k + 1, 0]
            mz = targets[k, 1] + sz.sum() - targets[k + 1, 1]
            a11, a12, a22 = sz @ sz, -(sz @ sx), sx @ sx
            det = a11 * a22 - a12 * a12
            if det > 1e-20 * (a11 + a22) ** 2:
                y1 = (a22 * mx - a12 * mz) / det
                y2 = (a11 * mz - a12 * mx) / det
                dth = sz * y1 - sx * y2
                ths = th[a:b] + dth
                sx, sz = rn[a:b] * np.cos(ths), rn[a:b] * np.sin(ths)
        qn[a + 1 : b + 1, 0] = targets[k, 0] + np.cumsum(sx)
        qn[a + 1 : b + 1, 1] = targets[k, 1] + np.cumsum(sz)
        if closed:
            miss = qn[b] - targets[k + 1]
            frac = np.arange(1, b - a + 1) / (b - a)
            qn[a + 1 : b + 1] -= frac[:, None] * miss[None, :]
    return qn
