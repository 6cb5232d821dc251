"""The camera's calibration from a printed ChArUco board.

With OpenCV's own tools: ``cv2.aruco.CharucoBoard`` and ``CharucoDetector`` find the board's inner corners in
each image, ``cv2.calibrateCamera`` estimates the intrinsics and the distortion ``(k1, k2, p1, p2, k3)`` from
all views (or they come from an earlier camera file), and ``cv2.solvePnP`` (refined by
``cv2.solvePnPRefineLM``) gives the camera's pose from the last view, in which the board lies flat, face up, on
the table: the origin of its OpenCV board frame (the outer corner of its first square, top-left in
``generateImage``) at ``(X, Y)`` of the paper frame and its ``x`` along the table's ``+x``. OpenCV's board frame
has ``z`` into the board, so the board's ``y`` is the table's ``-y``: a board point ``b`` lies at
``(X, Y, 0) + diag(1, -1, -1) b``.

What it finds, a :class:`~paperfold.online.camera_model.Calibration`, goes into the camera file (``camera.yaml``)
of :mod:`paperfold.online.camera_model` (:func:`~paperfold.online.camera_model.write_camera`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from paperfold.online.camera_model import Calibration, CalibrationError, CameraModel, Intrinsics

__all__ = ["Board", "calibrate", "detect_corners", "BOARD_TO_TABLE", "MAX_REPROJECTION_PX", "MIN_CORNERS"]

#: rotation from OpenCV's board frame to the paper frame of a board lying face up, its x along the table's +x
BOARD_TO_TABLE = np.diag([1.0, -1.0, -1.0])
#: the calibration is refused above this RMS reprojection error [px]
MAX_REPROJECTION_PX = 1.0
#: fewest board corners a view must show
MIN_CORNERS = 6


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
