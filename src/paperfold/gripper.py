"""The gripper's jaw, as geometry: a rigid segment of depth ``d`` (config ``robot.jaw.depth_m``, default
:data:`~paperfold.defaults.JAW_DEPTH_M`) continuing the sheet's tangent beyond the grip along
``(-cos alpha, sin alpha)``, its thickness neglected like the sheet's.

Its tip is at height ``z + d sin(alpha)`` (:func:`jaw_tip_height` for grip heights and angles,
:func:`jaw_tip_heights` for gripper states ``(x, z, alpha)``). The planner keeps the tip on or above the table and a
clearance above it where the jaw points down (:func:`jaw_ok`); the planar referee refuses a waypoint whose tip is
below the table (:func:`paperfold.referee.planar.execute.check_jaw`).

The table rule every command applies to a trajectory file (:func:`table_violations`, one tolerance,
:data:`TABLE_TOLERANCE_M`): the grip (``paperfold.trajectory.validate_trajectory``, on read) and the jaw's tip
(``paperfold execute`` before it runs, ``paperfold verify``'s ``violations``) are not below the table. The clearance
where the jaw points down is the planners' margin: ``verify`` reports the rows inside it (``within_clearance``),
no command refuses them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TABLE_TOLERANCE_M", "jaw_ok", "jaw_tip_height", "jaw_tip_heights", "table_violations"]

#: how far [m] below the table a grip or a jaw's tip of a trajectory file may be (round-off of a landing on the table)
TABLE_TOLERANCE_M = 1e-6


def jaw_tip_height(z, alpha, depth):
    """Height of the jaw's tip, ``z + d sin(alpha)`` (same unit as ``z`` and ``depth``): the jaw continues the
    sheet's tangent beyond the grip along ``(-cos alpha, sin alpha)``."""
    return np.asarray(z, dtype=float) + float(depth) * np.sin(np.asarray(alpha, dtype=float))


def jaw_tip_heights(poses_m: np.ndarray, jaw_depth_m: float) -> np.ndarray:
    """Height [m] of the jaw's tip, ``z + d_jaw sin alpha``, for each gripper state ``(x, z, alpha)`` (rows of
    ``poses_m``, metres and radians)."""
    p = np.asarray(poses_m, dtype=float).reshape(-1, 3)
    return jaw_tip_height(p[:, 1], p[:, 2], jaw_depth_m)


def jaw_ok(z, alpha, depth: float, clearance: float, tol: float = 1e-12):
    """The jaw's tip on or above the table, and ``clearance`` above it where the jaw points down (``alpha > pi``).
    The flat grasp and a landing at ``alpha = pi`` touch the table, which is allowed."""
    tip = jaw_tip_height(z, alpha, depth)
    a = np.asarray(alpha, dtype=float)
    with np.errstate(invalid="ignore"):
        return (tip >= -tol) & ((a <= np.pi) | (tip >= clearance - tol))


def table_violations(z_m, alpha, depth_m: float, tol_m: float = TABLE_TOLERANCE_M) -> np.ndarray:
    """The table rule: indices of the rows whose jaw tip (``depth_m`` 0: the grip itself) lies more than ``tol_m``
    below the table, ``z + d sin(alpha) < -tol``; NaN counts as below. One rule for every command (module docstring)."""
    tip = jaw_tip_height(z_m, alpha, depth_m)
    with np.errstate(invalid="ignore"):
        return np.flatnonzero(~(tip >= -float(tol_m)))
