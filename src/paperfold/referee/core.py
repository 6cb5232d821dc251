"""What the two referees share (:mod:`paperfold.referee.planar`, :mod:`paperfold.referee.mujoco`): the status words
of an execution, the fold judgement and its no-fold messages, the gripper's jaw check, the perturbation of a trial
and its draw, the errors of a trajectory that cannot be executed, and the frames of a side view.

**Statuses** (:data:`STATUSES`, the words of the experiment grid's rows): ``completed`` (every waypoint followed,
a fold), ``incomplete`` (stopped before the last waypoint, the edge put at ``C``), ``no_fold``, ``infeasible``
(the jaw below the table), ``no_trajectory`` (the grid's row of a failed plan) and ``error`` (the execution
could not start: the grid's and the CLI's for a :class:`TrajectoryError`). :data:`FAILED` are those without a
figure.

**Fold** (:func:`fold_length`, :func:`spin_error`): with the free edge at ``x_0 = l + d`` and the gripped edge put
down at ``x_e``, the ideal crease gives the top layer ``(x_e - d) / 2``; the spin error is
``atan((fold_left - fold_right) / w)``.

**No fold** (:func:`no_fold_reason`): the sheet left the table (lifted off whole, e.g. sprung up after a
snap-through); a far edge that ends behind the grip (``x_far < x_grip - tol``: the loop was pushed back under the
gripper); a top layer longer than the bottom one by more than ``tol`` (``x_e - x_k > l - (x_e - x_k) + tol``: the
ideal crease would lay the gripped edge beyond the far one).

**The gripper's jaw** (:func:`check_jaw`): a rigid segment of depth ``d_jaw`` continuing the sheet's tangent
beyond the grip, along ``(-cos alpha, sin alpha)``; a waypoint whose jaw tip is below the table,
``z + d_jaw sin alpha < -tol``, is refused with :class:`InfeasibleTrajectory`.

**Perturbation** (:class:`Perturbation`, :func:`draw_perturbation`, :func:`perturbed_poses`): what differs in one
trial from the nominal execution, drawn with the spreads of the config's ``experiments.spread``
(:class:`~paperfold.config.PerturbationSpreadConfig`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from paperfold.config import PerturbationSpreadConfig
from paperfold.defaults import MU_K, MU_S
from paperfold.gripper import jaw_tip_heights

__all__ = ["EXECUTION_STATUSES", "FAILED", "INFEASIBLE_PREFIX", "SHEET_LOST", "STATUSES", "ExecutionFrames",
           "InfeasibleTrajectory", "Perturbation", "TrajectoryError", "check_jaw", "check_reach",
           "draw_perturbation", "fold_length", "no_fold_reason", "perturbed_poses",
           "spin_error"]

#: a trial's status (module docstring): the whole trajectory followed / stopped before its end / ended without a
#: fold / the jaw below the table / no trajectory (a failed plan) / the execution could not start
STATUSES = ("completed", "incomplete", "no_fold", "infeasible", "no_trajectory", "error")
#: the statuses an engine's execution reports (every one but the grid's ``no_trajectory``)
EXECUTION_STATUSES = tuple(s for s in STATUSES if s != "no_trajectory")
#: the statuses without a figure
FAILED = tuple(s for s in STATUSES if s not in ("completed", "incomplete"))
#: how the refusal of a pose that puts the jaw below the table begins (a controller that reports the robot's
#: failure as text keeps it, so a trial's row can say ``infeasible``)
INFEASIBLE_PREFIX = "infeasible: waypoint"
#: why there is no fold where the sheet left the table
SHEET_LOST = "the sheet left the table (its far edge is off the table)"


class TrajectoryError(ValueError):
    """A file that is not a trajectory of the project's format, or one the sheet cannot follow."""


class InfeasibleTrajectory(TrajectoryError):
    """A waypoint puts the gripper's jaw below the table (:func:`check_jaw`): ``waypoint`` its index, ``pose``
    ``(x [m], z [m], alpha [rad])``, ``depth_m`` how far the jaw's tip is below the table [m]."""

    def __init__(self, message: str, waypoint: int, pose: tuple, depth_m: float):
        super().__init__(message)
        self.waypoint, self.pose, self.depth_m = int(waypoint), tuple(float(v) for v in pose), float(depth_m)


def check_jaw(poses_m: np.ndarray, jaw_depth_m: float, tolerance_m: float, index: int = 0) -> None:
    """Raise :class:`InfeasibleTrajectory` for the first gripper state whose jaw tip lies more than
    ``tolerance_m`` below the table (row ``j`` is waypoint ``index + j``)."""
    tip = jaw_tip_heights(poses_m, jaw_depth_m)
    bad = np.flatnonzero(tip < -float(tolerance_m))
    if bad.size:
        j = int(bad[0])
        x, z, a = (float(v) for v in np.asarray(poses_m, dtype=float).reshape(-1, 3)[j])
        k = int(index) + j
        raise InfeasibleTrajectory(
            f"{INFEASIBLE_PREFIX} {k} (x, z, alpha) = ({1e3 * x:.1f} mm, {1e3 * z:.1f} mm, {a:.3f} rad) puts the "
            f"gripper's jaw (depth {1e3 * jaw_depth_m:.1f} mm) {-1e3 * tip[j]:.1f} mm below the table (tolerance "
            f"{1e3 * tolerance_m:.2f} mm, one edge of the sheet's rod)", k, (x, z, a), -float(tip[j]))


def check_reach(poses_m: np.ndarray, length_m: float) -> None:
    """Raise :class:`TrajectoryError` where a gripper state ``(x, z, alpha)`` lies farther than twice the sheet's
    length from the start."""
    poses_m = np.asarray(poses_m, dtype=float).reshape(-1, 3)
    reach = float(np.max(np.hypot(poses_m[:, 0], poses_m[:, 1])))
    if reach > 2.0 * length_m:
        raise TrajectoryError(f"the trajectory reaches {reach:.3f} m from the start, beyond the sheet's reach "
                              f"(its length is {length_m:.3f} m)")


def fold_length(x_edge: float, sliding: float) -> float:
    """Top-layer length after the ideal crease [m] (module docstring): ``(x_e - d) / 2``."""
    return 0.5 * (x_edge - sliding)


def spin_error(fold_left: float, fold_right: float, width: float) -> float:
    """Spin error [deg]: ``atan((fold_left - fold_right) / w)``."""
    return float(np.degrees(np.arctan((fold_left - fold_right) / width)))


def no_fold_reason(fold_m: float, length_m: float, x_far_m: float, x_grip_m: float, tolerance_m: float,
                   lost: bool = False, excess: bool = True) -> str | None:
    """Why a fold of top layer ``fold_m`` [m] is none (module docstring), or ``None`` for a fold: ``lost`` (the
    sheet left the table), the far edge at ``x_far_m`` behind the grip at ``x_grip_m`` by more than
    ``tolerance_m``, or a top layer longer than the bottom one (``length_m - fold_m``) by more than
    ``tolerance_m`` (``excess``: the message states by how much)."""
    if lost:
        return SHEET_LOST
    if x_far_m < x_grip_m - tolerance_m:
        return (f"the far edge ends at x = {1e3 * x_far_m:.1f} mm, behind the grip at "
                f"{1e3 * x_grip_m:.1f} mm")
    bottom = length_m - fold_m
    if fold_m - bottom > tolerance_m:
        return (f"the top layer ({1e3 * fold_m:.1f} mm) is longer than the bottom one ({1e3 * bottom:.1f} mm)"
                + (f" by {1e3 * (fold_m - bottom):.1f} mm" if excess else ""))
    return None


@dataclass(frozen=True)
class Perturbation:
    """What differs in one trial from the nominal execution (:func:`draw_perturbation`).

    ``mu_s``/``mu_k``: per half (left, right); ``lgb_scale``: the paper's true ``L_gb`` over the one the
    planner used; ``jitter_m`` ``(n, 2)`` and ``jitter_rad`` ``(n,)``: gripper errors added per waypoint.
    """

    mu_s: tuple[float, float] = (MU_S, MU_S)
    mu_k: tuple[float, float] = (MU_K, MU_K)
    lgb_scale: float = 1.0
    jitter_m: np.ndarray | None = None
    jitter_rad: np.ndarray | None = None

    @classmethod
    def nominal(cls, mu_s: float = MU_S, mu_k: float = MU_K) -> Perturbation:
        """The nominal execution on a table of friction ``mu_s``, ``mu_k`` under both halves: the planner's
        ``L_gb``, no jitter."""
        return cls((mu_s, mu_s), (mu_k, mu_k))

    @property
    def symmetric(self) -> bool:
        return self.mu_s[0] == self.mu_s[1] and self.mu_k[0] == self.mu_k[1]


def draw_perturbation(rng: np.random.Generator | int, n_waypoints: int, mu_s: float = MU_S, mu_k: float = MU_K,
                      spread: Mapping | PerturbationSpreadConfig | None = None) -> Perturbation:
    """One trial's perturbation, drawn from ``rng`` (a generator, or the seed of ``np.random.default_rng``) around
    the table's ``mu_s``, ``mu_k`` with the config's spreads (``experiments.spread``, its keys absent from
    ``spread`` at :class:`~paperfold.config.PerturbationSpreadConfig`'s defaults).

    The defaults: the friction of each half varies by 5 % around the table's (an assumption: the paper measured
    mu_s (MU_S) once, and blames a table that is not flat for the halves sliding differently); the paper's true
    L_gb differs from the planner's by 3.5 % (what a 1 mm error in the hanging-test drop does to an A4 sheet,
    `paperfold measure-lgb`); the gripper misses each waypoint by 0.1 mm (the Sawyer arm's stated repeatability)
    and 0.2 deg (an assumption). The draws, in order: the halves' friction scales, the ``L_gb`` scale, the
    position jitter, the angle jitter."""
    given = spread.model_dump() if isinstance(spread, PerturbationSpreadConfig) else dict(spread or {})
    sp = PerturbationSpreadConfig().model_dump() | given
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
    scale = np.clip(1.0 + sp["mu_rel"] * rng.standard_normal(2), 0.5, 1.5)
    return Perturbation(
        mu_s=(float(mu_s * scale[0]), float(mu_s * scale[1])),
        mu_k=(float(mu_k * scale[0]), float(mu_k * scale[1])),
        lgb_scale=float(np.clip(1.0 + sp["lgb_rel"] * rng.standard_normal(), 0.8, 1.2)),
        jitter_m=sp["jitter_m"] * rng.standard_normal((n_waypoints, 2)),
        jitter_rad=np.deg2rad(sp["jitter_deg"]) * rng.standard_normal(n_waypoints),
    )


def perturbed_poses(poses_m: np.ndarray, perturbation: Perturbation | None, index: int = 0) -> np.ndarray:
    """The poses ``(n, 3)`` [m, m, rad] a gripper reaches for ``poses_m``, row ``j`` commanded for nominal
    waypoint ``index + j``: the perturbation's ``jitter_m[k]`` and ``jitter_rad[k]`` added (its last row for ``k``
    beyond it), the height clamped to the table (``z = max(z, 0)``)."""
    cmd = np.array(poses_m, dtype=float).reshape(-1, 3)
    idx = int(index) + np.arange(len(cmd))
    p = perturbation or Perturbation.nominal()
    for jit, cols in ((p.jitter_m, slice(0, 2)), (p.jitter_rad, slice(2, 3))):
        if jit is not None and len(jit):
            j = np.asarray(jit, dtype=float)[np.minimum(idx, len(jit) - 1)]
            cmd[:, cols] += j.reshape(len(cmd), -1)
    cmd[:, 1] = np.maximum(cmd[:, 1], 0.0)
    return cmd


@dataclass
class ExecutionFrames:
    """Every accepted shape of one execution (``shapes_m``: ``(n_nodes, 2)`` arrays [m], node 0 the free edge,
    the last node the gripped one) and its figures (one half's: the left one)."""

    method: str
    length_m: float
    target_m: float
    shapes_m: list = field(default_factory=list)
    sliding_m: float = math.nan
    fold_length_m: float = math.nan
    completed_waypoints: int = 0
    waypoints: int = 0
    failure: str | None = None
