"""The simulated robot behind the online interfaces: the whole sheet of :mod:`paperfold.referee.planar` on its table,
moved by a gripper that implements :class:`~paperfold.online.interfaces.Robot`, and the sheet's state for
:class:`~paperfold.online.camera.SimulatedCamera` (``camera = SimulatedCamera(robot.halves)``).

The sheet, its halves, the perturbation and the fold's figures are those of
:class:`paperfold.referee.planar.execute.SheetRobot` (``robot.sheet``); this class is its driver. A controller sees
only ``execute``/``pose`` and camera frames; ``true_sliding_m`` is the simulator's own answer, for logs and
tests beside what perception measured.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from paperfold.online.camera import HalfSheet, diagonal_halves, rectangle_halves
from paperfold.online.interfaces import RobotError
from paperfold.referee.core import Perturbation
from paperfold.referee.planar.execute import SheetRobot

__all__ = ["SimulatedRobot"]


class SimulatedRobot:
    """A gripper on the simulated sheet: ``length_m`` x ``width_m`` paper, planned for ``L_gb = lgb_m`` (the
    sheet's own is ``lgb_m * perturbation.lgb_scale``).

    The two halves are simulated separately when their friction differs (``perturbation``), else once; a half
    that cannot follow stops the gripper. ``part_starts``: the nominal waypoint of the first pose of each
    :meth:`execute` call (the MPC's parts, :func:`~paperfold.online.mpc.split_indices`; the last one for any
    further call), whose jitter that call's poses take in order; ``None``: the poses of all calls are successive
    waypoints. The pose reported is the one commanded: the jitter is an error the controller does not observe.
    """

    def __init__(self, length_m: float, width_m: float, lgb_m: float, profile: str = "uniform",
                 perturbation: Perturbation | None = None, resolution: dict | None = None,
                 simulator: dict | None = None, part_starts: Sequence[int] | None = None):
        self.sheet = SheetRobot(length_m, width_m, lgb_m, profile, perturbation, resolution, simulator,
                                halt_on_failure=True)
        self.part_starts = None if part_starts is None else [int(b) for b in part_starts]
        self.parts = 0
        self.failure: str | None = None
        self._pose = (0.0, 0.0, 0.0)

    def execute(self, poses: np.ndarray) -> None:
        """Move the grip through ``(x [m], z [m], alpha [rad])`` rows in order (straight moves between them).

        Raises :class:`~paperfold.online.interfaces.RobotError` where the sheet has no equilibrium even with
        bisected steps (:class:`~paperfold.rod.sheet_simulator.ExecutionError`)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if self.part_starts is None:
            start = self.sheet.commanded
        else:
            start = self.part_starts[min(self.parts, len(self.part_starts) - 1)]
        self.parts += 1
        for k, row in enumerate(poses):
            failure = self.sheet.move(row[None, :], start + k)
            if failure is not None:
                self.failure = f"the simulated sheet cannot follow the gripper: {failure}"
                raise RobotError(self.failure)
            self._pose = tuple(float(v) for v in row)

    def pose(self) -> tuple[float, float, float]:
        """The last pose reached, as commanded ``(x [m], z [m], alpha [rad])``."""
        return self._pose

    def true_sliding_m(self) -> tuple[float, float]:
        """The far edge's sliding of the left and right halves [m] (the simulator's truth)."""
        return self.sheet.sliding_m()

    def halves(self) -> list[HalfSheet]:
        """Both halves' centrelines [m] for the renderer (node 0 = the far end)."""
        lgb = self.sheet.lgb_true_m
        q = [s.sheet_q * lgb for s in self.sheet.sims]
        ql, qr = q[0], q[-1]
        length = self.sheet.spec.length_m
        if self.sheet.profile == "diagonal":
            s_m = length * np.arange(len(ql)) / (len(ql) - 1)
            return diagonal_halves(ql[:, 0], ql[:, 1], s_m, length, qr[:, 0], qr[:, 1])
        return rectangle_halves(ql[:, 0], ql[:, 1], self.sheet.width_m, qr[:, 0], qr[:, 1])
