"""One folding trial with the camera in the loop: the simulated robot, the simulated camera and the MPC.

:func:`fold_trial` is what ``paperfold fold`` runs and what the experiment grid's closed-loop method calls
for each trial (one call per trial; the network and its tabulation are loaded by the caller once and passed
in as an :class:`~paperfold.online.mpc.OnlineManifold`). The same function runs the open loop
(``closed_loop=False``): the same parts, frames and log, no replanning.

The protocol is that of :func:`paperfold.referee.planar.execute.execute` (docs/design.md section 7): the flat sheet
gripped at ``(0, 0)``, a straight approach to the first waypoint (the simulated sheet's own load stepping),
then the trajectory, here in ``online.mpc.n_parts`` parts with a camera frame before the first and after
each. The figures are those of :meth:`paperfold.referee.planar.execute.Execution.summary`, from the same
:class:`~paperfold.referee.planar.execute.SheetRobot` (:meth:`~paperfold.referee.planar.execute.SheetRobot.result`):
sliding and fold length per half, spin error, snap events (a sheet whose halves are identical and simulated once counts
them once), the largest gripper force over the sheet's weight. Where the run stops early (the robot could not
follow, or the MPC found no replan) the edge is put down at ``C`` for both halves, from wherever the sheet was
left; where it never started (perception refused the first frame, e.g. a strip too narrow for the camera's
edge fit), the fold figures are NaN: no fold was made.

``cpu_seconds`` is the process time of the trial itself: simulation, rendering, perception and replanning
(not the loading of the network, which a grid job does once for all its trials).

A :class:`~paperfold.referee.core.Perturbation` applies as in ``execute``: the friction of each half,
the sheet's true ``L_gb = lgb_scale * L_gb(plan)``, and the gripper's jitter: waypoint ``k`` of the nominal
trajectory is missed by ``jitter_m[k]``, ``jitter_rad[k]``. A part of the closed loop has as many points as
the nominal part it replaces (Algorithm 2), so its point ``j`` of part ``i`` takes the jitter of nominal
waypoint ``b_i + j`` (:class:`~paperfold.online.simulated.SimulatedRobot`'s ``part_starts``); the point shared
by two parts takes the same jitter in both. The robot reports the pose it was *commanded* (its controller's
view; the jitter is an error it does not observe), so the MPC sees the jitter only through the sliding it
causes, as a real arm's repeatability error.

Frames (``frames_dir``, ``animation``): each camera image with the paper's Fig. 7 overlay
(:func:`annotate_frame`); written only after the trial, atomically (:func:`write_frames`, :func:`write_gif`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from PIL import Image

from paperfold.config import PlanningConfig, validate_section
from paperfold.defaults import MU_S, PENALTY_LS_BAR
from paperfold.online.camera import RenderSettings, SimulatedCamera
from paperfold.online.camera_model import CameraModel
from paperfold.online.interfaces import Frame
from paperfold.online.mpc import ClosedLoop, MPCSettings, OnlineManifold, split_indices
from paperfold.online.perception import PerceptionSettings, draw_measurement
from paperfold.online.simulated import SimulatedRobot
from paperfold.provenance import atomic_path
from paperfold.referee.core import Perturbation
from paperfold.rod.sheet import sheet_profile

__all__ = ["fold_trial", "annotate_frame", "write_frames", "write_gif", "check_output_path", "TRIAL_FIELDS"]

#: the figures every trial returns (the names of ``Execution.summary()`` where they overlap)
TRIAL_FIELDS = ("fold_length_m", "fold_error_m", "target_fold_length_m", "sliding_m", "spin_error_deg", "snap_events",
                "max_gripper_force_over_weight", "completed", "failure", "cpu_seconds", "status", "message", "steps",
                "fold_left_m", "fold_right_m", "sliding_left_m", "sliding_right_m", "completed_waypoints",
                "waypoints")


def check_output_path(path, what: str, directory: bool = False) -> Path:
    """``path`` as a :class:`Path` if it can be written: its parent folder exists and it is not a folder (a
    file, for ``directory``); else ``ValueError`` with what is wrong (nothing is created)."""
    p = Path(path)
    parent = p.resolve().parent
    if not parent.is_dir():
        raise ValueError(f"{what} {p}: its folder {parent} does not exist (create it first)")
    if directory and p.exists() and not p.is_dir():
        raise ValueError(f"{what} {p}: exists and is not a folder")
    if not directory and p.is_dir():
        raise ValueError(f"{what} {p}: is a folder, not a file name")
    return p


class _LoggedCamera:
    """The camera, plus each frame and the simulator's truth at each capture (for the log and the frames)."""

    def __init__(self, cam, robot, keep_frames: bool):
        self.cam, self.robot, self.keep = cam, robot, keep_frames
        self.intrinsics, self.height_m, self.position_m = cam.intrinsics, cam.height_m, cam.position_m
        self.model = cam.model  # the whole geometry: a tilted camera's rotation included
        self.truth: list[float] = []
        self.frames: list[Frame] = []

    def capture(self) -> Frame:
        self.truth.append(float(np.mean(self.robot.true_sliding_m())))
        f = self.cam.capture()
        if self.keep:
            self.frames.append(f)
        return f


def annotate_frame(image: np.ndarray, measurement, camera_model, c_m: float, dx_m: float, caption: str = ""
                   ) -> np.ndarray:
    """The paper's Fig. 7 overlay on one camera image (BGR, a copy).

    - solid green: the *desired end-effector line* ``x = C + dx``, where the gripped edge has to be put down
      for a fold of ``C / 2`` on the paper as this frame shows it (``dx`` its measured sliding; ``x = C``,
      the paper's crease target line, in the first frame and whenever nothing slid). The closed loop aims
      there (it ends each replanned part ``dx`` further along); the open loop keeps aiming at ``C``;
    - dashed blue: the crease line ``x = C / 2`` on the table, the crease of the unslid sheet;
    - red: the far edge and its corners as perception found them (nothing where it refused the frame), and
      the measured ``dx``; ``caption`` below it.

    Both lines are table lines projected through the camera model (distortion included).
    """
    import cv2

    out = draw_measurement(image, measurement, camera_model, desired_x_m=c_m + dx_m, crease_x_m=0.5 * c_m)
    if caption:
        cv2.putText(out, caption, (10, 44), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 255), 1, cv2.LINE_AA)
    return out


def write_frames(images: list[np.ndarray], folder) -> list[str]:
    """PNG files ``frame_00.png, ...`` in ``folder`` (made if missing; its parent must exist). Atomic: all
    are written to a temporary folder beside it first, then each is renamed into place."""
    import cv2

    folder = check_output_path(folder, "frames folder", directory=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.resolve().parent))
    try:
        names = []
        for k, img in enumerate(images):
            ok, buf = cv2.imencode(".png", img)
            if not ok:
                raise RuntimeError(f"PNG encoding of frame {k} failed")
            name = f"frame_{k:02d}.png"
            (tmp / name).write_bytes(buf.tobytes())
            names.append(name)
        folder.mkdir(exist_ok=True)
        for name in names:
            os.replace(tmp / name, folder / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [str(folder / n) for n in names]


def write_gif(images: list[np.ndarray], path, frame_seconds: float = 0.8) -> str:
    """An animated GIF of BGR ``images`` (Pillow), looping; atomic (a temporary file renamed onto ``path``)."""
    path = check_output_path(path, "animation")
    if not images:
        raise ValueError("no frames to animate")
    pics = [Image.fromarray(np.ascontiguousarray(img[:, :, ::-1])) for img in images]
    with atomic_path(path) as tmp:
        pics[0].save(tmp, format="GIF", save_all=True, append_images=pics[1:],
                     duration=int(round(1000 * frame_seconds)), loop=0, disposal=1)
    return str(path)


def _manifold(model, meta: dict, config: dict):
    sc = meta["scenario"]
    lgb = float(sc["lgb_m"])
    penalty = float(sc.get("penalty_ls_bar", PENALTY_LS_BAR))
    if isinstance(model, OnlineManifold):
        if abs(model.lgb - lgb) > 1e-12 * lgb or abs(model.penalty_ls_bar - penalty) > 1e-12:
            raise ValueError(f"the manifold passed is for L_gb = {model.lgb} m, penalty {model.penalty_ls_bar}; the "
                             f"trajectory was planned for L_gb = {lgb} m, penalty {penalty}")
        return model
    path = Path(model)
    if not path.is_file():
        raise ValueError(f"{path}: no trained network")
    spacing = float(validate_section(PlanningConfig, dict(config.get("planning") or {}), "planning").grid_spacing_bar)
    return OnlineManifold.load(path, lgb, penalty, path.with_name("manifold_grid.npz"), spacing)


def fold_trial(poses: np.ndarray, meta: dict, paper_entry: dict, model, *, closed_loop: bool = True,
               perturbation=None, config: dict | None = None, seed: int = 0, frames_dir=None, animation=None,
               profile: str | None = None, resolution: dict | None = None, simulator: dict | None = None,
               keep_frames: bool = False, controller=None) -> dict:
    """One trial: ``poses`` folded on the simulated robot with the simulated camera, open or closed loop.

    Parameters
    ----------
    poses : (n, 3) array
        The nominal trajectory ``(x [m], z [m], alpha [rad])``, e.g. from
        :func:`paperfold.referee.planar.execute.load_trajectory`.
    meta : dict
        Its sidecar: ``scenario`` with ``C_m``, ``lgb_m`` (the planner's), ``penalty_ls_bar``, ``paper``.
    paper_entry : dict
        The sheet: ``length`` and ``width`` [m] (a config ``papers`` entry; a narrow strip: its own width).
    model : path or OnlineManifold
        The trained network (its tabulation ``manifold_grid.npz`` beside it is used when it was made from
        it), or the manifold already loaded for this ``L_gb`` (a grid job's trials share one).
    closed_loop : bool
        Replan after each part (Algorithm 2); ``False``: the same parts and frames, no replanning.
    perturbation : Perturbation, optional
        The trial's draw (:func:`paperfold.referee.planar.execute.draw_perturbation`); ``None``: nominal, the config's
        ``experiments`` ``mu_s``/``mu_k`` (default :data:`paperfold.defaults.MU_S`) on both halves and the
        planner's ``L_gb``.
    config : dict, optional
        The config (``online``, ``planning``, ``experiments`` sections are read; defaults without).
    seed : int
        The camera's sensor noise.
    frames_dir, animation : path, optional
        Write the annotated frames as PNGs into this folder / as a GIF (see the module docstring).
    profile : str, optional
        ``uniform`` or ``diagonal``; default from the paper's name
        (:func:`paperfold.rod.sheet.sheet_profile`).
    resolution, simulator : dict, optional
        :class:`~paperfold.rod.sheet.SheetSpec` and
        :class:`~paperfold.rod.sheet_simulator.SheetSimulator` settings, as for ``execute``.
    keep_frames : bool
        Also return the annotated images (``"images"``, BGR arrays; not JSON).
    controller : callable, optional
        ``controller(settings, perception)`` -> the loop to run (its ``run(poses, robot, camera)``), e.g. the sheet
        objective's :class:`~paperfold.online.sheet_loop.SheetClosedLoop`; ``model`` is then not read.
        ``None``: Algorithm 2 on the network (:class:`~paperfold.online.mpc.ClosedLoop`).

    Returns
    -------
    dict
        :data:`TRIAL_FIELDS` (``steps``: per feedback step ``step``, ``status``, ``dx_measured_m``,
        ``dx_true_m``, ``replan_seconds``, ``delta_alpha_rad``, ``confidence``, ``message``), plus
        ``closed_loop``, ``seed``, ``lgb_true_m``, ``perturbation``, ``sliding_measured_m``, ``frames`` and
        ``animation`` (paths written).
    """
    config = dict(config or {})
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3 or len(poses) < 2 or not np.all(np.isfinite(poses)):
        raise ValueError(f"poses must be a finite (n >= 2, 3) array of (x, z, alpha), got shape {poses.shape}")
    frames_dir = None if frames_dir is None else check_output_path(frames_dir, "frames folder", directory=True)
    animation = None if animation is None else check_output_path(animation, "animation")
    sc = meta["scenario"]
    c_m = float(sc["C_m"])
    length, width = float(paper_entry["length"]), float(paper_entry["width"])
    if profile is None:
        profile = sheet_profile(str(sc.get("paper", "")))
    manifold = _manifold(model, meta, config) if controller is None else None
    online = config.get("online") or {}
    settings = MPCSettings.from_config(config, closed_loop=closed_loop)
    perception = PerceptionSettings.from_config(online, "tip" if profile == "diagonal" else "edge")
    if perturbation is None:
        ex = config.get("experiments") or {}
        mu_s = float(ex.get("mu_s", MU_S))
        mu_k = float(ex.get("mu_k", mu_s))
        perturbation = Perturbation.nominal(mu_s, mu_k)
    pert = perturbation
    t0 = time.process_time()
    bounds = split_indices(len(poses), settings.n_parts)
    robot = SimulatedRobot(length, width, float(sc["lgb_m"]), profile, perturbation=pert, resolution=resolution,
                           simulator=simulator, part_starts=bounds)
    want_frames = frames_dir is not None or animation is not None or keep_frames
    camera = _LoggedCamera(SimulatedCamera(robot.halves, CameraModel.from_config(online),
                                           RenderSettings.from_config(online), seed=int(seed)), robot, want_frames)
    loop = ClosedLoop(manifold, settings, perception) if controller is None else controller(settings, perception)
    result = loop.run(poses, robot, camera)

    steps = []
    for k, st in enumerate(result.steps):
        d = asdict(st)
        steps.append({"step": d["step"], "status": d["status"], "dx_measured_m": d.get("dx_measured_m"),
                      "dx_true_m": camera.truth[k] if k < len(camera.truth) else None,
                      "replan_seconds": d.get("replan_seconds"), "delta_alpha_rad": d.get("delta_alpha_rad"),
                      "confidence": d.get("confidence"), "message": d.get("message", "")})
    stopped = result.status != "completed" or robot.failure is not None
    failure = robot.failure or (result.message if result.status != "completed" else None)
    ex = robot.sheet.result(c_m, poses, stopped=stopped)
    s = ex.summary()
    out = {
        "fold_length_m": s["fold_length_m"], "fold_error_m": s["fold_error_m"],
        "target_fold_length_m": s["target_fold_length_m"], "sliding_m": s["sliding_m"],
        "spin_error_deg": s["spin_error_deg"], "snap_events": s["snap_events"],
        "max_gripper_force_over_weight": s["max_gripper_force_over_weight"], "completed": not stopped,
        "failure": failure, "status": result.status, "message": result.message, "steps": steps,
        "no_fold_reason": s["no_fold_reason"], "snap_energy_max_m": s["snap_energy_max_m"],
        "snap_energy_total_m": s["snap_energy_total_m"], "snap_jump_max_m": s["snap_jump_max_m"],
        "fold_left_m": ex.left.fold_length_m, "fold_right_m": ex.right.fold_length_m,
        "sliding_left_m": ex.left.sliding_m, "sliding_right_m": ex.right.sliding_m,
        "completed_waypoints": s["completed_waypoints"], "waypoints": s["waypoints"],
        "closed_loop": bool(closed_loop), "seed": int(seed), "lgb_true_m": robot.sheet.lgb_true_m,
        "perturbation": {"mu_s": list(pert.mu_s), "mu_k": list(pert.mu_k), "lgb_scale": float(pert.lgb_scale),
                         "jitter": pert.jitter_m is not None or pert.jitter_rad is not None},
        "sliding_measured_m": None if result.final is None else result.final.dx_m,
        "frames": [], "animation": None,
    }
    out["cpu_seconds"] = time.process_time() - t0
    if want_frames:
        cam = CameraModel.of(camera)
        images, dx = [], 0.0
        mode = "closed loop" if closed_loop else "open loop"
        for k, (frame, m) in enumerate(zip(camera.frames, result.measurements, strict=False)):
            dx = m.dx_m if m is not None else dx
            cap = f"{mode}, frame {k} of {len(bounds) - 1}" + ("" if m is not None else ": perception refused it")
            images.append(annotate_frame(frame.image, m, cam, c_m, dx, cap))
        if frames_dir is not None:
            out["frames"] = write_frames(images, frames_dir)
        if animation is not None:
            out["animation"] = write_gif(images, animation)
        if keep_frames:
            out["images"] = images
    return out
