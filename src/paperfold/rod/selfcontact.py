"""The rod on itself: exact unilateral contact and Coulomb friction between a node and a segment elsewhere on the
same rod (one layer of a folded sheet on another), on top of the table contact of :mod:`paperfold.rod.contact`.

The sheet's thickness is neglected, so a *pair* (a slave node ``i`` on the master polyline of the rod's lower
nodes ``0 .. i - 1 - skip``, at its material coordinate ``sigma``: edge ``j = floor(sigma)``, fraction
``t = sigma - j``) has a gap ``g >= 0``, the signed distance of ``q_i`` from the segment on the side it came
from. The higher-index node is always the slave: in a fold of the simulated sheet the layer nearer the grip is
the one on top, and one direction per pair is what keeps the constraints independent (the standard one-pass
node-to-segment contact). Coulomb's law per pair, as the table's per node:

- *contact*: ``g = 0`` with the normal force ``N >= 0``, or ``g > 0`` with ``N = 0``;
- *stick*: ``q_i`` held at the master's material point ``P(sigma_0)`` it was at when the step began (two linear
  equations: zero gap and zero relative slip), with ``|T| <= mu_pp N`` (``T`` the tangential force);
- *slip*: zero gap along the segment's normal at the current projection, and the friction force
  ``-mu_pp N s`` along the master's tangent on the slave (its reaction on the master's two nodes), ``s`` the
  direction of the slave's slip relative to the master.

A pair holds coordinates of distant nodes together, which the banded Hessian cannot: it is a *linear equality*
constraint ``A q = b`` (the slip pair's normal and projection are lagged, and an outer fixed point makes them
those of the answer, as the table lags its normal forces), solved with Lagrange multipliers by the Schur
complement on the banded factorisation: ``H dq + A^T y = -g``, ``A dq = -c``: ``H^{-1} [g, A^T]`` with the
banded Cholesky, then the small dense system ``(A H^{-1} A^T) y = c - A H^{-1} g``. After the first Newton step
the iterates satisfy the constraints exactly (they are linear), and a backtracking line search on the energy
along the constrained Newton direction (a descent direction) globalises the rest. The multipliers are the
pairs' forces; the table's forces on held coordinates include what the pairs press onto the lower layer.

The active sets follow the table's rules: a pair pulling apart (``N < 0``) is released, a node that crossed a
lower segment during the step (or lies on it: two layers flat on the table) is added, sticking at the material
point its step began at; a stick pair asking for more than ``mu_pp N`` slips, a slip pair whose slip reverses
sticks. The table's own sets are corrected by the same compiled rules as the table-only passes
(:func:`paperfold.rod._contact_kernels.update_sets`). A slave node is never held by the table: its support is the
segment under it (which, lying on the table, passes the load on).

**The gripper's jaw** is a rigid segment that continues the rod's last edge (the clamp's ghost edge, from the
gripped node to the ghost node) beyond the ghost node, to ``jaw_length`` edges from the gripped node
(:class:`SelfContact`'s ``jaw_edge``, ``jaw_length``). A point of it is an extrapolation of the two clamped nodes,
``P(sigma) = (1 - t) q_N + t q_{N+1}``, ``sigma = N + t``, ``0 <= t <= jaw_length``: so a sheet node against the
jaw is a pair like any other, whose master material coordinate lies on that extended edge, and its rows hold only
the node (the clamped nodes are prescribed, and what the pair presses on them is part of the gripper's reaction).
The jaw's faces are smooth: its pairs slip without friction. The jaw's candidates are the sheet's nodes more than
``skip`` edges from the grip, off the table (a node on the table is held by it: the jaw's tip never goes below the
table, :func:`paperfold.referee.planar.execute.check_jaw`), that lie on or went through the jaw's segment in the step;
the jaw is two-sided (its thickness is neglected), so each pair keeps the side its node came from.

None of this runs while no part of the rod can touch another: a rod whose ``x`` is monotone along it is the
graph of a function and cannot touch itself (one ``np.diff``), and otherwise a compiled scan finds no node on
or through a lower segment; the table contact's step is then returned as it is, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.linalg import LinAlgError, lstsq, solve_banded

from paperfold.rod._contact_kernels import Pairs, StepContext, secant_step, update_sets
from paperfold.rod._kernels import (
    _band_cholesky,
    _band_solve,
    _free_max,
    _total,
    band_mask,
    polar_trial,
    roundoff_noise,
)

__all__ = ["SelfContact", "crossings", "folded", "layer_gaps"]


def folded(q: np.ndarray) -> bool:
    """Some part of the polyline ``q`` could touch another: ``x`` is not monotone along it."""
    dx = np.diff(q[:, 0])
    return bool(np.any(dx > 0) and np.any(dx < 0))


@numba.njit(cache=True, error_model="numpy")
def _point(q, sigma):
    """The master polyline's point at material coordinate ``sigma``, its edge and fraction."""
    ne = q.shape[0] - 1
    j = min(max(int(np.floor(sigma)), 0), ne - 1)
    t = sigma - j
    return (1.0 - t) * q[j, 0] + t * q[j + 1, 0], (1.0 - t) * q[j, 1] + t * q[j + 1, 1], j, t


@numba.njit(cache=True, error_model="numpy")
def _on_edge(q, i, j):
    """Node ``i`` against the line of edge ``j``: the fraction ``t`` of its projection along the edge and its
    signed distance (left of the edge +)."""
    ex = q[j + 1, 0] - q[j, 0]
    ez = q[j + 1, 1] - q[j, 1]
    le = np.sqrt(ex * ex + ez * ez)
    dx = q[i, 0] - q[j, 0]
    dz = q[i, 1] - q[j, 1]
    return (dx * ex + dz * ez) / (le * le), (ex * dz - ez * dx) / le


@numba.njit(cache=True, error_model="numpy")
def _project(q, i, jmax, tt):
    """Closest point of node ``i`` on segments ``0 .. jmax``: ``(sigma, signed gap (left of the segment +),
    distance)``; ``sigma = -1`` where no segment holds its projection within ``[-tt, 1 + tt]``."""
    best = np.inf
    sig = -1.0
    gap = 0.0
    for j in range(jmax + 1):
        t, g = _on_edge(q, i, j)
        if t < -tt or t > 1.0 + tt:
            continue
        if abs(g) < best:
            best = abs(g)
            sig = j + min(max(t, 0.0), 1.0)
            gap = g
    return sig, gap, best


@numba.njit(cache=True, error_model="numpy")
def _detect(q_prev, q, first, last, skip, ztol, reach, taken, strict):
    """Nodes ``first .. last`` that lie on (``|g| <= ztol``) or have gone through (side changed since ``q_prev``,
    within ``reach``) a lower segment: ``(slave, sigma now, side, sigma at q_prev)`` per candidate. ``taken``
    nodes are skipped, ``strict`` ones count only where they have gone through (released in this step: resting
    on the segment they left, they would be taken again at once)."""
    out_i = []
    out_s = []
    out_side = []
    out_a = []
    for i in range(first, last + 1):
        if taken[i]:
            continue
        jmax = i - 1 - skip
        if jmax < 0:
            continue
        s, g, d = _project(q, i, jmax, 1e-9)
        if s < 0 or d > reach:
            continue
        sp, gp, dp = _project(q_prev, i, jmax, 0.5)
        j = min(int(np.floor(s)), q.shape[0] - 2)
        ex = q[j + 1, 0] - q[j, 0]
        if dp > ztol and sp >= 0:
            side = 1.0 if gp > 0 else -1.0
        elif abs(ex) > 1e-3 * abs(q[j + 1, 1] - q[j, 1]):
            side = 1.0 if ex > 0 else -1.0  # coincident layers: the slave (the higher node) is the upper one
        else:
            continue
        if (abs(g) <= ztol and not strict[i]) or side * g < -ztol:
            out_i.append(i)
            out_s.append(s)
            out_side.append(side)
            out_a.append(sp if sp >= 0 else s)
    return out_i, out_s, out_side, out_a


@numba.njit(cache=True, error_model="numpy")
def _jaw_project(q, i, edge, length):
    """Node ``i`` against the jaw (module docstring), the extension of edge ``edge`` to ``length`` edges:
    ``(t, signed gap (left +), inside)``, ``inside`` where its projection lies within ``[0, length]``."""
    t, g = _on_edge(q, i, edge)
    return t, g, (t >= 0.0) and (t <= length)


@numba.njit(cache=True, error_model="numpy")
def _detect_jaw(q_prev, q, edge, length, last, ztol, reach, taken, strict):
    """Sheet nodes ``0 .. last`` off the table that lie on (``|g| <= ztol``) or have gone through (side changed
    since ``q_prev``, the jaw's pose then) the jaw: ``(slave, sigma now, side, sigma now)`` per candidate."""
    out_i = []
    out_s = []
    out_side = []
    out_a = []
    for i in range(0, last + 1):
        if taken[i] or q[i, 1] <= ztol:
            continue
        t, g, inside = _jaw_project(q, i, edge, length)
        if not inside or abs(g) > reach:
            continue
        tp, gp, _ = _jaw_project(q_prev, i, edge, length)
        if not (abs(gp) > ztol and -0.5 <= tp <= length + 0.5):
            continue  # on the jaw's line at the step's start, or beside it beyond its ends: it came round, not through
        side = 1.0 if gp > 0 else -1.0
        if (abs(g) <= ztol and not strict[i]) or side * g < -ztol:
            out_i.append(i)
            out_s.append(edge + t)
            out_side.append(side)
            out_a.append(edge + t)
    return out_i, out_s, out_side, out_a


def crossings(q: np.ndarray, skip: int = 1, tol: float = 0.0) -> int:
    """How many pairs of non-adjacent segments of the polyline ``q`` cross each other properly (each going
    through the other's interior by more than ``tol`` of its length): 0 for a rod that does not pass through
    itself."""
    a, b = q[:-1], q[1:]
    i, j = np.triu_indices(len(a), skip + 1)
    p, r, s, u = a[i], b[i] - a[i], a[j], b[j] - a[j]
    den = r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]
    d = s - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (d[:, 0] * u[:, 1] - d[:, 1] * u[:, 0]) / den
        v = (d[:, 0] * r[:, 1] - d[:, 1] * r[:, 0]) / den
    return int(np.sum((den != 0) & (t > tol) & (t < 1 - tol) & (v > tol) & (v < 1 - tol)))


def layer_gaps(q: np.ndarray, pairs: Pairs) -> np.ndarray:
    """Each pair's signed gap on its side of the master (>= 0: not through it); a pair on the rod's last edge or
    beyond it (the jaw) against that edge's line."""
    out = np.empty(len(pairs))
    ne = q.shape[0] - 1
    for k, (i, s, side) in enumerate(zip(pairs.slave, pairs.sigma, pairs.side)):
        if s >= ne - 1:
            _, g, _ = _jaw_project(q, int(i), ne - 1, np.inf)
        else:
            sig, g, _ = _project(q, int(i), max(int(np.floor(s)) + 1, 0), 1e-9)
        out[k] = side * g
    return out


def _full_band(ab, mask, free):
    """The free-DOF Hessian (upper band storage ``ab``, masked; unit diagonal on held DOFs) in the
    ``(2u + 1, n)`` storage of :func:`scipy.linalg.solve_banded`."""
    u, n = ab.shape[0] - 1, ab.shape[1]
    up = ab * mask
    up[u, ~free] = 1.0
    full = np.zeros((2 * u + 1, n))
    full[:u + 1] = up
    for k in range(1, u + 1):  # the lower diagonals: H[i + k, i] = H[i, i + k]
        full[u + k, :n - k] = up[u - k, k:]
    return full


def _kkt(solve, hg, Af, c):
    """The constrained Newton step and the multipliers from ``solve = H^{-1}`` (module docstring)."""
    m = Af.shape[0]
    if not m:
        return -hg, np.zeros(0)
    ha = np.column_stack([solve(Af[r]) for r in range(m)])
    y = lstsq(Af @ ha, c - Af @ hg, cond=1e-13)[0]
    return -(hg + ha @ y), y


def _frame(q, sigma, side):
    """Unit tangent (along increasing ``sigma``) and side-oriented unit normal of the segment at ``sigma``."""
    _, _, j, _ = _point(q, sigma)
    e = q[j + 1] - q[j]
    t = e / np.hypot(*e)
    return t, side * np.array([-t[1], t[0]])


@dataclass
class SelfContact:
    """Self-contact of the rod of a :class:`paperfold.rod.contact.TableContact` (module docstring): paper-on-paper
    friction ``mu`` [-]; nodes closer than ``skip`` edges along the rod are never a pair; ``last`` is the highest
    node that can be a slave (the sheet's gripped node; the clamp's ghost node is the jaw's, not the sheet's).
    ``max_passes`` and ``max_iter`` bound a step's active-set passes and each pass's Newton iterations.

    The jaw (module docstring): ``jaw_edge``, the clamp's ghost edge (from the gripped node to the ghost node), or
    None for none; ``jaw_length`` [edges of that edge] how far the jaw reaches from the gripped node; its faces
    are frictionless. ``layers`` False keeps only the jaw (no layer-on-layer pairs)."""

    mu: float
    last: int
    skip: int = 3
    max_passes: int = 40
    max_iter: int = 40
    jaw_edge: int | None = None
    jaw_length: float = 0.0
    layers: bool = True
    #: Newton iterations, solves and steps with pairs (cost figures)
    iterations: int = 0
    solves: int = 0
    steps: int = 0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"paper-on-paper friction must be finite and >= 0, got {self.mu}")
        if self.jaw_edge is not None and not (np.isfinite(self.jaw_length) and self.jaw_length >= 1.0):
            raise ValueError(f"the jaw reaches at least to the ghost node (jaw_length >= 1 edge), got "
                             f"{self.jaw_length}")

    def on_jaw(self, sigma) -> np.ndarray:
        """Which master coordinates ``sigma`` are the jaw's."""
        sigma = np.asarray(sigma, dtype=float)
        return sigma >= self.jaw_edge - 1e-12 if self.jaw_edge is not None else np.zeros(sigma.shape, bool)

    def friction(self, sigma) -> np.ndarray:
        """The friction coefficient of the pairs at master coordinates ``sigma``: the layers' (the jaw's faces are
        frictionless)."""
        return np.where(self.on_jaw(sigma), 0.0, self.mu)

    def may_touch(self, q: np.ndarray) -> bool:
        """Some part of the rod ``q`` (the sheet's nodes up to the grip) could touch another or the jaw."""
        if self.jaw_edge is None:
            return self.layers and folded(q[:self.last + 1])
        e = self.jaw_edge
        tip = q[e] + self.jaw_length * (q[e + 1] - q[e])
        return folded(np.vstack([q[:e + 1], tip]))

    def _jaw_sigma(self, q: np.ndarray, i: int) -> float:
        """Node ``i``'s projection on the jaw, ``jaw_edge + t``, or -1 where it lies beyond the jaw's ends."""
        t, _, inside = _jaw_project(q, int(i), self.jaw_edge, self.jaw_length)
        return self.jaw_edge + t if inside else -1.0

    # -- when it acts -------------------------------------------------------------------------------------
    def candidates(self, q_prev: np.ndarray, q: np.ndarray, ztol: float, dl: float,
                   taken: np.ndarray | None = None, strict: np.ndarray | None = None):
        """New pairs the answer ``q`` of a step from ``q_prev`` needs (module docstring)."""
        n = q.shape[0]
        taken = np.zeros(n, dtype=np.bool_) if taken is None else taken
        strict = np.zeros(n, dtype=np.bool_) if strict is None else strict
        reach = 2.0 * dl + float(np.max(np.hypot(*(q - q_prev).T)))
        qp, qc = np.ascontiguousarray(q_prev), np.ascontiguousarray(q)
        i, s, side, a = _detect(qp, qc, self.skip + 1, self.last, self.skip, ztol, reach, taken, strict) \
            if self.layers else ([], [], [], [])
        if self.jaw_edge is not None:
            t = taken.copy()
            t[np.asarray(i, dtype=int)] = True
            ji, js, jside, ja = _detect_jaw(qp, qc, self.jaw_edge, self.jaw_length, self.jaw_edge - 1 - self.skip,
                                            ztol, reach, t, strict)
            i, s, side, a = list(i) + list(ji), list(s) + list(js), list(side) + list(jside), list(a) + list(ja)
        return np.asarray(i, dtype=int), np.asarray(s, float), np.asarray(side, float), np.asarray(a, float)

    # -- one step -----------------------------------------------------------------------------------------
    def solve(self, ctx: StepContext, state, grip, guess, anchor, contact, stick, sign, normal, mu_thr,
              pairs: Pairs):
        """The step of a table contact (:class:`paperfold.rod.contact.TableContact`, whose step's context is ``ctx``)
        with pairs: active-set passes over the table's sets and the pairs' (module docstring) from the given sets
        and ``guess``. Returns ``(q, grad, converged, message, table sets (contact, stick, sign, normal), pairs,
        newton iterations, strain, passes, residual, energy)``."""
        self.steps += 1
        model = ctx.model
        n = model.n_nodes
        dl = model.dl
        opts = ctx.options
        tol = opts.rtol * model.force_scale
        xtol = opts.xtol * model.n_edges * dl
        ztol, ftol, ntol = ctx.ztol, ctx.ftol, ctx.ntol
        visc_c, visc_ref = ctx.viscous if ctx.viscous is not None else (0.0, np.zeros((0, 2)))
        q = np.ascontiguousarray(guess, dtype=float).copy()
        q_prev = state.q
        p = pairs
        history: list = []
        keys: set = set()
        released = np.zeros(n, dtype=np.bool_)  # slaves released in this step
        msg = "active set did not settle"
        converged = False
        grad = np.zeros((n, 2))
        strain = 0.0
        res = np.inf
        energy = 0.0
        its_total = 0
        k = 0
        for k in range(1, self.max_passes + 1):
            slave_mask = np.zeros(n, bool)
            slave_mask[p.slave] = True
            contact = contact & ~slave_mask
            stick = stick & contact
            sign = np.where(contact & ~stick, sign, 0.0)
            eligible = ctx.eligible & ~slave_mask
            q0 = q.copy()
            q0[contact, 1] = 0.0
            q0[stick, 0] = anchor[stick]
            q0[grip.nodes] = grip.positions
            free = np.ones(2 * n, dtype=np.bool_)
            free[2 * np.flatnonzero(stick)] = False
            free[2 * np.flatnonzero(contact) + 1] = False
            free[2 * grip.nodes] = False
            free[2 * grip.nodes + 1] = False
            weight = np.where(contact & ~stick, mu_thr * normal, 0.0)
            rows, rhs, fr_grad = self._constraints(q0, p)
            q, grad, y, ok, its, res, energy = self._newton(
                model, q0, anchor, weight, sign, visc_c, visc_ref, free, rows, rhs, fr_grad, tol, xtol, ztol, opts)
            its_total += its
            self.solves += 1
            if not ok:
                msg = f"self-contact solve failed in pass {k} (residual {res:.3e})"
                break
            e = np.diff(q, axis=0)
            strain = float(np.max(np.abs(np.hypot(e[:, 0], e[:, 1]) / dl - 1.0)))
            forces = np.zeros((n, 2))
            forces[stick, 0] = grad[stick, 0]
            forces[contact, 1] = grad[contact, 1]
            contact_n, stick_n, sign_n, raw, new_normal, changed = update_sets(
                q, forces, anchor, contact, stick, sign, normal, mu_thr, eligible, ntol, ftol, ztol, ctx.microslip,
                False)
            moved = False  # values of unchanged sets still moving: the lagged normal forces, projections
            # a force is known to the solve's residual at best (the multipliers' round-off)
            ntol_k = max(ntol, 10.0 * res)
            if not changed:
                gap = np.max(np.abs(np.where(contact & ~stick & (mu_thr > 0), raw - normal, 0.0)), initial=0.0)
                if gap > ntol_k:
                    moved = True
                    xp, gp = history[-1] if history else (normal, raw)
                    sec = secant_step(xp, gp, bool(history), normal, raw)
                    history[:] = [(normal.copy(), raw.copy())]
                    new_normal = np.where(contact & ~stick, sec, new_normal)
            else:
                history.clear()
            p_new, pchanged, pmoved = self._update_pairs(q, q_prev, p, y, ztol, ftol, ntol_k, ctx.microslip, dl,
                                                         released)
            contact, stick, sign, normal = contact_n, stick_n, sign_n, new_normal
            p = p_new
            if changed or pchanged:
                key = (contact.tobytes(), stick.tobytes(), sign.tobytes(), p.slave.tobytes(), p.stick.tobytes(),
                       p.sign.tobytes())
                if key in keys:
                    msg = f"active set cycles after {k} passes"
                    break
                keys.add(key)
                continue
            if moved or pmoved:
                continue
            converged = strain <= opts.max_strain
            msg = "converged" if converged else f"non-physical: strain {strain:.2e}"
            break
        self.iterations += its_total
        return q, grad, converged, msg, (contact, stick, sign, normal), p, its_total, strain, k, res, energy

    def _constraints(self, q, p: Pairs):
        """The pairs' rows ``A q = b`` (dense, ``(m, 2n)``) and the slip pairs' friction gradient ``(n, 2)``."""
        n = q.shape[0]
        rows, rhs = [], []
        fr = np.zeros((n, 2))
        for i, a, s, st, sg, side, nn in zip(p.slave, p.anchor, p.sigma, p.stick, p.sign, p.side, p.normal):
            if st:  # q_i - P(anchor) = 0: two rows
                _, _, j, t = _point(q, a)
                for c in range(2):
                    r = np.zeros(2 * n)
                    r[2 * i + c] = 1.0
                    r[2 * j + c] -= 1.0 - t
                    r[2 * (j + 1) + c] -= t
                    rows.append(r)
                    rhs.append(0.0)
                continue
            tan, nrm = _frame(q, s, side)
            _, _, j, t = _point(q, s)
            r = np.zeros(2 * n)
            r[2 * i:2 * i + 2] = nrm
            r[2 * j:2 * j + 2] -= (1.0 - t) * nrm
            r[2 * j + 2:2 * j + 4] -= t * nrm
            rows.append(r)
            rhs.append(0.0)
            # friction energy mu N s tan . (q_i - P(anchor)): its gradient
            _, _, ja, ta = _point(q, a)
            f = float(self.friction(s)) * nn * sg * tan
            fr[i] += f
            fr[ja] -= (1.0 - ta) * f
            fr[ja + 1] -= ta * f
        A = np.array(rows).reshape(-1, 2 * n)
        return A, np.array(rhs), fr

    def _newton(self, model, q, anchor, weight, sign, visc_c, visc_ref, free, A, b, fr, tol, xtol, ztol, opts):
        """Newton's method with the linear equality constraints ``A q = b`` by the Schur complement on the banded
        factorisation (module docstring). Returns ``(q, effective gradient g + A^T y, y, converged, iterations,
        residual, energy)``."""
        nd = 2 * q.shape[0]
        ab = np.zeros((model.bandwidth + 1, nd))
        mask = band_mask(free, np.zeros(ab.shape, dtype=np.bool_))
        chol = np.empty_like(ab)
        Af = A * free[None, :]  # the rows on the free coordinates (the held ones do not move)
        m = A.shape[0]
        flat_fr = fr.ravel()

        def total(qq, hess):
            e, g = _total(qq, model.dl, model.ks, model._kb_nodes, model.node_weights, anchor, weight, sign, False,
                          0.0, visc_c, visc_ref, ab, hess)
            d = qq.ravel() - q.ravel()
            return e + float(flat_fr @ d), g.ravel() + flat_fr

        energy, g = total(q, True)
        y = np.zeros(m)
        res = np.inf
        shift_floor = 1e-12 * float(np.max(np.abs(ab[-1]))) + 1e-300
        noise = roundoff_noise(q, model.ks, model.dl)
        for it in range(1, self.max_iter + 1):
            shift = 0.0
            gf = np.where(free, g, 0.0)
            c = A @ q.ravel() - b
            solve = None
            if not _band_cholesky(ab, mask, free, 0.0, chol) and m:
                # not positive definite (a compressed layer, held by the pairs): the constrained Newton step may
                # still be one (positive on the constraints' null space); the banded LU of the unshifted matrix
                lu = _full_band(ab, mask, free)

                def solve(v):
                    return solve_banded((ab.shape[0] - 1, ab.shape[0] - 1), lu, v, check_finite=False)
            else:
                def solve(v):
                    return _band_solve(chol, np.ascontiguousarray(v))
            for attempt in range(61):
                try:
                    hg = solve(gf)
                    d, y = _kkt(solve, hg, Af, c)
                except (LinAlgError, ValueError):
                    d = None
                if d is not None and np.all(np.isfinite(d)) and float(np.max(np.abs(d))) <= xtol and \
                        _free_max(g + A.T @ y, free) <= noise and float(np.max(np.abs(c), initial=0.0)) <= ztol:
                    # at the round-off floor, and the correction below xtol: converged (SolverOptions)
                    qn = q + d.reshape(q.shape)
                    energy, g = total(qn, False)
                    geff = g + A.T @ y
                    return qn, geff.reshape(-1, 2), y, True, it, _free_max(geff, free), energy
                descent = d is not None and np.all(np.isfinite(d)) and (shift > 0.0 or (
                    float(np.max(np.abs(d))) <= 0.5 * model.dl
                    and (float(np.max(np.abs(c), initial=0.0)) > ztol or float(gf @ d) < 0.0)))
                if descent:
                    break
                shift = max(10.0 * shift, shift_floor * 1e6)
                while not _band_cholesky(ab, mask, free, shift, chol):
                    shift *= 10.0
                    if shift > 1e300:
                        return q, g.reshape(-1, 2), y, False, it, res, energy

                def solve(v):
                    return _band_solve(chol, np.ascontiguousarray(v))
            else:
                return q, g.reshape(-1, 2), y, False, it, res, energy
            geff = g + (A.T @ y if m else 0.0)
            res = _free_max(geff, free)
            cmax = float(np.max(np.abs(c))) if m else 0.0
            if res <= tol and cmax <= ztol:
                return q, geff.reshape(-1, 2), y, True, it, res, energy
            dmax = float(np.max(np.abs(d)))
            step = 1.0
            q_flat = q.ravel()
            if cmax > ztol:  # towards the constraints: the full step, or the turned one where it stretches less
                qn = (q_flat + d).reshape(q.shape)
                en, gn = total(qn, False)
                qt = polar_trial(q, d.reshape(q.shape), 1.0, free)
                et, gt = total(qt, False)
                if np.isfinite(et) and (et < en or not np.isfinite(en)):
                    qn = qt
                en, gn = total(qn, True)
                if not np.isfinite(en):
                    return q, geff.reshape(-1, 2), y, False, it, res, energy
            else:
                slope = float(gf @ d)
                e_round = 1e3 * np.finfo(float).eps * (abs(energy) + model.force_scale * model.n_edges * model.dl)
                while True:
                    qn = (q_flat + step * d).reshape(q.shape)
                    en, gn = total(qn, step == 1.0)
                    if np.isfinite(en) and (en <= energy + opts.armijo * step * slope or
                                            (step == 1.0 and shift == 0.0 and en <= energy + e_round)):
                        break
                    step *= 0.5
                    if step < opts.min_step:  # no descent (the energy's round-off, or a shifted Hessian): the
                        step = 1.0            # full step, judged by the force residual it leaves
                        qn = (q_flat + d).reshape(q.shape)
                        en, gn = total(qn, True)
                        if not np.isfinite(en):
                            return q, geff.reshape(-1, 2), y, False, it, res, energy
                        break
                if step != 1.0:
                    en, gn = total(qn, True)
            q, energy, g = qn, en, gn
            if step == 1.0 and shift == 0.0 and dmax <= xtol and cmax <= ztol:
                geff = g + (A.T @ y if m else 0.0)
                return q, geff.reshape(-1, 2), y, True, it, _free_max(geff, free), energy
        return q, (g + (A.T @ y if m else 0.0)).reshape(-1, 2), y, False, self.max_iter, res, energy

    def dissipation(self, q: np.ndarray, p: Pairs) -> float:
        """What the slip pairs' friction dissipated in the step: ``mu N |tan . (q_i - P(anchor))|`` each."""
        out = 0.0
        for i, a, s, st, side, nn in zip(p.slave, p.anchor, p.sigma, p.stick, p.side, p.normal):
            if st:
                continue
            tan, _ = _frame(q, s, side)
            xa, za, _, _ = _point(q, a)
            out += float(self.friction(s)) * nn * abs(float(tan @ (q[int(i)] - np.array([xa, za]))))
        return out

    def _update_pairs(self, q, q_prev, p: Pairs, y, ztol, ftol, ntol, microslip, dl, released):
        """The pairs' set corrections after a pass (module docstring): ``(pairs, changed)``."""
        keep = []
        changed = False
        moved = False
        new = {f: [] for f in ("slave", "anchor", "sigma", "stick", "sign", "side", "normal", "tangential")}
        r = 0
        for i, a, s, st, sg, side, nn in zip(p.slave, p.anchor, p.sigma, p.stick, p.sign, p.side, p.normal):
            i = int(i)
            mu = float(self.friction(s))
            jaw = bool(self.on_jaw(s))
            if st:
                tan, nrm = _frame(q, a, side)
                force = -y[r:r + 2]
                r += 2
                N, T = float(force @ nrm), float(force @ tan)
                sig = a
            else:
                tan, nrm = _frame(q, s, side)
                N = -float(y[r])
                r += 1
                T = -mu * N * sg  # the friction force on the slave
                sig = self._jaw_sigma(q, i) if jaw else _project(q, i, max(i - 1 - self.skip, 0), 1e-9)[0]
            if N < -ftol or sig < 0:  # pulling apart, or slid off the end of the master: released
                changed = True
                released[i] = True
                continue
            N = max(N, 0.0)
            if jaw:  # the jaw is smooth: a slip pair, its projection followed
                changed |= bool(st)
                if not st and (abs(sig - s) * dl > ztol or abs(N - nn) > ntol):
                    moved = True
                st, sg, T = False, 1.0, 0.0
                sig = sig if sig >= 0 else s
            elif st and abs(T) > mu * N + ftol:
                changed = True
                st, sg = False, -np.sign(T)
            elif not st and sg == 0.0:  # landed in this step (a frictionless first pass): sticks where it landed
                changed = True
                st, a, sig = True, sig, sig
            elif not st:
                xa, za, _, _ = _point(q, a)
                rel = float(tan @ (q[i] - np.array([xa, za])))
                if sg * rel < -microslip:
                    changed = True
                    st, sg, sig = True, 0.0, a
                elif abs(sig - s) * dl > ztol or abs(N - nn) > ntol:
                    moved = True
            for f, v in zip(new, (i, a, sig, st, sg, side, N, T)):
                new[f].append(v)
            keep.append(i)
        # nodes that have gone through (or lie on) a lower segment: new pairs, landing without friction first
        taken = np.zeros(len(q), dtype=np.bool_)
        taken[np.asarray(keep, dtype=int)] = True
        ci, cs, cside, ca = self.candidates(q_prev, q, ztol, dl, taken, released)
        for i, s, side, a in zip(ci, cs, cside, ca):
            changed = True
            for f, v in zip(new, (int(i), s, s, False, 0.0, side, 0.0, 0.0)):
                new[f].append(v)
        out = Pairs(np.asarray(new["slave"], dtype=int), *(np.asarray(new[f], dtype=float) for f in
                                                             ("anchor", "sigma")),
                    np.asarray(new["stick"], dtype=bool),
                    *(np.asarray(new[f], dtype=float) for f in ("sign", "side", "normal", "tangential")))
        return out, changed, moved
