"""Trajectory smoothing: arc-length resampling and the classic gradient smoother, solved exactly.

The released code of the paper smooths the resampled grid path ``p`` (end points fixed) with sweeps of

    y[i] += wd (p[i] - y[i]) + ws (y[i-1] + y[i+1] - 2 y[i]),   i = 1 .. n-2,

(data weight ``wd = 0.02``, smoothness weight ``ws = 0.98``) until the total change of a sweep drops
below a tolerance. Its fixed point solves the tridiagonal linear system

    wd (p[i] - y[i]) + ws (y[i-1] - 2 y[i] + y[i+1]) = 0,   y[0] = p[0], y[n-1] = p[n-1],

which :func:`smooth_banded` solves directly with :func:`scipy.linalg.solve_banded` (the sweeps converge
by a factor of only about ``1 - wd`` each). The data weight may vary along the path; that is how
:func:`smooth_within` keeps every point valid: smoothing cuts corners, so points that leave the valid
region get a larger data weight (pulled back to their targets) and the system is solved again.
The solution is a convex combination of the targets, so the path stays within their bounding box.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.linalg import solve_banded

__all__ = ["resample", "smooth_banded", "smooth_iterative", "smooth_within", "WEIGHT_DATA", "WEIGHT_SMOOTH"]

WEIGHT_DATA = 0.02
WEIGHT_SMOOTH = 0.98


def resample(points: np.ndarray, n: int = 240) -> np.ndarray:
    """``n`` points equally spaced by arc length along a polyline (end points kept).

    Parameters
    ----------
    points : (k, 2) array
    n : int
        Number of output points (>= 2).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 0])
    p, seg = p[keep], seg[seg > 0]
    if len(p) == 1:
        return np.repeat(p, n, axis=0)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    out = np.column_stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])])
    out[0], out[-1] = p[0], p[-1]
    return out


def smooth_banded(points: np.ndarray, weight_data: float | np.ndarray = WEIGHT_DATA,
                  weight_smooth: float = WEIGHT_SMOOTH) -> np.ndarray:
    """Exact fixed point of the gradient smoother (end points fixed), by a tridiagonal solve.

    Parameters
    ----------
    points : (n, d) array
        The targets ``p``.
    weight_data : float or (n,) array
        ``wd`` (per point if an array; the end points' entries are unused).
    weight_smooth : float
        ``ws``.
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    if n <= 2:
        return p.copy()
    wd = np.broadcast_to(np.asarray(weight_data, dtype=float), (n,))[1:-1]
    ws = float(weight_smooth)
    m = n - 2
    ab = np.zeros((3, m))
    ab[0, 1:] = -ws
    ab[1, :] = wd + 2 * ws
    ab[2, :-1] = -ws
    rhs = wd[:, None] * p[1:-1].reshape(m, -1)
    rhs[0] += ws * p[0].reshape(-1)
    rhs[-1] += ws * p[-1].reshape(-1)
    y = p.copy()
    y[1:-1] = solve_banded((1, 1), ab, rhs, check_finite=False).reshape(p[1:-1].shape)
    return y


def smooth_iterative(points: np.ndarray, weight_data: float = WEIGHT_DATA, weight_smooth: float = WEIGHT_SMOOTH,
                     tolerance: float = 1e-6, max_sweeps: int = 1_000_000) -> np.ndarray:
    """The released code's smoother: in-place sweeps until a sweep changes the path by less than ``tolerance``.

    Reference for :func:`smooth_banded` (same fixed point); slow, pure Python.
    """
    p = np.asarray(points, dtype=float)
    target = p.tolist()
    y = p.tolist()
    n, dims = p.shape
    wd, ws = float(weight_data), float(weight_smooth)
    for _ in range(max_sweeps):
        change = 0.0
        for i in range(1, n - 1):
            yi, yp, yn, ti = y[i], y[i - 1], y[i + 1], target[i]
            for j in range(dims):
                old = yi[j]
                new = old + wd * (ti[j] - old) + ws * (yn[j] + yp[j] - 2.0 * old)
                yi[j] = new
                change += abs(new - old)
        if change < tolerance:
            break
    return np.array(y)


def smooth_within(points: np.ndarray, is_valid: Callable[[np.ndarray, np.ndarray], np.ndarray], *,
                  fallback: np.ndarray | None = None, weight_data: float = WEIGHT_DATA,
                  weight_smooth: float = WEIGHT_SMOOTH, rounds: int = 6, boost: float = 10.0
                  ) -> tuple[np.ndarray, dict]:
    """Smooth a resampled path so that every point stays valid.

    Targets: the resampled points, except that an invalid one is replaced by the nearest ``fallback``
    point (the grid path's cell centres, valid by construction). Then up to ``rounds`` times: solve
    :func:`smooth_banded`, and multiply the data weight of the points that came out invalid by
    ``boost``. Points still invalid after the last round are set to their targets.

    Parameters
    ----------
    points : (n, 2) array
    is_valid : callable (x, z) -> bool array
    fallback : (k, 2) array of valid points, optional

    Returns
    -------
    y : (n, 2) array
    info : dict
        ``rounds`` (solves), ``boosted`` (points whose weight was raised), ``replaced_targets`` (invalid
        resampled points replaced by a fallback point), ``pinned`` (points set to their target).
    """
    p = np.asarray(points, dtype=float).copy()
    bad = ~is_valid(p[:, 0], p[:, 1])
    replaced = 0
    if bad.any() and fallback is not None and len(fallback):
        replaced = int(bad.sum())
        fb = np.asarray(fallback, dtype=float)
        idx = np.flatnonzero(bad)
        d2 = ((p[idx, None, :] - fb[None, :, :]) ** 2).sum(-1)
        p[idx] = fb[np.argmin(d2, axis=1)]
    wd = np.full(len(p), float(weight_data))
    boosted = np.zeros(len(p), dtype=bool)
    y = p
    n_rounds = 0
    for n_rounds in range(1, rounds + 1):
        y = smooth_banded(p, wd, weight_smooth)
        bad = ~is_valid(y[:, 0], y[:, 1])
        bad[[0, -1]] = False  # the end points are the targets
        if not bad.any():
            break
        boosted |= bad
        wd[bad] *= boost
    else:
        y[bad] = p[bad]
    return y, {"rounds": n_rounds, "boosted": int(boosted.sum()), "replaced_targets": replaced,
               "pinned": int(bad.sum())}
