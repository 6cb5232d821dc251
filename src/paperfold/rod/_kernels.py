"""Compiled (Numba) evaluation of the rod's own three energies: the hot loop of every equilibrium solve.

:func:`rod_evaluate` computes exactly what :class:`~paperfold.rod.energy.StretchingEnergy`,
:class:`~paperfold.rod.energy.BendingEnergy` and :class:`~paperfold.rod.energy.GravityEnergy` compute
together (energy, gradient and the banded Hessian in LAPACK upper storage), in one pass over the nodes
instead of some fifty small NumPy calls. The vectorised classes stay the readable reference: a test checks
that both agree to round-off on random shapes. A rod of 150 edges evaluates in a few microseconds instead
of ~180; the table-contact solves of the simulated robot make tens of thousands of these evaluations per
trajectory.

``NUMBA_DISABLE_JIT=1`` runs the same code as plain Python (slow, for debugging).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["rod_evaluate"]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _add_edge_block(ab, u, j, h00, h01, h11):
    """Add ``[[H, -H], [-H, H]]`` (``H = [[h00, h01], [h01, h11]]``) on DOFs ``2j .. 2j + 3``."""
    d = 2 * j
    # upper triangle, ab[u + r - c, c] = M[r, c] for r <= c
    ab[u, d] += h00
    ab[u - 1, d + 1] += h01
    ab[u, d + 1] += h11
    ab[u - 2, d + 2] -= h00
    ab[u - 3, d + 3] -= h01
    ab[u - 1, d + 2] -= h01
    ab[u - 2, d + 3] -= h11
    ab[u, d + 2] += h00
    ab[u - 1, d + 3] += h01
    ab[u, d + 3] += h11


@numba.njit(cache=True, error_model="numpy")
def rod_evaluate(q, dl, ks, kb, w, ab, hess):
    """Energy and gradient ``(n, 2)`` of stretching + bending + gravity at ``q``; with ``hess`` the Hessian
    is written into ``ab`` (reset first). ``kb`` holds one stiffness per interior node."""
    n = q.shape[0]
    ne = n - 1
    u = ab.shape[0] - 1
    grad = np.zeros((n, 2))
    if hess:
        ab[:, :] = 0.0
    energy = 0.0
    ex = np.empty(ne)
    ez = np.empty(ne)
    r2 = np.empty(ne)
    # stretching: 1/2 k_s (|e| / dl - 1)^2 dl per edge
    for j in range(ne):
        x = q[j + 1, 0] - q[j, 0]
        z = q[j + 1, 1] - q[j, 1]
        rr = x * x + z * z
        ex[j] = x
        ez[j] = z
        r2[j] = rr
        r = np.sqrt(rr)
        strain = r / dl - 1.0
        energy += 0.5 * ks * dl * strain * strain
        tx = x / r
        tz = z / r
        fx = ks * strain * tx
        fz = ks * strain * tz
        grad[j, 0] -= fx
        grad[j, 1] -= fz
        grad[j + 1, 0] += fx
        grad[j + 1, 1] += fz
        if hess:
            a = ks / dl
            b = ks * strain / r
            _add_edge_block(ab, u, j, a * tx * tx + b * (1.0 - tx * tx), (a - b) * tx * tz,
                            a * tz * tz + b * (1.0 - tz * tz))
    # bending: 1/2 k_b (2 tan(phi / 2))^2 / dl per interior node, phi = theta_{k+1} - theta_k
    coef = np.zeros(ne)
    g6 = np.empty(6)
    for k in range(ne - 1):
        cross = ex[k] * ez[k + 1] - ez[k] * ex[k + 1]
        dot = ex[k] * ex[k + 1] + ez[k] * ez[k + 1]
        kap = 2.0 * cross / (np.sqrt(r2[k] * r2[k + 1]) + dot)
        c = 0.5 * kb[k] / dl
        energy += c * kap * kap
        dk = 1.0 + 0.25 * kap * kap
        de = 2.0 * c * kap * dk
        coef[k + 1] += de
        coef[k] -= de
        if hess:
            d2e = 2.0 * c * dk * (dk + 0.5 * kap * kap)
            gax = -ez[k] / r2[k]
            gaz = ex[k] / r2[k]
            gbx = -ez[k + 1] / r2[k + 1]
            gbz = ex[k + 1] / r2[k + 1]
            g6[0] = gax
            g6[1] = gaz
            g6[2] = -gax - gbx
            g6[3] = -gaz - gbz
            g6[4] = gbx
            g6[5] = gbz
            d0 = 2 * k
            for a6 in range(6):
                va = d2e * g6[a6]
                for b6 in range(a6, 6):
                    ab[u + a6 - b6, d0 + b6] += va * g6[b6]
    for j in range(ne):
        rr = r2[j]
        fx = coef[j] * (-ez[j] / rr)
        fz = coef[j] * (ex[j] / rr)
        grad[j, 0] -= fx
        grad[j, 1] -= fz
        grad[j + 1, 0] += fx
        grad[j + 1, 1] += fz
        if hess:
            r4 = rr * rr
            p = 2.0 * ex[j] * ez[j] / r4
            s = (ez[j] * ez[j] - ex[j] * ex[j]) / r4
            _add_edge_block(ab, u, j, coef[j] * p, coef[j] * s, -coef[j] * p)
    # gravity
    for i in range(n):
        energy += w[i] * q[i, 1]
        grad[i, 1] += w[i]
    return energy, grad
