"""The camera's model and its file: intrinsics with distortion, the pose in the paper frame, the mapping between
pixels and the table, and the camera file (``camera.yaml``) that holds them.

:class:`CameraModel` is the camera's geometry (frame: :mod:`paperfold.online.interfaces`); the simulated camera
(:mod:`paperfold.online.camera`) renders through it and perception (:mod:`paperfold.online.perception`) measures
through it. The camera file, written by the calibration (:mod:`paperfold.online.charuco`, ``paperfold
calibrate-camera``) with :func:`write_camera`, holds the resolution, the camera matrix and distortion, and the pose
as the optical centre in the paper frame and the rotation from camera axes to the paper frame
(``p = R p_cam + centre``), with the calibration's figures (reprojection error, height above the table, tilt from
straight down) and its provenance. :func:`read_camera` turns it into a :class:`CameraModel`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from paperfold.config import OnlineCameraConfig, read_yaml, validate_section
from paperfold.provenance import atomic_write_text, provenance_record

__all__ = ["CalibrationError", "Intrinsics", "CameraModel", "STRAIGHT_DOWN", "Calibration", "write_camera",
           "read_camera", "read_intrinsics", "CAMERA_FORMAT"]

#: config.yaml's ``online.camera`` defaults: the inline camera's, and so :class:`Intrinsics`' and :class:`CameraModel`'s
_CAMERA = OnlineCameraConfig()
#: the largest image side a camera file may give [px] (a 16384 x 16384 colour frame is 0.8 GB)
MAX_IMAGE_SIDE_PX = 16384
#: how far from the paper frame's origin a camera may be [m] (a table's camera is within a metre or two)
MAX_CAMERA_DISTANCE_M = 100.0
#: the camera file's format (its ``format`` key)
CAMERA_FORMAT = "paperfold-camera/1"

HEADER = """\
# paperfold camera file (paperfold calibrate-camera; read by online.camera.calibration)
# resolution: [width, height] [px] of the images the calibration used; a frame of any other size is refused
# camera_matrix: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] [px], pixel centres at integers (OpenCV's convention)
# distortion: OpenCV's (k1, k2, p1, p2, k3)
# pose: the camera in the paper frame (x along the table towards the crease, z up, y = z x x, origin at the
#   initial grip): centre_m = the optical centre [m]; rotation = the 3 x 3 rotation from camera axes (x: image
#   columns, y: image rows, z: the optical axis) to the paper frame, rows listed: a point p = rotation p_cam + centre
# height_m: the centre above the table; tilt_deg: the optical axis from straight down
# reprojection_error_px: RMS over the board corners of all views (calibrateCamera, or the pose view alone when
#   the intrinsics came from --intrinsics); pose_reprojection_error_px: RMS of the pose view
"""


class CalibrationError(ValueError):
    """A calibration that cannot be made or a camera file that cannot be used: the message says why."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px] and OpenCV distortion ``(k1, k2, p1, p2, k3)`` of a ``width x height`` image.

    Defaults: config.yaml's ``online.camera`` (:class:`paperfold.config.OnlineCameraConfig`: the RealSense D435
    colour stream at 640 x 480, as in the paper's set-up), no distortion.
    """

    width: int = _CAMERA.resolution[0]
    height: int = _CAMERA.resolution[1]
    fx: float = _CAMERA.fx
    fy: float = _CAMERA.fy
    cx: float = _CAMERA.cx
    cy: float = _CAMERA.cy
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (16 <= self.width <= MAX_IMAGE_SIDE_PX and 16 <= self.height <= MAX_IMAGE_SIDE_PX):
            raise ValueError(f"intrinsics need 16 <= width, height <= {MAX_IMAGE_SIDE_PX} px; got {self.width} x "
                             f"{self.height}")
        if not all(np.isfinite(v) for v in (self.fx, self.fy, self.cx, self.cy)) or not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"intrinsics need finite fx, fy > 0 and a finite cx, cy; got fx {self.fx:.4g}, "
                             f"fy {self.fy:.4g}, cx {self.cx:.4g}, cy {self.cy:.4g}")
        if len(self.distortion) != 5 or not all(np.isfinite(v) for v in self.distortion):
            raise ValueError(f"distortion is 5 finite numbers (k1, k2, p1, p2, k3), got {self.distortion}")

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
    (``R = diag(1, -1, -1)``), the camera the inline ``online.camera`` keys describe (their defaults are this
    model's).

    A point is seen at ``K * distort(p_cam[:2] / p_cam[2])`` (OpenCV's model); a pixel maps to the table
    ``z = 0`` by undistortion (``cv2.undistortPoints``) and the table plane's homography (the ray from the
    centre through the pixel, cut by the plane: :meth:`pixel_to_table`). A straight-down camera sees
    ``(x, y, 0)`` at normalised ``((x - x_cam) / h, -(y - y_cam) / h)``.
    """

    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    height_m: float = _CAMERA.height_m
    position_m: tuple[float, float] = _CAMERA.position_m
    rotation: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.height_m) and 0 < self.height_m <= MAX_CAMERA_DISTANCE_M):
            raise ValueError(f"the camera's height above the table must be positive and at most "
                             f"{MAX_CAMERA_DISTANCE_M:g} m, got {self.height_m:.4g} m")
        if len(self.position_m) != 2 or not all(np.isfinite(v) and abs(v) <= MAX_CAMERA_DISTANCE_M
                                                for v in self.position_m):
            raise ValueError(f"the camera's position on the table must be (x, y) within {MAX_CAMERA_DISTANCE_M:g} m "
                             f"of the paper frame's origin, got {tuple(f'{v:.4g}' for v in self.position_m)}")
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
    def of(cls, camera: Any) -> CameraModel:
        """The model of a camera (a :class:`paperfold.online.interfaces.Camera`: its ``model`` where it has one,
        else its intrinsics, height, position and ``rotation`` where it has one)."""
        model = getattr(camera, "model", None)
        if isinstance(model, CameraModel):
            return model
        return cls(camera.intrinsics, float(camera.height_m), tuple(map(float, camera.position_m)),
                   getattr(camera, "rotation", None))

    @classmethod
    def from_config(cls, online: dict | None) -> CameraModel:
        """From config.yaml's ``online`` section (its ``camera`` entry, :class:`paperfold.config.OnlineCameraConfig`
        with its defaults): the file ``calibration`` names (:func:`read_camera`) where it is set, else the inline
        straight-down camera. Distortion only with ``distort``, and then the entry's ``distortion`` where it names
        one (none where it does not); a principal point the entry does not name lies at the image's centre
        ``((w - 1) / 2, (h - 1) / 2)``."""
        cam = validate_section(OnlineCameraConfig, dict((online or {}).get("camera") or {}), "online.camera")
        if cam.calibration:
            return read_camera(cam.calibration)
        given = cam.model_fields_set
        w, h = cam.resolution
        dist = tuple(map(float, cam.distortion)) if cam.distort and "distortion" in given else (0.0,) * 5
        intr = Intrinsics(int(w), int(h), float(cam.fx), float(cam.fy),
                          float(cam.cx if "cx" in given else (w - 1) / 2),
                          float(cam.cy if "cy" in given else (h - 1) / 2), dist)
        return cls(intr, float(cam.height_m), tuple(map(float, cam.position_m)))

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


@dataclass(frozen=True)
class Calibration:
    """What a calibration found (:func:`paperfold.online.charuco.calibrate`): what the camera file holds."""

    model: CameraModel
    reprojection_error_px: float
    pose_reprojection_error_px: float
    corners: tuple[int, ...]  # board corners found in each view

    @property
    def height_m(self) -> float:
        return float(self.model.height_m)

    @property
    def tilt_deg(self) -> float:
        return self.model.tilt_deg


# ------------------------------------------------------------------------------------------ camera file
def _camera_dict(cal: Calibration) -> dict:
    m = cal.model
    k = m.intrinsics
    return {
        "format": CAMERA_FORMAT,
        "resolution": [k.width, k.height],
        "camera_matrix": [[float(v) for v in row] for row in k.matrix],
        "distortion": [float(v) for v in k.distortion],
        "pose": {"centre_m": [float(v) for v in m.centre_m],
                 "rotation": [[float(v) for v in row] for row in m.matrix_r]},
        "height_m": cal.height_m,
        "tilt_deg": cal.tilt_deg,
        "reprojection_error_px": cal.reprojection_error_px,
        "pose_reprojection_error_px": cal.pose_reprojection_error_px,
    }


def write_camera(path: str | Path, cal: Calibration, settings: dict, inputs: Sequence[str]) -> dict:
    """Write the camera file atomically, its provenance (``settings``: the board and origin; ``inputs``: the
    images, hashed) inside it; returns what it wrote."""
    body = _camera_dict(cal)
    body["calibration"] = dict(settings) | {"corners_per_view": list(cal.corners)}
    body["provenance"] = provenance_record(config=settings, inputs=list(inputs), code=("paperfold.online.charuco",),
                                           kind="camera")
    body = json.loads(json.dumps(body))  # no shared objects: plain YAML, no anchors
    atomic_write_text(path, HEADER + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=110))
    return body


def _load(path: str | Path) -> dict:
    p = Path(path)
    d = read_yaml(p, "camera file", CalibrationError)
    if not isinstance(d, dict) or "camera_matrix" not in d or "resolution" not in d:
        raise CalibrationError(f"{p}: not a camera file (no resolution and camera_matrix; write one with "
                               "paperfold calibrate-camera)")
    return d


def read_intrinsics(path: str | Path) -> Intrinsics:
    """The resolution, camera matrix and distortion of a camera file (its pose, if any, is not needed)."""
    d = _load(path)
    try:
        w, h = (int(v) for v in d["resolution"])
        k = np.asarray(d["camera_matrix"], float)
        dist = tuple(float(v) for v in (d.get("distortion") or (0.0,) * 5))
        if k.shape != (3, 3):
            raise ValueError(f"camera_matrix must be 3 x 3, got {k.shape}")
        return Intrinsics(w, h, float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]), dist)
    except (TypeError, ValueError) as e:
        raise CalibrationError(f"{path}: bad intrinsics ({e})") from None


def read_camera(path: str | Path) -> CameraModel:
    """The :class:`CameraModel` of a camera file; one without a pose is refused."""
    d = _load(path)
    intr = read_intrinsics(path)
    pose = d.get("pose")
    if not isinstance(pose, dict) or "centre_m" not in pose or "rotation" not in pose:
        raise CalibrationError(f"{path}: the camera file has no pose (centre_m and rotation); calibrate with the "
                               "board lying on the table as the last image")
    try:
        c = [float(v) for v in pose["centre_m"]]
        if len(c) != 3:
            raise ValueError(f"centre_m must be (x, y, z), got {c}")
        return CameraModel(intr, c[2], (c[0], c[1]), tuple(tuple(float(v) for v in row) for row in pose["rotation"]))
    except (TypeError, ValueError) as e:
        raise CalibrationError(f"{path}: bad pose ({e})") from None
