"""The planar rod: parameters, energy assembly and boundary conditions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from paperfold.rod._kernels import rod_evaluate
from paperfold.rod.energy import (
    BandMatrix,
    BendingEnergy,
    EnergyTerm,
    GravityEnergy,
    StretchingEnergy,
)

__all__ = ["Constraints", "RodModel", "clamp", "fix", "pin"]


_NO_BAND = np.zeros((6, 1))


@dataclass(frozen=True)
class RodModel:
    """A planar discrete elastic rod of ``n_edges`` edges of rest length ``dl``.

    ``node_weights`` are the lumped gravity loads [force] per node (``rho g A`` times the length each node
    represents). ``extra_terms`` adds further energies (contact, penalties) to the three of the paper.
    """

    n_edges: int
    dl: float
    ks: float
    kb: float | np.ndarray
    node_weights: np.ndarray
    extra_terms: tuple[EnergyTerm, ...] = ()
    terms: tuple[EnergyTerm, ...] = field(init=False, repr=False)
    _kb_nodes: np.ndarray = field(init=False, repr=False, compare=False)
    _force_scale: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.n_edges < 2:
            raise ValueError(f"a rod needs at least 2 edges, got n_edges={self.n_edges}")
        for name in ("dl", "ks"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        kb = np.asarray(self.kb, dtype=float)
        # one stiffness (the common case: the continuation builds a rod per iteration) is checked and spread
        # without NumPy's reductions, which cost more than the rest of the construction on a scalar
        scalar = kb.ndim == 0
        if scalar:
            kb_max = float(kb)
            if not kb_max > 0:
                raise ValueError(f"kb must be positive, one value or one per interior node ({self.n_edges - 1}), "
                                 f"got shape {kb.shape}, min {kb_max}")
            kb_nodes = np.full(self.n_edges - 1, kb_max)
        else:
            if kb.shape != (self.n_edges - 1,) or not np.all(kb > 0):
                raise ValueError(f"kb must be positive, one value or one per interior node ({self.n_edges - 1}), "
                                 f"got shape {kb.shape}, min {np.min(kb) if kb.size else None}")
            object.__setattr__(self, "kb", kb)
            kb_max = float(np.max(kb))
            kb_nodes = np.ascontiguousarray(kb, dtype=float)
        w = np.asarray(self.node_weights, dtype=float)
        if w.shape != (self.n_edges + 1,):
            raise ValueError(f"node_weights must have {self.n_edges + 1} entries, got shape {w.shape}")
        object.__setattr__(self, "node_weights", w)
        base = (StretchingEnergy(self.ks, self.dl), BendingEnergy(self.kb, self.dl), GravityEnergy(w))
        object.__setattr__(self, "_kb_nodes", kb_nodes)
        object.__setattr__(self, "terms", base + tuple(self.extra_terms))
        length = self.n_edges * self.dl
        object.__setattr__(self, "_force_scale", max(float(w.sum()), kb_max / length**2))

    @classmethod
    def uniform(
        cls, length: float, n_edges: int, ks: float, kb: float, weight_per_length: float, **kw
    ) -> RodModel:
        """Rod of total ``length`` with uniform lumped weights (half weight at the two end nodes)."""
        dl = length / n_edges
        w = np.full(n_edges + 1, weight_per_length * dl)
        w[[0, -1]] *= 0.5
        return cls(n_edges=n_edges, dl=dl, ks=ks, kb=kb, node_weights=w, **kw)

    def with_extra_terms(self, extra_terms: tuple[EnergyTerm, ...]) -> RodModel:
        """The same rod with other ``extra_terms`` (no re-validation: the hot path of table contact)."""
        other = object.__new__(RodModel)
        other.__dict__.update(self.__dict__)
        object.__setattr__(other, "extra_terms", tuple(extra_terms))
        object.__setattr__(other, "terms", self.terms[:3] + tuple(extra_terms))
        return other

    @property
    def n_nodes(self) -> int:
        return self.n_edges + 1

    @property
    def n_dof(self) -> int:
        return 2 * self.n_nodes

    @property
    def bandwidth(self) -> int:
        """Upper bandwidth of the Hessian in DOFs."""
        return 2 * max(t.stencil_nodes for t in self.terms) - 1

    @property
    def total_weight(self) -> float:
        return float(self.node_weights.sum())

    @property
    def force_scale(self) -> float:
        """A force typical of the problem [force]: the rod's weight or its bending force scale (computed once:
        the solvers ask for it every solve)."""
        return self._force_scale

    def straight(self, start=(0.0, 0.0), direction=(1.0, 0.0)) -> np.ndarray:
        """Node positions of the undeformed straight rod."""
        d = np.asarray(direction, dtype=float)
        d = d / np.linalg.norm(d)
        s = self.dl * np.arange(self.n_nodes)
        return np.asarray(start, dtype=float)[None, :] + s[:, None] * d[None, :]

    def energy(self, q: np.ndarray) -> float:
        """Total potential energy [energy units]."""
        return self.evaluate(q)[0]

    def evaluate(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        """Total energy and gradient ``(n_nodes, 2)``; writes the Hessian into ``band`` if given.

        The paper's three terms go through the compiled kernel (:mod:`paperfold.rod._kernels`, the same
        sums as the classes in ``terms``, which :meth:`evaluate_terms` runs one by one); ``extra_terms`` add
        theirs after it.
        """
        q = np.ascontiguousarray(q, dtype=float)
        ab = band.ab if band is not None else _NO_BAND
        energy, grad = rod_evaluate(q, self.dl, self.ks, self._kb_nodes, self.node_weights, ab, band is not None)
        for t in self.extra_terms:
            e, g = t.evaluate(q, band)
            energy += e
            grad += g
        return energy, grad

    def evaluate_terms(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        """:meth:`evaluate` term by term with the vectorised NumPy classes (the reference; tests)."""
        if band is not None:
            band.reset()
        energy = 0.0
        grad = np.zeros_like(q)
        for t in self.terms:
            e, g = t.evaluate(q, band)
            energy += e
            grad += g
        return energy, grad

    def hessian_dense(self, q: np.ndarray) -> np.ndarray:
        """Dense Hessian (tests only)."""
        band = BandMatrix(self.n_dof, self.bandwidth)
        self.evaluate(q, band)
        return band.to_dense()

    def max_strain(self, q: np.ndarray) -> float:
        e = np.diff(q, axis=0)
        return float(np.max(np.abs(np.hypot(e[:, 0], e[:, 1]) / self.dl - 1.0)))


@dataclass(frozen=True)
class Constraints:
    """Prescribed node positions: ``positions[k]`` is imposed on node ``nodes[k]``.

    Clamps, pins and fixed nodes are all combinations of prescribed nodes; a moving boundary condition is
    a sequence of ``Constraints`` with the same ``nodes`` and changing ``positions``.
    """

    nodes: np.ndarray
    positions: np.ndarray

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes, dtype=int).reshape(-1)
        pos = np.asarray(self.positions, dtype=float).reshape(-1, 2)
        if len(nodes) != len(pos):
            raise ValueError(f"{len(nodes)} nodes but {len(pos)} positions")
        # a set of a few nodes, and the array's own method: NumPy's unique and all cost more on a handful
        if len(set(nodes.tolist())) != len(nodes):
            raise ValueError(f"a node is constrained twice: {nodes.tolist()}")
        if not np.isfinite(pos).all():
            raise ValueError(f"prescribed positions must be finite, got {pos.tolist()}")
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "positions", pos)

    def __add__(self, other: Constraints) -> Constraints:
        return Constraints(
            np.concatenate([self.nodes, other.nodes]), np.concatenate([self.positions, other.positions])
        )

    def moved(self, positions: np.ndarray) -> Constraints:
        return Constraints(self.nodes, positions)

    def apply(self, q: np.ndarray) -> np.ndarray:
        q = np.array(q, dtype=float, copy=True)
        q[self.nodes] = self.positions
        return q

    def check(self, n_nodes: int) -> None:
        bad = self.nodes[(self.nodes < -n_nodes) | (self.nodes >= n_nodes)]
        if len(bad):
            raise ValueError(f"constrained node(s) {bad.tolist()} outside a rod of {n_nodes} nodes")

    def normalised(self, n_nodes: int) -> Constraints:
        if self.nodes.size and self.nodes.min() >= 0 and self.nodes.max() < n_nodes:
            return self  # already normalised (the hot path of table contact)
        self.check(n_nodes)
        return Constraints(np.mod(self.nodes, n_nodes), self.positions)


def fix(nodes, positions) -> Constraints:
    """Prescribe the positions of any set of nodes."""
    return Constraints(nodes, positions)


def pin(node: int, position) -> Constraints:
    """A pinned end: position prescribed, rotation free (no moment)."""
    return Constraints([node], [position])


def clamp(node: int, position, direction, dl: float) -> Constraints:
    """A clamped end: node at ``position`` and its neighbour at ``position + dl * direction``.

    For ``node = 0`` the neighbour is node 1, for ``node = -1`` (the last node) it is node -2, so
    ``direction`` points from the clamped end into the rod. In DER the tangent lives on edges, so the
    clamp acts at the clamped edge's midpoint: to clamp the continuous rod at ``s = s_c`` to second order,
    put the clamped edge's midpoint there (see :func:`paperfold.rod.cantilever.hanging_strip_model`).
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    p = np.asarray(position, dtype=float)
    nxt = node + 1 if node >= 0 else node - 1
    return Constraints([node, nxt], [p, p + dl * d])
