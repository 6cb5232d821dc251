"""The no-slip decision: does a gripper path need the sheet to slide, whatever the table's friction?

On a very sticky table the simulated sheet may still slide (:class:`~paperfold.rod.sheet_simulator.SheetSimulator`):
a grip that pushes a barely lifted sheet forward must slide it or compress it, since a lifted region of length
``l_s`` and height ``h`` takes up only about ``h^2 / l_s`` of a push. Which one happens is decided here by solving
the **no-slip problem** along the path: the lying part of the sheet held where it lies (each lying node at its
flat position, ``x`` and ``z``), the lifted part in equilibrium under the gripper's clamp
(:func:`~paperfold.rod.sheet.grip_constraints`), the lift-off node moving so that every held node is pressed
on the table (its reaction ``R_z >= 0``) and no lifted node is below it. The **friction demand** of a state is
what the lying block then needs against the normal force it has: ``|sum R_x| / sum R_z`` over the held nodes
(a rigid block holds iff ``|sum T| <= mu sum N``, the simulator's block-slip rule).

- Where the demand is below ``mu`` everywhere along the path, the no-slip state is admissible at that friction,
  and a sliding answer of the simulator at ``mu`` is the simulator's error.
- Where it exceeds ``mu`` somewhere (or the no-slip state would compress the sheet beyond its strain limit:
  demand ``inf``), the sheet must slide there (or buckle off the table, a branch this solve does not follow).

Lengths in ``L_gb``, forces in ``rho g A L_gb`` (the simulator's units).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from paperfold.rod.model import fix
from paperfold.rod.sheet import SheetSpec, grip_constraints
from paperfold.rod.statics import SolverOptions, solve_equilibrium

__all__ = ["NoSlipPath", "no_slip_demand"]


@dataclass
class NoSlipPath:
    """The no-slip solution along a path: per grip state, the waypoint it leads to, the grip ``(x_bar, z_bar,
    alpha)``, the friction demand of the lying block, the number of held (lying) nodes and why there is none (a
    state with no admissible no-slip equilibrium, e.g. only beyond the strain limit, has demand ``inf``)."""

    waypoint: list = field(default_factory=list)
    grips: list = field(default_factory=list)
    demand: list = field(default_factory=list)
    held: list = field(default_factory=list)
    message: list = field(default_factory=list)

    def waypoint_demand(self, n_waypoints: int) -> np.ndarray:
        """The largest demand over the steps leading to each waypoint (0 for one never reached)."""
        out = np.zeros(n_waypoints)
        for w, d in zip(self.waypoint, self.demand):
            out[w] = max(out[w], d)
        return out

    @property
    def max_demand(self) -> float:
        return float(np.max(self.demand)) if self.demand else 0.0

    def where_above(self, mu: float) -> list:
        """The grip states at which the demand exceeds ``mu``."""
        return [g for g, d in zip(self.grips, self.demand) if not d <= mu]


def _solve(model, flat, j, grip, q0):
    """The equilibrium with nodes ``0..j`` held where they lie (``flat``), and whether every edge (held ones too,
    which the solve's own strain check skips) is within the solver's strain limit."""
    c = fix(np.arange(j + 1), flat[: j + 1]) + grip_constraints(model, *grip)
    eq = solve_equilibrium(model, c, q0)
    strain = np.abs(np.hypot(*np.diff(eq.q, axis=0).T) / model.dl - 1.0).max()
    return eq, bool(eq.success and strain <= SolverOptions().max_strain)


def no_slip_demand(spec: SheetSpec, grips, max_step: float = 0.02, max_turn: float = np.deg2rad(1.0),
                   max_passes: int = 60, start=None) -> NoSlipPath:
    """The no-slip solution (module docstring) along straight moves from the flat grasp ``(0, 0, 0)`` through
    ``grips`` ``(n, 3)`` (nondimensional, like :meth:`SheetSimulator.move_to`), split into steps of at most
    ``max_step`` [L_gb] and ``max_turn`` [rad].

    ``start``: a :class:`~paperfold.rod.sheet_simulator.SheetSimulator` whose state the path starts from instead (its
    grip, its shape, its lying run from ``q_0`` held where it lies): the decision from a state the sheet slid to.
    """
    model = spec.model()
    n = spec.n_edges  # the gripped node q_N; q_{N+1} the clamp's ghost
    if start is None:
        flat, prev = spec.flat(), np.zeros(3)
        j = n - 1  # the last held node: all of the sheet lies flat at the start
    else:
        flat, prev = np.array(start.state.q, dtype=float), np.array(start.grip, dtype=float)
        off = np.flatnonzero(~start.state.contact[:n])
        j = (int(off[0]) if off.size else n) - 1  # the run in contact from q_0
    q = flat.copy()
    out = NoSlipPath()
    for w, target in enumerate(np.asarray(grips, dtype=float).reshape(-1, 3)):
        delta = target - prev
        k_steps = int(max(1, np.ceil(max(np.hypot(*delta[:2]) / max_step, abs(delta[2]) / max_turn) - 1e-12)))
        for k in range(1, k_steps + 1):
            g = prev + delta * (k / k_steps)
            eq, ok, settled, relanded = None, False, False, set()
            for _ in range(max_passes):
                eq, ok = _solve(model, flat, j, g, q)
                if not ok:  # no equilibrium with this much held (the lifted part too short): lift one more
                    if j <= 0:
                        break
                    j -= 1
                    continue
                rz = eq.reactions[: j + 1, 1]
                lifted = eq.q[j + 1:n, 1]
                if j >= 0 and rz[j] < 0:  # the table would pull the lift-off node down: it lifts
                    j -= 1
                elif j + 1 < n and lifted.size and lifted[0] < 0:  # the first lifted node is below: it lies
                    if j in relanded:  # held it cannot be, lifted it dips below: no admissible no-slip state
                        break
                    relanded.add(j)
                    j += 1
                else:
                    settled = True
                    break
            ok = ok and settled
            out.waypoint.append(w)
            if eq is None or not ok or j < 0:
                out.grips.append(tuple(float(v) for v in g))
                out.demand.append(np.inf)
                out.held.append(j + 1)
                out.message.append("no no-slip equilibrium within the strain limit"
                                   + ("" if eq is None or eq.success else f" ({eq.message})"))
                continue
            q = eq.q
            r = eq.reactions[: j + 1]
            out.grips.append(tuple(float(v) for v in g))
            out.demand.append(float(abs(r[:, 0].sum()) / r[:, 1].sum()))
            out.held.append(j + 1)
            out.message.append("")
        prev = target
    return out
