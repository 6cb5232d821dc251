"""Where the closed loop meets the world: the robot and the camera.

The controller (:mod:`paperfold.online.mpc`) talks to a :class:`Robot` and a :class:`Camera` and to
nothing else, the way a ROS controller talks to drivers through messages: it never reads a simulator's
state. The simulated robot and :class:`~paperfold.online.camera.SimulatedCamera` implement these
protocols; a driver for a real arm and a real camera implements the same few members and plugs in
unchanged (docs/online.md). The camera's geometry and its file are
:mod:`paperfold.online.camera_model`'s.

Frame (docs/design.md section 1): the *paper frame* has its origin at the initial grip (the gripped end
``q_N`` of the flat sheet), ``x`` along the table towards the crease, ``z`` up and ``y = z x x``; the
flat sheet lies on ``x in [0, l]``, ``y in [-w/2, w/2]``. It is fixed to the table: when the paper slides,
the paper moves in this frame, the frame does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from paperfold.online.camera_model import Intrinsics

__all__ = ["Robot", "RobotError", "Camera", "Frame"]


class RobotError(RuntimeError):
    """A robot that cannot carry out a motion it was sent (a driver's fault, a sheet with no equilibrium in the
    simulation): :meth:`Robot.execute` raises it, the controller stops with the message instead of crashing."""


@runtime_checkable
class Robot(Protocol):
    """A gripper holding the paper's end ``q_N``, commanded in the paper frame.

    A pose is ``(x [m], z [m], alpha [rad])``: the grip position and the grip angle ``alpha`` of the
    trajectory format (:mod:`paperfold.trajectory`: ``0`` flat, ``pi`` folded over; the tangent of the
    paper at the grip is ``pi - alpha``). A driver for a real arm converts them to its own base frame,
    e.g. with :meth:`paperfold.trajectory.RobotFrame.poses`.
    """

    def execute(self, poses: np.ndarray) -> None:
        """Move through ``poses`` (an ``(n, 3)`` array of ``(x, z, alpha)``) in order and return when the
        last one is reached and the arm is at rest. The driver interpolates between the poses as it needs
        (the first one may lie away from the current pose: a straight approach is the driver's). Raises
        :class:`RobotError` when it cannot; the poses reached until then stay reached."""
        ...

    def pose(self) -> tuple[float, float, float]:
        """The current grip pose ``(x [m], z [m], alpha [rad])``."""
        ...


@dataclass(frozen=True)
class Frame:
    """One camera image: ``image`` uint8 ``H x W x 3`` in BGR order (OpenCV's), ``timestamp`` [s]."""

    image: np.ndarray
    timestamp: float

    def __post_init__(self) -> None:
        img = self.image
        if not (isinstance(img, np.ndarray) and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3):
            got = f"{img.dtype} {img.shape}" if isinstance(img, np.ndarray) else type(img).__name__
            raise ValueError(f"a frame's image must be a uint8 H x W x 3 (BGR) array, got {got}")


@runtime_checkable
class Camera(Protocol):
    """A camera above the table (its geometry: :class:`~paperfold.online.camera_model.CameraModel`; a driver may also
    have ``model``, the whole :class:`~paperfold.online.camera_model.CameraModel`, or ``rotation``, camera axes to the
    paper frame; without either it looks straight down)."""

    intrinsics: Intrinsics
    height_m: float  # optical centre above the table [m]
    position_m: tuple[float, float]  # optical centre over the table point (x, y) of the paper frame [m]

    def capture(self) -> Frame:
        """The next image (BGR) and the time it was taken [s]."""
        ...
