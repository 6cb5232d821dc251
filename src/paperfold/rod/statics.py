"""Quasi-static equilibrium of the planar rod: globalised Newton on banded matrices, and load stepping."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError
from scipy.linalg.lapack import dpbtrf, dpbtrs

from paperfold.rod import _kernels
from paperfold.rod.energy import BandMatrix
from paperfold.rod.model import Constraints, RodModel

__all__ = ["Equilibrium", "SolveError", "SolverOptions", "solve_equilibrium", "solve_path"]


class SolveError(RuntimeError):
    """An equilibrium solve did not give a usable answer."""


@dataclass(frozen=True)
class SolverOptions:
    """Settings of the Newton solver.

    ``rtol`` is the convergence threshold on the largest free-DOF force residual relative to the model's
    force scale. With a stiff stretching term the residual cannot fall below the round-off of the edge
    forces (about ``eps k_s n_edges``); there a solve also counts as converged when the undamped Newton
    correction is below ``xtol`` times the rod's length, i.e. the position is known to that accuracy, or
    when the quadratic-convergence estimate of the next correction (``M |d|^2``, ``M`` measured from the
    last two full Newton steps) is.
    ``max_strain`` is the largest axial strain an answer may show before it is declared
    non-physical (paper is practically inextensible: ``k_s / k_b ~ 1 / h^2``).
    """

    rtol: float = 1e-10
    xtol: float = 1e-10
    max_iter: int = 100
    max_strain: float = 1e-3
    armijo: float = 1e-4
    min_step: float = 1e-10


@dataclass(frozen=True)
class Equilibrium:
    """Result of one equilibrium solve.

    ``reactions[k]`` is the force [force units] the constraint exerts on the rod at
    ``constraints.nodes[k]``. ``success`` is true only if Newton converged *and* the answer is physical.
    """

    q: np.ndarray
    constraints: Constraints
    converged: bool
    physical: bool
    residual_norm: float
    iterations: int
    energy: float
    reactions: np.ndarray
    max_strain: float
    message: str
    #: forces [force units] that ``fixed_dofs`` (single coordinates held at their value) exert on the rod
    dof_reactions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: energy evaluations of the compiled loop (table contact; 0 for the Python loop)
    evaluations: int = 0

    @property
    def success(self) -> bool:
        return self.converged and self.physical

    def raise_if_failed(self) -> Equilibrium:
        if not self.success:
            raise SolveError(self.message)
        return self

    def reaction_at(self, node: int) -> np.ndarray:
        n = len(self.q)
        idx = np.flatnonzero(self.constraints.nodes == node % n)
        if not len(idx):
            raise KeyError(f"node {node} is not constrained")
        return self.reactions[idx[0]]


class _System:
    """Free/fixed DOF bookkeeping for one set of constrained nodes (reused along a path).

    ``extra_dofs`` are single coordinates (flat DOF indices) held at their current value on top of the
    constrained nodes, e.g. the height of a node resting on a table; ``band`` lets systems with other fixed
    sets share one Hessian buffer (and its cached scatter patterns).
    """

    def __init__(self, model: RodModel, nodes: np.ndarray, extra_dofs: np.ndarray | None = None,
                 band: BandMatrix | None = None):
        self.model = model
        self.band = band if band is not None else BandMatrix(model.n_dof, model.bandwidth)
        fixed = np.zeros(model.n_dof, dtype=bool)
        fixed[2 * nodes] = True
        fixed[2 * nodes + 1] = True
        self.extra_dofs = np.zeros(0, dtype=int) if extra_dofs is None else np.asarray(extra_dofs, dtype=int)
        fixed[self.extra_dofs] = True
        self.free = ~fixed
        self.fixed_dofs = np.flatnonzero(fixed)
        self.mask = _kernels.band_mask(self.free, np.zeros(self.band.ab.shape, dtype=bool))

    def factor(self, shift: float) -> np.ndarray:
        """Banded Cholesky factor of the free-DOF Hessian (+ ``shift`` on its diagonal); the fixed DOFs get a
        unit diagonal. LAPACK's ``dpbtrf`` directly: the SciPy wrapper's checks cost more than the factoring
        of a few hundred DOFs."""
        ab = self.band.ab * self.mask
        ab[-1, self.fixed_dofs] = 1.0
        if shift:
            ab[-1, self.free] += shift
        chol, info = dpbtrf(ab, lower=0, overwrite_ab=1)
        if info != 0:
            raise LinAlgError(f"banded Cholesky failed (LAPACK dpbtrf info {info})")
        return chol


def _cho_solve(chol: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve with a factor of :meth:`_System.factor` (LAPACK ``dpbtrs``)."""
    x, info = dpbtrs(chol, b, lower=0)
    if info != 0:
        raise LinAlgError(f"banded triangular solve failed (LAPACK dpbtrs info {info})")
    return x


def _linear_trial(q: np.ndarray, d: np.ndarray, step: float, c: Constraints) -> np.ndarray:
    return q + step * d


def _polar_trial(q: np.ndarray, d: np.ndarray, step: float, c: Constraints) -> np.ndarray:
    """Trial point that applies the Newton step to edge lengths and angles instead of node positions.

    To first order it is the same step, so the Armijo test is unchanged; but a rotation of the rod stays
    a rotation instead of stretching every edge, which is what makes a straight Newton update of a nearly
    inextensible rod crawl. Between two constrained nodes the rebuilt chain misses its far end by a
    second-order amount; that closure error is removed by the smallest change of the edge angles that
    closes the chain (so still no stretching; the error left is fourth order), and what remains, or all
    of it where the chain is straight, is spread along the chain.
    """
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
    if first > 0:  # free nodes before the first constrained one: build backwards from it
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
            # d(end) / d(theta_j) = (-ez_j, ex_j): minimum-norm angle change through the 2 x 2 normal matrix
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


_NO_REF = np.zeros((0, 2))
_NO_DOFS = np.zeros(0, dtype=int)


def _kernel_terms(model: RodModel) -> tuple | None:
    """Arguments of the compiled Newton loop for ``model.extra_terms`` (none, or one friction term, with or
    without a viscous term, exposing ``kernel_args``); None where a term has no compiled form."""
    terms = model.extra_terms
    if not terms:
        empty = np.zeros(0)
        return empty, empty, empty, False, 0.0, 0.0, _NO_REF
    if len(terms) == 1 and hasattr(terms[0], "kernel_args"):
        return terms[0].kernel_args
    return None


def _residual(grad: np.ndarray, free: np.ndarray) -> float:
    g = grad.ravel()[free]
    return float(np.max(np.abs(g))) if g.size else 0.0


def solve_equilibrium(
    model: RodModel,
    constraints: Constraints,
    q0: np.ndarray,
    options: SolverOptions = SolverOptions(),
    _system: _System | None = None,
) -> Equilibrium:
    """Static equilibrium (a stable one: a local energy minimum) near ``q0`` under ``constraints``.

    A ``_system`` built with ``extra_dofs`` also holds those single coordinates at their values in ``q0``
    (their forces are ``Equilibrium.dof_reactions``): the table contact of :mod:`paperfold.rod.contact`.

    Newton's method on the free DOFs with a Levenberg shift where the Hessian is not positive definite and
    a backtracking (Armijo) line search on the energy. Never raises for a failed solve: the returned
    :class:`Equilibrium` says ``converged``/``physical`` and why.
    """
    constraints = constraints.normalised(model.n_nodes)
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (model.n_nodes, 2):
        raise ValueError(f"q0 must have shape {(model.n_nodes, 2)}, got {q0.shape}")
    system = _system or _System(model, constraints.nodes)
    free = system.free
    extra = system.extra_dofs
    tol, xtol, e_scale = tolerances(model, options)
    q = constraints.apply(q0)
    noise = _kernels.roundoff_noise(q, model.ks, model.dl)
    fast = _kernel_terms(model) if extra.size else None
    if fast is not None:
        # the table-contact case: the loop compiled, with the plain trial first and the turned one (the polar
        # trial of the lifted runs, :func:`paperfold.rod._kernels.table_polar_trial`) where the full plain step
        # fails; it evaluates the start itself
        q, energy, grad, res, converged, it, state, strain, evaluations = _kernels.newton_loop(
            q, model.dl, model.ks, model._kb_nodes, model.node_weights, *fast, system.band.ab, system.mask,
            free, tol, xtol, noise, e_scale, options.max_iter, options.armijo, options.min_step, False)
        return kernel_equilibrium(q, constraints, converged, it, state, strain, energy, grad, res, options, tol,
                                  extra, evaluations)
    trials = (_linear_trial, _polar_trial) if extra.size else (_polar_trial, _linear_trial)
    it = 0
    prev_dnorm = 0.0
    message = ""
    energy, grad = model.evaluate(q, system.band)
    res = _residual(grad, free)
    converged = res <= tol
    e_roundoff = 1e3 * np.finfo(float).eps * (abs(energy) + e_scale)
    shift_floor = 1e-12 * float(np.max(np.abs(system.band.ab[-1]))) + 1e-300
    while not converged and not message and it < options.max_iter:
        it += 1
        shift = 0.0
        for _ in range(60):
            try:
                chol = system.factor(shift)
                break
            except LinAlgError:
                shift = max(10.0 * shift, shift_floor * 1e6)
        else:
            message = "Hessian could not be regularised"
            break
        g = grad.ravel() * free
        d = -_cho_solve(chol, g)
        dnorm = float(np.max(np.abs(d)))
        if shift == 0.0 and res <= noise and dnorm <= xtol:
            q = q + d.reshape(q.shape)
            energy, grad = model.evaluate(q, system.band)
            res = _residual(grad, free)
            converged = True
            break
        slope = float(g @ d)
        d2 = d.reshape(q.shape)
        accepted = False
        # with coordinates held on top of the constrained nodes (a compiled term is not at hand) the rebuilt chain
        # of the polar trial would be projected back onto them; there the plain step goes first
        for trial in trials:
            step = 1.0
            while step >= options.min_step:
                qn = trial(q, d2, step, constraints)
                if extra.size:
                    qn.ravel()[extra] = q.ravel()[extra]
                with np.errstate(all="ignore"):
                    en, gn = model.evaluate(qn, system.band if step == 1.0 else None)
                if np.isfinite(en):
                    rn = _residual(gn, free)
                    armijo = en <= energy + options.armijo * step * slope
                    # near convergence energy differences drown in round-off: accept a pure Newton step
                    # that reduces the force residual
                    newton_ok = (
                        shift == 0.0 and step == 1.0 and rn < 0.5 * res and en <= energy + e_roundoff
                    )
                    if armijo or newton_ok:
                        accepted = True
                        break
                step *= 0.5
            if accepted:
                break
        if not accepted:
            message = f"line search failed at iteration {it} (residual {res:.3e})"
            break
        if step != 1.0:
            en, gn = model.evaluate(qn, system.band)
            rn = _residual(gn, free)
        q, energy, grad, res = qn, en, gn, rn
        converged = res <= tol
        if shift == 0.0 and step == 1.0:
            # quadratic convergence: the next correction is about M |d|^2, with M measured from the last
            # two full Newton steps; stop when that is below xtol (saves the confirming iteration)
            if prev_dnorm and res <= noise and dnorm * dnorm * (dnorm / prev_dnorm**2) <= xtol:
                converged = True
            prev_dnorm = dnorm
        else:
            prev_dnorm = 0.0
    return _finish(q, constraints, converged, message, options, tol, res, it, energy, grad, model.max_strain(q),
                   extra)


def tolerances(model: RodModel, options: SolverOptions) -> tuple[float, float, float]:
    """The solve's force tolerance, position tolerance and energy scale (of its round-off), from ``options``."""
    scale = model.force_scale
    return options.rtol * scale, options.xtol * model.n_edges * model.dl, scale * model.n_edges * model.dl


def kernel_equilibrium(q, constraints, converged, it, state, strain, energy, grad, res, options, tol,
                       extra=_NO_DOFS, evaluations=0) -> Equilibrium:
    """The :class:`Equilibrium` of a compiled solve (:func:`paperfold.rod._kernels.newton_loop`, or the
    table contact's compiled passes), with the messages of :func:`solve_equilibrium`."""
    message = ""
    if state == _kernels.NEWTON_HESSIAN:
        message = "Hessian could not be regularised"
    elif state == _kernels.NEWTON_LINESEARCH:
        message = f"line search failed at iteration {it} (residual {res:.3e})"
    return _finish(q, constraints, converged, message, options, tol, res, it, energy, grad, strain, extra,
                   evaluations)


def _finish(q, constraints, converged, message, options, tol, res, it, energy, grad, strain, extra,
            evaluations=0) -> Equilibrium:
    """The :class:`Equilibrium` at the end of a solve: physical or not, its message, its reactions."""
    if not converged and not message:
        message = f"no convergence in {options.max_iter} Newton iterations (residual {res:.3e}, tol {tol:.3e})"
    physical = bool(np.all(np.isfinite(q))) and strain <= options.max_strain
    if converged and not physical:
        message = (
            f"non-physical equilibrium: axial strain {strain:.3e} exceeds max_strain {options.max_strain:g} "
            "(the boundary conditions stretch the rod; are the constrained nodes farther apart than the "
            "rod's length?)"
        )
    if converged and physical:
        message = "converged"
    return Equilibrium(
        q=q,
        constraints=constraints,
        converged=bool(converged),
        physical=physical,
        residual_norm=float(res),
        iterations=int(it),
        energy=float(energy),
        reactions=grad[constraints.nodes].copy(),
        max_strain=float(strain),
        message=message,
        dof_reactions=grad.ravel()[extra].copy(),
        evaluations=int(evaluations),
    )


def solve_path(
    model: RodModel,
    path: list[Constraints],
    q0: np.ndarray,
    options: SolverOptions = SolverOptions(),
    max_bisections: int = 8,
    stop_on_failure: bool = True,
) -> list[Equilibrium]:
    """Load stepping: solve each constraint state of ``path`` warm-started from the previous answer.

    All states must constrain the same nodes. A step that fails is split in halves (positions interpolated)
    up to ``max_bisections`` times. With ``stop_on_failure`` the list ends with the first failed
    :class:`Equilibrium`.
    """
    if not path:
        return []
    nodes = path[0].normalised(model.n_nodes).nodes
    for c in path[1:]:
        if not np.array_equal(c.normalised(model.n_nodes).nodes, nodes):
            raise ValueError("all states of a path must constrain the same nodes in the same order")
    system = _System(model, nodes)
    results: list[Equilibrium] = []
    q = np.asarray(q0, dtype=float)
    pos = path[0].positions
    first = solve_equilibrium(model, path[0], q, options, system)
    results.append(first)
    if not first.success and stop_on_failure:
        return results
    q, pos = first.q, first.constraints.positions
    for target in path[1:]:
        res = _step(model, system, target, q, pos, options, max_bisections)
        results.append(res)
        if not res.success:
            if stop_on_failure:
                break
            continue
        q, pos = res.q, target.positions
    return results


def _predict(system: _System, q: np.ndarray, c: Constraints) -> np.ndarray:
    """Tangent predictor: the first-order response of the equilibrium ``q`` to the new prescribed positions.

    Solves ``H_ff dq_f = -H_fc dq_c`` with the Hessian at ``q`` (left in ``system.band`` by the solve that
    produced ``q``). Moving only the constrained nodes would stretch their edges enormously and cost
    several Newton iterations to undo.
    """
    dq = np.zeros_like(q)
    dq[c.nodes] = c.positions - q[c.nodes]
    dflat = dq.ravel()
    if not np.any(dflat):
        return q.copy()
    rhs = -_band_matvec(system.band, dflat)
    rhs[~system.free] = 0.0
    try:
        chol = system.factor(0.0)
    except LinAlgError:
        return c.apply(q)
    dfree = _cho_solve(chol, rhs)
    guess = q + dfree.reshape(q.shape)
    return c.apply(guess)


def _band_matvec(band: BandMatrix, v: np.ndarray) -> np.ndarray:
    """``H v`` for the symmetric banded ``H`` in upper storage."""
    ab, u = band.ab, band.u
    out = ab[u] * v
    for k in range(1, u + 1):
        diag = ab[u - k, k:]  # H[i, i + k]
        out[:-k] += diag * v[k:]
        out[k:] += diag * v[:-k]
    return out


def _step(model, system, target, q, pos, options, depth) -> Equilibrium:
    res = solve_equilibrium(model, target, _predict(system, q, target), options, system)
    if res.success or depth == 0:
        return res
    # the failed solve overwrote the Hessian: restore it at q for the predictor
    model.evaluate(q, system.band)
    mid = target.moved(0.5 * (pos + target.positions))
    half = _step(model, system, mid, q, pos, options, depth - 1)
    if not half.success:
        return half
    return _step(model, system, target, half.q, mid.positions, options, depth - 1)
