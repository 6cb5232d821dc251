"""The simulated robot behind the online interfaces: the whole sheet of :mod:`paperfold.robot` on its table,
moved by a gripper that implements :class:`~paperfold.online.interfaces.Robot`, and the sheet's state for
:class:`~paperfold.online.camera.SimulatedCamera` (``camera = SimulatedCamera(robot.halves)``).

A controller sees only ``execute``/``pose`` and camera frames; ``true_sliding_m`` is the simulator's own
answer, for logs and tests beside what perception measured.
"""

from __future__ import annotations

import numpy as np

from paperfold.online.camera import HalfSheet, diagonal_halves, rectangle_halves
from paperfold.online.interfaces import RobotError
from paperfold.robot.execute import Perturbation
from paperfold.robot.sheet import SheetSpec
from paperfold.robot.simulator import ExecutionError, SheetSimulator
from paperfold.rod.contact import Friction

__all__ = ["SimulatedRobot"]


class SimulatedRobot:
    """A gripper on the simulated sheet: ``length_m`` x ``width_m`` paper whose true ``L_gb`` is ``lgb_m``.

    The two halves are simulated separately when their friction differs (``perturbation``), else once.
    """

    def __init__(self, length_m: float, width_m: float, lgb_m: float, profile: str = "uniform",
                 perturbation: Perturbation | None = None, resolution: dict | None = None,
                 simulator: dict | None = None):
        p = perturbation or Perturbation()
        self.width_m, self.lgb_m, self.profile = width_m, lgb_m, profile
        self.spec = SheetSpec(length_m, lgb_m, profile, **(resolution or {}))
        pairs = [(p.mu_s[0], p.mu_k[0])] if p.symmetric else list(zip(p.mu_s, p.mu_k))
        self.sims = [SheetSimulator(self.spec, Friction(ms, mk), **(simulator or {})) for ms, mk in pairs]

    def execute(self, poses: np.ndarray) -> None:
        """Move the grip through ``(x [m], z [m], alpha [rad])`` rows in order (straight moves between them).

        Raises :class:`~paperfold.online.interfaces.RobotError` where the sheet has no equilibrium even with
        bisected steps (:class:`~paperfold.robot.simulator.ExecutionError`)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        for sim in self.sims:
            for x, z, a in poses:
                try:
                    sim.move_to(x / self.lgb_m, max(z, 0.0) / self.lgb_m, a)
                except ExecutionError as e:
                    raise RobotError(f"the simulated sheet cannot follow the gripper: {e}") from e

    def pose(self) -> tuple[float, float, float]:
        x, z, a = self.sims[0].grip
        return (x * self.lgb_m, z * self.lgb_m, a)

    def true_sliding_m(self) -> tuple[float, float]:
        """The far edge's sliding of the left and right halves [m] (the simulator's truth)."""
        d = [s.sliding * self.lgb_m for s in self.sims]
        return (d[0], d[-1])

    def halves(self) -> list[HalfSheet]:
        """Both halves' centrelines [m] for the renderer (node 0 = the far end)."""
        q = [s.sheet_q * self.lgb_m for s in self.sims]
        ql, qr = q[0], q[-1]
        if self.profile == "diagonal":
            s_m = self.spec.length_m * np.arange(len(ql)) / (len(ql) - 1)
            return diagonal_halves(ql[:, 0], ql[:, 1], s_m, self.spec.length_m, qr[:, 0], qr[:, 1])
        return rectangle_halves(ql[:, 0], ql[:, 1], self.width_m, qr[:, 0], qr[:, 1])
