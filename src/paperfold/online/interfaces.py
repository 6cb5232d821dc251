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

__all__ = ["Robot", "RobotError", "Camera", "Frame", "Intrinsics", "CameraModel", "STRAIGHT_DOWN"]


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


STRAIGHT_DOWN = ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))


@dataclass(frozen=True)
class CameraModel:
    """A camera above the table: intrinsics with distortion and a full pose in the paper frame.

    The optical centre lies at ``(position_m[0], position_m[1], height_m)`` [m] of the paper frame; ``rotation``
    is the 3 x 3 rotation from camera axes to the paper frame (its columns are the camera's ``x`` (image
    columns), ``y`` (image rows) and ``z`` (optical axis) in the paper frame), so a paper point
    ``p = R p_cam + centre``. ``None``: straight down, image columns along ``+x`` and rows along ``-y``
    (``R = diag(1, -1, -1)``), the camera the inline ``online.camera`` keys describe.

    A point is seen at ``K * distort(p_cam[:2] / p_cam[2])`` (OpenCV's model); a pixel maps to the table
    ``z = 0`` by undistortion (``cv2.undistortPoints``) and the table plane's homography (the ray from the
    centre through the pixel, cut by the plane: :meth:`pixel_to_table`). A straight-down camera sees
    ``(x, y, 0)`` at normalised ``((x - x_cam) / h, -(y - y_cam) / h)``.
    """

    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    height_m: float = 0.6
    position_m: tuple[float, float] = (0.2, 0.0)
    rotation: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.height_m) and self.height_m > 0):
            raise ValueError(f"the camera's height above the table must be positive, got {self.height_m} m")
        if self.rotation is not None:
            r = np.asarray(self.rotation, dtype=float)
            if r.shape != (3, 3) or not np.all(np.isfinite(r)):
                raise ValueError(f"the camera's rotation must be a finite 3 x 3 matrix, got {self.rotation!r}")
            if np.abs(r.T @ r - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
                raise ValueError("the camera's rotation must be a rotation matrix (orthonormal, determinant +1)")
            if not r[2, 2] < 0:
                raise ValueError(f"the camera's optical axis must point down at the table; its z component is "
                                 f"{r[2, 2]:+.3f} (tilt {np.degrees(np.arccos(np.clip(-r[2, 2], -1, 1))):.1f} deg)")
            object.__setattr__(self, "rotation", tuple(tuple(float(c) for c in row) for row in r))

    @classmethod
    def of(cls, camera: Camera) -> CameraModel:
        """The model of a :class:`Camera` (its ``model`` where it has one, else its intrinsics, height,
        position and ``rotation`` where it has one)."""
        model = getattr(camera, "model", None)
        if isinstance(model, CameraModel):
            return model
        return cls(camera.intrinsics, float(camera.height_m), tuple(map(float, camera.position_m)),
                   getattr(camera, "rotation", None))

    @classmethod
    def from_config(cls, online: dict | None) -> CameraModel:
        """From config.yaml's ``online`` section (its ``camera`` entry): the file ``calibration`` names
        (:func:`paperfold.online.charuco.read_camera`) where it is set, else the inline straight-down camera
        (distortion only with ``distort``)."""
        cam = dict((online or {}).get("camera") or {})
        if cam.get("calibration"):
            from paperfold.online.charuco import read_camera

            return read_camera(cam["calibration"])
        w, h = cam.get("resolution", (640, 480))
        dist = tuple(map(float, cam.get("distortion", (0, 0, 0, 0, 0)))) if cam.get("distort", False) else (0.0,) * 5
        intr = Intrinsics(int(w), int(h), float(cam.get("fx", 615.0)), float(cam.get("fy", 615.0)),
                          float(cam.get("cx", (w - 1) / 2)), float(cam.get("cy", (h - 1) / 2)), dist)
        return cls(intr, float(cam.get("height_m", 0.6)), tuple(map(float, cam.get("position_m", (0.2, 0.0)))))

    # ------------------------------------------------------------------------------------------- pose
    @property
    def matrix_r(self) -> np.ndarray:
        """The rotation from camera axes to the paper frame (3 x 3)."""
        return np.array(STRAIGHT_DOWN if self.rotation is None else self.rotation, dtype=float)

    @property
    def centre_m(self) -> np.ndarray:
        """The optical centre in the paper frame ``(x, y, z)`` [m]."""
        return np.array([self.position_m[0], self.position_m[1], self.height_m], dtype=float)

    @property
    def straight_down(self) -> bool:
        """Whether the camera looks straight down with image columns along ``+x`` (rows along ``-y``)."""
        return self.rotation is None or self.rotation == STRAIGHT_DOWN

    @property
    def tilt_deg(self) -> float:
        """Angle between the optical axis and straight down [deg]."""
        return float(np.degrees(np.arccos(np.clip(-self.matrix_r[2, 2], -1.0, 1.0))))

    def extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        """OpenCV's ``(rvec, tvec)``: ``p_cam = Rodrigues(rvec) p + tvec`` for a paper point ``p``."""
        import cv2

        r_cp = self.matrix_r.T
        rvec, _ = cv2.Rodrigues(r_cp)
        return rvec.ravel(), -r_cp @ self.centre_m

    def table_homography(self) -> np.ndarray:
        """The 3 x 3 homography from table points ``(x, y, 1)`` (``z = 0``) to undistorted pixels."""
        r_cp = self.matrix_r.T
        t = -r_cp @ self.centre_m
        return self.intrinsics.matrix @ np.column_stack([r_cp[:, 0], r_cp[:, 1], t])

    @property
    def metres_per_pixel(self) -> float:
        """Size of one pixel on the table where the optical axis meets it [m] (straight down: ``h / f``)."""
        f = float(np.sqrt(self.intrinsics.fx * self.intrinsics.fy))
        if self.straight_down:
            return self.height_m / f
        return self.footprint_m(*self.principal_point_m())

    def principal_point_m(self) -> tuple[float, float]:
        """Where the optical axis meets the table ``(x, y)`` [m]."""
        d = self.matrix_r[:, 2]
        c = self.centre_m
        t = -c[2] / d[2]
        return float(c[0] + t * d[0]), float(c[1] + t * d[1])

    def footprint_m(self, x: float, y: float) -> float:
        """Square root of the table area one pixel covers at the table point ``(x, y)`` [m]."""
        uv = self.table_to_pixel(np.array([x]), np.array([y]))[0]
        xy = self.pixel_to_table(uv[0] + np.array([-0.5, 0.5, -0.5]), uv[1] + np.array([-0.5, -0.5, 0.5]))
        a, b = xy[1] - xy[0], xy[2] - xy[0]
        return float(np.sqrt(abs(a[0] * b[1] - a[1] * b[0])))

    # ------------------------------------------------------------------------------------------- mapping
    def _distort(self, xn: np.ndarray, yn: np.ndarray) -> np.ndarray:
        """Pixels of normalised coordinates: OpenCV's distortion model (``cv2.projectPoints``'s, written out in
        NumPy, 20 times faster on the many points of a resampled view; a test holds the two together)."""
        k = self.intrinsics
        if k.distorted:
            k1, k2, p1, p2, k3 = k.distortion
            r2 = xn * xn + yn * yn
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
            yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
            return np.column_stack([k.fx * xd + k.cx, k.fy * yd + k.cy])
        return np.column_stack([k.fx * xn + k.cx, k.fy * yn + k.cy])

    def camera_coordinates(self, points_m: np.ndarray) -> np.ndarray:
        """Paper-frame points ``(n, 3)`` [m] in camera axes ``(n, 3)`` (``z``: depth along the optical axis)."""
        p = np.asarray(points_m, float).reshape(-1, 3) - self.centre_m
        return p @ self.matrix_r  # row-wise R^T (p - c)

    def project(self, points_m: np.ndarray, distort: bool = True) -> np.ndarray:
        """Pixels ``(n, 2)`` of paper-frame points ``(n, 3)`` [m] in front of the camera (``distort=False``:
        the ideal pinhole image, before lens distortion)."""
        pc = self.camera_coordinates(points_m)
        if np.any(pc[:, 2] <= 0):
            raise ValueError("a point lies behind the camera")
        xn, yn = pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2]
        if distort:
            return self._distort(xn, yn)
        k = self.intrinsics
        return np.column_stack([k.fx * xn + k.cx, k.fy * yn + k.cy])

    def table_to_pixel(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Pixel coordinates ``(n, 2)`` (``u, v``; pixel centres are integers) of table points [m]."""
        x = np.asarray(x, float).ravel()
        return self.project(np.column_stack([x, np.asarray(y, float).ravel(), np.zeros_like(x)]))

    def pixel_to_table(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Table points ``(n, 2)`` (``x, y`` [m]) seen at pixels ``(u, v)``: undistorted
        (``cv2.undistortPoints`` when the camera has distortion), then the ray through each cut by ``z = 0``
        (NaN for a pixel that sees no table: above the horizon)."""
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
        r, c = self.matrix_r, self.centre_m
        d = np.column_stack([xn, yn, np.ones_like(xn)]) @ r.T  # ray directions in the paper frame
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] < 0, -c[2] / d[:, 2], np.nan)
        return np.column_stack([c[0] + t * d[:, 0], c[1] + t * d[:, 1]])


@runtime_checkable
class Camera(Protocol):
    """A camera above the table (its geometry: :class:`CameraModel`; a driver may also have ``model``, the whole
    :class:`CameraModel`, or ``rotation``, camera axes to the paper frame; without either it looks straight down)."""

    intrinsics: Intrinsics
    height_m: float  # optical centre above the table [m]
    position_m: tuple[float, float]  # optical centre over the table point (x, y) of the paper frame [m]

    def capture(self) -> Frame:
        """The next image (BGR) and the time it was taken [s]."""
        ...
