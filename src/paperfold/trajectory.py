"""The trajectory file every planner and baseline writes: a CSV of gripper states and a sidecar JSON.

Columns of ``<name>.csv`` (one row per gripper state, in order):

=========== ===============================================================================================
``index``   0, 1, ... along the path
``x_bar``   grip position along the table / L_gb (frame of docs/design.md section 1: origin at the initial grip)
``z_bar``   grip height / L_gb
``alpha``   grip angle [rad]: pi - tangent angle of the paper at the grip (0 flat, pi folded over)
``lambda``  friction demand F_t / F_n *of the model that made the path* (NaN where not known): the neural
            force manifold for the planner; for the SOTA baseline its own model's |F_x| / F_n
            (:mod:`paperfold.baselines.run`); NaN throughout for the intuitive baseline (no mechanics)
``ls_bar``  suspended length / L_gb of that same model (network, or the SOTA model's l_s; NaN where not known)
``x, z``    grip position [m] (the paper's L_gb times x_bar, z_bar)
``px, py, pz``  grip position in the robot base frame [m]
``qx, qy, qz, qw``  grip orientation in the robot base frame (unit quaternion, scalar last)
=========== ===============================================================================================

Robot frame. The paper frame has ``x`` along the table towards the crease, ``z`` up and ``y = z x x``. The
gripper's orientation in the paper frame is the rotation by ``alpha`` about ``+y`` (it turns the sheet's
direction at the grip, ``-x`` when flat, to ``(-cos alpha, 0, sin alpha)``). ``robot.base_rotation`` and
``robot.base_position`` place the paper frame in the robot base frame: ``p = R p_paper + t`` and
``q = R * R_y(alpha)`` (``scipy.spatial.transform.Rotation``).

The sidecar ``<name>.json`` holds what the path came from (model hash, dataset version, config, code
version) and its figures: points, cost, max lambda, the share of the path with ``lambda > mu_s``, timing,
and ``valid_until``: the index of the last row inside the model. Rows after it (only where the goal needs
more sheet than there is: ``l̄_s`` beyond the sheet's length less a margin) are a straight final segment to
the requested goal that the network cannot vouch for; ``length_limit`` says why, and a reader of the CSV
must treat them as such.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from paperfold.manifold.quantities import share_above
from paperfold.provenance import atomic_path, atomic_write_text, dumps, file_sha256

__all__ = ["COLUMNS", "Trajectory", "RobotFrame", "write_trajectory", "finish_plan", "read_trajectory",
           "path_stats", "path_summary"]

COLUMNS = ("index", "x_bar", "z_bar", "alpha", "lambda", "ls_bar", "x", "z",
           "px", "py", "pz", "qx", "qy", "qz", "qw")


@dataclass(frozen=True)
class RobotFrame:
    """Where the paper frame sits in the robot base frame (config ``robot``)."""

    base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_rotation_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # extrinsic x-y-z Euler angles
    euler_order: str = "xyz"

    @classmethod
    def from_dict(cls, d: dict | None) -> RobotFrame:
        d = dict(d or {})
        return cls(tuple(map(float, d.get("base_position", (0, 0, 0)))),
                   tuple(map(float, d.get("base_rotation_deg", (0, 0, 0)))), str(d.get("euler_order", "xyz")))

    def poses(self, x: np.ndarray, z: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``(n, 3)`` and quaternions ``(n, 4)`` (x, y, z, w) of the grip in the base frame."""
        base = Rotation.from_euler(self.euler_order, self.base_rotation_deg, degrees=True)
        p_paper = np.column_stack([x, np.zeros_like(x), z])
        pos = base.apply(p_paper) + np.asarray(self.base_position)
        quat = (base * Rotation.from_rotvec(np.outer(alpha, [0.0, 1.0, 0.0]))).as_quat()
        return pos, quat


@dataclass
class Trajectory:
    """A gripper path in the paper's units plus the paper it is for; ``meta`` goes to the sidecar JSON."""

    x_bar: np.ndarray
    z_bar: np.ndarray
    alpha: np.ndarray
    lgb: float
    lam: np.ndarray | None = None
    ls_bar: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.x_bar)
        for name in ("x_bar", "z_bar", "alpha"):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ValueError(f"trajectory {name} must be {n} finite values")
            setattr(self, name, v)
        for name in ("lam", "ls_bar"):
            v = getattr(self, name)
            setattr(self, name, np.full(n, np.nan) if v is None else np.asarray(v, float).reshape(n))
        if not (np.isfinite(self.lgb) and self.lgb > 0):
            raise ValueError(f"L_gb must be positive, got {self.lgb}")
        if n < 2:
            raise ValueError("a trajectory needs at least two points")

    def table(self, frame: RobotFrame = RobotFrame()):
        x, z = self.x_bar * self.lgb, self.z_bar * self.lgb
        pos, quat = frame.poses(x, z, self.alpha)
        data = {"index": np.arange(len(x)), "x_bar": self.x_bar, "z_bar": self.z_bar, "alpha": self.alpha,
                "lambda": self.lam, "ls_bar": self.ls_bar, "x": x, "z": z,
                "px": pos[:, 0], "py": pos[:, 1], "pz": pos[:, 2],
                "qx": quat[:, 0], "qy": quat[:, 1], "qz": quat[:, 2], "qw": quat[:, 3]}
        return pd.DataFrame(data, columns=list(COLUMNS))


def path_stats(lam: np.ndarray, mu_s: float) -> dict:
    """Total and maximum lambda of a path and the share of its points with ``lambda > mu_s``."""
    lam = np.asarray(lam, float)
    if not np.any(np.isfinite(lam)):
        return {"sum_lambda": None, "max_lambda": None, "share_above_mu_s": None, "mu_s": mu_s}
    return {"sum_lambda": float(np.nansum(lam)), "max_lambda": float(np.nanmax(lam)),
            "share_above_mu_s": share_above(lam, mu_s), "mu_s": mu_s}


def path_summary(traj: Trajectory, scenario: dict, method: str, mu_s: float, plan_seconds: float | None,
                 valid_until: int | None = None) -> dict:
    """The sidecar keys every method's trajectory has (the planner and the baselines add their own):
    ``scenario, method, points, max_lambda, sum_lambda, share_above_mu_s, mu_s, plan_seconds, start, goal,
    valid_until`` (start and goal [m]).

    ``valid_until``: index of the last point inside the model (default the last point); the points after it
    (a final segment to a goal that needs more sheet than there is) are left out of the lambda figures.
    """
    n = len(traj.x_bar)
    vu = n - 1 if valid_until is None else int(valid_until)
    if not 0 <= vu < n:
        raise ValueError(f"valid_until must be an index of the {n} points, got {valid_until}")
    stats = path_stats(traj.lam[:vu + 1], mu_s)
    return {
        "scenario": scenario,
        "method": method,
        "points": int(n),
        "max_lambda": stats["max_lambda"],
        "sum_lambda": stats["sum_lambda"],
        "share_above_mu_s": stats["share_above_mu_s"],
        "mu_s": mu_s,
        "plan_seconds": plan_seconds,
        "start": [float(traj.x_bar[0] * traj.lgb), float(traj.z_bar[0] * traj.lgb)],
        "goal": [float(traj.x_bar[-1] * traj.lgb), float(traj.z_bar[-1] * traj.lgb)],
        "valid_until": vu,
    }


def write_trajectory(path, traj: Trajectory, frame: RobotFrame = RobotFrame()) -> Path:
    """Write ``path`` (CSV) and its sidecar ``.json`` atomically; returns the sidecar's path."""
    path = Path(path)
    side = path.with_suffix(".json")
    table = traj.table(frame)
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.9g")
    meta = dict(traj.meta)
    meta["csv_sha256"] = file_sha256(path)  # the CSV's bytes, for `paperfold lineage`
    meta.setdefault("points", int(len(table)))
    meta["robot_frame"] = {"base_position": list(frame.base_position),
                           "base_rotation_deg": list(frame.base_rotation_deg), "euler_order": frame.euler_order}
    meta["columns"] = list(COLUMNS)
    atomic_write_text(side, dumps(meta))
    return side


def finish_plan(traj: Trajectory, summary: dict, out=None, frame: RobotFrame | None = None) -> tuple[Trajectory, dict]:
    """A planner's last step: ``summary`` becomes the trajectory's sidecar, written with the CSV to ``out`` when
    given (its path then in ``summary["out"]``); returns ``(traj, summary)``."""
    traj.meta = summary
    if out is not None:
        write_trajectory(out, traj, frame or RobotFrame())
        summary["out"] = str(out)
    return traj, summary


def read_trajectory(path) -> tuple:
    """``(DataFrame, sidecar dict)`` of a trajectory CSV."""
    path = Path(path)
    df = pd.read_csv(path)
    side = path.with_suffix(".json")
    return df, (json.loads(side.read_text()) if side.exists() else {})
