"""A strip clamped horizontally at one end, hanging under its own weight (the L_gb hanging test)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from paperfold.rod.model import Constraints, RodModel
from paperfold.rod.statics import Equilibrium, SolverOptions, solve_equilibrium
from paperfold.units import KB_BAR, WEIGHT_BAR

__all__ = ["HangingStrip", "hanging_strip_model", "solve_hanging_strip"]

#: nondimensional stretching stiffness used where the paper's thickness does not matter
#: (``24 (L_gb / h)^2`` for L_gb = 48 mm, h = 0.1 mm is 5.5e6; the shape changes by O(1 / k_s))
DEFAULT_KS_BAR = 5.0e6


@dataclass(frozen=True)
class HangingStrip:
    """Equilibrium of the hanging strip; ``tip`` is the free end relative to the clamp [length units]."""

    length: float
    tip: np.ndarray
    equilibrium: Equilibrium

    @property
    def drop_ratio(self) -> float:
        """``eps = l_h / l``: vertical drop of the free end over the strip length [-]."""
        return float(-self.tip[1] / self.length)


def hanging_strip_model(
    length: float, n_edges: int, kb: float = KB_BAR, weight_per_length: float = WEIGHT_BAR,
    ks: float | None = None,
) -> RodModel:
    """Rod for a strip of ``length`` clamped at ``s = 0``.

    The clamp is the edge from node 0 at ``s = -dl/2`` to node 1 at ``s = +dl/2``, so that the clamped
    edge's midpoint, where DER's edge tangent lives, sits at the clamp: this keeps the discretisation
    second-order accurate (clamping nodes 0 and 1 at ``s = 0`` and ``dl`` would shift the clamp by
    ``dl / 2``, a first-order error). The free end node ``n_edges`` sits at ``s = length``.
    """
    if n_edges < 3:
        raise ValueError(f"n_edges must be >= 3, got {n_edges}")
    if not length > 0:
        raise ValueError(f"length must be positive, got {length!r}")
    dl = length / (n_edges - 0.5)
    w = np.full(n_edges + 1, weight_per_length * dl)
    w[-1] *= 0.5
    w[:2] = 0.0  # carried by the clamp
    if ks is None:
        ks = DEFAULT_KS_BAR * kb / KB_BAR * weight_per_length / WEIGHT_BAR
    return RodModel(n_edges=n_edges, dl=dl, ks=ks, kb=kb, node_weights=w)


def solve_hanging_strip(
    length: float,
    n_edges: int = 200,
    kb: float = KB_BAR,
    weight_per_length: float = WEIGHT_BAR,
    ks: float | None = None,
    q0: np.ndarray | None = None,
    options: SolverOptions = SolverOptions(),
    max_total_iter: int = 500,
) -> HangingStrip:
    """Solve the hanging strip; raises :class:`~paperfold.rod.statics.SolveError` if it fails.

    Starts from ``q0`` or from the flat strip with a direct Newton solve (at most 30 iterations); if that
    fails (long strips, whose linearised deflection is far off), the weight is ramped up from a load whose
    small-deflection drop is 10 % of the length (load stepping). ``max_total_iter`` bounds the Newton
    iterations of all stages together.
    """
    model = hanging_strip_model(length, n_edges, kb, weight_per_length, ks)
    dl = model.dl
    c = Constraints([0, 1], [[-0.5 * dl, 0.0], [0.5 * dl, 0.0]])
    q = model.straight(start=(-0.5 * dl, 0.0)) if q0 is None else np.asarray(q0, dtype=float)
    eq = solve_equilibrium(model, c, q, replace(options, max_iter=min(options.max_iter, 30, max_total_iter)))
    budget = max_total_iter - eq.iterations
    if not eq.success and budget > 0:
        # linear theory: eps = (w / kb) l^3 / 8 for a scaled weight w
        start = min(1.0, 0.8 * kb / (weight_per_length * length**3))
        q, used = _ramp_gravity(model, c, q, options, budget, start)
        eq = solve_equilibrium(model, c, q, replace(options, max_iter=max(budget - used, 1)))
    eq.raise_if_failed()
    return HangingStrip(length=length, tip=eq.q[-1].copy(), equilibrium=eq)


def _ramp_gravity(
    model: RodModel, c: Constraints, q: np.ndarray, options: SolverOptions, budget: int, start: float
) -> tuple[np.ndarray, int]:
    """Load stepping in the weight from 0 to 1 with adaptive increments, within ``budget`` Newton
    iterations in all; returns the last good shape and the iterations used.

    A Newton solve of a nearly inextensible rod from far away crawls (every linearised rotation stretches
    edges); small load increments keep each solve within a few iterations.
    """
    scale, inc = 0.0, start
    quick = replace(options, max_iter=12)
    used = 0
    while scale < 1.0 and inc > 1e-7 and used < budget:
        trial = min(1.0, scale + inc)
        staged = RodModel(model.n_edges, model.dl, model.ks, model.kb, trial * model.node_weights)
        eq = solve_equilibrium(staged, c, q, quick)
        used += eq.iterations
        if eq.success:
            scale, q = trial, eq.q
            inc *= 2.0 if eq.iterations <= 4 else (1.0 if eq.iterations <= 8 else 0.5)
        else:
            inc *= 0.5
    return q, used
