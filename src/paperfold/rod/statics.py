"""Quasi-static equilibrium of the planar rod: the compiled globalised Newton loop on banded matrices, and load
stepping."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError
from scipy.linalg.lapack import dpbtrf, dpbtrs

from paperfold.rod import _kernels
from paperfold.rod.energy import BandMatrix
from paperfold.rod.model import Constraints, RodModel

__all__ = [
    "Equilibrium",
    "SolveError",
    "SolverOptions",
    "System",
    "band_matvec",
    "kernel_equilibrium",
    "predict",
    "residual",
    "solve_equilibrium",
    "solve_path",
    "tolerances",
]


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
    #: energy evaluations of the Newton loop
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


class System:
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
    """Solve with a factor of :meth:`System.factor` (LAPACK ``dpbtrs``)."""
    x, info = dpbtrs(chol, b, lower=0)
    if info != 0:
        raise LinAlgError(f"banded triangular solve failed (LAPACK dpbtrs info {info})")
    return x


_NO_DOFS = np.zeros(0, dtype=int)


def _kernel_terms(model: RodModel) -> tuple:
    """Arguments of the compiled Newton loop for ``model.extra_terms``: none, or one friction term (with or
    without a viscous term) exposing ``kernel_args``."""
    terms = model.extra_terms
    if not terms:
        empty = np.zeros(0)
        return empty, empty, empty, False, 0.0, 0.0, _kernels.NO_REF
    if len(terms) == 1 and hasattr(terms[0], "kernel_args"):
        return terms[0].kernel_args
    raise TypeError(f"extra terms {[type(t).__name__ for t in terms]} have no compiled form (kernel_args): the "
                    "Newton loop takes none, or one friction term")


def residual(grad: np.ndarray, free: np.ndarray) -> float:
    """The force residual: the largest ``|grad|`` over the free DOFs (0 where none is free)."""
    g = grad.ravel()[free]
    return float(np.max(np.abs(g))) if g.size else 0.0


def solve_equilibrium(
    model: RodModel,
    constraints: Constraints,
    q0: np.ndarray,
    options: SolverOptions = SolverOptions(),
    _system: System | None = None,
) -> Equilibrium:
    """Static equilibrium (a stable one: a local energy minimum) near ``q0`` under ``constraints``.

    A ``_system`` built with ``extra_dofs`` also holds those single coordinates at their values in ``q0``
    (their forces are ``Equilibrium.dof_reactions``): the table contact of :mod:`paperfold.rod.contact`.

    The compiled Newton loop (:func:`paperfold.rod._kernels.newton_loop`): Newton's method on the free DOFs
    with a Levenberg shift where the Hessian is not positive definite and a backtracking (Armijo) line search
    on the energy, the turned trial (:func:`paperfold.rod._kernels.polar_trial`) first where only whole nodes
    are held, the plain step first where single coordinates are. ``model.extra_terms`` may be none or one
    friction term (``kernel_args``). Never raises for a failed solve: the returned :class:`Equilibrium` says
    ``converged``/``physical`` and why.
    """
    constraints = constraints.normalised(model.n_nodes)
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (model.n_nodes, 2):
        raise ValueError(f"q0 must have shape {(model.n_nodes, 2)}, got {q0.shape}")
    terms = _kernel_terms(model)
    system = _system or System(model, constraints.nodes)
    extra = system.extra_dofs
    tol, xtol, e_scale = tolerances(model, options)
    q = np.ascontiguousarray(constraints.apply(q0))
    noise = _kernels.roundoff_noise(q, model.ks, model.dl)
    q, energy, grad, res, converged, it, state, strain, evaluations = _kernels.newton_loop(
        q, model.dl, model.ks, model._kb_nodes, model.node_weights, *terms, system.band.ab, system.mask,
        system.free, tol, xtol, noise, e_scale, options.max_iter, options.armijo, options.min_step, not extra.size)
    return kernel_equilibrium(q, constraints, converged, it, state, strain, energy, grad, res, options, tol, extra,
                              evaluations)


def tolerances(model: RodModel, options: SolverOptions) -> tuple[float, float, float]:
    """The solve's force tolerance, position tolerance and energy scale (of its round-off), from ``options``."""
    scale = model.force_scale
    return options.rtol * scale, options.xtol * model.n_edges * model.dl, scale * model.n_edges * model.dl


def kernel_equilibrium(q, constraints, converged, it, state, strain, energy, grad, res, options, tol,
                       extra=_NO_DOFS, evaluations=0) -> Equilibrium:
    """The :class:`Equilibrium` of a compiled solve (:func:`paperfold.rod._kernels.newton_loop`, alone or in
    the table contact's compiled passes): its exit ``state`` said in words."""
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
    system = System(model, nodes)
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


def predict(system: System, q: np.ndarray, c: Constraints) -> np.ndarray:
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
    rhs = -band_matvec(system.band, dflat)
    rhs[~system.free] = 0.0
    try:
        chol = system.factor(0.0)
    except LinAlgError:
        return c.apply(q)
    dfree = _cho_solve(chol, rhs)
    guess = q + dfree.reshape(q.shape)
    return c.apply(guess)


def band_matvec(band: BandMatrix, v: np.ndarray) -> np.ndarray:
    """``H v`` for the symmetric banded ``H`` in upper storage."""
    ab, u = band.ab, band.u
    out = ab[u] * v
    for k in range(1, u + 1):
        diag = ab[u - k, k:]  # H[i, i + k]
        out[:-k] += diag * v[k:]
        out[k:] += diag * v[:-k]
    return out


def _step(model, system, target, q, pos, options, depth) -> Equilibrium:
    res = solve_equilibrium(model, target, predict(system, q, target), options, system)
    if res.success or depth == 0:
        return res
    # the failed solve overwrote the Hessian: restore it at q for the predictor
    model.evaluate(q, system.band)
    mid = target.moved(0.5 * (pos + target.positions))
    half = _step(model, system, mid, q, pos, options, depth - 1)
    if not half.success:
        return half
    return _step(model, system, target, half.q, mid.positions, options, depth - 1)
