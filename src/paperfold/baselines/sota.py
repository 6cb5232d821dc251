"""The "SOTA baseline" of the paper's experiments: Petrik et al.'s static folding planner (IROS 2016/2020).

The planner on the static heavy elastica of the suspended region (:mod:`paperfold.rod.elastica`: its model, frame,
nondimensional units and the states' solve), with no sliding. Frame: ``x`` along the table, ``z`` up, origin at the
initial gripped end; the sheet lies on ``[0, l]``.

1. **Lift.** For ``l_s`` growing from ``l_start`` to ``l*``: the equilibrium with ``F_x = 0`` (no friction
   demand); ``F_n`` is the unknown fixed by the zero gripper moment (:class:`paperfold.rod.elastica.Lift`).
2. **Fold over.** ``l_s = l*`` held, ``F_n`` raised step by step from its lift value until the gripped end
   comes down to the table (``z = 0``); ``F_x`` is the unknown fixed by the zero gripper moment
   (:func:`paperfold.rod.elastica.fold_over`). This friction demand ``|F_x| / F_n`` is what the baseline ignores
   when planning; it is recorded.
3. ``l*`` is chosen by bracketing + Brent's method so that the end lands at ``x = C``.

Where the method cannot reach ``C`` it raises :class:`paperfold.rod.elastica.BaselineError`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from paperfold.config import paper
from paperfold.manifold.quantities import friction_demand, grip_angle
from paperfold.rod.elastica import BaselineError, ElasticaState, Fold, Lift, fold_over, solve_at

__all__ = ["SotaPath", "scenario_path", "sota_path"]


# -- the planner --------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SotaPath:
    """A SOTA-baseline gripper path (nondimensional, docs/design.md frame).

    Attributes
    ----------
    x_bar, z_bar : gripper positions (the gripped end ``q_N``), first the barely lifted end next to the
        origin, last the end on the table at ``(c_bar, 0)``.
    alpha : ``pi - theta_N`` [rad] (0 flat, pi folded over pointing +x), the gripper angle with no moment.
    ls_bar : suspended length of each state (grows in phase 1, equal to ``l_star`` in phase 2).
    fx_bar, fn_bar : force of the table side on the suspended region at ``q_C`` (``fx_bar = 0`` in phase 1).
    phase : 1 lift, 2 fold over.
    l_star, c_bar : the chosen suspended length and the crease target.

    Every point is an equilibrium solved on its own (nothing is interpolated); within each phase the points
    are evenly spaced in gripper arc length (to a few per cent). Metres: multiply lengths by ``L_gb``.
    """

    x_bar: np.ndarray
    z_bar: np.ndarray
    alpha: np.ndarray
    ls_bar: np.ndarray
    fx_bar: np.ndarray
    fn_bar: np.ndarray
    phase: np.ndarray
    l_star: float
    c_bar: float

    @property
    def friction_demand(self) -> np.ndarray:
        """``|F_x| / F_n`` along the path: the friction coefficient the table must supply for no sliding."""
        return friction_demand(self.fx_bar, self.fn_bar)

    def __len__(self) -> int:
        return len(self.x_bar)


def _resample(states: list[ElasticaState], params: list[float], n: int, mode: str) -> list[ElasticaState]:
    """``n >= 2`` states evenly spaced in gripper arc length, first and last kept, each solved anew.

    The parameter (``l_s`` or ``F_n``) of each target is a monotone cubic interpolation of the marched
    states' parameter against their gripper arc length; the spacing comes out even to a few per cent.
    """
    grips = np.array([st.grip for st in states])
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(grips, axis=0).T))])
    keep = np.concatenate([[True], np.diff(arc) > 0])
    targets = PchipInterpolator(arc[keep], np.asarray(params)[keep])(np.linspace(0.0, arc[-1], n))
    out = [states[0]]
    for a in targets[1:-1]:
        st = solve_at(mode, states, params, float(a))
        if st is None:
            raise BaselineError(f"re-solving the {mode} phase at {a:.5g} failed")
        out.append(st)
    out.append(states[-1])
    return out


#: a first guess of l* from the landing point x_land(l*) of a scan (only where to start bracketing)
_GUESS_L = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5)
_GUESS_X = (0.500, 1.005, 1.525, 2.077, 2.684, 3.369, 4.150, 5.037, 6.024, 7.087, 8.183)


def _find_l_star(landing_x, l_min: float, l_max: float, c_bar: float, tol: float, limit: str) -> float:
    """The root of ``landing_x(l*) = x_land - c_bar`` in ``[l_min, l_max]``: bracket it, then Brent.

    ``landing_x`` raises :class:`BaselineError` where the fold-over phase fails; such an ``l*`` bounds the
    bracket (bisected down to 1e-3) and, when no valid ``l*`` reaches ``c_bar``, its reason is reported.
    """
    cache: dict[float, float | BaselineError] = {}

    def f(ls: float):
        if ls not in cache:
            try:
                cache[ls] = landing_x(ls)
            except BaselineError as e:
                cache[ls] = e
        return cache[ls]

    def fail(best: float, why: str):
        raise BaselineError(f"no l* in [{l_min:.4g}, {l_max:.4g}] (up to {limit}) brings the end to c_bar = "
                            f"{c_bar:.5g}: the end lands at most at x_bar = {c_bar + best:.5g}{why}")

    l0 = float(np.clip(np.interp(c_bar, _GUESS_X, _GUESS_L, left=c_bar), l_min, l_max))
    f0 = f(l0)
    lo = hi = bad = None  # f(lo) < 0 < f(hi); bad: failed
    if isinstance(f0, BaselineError):
        bad = l0
    elif f0 < 0:
        lo = l0
    else:
        hi = l0
    if bad is not None:  # the guess failed: look below it
        cand = l0
        while lo is None and hi is None:
            cand = max(l_min, cand - 0.25 * max(cand, 1.0))
            fc = f(cand)
            if not isinstance(fc, BaselineError):
                lo, hi = (cand, None) if fc < 0 else (None, cand)
            elif cand == l_min:
                raise BaselineError(f"the fold-over phase fails for every l* tried down to {l_min:.4g}: {fc}")
            else:
                bad = cand
    while hi is None:  # go up
        if lo >= l_max:
            fail(f(lo), "")
        cand = min(l_max, lo + 1.1 * abs(f(lo)) + 0.02) if bad is None else 0.5 * (lo + bad)
        fc = f(cand)
        if isinstance(fc, BaselineError):
            bad = cand
            if bad - lo < 1e-3:
                fail(f(lo), f" (for larger l* the fold-over phase fails: {fc})")
        elif fc < 0:
            lo = cand
        else:
            hi = cand
    while lo is None:  # go down
        if hi <= l_min:
            raise BaselineError(f"even the shortest lift (l_s_bar = {l_min:.4g}) lands the end beyond c_bar = "
                                f"{c_bar:.5g} (at x_bar = {c_bar + f(hi):.5g})")
        cand = max(l_min, hi - f(hi) / 2.5 - 0.02) if bad is None or bad > hi else 0.5 * (hi + bad)
        fc = f(cand)
        if isinstance(fc, BaselineError):
            bad = cand
            if hi - bad < 1e-3:
                raise BaselineError(f"no l* brings the end to c_bar = {c_bar:.5g}: the end lands at least at "
                                    f"x_bar = {c_bar + f(hi):.5g} (for smaller l* the fold-over phase fails: {fc})")
        elif fc > 0:
            hi = cand
        else:
            lo = cand
    for x in (lo, hi):
        if abs(f(x)) <= 0.25 * tol:
            return x

    def g(ls):
        v = f(ls)
        if isinstance(v, BaselineError):
            raise v
        return v

    return float(brentq(g, lo, hi, xtol=0.1 * tol, rtol=4 * np.finfo(float).eps))


def sota_path(c_bar: float, *, l_start_bar: float, length_bar: float | None = None, n_lift: int = 120,
              n_fold: int = 120, tol_bar: float = 1e-4) -> SotaPath:
    """Plan the SOTA baseline's gripper path for crease target ``c_bar`` (nondimensional).

    Parameters
    ----------
    c_bar : where the gripped end must land, ``C / L_gb`` (``length_bar`` for a half fold).
    l_start_bar : suspended length of the first state (about 1 cm: ``0.01 / L_gb``); the first point lies
        within ``l_start_bar**4 / 48`` of the origin (small-deflection lift: ``z = l_s^4 / 48``).
    length_bar : sheet length ``l / L_gb``: ``l*`` cannot exceed it (default ``c_bar``: the sheet must at
        least reach the crease target).
    n_lift, n_fold : points of each phase, evenly spaced in gripper arc length; phase 2 repeats no point
        of phase 1, so the path has ``n_lift + n_fold`` points.
    tol_bar : the end lands within this of ``(c_bar, 0)``.

    Returns
    -------
    SotaPath

    Raises
    ------
    BaselineError
        Bad input, or the method cannot reach ``C`` (the message says why: no ``l*`` brings the end there,
        or a phase leaves the primary branch). No path is made up.
    """
    for name, v in (("c_bar", c_bar), ("l_start_bar", l_start_bar), ("tol_bar", tol_bar)):
        if not (isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v) and v > 0):
            raise BaselineError(f"{name} must be a finite positive number, got {v!r}")
    length_bar = float(c_bar if length_bar is None else length_bar)
    if not (np.isfinite(length_bar) and length_bar > 0):
        raise BaselineError(f"length_bar must be a finite positive number, got {length_bar!r}")
    if c_bar > length_bar + tol_bar:
        raise BaselineError(f"c_bar = {c_bar:.5g} lies beyond the sheet (length_bar = {length_bar:.5g})")
    if l_start_bar >= length_bar:
        raise BaselineError(f"l_start_bar = {l_start_bar:.5g} must be shorter than the sheet ({length_bar:.5g})")
    if int(n_lift) < 2 or int(n_fold) < 1:
        raise BaselineError(f"need n_lift >= 2 and n_fold >= 1, got {n_lift}, {n_fold}")

    lift = Lift(float(l_start_bar), length_bar)
    folds: dict[float, Fold] = {}

    def landing_x(ls: float) -> float:
        if ls not in folds:
            folds[ls] = fold_over(lift.at(ls))
        return folds[ls].landed.grip[0] - c_bar

    limit = "the sheet length" if lift.l_max >= length_bar else f"where the lift phase stops ({lift.stop})"
    l_star = _find_l_star(landing_x, float(l_start_bar), lift.l_max, c_bar, tol_bar, limit)
    fold = folds.get(l_star) or fold_over(lift.at(l_star))
    end = fold.landed.grip
    if abs(end[0] - c_bar) > tol_bar:
        raise BaselineError(f"l* = {l_star:.6g} lands the end at x_bar = {end[0]:.6g}, not within {tol_bar} of "
                            f"c_bar = {c_bar:.6g}")

    # the path: lift states up to l*, then the fold states up to the landing
    i = int(np.searchsorted(lift.params, l_star))
    lift_states = lift.states[:i] + [lift.at(l_star)]
    lift_params = lift.params[:i] + [l_star]
    ph1 = _resample(lift_states, lift_params, int(n_lift), "lift")
    fold_states = fold.states + [fold.landed]
    fold_params = fold.params + [fold.landed.fn]
    ph2 = _resample(fold_states, fold_params, int(n_fold) + 1, "fold")[1:]
    states = ph1 + ph2
    grips = np.array([st.grip for st in states])
    return SotaPath(
        x_bar=grips[:, 0], z_bar=grips[:, 1], alpha=np.array([grip_angle(st.theta_grip) for st in states]),
        ls_bar=np.array([st.ls for st in states]), fx_bar=np.array([st.fx for st in states]),
        fn_bar=np.array([st.fn for st in states]),
        phase=np.array([1] * len(ph1) + [2] * len(ph2)), l_star=float(l_star), c_bar=float(c_bar),
    )


def scenario_path(paper_name: str, crease, *, start_m: float = 0.01, **kw) -> SotaPath:
    """:func:`sota_path` for a paper of the default config and a crease ``C`` [m] or ``"half"``.

    ``start_m`` is the first suspended length [m] (1 cm); other keywords go to :func:`sota_path`.
    """
    pp = paper(paper_name)
    c_m = pp.length if crease == "half" else float(crease)
    return sota_path(c_m / pp.lgb, l_start_bar=start_m / pp.lgb, length_bar=pp.length / pp.lgb, **kw)
