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

from paperfold.rod import _kernel_cache

__all__ = ["NO_REF", "newton_loop", "polar_trial", "rod_evaluate", "roundoff_noise"]


def _source_anchor():
    """A plain function of this module: where its cache folders are (:func:`paperfold.rod._kernel_cache.check`)."""


# before any kernel is loaded from the cache: entries compiled from other kernel sources are removed
_kernel_cache.check(_source_anchor)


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
    grad = np.empty((n, 2))
    energy = _rod_evaluate_into(q, dl, ks, kb, w, ab, hess, grad, _Workspace(n))
    return energy, grad


@numba.njit(cache=True, error_model="numpy")
def _Workspace(n):
    """The scratch arrays of :func:`_rod_evaluate_into` for a rod of ``n`` nodes: edge vectors, squared lengths,
    the bending coefficients per edge, one bending stencil."""
    return np.empty(n - 1), np.empty(n - 1), np.empty(n - 1), np.empty(n - 1), np.empty(6)


@numba.njit(cache=True, error_model="numpy")
def _rod_evaluate_into(q, dl, ks, kb, w, ab, hess, grad, ws):
    """:func:`rod_evaluate` into ``grad`` (overwritten) with the scratch arrays ``ws`` (:func:`_Workspace`): the
    energy."""
    n = q.shape[0]
    ne = n - 1
    u = ab.shape[0] - 1
    grad[:, :] = 0.0
    if hess:
        ab[:, :] = 0.0
    energy = 0.0
    ex, ez, r2, coef, g6 = ws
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
    coef[:] = 0.0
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
    return energy


@numba.njit(cache=True, error_model="numpy")
def friction_evaluate(q, anchor, weight, sign, smooth, eps, ab, hess):
    """A table-contact step's friction as an energy (the passes of :func:`paperfold.rod.contact._exact_passes` and
    :func:`paperfold.rod.contact._identify_passes`): ``weight * sign * dx`` per node, or its Huber smoothing
    ``weight * huber_eps(dx)``; adds the Hessian's diagonal into ``ab``."""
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
def _total_into(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, hess, grad, ws):
    """:func:`_total` into ``grad`` (overwritten), with the scratch arrays ``ws`` (:func:`_Workspace`): the same
    sums in the same order (each term's energy summed apart and added, its gradient added to every entry), without
    allocating."""
    e = _rod_evaluate_into(q, dl, ks, kb, w, ab, hess, grad, ws)
    n = q.shape[0]
    u = ab.shape[0] - 1
    if fr_weight.shape[0]:  # friction_evaluate, added
        e2 = 0.0
        for i in range(n):
            gx = 0.0
            wi = fr_weight[i]
            if wi != 0.0:
                dx = q[i, 0] - fr_anchor[i]
                if not fr_smooth:
                    gx = wi * fr_sign[i]
                    e2 += wi * fr_sign[i] * dx
                else:
                    a = abs(dx)
                    if a < fr_eps:
                        e2 += wi * 0.5 * dx * dx / fr_eps
                        gx = wi * dx / fr_eps
                        if hess:
                            ab[u, 2 * i] += wi / fr_eps
                    else:
                        e2 += wi * (a - 0.5 * fr_eps)
                        gx = wi if dx > 0 else -wi
            grad[i, 0] += gx
            grad[i, 1] += 0.0
        e += e2
    if pr_c > 0.0:  # proximal_evaluate, added
        e3 = 0.0
        for i in range(n):
            for k in range(2):
                d = q[i, k] - pr_ref[i, k]
                e3 += 0.5 * pr_c * d * d
                grad[i, k] += pr_c * d
                if hess:
                    ab[u, 2 * i + k] += pr_c
        e += e3
    return e


@numba.njit(cache=True, error_model="numpy")
def proximal_evaluate(q, c, ref, ab, hess):
    """The viscous term ``c / 2 |q - ref|^2`` of a viscous step (:meth:`paperfold.rod.contact.TableContact.step`):
    energy, gradient, and ``c`` on the Hessian's diagonal."""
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
    y = np.empty_like(b)
    _band_solve_into(chol, b, y)
    return y


@numba.njit(cache=True, error_model="numpy")
def _band_solve_into(chol, b, y):
    """:func:`_band_solve` into ``y`` (overwritten)."""
    u = chol.shape[0] - 1
    n = chol.shape[1]
    y[:] = b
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


@numba.njit(cache=True, error_model="numpy")
def _free_max(g, free):
    """Largest ``|g_i|`` over the free DOFs (the force residual, ``statics.residual``)."""
    res = 0.0
    for i in range(g.shape[0]):
        if free[i] and abs(g[i]) > res:
            res = abs(g[i])
    return res


@numba.njit(cache=True, inline="always", error_model="numpy")
def _turned_edge(q, d, step, j):
    """Edge ``j``'s length and angle after the step, applied to them to first order (:func:`polar_trial`'s)."""
    ex = q[j + 1, 0] - q[j, 0]
    ez = q[j + 1, 1] - q[j, 1]
    dex = d[j + 1, 0] - d[j, 0]
    dez = d[j + 1, 1] - d[j, 1]
    r2 = ex * ex + ez * ez
    r = np.sqrt(r2)
    return r + step * (ex * dex + ez * dez) / r, np.arctan2(ez, ex) + step * (ex * dez - ez * dex) / r2


@numba.njit(cache=True, error_model="numpy")
def _polar_chain(q, d, step, qn, a, b, closed):
    """Rebuild nodes ``a + 1 .. b`` of ``qn`` (``qn[a]`` placed) from ``q``'s edges turned and stretched by the
    Newton step (:func:`polar_trial`'s runs); ``closed``: ``qn[b]`` is placed too, and
    the chain is closed onto it by the smallest change of its edge angles, the rest spread along it."""
    m = b - a
    _polar_chain_ws(q, d, step, qn, a, b, closed, np.empty(m), np.empty(m), np.empty(m), np.empty(m))


@numba.njit(cache=True, error_model="numpy")
def _polar_chain_ws(q, d, step, qn, a, b, closed, rn, th, sx, sz):
    """:func:`_polar_chain` with scratch arrays of at least ``b - a`` entries."""
    m = b - a
    for k in range(m):
        rn[k], th[k] = _turned_edge(q, d, step, a + k)
        sx[k] = rn[k] * np.cos(th[k])
        sz[k] = rn[k] * np.sin(th[k])
    if closed and m >= 2:
        mx = qn[a, 0] - qn[b, 0]
        mz = qn[a, 1] - qn[b, 1]
        a11 = 0.0
        a12 = 0.0
        a22 = 0.0
        for k in range(m):
            mx += sx[k]
            mz += sz[k]
            a11 += sz[k] * sz[k]
            a12 -= sz[k] * sx[k]
            a22 += sx[k] * sx[k]
        det = a11 * a22 - a12 * a12
        if det > 1e-20 * (a11 + a22) ** 2:
            y1 = (a22 * mx - a12 * mz) / det
            y2 = (a11 * mz - a12 * mx) / det
            for k in range(m):
                t = th[k] + sz[k] * y1 - sx[k] * y2
                sx[k] = rn[k] * np.cos(t)
                sz[k] = rn[k] * np.sin(t)
    target_x = qn[b, 0]
    target_z = qn[b, 1]
    x = qn[a, 0]
    z = qn[a, 1]
    for k in range(m):
        x += sx[k]
        z += sz[k]
        qn[a + 1 + k, 0] = x
        qn[a + 1 + k, 1] = z
    if closed:
        missx = qn[b, 0] - target_x
        missz = qn[b, 1] - target_z
        for k in range(m):
            f = (k + 1) / m
            qn[a + 1 + k, 0] -= f * missx
            qn[a + 1 + k, 1] -= f * missz


@numba.njit(cache=True, error_model="numpy")
def polar_trial(q, d, step, free):
    """Trial point of a Newton step that applies the step to edge lengths and angles instead of node positions.

    Every node whose height is held (a constrained node, one on the table, a gripped one) takes the plain step
    ``q + step d`` (its held coordinates stay where they are); the runs between them are rebuilt from ``q``'s
    edges turned and stretched by the step, each closed onto the nodes at its ends by the smallest change of its
    edge angles (so still no stretching; the error left is fourth order), what remains, or all of it where the
    run is straight, spread along it. A rod with no height held is rebuilt from its first node. To first order
    it is the plain step, so the Armijo test is unchanged; but a turning run stays a turn instead of stretching
    every edge, which is what makes the plain step of a nearly inextensible rod crawl (steps of 1/64 for tens
    of iterations)."""
    n = q.shape[0]
    qn = np.empty_like(q)
    polar_trial_into(q, d, step, free, qn, np.empty(n), np.empty(n), np.empty(n), np.empty(n))
    return qn


@numba.njit(cache=True, error_model="numpy")
def polar_trial_into(q, d, step, free, qn, rn, th, sx, sz):
    """:func:`polar_trial` into ``qn`` (overwritten), with four scratch arrays of ``n`` entries."""
    n = q.shape[0]
    for i in range(n):
        qn[i, 0] = q[i, 0] + step * d[i, 0]
        qn[i, 1] = q[i, 1] + step * d[i, 1]
    prev = -1
    for i in range(n):
        if free[2 * i + 1]:
            continue
        if prev < 0:
            if i >= 1:  # free nodes before the first held one: built backwards from it
                _polar_back(q, d, step, qn, i)
        elif i - prev >= 2:
            _polar_chain_ws(q, d, step, qn, prev, i, True, rn, th, sx, sz)
        prev = i
    if prev < 0:
        _polar_chain_ws(q, d, step, qn, 0, n - 1, False, rn, th, sx, sz)
    elif prev < n - 1:
        _polar_chain_ws(q, d, step, qn, prev, n - 1, False, rn, th, sx, sz)


@numba.njit(cache=True, error_model="numpy")
def _polar_back(q, d, step, qn, i):
    """Nodes ``0 .. i - 1`` rebuilt backwards from ``qn[i]`` (the free start of a rod)."""
    x = qn[i, 0]
    z = qn[i, 1]
    for j in range(i - 1, -1, -1):
        rr, t = _turned_edge(q, d, step, j)
        x -= rr * np.cos(t)
        z -= rr * np.sin(t)
        qn[j, 0] = x
        qn[j, 1] = z


@numba.njit(cache=True, error_model="numpy")
def band_mask(free, mask):
    """Into ``mask`` (the Hessian's upper band storage): True where both DOFs of an entry are free."""
    u = mask.shape[0] - 1
    for r in range(u + 1):
        for j in range(mask.shape[1]):
            i = j - (u - r)
            mask[r, j] = i >= 0 and free[i] and free[j]
    return mask


@numba.njit(cache=True, error_model="numpy")
def roundoff_noise(q, ks, dl):
    """The force residual's round-off floor with a stiff stretching term (``SolverOptions``' note)."""
    qmax = 0.0
    for i in range(q.shape[0]):
        for c in range(q.shape[1]):
            if abs(q[i, c]) > qmax:
                qmax = abs(q[i, c])
    return 1e3 * np.finfo(np.float64).eps * ks * max(qmax / dl, q.shape[0] - 1.0)


#: exit states of :func:`newton_loop`
NEWTON_DONE, NEWTON_MAXITER, NEWTON_HESSIAN, NEWTON_LINESEARCH = 0, 1, 2, 3

#: the friction and viscous terms' empty reference (no viscous term)
NO_REF = np.zeros((0, 2))


@numba.njit(cache=True, error_model="numpy")
def newton_loop(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, mask, free,
                tol, xtol, noise, e_scale, max_iter, armijo, min_step, turned_first):
    """The Newton loop of every equilibrium solve (:func:`paperfold.rod.statics.solve_equilibrium`, the table
    contact's compiled passes): Newton's method on the free DOFs with a Levenberg shift where the Hessian is not
    positive definite, a backtracking (Armijo) line search on the energy, a pure Newton step accepted near
    convergence where it halves the force residual within the energy's round-off, and the stopping rules of
    :class:`paperfold.rod.statics.SolverOptions` (the force residual below ``tol``; below the round-off floor
    ``noise``, the Newton correction or its quadratic-convergence forecast below ``xtol``).

    Two trial points per iteration, the plain step ``q + step d`` and the turned one (:func:`polar_trial`):

    - ``turned_first`` (a rod with only whole nodes held): the turned trial from the full step down, then the
      plain one from the full step down;
    - otherwise (coordinates held, table contact): the plain step in full, then the turned trial from the full
      step down: on the 21 trajectories of the experiment grid that takes a third fewer iterations than the
      plain step alone, with every sliding and fold length the same to the micrometre
      (``benchmarks/profile_execute.py``).

    Returns ``(q, energy, grad, residual, converged, iterations, state, max_strain, evaluations)``; ``state`` is
    ``NEWTON_LINESEARCH`` where no trial found descent, ``NEWTON_HESSIAN`` where no shift made the Hessian
    positive definite.
    """
    n = ab.shape[1]
    nn = q.shape[0]
    chol = np.empty_like(ab)
    # the iterate and the trial point, their gradients and the scratch arrays: two buffers each, swapped when a
    # trial is accepted, so that no evaluation allocates
    q = q.copy()
    qn = np.empty_like(q)
    grad = np.empty_like(q)
    gn = np.empty_like(q)
    ws = _Workspace(nn)
    rn_, th_, sx_, sz_ = np.empty(nn), np.empty(nn), np.empty(nn), np.empty(nn)
    y = np.empty(n)
    d = np.empty(n)
    energy = _total_into(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab, True,
                         grad, ws)
    evals = 1
    res = _free_max(grad.ravel(), free)
    # the round-off of the energy and the floor of the Levenberg shift, from the starting point
    e_roundoff = 1e3 * np.finfo(np.float64).eps * (abs(energy) + e_scale)
    u = ab.shape[0] - 1
    shift_floor = 0.0
    for i in range(n):
        if abs(ab[u, i]) > shift_floor:
            shift_floor = abs(ab[u, i])
    shift_floor = 1e-12 * shift_floor + 1e-300
    converged = res <= tol
    it = 0
    prev_dnorm = 0.0
    state = NEWTON_MAXITER
    g = np.empty(n)
    d2 = d.reshape(q.shape)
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
        _band_solve_into(chol, g, y)
        dnorm = 0.0  # np.max(np.abs(d)), NaN included
        for i in range(n):
            d[i] = -y[i]
            a = abs(d[i])
            if i == 0 or a > dnorm or np.isnan(a):
                dnorm = a
                if np.isnan(a):
                    for k in range(i + 1, n):
                        d[k] = -y[k]
                    break
        if shift == 0.0 and res <= noise and dnorm <= xtol:
            for i in range(nn):
                qn[i, 0] = q[i, 0] + d2[i, 0]
                qn[i, 1] = q[i, 1] + d2[i, 1]
            q, qn = qn, q
            energy = _total_into(q, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref,
                                 ab, True, grad, ws)
            evals += 1
            res = _free_max(grad.ravel(), free)
            converged = True
            break
        slope = np.dot(g, d)
        step = 1.0
        accepted = False
        en = energy
        rn = res
        turn = turned_first
        second = False  # trying the second kind of trial
        with_hessian = False
        while True:
            if step < min_step:
                if not turned_first or second:
                    break
                second = True  # the turned trial found no descent: the plain one from the full step down
                turn = False
                step = 1.0
            if turn:
                polar_trial_into(q, d2, step, free, qn, rn_, th_, sx_, sz_)
            else:
                for i in range(nn):
                    qn[i, 0] = q[i, 0] + step * d2[i, 0]
                    qn[i, 1] = q[i, 1] + step * d2[i, 1]
            # the Hessian with the full step of the first trial (the one most often accepted; with the turned
            # trial first, also the plain one's full step); others recompute it if accepted
            with_hessian = step == 1.0 and (turned_first or not turn)
            en = _total_into(qn, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab,
                             with_hessian, gn, ws)
            evals += 1
            if np.isfinite(en):
                rn = _free_max(gn.ravel(), free)
                if not np.isfinite(rn):
                    rn = np.inf
                ok_armijo = en <= energy + armijo * step * slope
                newton_ok = shift == 0.0 and step == 1.0 and rn < 0.5 * res and en <= energy + e_roundoff
                if ok_armijo or newton_ok:
                    accepted = True
                    break
            if not turned_first and not second:
                second = True  # the full plain step failed: the turned trial from the full step down
                turn = True
                continue
            step *= 0.5
        if not accepted:
            state = NEWTON_LINESEARCH
            break
        if not with_hessian:
            en = _total_into(qn, dl, ks, kb, w, fr_anchor, fr_weight, fr_sign, fr_smooth, fr_eps, pr_c, pr_ref, ab,
                             True, gn, ws)
            evals += 1
        q, qn = qn, q
        grad, gn = gn, grad
        energy = en
        res = rn
        converged = res <= tol
        if shift == 0.0 and step == 1.0:
            # quadratic convergence: the next correction is about M |d|^2, with M measured from the last two
            # full Newton steps; stop when that is below xtol (saves the confirming iteration)
            if prev_dnorm > 0.0 and res <= noise and dnorm * dnorm * (dnorm / (prev_dnorm * prev_dnorm)) <= xtol:
                converged = True
            prev_dnorm = dnorm
        else:
            prev_dnorm = 0.0
    if converged:
        state = NEWTON_DONE
    strain = 0.0
    for j in range(q.shape[0] - 1):
        x = q[j + 1, 0] - q[j, 0]
        z = q[j + 1, 1] - q[j, 1]
        e = abs(np.sqrt(x * x + z * z) / dl - 1.0)
        if e > strain:
            strain = e
    return q, energy, grad, res, converged, it, state, strain, evals
