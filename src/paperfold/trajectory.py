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

The CSV and its sidecar are one: :func:`write_trajectory` writes them so that a kill leaves the old pair or the
new one (:func:`paperfold.provenance.write_pair`), and :func:`read_trajectory` refuses a CSV whose bytes are not the
ones the sidecar's ``csv_sha256`` records, a missing sidecar, or one that is not a JSON object
(:class:`TrajectoryPairError`), and a CSV that breaks the rules of :func:`validate_trajectory`
(:class:`TrajectoryFileError`). docs/provenance.md, "A trajectory and its sidecar as one", has the rules.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from paperfold.gripper import table_violations
from paperfold.manifold.quantities import share_above
from paperfold.provenance import ArtifactError, dumps, read_pair, write_pair

__all__ = ["COLUMNS", "Trajectory", "RobotFrame", "TrajectoryFileError", "TrajectoryPairError", "write_trajectory",
           "write_trajectory_record",
           "finish_plan", "read_trajectory", "validate_trajectory", "sidecar_of", "path_stats", "path_summary"]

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


def sidecar_of(path) -> Path:
    """The sidecar of a trajectory CSV: ``A4_half.csv`` -> ``A4_half.json``."""
    return Path(path).with_suffix(".json")


class TrajectoryPairError(ArtifactError):
    """A trajectory CSV and its sidecar that are not one pair: no sidecar, a sidecar that is not a JSON object or
    records no ``csv_sha256``, or a CSV whose bytes are not the ones it records. Exit status 2 at the command line."""


class TrajectoryFileError(ValueError):
    """A trajectory file that breaks a rule of :func:`validate_trajectory` (the message names the row and column)."""


def _g(v) -> str:
    """A value in a message, to four significant digits."""
    try:
        return f"{float(v):.4g}"
    except (TypeError, ValueError):
        return repr(v)[:40]


#: the columns that may hold NaN: the model's own figures where it has none (the intuitive baseline's)
_MAY_BE_NAN = ("lambda", "ls_bar")


def validate_trajectory(df: pd.DataFrame, meta: dict, where: str = "trajectory") -> None:
    """Refuse (:class:`TrajectoryFileError`, naming the row and column, values to four significant digits) a
    trajectory that is not one a robot can be sent: a column of :data:`COLUMNS` missing, text in it, fewer than two
    waypoints, an ``index`` that does not increase strictly, a value that is not finite (NaN only in ``lambda`` and
    ``ls_bar``, where the model that made the path has none), a grip below the table by the table rule of
    :func:`paperfold.gripper.table_violations`, or a sidecar whose crease distance ``C_m``, ``lgb_m`` or
    ``length_m`` is not a positive number.

    Every row is checked, not a sample. A failed plan's record (sidecar ``status: failed``, a header and no rows)
    passes: it says why there is no path.
    """
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise TrajectoryFileError(f"{where}: not a trajectory of the project's format (missing columns {missing})")
    sc = meta.get("scenario")
    if sc is not None and not isinstance(sc, dict):
        raise TrajectoryFileError(f"{where}: its sidecar's scenario is not an object")
    for key in ("C_m", "lgb_m", "length_m"):
        if sc and key in sc:
            v = sc[key]
            ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0
            if not ok:
                raise TrajectoryFileError(f"{where}: its sidecar's scenario {key} = {_g(v)} is not a positive "
                                          "distance in metres")
    if len(df) == 0 and meta.get("status") == "failed":
        return
    if len(df) < 2:
        raise TrajectoryFileError(f"{where}: {len(df)} waypoint(s); a trajectory needs at least two")
    values = {}
    for c in COLUMNS:
        col = pd.to_numeric(df[c], errors="coerce")
        text = col.isna() & df[c].notna()
        if text.any():
            r = int(np.flatnonzero(text.to_numpy())[0])
            raise TrajectoryFileError(f"{where}: row {r}, column {c}: {str(df[c].iloc[r])[:40]!r} is not a number")
        v = col.to_numpy(dtype=float)
        bad = ~np.isfinite(v) if c not in _MAY_BE_NAN else np.isinf(v)
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise TrajectoryFileError(f"{where}: row {r}, column {c}: {_g(v[r])} is not a finite number")
        values[c] = v
    idx = values["index"]
    step = np.diff(idx)
    if np.any(step <= 0):
        r = int(np.flatnonzero(step <= 0)[0]) + 1
        raise TrajectoryFileError(f"{where}: row {r}, column index: {_g(idx[r])} after {_g(idx[r - 1])}; the index "
                                  "must increase strictly (a path run backwards, or a row repeated)")
    low = table_violations(values["z"], values["alpha"], 0.0)
    if low.size:
        r = int(low[0])
        raise TrajectoryFileError(f"{where}: row {r}, column z: {_g(values['z'][r])} m: the grip is below the table")


def write_trajectory(path, traj: Trajectory, frame: RobotFrame = RobotFrame()) -> Path:
    """Write ``path`` (CSV) and its sidecar ``.json`` as one pair (:func:`paperfold.provenance.write_pair`: a kill
    leaves the old pair or the new one); returns the sidecar's path."""
    path = Path(path)
    side = sidecar_of(path)
    if path.suffix.lower() == ".json":
        raise ValueError(f"{path}: a trajectory CSV named .json would be overwritten by its own sidecar")
    table = traj.table(frame)
    data = table.to_csv(index=False, float_format="%.9g").encode()
    meta = dict(traj.meta)
    meta["csv_sha256"] = hashlib.sha256(data).hexdigest()  # the CSV's bytes: every reader checks them
    meta.setdefault("points", int(len(table)))
    meta["robot_frame"] = {"base_position": list(frame.base_position),
                           "base_rotation_deg": list(frame.base_rotation_deg), "euler_order": frame.euler_order}
    meta["columns"] = list(COLUMNS)
    write_pair(path, side, lambda tmp: tmp.write_bytes(data), lambda tmp: dumps(meta))
    return side


def write_trajectory_record(path, header: str, meta: dict) -> Path:
    """Write a CSV of ``header`` only (a failed plan's record) and its sidecar ``meta`` as one pair, the sidecar
    recording the CSV's hash as :func:`write_trajectory`'s does; returns the sidecar's path."""
    path = Path(path)
    side = sidecar_of(path)
    data = header.encode()
    meta = dict(meta) | {"csv_sha256": hashlib.sha256(data).hexdigest()}
    write_pair(path, side, lambda tmp: tmp.write_bytes(data), lambda tmp: dumps(meta))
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
    """``(DataFrame, sidecar dict)`` of a trajectory CSV, read with its sidecar as one pair and checked.

    Raises :class:`FileNotFoundError` where there is no CSV, :class:`TrajectoryPairError` where the sidecar is
    missing, is not a JSON object, records no ``csv_sha256`` or another CSV's, and :class:`TrajectoryFileError`
    where the CSV breaks a rule of :func:`validate_trajectory`. Each message names both files.
    """
    path = Path(path)
    side = sidecar_of(path)
    if path.suffix.lower() == ".json":
        raise TrajectoryPairError(f"{path}: a sidecar, not a trajectory CSV (give the .csv beside it)")
    data, side_bytes = read_pair(path, side)
    if side_bytes is None:
        raise TrajectoryPairError(f"{path}: no sidecar {side} beside it: the CSV cannot be checked or used (write "
                                  "trajectories with paperfold plan/baseline, which write both)")
    try:
        meta = json.loads(side_bytes.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise TrajectoryPairError(f"{path}: its sidecar {side} is not JSON ({str(e)[:120]})") from None
    if not isinstance(meta, dict):
        raise TrajectoryPairError(f"{path}: its sidecar {side} is not a JSON object (a {type(meta).__name__})")
    recorded = meta.get("csv_sha256")
    if not isinstance(recorded, str) or not recorded:
        raise TrajectoryPairError(f"{path}: its sidecar {side} records no csv_sha256, so the CSV cannot be checked")
    actual = hashlib.sha256(data).hexdigest()
    if actual != recorded:
        raise TrajectoryPairError(f"{path}: content hash {actual[:16]} is not the {recorded[:16]} its sidecar {side} "
                                  "recorded: the CSV and the sidecar are not one pair (a CSV copied over another, or "
                                  "changed after it was written); plan it again")
    try:
        df = pd.read_csv(io.BytesIO(data))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError) as e:
        raise TrajectoryFileError(f"{path} (sidecar {side}): not a trajectory CSV ({str(e)[:120]})") from None
    validate_trajectory(df, meta, f"{path} (sidecar {side})")
    return df, meta
