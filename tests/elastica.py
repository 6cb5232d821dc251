"""Independent continuous heavy-elastica solutions, written for the tests (scipy.integrate.solve_bvp).

Nothing here uses paperfold: these are the references DER is checked against.
Planar inextensible elastica, arc length s, tangent angle theta(s), bending stiffness kb, weight per
length w, gravity along -z. Moment balance: ``kb theta'' = -(n x t)`` with the internal force n(s).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_bvp


def hanging_cantilever(length: float, kb: float = 2.0, w: float = 1.0, tol: float = 1e-10):
    """Strip clamped horizontally at s=0, free at s=L. Returns (tip_x, tip_z).

    The part beyond s weighs w (L - s) and hangs from s, so the internal force on [0, s] from the part
    beyond is n = (0, -w (L - s)) and ``kb theta'' = w (L - s) cos(theta)``; theta(0) = 0, theta'(L) = 0.
    """

    def rhs(s, y):
        th, dth, x, z = y
        return np.vstack([dth, w * (length - s) * np.cos(th) / kb, np.cos(th), np.sin(th)])

    def bc(ya, yb):
        return np.array([ya[0], ya[2], ya[3], yb[1]])

    s = np.linspace(0.0, length, 401)
    # small-deflection guess, clipped
    th0 = -np.clip(w / (6 * kb) * (length**3 - (length - s) ** 3), 0, 1.5)
    y0 = np.vstack([th0, np.gradient(th0, s), s * np.cos(th0), s * np.sin(th0)])
    # continuation in the weight for robustness at large deflection
    sol = None
    for frac in np.linspace(0.1, 1.0, 10):
        wk = w * frac

        def rhs_k(s, y, wk=wk):
            th, dth, x, z = y
            return np.vstack([dth, wk * (length - s) * np.cos(th) / kb, np.cos(th), np.sin(th)])

        sol = solve_bvp(rhs_k, bc, s, y0, tol=tol, max_nodes=200000)
        if not sol.success:
            raise RuntimeError(f"elastica solve failed: {sol.message}")
        s, y0 = sol.x, sol.y
    return float(sol.y[2, -1]), float(sol.y[3, -1])


def rhs_kirchhoff(kb: float, w: float):
    """Planar Kirchhoff rod, y = [x, z, theta, m, nx, nz].

    ``n(s)`` is the force that the material beyond ``s`` exerts on the material before it:
    ``n' = (0, w)`` (balance against the weight), ``m' = -(t x n)``, ``m = kb theta'``.
    """

    def rhs(s, y, p=None):
        x, z, th, m, nx, nz = y
        c, sn = np.cos(th), np.sin(th)
        return np.vstack([c, sn, m / kb, -(c * nz - sn * nx), np.zeros_like(x), np.full_like(x, w)])

    return rhs


def clamped_pinned(length: float, end: tuple[float, float], kb: float = 2.0, w: float = 1.0,
                   guess_q=None, tol: float = 1e-10):
    """Rod clamped horizontally at the origin, pinned (zero moment) at ``end``.

    Returns ``(s, y)`` on a fine mesh; ``y[4:6, -1]`` is the force the pin exerts on the rod.
    ``guess_q`` (nodes along the rod, e.g. a DER shape) seeds the solve so that both land on the same branch.
    """
    rhs = rhs_kirchhoff(kb, w)

    def bc(ya, yb):
        return np.array([ya[0], ya[1], ya[2], yb[0] - end[0], yb[1] - end[1], yb[3]])

    s = np.linspace(0.0, length, 801)
    if guess_q is None:
        th = np.full_like(s, np.arctan2(end[1], end[0]))
        x, z = s * np.cos(th), s * np.sin(th)
    else:
        g = np.asarray(guess_q)
        sg = np.linspace(0.0, length, len(g))
        x, z = np.interp(s, sg, g[:, 0]), np.interp(s, sg, g[:, 1])
        th = np.unwrap(np.arctan2(np.gradient(z, s), np.gradient(x, s)))
    y0 = np.vstack([x, z, th, kb * np.gradient(th, s), np.zeros_like(s), w * (s - length)])
    sol = solve_bvp(rhs, bc, s, y0, tol=tol, max_nodes=500000)
    if not sol.success:
        raise RuntimeError(f"elastica solve failed: {sol.message}")
    return sol.x, sol.y


def suspended_region(grip: tuple[float, float], guess_q, kb: float = 2.0, w: float = 1.0, tol: float = 1e-9):
    """The suspended region of docs/design.md section 2 as a continuous heavy elastica.

    Unknown suspended length ``ls`` (a parameter of the BVP); arc length ``s = ls t``, ``t in [0, 1]``.
    At ``t = 0``: ``q_C = (ls, 0)``, tangent ``(-1, 0)`` (theta = pi), zero moment. At ``t = 1``: the grip
    position, zero moment. ``guess_q`` (nodes from q_C to the grip) picks the branch.
    Returns a dict with ls, lambda, alpha, ft, fn.
    """
    g = np.asarray(guess_q, dtype=float)
    seg = np.hypot(*np.diff(g, axis=0).T)
    ls0 = float(seg.sum())
    tg = np.concatenate([[0.0], np.cumsum(seg)]) / ls0
    t = np.linspace(0.0, 1.0, 401)
    x, z = np.interp(t, tg, g[:, 0]), np.interp(t, tg, g[:, 1])
    th = np.unwrap(np.arctan2(np.gradient(z, t), np.gradient(x, t)))
    th += 2 * np.pi * np.round((np.pi - th[0]) / (2 * np.pi))

    def rhs(t, y, p):
        ls = p[0]
        x, z, th, m, nx, nz = y
        c, sn = np.cos(th), np.sin(th)
        return ls * np.vstack([c, sn, m / kb, -(c * nz - sn * nx), np.zeros_like(x), np.full_like(x, w)])

    def bc(ya, yb, p):
        ls = p[0]
        return np.array([ya[0] - ls, ya[1], ya[2] - np.pi, ya[3], yb[0] - grip[0], yb[1] - grip[1], yb[3]])

    m0 = kb * np.gradient(th, t) / ls0
    # crude force guess: table carries half the weight, no horizontal force
    y0 = np.vstack([x, z, th, m0, np.zeros_like(t), w * ls0 * (t - 0.5)])
    sol = solve_bvp(rhs, bc, t, y0, p=[ls0], tol=tol, max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"elastica solve failed: {sol.message}")
    ls = float(sol.p[0])
    nx0, nz0 = sol.y[4, 0], sol.y[5, 0]
    fx, fn = -nx0, -nz0  # the table side's force on the suspended region is -n(0)
    th_end = sol.y[2, -1]
    return {"ls": ls, "ft": abs(fx), "fn": fn, "lambda": abs(fx) / fn, "alpha": float(np.pi - th_end),
            "theta": sol.y[2], "kappa_max": float(np.max(np.abs(sol.sol(np.linspace(0.0, 1.0, 4001))[3]))) / kb}
