"""Samples of the force manifold: equilibria of the suspended region (docs/design.md section 2).

All quantities are nondimensional (lengths in ``L_gb``, forces in ``rho g A L_gb``, ``k_b = 2``, weight per
length 1). The suspended region runs from the lift-off point ``q_C = (l_s, 0)`` to the gripped end
``q_N = (x, z)``. Its discrete rod has a ghost node at ``(l_s + dl, 0)`` on the table, so that the edge
ghost -> ``q_C`` clamps the tangent at ``q_C`` to ``(-1, 0)``. The bending moment at ``q_C`` vanishes when the
turning angle there is zero, i.e. when the first suspended node also lies on the table line: ``z_2 = 0``.
That one extra equation, with one extra unknown ``mu``, makes an augmented (bordered) Newton system:

* along a family of fixed ``l_s`` (dataset shards), ``mu`` moves the grip along a direction normal to
  the family's tangent (pseudo-arclength continuation in the grip plane);
* for one grip position (``simulate-point``), ``mu`` is ``l_s`` itself.

The grip is pinned (free rotation), so ``M_N = 0`` holds by construction.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from tqdm import tqdm

from paperfold.manifold.quantities import friction_demand, grip_angle_of_edge
from paperfold.rod import continuation as cont
from paperfold.rod.model import Constraints, RodModel
from paperfold.rod.statics import SolverOptions
from paperfold.units import KB_BAR, WEIGHT_BAR

__all__ = [
    "Family",
    "rescale",
    "seed_state",
    "SampleConfig",
    "SuspendedState",
    "REJECT_REASONS",
    "suspended_model",
    "trace_family",
    "simulate_point",
    "simulate_along",
    "PointError",
]

#: why a traced equilibrium is not kept (the per-shard summary counts each)
REJECT_REASONS = ("fn_negative", "below_table", "loop", "near_flat", "taut", "under_resolved", "unconverged")

#: a strip whose chord q_C -> grip falls short of its arc length by less than this fraction is "taut":
#: nearly straight under a large tension, its l_s is ill-determined by the grip position
MIN_SLACK = 2e-3

#: the boundary layer at q_C of a strip under tension F_t, ``sqrt(k_b / F_t)``, must span this many edges;
#: thinner layers (the taut, barely lifted strips at lambda >> 1) are not resolved by the discretisation
MIN_LAYER_EDGES = 5.0

#: states whose grip is this close to the flat state [L_gb] are not kept: next to the bifurcation from
#: the flat sheet l_s depends so steeply on the grip position that no discretisation pins it to 0.2 %
NEAR_FLAT_RADIUS = 0.1


@dataclass(frozen=True)
class SampleConfig:
    """Discretisation and continuation settings of the suspended-region simulations (nondimensional)."""

    dl: float = 0.0125  # target edge length of the suspended region [L_gb]
    min_edges: int = 80
    ks: float = 5.0e6
    step: float = 0.03  # target spacing of samples along a family in the (x_bar, z_bar) plane
    max_samples: int = 4000
    rtol: float = 1e-10
    max_iter: int = 30

    def n_edges(self, ls: float) -> int:
        """Edges of the suspended region of length ``ls``: edge length about ``dl``, at least ``min_edges``."""
        return max(self.min_edges, int(np.ceil(ls / self.dl)))

    def __post_init__(self) -> None:
        if self.min_edges < 8:
            raise ValueError(f"min_edges must be >= 8, got {self.min_edges}")
        for f in ("dl", "ks", "step"):
            if not getattr(self, f) > 0:
                raise ValueError(f"{f} must be positive, got {getattr(self, f)!r}")


def suspended_model(ls: float, cfg: SampleConfig, n: int | None = None) -> RodModel:
    """Rod of the suspended region of length ``ls`` plus the ghost edge on the table.

    Node 0 is the ghost node, node 1 is ``q_C``, node ``n_edges + 1`` the grip. The ghost edge is table
    material: it carries no weight here; ``q_C`` and the grip carry half an edge each.
    """
    n = cfg.n_edges(ls) if n is None else n
    dl = ls / n
    w = np.full(n + 2, WEIGHT_BAR * dl)
    w[0] = 0.0
    w[1] *= 0.5
    w[-1] *= 0.5
    return RodModel(n_edges=n + 1, dl=dl, ks=cfg.ks, kb=KB_BAR, node_weights=w)


def _constraints(ls: float, dl: float, grip) -> Constraints:
    return Constraints([0, 1, -1], [[ls + dl, 0.0], [ls, 0.0], grip])


@dataclass(frozen=True)
class SuspendedState:
    """One equilibrium of the suspended region (nondimensional)."""

    ls: float
    q: np.ndarray  # (n_edges + 2, 2), ghost node first
    grip: np.ndarray
    fc: np.ndarray  # force of the table side on the suspended region at q_C
    converged: bool
    iterations: int
    residual_norm: float
    message: str = ""

    @property
    def ft(self) -> float:
        return float(abs(self.fc[0]))

    @property
    def fn(self) -> float:
        return float(self.fc[1])

    @property
    def lam(self) -> float:
        return friction_demand(self.fc[0], self.fc[1])

    @property
    def alpha(self) -> float:
        """``pi - theta_N``: 0 flat, pi folded over pointing +x [rad]."""
        return grip_angle_of_edge(self.q[-1] - self.q[-2])

    def tangent_angles(self) -> np.ndarray:
        """Unwrapped tangent angles of the suspended edges, starting at pi at ``q_C``."""
        e = np.diff(self.q[1:], axis=0)
        th = np.unwrap(np.arctan2(e[:, 1], e[:, 0]))
        return th + 2 * np.pi * np.round((np.pi - th[0]) / (2 * np.pi))

    @property
    def kappa_max(self) -> float:
        """The largest curvature of the suspended region [1/L_gb]: the largest turning angle between two
        consecutive edges (ghost edge -> q_C included) over the edge length, ``max |phi_i| / dl``."""
        e = np.diff(self.q, axis=0)
        cross = e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0]
        dot = e[:-1, 0] * e[1:, 0] + e[:-1, 1] * e[1:, 1]
        return float(np.max(np.abs(np.arctan2(cross, dot)))) / (self.ls / (len(self.q) - 2))

    @cached_property
    def margins(self) -> tuple[float, float, float]:
        """The shape's validity margins (computed once): the lowest suspended node's height and the range
        ``(theta_min, theta_max)`` of :meth:`tangent_angles` (compiled, the same arithmetic)."""
        th0, lo, hi = cont.unwrapped_angle_range(self.q[1:])
        shift = 2 * np.pi * np.round((np.pi - th0) / (2 * np.pi))
        return float(self.q[2:, 1].min()), float(lo + shift), float(hi + shift)

    def reject_reason(self) -> str | None:
        """``None`` for a valid sample, else one of :data:`REJECT_REASONS` (computed once)."""
        return self._reject_reason

    @cached_property
    def _reject_reason(self) -> str | None:
        if not self.converged:
            return "unconverged"
        z_min, th_min, th_max = self.margins
        if th_min < -0.5 * np.pi - 1e-9 or th_max > np.pi + 1e-9:
            return "loop"
        if z_min < -1e-9 * self.ls:
            return "below_table"
        if self.fn < 0.0:
            return "fn_negative"
        if np.hypot(*self.grip) < NEAR_FLAT_RADIUS:
            return "near_flat"
        if 1.0 - np.hypot(self.grip[0] - self.ls, self.grip[1]) / self.ls < MIN_SLACK:
            return "taut"
        dl = self.ls / (len(self.q) - 2)
        if self.ft > 0 and np.sqrt(KB_BAR / self.ft) < MIN_LAYER_EDGES * dl:
            return "under_resolved"
        return None


#: the extra equation of the augmented solves: the flat index of ``z`` of node 2 (zero moment at q_C)
Z2 = 2 * 2 + 1


def _grip_line(ls: float, cfg: SampleConfig, point, direction, model: RodModel | None = None) -> cont.GripLine:
    """The augmented unknown ``mu``: the grip's offset along ``direction`` from ``point``, at fixed ``l_s``."""
    model = model or suspended_model(ls, cfg)
    return cont.GripLine(model, lambda grip: _constraints(ls, model.dl, grip), point, direction)


def _free_length(grip, cfg: SampleConfig, n: int) -> cont.FreeLength:
    """The augmented unknown ``mu``: ``l_s`` itself at a fixed grip, with ``n`` edges (the unknowns keep their
    size while ``l_s`` changes)."""
    grip = np.asarray(grip, dtype=float)
    # suspended_model(mu, cfg, n) and _constraints(mu, mu / n, grip), as a rod scaled by mu (solved compiled)
    factors = np.ones(n + 2)
    factors[0], factors[1], factors[-1] = 0.0, 0.5, 0.5
    zero = np.zeros(2)
    return cont.ScaledRod(n + 1, n, cfg.ks, KB_BAR, WEIGHT_BAR, factors, [0, 1, -1], [zero, zero, grip],
                          [[1.0, 0.0], [1.0, 0.0], zero], [[1.0, 0.0], zero, zero])


def _solve(problem, mu0: float, q0: np.ndarray, cfg: SampleConfig, ls: float | None = None
           ) -> tuple[SuspendedState, float]:
    """:func:`paperfold.rod.continuation.solve_augmented` with the zero-moment equation ``z_2 = 0``: the state
    and the final ``mu``; ``ls`` is the suspended length (None: ``mu`` is)."""
    opts = SolverOptions(rtol=cfg.rtol, xtol=1e-8, max_iter=cfg.max_iter)
    sol = cont.solve_augmented(problem, mu0, q0, Z2, opts, (lambda mu: mu) if ls is None else (lambda mu: ls))
    q, grad = sol.q, sol.grad
    fc = grad[1] + grad[0]  # reactions of the ghost node and q_C: the table side's force
    state = SuspendedState(
        ls=sol.mu if ls is None else ls, q=q, grip=q[-1].copy(), fc=fc,
        converged=sol.converged, iterations=sol.iterations, residual_norm=sol.residual_norm,
        message="converged" if sol.converged else f"no convergence (residual {sol.residual_norm:.2e})",
    )
    return state, sol.mu


def _shoot(ls: float, fx: float, fn: float):
    """Continuous elastica from q_C (tangent (-1, 0), zero moment) under the table force (fx, fn)."""
    def rhs(_s, y):
        c, sn = np.cos(y[2]), np.sin(y[2])
        return [c, sn, y[3] / KB_BAR, -(c * y[5] - sn * y[4]), 0.0, WEIGHT_BAR]

    # y = [x, z, theta, m, n_x, n_z]; n(s) is the force of the material beyond s, so n(0) = -F_C
    return solve_ivp(rhs, (0.0, ls), [ls, 0.0, np.pi, 0.0, -fx, -fn], method="DOP853", rtol=1e-9, atol=1e-11,
                     dense_output=True)


#: end moments of the vectorised scan smaller than this are shot again one by one (:func:`_end_moments`): the
#: scan's and the single shots' end moments differ by up to ~2e-6 (their step sizes differ), so a sign closer to
#: zero than this is taken from the single shot that the root search itself uses
SCAN_RESHOOT = 1e-4


def _end_moments(ls: float, fxs: np.ndarray, fn: float) -> np.ndarray:
    """End moments of :func:`_shoot` for each ``F_x`` of ``fxs``: all the shots integrated together as one
    system (vectorised over the shots; its adaptive steps are those of the hardest shot), those within
    :data:`SCAN_RESHOOT` of zero shot again singly, so that their signs are the root search's."""
    m = len(fxs)

    def rhs(_s, y):
        y = y.reshape(6, m)
        c, sn = np.cos(y[2]), np.sin(y[2])
        out = np.empty_like(y)
        out[0], out[1], out[2] = c, sn, y[3] / KB_BAR
        out[3] = -(c * y[5] - sn * y[4])
        out[4], out[5] = 0.0, WEIGHT_BAR
        return out.ravel()

    y0 = np.empty((6, m))
    y0[0], y0[1], y0[2], y0[3], y0[4], y0[5] = ls, 0.0, np.pi, 0.0, -np.asarray(fxs), -fn
    sol = solve_ivp(rhs, (0.0, ls), y0.ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    m_end = sol.y[:, -1].reshape(6, m)[3].copy()
    for i in np.flatnonzero(~(np.abs(m_end) >= SCAN_RESHOOT)):
        m_end[i] = _shoot(ls, fxs[i], fn).y[3, -1]
    return m_end


def default_fn_fraction(ls: float) -> float:
    """Where along the family of ``ls`` to seed it, as ``F_n / l_s``: inside the bulk of the family.

    Long strips fold over with the table carrying less than their weight; short ones (``l_s`` of a few
    ``L_gb`` or less) spend most of their family pressed down, at ``F_n`` many times their weight.
    """
    return 0.5 * max(1.0, (3.0 / ls) ** 3)


def seed_state(ls: float, cfg: SampleConfig, fn_fraction: float | None = None) -> np.ndarray:
    """Node positions of a primary-branch equilibrium of suspended length ``ls`` (a family's seed).

    Shooting on the continuous elastica at ``F_n = fn_fraction * ls`` (the table carrying that share of
    the weight): scan ``F_x`` for a zero end moment on a valid shape (:func:`_end_moments`), find it by a
    root search on single shots, then sample it at the DER nodes. The DER solve that follows corrects the
    O(dl^2) difference.
    """
    if fn_fraction is None:
        fn_fraction = default_fn_fraction(ls)
    fn = fn_fraction * ls
    span = 4.0 * max(ls, fn) + 2.0
    fxs = np.linspace(-span, span, 121)
    m_end = _end_moments(ls, fxs, fn)
    for i in np.flatnonzero(np.sign(m_end[:-1]) != np.sign(m_end[1:])):
        fx = brentq(lambda f: _shoot(ls, f, fn).y[3, -1], fxs[i], fxs[i + 1], xtol=1e-12)
        sol = _shoot(ls, fx, fn)
        th, z = sol.y[2], sol.y[1]
        if z.min() >= -1e-9 * ls and th.max() <= np.pi + 1e-9 and th.min() >= -0.5 * np.pi:
            n = cfg.n_edges(ls)
            dl = ls / n
            q = np.empty((n + 2, 2))
            q[0] = (ls + dl, 0.0)
            q[1:] = sol.sol(dl * np.arange(n + 1))[:2].T
            return q
    raise RuntimeError(f"no primary-branch equilibrium found for ls = {ls} at F_n = {fn_fraction} ls")


def trace_family(ls: float, cfg: SampleConfig = SampleConfig(), seed: np.ndarray | None = None):
    """Trace the equilibria of fixed suspended length ``ls`` by pseudo-arclength continuation.

    Starts from ``seed`` (node positions of a nearby equilibrium, e.g. a neighbouring family's scaled to
    this ``ls``) or from :func:`seed_state`, then marches in the grip plane with spacing ``cfg.step`` in
    both directions: towards the barely lifted end until ``F_n`` turns negative, and towards folded far
    over until the shape loops, dips below the table or the grip reaches the table. Returns the
    :class:`Family`: the :class:`SuspendedState` objects in order along the family, valid or not (the
    caller counts rejects), and which of them is the corrected seed.
    """
    if not ls > 0:
        raise ValueError(f"ls must be positive, got {ls!r}")
    model = suspended_model(ls, cfg)
    q = seed_state(ls, cfg) if seed is None else np.asarray(seed, dtype=float)
    p0 = q[-1].copy()

    # correct the seed along the direction from q_C to the grip: transverse to the family, which runs
    # around q_C (a horizontal or vertical direction is tangent to it at its top or its sides)
    radial = (p0 - np.array([ls, 0.0])) / np.linalg.norm(p0 - np.array([ls, 0.0]))
    first, _ = _solve(_grip_line(ls, cfg, p0, radial, model), 0.0, q, cfg, ls)
    if not first.converged:
        return Family(ls, [first], 0)
    stalled = []
    back, fwd = (list(_march(first, direction, model, cfg, stalled)) for direction in (-1.0, 1.0))
    states = back[::-1] + [first] + fwd
    anchor = len(back)
    if states[0].fn > states[-1].fn:  # order from the barely lifted end (small F_n) to folded over
        states, anchor = states[::-1], len(states) - 1 - anchor
    return Family(ls, states, anchor, stalled=bool(stalled))


@dataclass
class Family:
    """The traced equilibria of one suspended length; ``states[anchor]`` is the corrected seed."""

    ls: float
    states: list[SuspendedState]
    anchor: int
    #: continuation gave up before the family left the valid region (so part of it is missing)
    stalled: bool = False

    @property
    def seed(self) -> SuspendedState:
        return self.states[self.anchor]

    @property
    def n_valid(self) -> int:
        return sum(st.reject_reason() is None for st in self.states)

    @property
    def middle(self) -> SuspendedState:
        """The middle one of the valid states (the anchor if there is none): a neighbour's seed."""
        valid = [st for st in self.states if st.reject_reason() is None]
        return valid[len(valid) // 2] if valid else self.seed


def rescale(state: SuspendedState, ls: float, cfg: SampleConfig, n: int | None = None) -> np.ndarray:
    """A neighbouring family's equilibrium mapped to suspended length ``ls``: a seed for that family.

    The shape is scaled by ``ls / state.ls`` about the origin (so q_C lands on ``(ls, 0)``) and resampled
    to ``n`` edges (default: the node count of ``ls``).
    """
    n = cfg.n_edges(ls) if n is None else n
    dl = ls / n
    src = state.q[1:] * (ls / state.ls)
    s_src = np.linspace(0.0, ls, len(src))
    s_new = dl * np.arange(n + 1)
    q = np.empty((n + 2, 2))
    q[0] = (ls + dl, 0.0)
    q[1:, 0] = np.interp(s_new, s_src, src[:, 0])
    q[1:, 1] = np.interp(s_new, s_src, src[:, 1])
    return q


def _march(state: SuspendedState, direction: float, model: RodModel, cfg: SampleConfig, stalled: list):
    """Pseudo-arclength steps from ``state``; ``direction`` picks the way along the family.

    Appends to ``stalled`` if it gives up (step below its minimum) before the family ends.
    """
    h = cfg.step
    h_min = 1e-3 * cfg.step
    pts = [state.grip.copy()]
    prev_q, h_prev = None, h
    tangent = None
    count = 0
    while count < cfg.max_samples:
        if len(pts) >= 2:
            t = pts[-1] - pts[-2]
            tangent = t / np.linalg.norm(t)
        else:
            tangent = direction * _family_tangent(state, model, cfg)
        nrm = np.array([-tangent[1], tangent[0]])
        pred = pts[-1] + h * tangent
        # secant predictor of the shape, applied as edge rotations and closed at the predicted grip (a
        # Cartesian extrapolation would stretch the edges and cost Newton iterations to undo)
        d = np.zeros_like(state.q) if prev_q is None else (state.q - prev_q) * (h / h_prev)
        line = _grip_line(state.ls, cfg, pred, nrm, model)
        q_guess = cont.polar_predictor(state.q, d, 1.0, line.constraints(0.0))
        new, mu = _solve(line, 0.0, q_guess, cfg, state.ls)
        reason = new.reject_reason() if new.converged else "unconverged"
        # the family leaves the valid region: past these it does not come back (towards the barely lifted
        # end it only grows tauter and flatter; towards the other end it dips below the table or loops)
        ends = reason in ("loop", "below_table", "fn_negative", "taut", "near_flat", "under_resolved")
        ends = ends or new.grip[1] <= 0.0
        # a failed correction, a large normal correction or leaving the valid region with a long step
        # (possibly a jump to another branch) is retried with half the step; the family ends where even a
        # short step leaves the valid region
        # a step that moves the shape far more than the grip is a jump to another branch
        jump = reason != "unconverged" and float(np.max(np.abs(new.q - state.q))) > 10.0 * h + 1e-3
        if reason == "unconverged" or jump or abs(mu) > 0.5 * h or (ends and h > cfg.step / 8):
            h *= 0.5
            if h < h_min:
                stalled.append(direction)
                return
            continue
        prev_q, h_prev = state.q, h
        state = new
        pts.append(new.grip.copy())
        count += 1
        yield new
        if ends:
            return
        if new.iterations <= 4:
            h = min(cfg.step, 1.5 * h)


def _family_tangent(state: SuspendedState, model: RodModel, cfg: SampleConfig) -> np.ndarray:
    """Tangent of the family at ``state`` in the grip plane (:func:`paperfold.rod.continuation.family_tangent`),
    oriented towards increasing F_n."""
    t = cont.family_tangent(model, _constraints(state.ls, model.dl, state.grip), state.q, Z2)
    # orientation: the family point a little way along t (corrected along the normal) has the larger F_n?
    eps = 0.2 * cfg.step
    other, _ = _solve(_grip_line(state.ls, cfg, state.grip + eps * t, (-t[1], t[0]), model), 0.0, state.q, cfg,
                      state.ls)
    return t if other.fn >= state.fn else -t


def _fresh_family(ls: float, cfg: SampleConfig) -> Family | None:
    """The family of ``ls`` seeded by shooting, or ``None`` where no primary-branch seed is found."""
    try:
        return trace_family(ls, cfg)
    except RuntimeError:
        return None


#: columns of a shard, nondimensional (forces in rho g A L_gb); ``fx_bar`` is the signed horizontal component
#: of F_C (``ft_bar = |fx_bar|``: the sign tells the two sides of a low-lambda canyon apart, which the neural
#: force manifold needs to fit the canyon's V without rounding it off); the last three record the shape's
#: validity margins (lowest suspended node, range of the tangent angle) so rows can be checked later;
#: ``kappa_bar_max`` is the largest curvature of the suspended region, ``kappa_max L_gb`` (the bending limit of the
#: sheet planner, :mod:`paperfold.planning.sheet`)
SAMPLE_COLUMNS = ("x_bar", "z_bar", "lambda", "alpha", "ls_bar", "ft_bar", "fn_bar", "fx_bar",
                  "min_node_z_bar", "theta_min", "theta_max", "kappa_bar_max")


def _row(st: SuspendedState) -> tuple[float, ...]:
    return (float(st.grip[0]), float(st.grip[1]), st.lam, st.alpha, st.ls, st.ft, st.fn, float(st.fc[0]),
            *st.margins, st.kappa_max)


def sample_shard(ls_values, cfg: SampleConfig = SampleConfig(), progress: bool = False) -> tuple[dict, dict]:
    """Trace the families of the given suspended lengths (ascending), each seeded from the previous one.

    Returns ``(columns, summary)``: ``columns`` maps :data:`SAMPLE_COLUMNS` to arrays of the valid samples;
    ``summary`` counts rows kept, rejected by reason, families, failed families and the families whose
    continuation from the neighbour stalled and were seeded afresh.
    """
    ls_values = np.asarray(ls_values, dtype=float)
    if np.any(np.diff(ls_values) <= 0):
        raise ValueError("ls values of a shard must be strictly ascending")
    rows: list[tuple[float, ...]] = []
    reasons: Counter = Counter()
    failed: list[float] = []
    retried: list[float] = []
    prev: Family | None = None
    for ls in tqdm(ls_values, desc="families", unit="ls", disable=not progress, mininterval=2.0):
        fam = None
        if prev is not None:
            fam = trace_family(ls, cfg, seed=rescale(prev.middle, ls, cfg))
        # no neighbour, a failed seed, a stalled continuation or a family far shorter than its neighbour:
        # seed afresh by shooting and keep the better of the two
        if fam is None or not fam.seed.converged or fam.stalled or fam.n_valid < 0.5 * prev.n_valid:
            if fam is not None:
                retried.append(float(ls))
            fresh = _fresh_family(ls, cfg)
            if fresh is not None and fresh.seed.converged and (
                fam is None or not fam.seed.converged or fresh.n_valid > fam.n_valid or not fresh.stalled
            ):
                fam = fresh
        if fam is None or not fam.seed.converged:
            failed.append(float(ls))
            prev = None
            continue
        prev = fam
        for st in fam.states:
            reason = st.reject_reason()
            if reason is None:
                rows.append(_row(st))
            reasons[reason or "kept"] += 1
    arr = np.array(rows, dtype=float).reshape(-1, len(SAMPLE_COLUMNS))
    columns = {k: arr[:, i].copy() for i, k in enumerate(SAMPLE_COLUMNS)}
    summary = {
        "families": int(len(ls_values)),
        "families_failed": failed,
        "families_reseeded": retried,
        "rows_kept": int(reasons.pop("kept", 0)),
        "rows_rejected": {r: int(reasons.get(r, 0)) for r in REJECT_REASONS},
    }
    return columns, summary


class PointError(ValueError):
    """A grip position with no valid equilibrium on the primary branch."""


#: the largest suspended length of the force manifold (paper Sec. IV-A)
LS_MAX = 6.84


def simulate_point(x_bar: float, z_bar: float, cfg: SampleConfig = SampleConfig(), ls_max: float = LS_MAX):
    """The equilibrium for one grip position, reached by continuation on the primary branch.

    Traces the family of a nearby suspended length (from the barely lifted end's side, seeded on the
    primary branch), takes its state nearest to the target and moves the grip in a straight line to the
    target with ``l_s`` as the extra unknown. Raises :class:`PointError` saying why when there is none.
    """
    p = np.array([x_bar, z_bar], dtype=float)
    if not np.all(np.isfinite(p)):
        raise PointError(f"grip position must be finite, got ({x_bar}, {z_bar})")
    if z_bar <= 0:
        raise PointError(f"z_bar = {z_bar} is not above the table (z_bar must be > 0)")
    if x_bar <= 0:
        raise PointError(
            f"x_bar = {x_bar}: the grip must lie ahead of its start (x_bar > 0); a grip behind the origin "
            "would need the lifted length to exceed the distance the lift-off point moved"
        )
    if np.hypot(x_bar, z_bar) < NEAR_FLAT_RADIUS:
        raise PointError(f"({x_bar}, {z_bar}) is within {NEAR_FLAT_RADIUS} of the flat state, where l_s is not "
                         "determined (the bifurcation from the flat sheet)")
    ls_min = (x_bar**2 + z_bar**2) / (2 * x_bar)  # the taut strip: chord = arc length
    if ls_min > ls_max:
        raise PointError(f"({x_bar}, {z_bar}) needs l_s_bar >= {ls_min:.3f} > {ls_max} (beyond the force "
                         "manifold's suspended-length range)")
    ls0 = float(np.clip(1.3 * ls_min, 1.0, ls_max))
    fam = trace_family(ls0, cfg)
    valid = [st for st in fam.states if st.reject_reason() is None]
    if not valid:
        raise PointError(f"no primary-branch family found near l_s_bar = {ls0:.3f}")
    start = min(valid, key=lambda st: np.hypot(*(st.grip - p)))
    return _move_grip(start, p, cfg, ls_max)


def _move_grip(start: SuspendedState, p: np.ndarray, cfg: SampleConfig, ls_max: float) -> SuspendedState:
    """Continuation from the equilibrium ``start`` to the grip position ``p``: the grip moves in a straight
    line, ``l_s`` is the extra unknown. Raises :class:`PointError` where it stalls or ends off the manifold."""
    x_bar, z_bar = float(p[0]), float(p[1])
    n = len(start.q) - 2
    state, ls, g0 = start, start.ls, start.grip.copy()
    t, dt = 0.0, min(1.0, 0.05 / max(np.hypot(*(p - g0)), 1e-12))
    while t < 1.0:
        t_new = min(1.0, t + dt)
        grip = g0 + t_new * (p - g0)
        new, mu = _solve(_free_length(grip, cfg, n), ls, state.q, cfg)
        if not new.converged or abs(mu - ls) > 0.25 * ls:
            dt *= 0.5
            if dt < 1e-4:
                if ls > 0.98 * ls_max:  # stalled at the edge of the manifold's range
                    raise PointError(f"({x_bar}, {z_bar}) lies beyond l_s_bar = {ls_max}: continuation stalled "
                                     f"at ({grip[0]:.3f}, {grip[1]:.3f}) with l_s_bar = {ls:.3f}")
                raise PointError(f"({x_bar}, {z_bar}) is not reachable on the primary branch: continuation "
                                 f"from ({g0[0]:.3f}, {g0[1]:.3f}) stalled at ({grip[0]:.3f}, {grip[1]:.3f}) "
                                 f"with l_s_bar = {ls:.3f}")
            continue
        state, ls, t = new, mu, t_new
        dt = min(2 * dt, 0.2)
        if ls > ls_max * 1.05:
            raise PointError(f"({x_bar}, {z_bar}) lies beyond l_s_bar = {ls_max}: on the way there l_s_bar "
                             f"already reached {ls:.3f} at ({grip[0]:.3f}, {grip[1]:.3f})")
    reason = state.reject_reason()
    if state.ls > ls_max:
        raise PointError(f"({x_bar}, {z_bar}) has l_s_bar = {state.ls:.4f} > {ls_max} (beyond the force manifold)")
    if reason is not None:
        raise PointError(f"({x_bar}, {z_bar}) has no valid equilibrium on the primary branch: {reason}")
    return state


def simulate_along(x_bar, z_bar, cfg: SampleConfig = SampleConfig(), ls_max: float = LS_MAX,
                   max_jump: float = 0.5) -> list:
    """:func:`simulate_point` at a sequence of grip positions along a path, each warm-started from the previous
    one (continuation over the short step between them) and solved afresh by :func:`simulate_point` where
    that fails, the step is longer than ``max_jump`` or the continued rod would be coarser than
    the resolution ``cfg.dl`` asks for (it keeps its edge count while ``l_s`` changes). Returns one
    :class:`SuspendedState` or :class:`PointError` (the reason) per position."""
    xs, zs = np.atleast_1d(np.asarray(x_bar, dtype=float)), np.atleast_1d(np.asarray(z_bar, dtype=float))
    out: list = []
    prev: SuspendedState | None = None
    for x, z in zip(xs, zs):
        p = np.array([x, z])
        st = None
        if prev is not None and np.hypot(*(p - prev.grip)) <= max_jump and z > 0 and x > 0:
            try:
                st = _move_grip(prev, p, cfg, ls_max)
            except PointError:
                st = None
            # the continuation keeps its edge count while l_s changes: where that leaves the rod coarser than
            # the dataset's resolution (dl), solve afresh
            if st is not None and len(st.q) - 2 < 0.9 * cfg.n_edges(st.ls):
                st = None
        if st is None:
            try:
                st = simulate_point(float(x), float(z), cfg, ls_max)
            except PointError as e:
                out.append(e)
                prev = None
                continue
        out.append(st)
        prev = st
    return out
