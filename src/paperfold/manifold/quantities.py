"""The force manifold's quantities, in one place: ``lambda``, ``alpha``, the force direction ``psi`` and the share
of a path above ``mu_s`` (docs/design.md section 2).

Every part of the project that computes one of them imports it from here: the DER samples
(:mod:`paperfold.manifold.sampling`), the network's outputs (:mod:`paperfold.nfm.model`), the SOTA baseline
(:mod:`paperfold.baselines.sota`), the trajectory summary (:mod:`paperfold.trajectory`), the figures and the
path verification. All nondimensional or dimensionless: forces in any one unit (``rho g A L_gb`` in the
project), angles in radians.

- ``F_C = (F_x, F_n)``: the force of the table side on the suspended region at the lift-off point ``q_C``;
  ``F_t = |F_x|``, valid samples have ``F_n >= 0``.
- ``lambda = F_t / F_n`` (:func:`friction_demand`): the friction coefficient the table must supply so the
  flat part does not slide; ``inf`` where ``F_n <= 0``.
- ``D = |F_x| / (F_n + l - l_s)`` (:func:`sheet_demand`, ``l`` the sheet's length): the whole sheet's friction
  demand, the part still on the table pressed down by ``F_n`` and by its own weight (docs/planning.md).
- ``psi = atan2(F_x, F_n)`` (:func:`force_direction`), signed, in ``(-pi/2, pi/2)`` where ``F_n > 0``;
  ``lambda = |tan psi|`` (:func:`lambda_from_direction`), what the network predicts instead of ``lambda``.
- ``alpha = pi - theta_N`` (:func:`grip_angle`), ``theta_N`` the tangent angle of the last edge
  ``q_{N-1} -> q_N``: 0 flat, ``pi`` folded over pointing ``+x``.
- :func:`share_above`: the share of a path's points with ``lambda > mu_s`` *among the points where lambda is
  known*; a point outside the workspace ``W`` (or with no value) is unknown, neither above nor below.
"""

from __future__ import annotations

import numpy as np

__all__ = ["friction_demand", "sheet_demand", "force_direction", "lambda_from_direction", "grip_angle",
           "grip_angle_of_edge", "share_above", "PSI_MARGIN"]

#: ``psi`` is clipped this far inside ``+-pi/2`` before ``tan`` (``lambda`` stays finite, about 1e9)
PSI_MARGIN = 1e-9


def friction_demand(fx, fn):
    """``lambda = |F_x| / F_n`` [-]; ``inf`` where ``F_n <= 0`` (scalars give a float, arrays an array)."""
    fx, fn = np.asarray(fx, dtype=float), np.asarray(fn, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(fn > 0, np.abs(fx) / np.where(fn > 0, fn, 1.0), np.inf)
    return float(lam) if lam.ndim == 0 else lam


def sheet_demand(fx, fn, ls, length_bar: float):
    """``D = |F_x| / (F_n + l - l_s)`` [-]: the whole sheet's friction demand; ``inf`` where the normal force on
    the lying part is not positive (the sheet lifted off whole), NaN where an input is."""
    fx, fn, ls = (np.asarray(a, dtype=float) for a in (fx, fn, ls))
    normal = fn + float(length_bar) - ls
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(normal > 0, np.abs(fx) / np.where(normal > 0, normal, 1.0), np.inf)
    d = np.where(np.isnan(normal) | np.isnan(fx), np.nan, d)
    return float(d) if d.ndim == 0 else d


def force_direction(fx, fn):
    """``psi = atan2(F_x, F_n)`` [rad]: the direction of the table's force on the suspended region."""
    return np.arctan2(fx, fn)


def lambda_from_direction(psi):
    """``lambda = |tan psi|`` [-] of a force direction ``psi`` [rad] (``psi`` clipped inside ``+-pi/2``)."""
    psi = np.asarray(psi, dtype=float)
    return np.abs(np.tan(np.clip(psi, -0.5 * np.pi + PSI_MARGIN, 0.5 * np.pi - PSI_MARGIN)))


def grip_angle(theta_n):
    """``alpha = pi - theta_N`` [rad] of the tangent angle ``theta_N`` [rad] at the grip."""
    return np.pi - np.asarray(theta_n, dtype=float) if np.ndim(theta_n) else float(np.pi - theta_n)


def grip_angle_of_edge(edge) -> float:
    """``alpha`` [rad] of the last edge ``q_N - q_{N-1}`` (a 2-vector)."""
    e = np.asarray(edge, dtype=float)
    return grip_angle(float(np.arctan2(e[1], e[0])))


def share_above(lam, mu_s: float, known=None) -> float | None:
    """Share of the points with ``lambda > mu_s`` among the points where ``lambda`` is known [-].

    A point is known where ``lambda`` is not NaN and, with ``known`` (e.g. ``in_workspace``), where ``known``
    is true: a point outside ``W`` is neither above nor below. ``None`` when no point is known.
    """
    lam = np.asarray(lam, dtype=float).ravel()
    ok = ~np.isnan(lam)
    if known is not None:
        ok &= np.asarray(known, dtype=bool).ravel()
    if not ok.any():
        return None
    return float(np.count_nonzero(lam[ok] > mu_s) / np.count_nonzero(ok))
