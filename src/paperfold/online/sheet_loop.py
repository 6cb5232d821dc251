"""Algorithm 2 on the sheet planner's plan, with the sheet objective's replans (docs/planning.md, "The grid").

The loop is the paper's (:class:`paperfold.online.mpc.ClosedLoop`: ``N`` parts, the camera's ``Δx`` after each,
the next part's start shifted into the moved paper's frame, its goal the nominal part's end in that frame, the
angle error blended out); only the replan differs:

- a part that starts on the plan's way up (the grasp, the lift curve, a flip's move: the points before the plan's
  ``lift.points``, which lie off the dataset's zero-moment manifold) is the nominal part itself, carried into the
  paper's frame (its start moved onto the grip and its angle onto the grip's, both blended out along the part);
- a part that starts on the grid part is replanned between its shifted start and its goal on the whole sheet's
  demand (:func:`paperfold.planning.sheet.sheet_path`: the least largest ``D`` first, then the least sum), ``α``
  from the dataset's state along it.
"""

from __future__ import annotations

import numpy as np

from paperfold.online.mpc import ClosedLoop, MPCSettings, blend_weights, split_indices
from paperfold.online.perception import PerceptionSettings
from paperfold.planning.search import PlanningError
from paperfold.planning.sheet import sheet_path

__all__ = ["SheetClosedLoop"]


class SheetClosedLoop(ClosedLoop):
    """:class:`~paperfold.online.mpc.ClosedLoop` whose replans use the sheet objective (module docstring).

    ``sm``: the dataset's manifold (:class:`~paperfold.planning.sheet.SheetManifold`); ``limits``: the plan's
    (:class:`~paperfold.planning.sheet.SheetLimits`); ``lgb``: the plan's ``L_gb`` [m]; ``lift_points``: the plan's
    points off the manifold (its sidecar's ``lift.points``)."""

    def __init__(self, sm, limits, lgb: float, lift_points: int, settings: MPCSettings = MPCSettings(),
                 perception: PerceptionSettings = PerceptionSettings(), step_weight: float = 0.01):
        # not ClosedLoop.__init__: no network and no penalty cells; the replans read the sheet manifold's fields
        self.sm, self.limits, self.lgb = sm, limits, float(lgb)
        self.lift_points = int(lift_points)
        self.settings, self.perception = settings, perception
        self.step_weight = float(step_weight)
        self._nominal: np.ndarray | None = None
        self._bounds: np.ndarray | None = None
        self._part = 0

    def run(self, poses, robot, camera):
        self._nominal = np.asarray(poses, float)
        self._bounds = split_indices(len(self._nominal), self.settings.n_parts)
        self._part = 0
        return super().run(poses, robot, camera)

    @property
    def manifold(self):  # ClosedLoop.run reads manifold.lgb
        return self

    def replan(self, start_bar, goal_bar, n_points: int, alpha_now: float):
        self._part += 1
        i = self._part
        lgb, st = self.lgb, self.settings
        nominal = self._nominal[self._bounds[i]:self._bounds[i + 1] + 1]
        start = np.asarray(start_bar, float)
        goal = np.asarray(goal_bar, float)
        info = {"status": "ok", "start_used_bar": (float(start[0]), float(start[1])), "start_shift_m": 0.0,
                "delta_alpha_rad": None, "message": ""}
        w = blend_weights(len(nominal))
        if self._bounds[i] < self.lift_points - 1:  # the way up, off the manifold: the nominal part, carried over
            xz = nominal[:, :2] / lgb
            xz = xz + w[:, None] * (start - xz[0])[None, :]
            d_alpha = float(alpha_now) - float(nominal[0, 2])
            info.update(delta_alpha_rad=d_alpha, message="the way up: the nominal part in the paper's frame")
            return np.column_stack([xz, nominal[:, 2] + d_alpha * w]), info
        m = st.window_margin_m / lgb
        err = ""
        for margin in (m, 4.0 * m):  # the window first, a wider one if no path lies within it
            window = (min(start[0], goal[0]) - margin, max(start[0], goal[0]) + margin,
                      max(min(start[1], goal[1]) - margin, 0.0), max(start[1], goal[1]) + margin)
            try:
                xz, res = _path(self, start, goal, len(nominal), window)
                break
            except PlanningError as e:
                err = str(e)
        else:
            info.update(status="stopped", message=f"no sheet replan: {err}")
            return None, info
        a = np.asarray(self.sm.table(np.append(xz[:, 0], start[0]), np.append(xz[:, 1], start[1]))["alpha"], float)
        alpha, alpha_c = a[:-1], float(a[-1])
        d_alpha = float(alpha_now) - alpha_c
        info.update(delta_alpha_rad=d_alpha, message=f"sheet replan: peak D {res['peak_demand']:.4f}")
        return np.column_stack([xz, alpha + d_alpha * w]), info


def _path(loop: SheetClosedLoop, start, goal, n: int, window):
    """The sheet objective's path; a start in no valid cell moves to the nearest valid one within
    ``max_start_shift_m`` (as Algorithm 2's does)."""
    d_bar = loop.settings.delta_m / loop.lgb
    try:
        return sheet_path(loop.sm, loop.limits, start, goal, delta_bar=d_bar, n_points=max(int(n), 2), window=window,
                          step_weight=loop.step_weight)
    except PlanningError as e:
        if "start" not in str(e):
            raise
    # the nearest valid point within the shift allowed, on rings of a cell
    r_max = loop.settings.max_start_shift_m / loop.lgb
    for r in np.arange(d_bar, r_max + 1e-12, d_bar):
        for t in np.linspace(0.0, 2 * np.pi, 16, endpoint=False):
            p = start + r * np.array([np.cos(t), np.sin(t)])
            try:
                xz, res = sheet_path(loop.sm, loop.limits, p, goal, delta_bar=d_bar, n_points=max(int(n), 2),
                                     window=window, step_weight=loop.step_weight)
            except PlanningError:
                continue
            xz[0] = start  # the part begins where the grip is
            return xz, res
    raise PlanningError(f"no valid cell within {1e3 * loop.settings.max_start_shift_m:g} mm of the shifted start")
