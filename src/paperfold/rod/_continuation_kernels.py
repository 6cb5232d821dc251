"""Compiled (Numba) bordered Newton solve of a grip moved along a line: the hot loop of the force-manifold sampler.

:func:`grip_line_solve` runs the same iteration as :func:`paperfold.rod.continuation.solve_augmented` for a
:class:`~paperfold.rod.continuation.GripLine` (the rod's own three energies through
:func:`paperfold.rod._kernels.rod_evaluate`, the free-DOF Hessian bordered by the grip column and the extra
equation ``q[dof] = 0``, one banded LU factor for both right-hand sides, the same stopping rules) in one call
instead of some forty NumPy and LAPACK calls per iteration. The banded LU with partial pivoting is LAPACK's
``dgbtf2`` / ``dgbtrs`` written out (the pivots are LAPACK's, the sums in its order), so the answers agree with
the NumPy loop's to round-off; a test checks that they do.

``NUMBA_DISABLE_JIT=1`` runs the same code as plain Python (slow, for debugging).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from paperfold.rod._kernels import _free_max, _polar_back, _polar_chain, band_mask, rod_evaluate

__all__ = ["BAND", "band_lu_factor", "band_lu_solve", "general_band", "grip_line_solve", "polar_predictor",
           "scaled_rod_solve",
           "unwrapped_angle_range"]


#: the Hessian's upper bandwidth in DOFs of a rod with only its own three energies (bending: three nodes)
BAND = 5


@numba.njit(cache=True, error_model="numpy")
def general_band(ab, mask, free, lu):
    """Into ``lu`` (``(n, 3 u + 1)``, ``u = BAND``: LAPACK ``dgbtrf`` storage with ``kl = ku = u``, transposed so
    that a column's band is contiguous, ``lu[j, 2 u + i - j] = A[i, j]``): the free-DOF Hessian ``ab * mask``
    (symmetric, upper storage) with a unit diagonal on the fixed DOFs, and ``u`` zero fill-in entries."""
    u = BAND
    n = ab.shape[1]
    kv = 2 * u
    for j in range(n):
        row = lu[j]
        for r in range(u):
            row[r] = 0.0
        for r in range(u + 1):  # H[i, j], i = j - u + r <= j
            row[u + r] = ab[r, j] * (1.0 if mask[r, j] else 0.0)
        if not free[j]:
            row[kv] = 1.0
        for k in range(1, u + 1):  # H[j + k, j] = H[j, j + k]
            row[kv + k] = ab[u - k, j + k] * (1.0 if mask[u - k, j + k] else 0.0) if j + k < n else 0.0


@numba.njit(cache=True, error_model="numpy")
def band_lu_factor(lu, ipiv):
    """Banded LU with partial pivoting in place (LAPACK ``dgbtf2`` with ``kl = ku = BAND``, on
    :func:`general_band`'s transposed storage); the fill-in entries must be zero. Returns LAPACK's ``info``: 0,
    or the 1-based column of the first zero pivot."""
    kl = BAND
    ku = BAND
    n = lu.shape[0]
    kv = ku + kl
    ju = 0
    info = 0
    for j in range(n):
        km = min(kl, n - 1 - j)
        cj = lu[j]
        jp = 0
        vmax = abs(cj[kv])
        for i in range(1, km + 1):
            if abs(cj[kv + i]) > vmax:
                vmax = abs(cj[kv + i])
                jp = i
        ipiv[j] = j + jp
        if cj[kv + jp] != 0.0:
            ju = max(ju, min(j + ku + jp, n - 1))
            if jp != 0:  # rows j and j + jp, columns j .. ju (A[r, c] at lu[c, kv + r - c])
                for c in range(j, ju + 1):
                    t = lu[c, kv + j + jp - c]
                    lu[c, kv + j + jp - c] = lu[c, kv + j - c]
                    lu[c, kv + j - c] = t
            if km > 0:
                r = 1.0 / cj[kv]
                for i in range(1, km + 1):
                    cj[kv + i] *= r
                for c in range(1, ju - j + 1):
                    cc = lu[j + c]
                    y = cc[kv - c]  # U[j, j + c]
                    if y != 0.0:
                        for i in range(1, km + 1):
                            cc[kv + i - c] -= cj[kv + i] * y
        elif info == 0:
            info = j + 1
    return info


@numba.njit(cache=True, error_model="numpy")
def band_lu_solve(lu, ipiv, b):
    """Solve with the factor of :func:`band_lu_factor` in place, ``b`` of shape ``(n, 2)`` (LAPACK ``dgbtrs``,
    no transpose, two right-hand sides)."""
    kl = BAND
    n = lu.shape[0]
    kd = 2 * BAND
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        p = ipiv[j]
        if p != j:
            for r in range(2):
                t = b[p, r]
                b[p, r] = b[j, r]
                b[j, r] = t
        cj = lu[j]
        t0 = b[j, 0]
        t1 = b[j, 1]
        for i in range(1, lm + 1):
            if t0 != 0.0:
                b[j + i, 0] -= cj[kd + i] * t0
            if t1 != 0.0:
                b[j + i, 1] -= cj[kd + i] * t1
    for j in range(n - 1, -1, -1):
        cj = lu[j]
        lo = max(0, j - kd)
        for r in range(2):
            if b[j, r] != 0.0:
                b[j, r] /= cj[kd]
                t = b[j, r]
                for i in range(j - 1, lo - 1, -1):
                    b[i, r] -= t * cj[kd + i - j]


@numba.njit(cache=True, error_model="numpy")
def polar_predictor(q, d, step, nodes, positions):
    """:func:`paperfold.rod.continuation.polar_predictor` compiled, for constrained ``nodes`` in ascending order
    (normalised) at ``positions``: the runs between them are :func:`paperfold.rod._kernels.polar_trial`'s
    (the same arithmetic up to the order of a few sums)."""
    n = q.shape[0]
    qn = np.empty_like(q)
    m = nodes.shape[0]
    if m == 0:
        qn[0, 0] = q[0, 0] + step * d[0, 0]
        qn[0, 1] = q[0, 1] + step * d[0, 1]
        _polar_chain(q, d, step, qn, 0, n - 1, False)
        return qn
    for k in range(m):
        qn[nodes[k], 0] = positions[k, 0]
        qn[nodes[k], 1] = positions[k, 1]
    if nodes[0] > 0:
        _polar_back(q, d, step, qn, nodes[0])
    for k in range(m):
        a = nodes[k]
        closed = k + 1 < m
        b = nodes[k + 1] if closed else n - 1
        if b > a:
            _polar_chain(q, d, step, qn, a, b, closed)
    return qn


@numba.njit(cache=True, error_model="numpy")
def _place(q, nodes, positions, grip_k, gx, gz):
    """The constrained nodes at their positions, entry ``grip_k`` at ``(gx, gz)`` instead."""
    for k in range(nodes.shape[0]):
        i = nodes[k]
        if k == grip_k:
            q[i, 0] = gx
            q[i, 1] = gz
        else:
            q[i, 0] = positions[k, 0]
            q[i, 1] = positions[k, 1]


@numba.njit(cache=True, error_model="numpy")
def _bordered_workspace(n_nodes, nodes):
    """The arrays of a bordered Newton solve on a rod of ``n_nodes`` whose ``nodes`` are held: the free DOFs, the
    Hessian's band (bandwidth :data:`BAND`), the mask of its free entries, the band LU's factors and pivots, the two right-hand
    sides."""
    n = 2 * n_nodes
    u = BAND
    free = np.ones(n, dtype=np.bool_)
    for k in range(nodes.shape[0]):
        free[2 * nodes[k]] = False
        free[2 * nodes[k] + 1] = False
    mask = band_mask(free, np.zeros((u + 1, n), dtype=np.bool_))
    return (free, np.zeros((u + 1, n)), mask, np.empty((n, 3 * u + 1)), np.empty(n, dtype=np.int64),
            np.empty((n, 2)))


@numba.njit(cache=True, error_model="numpy")
def grip_line_solve(q0, dl, ks, kb, w, nodes, positions, grip_k, point, direction, mu0, dof, tol, xtol, size,
                    max_iter):
    """Bordered Newton on ``(free DOFs, mu)``: the constrained nodes ``nodes`` at ``positions``, the last node
    (entry ``grip_k`` of ``nodes``) at ``point + mu direction``, and the extra equation ``q.ravel()[dof] = 0``
    (:func:`paperfold.rod.continuation.solve_augmented`'s iteration and stopping rules; ``xtol`` absolute,
    ``size`` the length a step may not exceed half of; the rod's Hessian of bandwidth :data:`BAND`).

    Returns ``(q, mu, grad, converged, iterations, residual, max_strain)``, ``grad`` evaluated at the answer;
    ``converged`` is the Newton loop's verdict (the caller checks the residual's floor).
    """
    n_nodes = q0.shape[0]
    n = 2 * n_nodes
    u = BAND
    free, ab, mask, lu, ipiv, rhs = _bordered_workspace(n_nodes, nodes)
    mu = mu0
    q = q0.copy()
    _place(q, nodes, positions, grip_k, point[0] + mu * direction[0], point[1] + mu * direction[1])
    prev_step = 0.0
    converged = False
    current = False  # grad is the gradient at q
    it = 0
    for it in range(1, max_iter + 1):
        _, grad = rod_evaluate(q, dl, ks, kb, w, ab, True)
        gf = grad.ravel()
        res = _free_max(gf, free)
        if res <= tol and abs(q.ravel()[dof]) <= 1e-5 * xtol:
            converged = True
            current = True
            it -= 1
            break
        # the grip column H v, v = direction on the grip's DOFs (statics.band_matvec's sums), free rows only
        v = np.zeros(n)
        v[n - 2] = direction[0]
        v[n - 1] = direction[1]
        col = ab[u] * v
        for k in range(1, u + 1):
            for i in range(n - k):
                col[i] += ab[u - k, i + k] * v[i + k]
            for i in range(k, n):
                col[i] += ab[u - k, i] * v[i - k]
        for i in range(n):
            rhs[i, 0] = -gf[i] * (1.0 if free[i] else 0.0)
            rhs[i, 1] = col[i] * (1.0 if free[i] else 0.0)
        general_band(ab, mask, free, lu)
        if band_lu_factor(lu, ipiv) != 0:
            break
        band_lu_solve(lu, ipiv, rhs)
        # H dq + col dmu = -g and q_dof + dq_dof = 0, with dq = a - b dmu
        dmu = (q.ravel()[dof] + rhs[dof, 0]) / rhs[dof, 1]
        step_norm = abs(dmu)
        dq = np.empty(n)
        for i in range(n):
            dq[i] = rhs[i, 0] - rhs[i, 1] * dmu
            if abs(dq[i]) > step_norm:
                step_norm = abs(dq[i])
        if not (np.isfinite(dmu) and np.isfinite(step_norm)) or step_norm > 0.5 * size:
            break
        forecast = step_norm**3 / prev_step**2 if prev_step else np.inf
        done = step_norm <= xtol or forecast <= xtol
        prev_step = step_norm
        mu = mu + dmu
        q = q + dq.reshape(q.shape)
        _place(q, nodes, positions, grip_k, point[0] + mu * direction[0], point[1] + mu * direction[1])
        if done:
            converged = True
            break
    if not current:
        _, grad = rod_evaluate(q, dl, ks, kb, w, ab, False)
        gf = grad.ravel()
        res = _free_max(gf, free)
    strain = 0.0
    finite = True
    for j in range(n_nodes - 1):
        x = q[j + 1, 0] - q[j, 0]
        z = q[j + 1, 1] - q[j, 1]
        e = abs(np.sqrt(x * x + z * z) / dl - 1.0)
        if not np.isfinite(e):
            finite = False
        elif e > strain:
            strain = e
    if not finite:
        strain = np.inf
    return q, mu, grad, converged, it, res, strain


@numba.njit(cache=True, error_model="numpy")
def unwrapped_angle_range(q):
    """``(theta_0, theta_min, theta_max)`` [rad] of the tangent angles of ``q``'s edges, unwrapped as
    ``np.unwrap(np.arctan2(e_z, e_x))`` does (the same arithmetic: jumps over pi corrected by 2 pi, the
    corrections summed in order)."""
    n = q.shape[0] - 1
    prev = math.atan2(q[1, 1] - q[0, 1], q[1, 0] - q[0, 0])
    lo = prev
    hi = prev
    cum = 0.0
    two_pi = 2.0 * np.pi
    for k in range(1, n):
        raw = math.atan2(q[k + 1, 1] - q[k, 1], q[k + 1, 0] - q[k, 0])
        dd = raw - prev
        prev = raw
        if abs(dd) >= np.pi:
            m = np.fmod(dd + np.pi, two_pi)  # NumPy's float remainder: fmod, moved into [0, 2 pi)
            if m < 0.0:
                m += two_pi
            ddmod = m - np.pi
            if ddmod == -np.pi and dd > 0.0:
                ddmod = np.pi
            cum += ddmod - dd
        v = raw + cum
        if v < lo:
            lo = v
        if v > hi:
            hi = v
    return math.atan2(q[1, 1] - q[0, 1], q[1, 0] - q[0, 0]), lo, hi


@numba.njit(cache=True, inline="always", error_model="numpy")
def _scaled_rod(mu, divisor, wpl, factors, base, per_mu, per_dl, w, positions):
    """Into ``w`` and ``positions``: the node weights ``(wpl dl) factors`` and the constrained positions
    ``(base + per_mu mu) + per_dl dl`` of a :class:`~paperfold.rod.continuation.ScaledRod` at ``mu``; returns
    ``dl = mu / divisor``."""
    dl = mu / divisor
    c = wpl * dl
    for i in range(w.shape[0]):
        w[i] = c * factors[i]
    for k in range(positions.shape[0]):
        for r in range(2):
            positions[k, r] = (base[k, r] + per_mu[k, r] * mu) + per_dl[k, r] * dl
    return dl


@numba.njit(cache=True, error_model="numpy")
def scaled_rod_solve(q0, divisor, ks, kb, wpl, factors, nodes, base, per_mu, per_dl, mu0, dof, tol, xtol, size,
                     max_iter):
    """Bordered Newton on ``(free DOFs, mu)`` of a :class:`~paperfold.rod.continuation.ScaledRod` (a rod whose
    edge length, node weights and constrained positions :func:`_scaled_rod` gives from ``mu``), with the extra
    equation ``q.ravel()[dof] = 0``: :func:`paperfold.rod.continuation.solve_augmented_numpy`'s iteration with its
    arithmetic (the column ``d grad / d mu`` by its central difference, the rod's own three energies of bandwidth
    :data:`BAND`, the band LU of :func:`band_lu_factor`, the same stopping rules; ``xtol`` absolute, ``size`` the
    length a step may not exceed half of).

    Returns ``(q, mu, grad, converged, iterations)``, ``grad`` evaluated at the answer; ``converged`` is the Newton
    loop's verdict (the caller checks the residual's floor and the strain).
    """
    n_nodes = q0.shape[0]
    n = 2 * n_nodes
    u = BAND
    free, ab, mask, lu, ipiv, rhs = _bordered_workspace(n_nodes, nodes)
    no_band = np.zeros((u + 1, 1))
    w = np.empty(n_nodes)
    positions = np.empty((nodes.shape[0], 2))
    mu = mu0
    dl = _scaled_rod(mu, divisor, wpl, factors, base, per_mu, per_dl, w, positions)
    q = q0.copy()
    for k in range(nodes.shape[0]):
        q[nodes[k], 0] = positions[k, 0]
        q[nodes[k], 1] = positions[k, 1]
    prev_step = 0.0
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        _, grad = rod_evaluate(q, dl, ks, kb, w, ab, True)
        gf = grad.ravel()
        res = _free_max(gf, free)
        if res <= tol and abs(q.ravel()[dof]) <= 1e-5 * xtol:
            converged = True
            it -= 1
            break
        # the column: the gradient's central difference in mu, the constrained nodes moved with it
        h = 1e-5 * mu
        wm = np.empty(n_nodes)
        pm = np.empty((nodes.shape[0], 2))
        gpm = np.empty((2, n))
        for s in range(2):
            m = mu + h if s == 0 else mu - h
            dlm = _scaled_rod(m, divisor, wpl, factors, base, per_mu, per_dl, wm, pm)
            qm = q.copy()
            for k in range(nodes.shape[0]):
                qm[nodes[k], 0] = pm[k, 0]
                qm[nodes[k], 1] = pm[k, 1]
            _, gm = rod_evaluate(qm, dlm, ks, kb, wm, no_band, False)
            gpm[s] = gm.ravel()
        for i in range(n):
            f = 1.0 if free[i] else 0.0
            rhs[i, 0] = -(gf[i] * f)
            rhs[i, 1] = ((gpm[0, i] - gpm[1, i]) / (2 * h)) * f
        general_band(ab, mask, free, lu)
        if band_lu_factor(lu, ipiv) != 0:
            break
        band_lu_solve(lu, ipiv, rhs)
        # H dq + col dmu = -g and q_dof + dq_dof = 0, with dq = a - b dmu
        dmu = (q.ravel()[dof] + rhs[dof, 0]) / rhs[dof, 1]
        dq = np.empty(n)
        step_norm = 0.0
        finite = True
        for i in range(n):
            dq[i] = rhs[i, 0] - rhs[i, 1] * dmu
            a = abs(dq[i])
            if not np.isfinite(a):
                finite = False
            elif a > step_norm:
                step_norm = a
        if abs(dmu) > step_norm:
            step_norm = abs(dmu)
        if not (finite and np.isfinite(dmu) and np.isfinite(step_norm)) or step_norm > 0.5 * size:
            break
        forecast = math.pow(step_norm, 3.0) / math.pow(prev_step, 2.0) if prev_step else np.inf
        done = step_norm <= xtol or forecast <= xtol
        prev_step = step_norm
        mu = mu + dmu
        dl = _scaled_rod(mu, divisor, wpl, factors, base, per_mu, per_dl, w, positions)
        q = q + dq.reshape(q.shape)
        for k in range(nodes.shape[0]):
            q[nodes[k], 0] = positions[k, 0]
            q[nodes[k], 1] = positions[k, 1]
        if done:
            converged = True
            break
    _, grad = rod_evaluate(q, dl, ks, kb, w, no_band, False)
    return q, mu, grad, converged, it
