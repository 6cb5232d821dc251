"""The closed loop: model-predictive control with visual feedback (paper Sec. V-C, Algorithm 2).

The planned trajectory is split into ``N`` parts. The robot carries out the first; after each part the
camera's frame gives the sliding ``Δx`` of the paper's far edge since the first frame (taken before any
motion), the start of the next part is shifted into the moved paper's frame, ``x̄_c = (x - Δx) / L_gb``,
and the next part is replanned with the planner of :mod:`paperfold.planning` over the same tabulated
manifold (a window around its start and goal), ``α`` taken from the network along it and the angle error
``Δα = α - F_NN(x̄_c, z̄)`` blended out linearly, ``Δα [1, ..., 0]``.

Frames. Robot poses are in the table-fixed paper frame of :mod:`paperfold.online.interfaces` (origin at
the initial grip). The manifold's coordinates are relative to the paper's own origin ``o = q_0 - l x̂``,
which slides with the paper by ``Δx``: manifold ``x̄ = (x - Δx) / L_gb``. A replanned part starts where the
gripper is (``x̄_c``) and ends at the planned state of the nominal trajectory *in the paper's frame*, so it
is executed at ``x = L_gb x̄ + Δx``: the gripper does not jump, and the fold ends ``Δx`` further along the
table, where the slid paper needs it (without it, ``Δx`` of sliding is ``Δx`` of crease error).

The controller talks to a :class:`~paperfold.online.interfaces.Robot` and a
:class:`~paperfold.online.interfaces.Camera` only; the network and its tabulation are loaded once, before
the loop (:class:`OnlineManifold`), and never inside it.

What happens when a step cannot go as planned (each is in the step's log, never an exception):

- the shifted start lies outside ``W`` or in the penalty region ``L_s``: the nearest valid cell centre is
  used if it is within ``max_start_shift_m`` (status ``start_moved``), else the run stops (``stopped``,
  the robot stays where it is);
- no path within the window: the whole workspace is tried; if there is still none, the run stops;
- perception refuses a frame mid-run: the last good ``Δx`` is used (status ``perception_failed``); if the
  first (reference) frame is refused, nothing moves and the run stops;
- the robot cannot carry out a part (:class:`~paperfold.online.interfaces.RobotError`): the run stops there.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from paperfold.config import OnlineMPCConfig, PlanningConfig, validate_section
from paperfold.defaults import PENALTY_LS_BAR
from paperfold.manifold.workspace import Workspace
from paperfold.nfm.model import NFM, OUTPUTS
from paperfold.online.camera_model import CameraModel
from paperfold.online.interfaces import Camera, Robot, RobotError
from paperfold.online.perception import Measurement, PerceptionError, PerceptionSettings, measure
from paperfold.planning.planner import plan
from paperfold.planning.scenarios import load_manifold_grid
from paperfold.planning.search import PlanningError
from paperfold.planning.tabulation import Grid, ManifoldFunction, discretise
from paperfold.trajectory import read_trajectory

__all__ = ["MPCSettings", "OnlineManifold", "StepLog", "MPCResult", "ClosedLoop", "nominal_poses", "split_indices",
           "blend_weights", "network_alpha"]

#: config.yaml's ``online.mpc`` and ``planning`` defaults (:class:`MPCSettings`')
_MPC, _PLANNING = OnlineMPCConfig(), PlanningConfig()


@dataclass(frozen=True)
class MPCSettings:
    """config.yaml ``online.mpc`` (and the planner's cell size and search from ``planning``), with their defaults."""

    n_parts: int = _MPC.n_parts
    max_start_shift_m: float = _MPC.max_start_shift_m
    window_margin_m: float = _MPC.window_margin_m
    delta_m: float = _PLANNING.delta_m
    search: str = _PLANNING.search
    closed_loop: bool = True  # False: the same parts, frames and log, but no replanning (the open loop)

    def __post_init__(self) -> None:
        if int(self.n_parts) < 1:
            raise ValueError(f"n_parts must be >= 1, got {self.n_parts}")
        if not (self.max_start_shift_m >= 0 and self.window_margin_m > 0 and self.delta_m > 0):
            raise ValueError(f"need max_start_shift_m >= 0, window_margin_m > 0, delta_m > 0; got {self}")

    @classmethod
    def from_config(cls, config: dict, closed_loop: bool = True) -> MPCSettings:
        """From a config's ``online.mpc`` and ``planning`` sections (:class:`paperfold.config.OnlineMPCConfig`,
        :class:`paperfold.config.PlanningConfig`, with their defaults)."""
        mpc = validate_section(OnlineMPCConfig, dict((config.get("online") or {}).get("mpc") or {}), "online.mpc")
        planning = validate_section(PlanningConfig, dict(config.get("planning") or {}), "planning")
        return cls(int(mpc.n_parts), float(mpc.max_start_shift_m), float(mpc.window_margin_m),
                   float(planning.delta_m), str(planning.search), closed_loop)


@dataclass(frozen=True)
class OnlineManifold:
    """What replanning needs, loaded once: the tabulated manifold, the network, ``W`` and the paper.

    ``table`` is read per cell by the planner (a :class:`~paperfold.planning.tabulation.GridManifold`), a
    manifold function ``f(x̄, z̄) -> {"lambda", "alpha", "ls_bar"}``; ``network`` gives ``α`` along a
    replanned part (the paper's ``F_NN``): any function ``f(x̄, z̄) -> {"alpha", ...}`` (the table itself
    will do where no network is at hand).
    """

    table: ManifoldFunction
    network: ManifoldFunction
    workspace: Workspace
    lgb: float
    penalty_ls_bar: float = PENALTY_LS_BAR
    _cells: dict = field(default_factory=dict, repr=False, compare=False)  # cells(): one grid per (cell size, margin)

    @classmethod
    def from_model(cls, model, table, lgb: float, penalty_ls_bar: float = PENALTY_LS_BAR) -> OnlineManifold:
        """From a loaded :class:`~paperfold.nfm.model.NFM` and its tabulation."""
        return cls(table, network_alpha(model), model.workspace_outline(), float(lgb), float(penalty_ls_bar))

    @classmethod
    def load(cls, model_path, lgb: float, penalty_ls_bar: float = PENALTY_LS_BAR, grid_path=None,
             spacing: float = 0.01) -> OnlineManifold:
        """Load the network and its tabulation (``grid_path`` if it was made from this model, else made now)."""
        model = NFM.load(model_path)
        table, _ = load_manifold_grid(model, model_path, grid_path, spacing)
        return cls.from_model(model, table, lgb, penalty_ls_bar)

    def cells(self, delta_bar: float, margin_bar: float) -> Grid:
        """The planner's cells of size ``delta_bar`` over ``W``'s bounds widened by ``margin_bar`` (and four
        cells), discretised once per cell size and margin and kept: every replan window inside it is a block of it
        (:meth:`~paperfold.planning.tabulation.Grid.sub`), the same cells, values and costs that discretising
        the window would give, without evaluating the table again."""
        key = (float(delta_bar), float(margin_bar))
        g = self._cells.get(key)
        if g is None:
            x0, x1, z0, z1 = self.workspace.bounds
            pad = key[1] + 4.0 * key[0]
            g = discretise(self.table, self.workspace, key[0], penalty_ls_bar=self.penalty_ls_bar,
                           window=(x0 - pad, x1 + pad, max(z0 - pad, 0.0), z1 + pad))
            self._cells[key] = g
        return g

    def is_valid(self, x_bar: np.ndarray, z_bar: np.ndarray) -> np.ndarray:
        """In ``W``, the manifold defined and outside ``L_s``."""
        x, z = np.broadcast_arrays(np.asarray(x_bar, float), np.asarray(z_bar, float))
        out = self.table(x, z)
        with np.errstate(invalid="ignore"):
            return (np.asarray(self.workspace.contains(x, z), bool) & np.isfinite(out["lambda"])
                    & np.isfinite(out["alpha"]) & (out["ls_bar"] >= self.penalty_ls_bar))


@dataclass
class StepLog:
    """One feedback step: the frame after part ``step - 1`` and the part ``step`` planned from it.

    Lengths in metres, angles in radians, times in seconds; ``*_bar`` in units of ``L_gb``. ``status``:
    ``reference`` (the first frame), ``ok``, ``start_moved``, ``open_loop``, ``perception_failed``,
    ``stopped``, ``final`` (the frame after the last part).
    """

    step: int
    status: str
    dx_measured_m: float | None = None
    confidence: float | None = None
    timestamp: float | None = None
    grip_m: tuple[float, float, float] | None = None
    start_bar: tuple[float, float] | None = None
    start_used_bar: tuple[float, float] | None = None
    start_shift_m: float = 0.0
    goal_bar: tuple[float, float] | None = None
    replan_seconds: float | None = None
    path_length_m: float | None = None
    n_points: int | None = None
    delta_alpha_rad: float | None = None
    message: str = ""


@dataclass
class MPCResult:
    """A run: ``status`` ``completed`` or ``stopped`` (``message`` says why), the log and what was sent."""

    status: str
    message: str
    steps: list[StepLog]
    parts: list[np.ndarray] = field(default_factory=list)  # poses (n, 3) sent to the robot, per part
    reference: Measurement | None = None
    final: Measurement | None = None
    measurements: list[Measurement | None] = field(default_factory=list)  # per frame, in capture order

    @property
    def poses(self) -> np.ndarray:
        return np.vstack(self.parts) if self.parts else np.zeros((0, 3))

    def to_dict(self) -> dict:
        return {"status": self.status, "message": self.message, "steps": [asdict(s) for s in self.steps],
                "sliding_measured_m": None if self.final is None else self.final.dx_m,
                "replan_seconds": [s.replan_seconds for s in self.steps if s.replan_seconds is not None]}


def network_alpha(model):
    """``f(x̄, z̄) -> {"alpha"}`` straight from an :class:`~paperfold.nfm.model.NFM`'s network: the same numbers
    as ``model.predict(...)["alpha"]`` without the other outputs and the workspace test, for the loop
    (evaluated on one thread; torch's thread setting is restored after each call)."""
    import torch

    net = model.net.eval()
    k = OUTPUTS.index("alpha")
    x_mean, x_std = np.asarray(model.x_mean, float), np.asarray(model.x_std, float)
    y_mean, y_std = float(np.ravel(model.y_mean)[k]), float(np.ravel(model.y_std)[k])

    def f(x_bar, z_bar) -> dict[str, np.ndarray]:
        x, z = np.broadcast_arrays(np.asarray(x_bar, float), np.asarray(z_bar, float))
        X = (np.column_stack([x.ravel(), z.ravel()]) - x_mean) / x_std
        # one thread for the call: a replan's few dozen points gain nothing from torch's intra-op threads, and
        # on a busy machine waiting for them made a replan inside `paperfold fold` cost 10-50 ms instead of
        # about 4 (the bench ran with OMP_NUM_THREADS=1 and never saw it); the numbers are the same
        threads = torch.get_num_threads()
        if threads > 1:
            torch.set_num_threads(1)
        try:
            with torch.inference_mode():
                a = net(torch.as_tensor(X, dtype=torch.float32)).double().numpy()[:, k]
        finally:
            if threads > 1:
                torch.set_num_threads(threads)
        return {"alpha": (a * y_std + y_mean).reshape(x.shape)}

    return f


def nominal_poses(trajectory) -> tuple[np.ndarray, float]:
    """``(poses (n, 3) of (x [m], z [m], alpha [rad]), L_gb [m])`` of a trajectory file (or its table).

    ``trajectory``: a path to the CSV of :mod:`paperfold.trajectory` or the ``(DataFrame, sidecar)`` that
    :func:`~paperfold.trajectory.read_trajectory` returns.
    """
    df, side = read_trajectory(trajectory) if isinstance(trajectory, str | Path) else trajectory
    poses = df[["x", "z", "alpha"]].to_numpy(float)
    lgb = (side.get("scenario") or {}).get("lgb_m")
    if lgb is None:
        k = np.flatnonzero(np.abs(df["x_bar"].to_numpy(float)) > 1e-9)
        if not len(k):
            raise ValueError("the trajectory names no L_gb (sidecar scenario.lgb_m) and has no x_bar to infer it")
        lgb = float(np.median(df["x"].to_numpy(float)[k] / df["x_bar"].to_numpy(float)[k]))
    return poses, float(lgb)


def split_indices(n: int, n_parts: int) -> np.ndarray:
    """Indices ``b_0 = 0 < ... < b_N = n - 1`` of the part boundaries (part ``i`` is ``b_i .. b_{i+1}``)."""
    n_parts = max(1, min(int(n_parts), n - 1))
    return np.round(np.linspace(0, n - 1, n_parts + 1)).astype(int)


def blend_weights(n: int) -> np.ndarray:
    """The paper's ``[1, (L-1)/L, ..., 1/L, 0]`` over a part of ``n`` points: 1 at its first, 0 at its last."""
    return np.linspace(1.0, 0.0, n) if n > 1 else np.zeros(n)


def _length(xz: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(xz, axis=0), axis=1)))


class ClosedLoop:
    """Algorithm 2 against a :class:`Robot` and a :class:`Camera` (see the module docstring).

    Parameters
    ----------
    manifold : OnlineManifold
        Loaded once; every replan reads it.
    settings : MPCSettings
    perception : PerceptionSettings
        Including whether the far end is an ``edge`` (rectangle) or a ``tip`` (diagonal fold).
    """

    def __init__(self, manifold: OnlineManifold, settings: MPCSettings = MPCSettings(),
                 perception: PerceptionSettings = PerceptionSettings()):
        self.manifold = manifold
        self.settings = settings
        self.perception = perception
        # before the loop, once: the cells every replan window is cut from, and one network call (the first
        # call of a torch network pays for its set-up; the loop's first replan should not)
        self._cells = manifold.cells(settings.delta_m / manifold.lgb, settings.window_margin_m / manifold.lgb)
        x0, x1, z0, z1 = manifold.workspace.bounds
        manifold.network(np.array([0.5 * (x0 + x1)]), np.array([0.5 * (z0 + z1)]))

    def _window(self, window: tuple[float, float, float, float] | None) -> Grid:
        """The cells of a replan window (``None``: the whole workspace), cut from the grid made before the
        loop; discretised now only where that grid does not cover the window (a start slid far outside)."""
        mf = self.manifold
        win = mf.workspace.bounds if window is None else window
        g = self._cells.sub(win)
        if g is None:
            g = discretise(mf.table, mf.workspace, self._cells.delta, penalty_ls_bar=mf.penalty_ls_bar, window=win)
        return g

    # ---------------------------------------------------------------------------------------- replanning
    def replan(self, start_bar, goal_bar, n_points: int, alpha_now: float) -> tuple[np.ndarray | None, dict]:
        """One part from the (shifted) start to the goal, nondimensional: ``((n, 3) x̄, z̄, α_c, info)``.

        ``info`` has ``status`` (``ok``, ``start_moved``, ``stopped``), ``start_used_bar``,
        ``start_shift_m``, ``delta_alpha_rad``, ``message``. ``None`` instead of the part when stopped.
        """
        mf, st = self.manifold, self.settings
        lgb = mf.lgb
        d_bar = st.delta_m / lgb
        start = np.asarray(start_bar, float)
        goal = np.asarray(goal_bar, float)
        m = st.window_margin_m / lgb
        window = (min(start[0], goal[0]) - m, max(start[0], goal[0]) + m,
                  max(min(start[1], goal[1]) - m, 0.0), max(start[1], goal[1]) + m)
        info = {"status": "ok", "start_used_bar": (float(start[0]), float(start[1])), "start_shift_m": 0.0,
                "delta_alpha_rad": None, "message": ""}
        grid = self._window(window)
        if not bool(mf.is_valid(start[0], start[1])):
            cell = grid.nearest_valid_cell(start[0], start[1])
            shift = np.inf if cell is None else float(np.hypot(*(grid.centre(cell) - start))) * lgb
            if shift > st.max_start_shift_m:
                near = ("no valid cell in the window" if cell is None
                        else f"the nearest valid start is {1e3 * shift:.1f} mm away")
                info.update(status="stopped", start_shift_m=shift,
                            message=f"the shifted start ({start[0]:.4f}, {start[1]:.4f}) lies outside W or in L_s "
                                    f"and {near} (at most {1e3 * st.max_start_shift_m:g} mm allowed)")
                return None, info
            start = grid.centre(cell)
            info.update(status="start_moved", start_used_bar=(float(start[0]), float(start[1])), start_shift_m=shift,
                        message=f"the shifted start lies outside W or in L_s: moved {1e3 * shift:.2f} mm to the "
                                "nearest valid cell centre")
        res = None
        for win in (window, None):  # the window first, the whole workspace if no path lies within it
            try:
                res = plan(mf.table, mf.workspace, start, goal, delta_bar=d_bar, penalty_ls_bar=mf.penalty_ls_bar,
                           n_points=max(int(n_points), 2), window=win, search=st.search,
                           grid=grid if win is not None else self._window(None))
                break
            except PlanningError as e:
                err = str(e)
        if res is None:
            info.update(status="stopped", message=f"no replan: {err}")
            return None, info
        xz = np.column_stack([res.x_bar, res.z_bar])
        # the cell path runs between cell centres: carry its ends to the exact start and goal, blended in
        # linearly along the part (a displacement of at most a cell), where that keeps every point valid
        w = blend_weights(len(xz))[:, None]
        pinned = xz + w * (start - xz[0]) + (1.0 - w) * (goal - xz[-1])
        if np.all(mf.is_valid(pinned[:, 0], pinned[:, 1])):
            xz = pinned
        # one network call: the part's points and the shifted start
        a = np.asarray(mf.network(np.append(xz[:, 0], start[0]), np.append(xz[:, 1], start[1]))["alpha"], float)
        alpha, alpha_c = a[:-1], float(a[-1])
        d_alpha = float(alpha_now) - alpha_c
        info["delta_alpha_rad"] = d_alpha
        return np.column_stack([xz, alpha + d_alpha * blend_weights(len(xz))]), info

    # ---------------------------------------------------------------------------------------- the loop
    def run(self, poses: np.ndarray, robot: Robot, camera: Camera) -> MPCResult:
        """Fold along ``poses`` (the nominal trajectory, ``(n, 3)`` of ``x, z [m], alpha [rad]``).

        Returns the log; never raises for what the world does (see the module docstring).
        """
        poses = np.asarray(poses, float)
        if poses.ndim != 2 or poses.shape[1] != 3 or len(poses) < 2 or not np.all(np.isfinite(poses)):
            raise ValueError(f"poses must be a finite (n >= 2, 3) array of (x, z, alpha), got shape {poses.shape}")
        lgb = self.manifold.lgb
        cam = CameraModel.of(camera)
        bounds = split_indices(len(poses), self.settings.n_parts)
        steps: list[StepLog] = []
        parts: list[np.ndarray] = []

        seen: list[Measurement | None] = []

        def look(step: int) -> tuple[Measurement | None, str]:
            frame = camera.capture()
            try:
                m = measure(frame, cam, self.perception, reference=ref)
            except PerceptionError as e:
                seen.append(None)
                return None, str(e)
            seen.append(m)
            return m, ""

        def move(i: int, part: np.ndarray) -> str:
            try:
                robot.execute(part)
            except RobotError as e:
                return f"step {i}: the robot could not execute part {i}: {e}"
            parts.append(part)
            return ""

        def execute_part(i: int, log: StepLog, part: np.ndarray) -> str:
            """Log part ``i`` and move along it; the failure (also written into ``log``), or ''."""
            log.n_points, log.path_length_m = len(part), _length(part[:, :2])
            steps.append(log)
            failed = move(i, part)
            if failed:
                log.status, log.message = "stopped", f"{log.message}; {failed}" if log.message else failed
            return failed

        ref = None
        ref, err = look(0)
        if ref is None:
            steps.append(StepLog(0, "stopped", message=f"the first frame is not readable: {err}"))
            return MPCResult("stopped", steps[-1].message, steps, measurements=seen)
        steps.append(StepLog(0, "reference", 0.0, ref.confidence, ref.timestamp, tuple(map(float, robot.pose())),
                             message=f"far edge at x = {ref.far_edge_x_m:.4f} m"))
        failed = move(0, poses[bounds[0]:bounds[1] + 1])
        if failed:
            steps[-1].message += f"; {failed}"
            return MPCResult("stopped", failed, steps, parts, ref, measurements=seen)
        dx = 0.0
        for i in range(1, len(bounds) - 1):
            meas, err = look(i)
            grip = tuple(map(float, robot.pose()))
            log = StepLog(i, "ok", grip_m=grip)
            if meas is None:
                log.status, log.message = "perception_failed", f"{err}; the last good dx ({1e3 * dx:.2f} mm) is used"
            else:
                dx = meas.dx_m
                log.confidence, log.timestamp = meas.confidence, meas.timestamp
            log.dx_measured_m = dx
            nominal = poses[bounds[i]:bounds[i + 1] + 1]
            if not self.settings.closed_loop:
                log.status = "open_loop" if meas is not None else log.status
                failed = execute_part(i, log, nominal)
                if failed:
                    return MPCResult("stopped", failed, steps, parts, ref, measurements=seen)
                continue
            t0 = time.perf_counter()
            start = ((grip[0] - dx) / lgb, grip[1] / lgb)
            goal = (nominal[-1, 0] / lgb, nominal[-1, 1] / lgb)
            part, info = self.replan(start, goal, len(nominal), grip[2])
            log.start_bar, log.goal_bar = start, goal
            log.start_used_bar, log.start_shift_m = info["start_used_bar"], info["start_shift_m"]
            log.delta_alpha_rad = info["delta_alpha_rad"]
            if info["message"]:
                log.message = f"{log.message}; {info['message']}" if log.message else info["message"]
            if part is None:
                log.status = "stopped"
                log.replan_seconds = time.perf_counter() - t0
                steps.append(log)
                return MPCResult("stopped", f"step {i}: {info['message']}", steps, parts, ref, measurements=seen)
            world = np.column_stack([part[:, 0] * lgb + dx, part[:, 1] * lgb, part[:, 2]])
            log.replan_seconds = time.perf_counter() - t0
            if info["status"] == "start_moved" and log.status == "ok":
                log.status = "start_moved"
            failed = execute_part(i, log, world)
            if failed:
                return MPCResult("stopped", failed, steps, parts, ref, measurements=seen)
        final, err = look(len(bounds) - 1)
        steps.append(StepLog(len(bounds) - 1, "final" if final is not None else "perception_failed",
                             None if final is None else final.dx_m, None if final is None else final.confidence,
                             None if final is None else final.timestamp, tuple(map(float, robot.pose())),
                             message=err))
        return MPCResult("completed", f"{len(parts)} parts executed", steps, parts, ref, final, seen)
