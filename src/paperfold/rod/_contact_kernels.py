"""What the table contact (:mod:`paperfold.rod.contact`) and the rod's contact with itself
(:mod:`paperfold.rod.selfcontact`) share: the compiled active-set kernels, the context of a step, the pairs' state.

Both solvers correct the table's sets after each pass with the same rules (:func:`update_sets`, with
:func:`block_slip`) and solve the lagged normal forces' fixed point with the same secant update
(:func:`secant_step`). The table contact hands the self-contact what a step needs as a :class:`StepContext`
(its budget, tolerances and viscous term), and the self-contact's layer-on-layer pairs travel in the rod's state
as :class:`Pairs`; :class:`PairSolver` is what the table contact asks of a self-contact. The two solvers import
this module and never each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numba
import numpy as np

from paperfold.rod.model import RodModel
from paperfold.rod.statics import SolverOptions

__all__ = ["PairSolver", "Pairs", "StepContext", "block_slip", "secant_step", "update_sets"]


class StepContext(NamedTuple):
    """What a step of the table contact hands the self-contact: the rod, the step's solver budget, the nodes the
    table may hold, the tolerances of the set corrections (``ztol`` [length] of a height, ``ftol`` of a force,
    ``ntol`` of the lagged normal forces' fixed point), the slip nodes' ``microslip`` [length], and the viscous
    term ``(c, q_ref)`` of a viscous step (None: none)."""

    model: RodModel
    options: SolverOptions
    eligible: np.ndarray
    ztol: float
    ftol: float
    ntol: float
    microslip: float
    viscous: tuple[float, np.ndarray] | None


@dataclass(frozen=True)
class Pairs:
    """The active pairs after a step: slave node, the master material coordinate its step began at (``anchor``,
    where a stick pair is held) and where it is now (``sigma``), stick or slip, slip direction ``sign`` (along
    increasing ``sigma``), side of the master (+1 left of it, -1 right, seen along increasing ``sigma``), the
    normal force ``N >= 0`` and tangential force ``T`` on the slave."""

    slave: np.ndarray
    anchor: np.ndarray
    sigma: np.ndarray
    stick: np.ndarray
    sign: np.ndarray
    side: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray

    @classmethod
    def empty(cls) -> Pairs:
        z = np.zeros(0)
        return cls(np.zeros(0, int), z, z, np.zeros(0, bool), z, z, z, z)

    def __len__(self) -> int:
        return len(self.slave)


class PairSolver(Protocol):
    """The rod's contact with itself as the table contact calls it (:class:`paperfold.rod.selfcontact.SelfContact`)."""

    def may_touch(self, q: np.ndarray) -> bool:
        """Some part of the rod ``q`` could touch another part of it (or the jaw)."""
        ...

    def candidates(self, q_prev: np.ndarray, q: np.ndarray, ztol: float, dl: float,
                   taken: np.ndarray | None = None, strict: np.ndarray | None = None) -> tuple:
        """New pairs ``(slave, sigma, side, sigma at q_prev)`` the answer ``q`` of a step from ``q_prev`` needs."""
        ...

    def solve(self, ctx: StepContext, state, grip, guess, anchor, contact, stick, sign, normal, mu_thr,
              pairs: Pairs) -> tuple:
        """The step with pairs (:meth:`paperfold.rod.selfcontact.SelfContact.solve`)."""
        ...

    def dissipation(self, q: np.ndarray, p: Pairs) -> float:
        """What the slip pairs' friction dissipated in the step."""
        ...


@numba.njit(cache=True, error_model="numpy")
def block_slip(stick: np.ndarray, viol: np.ndarray, fx: np.ndarray, capacity: np.ndarray, ftol: float):
    """Stick runs that cannot hold as a whole slip as a whole: ``(viol, slip direction per node)``.

    A run of contiguous stick nodes lies straight on the table, so (up to the axial strain, ~1e-7) it moves
    rigidly along ``x``: if the net stick force it needs, ``|sum f_i|``, exceeds its whole friction capacity
    ``sum mu N_i``, every node of it slips, opposite to the net force. A run that can hold keeps the per-node
    rule (only the nodes asking for more than ``mu N`` slip). Without this a nearly inextensible strip breaking
    loose sheds one stick node per active-set pass (the stick forces pile up at the node nearest the load):
    a third of the passes of the baselines' executions. Only applied where the rod's strain is that of real
    loads (``TableContact._block_strain``, :mod:`paperfold.rod.contact`): the stick forces of wrong sets that hold
    the rod compressed are not a load (on a sticky table, mu = 5, a whole sheet would slip on them; tested).
    """
    n = stick.shape[0]
    direction = -np.sign(fx)
    viol = viol.copy()
    i = 0
    while i < n:
        if not stick[i]:
            i += 1
            continue
        j = i
        any_viol = False
        net = 0.0
        cap = 0.0
        while j < n and stick[j]:
            any_viol |= viol[j]
            net += fx[j]
            cap += capacity[j]
            j += 1
        if any_viol and abs(net) > cap + ftol:
            for k in range(i, j):
                viol[k] = True
                direction[k] = -np.sign(net)
        i = j
    return viol, direction


@numba.njit(cache=True, error_model="numpy")
def update_sets(q, forces, anchor, contact, stick, sign, normal, mu, eligible, ntol, ftol, ztol, microslip, block):
    """The set corrections of one active-set pass (:meth:`paperfold.rod.contact.TableContact._exact`, whose comments
    say why each):
    ``(contact, stick, sign, raw normal forces, new normal forces, changed)``."""
    n = q.shape[0]
    contact = contact.copy()
    stick = stick.copy()
    sign = sign.copy()
    nz = forces[:, 1]
    fx = forces[:, 0]
    # contact: release nodes the table would have to pull down, add nodes below the table. A slip node whose
    # lagged friction force (from its last normal force) did the pulling first gets its normal force, and so
    # its friction, set to zero; it is released only if it still pulls
    release = contact & ~(contact & ~stick & (normal > ntol)) & (nz < -ftol)
    land = ~contact & eligible & (q[:, 1] < -ztol)
    changed = False
    if release.any() or land.any():
        changed = True
        for i in range(n):
            contact[i] = (contact[i] and not release[i]) or land[i]
            stick[i] = (stick[i] and contact[i]) or land[i]
            if not (contact[i] and not stick[i]):
                sign[i] = 0.0
    raw = np.zeros(n)
    new_normal = np.zeros(n)
    for i in range(n):
        if contact[i] and not land[i]:
            raw[i] = nz[i]
            new_normal[i] = max(nz[i], 0.0)
    # stick nodes asking for more than mu N slip, opposite to the force they needed (or their whole run slips)
    capacity = mu * new_normal
    holding = stick & ~land
    viol = holding & (np.abs(fx) > capacity + ftol)
    slip_dir = -np.sign(fx)
    if viol.any() and block:
        viol, slip_dir = block_slip(holding, viol, fx, capacity, ftol)
    # slip nodes that moved against their slip direction stick
    back = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        back[i] = contact[i] and not stick[i] and sign[i] * (q[i, 0] - anchor[i]) < -microslip
    if viol.any() or back.any():
        changed = True
        for i in range(n):
            if viol[i]:
                sign[i] = slip_dir[i]
            stick[i] = (stick[i] and not viol[i]) or back[i]
            if back[i]:
                sign[i] = 0.0
    return contact, stick, sign, raw, new_normal, changed


@numba.njit(cache=True, error_model="numpy")
def secant_step(xp, gp, has_history, x, g):
    """One secant update of the lagged normal forces' fixed point ``x = g(x)`` from the last pass's ``(xp, gp)``
    (none: plain iteration), clipped at 0.

    Each node's normal force depends mostly on its own lagged friction force, so a diagonal secant
    ``b_i = dg_i / dx_i`` from the last pass solves the map ``g_i ~ a_i + b_i x_i`` in about two passes,
    including where plain iteration oscillates (``b_i < -1``)."""
    new = g.copy()
    if has_history:
        for i in range(x.shape[0]):
            dx = x[i] - xp[i]
            b = 0.0
            if abs(dx) > 1e-14:
                b = min(max((g[i] - gp[i]) / dx, -1e3), 0.9)
            new[i] = (g[i] - b * x[i]) / (1.0 - b)
    return np.maximum(new, 0.0)
