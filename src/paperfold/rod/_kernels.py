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


@numba.njit(cache=True, error_model="numpy")
def friction_evaluate(q, anchor, weight, sign, smooth, eps, ab, hess):
    """The step's friction as an energy (:class:`paperfold.rod.contact._FrictionTerm`): ``weight * sign * dx``
    per node, or its Huber smoothing ``weight * huber_eps(dx)``; adds the Hessian's diagonal into ``ab``."""
    n = q.shape[0]
    u = ab.shape[0] - 1
    grad = np.zeros((n, 2))
    energy = 0.0
    for i in range(n):
        wi = weight[i]
        if wi == 0.0:
            continue
        dx = q[i, 0] - anchor[i]
        if not smooth:
            grad[i, 0] = wi * sign[i]
            energy += wi * sign[i] * dx
            continue
        a = abs(dx)
        if a < eps:
            energy += wi * 0.5 * dx * dx / eps
            grad[i, 0] = wi * dx / eps
            if hess:
                ab[u, 2 * i] += wi / eps
        else:
            energy += wi * (a - 0.5 * eps)
            grad[i, 0] = wi if dx > 0 else -wi
    return energy, grad


@numba.njit(cache=True, error_model="numpy")
def _total(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, hess):
    e, g = rod_evaluate(q, dl, ks, kb, w, ab, hess)
    if fr_weight.shape[0]:
        e2, g2 = friction_evaluate(q, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, ab, hess)
        e += e2
        g += g2
    if pr_c > 0.0:
        e3, g3 = proximal_evaluate(q, pr_c, pr_ref, ab, hess)
        e += e3
        g += g3
    return e, g


@numba.njit(cache=True, error_model="numpy")
def proximal_evaluate(q, c, ref, ab, hess):
    """The viscous term ``c / 2 |q - ref|^2`` (:class:`paperfold.rod.contact.Proximal`): energy, gradient,
    and ``c`` on the Hessian's diagonal."""
    n = q.shape[0]
    grad = np.empty_like(q)
    energy = 0.0
    u = ab.shape[0] - 1
    for i in range(n):
        for k in range(2):
            d = q[i, k] - ref[i, k]
            energy += 0.5 * c * d * d
            grad[i, k] = c * d
            if hess:
                ab[u, 2 * i + k] += c
    return energy, grad


@numba.njit(cache=True, error_model="numpy")
def _band_cholesky(ab, mask, free, shift, out):
    """Upper banded Cholesky (LAPACK ``dpbtrf`` layout) of ``ab * mask`` with a unit diagonal on the fixed
    DOFs and ``shift`` added on the free ones; False where the matrix is not positive definite."""
    u = ab.shape[0] - 1
    n = ab.shape[1]
    for j in range(n):
        for d in range(u + 1):
            out[d, j] = ab[d, j] if mask[d, j] else 0.0
        if free[j]:
            out[u, j] += shift
        else:
            out[u, j] = 1.0
    for j in range(n):
        # row j of U: U[j, j] and U[j, i] for i = j + 1 .. j + u; U[k, j] stored at out[u + k - j, j]
        s = out[u, j]
        for k in range(max(0, j - u), j):
            v = out[u + k - j, j]
            s -= v * v
        if not s > 0.0:
            return False
        djj = np.sqrt(s)
        out[u, j] = djj
        for i in range(j + 1, min(n, j + u + 1)):
            s = out[u + j - i, i]
            for k in range(max(0, i - u), j):
                s -= out[u + k - j, j] * out[u + k - i, i]
            out[u + j - i, i] = s / djj
    return True


@numba.njit(cache=True, error_model="numpy")
def _band_solve(chol, b):
    """Solve ``U^T U x = b`` with the factor of :func:`_band_cholesky`."""
    u = chol.shape[0] - 1
    n = chol.shape[1]
    y = b.copy()
    for j in range(n):  # U^T y = b
        s = y[j]
        for k in range(max(0, j - u), j):
            s -= chol[u + k - j, j] * y[k]
        y[j] = s / chol[u, j]
    for j in range(n - 1, -1, -1):  # U x = y
        s = y[j]
        for i in range(j + 1, min(n, j + u + 1)):
            s -= chol[u + j - i, i] * y[i]
        y[j] = s / chol[u, j]
    return y


@numba.njit(cache=True, error_model="numpy")
def _free_max(g, free):
    """Largest ``|g_i|`` over the free DOFs (the force residual, ``statics._residual``)."""
    res = 0.0
    for i in range(g.shape[0]):
        if free[i] and abs(g[i]) > res:
            res = abs(g[i])
    return res


#: exit states of :func:`newton_linear`
NEWTON_DONE, NEWTON_MAXITER, NEWTON_HESSIAN, NEWTON_LINESEARCH = 0, 1, 2, 3


@numba.njit(cache=True, error_model="numpy")
def newton_linear(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, mask, free,
                  tol, xtol, noise, e_roundoff, shift_floor, max_iter, armijo, min_step):
    """:func:`paperfold.rod.statics.solve_equilibrium`'s Newton loop with the plain (linear) trial only,
    compiled: the same Levenberg shift, Armijo test, round-off acceptance and quadratic stopping rule.

    Returns ``(q, energy, grad, residual, converged, iterations, state)``; ``state`` is
    ``NEWTON_LINESEARCH`` where the plain trial found no descent (the caller goes on with the polar trial).
    """
    n = ab.shape[1]
    chol = np.empty_like(ab)
    energy, grad = _total(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, True)
    res = _free_max(grad.ravel(), free)
    converged = res <= tol
    it = 0
    prev_dnorm = 0.0
    state = NEWTON_MAXITER
    g = np.empty(n)
    while not converged and it < max_iter:
        it += 1
        shift = 0.0
        ok = False
        for _ in range(60):
            if _band_cholesky(ab, mask, free, shift, chol):
                ok = True
                break
            shift = max(10.0 * shift, shift_floor * 1e6)
        if not ok:
            state = NEWTON_HESSIAN
            break
        gf = grad.ravel()
        for i in range(n):
            g[i] = gf[i] if free[i] else 0.0
        d = -_band_solve(chol, g)
        dnorm = np.max(np.abs(d))
        d2 = d.reshape(q.shape)
        if shift == 0.0 and res <= noise and dnorm <= xtol:
            q = q + d2
            energy, grad = _total(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref,
                                  ab, True)
            res = _free_max(grad.ravel(), free)
            converged = True
            break
        slope = np.dot(g, d)
        step = 1.0
        accepted = False
        qn = q
        en = energy
        gn = grad
        rn = res
        while step >= min_step:
            qn = q + step * d2
            en, gn = _total(qn, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab,
                            step == 1.0)
            if np.isfinite(en):
                rn = _free_max(gn.ravel(), free)
                if not np.isfinite(rn):
                    rn = np.inf
                ok_armijo = en <= energy + armijo * step * slope
                newton_ok = shift == 0.0 and step == 1.0 and rn < 0.5 * res and en <= energy + e_roundoff
                if ok_armijo or newton_ok:
                    accepted = True
                    break
            step *= 0.5
        if not accepted:
            state = NEWTON_LINESEARCH
            break
        if step != 1.0:
            en, gn = _total(qn, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, True)
        q = qn
        energy = en
        grad = gn
        res = rn
        converged = res <= tol
        if shift == 0.0 and step == 1.0:
            if prev_dnorm > 0.0 and res <= noise and dnorm * dnorm * (dnorm / (prev_dnorm * prev_dnorm)) <= xtol:
                converged = True
            prev_dnorm = dnorm
        else:
            prev_dnorm = 0.0
    if converged:
        state = NEWTON_DONE
    return q, energy, grad, res, converged, it, state
