"""Energies of a planar discrete elastic rod (paper eqs. 4-6), with analytic gradients and Hessians.

Configuration ``q`` is an ``(n_nodes, 2)`` array of node positions ``(x, z)``; the flat degree-of-freedom
vector is ``q.ravel()`` = ``[x0, z0, x1, z1, ...]``. Every term is vectorised over its stencils (edges for
stretching, interior nodes for bending, nodes for gravity) and adds its Hessian straight into a symmetric
banded matrix (:class:`BandMatrix`), so the Newton solver never forms a dense matrix.

Units are whatever the caller uses consistently: SI (``k_s`` in N, ``k_b`` in N m^2, weight per length in
N/m) or the project's nondimensional units (lengths in ``L_gb``, weight per length 1, ``k_b = 2``).

New physics (table contact, friction, penalties) plugs in as another :class:`EnergyTerm`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = [
    "BandMatrix",
    "BendingEnergy",
    "EnergyTerm",
    "GravityEnergy",
    "StretchingEnergy",
    "edge_strains",
    "turning_angles",
]


# upper triangle (np.triu_indices(4) order) of [[H, -H], [-H, H]] from (H00, H01, H11)
_EDGE_PATTERN = np.array(
    [
        [1, 0, -1, 0, 0, 0, 0, 1, 0, 0],
        [0, 1, 0, -1, 0, -1, 0, 0, 1, 0],
        [0, 0, 0, 0, 1, 0, -1, 0, 0, 1],
    ],
    dtype=float,
)


class BandMatrix:
    """Symmetric banded matrix in LAPACK upper storage: ``ab[u + i - j, j] = H[i, j]`` for ``i <= j``.

    Local stencil blocks are scattered with one ``np.bincount`` per call; the index pattern of each
    (stencil size, number of stencils) pair is computed once and cached.
    """

    def __init__(self, n_dof: int, upper_bandwidth: int):
        self.n = int(n_dof)
        self.u = int(upper_bandwidth)
        self.ab = np.zeros((self.u + 1, self.n))
        self._patterns: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def reset(self) -> None:
        self.ab[:] = 0.0

    def _pattern(self, n_local_nodes: int, first_node: int, count: int):
        key = (n_local_nodes, first_node, count)
        pat = self._patterns.get(key)
        if pat is None:
            k = 2 * n_local_nodes
            if k - 1 > self.u:
                raise ValueError(f"stencil of {n_local_nodes} nodes exceeds bandwidth {self.u}")
            a, b = np.triu_indices(k)
            base = 2 * (first_node + np.arange(count))
            flat = ((self.u + a - b) * self.n + b)[None, :] + base[:, None]
            pat = (a, b, flat.ravel())
            self._patterns[key] = pat
        return pat

    def add_upper(self, values: np.ndarray, n_local_nodes: int, first_node: int = 0) -> None:
        """Add one ``2k x 2k`` block per stencil (nodes ``first_node + s ... + k - 1``), each given by its
        upper triangle in ``np.triu_indices`` order."""
        _, _, flat = self._pattern(n_local_nodes, first_node, len(values))
        self.ab.ravel()[:] += np.bincount(flat, weights=values.ravel(), minlength=self.ab.size)

    def add_edge_blocks(self, h: np.ndarray) -> None:
        """Add ``[[H_j, -H_j], [-H_j, H_j]]`` for every edge ``j``, with ``h[j] = (H00, H01, H11)``.

        This is the Hessian pattern of any energy that depends on an edge vector ``e_j = q_{j+1} - q_j``.
        """
        self.add_upper(h @ _EDGE_PATTERN, 2, 0)

    def to_dense(self) -> np.ndarray:
        """Dense symmetric copy (tests and debugging only)."""
        h = np.zeros((self.n, self.n))
        for d in range(self.u + 1):
            off = self.u - d
            j = np.arange(off, self.n)
            h[j - off, j] = self.ab[d, off:]
            h[j, j - off] = self.ab[d, off:]
        return h


class EnergyTerm(Protocol):
    """One additive energy term of the rod."""

    #: nodes spanned by one stencil of the term (sets the bandwidth of the Hessian)
    stencil_nodes: int

    def evaluate(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        """Energy and gradient ``(n_nodes, 2)`` at ``q``; adds the Hessian into ``band`` if given."""
        ...


def edge_strains(q: np.ndarray, dl: float) -> np.ndarray:
    """Axial strain of each edge [-]: ``|q_{i+1} - q_i| / dl - 1``."""
    e = np.diff(q, axis=0)
    return np.hypot(e[:, 0], e[:, 1]) / dl - 1.0


def turning_angles(q: np.ndarray) -> np.ndarray:
    """Signed turning angle ``phi_i`` [rad] at each interior node, positive counter-clockwise."""
    e = np.diff(q, axis=0)
    a, b = e[:-1], e[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    return np.arctan2(cross, dot)


@dataclass(frozen=True)
class StretchingEnergy:
    """Stretching energy ``E_s = 1/2 k_s sum (1 - |e_i| / dl)^2 dl`` (paper eq. 4) [energy units]."""

    ks: float
    dl: float
    stencil_nodes: int = field(default=2, init=False)

    def evaluate(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        e = np.diff(q, axis=0)
        r = np.hypot(e[:, 0], e[:, 1])
        strain = r / self.dl - 1.0
        energy = 0.5 * self.ks * self.dl * float(strain @ strain)
        t = e / r[:, None]
        f = (self.ks * strain)[:, None] * t  # dE/de
        grad = np.zeros_like(q)
        grad[:-1] -= f
        grad[1:] += f
        if band is not None:
            # k_s [ t t^T / dl + (strain / r) (I - t t^T) ]
            a = self.ks / self.dl
            b = self.ks * strain / r
            txx, txz, tzz = t[:, 0] * t[:, 0], t[:, 0] * t[:, 1], t[:, 1] * t[:, 1]
            h = np.stack([a * txx + b * (1.0 - txx), (a - b) * txz, a * tzz + b * (1.0 - tzz)], axis=1)
            band.add_edge_blocks(h)
        return energy, grad


@dataclass(frozen=True)
class BendingEnergy:
    """Bending energy ``E_b = 1/2 k_b sum (2 tan(phi_i / 2))^2 / dl`` (paper eq. 5, flat rest shape).

    ``phi_i`` is the turning angle at interior node ``i``; ``2 tan(phi/2)`` is the discrete curvature
    binormal of DER, which blows up at a full reversal and so keeps the rod from folding onto itself.
    ``kb`` is one stiffness or one per interior node (a sheet whose width varies along the rod).
    """

    kb: float | np.ndarray
    dl: float
    stencil_nodes: int = field(default=3, init=False)

    def evaluate(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        e = np.diff(q, axis=0)
        x, z = e[:, 0], e[:, 1]
        r2 = x * x + z * z
        cross = x[:-1] * z[1:] - z[:-1] * x[1:]
        dot = x[:-1] * x[1:] + z[:-1] * z[1:]
        kappa = 2.0 * cross / (np.sqrt(r2[:-1] * r2[1:]) + dot)  # = 2 tan(phi / 2)
        c = 0.5 * self.kb / self.dl
        energy = float(np.sum(c * kappa * kappa))
        dk = 1.0 + 0.25 * kappa * kappa  # d kappa / d phi = sec^2(phi / 2)
        de = 2.0 * c * kappa * dk  # dE / dphi
        # phi_i = theta_{i} - theta_{i-1} (edge angles), d theta / d e = (-z, x) / r^2. Edge j enters the
        # stencil before it as "b" and the one after it as "a": its net coefficient is de_{j-1} - de_j.
        dep = np.zeros(len(de) + 2)
        dep[1:-1] = de
        coef = dep[:-1] - dep[1:]
        ge = np.stack([-z / r2, x / r2], axis=1)
        f = coef[:, None] * ge
        grad = np.zeros_like(q)
        grad[:-1] -= f
        grad[1:] += f
        if band is not None:
            r4 = r2 * r2
            p = 2.0 * x * z / r4  # Hessian of theta w.r.t. e: [[p, s], [s, -p]]
            sxz = (z * z - x * x) / r4
            band.add_edge_blocks(np.stack([coef * p, coef * sxz, -coef * p], axis=1))
            d2e = 2.0 * c * dk * (dk + 0.5 * kappa * kappa)  # d^2E / dphi^2
            ga, gb = ge[:-1], ge[1:]
            dphi = np.concatenate([ga, -ga - gb, gb], axis=1)  # dphi / d(q_{i-1}, q_i, q_{i+1})
            ia, ib = _TRIU6
            band.add_upper(d2e[:, None] * dphi[:, ia] * dphi[:, ib], 3, 0)
        return energy, grad


_TRIU6 = np.triu_indices(6)


@dataclass(frozen=True)
class GravityEnergy:
    """Gravitational potential ``sum W_i z_i`` of lumped node weights ``W_i`` [energy units]."""

    node_weights: np.ndarray
    stencil_nodes: int = field(default=1, init=False)

    def evaluate(self, q: np.ndarray, band: BandMatrix | None = None) -> tuple[float, np.ndarray]:
        w = self.node_weights
        grad = np.zeros_like(q)
        grad[:, 1] = w
        return float(w @ q[:, 1]), grad
