"""The sheet planner's lift-off library: the flips of one paper, solved once by the DER of the whole sheet
(docs/planning.md, "The sheet planner").

A *flip* lifts the sheet up the zero-horizontal-force lift curve to a suspended length ``l_s`` of
``planning.sheet.flip_ls_fraction`` times the sheet's limit, then moves the grip in a straight line of position and
grip angle down to an *entry* near the grasp, where the grid part of a plan begins: the lifted strip folded over
into a loop. The move's poses lie off the zero-moment manifold (the grip is turned against its moment), so the
dataset cannot say what the sheet's friction demand is there; the DER of the whole sheet on the table does
(:class:`paperfold.rod.sheet_simulator.SheetSimulator`, with a table friction of :data:`STICK_MU`, so that nothing
slides: ``D`` = the table's total ``|F_x| / F_n`` on every load step of the move, and the sheet's largest
curvature on every accepted shape).

What a flip does depends on the paper only (its length and ``L_gb``, its outline, its bending limit, the jaw), not
on the crease target: so every flip from every start to every entry of a lattice of ``entry_spacing_bar`` within
``flip_radius_bar`` of the grasp is solved once per paper (rule ``sheet_liftoff``, ``results/planning/
{paper}_liftoff.npz``, with provenance), and the planner reads the library: each entry is one more departure of its
graph search, whose demand is the flip's solved peak (:func:`paperfold.planning.sheet.plan_sheet`). The move is
sent as the :data:`SEGMENTS` poses the DER was driven through, so the demand and curvature in the plan's sidecar are
the ones solved for exactly those poses.

A *stand-up* (:func:`build_standups`) serves a sheet a few ``L_gb`` long, such as the cardboard, for which every
flip and every way from the lift curve over the zero-moment manifold needs a demand above 1: up the lift curve until
almost the whole sheet hangs from the grip, then the sheet stood up on its far edge like a plank and rolled over onto
the zero-moment manifold above the crease line. Off that manifold the grip's angle is a control: along a line of
``(z, alpha)`` the grip's ``x`` is solved at every pose so that the gripper's horizontal force is zero (the table
then holds only what the load steps between two poses ask), and a short straight move ends at an entry, a point of
the manifold where its own ``D`` is small. The stand and the roll-over are shared by one paper's entries and solved
by the same DER; the planner takes each stand-up within the limits as one more departure at its solved peak.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from functools import cached_property

import numpy as np

from paperfold.gripper import jaw_ok
from paperfold.manifold.quantities import sheet_demand
from paperfold.planning.search import PlanningError
from paperfold.planning.sheet import SheetCells, SheetLimits
from paperfold.provenance import atomic_path, write_npz
from paperfold.rod.contact import Friction
from paperfold.rod.sheet import SheetSpec
from paperfold.rod.sheet_simulator import ExecutionError, SheetSimulator

__all__ = ["STICK_MU", "SEGMENTS", "LiftoffLibrary", "build_liftoff", "build_standups", "entry_lattice",
           "flip_up_poses", "standup_entries"]

#: the friction coefficient of the flips' table: high enough that no node slides (demands stay below about 1)
STICK_MU = 10.0
#: the poses of a flip's straight move (the DER is driven through them; the plan sends them)
SEGMENTS = 24
#: the lift curve's states the DER is driven through on the way up: every this many (0.01 L_gb of l_s apart)
UP_STRIDE = 5


@dataclass(eq=False)
class LiftoffLibrary:
    """The solved flips of one paper (module docstring), nondimensional.

    ``paper``: name, ``length_m``, ``lgb_m``, ``profile``; ``limits``: the :class:`SheetLimits` they were judged
    by (as a dict); ``ls_from`` ``(F,)``: the flips' starts on the lift curve; per entry ``k``: ``start[k]`` (an
    index into ``ls_from``), ``entry[k] = (x_bar, z_bar, alpha)``, ``move_demand[k]`` and ``move_kappa[k]``
    ``(SEGMENTS,)``: the DER's largest ``D`` over the load steps into each pose of the move and its largest
    curvature there (``inf`` from the pose where the DER failed or the sheet left the table), ``peak[k]``,
    ``kappa[k]``, and ``within[k]``: solved to the end with the curvature and the jaw within the limits (a move
    abandoned past the demand cap has ``inf`` from there on, so its peak is ``inf``)."""

    paper: dict
    limits: dict
    ls_from: np.ndarray
    start: np.ndarray
    entry: np.ndarray
    move_demand: np.ndarray
    move_kappa: np.ndarray
    metadata: dict = field(default_factory=dict)
    #: the paper's planner cells with their reach from the grasp through these flips
    #: (:class:`~paperfold.planning.sheet.SheetCells`, :func:`~paperfold.planning.sheet.sheet_cells`), or None
    cells: object = None
    #: the paper's stand-ups (:func:`build_standups`): a dict of ``ls_from``, ``stand``, ``entry`` ``(K, 3)``,
    #: ``poses`` ``(K, P, 3)`` (every pose sent after the lift curve), ``demand`` and ``kappa`` ``(K, P)``; or None
    standup: dict | None = None

    def standup_peak(self) -> np.ndarray:
        su = self.standup
        return np.max(su["demand"], axis=1) if su is not None and len(su["entry"]) else np.zeros(0)

    def standup_admissible(self, limits) -> np.ndarray:
        """The stand-ups solved to their entry with the curvature within ``limits`` and the jaw clear of the table
        at every pose."""
        su = self.standup
        if su is None or not len(su["entry"]):
            return np.zeros(0, dtype=bool)
        mv = su["poses"]
        jaw = np.all(jaw_ok(mv[..., 1], mv[..., 2], limits.jaw_depth_bar, limits.jaw_clearance_bar), axis=1)
        return (np.isfinite(self.standup_peak()) & (np.max(su["kappa"], axis=1) <= float(limits.kappa_max_bar))
                & jaw)

    @cached_property
    def peak(self) -> np.ndarray:
        return np.max(self.move_demand, axis=1) if len(self.start) else np.zeros(0)

    @cached_property
    def kappa(self) -> np.ndarray:
        return np.max(self.move_kappa, axis=1) if len(self.start) else np.zeros(0)

    @cached_property
    def within(self) -> np.ndarray:
        """:meth:`admissible` under the limits the library was solved for."""
        return self.admissible(SheetLimits(**self.limits))

    def admissible(self, limits) -> np.ndarray:
        """The flips solved to their entry with the curvature within ``limits`` and the jaw clear of the table at
        every pose of the move."""
        if not len(self.start):
            return np.zeros(0, dtype=bool)
        mv = self.all_move_poses()
        jaw = np.all(jaw_ok(mv[..., 1], mv[..., 2], limits.jaw_depth_bar, limits.jaw_clearance_bar), axis=1)
        return np.isfinite(self.peak) & (self.kappa <= float(limits.kappa_max_bar)) & jaw

    def all_move_poses(self) -> np.ndarray:
        """``(entries, SEGMENTS, 3)``: every entry's straight move (:meth:`move_poses`)."""
        a0 = np.asarray(self.metadata["up_end"], dtype=float).reshape(-1, 3)[self.start]
        t = np.arange(1, self.move_demand.shape[1] + 1) / self.move_demand.shape[1]
        return a0[:, None, :] + t[None, :, None] * (self.entry - a0)[:, None, :]

    def move_poses(self, k: int) -> np.ndarray:
        """The ``(SEGMENTS, 3)`` poses of entry ``k``'s straight move, from its start on the lift curve (the last
        of :func:`flip_up_poses`) to the entry."""
        a0 = np.asarray(self.metadata["up_end"][int(self.start[k])], dtype=float)
        t = np.arange(1, self.move_demand.shape[1] + 1) / self.move_demand.shape[1]
        return a0[None, :] + t[:, None] * (self.entry[k] - a0)[None, :]

    def check(self, paper: dict, limits) -> None:
        """Raise :class:`~paperfold.planning.search.PlanningError` unless the library was solved for this paper and
        these limits."""
        want = asdict(limits)
        for key in ("length_m", "lgb_m", "profile"):
            a, b = self.paper.get(key), paper.get(key)
            if (a != b) if isinstance(a, str) else not np.isclose(float(a), float(b), rtol=1e-12, atol=0):
                raise PlanningError(f"the lift-off library is for {key} = {a}, the scenario's is {b} (rebuild it)")
        for key, v in want.items():
            if not np.isclose(float(self.limits[key]), float(v), rtol=1e-12, atol=0) and not (
                    np.isinf(self.limits[key]) and np.isinf(v)):
                raise PlanningError(f"the lift-off library was judged by {key} = {self.limits[key]}, the scenario's "
                                    f"limit is {v} (rebuild it)")

    def save(self, path) -> None:
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            write_npz(fh, {"paper": np.array(json.dumps(self.paper, sort_keys=True)),
                           "limits": np.array(json.dumps(self.limits, sort_keys=True)),
                           "metadata": np.array(json.dumps(self.metadata, sort_keys=True, default=str)),
                           "ls_from": self.ls_from, "start": self.start, "entry": self.entry,
                           "move_demand": self.move_demand, "move_kappa": self.move_kappa,
                           **({} if self.cells is None else {
                               "cells_grid": np.array([self.cells.d, self.cells.ix0, self.cells.iz0], dtype=float),
                               "cells_D": self.cells.D, "cells_valid": self.cells.valid,
                               "cells_reach": self.cells.reach}),
                           **({} if self.standup is None else {
                               "su_meta": np.array(json.dumps({"ls_from": float(self.standup["ls_from"]),
                                                               "stand": [float(v) for v in self.standup["stand"]],
                                                               "up_end": [float(v) for v in self.standup["up_end"]],
                                                               "failed": self.standup.get("failed")})),
                               **{f"su_{k}": np.asarray(self.standup[k], dtype=float)
                                  for k in ("entry", "poses", "demand", "kappa")}})})

    @classmethod
    def load(cls, path) -> LiftoffLibrary:
        with np.load(path, allow_pickle=False) as d:
            cells = None
            if "cells_grid" in d:
                h, ix0, iz0 = d["cells_grid"].tolist()
                cells = SheetCells(float(h), int(ix0), int(iz0), d["cells_D"], d["cells_valid"], d["cells_reach"])
            standup = None
            if "su_meta" in d:
                standup = json.loads(str(d["su_meta"])) | {k: d[f"su_{k}"] for k in ("entry", "poses", "demand",
                                                                                     "kappa")}
            return cls(json.loads(str(d["paper"])), json.loads(str(d["limits"])), d["ls_from"], d["start"],
                       d["entry"], d["move_demand"], d["move_kappa"], json.loads(str(d["metadata"])), cells, standup)


def flip_up_poses(lift: dict, ls_f: float, n_ok: int | None = None) -> np.ndarray:
    """The lift curve's poses ``(x_bar, z_bar, alpha)`` the DER is driven through up to ``l_s = ls_f``: every
    :data:`UP_STRIDE`-th state, and the state at ``ls_f`` last (the flip's start)."""
    n = len(lift["ls_bar"]) if n_ok is None else int(n_ok)
    kf = int(min(np.searchsorted(lift["ls_bar"], ls_f), n - 1))
    idx = np.unique(np.append(np.arange(0, kf, UP_STRIDE), kf))
    return np.column_stack([lift["x_bar"][idx], lift["z_bar"][idx], lift["alpha"][idx]])


def entry_lattice(sm, limits, radius_bar: float, spacing_bar: float) -> np.ndarray:
    """The flips' entries: the points ``(i h, j h)``, ``i, j >= 1``, within ``radius_bar`` of the grasp where the
    dataset's state is defined, inside ``W`` and within every limit, with the dataset's ``alpha`` there:
    ``(n, 3)``."""
    h = float(spacing_bar)
    g = np.arange(1, int(np.floor(radius_bar / h)) + 1) * h
    X, Z = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    keep = np.hypot(X, Z) <= radius_bar + 1e-12
    X, Z = X[keep], Z[keep]
    f = sm.table(X, Z)
    ok = np.asarray(sm.workspace.contains(X, Z), bool) & limits.valid(f, Z)
    return np.column_stack([X[ok], Z[ok], np.asarray(f["alpha"], float)[ok]])


def _kappa(q: np.ndarray, dl: float) -> float:
    e = np.diff(q, axis=0)
    phi = np.arctan2(e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0], np.einsum("ij,ij->i", e[:-1], e[1:]))
    return float(np.max(np.abs(phi))) / dl


def build_liftoff(sm, limits, paper: dict, *, radius_bar: float, ls_from, spacing_bar: float,
                  segments: int = SEGMENTS, demand_cap: float = 1.0, log=None) -> LiftoffLibrary:
    """Solve every flip of ``paper`` (``name``, ``length_m``, ``lgb_m``, ``profile``) from each ``ls_from`` on the
    lift curve to each :func:`entry_lattice` point (module docstring). A flip is driven up the lift curve once per
    start, then each entry's move from a branch of that state (:meth:`SheetSimulator.branch`); a move is abandoned
    (``inf`` from there on) where the DER finds no equilibrium, the sheet leaves the table, the curvature passes the
    limit, or the demand passes ``demand_cap`` (a flip that needs a friction coefficient above it is of no use to a
    plan on a real table; the cap bounds what is solved, since such moves are the ones the DER solves most slowly)."""
    t0 = time.process_time()
    L = sm.lift
    ok = limits.valid(L, L["z_bar"]) & (L["ls_bar"] <= limits.ls_max_bar)
    n_ok = int(np.argmin(ok)) if not ok.all() else len(ok)
    entries = entry_lattice(sm, limits, float(radius_bar), float(spacing_bar))
    starts = [float(v) for v in ls_from if v <= min(limits.ls_max_bar, float(L["ls_bar"][max(n_ok - 1, 0)]))]
    spec = SheetSpec(float(paper["length_m"]), float(paper["lgb_m"]), str(paper.get("profile", "uniform")))
    st_idx, ent, dem, kap, up_end, up_failed = [], [], [], [], [], []
    t = np.arange(1, int(segments) + 1) / int(segments)
    for i, ls_f in enumerate(starts):
        up = flip_up_poses(L, ls_f, n_ok)
        up_end.append([float(v) for v in up[-1]])
        sim = SheetSimulator(spec, Friction(STICK_MU, STICK_MU))
        try:
            for g in up:
                sim.move_to(*g)
        except ExecutionError as e:
            up_failed.append({"ls_bar": ls_f, "error": str(e)})
            continue
        for e_pose in entries:
            s = sim.branch()
            s.keep_shapes, s.shapes = True, []
            d_k = np.full(len(t), np.inf)
            k_k = np.full(len(t), np.inf)
            for j, tj in enumerate(t):
                n0 = len(s.records)
                try:
                    s.move_to(*(up[-1] + tj * (e_pose - up[-1])))
                except ExecutionError:
                    break
                tf = np.array([r.table_force for r in s.records[n0:]]).reshape(-1, 2)
                d_k[j] = float(np.max(np.abs(tf[:, 0]) / np.maximum(tf[:, 1], 1e-300))) if len(tf) else 0.0
                k_k[j] = max((_kappa(q, s.model.dl) for q in s.shapes), default=0.0)
                s.shapes = []
                if k_k[j] > limits.kappa_max_bar or d_k[j] > demand_cap:
                    break  # bent past the limit, or past the demand cap: refused, the rest need not be solved
            st_idx.append(i)
            ent.append(e_pose)
            dem.append(d_k)
            kap.append(k_k)
        if log is not None:
            log(f"flips from l_s_bar = {ls_f:.3f}: {len(entries)} entries solved "
                f"({time.process_time() - t0:.1f} CPU-s so far)")
    lib = LiftoffLibrary(
        paper={k: paper[k] for k in ("name", "length_m", "lgb_m", "profile") if k in paper}, limits=asdict(limits),
        ls_from=np.array(starts, dtype=float), start=np.array(st_idx, dtype=np.int64),
        entry=np.array(ent, dtype=float).reshape(-1, 3), move_demand=np.array(dem, dtype=float).reshape(-1, len(t)),
        move_kappa=np.array(kap, dtype=float).reshape(-1, len(t)),
        metadata={"radius_bar": float(radius_bar), "spacing_bar": float(spacing_bar), "segments": int(segments),
                  "demand_cap": float(demand_cap),
                  "stick_mu": STICK_MU, "up_stride": UP_STRIDE, "up_end": up_end, "up_failed": up_failed,
                  "entries": int(len(entries)), "cpu_seconds": time.process_time() - t0})
    return lib


def standup_entries(sm, limits, spacing_bar: float, demand_max: float) -> np.ndarray:
    """The stand-ups' entries: the points ``(i h, j h)``, ``i, j >= 1``, of the dataset's manifold inside ``W`` and
    within every limit where its whole-sheet demand ``D`` is at most ``demand_max`` (where the zero-moment states
    need hardly any horizontal force, near where the ``F_x = 0`` surface of :func:`build_standups` meets them), with
    the dataset's ``alpha`` there: ``(n, 3)``."""
    h = float(spacing_bar)
    wx0, wx1, wz0, wz1 = sm.workspace.bounds
    gx = np.arange(1, int(np.floor(min(wx1, 2.0 * limits.ls_max_bar) / h)) + 1) * h
    gz = np.arange(1, int(np.floor(min(wz1, limits.ls_max_bar) / h)) + 1) * h
    X, Z = (a.ravel() for a in np.meshgrid(gx, gz, indexing="ij"))
    f = sm.table(X, Z)
    ok = np.asarray(sm.workspace.contains(X, Z), bool) & limits.valid(f, Z)
    with np.errstate(invalid="ignore"):
        ok &= sheet_demand(f["fx_bar"], f["fn_bar"], f["ls_bar"], limits.length_bar) <= float(demand_max)
    return np.column_stack([X[ok], Z[ok], np.asarray(f["alpha"], float)[ok]])


def _fx_zero(sim, z: float, alpha: float, x_guess: float, tol: float, max_iter: int = 12):
    """The state of ``sim`` moved to the grip ``(x, z, alpha)`` whose ``x`` makes the gripper's horizontal force
    vanish (within ``tol``), by the secant method from ``x_guess``; each trial is a move from ``sim``'s state."""

    def trial(x):
        s = sim.branch()
        s.move_to(x, z, alpha)
        return s.records[-1].force[0], s

    xa = float(x_guess)
    fa, sa = trial(xa)
    if abs(fa) <= tol:
        return sa
    xb = xa + (0.01 if fa < 0 else -0.01)
    fb, sb = trial(xb)
    for _ in range(max_iter):
        if abs(fb) <= tol or fb == fa:
            break
        xc = float(np.clip(xb - fb * (xb - xa) / (fb - fa), xb - 0.1, xb + 0.1))
        xa, fa = xb, fb
        xb = xc
        fb, sb = trial(xb)
    return sb


def build_standups(sm, limits, paper: dict, *, ls_from: float, stand: tuple[float, float], entries,
                   stand_poses: int = 48, roll_poses: int = 48, final_poses: int = 8, demand_cap: float = 1.0,
                   tol: float = 2e-3, log=None) -> dict:
    """Solve the *stand-ups* of ``paper`` (docs/planning.md, "The sheet planner"): a short, stiff sheet lifted like a
    plank stood up on its far edge and rolled over, with the grip's angle as the control that keeps the gripper's
    horizontal force at zero, so that the table's friction has almost nothing to hold.

    Up the lift curve to ``l_s = ls_from`` (:func:`flip_up_poses`), then ``stand_poses`` poses along a straight
    line of ``(z, alpha)`` to ``stand = (z_bar, alpha)``, then for each entry ``(x_e, z_e, alpha_e)`` of
    ``entries`` ``roll_poses`` along the line of ``(z, alpha)`` to ``(z_e, alpha_e)``, at every pose the grip's
    ``x`` solved so that the gripper's horizontal force is zero (within ``tol``; the secant method on the DER of the
    whole sheet on the table of friction :data:`STICK_MU`), and last ``final_poses`` of a straight move to the entry
    itself. ``D`` and the curvature are the DER's over every load step into each pose, as for the flips. An entry's
    stand-up is abandoned (``inf`` from there on) where the DER finds no equilibrium, the sheet leaves the table, the
    curvature passes the limit or the demand passes ``demand_cap``. Returns the dict of
    :attr:`LiftoffLibrary.standup`."""
    t0 = time.process_time()
    entries = np.asarray(entries, dtype=float).reshape(-1, 3)
    n_pose = int(stand_poses) + int(roll_poses) + int(final_poses)
    up = flip_up_poses(sm.lift, float(ls_from))
    spec = SheetSpec(float(paper["length_m"]), float(paper["lgb_m"]), str(paper.get("profile", "uniform")))
    sim = SheetSimulator(spec, Friction(STICK_MU, STICK_MU))
    poses = np.full((len(entries), n_pose, 3), np.nan)
    dem = np.full((len(entries), n_pose), np.inf)
    kap = np.full((len(entries), n_pose), np.inf)

    def step(s, target, fx_zero: bool, x_guess: float = 0.0):
        n0 = len(s.records)
        if fx_zero:
            s2 = _fx_zero(s, target[0], target[1], x_guess, tol)
        else:
            s2 = s.branch()
            s2.move_to(*target)
        tf = np.array([r.table_force for r in s2.records[n0:]]).reshape(-1, 2)
        d = float(np.max(np.abs(tf[:, 0]) / np.maximum(tf[:, 1], 1e-300))) if len(tf) else 0.0
        return s2, np.array(s2.grip), d, _kappa(s2.sheet_q, s2.model.dl)

    shared: list = []
    failed = None
    try:
        for g in up:
            sim.move_to(*g)
        a0 = np.array(sim.grip)
        z_a = np.linspace(a0[1], stand[0], int(stand_poses) + 1)[1:]
        a_a = np.linspace(a0[2], stand[1], int(stand_poses) + 1)[1:]
        x, dx = float(a0[0]), 0.0
        for zj, aj in zip(z_a, a_a):
            sim, g, d, k = step(sim, (zj, aj), True, x + dx)
            dx, x = float(g[0]) - x, float(g[0])
            shared.append((g, d, k))
            if k > limits.kappa_max_bar or d > demand_cap:
                failed = f"the stand bent past the limit or passed the demand cap at z_bar {zj:.3f}"
                break
    except ExecutionError as e:
        failed = f"the stand failed: {e}"
    ns = len(shared)
    for i in range(len(entries)):
        for j, (g, d, k) in enumerate(shared):
            poses[i, j], dem[i, j], kap[i, j] = g, d, k
    if failed is None:
        a1 = np.array(sim.grip)
        for i, e in enumerate(entries):
            s, x, dx = sim, float(a1[0]), 0.0
            z_r = np.linspace(a1[1], e[1], int(roll_poses) + 1)[1:]
            a_r = np.linspace(a1[2], e[2], int(roll_poses) + 1)[1:]
            j = ns
            try:
                for zj, aj in zip(z_r, a_r):
                    s, g, d, k = step(s, (zj, aj), True, x + dx)
                    dx, x = float(g[0]) - x, float(g[0])
                    poses[i, j], dem[i, j], kap[i, j] = g, d, k
                    j += 1
                    if k > limits.kappa_max_bar or d > demand_cap:
                        raise ExecutionError("refused")
                g0 = np.array(s.grip)
                for tj in np.arange(1, int(final_poses) + 1) / int(final_poses):
                    s, g, d, k = step(s, g0 + tj * (e - g0), False)
                    poses[i, j], dem[i, j], kap[i, j] = g, d, k
                    j += 1
                    if k > limits.kappa_max_bar or d > demand_cap:
                        raise ExecutionError("refused")
            except ExecutionError:
                dem[i, j:] = np.inf
                kap[i, j:] = np.inf
                # the poses not reached: the line to the entry, so that every pose of the array is finite
                last = poses[i, j - 1] if j > 0 else a1
                rest = n_pose - j
                poses[i, j:] = last + (np.arange(1, rest + 1) / rest)[:, None] * (e - last)
            if log is not None:
                log(f"stand-up to entry ({e[0]:.2f}, {e[1]:.2f}): peak D {np.max(dem[i]):.4g} "
                    f"({time.process_time() - t0:.1f} CPU-s so far)")
    else:
        poses[:, ns:] = entries[:, None, :]
        if log is not None:
            log(failed)
    return {"ls_from": float(ls_from), "stand": (float(stand[0]), float(stand[1])),
            "up_end": [float(v) for v in up[-1]], "entry": entries, "poses": poses, "demand": dem, "kappa": kap,
            "failed": failed, "cpu_seconds": time.process_time() - t0}
