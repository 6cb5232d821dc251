"""Where the closed loop meets the world: the robot, the camera and the camera's geometry.

The controller (:mod:`paperfold.online.mpc`) talks to a :class:`Robot` and a :class:`Camera` and to
nothing else, the way a ROS controller talks to drivers through messages: it never reads a simulator's
state. The simulated robot and :class:`~paperfold.online.camera.SimulatedCamera` implement these
protocols; a driver for a real arm and a real camera implements the same few members and plugs in
unchanged (docs/online.md).

Frame (docs/design.md section 1): the *paper frame* has its origin at the initial grip (the gripped end
``q_N`` of the flat sheet), ``x`` along the table towards the crease, ``z`` up and ``y = z x x``; the
flat sheet lies on ``x in [0, l]``, ``y in [-w/2, w/2]``. It is fixed to the table: when the paper slides,
the paper moves in this frame, the frame does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Robot", "RobotError", "Camera", "Frame", "Intrinsics", "CameraModel"]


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


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px] and OpenCV distortion ``(k1, k2, p1, p2, k3)`` of a ``width x height`` image.

    Defaults: the RealSense D435 colour stream at 640 x 480 (as in the paper's set-up), no distortion.
    """

    width: int = 640
    height: int = 480
    fx: float = 615.0
    fy: float = 615.0
    cx: float = 319.5
    cy: float = 239.5
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (self.width >= 16 and self.height >= 16 and self.fx > 0 and self.fy > 0):
            raise ValueError(f"intrinsics need width, height >= 16 px and fx, fy > 0; got {self}")
        if len(self.distortion) != 5:
            raise ValueError(f"distortion is (k1, k2, p1, p2, k3), got {self.distortion}")

    @property
    def matrix(self) -> np.ndarray:
        """The 3 x 3 camera matrix ``K``."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        return np.asarray(self.distortion, dtype=float)

    @property
    def distorted(self) -> bool:
        return any(float(k) != 0.0 for k in self.distortion)


@dataclass(frozen=True)
class CameraModel:
    """A camera looking straight down at the table: intrinsics and the pose above the table.

    The optical centre is ``height_m`` [m] above the table at ``position_m = (x, y)`` [m] of the paper
    frame; image columns run along ``+x`` and rows along ``-y`` (camera axes ``x_c = x``, ``y_c = -y``,
    ``z_c = -z``). A table point ``(x, y, 0)`` is seen at normalised coordinates
    ``((x - x_cam) / h, -(y - y_cam) / h)``, then distorted and scaled by ``K`` (OpenCV's model).
    """

    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    height_m: float = 0.6
    position_m: tuple[float, float] = (0.2, 0.0)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.height_m) and self.height_m > 0):
            raise ValueError(f"the camera's height above the table must be positive, got {self.height_m} m")

    @classmethod
    def of(cls, camera: Camera) -> CameraModel:
        """The model of a :class:`Camera` (its intrinsics, height and position)."""
        return cls(camera.intrinsics, float(camera.height_m), tuple(map(float, camera.position_m)))

    @classmethod
    def from_config(cls, online: dict | None) -> CameraModel:
        """From config.yaml's ``online`` section (its ``camera`` entry); distortion only with ``distort``."""
        cam = dict((online or {}).get("camera") or {})
        w, h = cam.get("resolution", (640, 480))
        dist = tuple(map(float, cam.get("distortion", (0, 0, 0, 0, 0)))) if cam.get("distort", False) else (0.0,) * 5
        intr = Intrinsics(int(w), int(h), float(cam.get("fx", 615.0)), float(cam.get("fy", 615.0)),
                          float(cam.get("cx", (w - 1) / 2)), float(cam.get("cy", (h - 1) / 2)), dist)
        return cls(intr, float(cam.get("height_m", 0.6)), tuple(map(float, cam.get("position_m", (0.2, 0.0)))))

    @property
    def metres_per_pixel(self) -> float:
        """Size of one pixel on the table at the image centre [m]."""
        return self.height_m / float(np.sqrt(self.intrinsics.fx * self.intrinsics.fy))

    def table_to_pixel(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Pixel coordinates ``(n, 2)`` (``u, v``; pixel centres are integers) of table points [m]."""
        xn = (np.asarray(x, float).ravel() - self.position_m[0]) / self.height_m
        yn = -(np.asarray(y, float).ravel() - self.position_m[1]) / self.height_m
        k = self.intrinsics
        if k.distorted:
            import cv2

            obj = np.column_stack([xn, yn, np.ones_like(xn)])
            uv, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), k.matrix, k.dist_coeffs)
            return uv.reshape(-1, 2)
        return np.column_stack([k.fx * xn + k.cx, k.fy * yn + k.cy])

    def pixel_to_table(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Table points ``(n, 2)`` (``x, y`` [m]) seen at pixels ``(u, v)`` (``cv2.undistortPoints`` when
        the camera has distortion)."""
        u = np.asarray(u, float).ravel()
        v = np.asarray(v, float).ravel()
        k = self.intrinsics
        if k.distorted:
            import cv2

            pts = np.column_stack([u, v]).reshape(-1, 1, 2)
            n = cv2.undistortPoints(pts, k.matrix, k.dist_coeffs,
                                    criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12))
            xn, yn = n[:, 0, 0], n[:, 0, 1]
        else:
            xn, yn = (u - k.cx) / k.fx, (v - k.cy) / k.fy
        return np.column_stack([self.position_m[0] + self.height_m * xn, self.position_m[1] - self.height_m * yn])


@runtime_checkable
class Camera(Protocol):
    """A camera looking straight down at the table (its geometry: :class:`CameraModel`)."""

    intrinsics: Intrinsics
    height_m: float  # optical centre above the table [m]
    position_m: tuple[float, float]  # optical centre over the table point (x, y) of the paper frame [m]

    def capture(self) -> Frame:
        """The next image (BGR) and the time it was taken [s]."""
        ...
