"""The heavy elastica of the suspended region, solved as a boundary-value problem (Petrik et al.'s static model).

A static heavy-elastica model of the lifted part of the sheet, solved one state at a time (a *local*
method: each state knows only the previous one), with no sliding. All quantities are nondimensional
(lengths in ``L_gb``, forces in ``rho g A L_gb``, ``k_b = 2``, weight per length 1; docs/design.md section 1).
Frame: ``x`` along the table, ``z`` up, origin at the initial gripped end; the sheet lies on ``[0, l]``.

The suspended region of length ``l_s`` runs from the lift-off point ``q_C = (l_s, 0)`` (tangent ``(-1, 0)``,
zero moment) to the gripped end, where the moment is zero too. ``F_C = (F_x, F_n)`` is the force of the table
side on the suspended region at ``q_C`` (the sign convention of :func:`paperfold.manifold.sampling._shoot`).

- :class:`Lift`: for ``l_s`` growing from ``l_start``, the equilibrium with ``F_x = 0`` (no friction demand);
  ``F_n`` is the unknown fixed by the zero gripper moment (the zero-horizontal-force lift curve).
- :func:`fold_over`: ``l_s`` held, ``F_n`` raised step by step from its lift value until the gripped end comes
  down to the table (``z = 0``); ``F_x`` is the unknown fixed by the zero gripper moment.

Every state (:class:`ElasticaState`) is solved with :func:`scipy.integrate.solve_bvp` on ``t = s / l_s in [0, 1]``,
warm-started by secant extrapolation from the previous two states (natural-parameter continuation), and must stay
on the primary branch: tangent angle within ``[-pi/2, pi]`` and no point below the table. Where it cannot,
:class:`BaselineError` says why. :mod:`paperfold.baselines.sota` (Petrik et al.'s planner) and the sheet planner's
lift curve (:func:`paperfold.planning.sheet.lift_curve`) are built on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp

from paperfold.units import KB_BAR, WEIGHT_BAR

__all__ = ["BaselineError", "ElasticaState", "Fold", "Lift", "fold_over", "solve_at"]

#: relative collocation tolerance of solve_bvp (its error in positions is far below the 1e-4 L_gb target)
BVP_TOL = 1e-6
#: solve_bvp's mesh limit: a solve that needs more has left the branch (and failing solves stop early)
MAX_NODES = 3000
#: warm starts from a mesh with more nodes than this are thinned
MESH_THIN = 400
#: a point is below the table when its z is below this [L_gb]
Z_TOL = 1e-6
#: the largest gripper move between two continuation steps [L_gb] (keeps the predictor on the branch)
MAX_GRIP_STEP = 0.15
#: continuation gives up when its step falls below this fraction of the starting step
MIN_STEP_FRACTION = 1e-4
#: at most this many continuation steps per phase
MAX_STEPS = 5000


class BaselineError(ValueError):
    """The heavy elastica (and so the SOTA baseline) cannot produce a state or a path for this input; the message
    says why."""


# -- one state: the heavy elastica BVP -------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class ElasticaState:
    """One equilibrium of the suspended region: ``sol`` is solve_bvp's result on ``t = s / ls``."""

    ls: float
    fx: float
    fn: float
    sol: object

    @property
    def grip(self) -> np.ndarray:
        return self.sol.y[:2, -1].copy()

    @property
    def theta_grip(self) -> float:
        """The tangent angle ``theta_N`` [rad] at the gripped end (``alpha = pi - theta_N``:
        :func:`paperfold.manifold.quantities.grip_angle`)."""
        return float(self.sol.y[2, -1])

    def dense(self, n: int = 401) -> np.ndarray:
        """``(4, n)`` samples of ``[x, z, theta, m]`` at even ``t``."""
        return self.sol.sol(np.linspace(0.0, 1.0, n))

    def reject_reason(self, *, landed: bool = False) -> str | None:
        """``None`` on the primary branch, else why not (``landed``: the end may touch the table)."""
        n = 401
        y = self.dense(n)
        th, z = y[2], y[1]
        if th.min() < -0.5 * np.pi - 1e-9 or th.max() > np.pi + 1e-9:
            return f"the tangent angle leaves [-pi/2, pi] (min {th.min():.4f}, max {th.max():.4f}): a loop"
        interior = z[1:-1] if landed else z[1:]
        if interior.min() < -Z_TOL:
            i = int(np.argmin(interior)) + 1
            return f"part of the sheet is below the table (z = {interior.min():.2e} at s = {i / (n - 1) * self.ls:.3f})"
        return None


def _problem(ls: float, mode: str, fn_fixed: float = 0.0):
    """Right-hand side, boundary conditions and their Jacobians for solve_bvp.

    ``y = [x, z, theta, m]`` on ``t in [0, 1]``, ``s = ls t``. The internal force is
    ``n(s) = (-F_x, s - F_n)``; ``m' = -(t x n) = cos(theta) (F_n - s) - sin(theta) F_x``. Parameters:
    ``"lift"``: ``p = [F_n]`` (``F_x = 0``); ``"fold"``: ``p = [F_x]`` (``F_n = fn_fixed``);
    ``"land"``: ``p = [F_x, F_n]`` with the extra condition ``z = 0`` at the gripped end.
    """

    def forces(p):
        if mode == "lift":
            return 0.0, p[0]
        if mode == "fold":
            return p[0], fn_fixed
        return p[0], p[1]

    def fun(t, y, p):
        fx, fn = forces(p)
        c, sn = np.cos(y[2]), np.sin(y[2])
        return ls * np.vstack([c, sn, y[3] / KB_BAR, c * (fn - WEIGHT_BAR * ls * t) - sn * fx])

    def fun_jac(t, y, p):
        fx, fn = forces(p)
        c, sn = np.cos(y[2]), np.sin(y[2])
        m = t.size
        dy = np.zeros((4, 4, m))
        dy[0, 2] = -ls * sn
        dy[1, 2] = ls * c
        dy[2, 3] = ls / KB_BAR
        dy[3, 2] = ls * (-sn * (fn - WEIGHT_BAR * ls * t) - c * fx)
        dfx, dfn = -ls * sn, ls * c
        dp = np.zeros((4, len(p), m))
        if mode == "lift":
            dp[3, 0] = dfn
        elif mode == "fold":
            dp[3, 0] = dfx
        else:
            dp[3, 0], dp[3, 1] = dfx, dfn
        return dy, dp

    land = mode == "land"

    def bc(ya, yb, p):
        r = [ya[0] - ls, ya[1], ya[2] - np.pi, ya[3], yb[3]]
        return np.array(r + [yb[1]] if land else r)

    k = 2 if land else 1
    nb = 4 + k
    jac_a = np.zeros((nb, 4))
    jac_a[:4, :4] = np.eye(4)
    jac_b = np.zeros((nb, 4))
    jac_b[4, 3] = 1.0
    if land:
        jac_b[5, 1] = 1.0
    jac_p = np.zeros((nb, k))

    def bc_jac(ya, yb, p):
        return jac_a, jac_b, jac_p

    return fun, bc, fun_jac, bc_jac, forces


def _solve(ls: float, mode: str, t: np.ndarray, y: np.ndarray, p, fn_fixed: float = 0.0) -> ElasticaState | None:
    """One solve_bvp from the guess ``(t, y, p)``; ``None`` if it does not converge."""
    fun, bc, fun_jac, bc_jac, forces = _problem(ls, mode, fn_fixed)
    sol = solve_bvp(fun, bc, t, y, p=np.atleast_1d(np.asarray(p, dtype=float)), fun_jac=fun_jac, bc_jac=bc_jac,
                    tol=BVP_TOL, max_nodes=MAX_NODES)
    if not sol.success or not np.all(np.isfinite(sol.y)):
        return None
    fx, fn = forces(sol.p)
    return ElasticaState(ls=float(ls), fx=float(fx), fn=float(fn), sol=sol)


def _params(st: ElasticaState, mode: str) -> np.ndarray:
    return np.array({"lift": [st.fn], "fold": [st.fx], "land": [st.fx, st.fn]}[mode])


def _predict(prev: list[ElasticaState], a_prev: list[float], a_new: float, mode: str):
    """Secant guess at parameter ``a_new`` from the last (one or) two states: ``(t, y, p)``."""
    s1, a1 = prev[-1], a_prev[-1]
    t = s1.sol.x
    if t.size > MESH_THIN:  # solve_bvp only ever adds nodes: drop every other one, it adds back what it needs
        t = np.union1d(t[::2], [1.0])
    y1, p1 = s1.sol.sol(t), _params(s1, mode)
    if len(prev) < 2 or a1 == a_prev[-2]:
        return t, y1.copy(), p1
    s0, a0 = prev[-2], a_prev[-2]
    r = (a_new - a1) / (a1 - a0)
    return t, y1 + r * (y1 - s0.sol.sol(t)), p1 + r * (p1 - _params(s0, mode))


def _first_lift_state(ls: float) -> ElasticaState:
    """The barely lifted strip: linear beam theory as the guess (``F_n = l_s / 2``)."""
    t = np.linspace(0.0, 1.0, 41)
    s = ls * t
    phi = (ls * s**2 / 2 - s**3 / 3) / (2 * KB_BAR)  # slope of the small deflection, beam from q_C
    z = (ls * s**3 / 6 - s**4 / 12) / (2 * KB_BAR)
    y = np.vstack([ls - s, z, np.pi - phi, -(ls - s) * s / 2])
    st = _solve(ls, "lift", t, y, [0.5 * ls])
    if st is None or st.reject_reason() is not None:
        raise BaselineError(f"no lift equilibrium at the start length l_s_bar = {ls:.4g}")
    return st


def _solve_from(mode: str, prev: list[ElasticaState], a_prev: list[float], a: float) -> ElasticaState | None:
    """Solve at parameter ``a`` (``l_s`` for lift, ``F_n`` for fold) from the guess of :func:`_predict`."""
    t, y, p = _predict(prev, a_prev, a, mode)
    if mode == "lift":
        return _solve(a, "lift", t, y, p)
    return _solve(prev[-1].ls, "fold", t, y, p, fn_fixed=a)


def solve_at(mode: str, states: list[ElasticaState], params: list[float], a: float) -> ElasticaState | None:
    """Solve at parameter ``a`` from the (up to two) states just below it (``params`` ascending)."""
    i = int(np.clip(np.searchsorted(params, a), 1, len(params)))
    return _solve_from(mode, states[max(0, i - 2):i], params[max(0, i - 2):i], a)


# -- the two phases ------------------------------------------------------------------------------------

def _march(first: ElasticaState, a0: float, a_end: float | None, step0: float, step_max: float, mode: str):
    """Natural-parameter continuation from ``first`` at ``a0`` (``ls`` for lift, ``F_n`` for fold).

    Lift: up to ``a_end``; stops early (returning the reason) when a state leaves the primary branch.
    Fold: until the gripped end reaches the table; when a step would take it below, the landing state
    (end at ``z = 0``, ``F_n`` a second unknown) is solved directly. Returns the states, their parameters and
    why it stopped: ``"done"`` / ``"landed"`` (the landing state last) or why it could not go on.
    """
    states, params = [first], [a0]
    step = step0
    for _ in range(MAX_STEPS):
        if mode == "lift" and params[-1] >= a_end:
            return states, params, "done"
        a = params[-1] + step if mode == "fold" else min(params[-1] + step, a_end)
        if len(states) > 1:  # the secant guess moves the grip linearly in the step: keep that move short
            move = np.hypot(*(_predict(states[-2:], params[-2:], a, mode)[1][:2, -1] - states[-1].grip))
            if move > MAX_GRIP_STEP:
                step *= 0.8 * MAX_GRIP_STEP / move
                a = params[-1] + step
            z_guess = _predict(states[-2:], params[-2:], a, mode)[1][1, -1]
            if mode == "fold" and z_guess < 0:  # the guess passes the table: aim at the landing directly
                z1 = states[-1].grip[1]
                a_land = params[-1] + step * z1 / (z1 - z_guess)
                t, y, p = _predict(states[-2:], params[-2:], a_land, mode)
                landed = _solve(first.ls, "land", t, y, [p[0], a_land])
                if landed is not None and landed.fn > params[-1]:
                    reason = landed.reject_reason(landed=True)
                    if reason is not None:
                        return states, params, f"the landing state is not on the primary branch ({reason})"
                    return states + [landed], params + [landed.fn], "landed"
                step = 0.7 * (a_land - params[-1])
                continue
        st = _solve_from(mode, states[-2:], params[-2:], a)
        bad = st is None or np.hypot(*(st.grip - states[-1].grip)) > MAX_GRIP_STEP
        reason = None
        if not bad:
            if mode == "fold" and st.grip[1] < 0:
                landed = _land(states[-1], st)
                if landed is None:
                    bad = True
                else:
                    reason = landed.reject_reason(landed=True)
                    if reason is not None:
                        return states, params, f"the landing state is not on the primary branch ({reason})"
                    return states + [landed], params + [landed.fn], "landed"
            else:
                reason = st.reject_reason()
                bad = reason is not None
        if bad:
            step *= 0.5
            if step < MIN_STEP_FRACTION * step0:
                what = "l_s_bar" if mode == "lift" else "F_n"
                why = reason or "no equilibrium nearby (a turning point of the branch)"
                return states, params, f"continuation stalled at {what} = {params[-1]:.5g}: {why}"
            continue
        states.append(st)
        params.append(a)
        # F_n of short strips grows to hundreds of times their weight: let the fold step grow with F_n
        step = min(step * 1.5, max(step_max, 0.2 * a) if mode == "fold" else step_max)
    return states, params, f"no end after {MAX_STEPS} steps"


def _land(before: ElasticaState, after: ElasticaState) -> ElasticaState | None:
    """The state whose gripped end is on the table, between ``before`` (z > 0) and ``after`` (z < 0)."""
    z0, z1 = before.grip[1], after.grip[1]
    r = z0 / (z0 - z1)
    t = before.sol.x
    y = before.sol.y + r * (after.sol.sol(t) - before.sol.y)
    p = [before.fx + r * (after.fx - before.fx), before.fn + r * (after.fn - before.fn)]
    return _solve(before.ls, "land", t, y, p)


class Lift:
    """The lift phase, marched once from ``l_start`` up to ``l_max`` (or where it leaves the branch)."""

    def __init__(self, l_start: float, l_max: float):
        first = _first_lift_state(l_start)
        self.states, self.params, self.stop = _march(first, l_start, l_max, 0.05 * l_start, 0.1, "lift")
        self.l_max = self.params[-1]

    def at(self, ls: float) -> ElasticaState:
        """The lift state of suspended length ``ls`` (solved, warm-started from the marched ones)."""
        if ls in self.params:
            return self.states[self.params.index(ls)]
        st = solve_at("lift", self.states, self.params, ls)
        if st is None or st.reject_reason() is not None:
            raise BaselineError(f"no lift equilibrium at l_s_bar = {ls:.5g}")
        return st


@dataclass(frozen=True, eq=False)
class Fold:
    states: list
    params: list
    landed: ElasticaState


def fold_over(lift_state: ElasticaState) -> Fold:
    """Fold over at fixed ``l_s`` from a lift state: raise ``F_n`` until the end reaches the table."""
    ls, fn0 = lift_state.ls, lift_state.fn
    states, params, stop = _march(lift_state, fn0, None, 0.02 * max(fn0, 0.05), max(0.25 * ls, 0.5), "fold")
    if stop != "landed":
        raise BaselineError(f"fold-over phase at l*_bar = {ls:.5g} does not bring the end down to the table: "
                            f"{stop} (end at x_bar = {states[-1].grip[0]:.4f}, z_bar = {states[-1].grip[1]:.4f})")
    return Fold(states[:-1], params[:-1], states[-1])
