"""Execute a trajectory file on the simulated sheet and measure the fold (paper Sec. VI-D, docs/design.md sec. 7).

Protocol, the same for every method: the flat sheet gripped at ``(0, 0)`` with ``alpha = 0``; a straight
approach to the trajectory's first waypoint; then the waypoints in order. The sheet is two rods, its left
and right halves, driven by the same gripper, each with its own table friction (the paper's table is not
flat, so the halves slide differently); without a perturbation the halves are identical and one is run.
:class:`SheetRobot` is that gripper on those halves, with the perturbation, and computes the figures below:
:func:`execute` moves it through a trajectory, the online loop's ``SimulatedRobot`` part by part.

Metrics (:func:`~paperfold.referee.core.fold_length`, :func:`~paperfold.referee.core.spin_error`):

- **Sliding** ``d``: displacement of the free edge ``q_0`` along ``+x`` at the end.
- **Fold length**: the top layer's length after an ideal crease. The gripped edge is put down at
  ``x_e`` = its final ``x`` plus the planner's goal offset (the trajectory's ``C`` minus its last
  waypoint's ``x``: 1 cm for the network's plans, 0 for the baselines, which end on the table at ``C``),
  and the loop between the lift-off point and the edge is flattened. With the free edge at
  ``x_0 = l + d``, an inextensible sheet of length ``l`` folded at ``x_k`` has a bottom layer
  ``[x_k, x_0]`` and a top layer ``[x_k, x_e]``, so ``(x_0 - x_k) + (x_e - x_k) = l``, hence
  ``x_k = (x_0 + x_e - l) / 2`` and the fold length is ``x_e - x_k = (x_e - d) / 2``. With no sliding and
  the edge at ``C`` it is exactly ``C / 2``; every millimetre of sliding costs half a millimetre of fold.
- **Spin error**: ``theta_err = atan((fold_left - fold_right) / w)``, ``w`` the sheet's width (for the
  square folded along its diagonal, its widest section).

**The gripper's jaw** (:func:`~paperfold.referee.core.check_jaw`): a rigid segment of depth ``d_jaw`` (config
``robot.jaw.depth_m``, default :data:`~paperfold.defaults.JAW_DEPTH_M`) continuing the sheet's tangent beyond the grip,
along ``(-cos alpha, sin alpha)``; its thickness is neglected, like the sheet's. A waypoint whose jaw tip is below the
table, ``z + d_jaw sin alpha < -tol`` with ``tol`` one edge of the sheet's rod (its resolution), is refused:
:func:`execute` raises :class:`~paperfold.referee.core.InfeasibleTrajectory` naming the waypoint and the depth before
anything moves, and :class:`SheetRobot` stops the gripper there (status ``infeasible``). The flat grasp
(``alpha = 0``) and a landing at ``alpha = pi`` put the jaw on the table and are allowed. The jaw is also a body the
sheet cannot pass through: a smooth, two-sided segment in the simulator's exact contact
(:mod:`paperfold.rod.selfcontact`), whose push on the sheet is part of the gripper's force and work.

**No fold** (fold length NaN, :func:`half_fold` by :func:`~paperfold.referee.core.no_fold_reason`, status
``no_fold`` with the reason): a half whose sheet left the table
(:class:`~paperfold.rod.sheet_simulator.SheetLost`: lifted off whole, e.g. sprung up after a snap-through);
a far edge that ends behind the grip (``l + d < x_grip - tol``: the loop was pushed back under the gripper); a
top layer longer than the bottom one by more than ``tol`` (``x_e - x_k > l - (x_e - x_k) + tol``: the ideal
crease would lay the gripped edge beyond the far one). ``(x_e - d) / 2`` means a fold length only where none of
these holds.

**Statuses** (:attr:`Execution.status`, the words of :data:`paperfold.referee.core.STATUSES`): ``completed`` (every
waypoint followed, a fold), ``incomplete`` (stopped before the last waypoint, the edge put at ``C``),
``no_fold``, ``infeasible`` (the jaw below the table); ``error`` (the execution could not start) is the grid's
and the CLI's for a :class:`~paperfold.referee.core.TrajectoryError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from paperfold.defaults import JAW_DEPTH_M, MU_K, MU_S
from paperfold.referee.core import (
    ExecutionFrames,
    InfeasibleTrajectory,
    Perturbation,
    TrajectoryError,
    check_jaw,
    check_reach,
    fold_length,
    no_fold_reason,
    perturbed_poses,
    spin_error,
)
from paperfold.rod.contact import Friction
from paperfold.rod.sheet import SheetSpec
from paperfold.rod.sheet_simulator import ExecutionError, SheetSimulator
from paperfold.trajectory import TrajectoryFileError, read_trajectory

__all__ = ["Execution", "HalfResult", "SheetRobot", "execute", "execution_frames", "half_fold", "load_trajectory"]


def half_fold(sim: SheetSimulator, x_edge: float, sliding: float, length_m: float, lgb_m: float,
              tolerance_m: float) -> tuple[float, str | None]:
    """:func:`~paperfold.referee.core.fold_length` of one simulated half and ``None``, or NaN and why there is no
    fold (:func:`~paperfold.referee.core.no_fold_reason`: the sheet left the table, the far edge ends behind the
    grip, the top layer is longer than the bottom one by more than ``tolerance_m``). ``x_edge``, ``sliding``,
    ``length_m`` [m]; the simulator's grip is in units of ``lgb_m``. A perfect half fold has ``x_e = l + d``
    exactly: top and bottom equal."""
    fold = fold_length(x_edge, sliding)
    why = no_fold_reason(fold, length_m, length_m + sliding, float(sim.grip[0]) * lgb_m, tolerance_m, lost=sim.lost)
    return (float("nan"), why) if why is not None else (fold, None)


@dataclass(frozen=True)
class HalfResult:
    """One half's execution: sliding [m], fold length [m], snap events, largest gripper force [N/(rho g A)
    units converted: a fraction of the half's weight], the nominal waypoints it reached, its failure, why it
    is no fold (:func:`half_fold`; ``None`` for a fold)."""

    sliding_m: float
    fold_length_m: float
    snaps: list
    max_force_over_weight: float
    completed_waypoints: int
    failure: str | None
    no_fold: str | None = None


@dataclass
class Execution:
    """The result of one execution, both halves."""

    left: HalfResult
    right: HalfResult
    fold_length_m: float
    sliding_m: float
    spin_error_deg: float
    cpu_seconds: float
    waypoints: int
    c_m: float
    simulators: list = field(default_factory=list, repr=False)
    length_m: float = math.nan
    #: the sheet's true L_gb [m] (the planner's times the perturbation's lgb_scale)
    lgb_m: float = math.nan
    #: the refusal where the gripper's jaw would have gone below the table (module docstring), else None
    infeasible: str | None = None
    #: the sheet's weight in the rod's units (rho g A L_gb: its length over L_gb for a uniform strip)
    weight_bar: float = math.nan

    @property
    def all_snaps(self) -> list:
        """Snap events of both halves (once where the halves are one run, an unperturbed execution)."""
        return list(self.left.snaps) + ([] if self.right is self.left else list(self.right.snaps))

    @property
    def snap_events(self) -> int:
        return len(self.all_snaps)

    @property
    def snap_energy_m(self) -> tuple[float, float]:
        """Largest and total energy the snaps released, over the sheet's weight [m]: the drop of the whole
        sheet's weight that releases as much (0 without a snap)."""
        e = [s.energy_released / self.weight_bar * self.lgb_m for s in self.all_snaps]
        return (max(e), float(sum(e))) if e else (0.0, 0.0)

    @property
    def snap_jump_max_m(self) -> float:
        """The largest node displacement of a snap [m] (0 without a snap)."""
        return max((s.jump * self.lgb_m for s in self.all_snaps), default=0.0)

    @property
    def completed(self) -> bool:
        return self.left.failure is None and self.right.failure is None

    @property
    def no_fold_reason(self) -> str | None:
        """Why a half has no fold (:func:`half_fold`), the left half's first."""
        return self.left.no_fold or self.right.no_fold

    @property
    def status(self) -> str:
        """``infeasible``, ``no_fold``, ``incomplete`` or ``completed`` (module docstring)."""
        if self.infeasible is not None:
            return "infeasible"
        if not np.isfinite(self.fold_length_m):
            return "no_fold"
        return "completed" if self.completed else "incomplete"

    def frames(self, method: str = "") -> ExecutionFrames:
        """The left half's every accepted shape [m] and its figures (an execution kept with its simulators,
        ``keep_simulators``, whose simulator kept the shapes, ``keep_shapes``)."""
        if not self.simulators:
            raise ValueError("the execution kept no simulators (execute(..., keep_simulators=True))")
        h, shapes = self.left, [q * self.lgb_m for q in self.simulators[0].shapes]
        return ExecutionFrames(method, self.length_m, 0.5 * self.c_m, shapes, h.sliding_m, h.fold_length_m,
                               h.completed_waypoints, self.waypoints, h.failure)

    def summary(self) -> dict:
        """JSON-ready figures of the execution."""
        e_max, e_total = self.snap_energy_m
        return {
            "status": self.status,
            "no_fold_reason": self.no_fold_reason,
            "fold_length_m": self.fold_length_m,
            "fold_error_m": self.fold_length_m - 0.5 * self.c_m,
            "target_fold_length_m": 0.5 * self.c_m,
            "sliding_m": self.sliding_m,
            "spin_error_deg": self.spin_error_deg,
            "snap_events": self.snap_events,
            "snaps": [asdict(s) for s in self.all_snaps],
            "snap_energy_max_m": e_max,
            "snap_energy_total_m": e_total,
            "snap_jump_max_m": self.snap_jump_max_m,
            "max_gripper_force_over_weight": max(self.left.max_force_over_weight, self.right.max_force_over_weight),
            "completed": self.completed,
            "completed_waypoints": min(self.left.completed_waypoints, self.right.completed_waypoints),
            "waypoints": self.waypoints,
            "failure": self.left.failure or self.right.failure,
            "cpu_seconds": self.cpu_seconds,
            "halves": {"left": _half_dict(self.left), "right": _half_dict(self.right)},
        }


def _half_dict(h: HalfResult) -> dict:
    return {"sliding_m": h.sliding_m, "fold_length_m": h.fold_length_m, "snap_events": len(h.snaps),
            "completed_waypoints": h.completed_waypoints, "failure": h.failure, "no_fold": h.no_fold}


def load_trajectory(path) -> tuple[np.ndarray, dict]:
    """Waypoints ``(n, 3)`` of ``(x [m], z [m], alpha [rad])`` and the sidecar of a trajectory CSV.

    Raises :class:`~paperfold.referee.core.TrajectoryError` for a file that is not one (missing columns, non-finite
    values, a header-only file of a failed baseline, no sidecar with its crease target).
    """
    try:
        df, meta = read_trajectory(path)  # the pair checked (TrajectoryPairError), every row validated
    except FileNotFoundError:
        raise TrajectoryError(f"{path}: no such trajectory file") from None
    except TrajectoryFileError as e:
        raise TrajectoryError(str(e)) from None
    missing = [c for c in ("x", "z", "alpha") if c not in df.columns]
    if missing:
        raise TrajectoryError(f"{path}: not a trajectory of the project's format (missing columns {missing})")
    if meta.get("status") == "failed" or len(df) == 0:
        raise TrajectoryError(f"{path}: the trajectory is empty (a failed plan: {meta.get('error', 'no rows')})")
    try:
        poses = df[["x", "z", "alpha"]].to_numpy(dtype=float)
    except ValueError as e:  # text in a number column
        raise TrajectoryError(f"{path}: not a number in its x, z or alpha column ({e})") from None
    if not np.all(np.isfinite(poses)):
        raise TrajectoryError(f"{path}: non-finite gripper states")
    if "scenario" not in meta or "C_m" not in meta.get("scenario", {}):
        raise TrajectoryError(f"{path}: its sidecar {Path(path).with_suffix('.json')} with the crease target C is "
                              "missing")
    return poses, meta


class SheetRobot:
    """The gripper on the simulated sheet's two halves (module docstring): one :class:`SheetSimulator` per half,
    one for both where their friction is the same, and the perturbation applied to every commanded pose.

    ``lgb_m`` is the ``L_gb`` the plan was made for; the sheet's own is ``lgb_true_m = lgb_m * lgb_scale`` of the
    perturbation. A pose commanded for waypoint ``k`` of the nominal trajectory is missed by the perturbation's
    ``jitter_m[k]`` and ``jitter_rad[k]`` (its last row for ``k`` beyond it), and a height below the table is
    put on the table (``z = max(z, 0)``). A pose whose jaw tip (depth ``jaw_depth_m``) lies more than one edge of
    the rod below the table stops the gripper before it moves there (:func:`~paperfold.referee.core.check_jaw`;
    :attr:`infeasible`).

    ``halt_on_failure``: a half that cannot follow stops the gripper (a robot: both halves are one sheet, and
    nothing moves after the first failure). Otherwise only that half stops and the other goes on to the end
    (:func:`execute`: each half folded as far as it can).
    """

    def __init__(self, length_m: float, width_m: float, lgb_m: float, profile: str = "uniform",
                 perturbation: Perturbation | None = None, resolution: dict | None = None,
                 simulator: dict | None = None, halt_on_failure: bool = False, jaw_depth_m: float = JAW_DEPTH_M):
        p = perturbation or Perturbation.nominal()
        if not (np.isfinite(jaw_depth_m) and jaw_depth_m >= 0):
            raise ValueError(f"the jaw's depth must be >= 0, got {jaw_depth_m!r}")
        self.jaw_depth_m = float(jaw_depth_m)
        self.perturbation, self.halt_on_failure = p, halt_on_failure
        self.length_m, self.width_m, self.profile = length_m, width_m, profile
        self.lgb_true_m = lgb_m * p.lgb_scale
        self.spec = SheetSpec(length_m, self.lgb_true_m, profile, **(resolution or {}))
        #: the rod's resolution [m], one edge: the tolerance of the jaw's and the fold's checks
        self.tolerance_m = self.spec.length_m / self.spec.n_edges
        #: the refusal of a pose that puts the jaw below the table (core.check_jaw), else None
        self.infeasible: str | None = None
        pairs = [(p.mu_s[0], p.mu_k[0])] if p.symmetric else list(zip(p.mu_s, p.mu_k))
        #: the simulated halves: (left, right), or one run for both
        sim_args = {"jaw_depth": self.jaw_depth_m / self.lgb_true_m} | dict(simulator or {})
        self.sims = [SheetSimulator(self.spec, Friction(ms, mk), **sim_args) for ms, mk in pairs]
        #: per simulated half: the nominal waypoints it reached (the highest index reached + 1), its failure
        self.reached = [0] * len(self.sims)
        self.failures: list[str | None] = [None] * len(self.sims)
        self.commanded = 0  # poses commanded so far

    @property
    def failure(self) -> str | None:
        """The failure of the first half that could not follow (``None`` while every half follows)."""
        return next((f for f in self.failures if f is not None), None)

    def actual_poses(self, poses_m: np.ndarray, index: int = 0) -> np.ndarray:
        """The poses ``(n, 3)`` [m, m, rad] the gripper reaches for ``poses_m``, row ``j`` commanded for nominal
        waypoint ``index + j``: :func:`~paperfold.referee.core.perturbed_poses` of the robot's perturbation."""
        return perturbed_poses(poses_m, self.perturbation, index)

    def move(self, poses_m: np.ndarray, index: int = 0) -> str | None:
        """Carry the grip through ``poses_m`` ``(n, 3)`` [m, m, rad] in order, row ``j`` commanded for nominal
        waypoint ``index + j`` (the class docstring). Returns the failure, or ``None`` while every half follows."""
        cmd = self.actual_poses(poses_m, index)
        bar = np.column_stack([cmd[:, 0] / self.lgb_true_m, cmd[:, 1] / self.lgb_true_m, cmd[:, 2]])
        for j, g in enumerate(bar):
            if (self.halt_on_failure and self.failure is not None) or self.infeasible is not None:
                break
            try:
                check_jaw(cmd[j], self.jaw_depth_m, self.tolerance_m, int(index) + j)
            except InfeasibleTrajectory as e:  # the jaw would enter the table: nothing moves from here on
                self.infeasible = str(e)
                self.failures = [f or str(e) for f in self.failures]
                break
            self.commanded += 1
            for h, sim in enumerate(self.sims):
                if self.failures[h] is not None:
                    continue
                try:
                    sim.move_to(*g)
                except ExecutionError as e:
                    self.failures[h] = str(e)
                    if self.halt_on_failure:
                        break
                    continue
                self.reached[h] = max(self.reached[h], int(index) + j + 1)
        return self.failure

    def sliding_m(self) -> tuple[float, float]:
        """The far edge's sliding of the left and right halves [m] now."""
        d = [s.sliding * self.lgb_true_m for s in self.sims]
        return (d[0], d[-1])

    def result(self, c_m: float, nominal_m: np.ndarray, stopped: bool = False, cpu_seconds: float = 0.0,
               keep_simulators: bool = False) -> Execution:
        """The figures of the fold (module docstring) for the crease target ``c_m`` and the nominal trajectory
        ``nominal_m`` ``(n, 3)`` (its last ``x`` gives the planner's goal offset, its rows the waypoints).

        The gripped edge goes down at ``C`` for a half that failed, and for both where ``stopped`` (the run
        ended early). A sheet the gripper never moved was not folded: its fold lengths are NaN."""
        nominal_m = np.asarray(nominal_m, dtype=float).reshape(-1, 3)
        lgb = self.lgb_true_m
        offset = c_m - nominal_m[-1, 0]  # the planner's goal offset (0 for the baselines)
        results = []
        for sim, done, failure in zip(self.sims, self.reached, self.failures):
            d = sim.sliding * lgb
            x_edge = c_m if (failure is not None or stopped) else sim.grip[0] * lgb + offset
            if self.commanded:
                fold, no_fold = half_fold(sim, x_edge, d, self.length_m, lgb, self.tolerance_m)
            else:
                fold, no_fold = float("nan"), "the gripper never moved"
            fmax = max(float(np.hypot(*r.force)) for r in sim.records) / sim.model.total_weight
            results.append(HalfResult(d, fold, list(sim.snaps), fmax, done, failure, no_fold))
        left, right = results if len(results) == 2 else (results[0], results[0])  # symmetric: one run, both halves
        fold = 0.5 * (left.fold_length_m + right.fold_length_m)
        sims = self.sims * (2 // len(self.sims))
        return Execution(left, right, fold, 0.5 * (left.sliding_m + right.sliding_m),
                         spin_error(left.fold_length_m, right.fold_length_m, self.width_m), cpu_seconds,
                         len(nominal_m), c_m, sims if keep_simulators else [], self.length_m, lgb,
                         self.infeasible, float(self.sims[0].model.total_weight))


def execute(poses_m: np.ndarray, c_m: float, length_m: float, width_m: float, lgb_m: float,
            profile: str = "uniform", mu_s: float = MU_S, mu_k: float = MU_K,
            perturbation: Perturbation | None = None, resolution: dict | None = None,
            simulator: dict | None = None, keep_simulators: bool = False,
            jaw_depth_m: float = JAW_DEPTH_M) -> Execution:
    """Execute gripper states ``poses_m`` ``(n, 3)`` [m, m, rad] on the sheet (module docstring).

    Raises :class:`~paperfold.referee.core.InfeasibleTrajectory` before anything moves where a waypoint puts the
    jaw of depth ``jaw_depth_m`` below the table (:func:`~paperfold.referee.core.check_jaw`).

    ``lgb_m`` is the ``L_gb`` the plan was made for; the sheet's true one is ``lgb_m * lgb_scale`` of the
    perturbation. ``resolution``: :class:`SheetSpec` fields (``min_edges``, ``max_edge_m``,
    ``thickness_m``); ``simulator``: :class:`SheetSimulator` fields (``max_step``, ``snap_jump``, ...).
    """
    t0 = time.process_time()
    poses_m = np.asarray(poses_m, dtype=float).reshape(-1, 3)
    p = perturbation or Perturbation.nominal(mu_s, mu_k)
    check_reach(poses_m, length_m)
    robot = SheetRobot(length_m, width_m, lgb_m, profile, p, resolution, simulator, jaw_depth_m=jaw_depth_m)
    check_jaw(poses_m, robot.jaw_depth_m, robot.tolerance_m)
    robot.move(poses_m)
    return robot.result(c_m, poses_m, cpu_seconds=time.process_time() - t0, keep_simulators=keep_simulators)


def execution_frames(poses_m, c_m: float, length_m: float, width_m: float, lgb_m: float, profile: str = "uniform",
                     mu_s: float = MU_S, mu_k: float = MU_K, resolution: dict | None = None,
                     simulator: dict | None = None, method: str = "",
                     jaw_depth_m: float = JAW_DEPTH_M) -> ExecutionFrames:
    """:func:`execute` unperturbed, keeping every shape of the sheet: the frames of its side views."""
    sim_settings = dict(simulator or {}) | {"keep_shapes": True}
    ex = execute(poses_m, c_m, length_m, width_m, lgb_m, profile=profile, mu_s=mu_s, mu_k=mu_k,
                 resolution=resolution, simulator=sim_settings, keep_simulators=True, jaw_depth_m=jaw_depth_m)
    return ex.frames(method)
