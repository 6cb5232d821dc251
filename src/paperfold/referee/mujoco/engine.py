"""Execute a trajectory on the MuJoCo shell sheet: the 3D referee (docs/referee3d.md).

The same protocol and figures as the planar simulated robot (:mod:`paperfold.referee.planar.execute`): the flat sheet
gripped at ``(0, 0)`` with ``alpha = 0``, a straight move to the first waypoint, then the waypoints; the fold
length after the ideal crease ``(x_e - d) / 2``, the far edge's sliding ``d`` along ``+x``, the spin error
``atan((fold_left - fold_right) / w)`` from the sheet's two side edges, the status words of the grid.

The jaw (a rigid mocap body holding the sheet's clamped columns through equality constraints) is moved
kinematically between waypoints at no more than ``speed_m_s`` and ``turn_rad_s`` (linear interpolation of ``x``,
``z`` and ``alpha``), then held for ``settle_s``: quasi-static where the sheet's own time scale
``sqrt(L_gb / g)`` (0.07 s for A4) is far shorter than the jaw's moves (docs/referee3d.md gives the check: half
the speed moves the A4 sliding by 0.06 mm).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from paperfold.defaults import JAW_DEPTH_M, MU_S
from paperfold.referee.core import (
    ExecutionFrames,
    Perturbation,
    check_jaw,
    check_reach,
    fold_length,
    no_fold_reason,
    perturbed_poses,
    spin_error,
)
from paperfold.referee.mujoco.model import (
    MeshSpec,
    SheetMesh,
    modulus_from_lgb,
    ribbon_mesh,
    ribbon_width,
    sheet_spec,
    square_mesh,
    strip_mesh,
)

__all__ = ["STRIP_WIDTH_M", "MujocoExecution", "MujocoSettings", "MujocoSheet", "execute_mujoco"]


#: the width of the ribbon that referees a rectangle [m]: one row of 2.5 mm triangles (the width cancels)
STRIP_WIDTH_M = ribbon_width(0.0025)


@dataclass(frozen=True)
class MujocoSettings:
    """The 3D referee's numerical settings (docs/referee3d.md says why each)."""

    edge_m: float = 0.0025        # the triangles' side
    mesh: str = "ribbon"          # "ribbon" (one row of triangles, model.ribbon_mesh), "strip" (model.strip_mesh) or
    #                               "square" (the diagonal fold's square, model.square_mesh)
    corner_jaw_m: float = 0.02    # the square's corner held by the jaw: its depth (robot.jaw.depth_m's 20 mm), 2x wide
    jaw_back_m: float = 0.01      # the ribbon's length held inside the jaw behind the clamp line
    across: int = 4               # the strip's triangle rows across its width
    clamped_columns: int = 5      # the strip's vertex columns held by the jaw: the clamp line and 4 behind it
    hinge_clamp: bool = False     # the strip's last clamped column at x = dx/2 (model.MeshSpec.hinge_clamp)
    timestep: float = 0.0025      # [s]: the A4 sliding moves 0.18 mm from 2.5 to 1.25 ms, 0.29 mm from 5 to 2.5 ms
    damping_s: float = 0.02       # Rayleigh (stiffness-proportional) damping of the shell [s]
    drag_per_s: float = 1.0       # mass-proportional damping of each vertex against the world [1/s]
    radius_m: float = 5e-4        # the sheet's collision radius (its mid-surface that far above the table)
    impratio: float = 100.0       # frictional-to-normal impedance ratio: keeps the stick regime's creep small
    speed_m_s: float = 0.02       # the jaw's largest speed
    turn_rad_s: float = 0.25      # the jaw's largest turn rate
    settle_s: float = 1.0         # held still after the last waypoint (and before the first move)
    selfcollide: bool = True      # the sheet's layers touch (MuJoCo's flex self-collision)
    selfcollide_mode: str = "auto"  # MuJoCo's flex selfcollide: auto (bvh or sap), narrow, bvh, sap
    mu_pp: float = 0.5            # friction between the sheet's layers where they touch: robot.mu_pp's default (config.py)
    contact_timeconst_s: float | None = None  # the table's and the layers' contacts' solref time constant [s]
    #                                           (None: 2 timesteps)

    def with_mu_pp(self, mu_pp: float | None) -> MujocoSettings:
        """These settings with the layers' friction on each other ``mu_pp`` (config ``robot.mu_pp``; ``None``: no
        self-contact)."""
        return replace(self, selfcollide=mu_pp is not None, mu_pp=0.0 if mu_pp is None else float(mu_pp))


class MujocoSheet:
    """The sheet of ``length_m`` x ``width_m`` of ``L_gb = lgb_m``, thickness and density, clamped in the jaw at
    the origin, on a table of friction ``mu`` (``mu_right`` for the half ``y > w/2``, the left one's by default).
    With ``settings.mesh == "ribbon"`` (the referee of a rectangle, whose width cancels) the width is the
    ribbon's, ``edge sqrt(3)/2``: ``width_m`` must be None or that. With ``"square"`` (the diagonal fold)
    ``length_m`` is the square's diagonal and ``width_m`` is ignored: the true square of side
    ``length_m / sqrt 2``, gripped at a corner (:func:`~paperfold.referee.mujoco.model.square_mesh`); its two side
    points are the square's side corners."""

    def __init__(self, length_m: float, width_m: float | None, lgb_m: float, mu: float = MU_S, mu_right: float | None = None,
                 thickness_m: float = 1e-4, density: float = 800.0, settings: MujocoSettings = MujocoSettings(),
                 jaw_fixed: bool = False, table: bool = True, jaw_pose=(0.0, 0.0, 0.0)):
        import mujoco

        self.mujoco = mujoco
        self.settings = settings
        if settings.mesh == "ribbon":
            self.mesh: SheetMesh = ribbon_mesh(length_m, settings.edge_m, settings.jaw_back_m)
            if width_m is not None and abs(width_m - self.mesh.width_m) > 0.02 * self.mesh.width_m:
                raise ValueError(f"the ribbon's width is {self.mesh.width_m!r} m (its triangles' height), "
                                 f"not {width_m!r}: pass None")
            width_m = self.mesh.width_m
        elif settings.mesh == "square":  # the diagonal fold: length_m is the square's diagonal
            self.mesh = square_mesh(length_m / math.sqrt(2.0), settings.edge_m, settings.corner_jaw_m)
            width_m = self.mesh.width_m
        elif settings.mesh == "strip":
            self.mesh = strip_mesh(length_m, width_m, MeshSpec(settings.edge_m, settings.across,
                                                               settings.clamped_columns, settings.hinge_clamp))
        else:
            raise ValueError(f"unknown mesh {settings.mesh!r} (ribbon, strip or square)")
        self.length_m, self.width_m, self.lgb_m = float(length_m), float(width_m), float(lgb_m)
        #: the sheet's modulus (from L_gb); MuJoCo gets it times the mesh's bending factor
        self.young = modulus_from_lgb(lgb_m, thickness_m, density)
        split = None if (mu_right is None or mu_right == mu) else 0.5 * self.width_m
        spec = sheet_spec(self.mesh, young=self.young * self.mesh.bending_factor, thickness_m=thickness_m,
                          density=density, mu_table=mu, jaw_pos=(jaw_pose[0], 0.0, jaw_pose[1]), jaw_angle=jaw_pose[2],
                          timestep=settings.timestep, damping_s=settings.damping_s, radius_m=settings.radius_m,
                          impratio=settings.impratio, jaw_fixed=jaw_fixed, table=table, friction_split_y=split,
                          mu_table_right=mu_right, selfcollide=settings.selfcollide, mu_pp=settings.mu_pp,
                          selfcollide_mode=settings.selfcollide_mode,
                          contact_timeconst_s=(2.0 * settings.timestep if settings.contact_timeconst_s is None
                                               else settings.contact_timeconst_s))
        self.model = spec.compile()
        clamped = np.flatnonzero(self.mesh.clamped)
        #: the clamped vertices (held to the jaw; static where the jaw is fixed)
        self.clamped = clamped
        self.jaw_fixed = bool(jaw_fixed)
        # mass-proportional damping: each vertex's slide joints get damping m * drag
        for j in range(self.model.njnt):
            b = self.model.jnt_bodyid[j]
            self.model.dof_damping[self.model.jnt_dofadr[j]] = self.model.body_mass[b] * settings.drag_per_s
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.pose = np.array(jaw_pose, dtype=float)
        self.time_steps = 0
        far = self.mesh.free_edge
        ys = self.mesh.vertices[:, 1]
        self.far = np.flatnonzero(far)
        if settings.mesh == "square":  # the square's side corners: its two side edges' ends at mid-diagonal
            self.far_left, self.far_right = int(np.argmin(ys)), int(np.argmax(ys))
        else:
            self.far_left = self.far[np.argmin(ys[self.far])]
            self.far_right = self.far[np.argmax(ys[self.far])]
        self.frames: list[np.ndarray] = []

    # -- state
    def vertices(self) -> np.ndarray:
        """Vertex positions ``(n, 3)`` [m], the mid-surface (the collision radius taken off ``z``)."""
        v = np.array(self.data.flexvert_xpos, dtype=float)
        v[:, 2] -= self.settings.radius_m
        return v

    def far_edge_x(self) -> tuple[float, float, float]:
        """The far edge's ``x`` [m]: its mean, the left side edge's corner, the right's."""
        v = self.vertices()
        return float(v[self.far, 0].mean()), float(v[self.far_left, 0]), float(v[self.far_right, 0])

    def step(self, seconds: float) -> None:
        """Hold the jaw still for ``seconds``."""
        n = max(1, int(round(seconds / self.settings.timestep)))
        for _ in range(n):
            self.set_jaw(self.pose)
            self.mujoco.mj_step(self.model, self.data)
        self.time_steps += n

    def set_jaw(self, pose, velocity=(0.0, 0.0, 0.0)) -> None:
        """Put the jaw (a mocap body) at ``pose`` ``(x, z, alpha)``; the clamped vertices follow through their
        equality constraints."""
        p = np.asarray(pose, dtype=float)
        self.pose = p.copy()
        if self.jaw_fixed:
            return
        x, z, a = p
        self.data.mocap_pos[0] = (x, 0.0, z + self.settings.radius_m)
        self.data.mocap_quat[0] = (math.cos(a / 2), 0.0, math.sin(a / 2), 0.0)

    def move_to(self, pose, keep_frames: bool = False) -> None:
        """Carry the jaw from its pose to ``pose`` ``(x, z, alpha)`` [m, m, rad] quasi-statically."""
        s = self.settings
        target = np.asarray(pose, dtype=float)
        d = target - self.pose
        duration = max(float(np.hypot(d[0], d[1])) / s.speed_m_s, abs(float(d[2])) / s.turn_rad_s, s.timestep)
        n = max(1, int(math.ceil(duration / s.timestep)))
        start = self.pose.copy()
        vel = d / (n * s.timestep)
        for k in range(1, n + 1):
            self.set_jaw(start + d * ((k - 1) / n), vel)
            self.mujoco.mj_step(self.model, self.data)
        self.set_jaw(target)
        self.time_steps += n
        if keep_frames:
            self.frames.append(self.vertices())

    @property
    def simulated_s(self) -> float:
        return float(self.data.time)

    def unstable(self) -> bool:
        return not bool(np.all(np.isfinite(self.data.qpos)))


@dataclass
class MujocoExecution:
    """The figures of one 3D execution (the planar engine's keys, :meth:`summary`)."""

    status: str
    fold_length_m: float
    sliding_m: float
    spin_error_deg: float
    cpu_seconds: float
    fold_left_m: float
    fold_right_m: float
    sliding_left_m: float
    sliding_right_m: float
    simulated_s: float
    waypoints: int
    c_m: float
    no_fold_reason: str | None = None
    failure: str | None = None
    mesh: dict = field(default_factory=dict)
    frames: list = field(default_factory=list, repr=False)
    #: the mesh's rest positions (for :meth:`side_frames`)
    mesh_vertices: np.ndarray | None = field(default=None, repr=False)

    def side_frames(self, method: str = ""):
        """The execution's side view as :class:`~paperfold.referee.core.ExecutionFrames` (what
        :func:`paperfold.figures.experiments.write_animation` draws): per kept frame the ``(x, z)`` of the sheet's
        left side edge (``y = 0``) from the free edge to the clamp line."""
        rest = self.mesh_vertices
        side = np.flatnonzero((np.abs(rest[:, 1]) < 1e-12) & (rest[:, 0] >= -1e-12))
        side = side[np.argsort(-rest[side, 0])]  # the free edge first, the clamp line last
        shapes = [np.asarray(f)[side][:, [0, 2]] for f in self.frames]
        return ExecutionFrames(method, float(rest[:, 0].max()), 0.5 * self.c_m, shapes, self.sliding_m,
                               self.fold_length_m, self.waypoints if self.failure is None else 0, self.waypoints,
                               self.failure)

    def summary(self) -> dict:
        return {"engine": "mujoco", "status": self.status, "no_fold_reason": self.no_fold_reason,
                "fold_length_m": self.fold_length_m, "fold_error_m": self.fold_length_m - 0.5 * self.c_m,
                "target_fold_length_m": 0.5 * self.c_m, "sliding_m": self.sliding_m,
                "spin_error_deg": self.spin_error_deg, "cpu_seconds": self.cpu_seconds,
                "fold_left_m": self.fold_left_m, "fold_right_m": self.fold_right_m,
                "sliding_left_m": self.sliding_left_m, "sliding_right_m": self.sliding_right_m,
                "simulated_seconds": self.simulated_s, "waypoints": self.waypoints, "failure": self.failure,
                "completed": self.status == "completed", "mesh": self.mesh}


def execute_mujoco(poses_m, c_m: float, length_m: float, width_m: float | None, lgb_m: float, mu_s: float = MU_S,
                   mu_right: float | None = None, jaw_depth_m: float = JAW_DEPTH_M,
                   settings: MujocoSettings = MujocoSettings(), keep_frames: bool = False,
                   thickness_m: float = 1e-4, density: float = 800.0,
                   perturbation: Perturbation | None = None) -> MujocoExecution:
    """Execute gripper states ``poses_m`` ``(n, 3)`` [m, m, rad] on the 3D sheet (module docstring).

    ``width_m`` is the simulated sheet's width (a strip's for the rectangles' referee). MuJoCo's contact has one
    friction coefficient: ``mu_s`` (``mu_right`` for the right half). Raises
    :class:`~paperfold.referee.core.InfeasibleTrajectory` where a waypoint puts the jaw below the table
    (:func:`~paperfold.referee.core.check_jaw`, its tolerance one triangle's column spacing).

    ``perturbation`` (a :class:`~paperfold.referee.core.Perturbation`, the grid's draw of a trial) is applied as
    the planar engine's :class:`~paperfold.referee.planar.execute.SheetRobot` applies it: the sheet's ``L_gb`` is
    ``lgb_m * lgb_scale`` (``lgb_m`` the plan's), the left and right halves' tables have its ``mu_s`` (MuJoCo's
    one coefficient; ``mu_s`` and ``mu_right`` must then be left at their defaults), and every waypoint is missed
    by its jitter (:func:`~paperfold.referee.core.perturbed_poses`). The fold's goal offset is the nominal
    trajectory's."""
    t0 = time.process_time()
    nominal = np.asarray(poses_m, dtype=float).reshape(-1, 3)
    poses = nominal
    if perturbation is not None:
        if mu_s != MU_S or mu_right is not None:
            raise ValueError("a perturbation brings the halves' frictions: leave mu_s and mu_right at their defaults")
        lgb_m = float(lgb_m) * float(perturbation.lgb_scale)
        mu_s, mu_right = float(perturbation.mu_s[0]), float(perturbation.mu_s[1])
        poses = perturbed_poses(nominal, perturbation)
    check_reach(poses, length_m)
    sheet = MujocoSheet(length_m, width_m, lgb_m, mu=mu_s, mu_right=mu_right, thickness_m=thickness_m,
                        density=density, settings=settings)
    # the planar engine's check, with one column spacing of tolerance, no looser than its 2 mm (one rod edge)
    tol = min(sheet.mesh.dx, 2e-3)
    check_jaw(poses, jaw_depth_m, tol)
    sheet.step(settings.settle_s)  # the sheet settles on the table under its weight
    if keep_frames:
        sheet.frames.append(sheet.vertices())
    x0, x0l, x0r = sheet.far_edge_x()
    failure = None
    for k, p in enumerate(poses):
        sheet.move_to(p, keep_frames)
        if sheet.unstable():
            failure = f"the MuJoCo simulation diverged at waypoint {k}"
            break
    if failure is None:
        sheet.step(settings.settle_s)
    status, reason = "completed", None
    if failure is not None or sheet.unstable():
        status = "error"
        fold = d = dl = dr = fl = fr = spin = float("nan")
    else:
        xm, xl, xr = sheet.far_edge_x()
        # sliding from the settled start: the free edge at length_m (+ the settling's micro-shift)
        d, dl, dr = xm - x0, xl - x0l, xr - x0r
        offset = c_m - nominal[-1, 0]  # the planner's goal offset (0 for the baselines)
        x_edge = float(sheet.pose[0]) + offset
        fl, fr = fold_length(x_edge, dl), fold_length(x_edge, dr)
        fold = 0.5 * (fl + fr)
        v = sheet.vertices()
        free = float(sheet.mesh.vertices[sheet.far, 0].mean())  # the free length from the clamp line
        reason = no_fold_reason(fold, free, free + d, float(sheet.pose[0]), tol,
                                lost=float(v[sheet.far, 2].max()) > 0.1 * lgb_m, excess=False)
        if reason is not None:
            status = "no_fold"
        # the two side points' distance across: the width, the square's side corners sqrt(2) sides apart
        across = sheet.width_m * (math.sqrt(2.0) if settings.mesh == "square" else 1.0)
        spin = spin_error(fl, fr, across)
        if status == "no_fold":
            fold = float("nan")
    m = sheet.mesh
    return MujocoExecution(status, fold, d, spin, time.process_time() - t0, fl, fr, dl, dr, sheet.simulated_s,
                           len(poses), float(c_m), reason, failure,
                           {"edge_m": settings.edge_m,
                            "across": (int(round(m.width_m / settings.edge_m)) if settings.mesh == "square"
                                       else settings.across), "columns": int(m.column.max()) + 1,
                            "vertices": len(m.vertices), "triangles": len(m.triangles), "width_m": sheet.width_m,
                            "mesh": settings.mesh},
                           sheet.frames, m.vertices)
