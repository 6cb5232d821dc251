"""The simulated sheet under a quasi-static gripper: load stepping, step bisection, snap-through events.

:class:`SheetSimulator` holds one sheet (a :class:`~paperfold.rod.sheet.SheetSpec` rod on the table of
:mod:`paperfold.rod.contact`) and moves its clamped end through gripper states ``(x_bar, z_bar, alpha)``,
nondimensional in the sheet's own ``L_gb``. A controller drives it one move at a time (:meth:`move_to`);
every accepted equilibrium is recorded with the gripper's force and moment, the sheet's energy, the work
the gripper has done and what friction has dissipated, so that the work balance can be checked
(``work = delta energy + dissipation``, up to the quadrature of the work integral and the energy a snap
releases).

A move longer than ``max_step`` (or turning the grip by more than ``max_turn``) is split into equal steps.
A step whose solve fails is bisected (up to ``max_bisections`` times). A step in which some node jumps by
more than ``snap_jump`` is bisected too: a smooth motion's jumps shrink with the step, an equilibrium that
jumps discontinuously (snap-through) does not; a jump that survives every bisection is recorded as a
:class:`SnapEvent` with where it happened and the energy it released.

**Where the equilibrium vanishes.** A step that fails even at the smallest bisection is where the sheet's
equilibrium branch ends (a fold point: the Newton solves stall as the Hessian turns singular, residuals of
1e-6 of the weight) or where the solver cannot reach a nearby equilibrium. From there the sheet is carried
by an implicit gradient flow: viscous steps ``min E + D + c / 2 |q - q_prev|^2``
(:meth:`TableContact.step`'s ``viscosity``), each a well-posed problem near the last state, ``c`` lowered
while they succeed and raised where one fails, until the viscous force ``c |q - q_prev|`` is below 1e-8 of
the weight or a plain step from there converges: the equilibrium the sheet settles in. Friction dissipates
along the way as in any step (rate independent); the rest of the energy released, the work balance's
remainder, is what a real snap turns into motion. If the sheet settles more than ``snap_jump`` away it is a
:class:`SnapEvent`; if it does not settle within ``snap_steps`` viscous steps, the execution stops there.

**The sheet leaving the table.** If after a step the far edge ``q_0`` is no longer on the table, the sheet
has been lifted off as a whole (cardboard does this after a snap: it springs up into a cantilever on the
gripper); there is no fold to measure, and :class:`SheetLost` stops the execution.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from paperfold.rod.contact import Friction, TableContact, TableState
from paperfold.rod.selfcontact import SelfContact
from paperfold.rod.sheet import SheetSpec, grip_constraints, gripper_wrench

__all__ = ["ExecutionError", "SheetLost", "SheetSimulator", "SnapEvent", "StepRecord"]


class ExecutionError(RuntimeError):
    """The simulated sheet could not follow the gripper (no equilibrium even after bisection)."""


class SheetLost(ExecutionError):
    """The sheet's far edge has left the table: the gripper holds the whole sheet up, there is no fold."""


@dataclass(frozen=True)
class StepRecord:
    """One accepted equilibrium (nondimensional: lengths in ``L_gb``, forces in ``rho g A L_gb``)."""

    grip: tuple[float, float, float]  # x_bar, z_bar, alpha
    force: tuple[float, float]  # gripper force on the sheet (F_x, F_z)
    moment: float  # gripper moment on the sheet about q_N, counter-clockwise positive
    energy: float  # elastic + gravitational
    work: float  # work done by the gripper since the start
    dissipation: float  # friction dissipation since the start
    far_x: float  # x of the free end q_0
    table_force: tuple[float, float]  # total horizontal and normal force of the table on the sheet
    passes: int  # active-set passes of the step
    #: what :attr:`liftoff` is fitted from: :func:`liftoff_length`'s arguments (the sheet's nodes and contact
    #: flags at this equilibrium, the rod's edge, the fit's stiffness and weight), fitted when it is first read
    liftoff_of: tuple = field(default=(), repr=False, compare=False)

    @cached_property
    def liftoff(self) -> float:
        """The suspended length ``l_s`` (arc from the grip to the lift-off point, :func:`liftoff_length`)."""
        return liftoff_length(*self.liftoff_of)


@dataclass(frozen=True)
class SnapEvent:
    """An equilibrium that jumped: at grip ``(x_bar, z_bar, alpha)``, largest node displacement ``jump``
    [L_gb], energy released (work in minus energy gained minus friction) [rho g A L_gb^2]."""

    step: int
    grip: tuple[float, float, float]
    jump: float
    energy_released: float


def liftoff_length(q: np.ndarray, contact: np.ndarray, dl: float, stiffness: float = 2.0,
                   weight_per_length: float = 1.0) -> float:
    """Suspended length [rod units]: arc from the gripped end ``q_N`` to the lift-off point.

    The lift-off point ends the contact run that starts at the free end ``q_0``. The discrete rod spreads
    the continuous sheet's concentrated lift-off reaction over the last two contact nodes, so the point is
    placed between the second-last contact node and the first suspended one, where the first suspended
    nodes' heights extrapolate to zero. Near lift-off the continuous sheet has zero height, slope and
    curvature and a constant load, so ``EI z^(4) = -w`` gives ``z = A (s - s_L)^3 - w (s - s_L)^4 / (24 EI)``;
    ``s_L`` and ``A`` are fitted to four nodes (the cube root of the height with the quartic term removed
    is linear in ``s``: a few fixed-point passes). Against the suspended-region equilibrium of the dataset
    (``simulate-point``) this is within 0.5 % (tested); the plain last contact node is off by half an edge.
    """
    n = len(q) - 1
    off = np.flatnonzero(~contact[:n])
    if not len(off):
        return 0.0
    c = int(off[0]) - 1  # last node of the run in contact from q_0
    if c < 0:
        return n * dl
    s_c = c * dl
    j = np.arange(c + 1, min(c + 5, n))
    z = q[j, 1]
    if len(j) >= 2 and np.all(z > 0):
        s = j * dl
        s_l = s_c
        for _ in range(4):
            corr = z + weight_per_length * np.maximum(s - s_l, 0.0) ** 4 / (24.0 * stiffness)
            y = np.cbrt(corr)
            ds = s - s.mean()
            slope = float(ds @ (y - y.mean()) / (ds @ ds))  # the least-squares line (np.polyfit's, 10x cheaper)
            icpt = float(y.mean() - slope * s.mean())
            if not slope > 0:
                break
            s_l = float(np.clip(-icpt / slope, (c - 1) * dl, (c + 1) * dl))
        s_c = s_l
    return n * dl - s_c


@dataclass
class SheetSimulator:
    """A sheet lying flat on the table, gripped at its end ``q_N = (0, 0)`` with ``alpha = 0``."""

    spec: SheetSpec
    friction: Friction = field(default_factory=Friction)
    max_step: float = 0.05  # [L_gb] longest gripper step
    max_turn: float = np.deg2rad(3.0)  # [rad] largest grip rotation per step
    snap_jump: float = 0.1  # [L_gb] node displacement in one step that triggers bisection
    max_bisections: int = 6
    snap_steps: int = 1000  # viscous steps a vanished equilibrium may take to settle (module docstring)
    keep_shapes: bool = False  # every accepted shape of the sheet (q_0..q_N) in .shapes (side views, animations)
    #: paper-on-paper friction of the sheet on itself (paperfold.rod.selfcontact); None: no self-contact
    mu_pp: float | None = None
    #: the gripper's jaw [L_gb] beyond the grip, a smooth body the sheet cannot pass through
    #: (paperfold.rod.selfcontact); 0: none
    jaw_depth: float = 0.0

    def __post_init__(self) -> None:
        self.model = self.spec.model()
        n = self.spec.n_edges  # the sheet's q_N; the rod's last node q_{N+1} is the clamp's ghost (sheet.py)
        self._clamped = np.array([n, n + 1])  # the order of grip_constraints' nodes and reactions
        self.contact = TableContact(self.model, self.friction, gripped=(n, n + 1))
        if not (np.isfinite(self.jaw_depth) and self.jaw_depth >= 0):
            raise ValueError(f"the jaw's depth must be finite and >= 0, got {self.jaw_depth!r}")
        jaw = {"jaw_edge": n, "jaw_length": max(self.jaw_depth / self.model.dl, 1.0)} \
            if self.jaw_depth > 0 else {}
        if self.mu_pp is not None or jaw:  # the sheet's nodes below the gripped one rest on its lower layers, the jaw
            self.contact.self_contact = SelfContact(float(self.mu_pp or 0.0), last=n - 1,
                                                    layers=self.mu_pp is not None, **jaw)
        # bending stiffness and weight per length for the lift-off fit (a sheet of varying width: the
        # medians; only the fit's small quartic correction uses them)
        kb = np.asarray(self.model.kb, dtype=float)[:-1]
        self._liftoff_args = (float(np.median(kb)), float(np.median(self.model.node_weights[1:-1])) / self.model.dl)
        self.records: list[StepRecord] = []
        self.snaps: list[SnapEvent] = []
        self.shapes: list[np.ndarray] = []
        self._grip = np.zeros(3)
        self._work = 0.0
        self._diss = 0.0
        first = self.contact.step(TableState.resting(self.spec.flat()), self._constraints(self._grip))
        if not first.success:
            raise ExecutionError(f"the flat sheet has no equilibrium on the table: {first.message}")
        self.state = first.state
        self._reactions = first.equilibrium.reactions
        self._record(first)

    # -- public -------------------------------------------------------------------------------------------
    @property
    def grip(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self._grip)

    @property
    def lost(self) -> bool:
        """The sheet's far edge is off the table (:class:`SheetLost`)."""
        return not bool(self.state.contact[0])

    @property
    def sheet_q(self) -> np.ndarray:
        """The sheet's nodes ``q_0 .. q_N`` now (the rod's state without the clamp's ghost node)."""
        return self.state.q[:-1]

    @property
    def sliding(self) -> float:
        """Displacement of the free end ``q_0`` along ``+x`` since the start [L_gb]."""
        return float(self.state.q[0, 0] - self.spec.length_bar)

    def move_to(self, x_bar: float, z_bar: float, alpha: float) -> None:
        """Carry the grip quasi-statically in a straight line (and a linear turn) to ``(x_bar, z_bar, alpha)``."""
        target = np.array([x_bar, z_bar, alpha], dtype=float)
        if not np.all(np.isfinite(target)):
            raise ValueError(f"gripper target must be finite, got {target.tolist()}")
        if z_bar < 0:
            raise ValueError(f"gripper target z_bar = {z_bar} is below the table")
        start = self._grip.copy()
        delta = target - start
        n = int(max(1, np.ceil(max(np.hypot(*delta[:2]) / self.max_step, abs(delta[2]) / self.max_turn) - 1e-12)))
        for k in range(1, n + 1):
            self._advance(start + delta * (k / n), self.max_bisections)

    def branch(self) -> SheetSimulator:
        """A simulator in this one's state that moves on by itself: what :func:`copy.deepcopy` gives, without
        copying what no move changes. It has its own lists of records, snaps and shapes (holding this one's
        items, which are never changed), its own grip, work and dissipation; it shares the spec, the rod model
        and the table contact, whose :meth:`~paperfold.rod.contact.TableContact.step` depends on nothing but
        its arguments (the contact's solver caches and its counters of solves and iterations are shared: the
        counters count the steps of every branch). Both simulators can be moved on, one step at a time."""
        new = copy.copy(self)
        new.records = list(self.records)
        new.snaps = list(self.snaps)
        new.shapes = list(self.shapes)
        new._grip = self._grip.copy()
        return new

    def run(self, grips: np.ndarray) -> None:
        """:meth:`move_to` each row ``(x_bar, z_bar, alpha)`` in turn."""
        for g in np.asarray(grips, dtype=float).reshape(-1, 3):
            self.move_to(*g)

    # -- internals ----------------------------------------------------------------------------------------
    def _constraints(self, g):
        return grip_constraints(self.model, g[0], g[1], g[2])

    def _advance(self, target: np.ndarray, depth: int) -> None:
        res = self.contact.step(self.state, self._constraints(target))
        jump = float(np.max(np.hypot(*(res.state.q - self.state.q).T))) if res.success else np.inf
        if (not res.success or jump > self.snap_jump) and depth > 0:
            mid = 0.5 * (self._grip + target)
            self._advance(mid, depth - 1)
            self._advance(target, depth - 1)
            return
        extra_dissipation = 0.0
        if not res.success:
            settled = self._settle(target)
            if settled is None:
                raise ExecutionError(
                    f"no equilibrium at grip (x_bar, z_bar, alpha) = ({target[0]:.4f}, {target[1]:.4f}, "
                    f"{target[2]:.4f}) even with steps of 1/{2 ** self.max_bisections} ({res.message}), and the "
                    f"sheet did not settle in {self.snap_steps} viscous steps from there")
            res, extra_dissipation = settled
            jump = float(np.max(np.hypot(*(res.state.q - self.state.q).T)))
        old_q = self.state.q
        eq = res.equilibrium
        # gripper work over the step by the trapezoidal rule on the two clamped nodes (q_N, q_{N-1})
        work = float(0.5 * np.sum((self._reactions + eq.reactions) * (eq.q[self._clamped] - old_q[self._clamped])))
        energy_old = self.records[-1].energy  # the energy of old_q, recorded when it was accepted
        self._work += work
        self._diss += res.dissipation + extra_dissipation
        self._grip = target.copy()
        self.state = res.state
        self._reactions = eq.reactions
        self._record(res)
        if jump > self.snap_jump:
            released = work - (self.records[-1].energy - energy_old) - res.dissipation - extra_dissipation
            self.snaps.append(SnapEvent(len(self.records) - 1, self.grip, jump, float(released)))
        if self.lost:
            raise SheetLost(f"the sheet left the table at grip (x_bar, z_bar, alpha) = ({target[0]:.4f}, "
                            f"{target[1]:.4f}, {target[2]:.4f}): its far edge is off the table"
                            + (f" after a snap-through (jump {jump:.2f} L_gb)" if jump > self.snap_jump else ""))

    def _settle(self, target: np.ndarray):
        """Viscous steps from the state at grip ``target`` to the equilibrium the sheet settles in (module
        docstring): ``(step, dissipation of the steps before it)``, or None."""
        grip = self._constraints(target)
        scale = self.model.force_scale
        c_ref = scale / self.model.dl  # the viscosity that resists a force of the weight over one edge
        c, c_min, c_max = 0.1 * c_ref, 1e-8 * c_ref, 1e6 * c_ref
        st = self.state
        dissipation = 0.0
        for k in range(self.snap_steps):
            r = self.contact.step(st, grip, viscosity=c)
            if not r.success:
                c *= 4.0
                if c > c_max:
                    return None
                continue
            moved = float(np.max(np.hypot(*(r.state.q - st.q).T)))
            dissipation += r.dissipation
            st = r.state
            if c * moved <= 1e-8 * scale:  # the viscous force is negligible: an equilibrium
                return r, dissipation - r.dissipation
            if k % 4 == 3:
                plain = self.contact.step(st, grip)
                if plain.success and np.max(np.hypot(*(plain.state.q - st.q).T)) < 0.5 * self.model.dl:
                    return plain, dissipation
            c = max(c / (4.0 if moved < 0.1 * self.model.dl else 1.5), c_min)
        return None

    def _record(self, res) -> None:
        st = self.state
        force, moment = gripper_wrench(st.q, res.equilibrium.reactions)
        self.records.append(StepRecord(
            grip=self.grip, force=(float(force[0]), float(force[1])), moment=moment,
            energy=float(self.model.energy(st.q)), work=self._work, dissipation=self._diss,
            far_x=float(st.q[0, 0]), table_force=(float(st.tangential.sum()), float(st.normal.sum())),
            passes=res.passes,
            liftoff_of=(st.q[:-1].copy(), st.contact[:-1].copy(), self.model.dl, *self._liftoff_args)))
        if self.keep_shapes:
            self.shapes.append(st.q[:-1].copy())
