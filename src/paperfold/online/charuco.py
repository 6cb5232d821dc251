"""The camera's calibration from a printed ChArUco board, and the camera file it writes (``camera.yaml``).

With OpenCV's own tools: ``cv2.aruco.CharucoBoard`` and ``CharucoDetector`` find the board's inner corners in
each image, ``cv2.calibrateCamera`` estimates the intrinsics and the distortion ``(k1, k2, p1, p2, k3)`` from
all views (or they come from an earlier camera file), and ``cv2.solvePnP`` (refined by
``cv2.solvePnPRefineLM``) gives the camera's pose from the last view, in which the board lies flat, face up, on
the table: the origin of its OpenCV board frame (the outer corner of its first square, top-left in
``generateImage``) at ``(X, Y)`` of the paper frame and its ``x`` along the table's ``+x``. OpenCV's board frame
has ``z`` into the board, so the board's ``y`` is the table's ``-y``: a board point ``b`` lies at
``(X, Y, 0) + diag(1, -1, -1) b``.

The camera file holds the resolution, the camera matrix and distortion, and the pose as the optical centre in
the paper frame and the rotation from camera axes to the paper frame (``p = R p_cam + centre``), with the
calibration's figures (reprojection error, height above the table, tilt from straight down) and its
provenance. :func:`read_camera` turns it into a :class:`~paperfold.online.interfaces.CameraModel`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from paperfold.online.interfaces import CameraModel, Intrinsics

__all__ = ["CalibrationError", "Board", "Calibration", "calibrate", "detect_corners", "write_camera",
           "read_camera", "read_intrinsics", "BOARD_TO_TABLE", "MAX_REPROJECTION_PX", "MIN_CORNERS",
           "CAMERA_FORMAT"]

#: rotation from OpenCV's board frame to the paper frame of a board lying face up, its x along the table's +x
BOARD_TO_TABLE = np.diag([1.0, -1.0, -1.0])
#: the calibration is refused above this RMS reprojection error [px]
MAX_REPROJECTION_PX = 1.0
#: fewest board corners a view must show
MIN_CORNERS = 6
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
class Board:
    """A ChArUco board: ``squares`` (X, Y) counted as ``cv2.aruco.CharucoBoard`` counts them, sizes [m]."""

    squares: tuple[int, int] = (7, 5)
    square_m: float = 0.030
    marker_m: float = 0.022
    dictionary: str = "DICT_5X5_100"

    def __post_init__(self) -> None:
        import cv2

        if min(self.squares) < 2:
            raise CalibrationError(f"a board needs at least 2 x 2 squares, got {self.squares}")
        if not (0 < self.marker_m < self.square_m):
            raise CalibrationError(f"a marker ({self.marker_m} m) must be smaller than its square "
                                   f"({self.square_m} m)")
        if not self.dictionary.startswith("DICT_") or not hasattr(cv2.aruco, self.dictionary):
            raise CalibrationError(f"unknown ArUco dictionary {self.dictionary!r} (e.g. DICT_5X5_100, DICT_4X4_50)")

    @staticmethod
    def parse_squares(text: str) -> tuple[int, int]:
        m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
        if not m:
            raise CalibrationError(f"a board is given as squares X x Y, e.g. 7x5; got {text!r}")
        return int(m.group(1)), int(m.group(2))

    def cv(self):
        """The ``cv2.aruco.CharucoBoard``."""
        import cv2

        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(tuple(self.squares), float(self.square_m), float(self.marker_m), d)

    def image(self, px_per_square: int) -> np.ndarray:
        """The board's picture with no margin (``generateImage``), ``px_per_square`` pixels to a square."""
        w, h = self.squares[0] * px_per_square, self.squares[1] * px_per_square
        return self.cv().generateImage((w, h), marginSize=0, borderBits=1)


@dataclass(frozen=True)
class Calibration:
    """What :func:`calibrate` found."""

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


def detect_corners(board: Board, image: np.ndarray, name: str = "image") -> tuple[np.ndarray, np.ndarray]:
    """The board's inner corners in one image: object points ``(n, 3)`` [m, board frame], image points
    ``(n, 2)`` [px] (``CharucoDetector.detectBoard``, then ``CharucoBoard.matchImagePoints``)."""
    import cv2

    b = board.cv()
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    corners, ids, _, _ = cv2.aruco.CharucoDetector(b).detectBoard(grey)
    if ids is None or len(ids) == 0:
        raise CalibrationError(f"{name}: no ChArUco board {board.squares[0]}x{board.squares[1]} "
                               f"({board.dictionary}) found")
    obj, img = b.matchImagePoints(corners, ids)
    obj, img = obj.reshape(-1, 3).astype(np.float64), img.reshape(-1, 2).astype(np.float64)
    spread = np.linalg.svd(obj[:, :2] - obj[:, :2].mean(axis=0), compute_uv=False) if len(obj) > 1 else [0, 0]
    if len(obj) < MIN_CORNERS or spread[1] < 1e-3 * board.square_m:
        raise CalibrationError(f"{name}: only {len(obj)} board corner(s) found ({MIN_CORNERS} not all on one line "
                               "needed); is the whole board in view, sharp and evenly lit?")
    return obj, img


def calibrate(images: Sequence[np.ndarray], board: Board, origin_m: tuple[float, float],
              intrinsics: Intrinsics | None = None, names: Sequence[str] | None = None,
              max_error_px: float = MAX_REPROJECTION_PX) -> Calibration:
    """The camera from views of ``board``; the last one shows it flat on the table with its origin at
    ``origin_m`` (see the module docstring). Without ``intrinsics`` they are estimated from all views
    (``cv2.calibrateCamera``; at least 3 views). Raises :class:`CalibrationError` for a view whose board is not
    found or shows too few corners, views of different sizes, or an RMS reprojection error above ``max_error_px``.
    """
    import cv2

    names = list(names) if names is not None else [f"image {i + 1}" for i in range(len(images))]
    if not images:
        raise CalibrationError("no images")
    sizes = {im.shape[:2] for im in images}
    if len(sizes) != 1:
        raise CalibrationError(f"the images differ in size ({sorted(sizes)}): they must all be from one camera")
    h, w = images[0].shape[:2]
    if intrinsics is not None and (intrinsics.width, intrinsics.height) != (w, h):
        raise CalibrationError(f"the images are {w} x {h} px, the intrinsics given are for "
                               f"{intrinsics.width} x {intrinsics.height}")
    found = [detect_corners(board, im, n) for im, n in zip(images, names, strict=True)]
    if intrinsics is None:
        if len(found) < 3:
            raise CalibrationError(f"estimating the intrinsics needs at least 3 views of the board, got {len(found)} "
                                   "(or give --intrinsics from an earlier calibration)")
        try:
            rms, k, dist, _, _ = cv2.calibrateCamera([o.astype(np.float32) for o, _ in found],
                                                     [i.astype(np.float32) for _, i in found], (w, h), None, None)
        except cv2.error as e:
            raise CalibrationError(f"cv2.calibrateCamera failed on these views: {e.err}") from None
        dist = np.asarray(dist, float).ravel()[:5]
        intrinsics = Intrinsics(w, h, float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]),
                                tuple(float(c) for c in np.pad(dist, (0, 5 - len(dist)))))
    else:
        rms = None
    obj, img = found[-1]
    kk, dd = intrinsics.matrix, intrinsics.dist_coeffs
    ok, rvec, tvec = cv2.solvePnP(obj, img, kk, dd, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise CalibrationError(f"{names[-1]}: the camera's pose could not be solved from the board")
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, kk, dd, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, kk, dd)
    pose_rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
    rms = pose_rms if rms is None else float(rms)
    worst = max(rms, pose_rms)
    if not worst <= max_error_px:
        raise CalibrationError(f"reprojection error {worst:.3f} px is above the limit of {max_error_px:g} px: the "
                               "corners do not fit one camera (blurred or moved views, a bent board, wrong sizes?)")
    r_cb = cv2.Rodrigues(rvec)[0]
    centre_b = -r_cb.T @ tvec.ravel()
    origin = np.array([origin_m[0], origin_m[1], 0.0])
    centre = BOARD_TO_TABLE @ centre_b + origin
    rotation = BOARD_TO_TABLE @ r_cb.T  # camera axes -> board -> paper
    if not centre[2] > 0:
        raise CalibrationError(f"{names[-1]}: the camera comes out below the table (z = {centre[2]:.3f} m): is the "
                               "board face up in the last image?")
    try:
        model = CameraModel(intrinsics, float(centre[2]), (float(centre[0]), float(centre[1])),
                            tuple(map(tuple, rotation)))
    except ValueError as e:
        raise CalibrationError(f"{names[-1]}: {e}") from None
    return Calibration(model, rms, pose_rms, tuple(len(o) for o, _ in found))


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
    import yaml

    from paperfold.provenance import atomic_write_text, provenance_record

    body = _camera_dict(cal)
    body["calibration"] = dict(settings) | {"corners_per_view": list(cal.corners)}
    body["provenance"] = provenance_record(config=settings, inputs=list(inputs), code=("paperfold.online.charuco",),
                                           kind="camera")
    body = json.loads(json.dumps(body))  # no shared objects: plain YAML, no anchors
    atomic_write_text(path, HEADER + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=110))
    return body


def _load(path: str | Path) -> dict:
    import yaml

    p = Path(path)
    try:
        d = yaml.safe_load(p.read_text())
    except OSError as e:
        raise CalibrationError(f"{p}: cannot read the camera file ({e.strerror or e})") from None
    except yaml.YAMLError as e:
        raise CalibrationError(f"{p}: not a YAML camera file ({e})") from None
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
    """The :class:`~paperfold.online.interfaces.CameraModel` of a camera file; one without a pose is refused."""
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
