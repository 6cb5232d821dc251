"""A rigid table under the rod: unilateral contact and Coulomb friction, one quasi-static step at a time.

One step takes the rod from its equilibrium ``q^{k-1}`` to the equilibrium under the next gripper
constraints. It is the incremental problem of rate-independent friction (as in Incremental Potential
Contact, but without smoothing in the answer)::

    min_q  E(q) + sum_i mu_i N_i |x_i - x_i^{k-1}|      subject to  z_i >= 0 for every node,

``E`` the rod's elastic + gravitational energy, ``N_i`` the table's normal force on node ``i`` (lagged:
an outer fixed point makes it consistent with the answer). Its optimality conditions are exactly
Coulomb's law per node:

- *contact*: ``z_i = 0`` with ``N_i >= 0``, or ``z_i > 0`` with ``N_i = 0``;
- *stick*: ``x_i = x_i^{k-1}`` with ``|f_i| <= mu_s N_i`` (``f_i`` the table's horizontal force);
- *slip*: ``f_i = -mu N_i sign(x_i - x_i^{k-1})``.

Static and kinetic friction meet through slip weakening (the standard well-posed form of Coulomb's
static/kinetic law in friction mechanics, Ida 1972 / Palmer & Rice 1973): a node's coefficient falls
linearly from ``mu_s`` to ``mu_k`` over the first ``weakening`` of slip since it last stuck, and returns to
``mu_s`` when it sticks again. The coefficient of a step is the one at the start of the step. A nearly
inextensible strip pulled along the table therefore holds until the pull reaches ``mu_s`` times the weight
on the table, the elastic micro-slip of its stick front (~1e-7 ``L_gb``) being far below ``weakening``, and
slides at ``mu_k`` times it once it has slid by more than ``weakening`` (tested). Without weakening
(micro-slip at once kinetic) the strip would break loose at about ``mu_k`` times its weight whenever the
steps are fine enough to resolve its stretch: a step-size dependence. With ``mu_s = mu_k`` it is moot.

They are solved by an active set on top of the rod's own Newton solver
(:func:`paperfold.rod.statics.solve_equilibrium`, the compiled loop :func:`paperfold.rod._kernels.newton_loop`;
the passes of the exact problem are compiled around it, :func:`_exact_passes`): contact nodes have their height
held at 0 and stick nodes their ``x`` held at ``x^{k-1}`` (those coordinates' forces are the normal force and the stick
force, read off the equilibrium), slip nodes carry the constant force ``-mu_k N_i s_i`` (a linear energy
term). After each solve the sets are corrected (a contact node pulled up is released, a node below the
table is added, a stick node asking for more than ``mu N`` slips, a slip node that moved backwards sticks)
until none changes and the normal forces agree with the ones the friction forces were built from. Sets that
hold the rod compressed beyond ``max_strain`` with nothing to correct are a wedge: a stick node that the grip
pushes into at a shallow angle is pressed on the table by the compression itself, and with ``mu_s`` above the
edge's slope it never slips; the contact nodes at the most strained edge are then released (if they belong
on the table, the next pass lands them again).

When the sets are far from right (a whole flat strip breaking loose at once: with a nearly inextensible
rod, the stick forces pile up at the node nearest the load and the stick zone would shrink one node per
active-set pass), the sets are first identified on a smoothed problem: the friction is replaced by its
Huber regularisation of width ``smoothing`` (a length), whose solution slips where ``|dx| > smoothing``.
That only chooses the starting sets; the answer is always the exact one of the active set, so stick is
exact (``x_i = x_i^{k-1}`` to round-off) wherever ``|f_i| < mu_s N_i``.

The formulation is rate-independent by construction: dissipation is homogeneous of degree one in the
increment, so the answer depends on the path of the gripper and not on how finely it is stepped, up to
the discretisation error of the path itself (tested).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numba
import numpy as np

from paperfold.defaults import MU_K, MU_S
from paperfold.rod._contact_kernels import Pairs, PairSolver, StepContext, secant_step, update_sets
from paperfold.rod._kernels import (
    NO_REF,
    band_mask,
    newton_loop,
    roundoff_noise,
)
from paperfold.rod.energy import BandMatrix
from paperfold.rod.model import Constraints, RodModel
from paperfold.rod.statics import (
    Equilibrium,
    SolverOptions,
    System,
    kernel_equilibrium,
    predict,
    tolerances,
)

__all__ = ["Friction", "TableContact", "TableState", "TableStep"]


@dataclass(frozen=True)
class Friction:
    """Coulomb friction between the rod and the table: static and kinetic coefficients [-]."""

    mu_s: float = MU_S
    mu_k: float = MU_K
    #: slip [rod length units] over which the coefficient falls from mu_s to mu_k (module docstring)
    weakening: float = 1e-5

    def coefficient(self, slid: np.ndarray) -> np.ndarray:
        """Friction coefficient after a slip of ``slid`` since the node last stuck."""
        frac = np.clip(1.0 - np.asarray(slid, dtype=float) / self.weakening, 0.0, 1.0)
        return self.mu_k + (self.mu_s - self.mu_k) * frac

    def __post_init__(self) -> None:
        if not self.weakening > 0:
            raise ValueError(f"slip-weakening length must be positive, got {self.weakening}")
        if not (np.isfinite(self.mu_s) and np.isfinite(self.mu_k) and self.mu_s >= 0 and self.mu_k >= 0):
            raise ValueError(f"friction coefficients must be finite and >= 0, got mu_s={self.mu_s}, "
                             f"mu_k={self.mu_k}")
        if self.mu_k > self.mu_s:
            raise ValueError(f"kinetic friction mu_k={self.mu_k} exceeds static friction mu_s={self.mu_s}")


@dataclass(frozen=True)
class TableState:
    """The rod and its table contact after a step.

    ``contact[i]``: node ``i`` rests on the table (``z_i = 0``); ``normal[i]`` >= 0 and ``tangential[i]``
    are the table's forces on it (zero off the table); ``slipping[i]``: it slid during the step that led
    here; ``slip_sign[i]``: the direction it slid (+1, -1, 0); ``slid[i]``: how far it has slid since it
    last stuck (sets its friction coefficient, :meth:`Friction.coefficient`).
    """

    q: np.ndarray
    contact: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    slipping: np.ndarray
    slip_sign: np.ndarray
    slid: np.ndarray
    #: the rod's layer-on-layer contacts (:class:`paperfold.rod._contact_kernels.Pairs`), with self-contact
    pairs: Pairs | None = None

    @classmethod
    def resting(cls, q: np.ndarray, tol: float = 1e-12) -> TableState:
        """Every node at or below ``z = tol`` on the table, no forces known yet."""
        q = np.asarray(q, dtype=float)
        n = len(q)
        contact = q[:, 1] <= tol
        q = q.copy()
        q[contact, 1] = 0.0
        return cls(q, contact, np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n), np.zeros(n))


@dataclass(frozen=True)
class TableStep:
    """Result of one step: the new state, the final equilibrium solve, what friction dissipated."""

    state: TableState
    equilibrium: Equilibrium
    dissipation: float
    converged: bool
    passes: int
    message: str
    #: stick is exact (the active set settled); False: the smoothed answer (stick within ``smoothing``)
    exact: bool = True

    @property
    def success(self) -> bool:
        return self.converged and self.equilibrium.success


class _Sets(NamedTuple):
    """What a search for the active sets ends with (:meth:`TableContact._exact`)."""

    equilibrium: Equilibrium
    #: the table's forces on the nodes ``(n, 2)``: those of the held coordinates
    forces: np.ndarray
    contact: np.ndarray
    stick: np.ndarray
    sign: np.ndarray
    normal: np.ndarray
    #: the last pass changed the sets (or the solve failed): not settled
    changed: bool
    passes: int


class _Identified(NamedTuple):
    """The sets of the smoothed problem and its last solve (:meth:`TableContact._identify`)."""

    contact: np.ndarray
    stick: np.ndarray
    sign: np.ndarray
    normal: np.ndarray
    q: np.ndarray
    equilibrium: Equilibrium
    forces: np.ndarray
    #: the smoothed problem's sets settled with a successful solve
    settled: bool
    passes: int


class _Passes(NamedTuple):
    """What :func:`_exact_passes` returns: its last solve (the fields of :func:`paperfold.rod._kernels.newton_loop`),
    the table's forces, the sets after it, how the passes ended and what they cost in all."""

    q: np.ndarray
    energy: float
    grad: np.ndarray
    residual: float
    converged: bool
    iterations: int
    state: int
    strain: float
    forces: np.ndarray
    contact: np.ndarray
    stick: np.ndarray
    sign: np.ndarray
    normal: np.ndarray
    #: 0 (settled) or one of ``PASSES_NEWTON``, ``PASSES_CYCLE``, ``PASSES_BUDGET``
    end: int
    passes: int
    total_iterations: int
    total_evaluations: int


@dataclass
class TableContact:
    """Steps a rod on a rigid table at ``z = 0`` with Coulomb friction (module docstring).

    ``gripped`` are the nodes the gripper prescribes (never in table contact). ``smoothing`` [length] is
    the Huber width of the set-identification pass; ``max_passes`` bounds the active-set passes per step;
    ``normal_tol`` (relative to the rod's weight) ends the fixed point of the lagged normal forces;
    ``microslip`` [length] is how far a slip node may move against its slip direction before it is set to
    stick again: the elastic micro-slip of a nearly inextensible sheet at a stick front (~``F / k_s``,
    1e-9 to 1e-8 ``L_gb``) would otherwise make the front's nodes flip between stick and slip forever.
    """

    model: RodModel
    friction: Friction
    gripped: tuple[int, ...]
    # The budgets of a step (measured on the 21 trajectories of the grid, benchmarks/profile_execute.py: each cut
    # changed no fold length or sliding to the micrometre printed; two thirds of the Newton iterations are spent
    # in steps that fail anyway and are bisected or settled by the simulator, so a budget decides how soon they
    # fail):
    # a pass whose Newton needs more than 15 iterations has the wrong sets (with the turned trial of
    # _kernels.newton_loop, passes that converge take 2 (median), 7 (p90), 19 (p99) iterations); cutting it
    # short hands over to the set identification sooner
    options: SolverOptions = SolverOptions(max_iter=15)
    smoothing: float = 1e-7
    max_passes: int = 30  # active-set passes of the exact problem (steps that settle: median 6, p95 16)
    # passes of the smoothed identification: most never settle (those that do: median 13 passes), and what it
    # is for, starting sets for the exact passes, it gives in two (its smoothed solves are the stiffest)
    identify_passes: int = 2
    #: the same three budgets for a viscous step (:meth:`step`'s ``viscosity``): one that fails is retried with
    #: a larger viscosity, which is cheaper than searching the sets of an ill-posed step
    viscous_budget: tuple[int, int, int] = (10, 15, 2)
    #: stick runs that cannot hold as a whole slip as a whole (:func:`paperfold.rod._contact_kernels.block_slip`)
    block_slip: bool = True
    normal_tol: float = 1e-7
    microslip: float = 1e-8
    #: the rod on itself (:class:`paperfold.rod.selfcontact.SelfContact`); None: layers pass through each other
    self_contact: PairSolver | None = None
    #: Newton iterations, energy evaluations and equilibrium solves so far (benchmarks/profile_execute.py)
    iterations: int = field(default=0, init=False)
    evaluations: int = field(default=0, init=False)
    solves: int = field(default=0, init=False)
    _systems: dict = field(default_factory=dict, init=False, repr=False)
    _viscous: tuple | None = field(default=None, init=False, repr=False)
    _budget: tuple = field(default=(), init=False, repr=False)  # the current step's (options, passes, identify)
    _band: BandMatrix = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._band = BandMatrix(self.model.n_dof, self.model.bandwidth)
        self._budget_plain = (self.options, self.max_passes, self.identify_passes)
        newton, passes, identify = self.viscous_budget
        self._budget_viscous = (replace(self.options, max_iter=newton), passes, identify)
        self._budget = self._budget_plain
        n = self.model.n_nodes
        self._grip_nodes = np.mod(np.asarray(self.gripped, dtype=int), n)
        self._eligible = np.ones(n, dtype=bool)
        self._eligible[self._grip_nodes] = False
        length = self.model.n_edges * self.model.dl
        self._ftol = 1e-8 * self.model.force_scale
        # the lagged normal forces' fixed point: converged when no normal force changes by more than this
        self._ntol = self.normal_tol * self.model.force_scale
        self._ztol = 1e-11 * length
        # block slip reads the stick forces as the load on a rigid run: only where the rod is not strained by
        # more than ten times its weight would (wrong sets that hold it compressed give stick forces of
        # thousands of weights, and a whole run would slip on them)
        self._block_strain = 10.0 * self.model.force_scale / float(np.max(self.model.ks))

    # -- systems (free/fixed DOF bookkeeping), shared Hessian buffer ------------------------------------
    def _system(self, contact: np.ndarray, stick: np.ndarray) -> tuple[System, np.ndarray]:
        key = contact.tobytes() + stick.tobytes()
        sys_ = self._systems.get(key)
        if sys_ is None:
            if len(self._systems) > 256:
                self._systems.clear()
            extra = np.sort(np.concatenate([2 * np.flatnonzero(stick), 2 * np.flatnonzero(contact) + 1]))
            sys_ = System(self.model, self._grip_nodes, extra, band=self._band)
            self._systems[key] = sys_
        return sys_, sys_.extra_dofs

    # -- one step -----------------------------------------------------------------------------------------
    def step(self, state: TableState, grip: Constraints, viscosity: float = 0.0) -> TableStep:
        """Equilibrium under the gripper constraints ``grip``, starting from ``state``.

        ``viscosity`` ``c > 0`` adds ``c / 2 |q - state.q|^2`` to the step's problem: one step of an implicit
        gradient flow, which exists (a convex problem near ``state.q`` for ``c`` large enough) where the
        equilibrium the sheet was on has vanished. A sequence of them follows a snap-through to the
        equilibrium it ends in (:class:`paperfold.rod.sheet_simulator.SheetSimulator`); the reported forces then
        include the viscous force ``c (q - state.q)``.
        """
        if not (np.isfinite(viscosity) and viscosity >= 0):
            raise ValueError(f"viscosity must be finite and >= 0, got {viscosity}")
        self._viscous = (float(viscosity), np.ascontiguousarray(state.q, dtype=float)) if viscosity > 0 else None
        self._budget = self._budget_plain if self._viscous is None else self._budget_viscous
        try:
            return self._step(state, grip)
        finally:
            self._viscous = None
            self._budget = self._budget_plain

    def _step(self, state: TableState, grip: Constraints) -> TableStep:
        grip = grip.normalised(self.model.n_nodes)
        if not np.array_equal(np.sort(grip.nodes), np.sort(self._grip_nodes)):
            raise ValueError(f"grip constrains nodes {grip.nodes.tolist()}, the table was set up for "
                             f"{self._grip_nodes.tolist()}")
        anchor = state.q[:, 0].copy()
        contact = state.contact & self._eligible
        stick = contact & ~state.slipping
        # tangent predictor with the sets of the state (the Hessian at the state itself: step() depends on
        # nothing but its arguments, so a rejected or bisected step leaves no trace)
        sys0, _ = self._system(contact, stick)
        self.model.evaluate(state.q, self._band)
        if self._viscous is not None:
            self._band.ab[-1] += self._viscous[0]
        guess = predict(sys0, state.q, grip)
        normal = np.where(contact, np.maximum(state.normal, 0.0), 0.0)
        sign = np.where(contact & state.slipping, state.slip_sign, 0.0)
        mu_thr = self.friction.coefficient(state.slid)
        sc = self.self_contact
        if sc is not None and state.pairs is not None and len(state.pairs):
            return self._pair_step(state, grip, guess, anchor, contact, stick, sign, normal, mu_thr, state.pairs)
        passes = 0
        exact = True
        result = self._exact(grip, guess, anchor, contact, stick, sign, normal, mu_thr)
        passes += result.passes
        if result.changed or not result.equilibrium.success:
            # sets far from right: identify them on the smoothed problem, then solve exactly again
            smooth = self._identify(grip, result.equilibrium.q if result.equilibrium.converged else guess, anchor,
                                    result.contact, result.normal, mu_thr)
            passes += smooth.passes
            result = self._exact(grip, smooth.q, anchor, smooth.contact, smooth.stick, smooth.sign, smooth.normal,
                                 mu_thr)
            passes += result.passes
            if (result.changed or not result.equilibrium.success) and smooth.settled:
                # the exact sets did not settle (a stick front flipping): keep the smoothed answer, whose
                # stick nodes have moved by less than ``smoothing``
                exact = False
                slip = smooth.contact & ~smooth.stick
                result = _Sets(smooth.equilibrium, smooth.forces, smooth.contact, smooth.stick,
                               np.where(slip, np.sign(smooth.q[:, 0] - anchor), 0.0), smooth.normal, False, 0)
        eq, forces, changed = result.equilibrium, result.forces, result.changed
        contact_n, stick_n, sign_n, normal_n = result.contact, result.stick, result.sign, result.normal
        q = eq.q
        slip = contact_n & ~stick_n
        dx = q[:, 0] - anchor
        if exact:
            tangential = np.where(stick_n, forces[:, 0], 0.0) - np.where(slip, mu_thr * normal_n * sign_n, 0.0)
        else:
            tangential = -mu_thr * normal_n * np.clip(dx / self.smoothing, -1.0, 1.0)
        moving = slip & (np.abs(dx) > 0)
        new = TableState(q, contact_n, np.where(contact_n, normal_n, 0.0), tangential, moving,
                         np.where(slip, sign_n, 0.0), np.where(moving, state.slid + np.abs(dx), 0.0))
        dissipation = float(np.sum(mu_thr[contact_n] * normal_n[contact_n] * np.abs(dx[contact_n])))
        converged = not changed and eq.success
        message = "converged" if converged else (
            f"active set did not settle in {passes} passes" if eq.success else f"solve failed: {eq.message}")
        if sc is not None and eq.converged and sc.may_touch(q):
            # layers (or the jaw) that touch or went through each other: the step again with them as pairs
            slave, sigma, side, start = sc.candidates(state.q, q, self._ztol, self.model.dl)
            if len(slave):
                z = np.zeros(len(slave))
                pairs = Pairs(slave, sigma, sigma, np.zeros(len(slave), bool), z, side, z, z)  # landing (selfcontact)
                return self._pair_step(state, grip, q, anchor, contact_n, stick_n, sign_n, normal_n, mu_thr, pairs)
        return TableStep(new, eq, dissipation, converged, passes, message, exact)

    def _context(self) -> StepContext:
        """What the self-contact needs of the current step (its budget, the table's tolerances, the viscous term)."""
        return StepContext(self.model, self._budget[0], self._eligible, self._ztol, self._ftol, self._ntol,
                           self.microslip, self._viscous)

    def _pair_step(self, state, grip, guess, anchor, contact, stick, sign, normal, mu_thr, pairs) -> TableStep:
        """The step with the rod's layer-on-layer pairs (:meth:`paperfold.rod.selfcontact.SelfContact.solve`)."""
        sc = self.self_contact
        opts = self._budget[0]
        q, grad, ok, message, sets, p, its, strain, passes, res, energy = sc.solve(
            self._context(), state, grip, guess, anchor, contact, stick, sign, normal, mu_thr, pairs)
        self.iterations += its
        self.solves += passes
        contact_n, stick_n, sign_n, normal_n = sets
        tol = opts.rtol * self.model.force_scale
        eq = kernel_equilibrium(q, grip, ok, its, 0 if ok else 1, strain, energy, grad, res, opts, tol)
        slip = contact_n & ~stick_n
        dx = q[:, 0] - anchor
        tangential = np.where(stick_n, grad[:, 0], 0.0) - np.where(slip, mu_thr * normal_n * sign_n, 0.0)
        moving = slip & (np.abs(dx) > 0)
        dissipation = float(np.sum(mu_thr[contact_n] * normal_n[contact_n] * np.abs(dx[contact_n])))
        dissipation += sc.dissipation(q, p)
        done = Pairs(p.slave, p.sigma.copy(), p.sigma, p.stick, p.sign, p.side, p.normal, p.tangential)
        new = TableState(q, contact_n, np.where(contact_n, normal_n, 0.0), tangential, moving,
                         np.where(slip, sign_n, 0.0), np.where(moving, state.slid + np.abs(dx), 0.0), done)
        converged = ok and eq.success
        return TableStep(new, eq, dissipation, converged, passes, message if not converged else "converged")

    def _exact(self, grip, guess, anchor, contact, stick, sign, normal, mu_thr):
        """Active-set passes on the exact problem from the given sets (at most ``max_passes``), compiled
        (:func:`_exact_passes`). Each pass solves the rod with contact nodes' heights and stick nodes' ``x`` held
        and the slip nodes' friction from their lagged normal forces, then corrects the sets
        (:func:`paperfold.rod._contact_kernels.update_sets`):

        - a converged but stretched answer (wrong sets holding nodes apart) still tells which to change;
        - sets that come back (a stick front flipping) hand over to the smoothed problem;
        - with the sets unchanged, the lagged normal forces' fixed point ``N = G(N)``: only slip nodes' friction
          depends on it (stick nodes take theirs); a slip node's friction moves its own normal force, and plain
          iteration can oscillate (``|dG/dN| > 1`` at a lift-off node), so a secant slope per node
          (:func:`paperfold.rod._contact_kernels.secant_step`) solves the nearly affine map in a few passes;
        - sets that hold the rod compressed (or stretched) and that no rule changes: a stick node the grip pushes
          into at a shallow angle is pressed on the table by the compression itself and, with ``mu_s`` above its
          slope, never slips (a wedge). The physical answer lifts it: the contact nodes at the most strained edge
          are released;
        - settled, or nothing left to change (passes would repeat the same solve): handed over at once.

        Returns the :class:`_Sets` of the last pass.
        """
        opts = self._budget[0]
        model = self.model
        tol, xtol, e_scale = tolerances(model, opts)
        c, ref = self._viscous if self._viscous is not None else (0.0, NO_REF)
        out = _Passes(*_exact_passes(
            np.ascontiguousarray(guess, dtype=float), anchor, contact, stick, np.asarray(sign, dtype=float), normal,
            mu_thr, self._eligible, grip.nodes, grip.positions, model.dl, model.ks, model._kb_nodes,
            model.node_weights, c, ref, self._band.ab, tol, xtol, e_scale, opts.max_iter, opts.armijo,
            opts.min_step, opts.max_strain, self._budget[1], self._ntol, self._ftol, self._ztol, self.microslip,
            self.block_slip, self._block_strain))
        self.iterations += out.total_iterations
        self.evaluations += out.total_evaluations
        self.solves += out.passes
        eq = kernel_equilibrium(out.q, grip, out.converged, out.iterations, out.state, out.strain, out.energy,
                                out.grad, out.residual, opts, tol)
        return _Sets(eq, out.forces, out.contact, out.stick, out.sign, out.normal, out.end != 0 or not eq.success,
                     out.passes)

    def _identify(self, grip, guess, anchor, contact, normal, mu_thr):
        """Sets from the Huber-smoothed problem (module docstring): slip where ``|dx| > smoothing``. At most
        ``identify_passes`` passes, compiled (:func:`_identify_passes`): each solves the rod with the contact
        nodes' heights held and the friction of every contact node smoothed, from the lagged normal forces, then
        releases and lands nodes as :meth:`_exact` does; with the contact set unchanged, the lagged normal forces'
        secant update, until they agree (settled)."""
        opts = self._budget[0]
        model = self.model
        tol, xtol, e_scale = tolerances(model, opts)
        c, ref = self._viscous if self._viscous is not None else (0.0, NO_REF)
        (q, q_eq, energy, grad, res, converged, it, state, strain, evals, solved, contact, normal, settled, k,
         total_its, total_evals) = _identify_passes(
            np.ascontiguousarray(guess, dtype=float), anchor, contact, normal, mu_thr, self._eligible, grip.nodes,
            grip.positions, model.dl, model.ks, model._kb_nodes, model.node_weights, c, ref, self._band.ab, tol, xtol,
            e_scale, opts.max_iter, opts.armijo, opts.min_step, self._budget[2], self._ntol, self._ftol, self._ztol,
            self.smoothing)
        self.iterations += total_its
        self.evaluations += total_evals
        self.solves += k
        extra = 2 * np.flatnonzero(solved) + 1  # the held coordinates of the last solve: the contact heights
        eq = kernel_equilibrium(q_eq, grip, converged, it, state, strain, energy, grad, res, opts, tol, extra, evals)
        forces = np.zeros((len(q), 2))
        forces[solved, 1] = grad[solved, 1]
        dx = q[:, 0] - anchor
        stick = contact & (np.abs(dx) <= self.smoothing)
        sign = np.where(contact & ~stick, np.sign(dx), 0.0)
        return _Identified(contact, stick, sign, normal, q, eq, forces, bool(eq.success and settled), k)


@numba.njit(cache=True, error_model="numpy")
def _identify_passes(guess, anchor, contact, normal, mu, eligible, grip_nodes, grip_pos, dl, ks, kb, w, visc_c,
                     visc_ref, ab, tol, xtol, e_scale, max_iter, armijo, min_step, max_passes, ntol, ftol, ztol,
                     smoothing):
    """:meth:`TableContact._identify`'s passes compiled, each pass's solve the compiled Newton loop
    (:func:`paperfold.rod._kernels.newton_loop`) with the contact nodes' heights held and the Huber-smoothed
    friction of width ``smoothing``. Returns the answer of the last converged pass (the guess if none), the fields
    of the last solve (its ``q`` and the contact set it held), the sets after it, whether the normal forces
    settled, the passes and what they cost in all."""
    n = guess.shape[0]
    ndof = 2 * n
    contact = contact.copy()
    normal = normal.copy()
    q = guess
    xp = np.zeros(n)
    gp = np.zeros(n)
    has_history = False
    no_sign = np.zeros(n)
    free = np.ones(ndof, dtype=np.bool_)
    mask = np.zeros(ab.shape, dtype=np.bool_)
    solved = contact.copy()
    total_its = 0
    total_evals = 0
    q_eq = guess
    energy = 0.0
    grad = np.zeros((n, 2))
    res = 0.0
    converged = False
    it = 0
    state = 0
    strain = 0.0
    evals = 0
    settled = False
    k = 0
    for k in range(1, max_passes + 1):
        q0 = q.copy()
        weight = np.zeros(n)
        for i in range(n):
            if contact[i]:
                q0[i, 1] = 0.0
                weight[i] = mu[i] * normal[i]
        for m in range(grip_nodes.shape[0]):
            q0[grip_nodes[m], 0] = grip_pos[m, 0]
            q0[grip_nodes[m], 1] = grip_pos[m, 1]
        # the free DOFs and the Hessian's mask of the contact set (statics.System)
        held = False
        for i in range(n):
            free[2 * i] = True
            free[2 * i + 1] = not contact[i]
            held |= contact[i]
            solved[i] = contact[i]
        for m in range(grip_nodes.shape[0]):
            free[2 * grip_nodes[m]] = False
            free[2 * grip_nodes[m] + 1] = False
        band_mask(free, mask)
        noise = roundoff_noise(q0, ks, dl)
        # with no coordinate held but the grip's, the turned trial first (statics.solve_equilibrium)
        q_eq, energy, grad, res, converged, it, state, strain, evals = newton_loop(
            q0, dl, ks, kb, w, anchor, weight, no_sign, True, smoothing, visc_c, visc_ref, ab, mask, free, tol, xtol,
            noise, e_scale, max_iter, armijo, min_step, not held)
        total_its += it
        total_evals += evals
        if not converged:
            break
        q = q_eq
        release = np.zeros(n, dtype=np.bool_)
        land = np.zeros(n, dtype=np.bool_)
        moved = False
        for i in range(n):
            nz = grad[i, 1] if contact[i] else 0.0
            release[i] = contact[i] and normal[i] <= ntol and nz < -ftol
            land[i] = not contact[i] and eligible[i] and q[i, 1] < -ztol
            moved |= release[i] or land[i]
        raw = np.zeros(n)
        for i in range(n):
            contact[i] = (contact[i] and not release[i]) or land[i]
            if contact[i] and not land[i]:
                raw[i] = grad[i, 1]
        if moved:
            has_history = False
            normal = np.maximum(raw, 0.0)
            continue
        gap = 0.0  # np.max(np.abs(raw - normal)), NaN included
        for i in range(n):
            a = abs(raw[i] - normal[i])
            if a > gap or np.isnan(a):
                gap = a
                if np.isnan(a):
                    break
        if gap > ntol:
            new = secant_step(xp, gp, has_history, normal, raw)
            xp = normal.copy()
            gp = raw.copy()
            has_history = True
            normal = new
        else:
            settled = True
            break
    return (q, q_eq, energy, grad, res, converged, it, state, strain, evals, solved, contact, normal, settled, k,
            total_its, total_evals)


#: how :func:`_exact_passes` ended (besides settling)
PASSES_NEWTON, PASSES_CYCLE, PASSES_BUDGET = 1, 2, 3


@numba.njit(cache=True, error_model="numpy")
def _exact_passes(guess, anchor, contact, stick, sign, normal, mu, eligible, grip_nodes, grip_pos, dl, ks, kb, w,
                  visc_c, visc_ref, ab, tol, xtol, e_scale, max_iter, armijo, min_step, max_strain, max_passes,
                  ntol, ftol, ztol, microslip, block_slip, block_strain):
    """:meth:`TableContact._exact`'s active-set passes compiled, each pass's solve the compiled Newton loop of
    :func:`paperfold.rod.statics.solve_equilibrium` (:func:`paperfold.rod._kernels.newton_loop`) on the
    rod with the pass's coordinates held; :meth:`TableContact._exact` says what each rule is for."""
    n = guess.shape[0]
    ndof = 2 * n
    contact = contact.copy()
    stick = stick.copy()
    sign = sign.copy()
    normal = normal.copy()
    q = guess.copy()
    keys = np.zeros((max_passes, 3 * n))
    n_keys = 0
    xp = np.zeros(n)
    gp = np.zeros(n)
    has_history = False
    free = np.ones(ndof, dtype=np.bool_)
    mask = np.zeros(ab.shape, dtype=np.bool_)
    forces = np.zeros((n, 2))
    total_its = 0
    total_evals = 0
    energy = 0.0
    grad = np.zeros((n, 2))
    res = 0.0
    converged = False
    it = 0
    state = 0
    strain = 0.0
    end = PASSES_BUDGET
    k = 0
    for k in range(1, max_passes + 1):
        q0 = q.copy()
        slip = contact & ~stick
        weight = np.zeros(n)
        for i in range(n):
            if contact[i]:
                q0[i, 1] = 0.0
            if stick[i]:
                q0[i, 0] = anchor[i]
            if slip[i]:
                weight[i] = mu[i] * normal[i]
        for m in range(grip_nodes.shape[0]):
            q0[grip_nodes[m], 0] = grip_pos[m, 0]
            q0[grip_nodes[m], 1] = grip_pos[m, 1]
        # the free DOFs and the Hessian's mask of this pass's sets (statics.System)
        for i in range(n):
            free[2 * i] = not stick[i]
            free[2 * i + 1] = not contact[i]
        for m in range(grip_nodes.shape[0]):
            free[2 * grip_nodes[m]] = False
            free[2 * grip_nodes[m] + 1] = False
        band_mask(free, mask)
        noise = roundoff_noise(q0, ks, dl)
        q, energy, grad, res, converged, it, state, strain, evals = newton_loop(
            q0, dl, ks, kb, w, anchor, weight, sign, False, 0.0, visc_c, visc_ref, ab, mask, free, tol, xtol, noise,
            e_scale, max_iter, armijo, min_step, False)
        total_its += it
        total_evals += evals
        forces = np.zeros((n, 2))  # the table's forces: those of the held coordinates
        for i in range(n):
            if stick[i]:
                forces[i, 0] = grad[i, 0]
            if contact[i]:
                forces[i, 1] = grad[i, 1]
        if not converged:
            end = PASSES_NEWTON
            break
        physical = strain <= max_strain
        contact, stick, sign, raw, new_normal, changed = update_sets(
            q, forces, anchor, contact, stick, sign, normal, mu, eligible, ntol, ftol, ztol, microslip,
            block_slip and strain <= block_strain)
        if changed:
            key = np.empty(3 * n)
            for i in range(n):
                key[i] = 1.0 if contact[i] else 0.0
                key[n + i] = 1.0 if stick[i] else 0.0
                key[2 * n + i] = sign[i]
            cycle = False
            for m in range(n_keys):
                if np.all(keys[m] == key):
                    cycle = True
                    break
            if cycle:
                normal = new_normal
                end = PASSES_CYCLE
                break
            keys[n_keys] = key
            n_keys += 1
            has_history = False
            normal = new_normal
        else:
            gap = 0.0
            for i in range(n):
                if contact[i] and not stick[i] and abs(raw[i] - normal[i]) > gap:
                    gap = abs(raw[i] - normal[i])
            if gap > ntol:
                changed = True
                sec = secant_step(xp, gp, has_history, normal, raw)
                xp = normal.copy()
                gp = raw.copy()
                has_history = True
                for i in range(n):
                    normal[i] = sec[i] if (contact[i] and not stick[i]) else new_normal[i]
            else:
                normal = new_normal
        if not changed and not physical:
            j = 0
            worst = -1.0
            for e in range(n - 1):
                x = q[e + 1, 0] - q[e, 0]
                z = q[e + 1, 1] - q[e, 1]
                v = abs(np.sqrt(x * x + z * z) / dl - 1.0)
                if v > worst:
                    worst = v
                    j = e
            if contact[j] or contact[j + 1]:
                changed = True
                for i in (j, j + 1):
                    contact[i] = False
                    stick[i] = False
                for i in range(n):
                    if not (contact[i] and not stick[i]):
                        sign[i] = 0.0
                    normal[i] = new_normal[i] if contact[i] else 0.0
        if not changed:
            end = 0
            break
    return (q, energy, grad, res, converged, it, state, strain, forces, contact, stick, sign, normal, end, k,
            total_its, total_evals)
