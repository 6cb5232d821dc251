"""Perception: the far edge of the paper on the table from one camera image, at any pose (paper Sec. V-B).

A pure function, :func:`measure`: ``image -> Measurement`` (far-edge position [m], sliding ``dx`` since a
reference frame, a confidence), or a :class:`PerceptionError` that says what is wrong: never a guess.

The paper's method, with OpenCV:

1. colour segmentation: HSV threshold (``cv2.inRange``; paper = bright and unsaturated on a coloured
   table), morphological opening and closing, the largest outer contour;
2. Shi–Tomasi corners (``cv2.goodFeaturesToTrack``) of that region near its far end, refined with
   ``cv2.cornerSubPix``: the far edge's two corners (a rectangular sheet) or its tip (a square folded
   along its diagonal);
3. sub-pixel edge: on each image row of the far edge (a margin away from the corners and from the seam
   between the two halves) the edge lies where the paper's share of the pixels across it adds up to:
   ``u = u_first - 1/2 + sum_j c_j`` with ``c_j = (I_j - I_table) / (I_paper - I_table)`` clipped to
   ``[0, 1]``, the two levels read just beside the window (so a smooth illumination cancels);
4. pixels -> table through the camera's model (:class:`~paperfold.online.camera_model.CameraModel`:
   ``cv2.undistortPoints`` when the camera has distortion, then the table plane);
5. one robust straight line per half of the far edge through those points (the halves may slide apart);
   a rectangle's corner = its half's line at the corner; the tip = the intersection of its two edges.

The far edge's position is the mean ``x`` of its corners (the tip's ``x``); ``dx`` is that minus the
reference frame's. Steps 2-5 need image columns along the table's ``+x``, so the far edge is the region's
largest column: a straight-down camera's own image has them; from any other pose the far end of the region
segmented in the camera's image (step 1) is resampled onto a grid of the table through the model first
(:func:`_table_view`), and the corners are taken on the far edge's own rows (:func:`_on_far_edge`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from paperfold.config import OnlinePerceptionConfig, validate_section
from paperfold.online.camera_model import CameraModel, Intrinsics
from paperfold.online.interfaces import Frame

__all__ = ["PerceptionError", "PerceptionSettings", "Measurement", "measure", "draw_measurement", "FAR_ENDS"]

FAR_ENDS = ("edge", "tip")
#: columns per camera pixel of the table's view of a camera that does not look straight down
VIEW_OVERSAMPLING = 4
#: config.yaml's ``online.perception`` defaults (those of :class:`PerceptionSettings` it sets)
_PERCEPTION = OnlinePerceptionConfig()


class PerceptionError(RuntimeError):
    """The frame does not show a measurable far edge: the message says what was seen and what is needed."""


@dataclass(frozen=True)
class PerceptionSettings:
    """Thresholds of :func:`measure` (config.yaml ``online.perception`` sets ``hsv_lower``, ``hsv_upper``,
    ``dark_value`` and ``min_area_px``; their defaults are its).

    ``far_end``: ``"edge"`` for a rectangular sheet (two far corners), ``"tip"`` for a square folded along
    its diagonal (one far corner).
    """

    far_end: str = "edge"
    hsv_lower: tuple[int, int, int] = _PERCEPTION.hsv_lower
    hsv_upper: tuple[int, int, int] = _PERCEPTION.hsv_upper
    dark_value: float = _PERCEPTION.dark_value  # mean HSV value below which a frame is dark
    min_area_px: int = _PERCEPTION.min_area_px  # smallest paper region [px]
    roi_px: int = 90  # depth of the far-end region searched [px]
    far_corner_px: float = 25.0  # a far corner lies within this of the region's far end [px]
    margin_px: int = 4  # rows left out next to a corner or the seam [px]
    tip_rows_px: int = 45  # rows of each tip edge used [px]
    window_px: int = 3  # half width of the sub-pixel window across the edge [px]
    level_px: int = 3  # pixels beside the window that give the paper's and the table's levels
    min_rows: int = 8  # fewest edge rows per half

    def __post_init__(self) -> None:
        if self.far_end not in FAR_ENDS:
            raise ValueError(f"far_end must be one of {FAR_ENDS}, got {self.far_end!r}")

    @classmethod
    def from_config(cls, online: dict | None, far_end: str = "edge") -> PerceptionSettings:
        """From config.yaml's ``online`` section: its ``perception`` entry
        (:class:`paperfold.config.OnlinePerceptionConfig`, with its defaults), and ``far_end``."""
        p = validate_section(OnlinePerceptionConfig, dict((online or {}).get("perception") or {}), "online.perception")
        return cls(far_end, tuple(int(c) for c in p.hsv_lower), tuple(int(c) for c in p.hsv_upper), float(p.dark_value),
                   int(p.min_area_px))


@dataclass(frozen=True)
class Measurement:
    """What one frame says about the far edge (table coordinates of the paper frame, metres).

    Attributes
    ----------
    far_edge_x_m : float
        Mean ``x`` of the far corners (the tip's ``x``).
    corners_m : (k, 2) array
        The far corners ``(x, y)``, ``y`` descending (two for an edge, one for a tip).
    half_x_m : tuple of float
        Far end ``x`` of each half, in the order of ``corners_m`` (the tip: its ``x`` twice).
    dx_m : float
        ``far_edge_x_m`` minus the reference frame's (0 without a reference): the sliding since then.
    confidence : float
        In ``(0, 1]``: share of the edge rows the line fits kept, damped by their scatter
        (``1 / (1 + (rms / 0.25 px)^2)``).
    residual_px : float
        RMS distance of the kept edge points from their lines [px].
    n_points : int
        Edge points the lines were fitted to.
    far_end : str
    timestamp : float or None
        The frame's timestamp [s] where known.
    """

    far_edge_x_m: float
    corners_m: np.ndarray
    half_x_m: tuple[float, ...]
    dx_m: float
    confidence: float
    residual_px: float
    n_points: int
    far_end: str
    timestamp: float | None = None

    def relative_to(self, reference: Measurement | None) -> Measurement:
        """This measurement with ``dx_m`` measured from ``reference`` (itself: 0)."""
        if reference is None:
            return replace(self, dx_m=0.0)
        return replace(self, dx_m=self.far_edge_x_m - reference.far_edge_x_m)


def _robust_line(y: np.ndarray, x: np.ndarray, scale: float) -> tuple[float, float, np.ndarray]:
    """``x = a + b y`` by least squares, again after dropping points off by more than 4 robust sigmas
    (``scale``: metres per pixel)."""
    A = np.column_stack([np.ones_like(y), y - y.mean()])
    coef = np.linalg.lstsq(A, x, rcond=None)[0]
    r = x - A @ coef
    mad = 1.4826 * np.median(np.abs(r - np.median(r)))
    tol = max(4.0 * mad, 0.3 * scale)  # not below 0.3 px: a rasterised edge's own ripple
    keep = np.abs(r) <= tol
    if keep.sum() >= 3 and not keep.all():
        coef = np.linalg.lstsq(A[keep], x[keep], rcond=None)[0]
        r = x - A @ coef
        keep = np.abs(r) <= tol
    b = float(coef[1])
    return float(coef[0] - b * y.mean()), b, keep


def measure(image: np.ndarray | Frame, camera_model: CameraModel, settings: PerceptionSettings = PerceptionSettings(),
            reference: Measurement | None = None) -> Measurement:
    """The far edge of the paper in one camera image (see the module docstring for the method).

    Parameters
    ----------
    image : (H, W, 3) uint8 BGR array or Frame
    camera_model : CameraModel
        Intrinsics (resolution must match the image) and pose above the table.
    settings : PerceptionSettings
        Thresholds, and whether the far end is an ``edge`` or a ``tip``.
    reference : Measurement, optional
        The frame ``dx_m`` is measured from (usually the first one, before any motion).

    Raises
    ------
    PerceptionError
        A dark frame, no paper-coloured region of the least size, a paper cut off by the image border
        at its far edge, far corners not found, too few edge rows.
    """
    timestamp = None
    if isinstance(image, Frame):
        timestamp = image.timestamp
        image = image.image
    k = camera_model.intrinsics
    if not (isinstance(image, np.ndarray) and image.dtype == np.uint8 and image.shape == (k.height, k.width, 3)):
        got = f"{image.dtype} {image.shape}" if isinstance(image, np.ndarray) else type(image).__name__
        raise PerceptionError(f"expected a uint8 {k.height} x {k.width} x 3 BGR image (the camera's resolution), "
                              f"got {got}")
    s = settings
    mask, contour = _segment(image, s)
    if camera_model.straight_down:
        view_image, view_mask, view_contour, view = image, mask, contour, camera_model
    else:
        view_image, view_mask, view_contour, view = _table_view(image, mask, contour, camera_model, s)
    m = _far_edge(view_image, view_mask, view_contour, view, s, timestamp)
    return m.relative_to(reference) if reference is not None else m


def _segment(image: np.ndarray, s: PerceptionSettings) -> tuple[np.ndarray, np.ndarray]:
    """Step 1 in the camera's image: the paper's mask (HSV threshold, opening, closing) and its largest outer
    contour (``(n, 1, 2)`` pixels)."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    v_mean = cv2.mean(hsv)[2]
    if v_mean < s.dark_value:
        raise PerceptionError(f"the frame is dark: mean brightness {v_mean:.1f} of 255 (at least {s.dark_value:g} "
                              "needed); check the lighting, the exposure and that the lens is uncovered")
    mask = cv2.inRange(hsv, np.array(s.hsv_lower, np.uint8), np.array(s.hsv_upper, np.uint8))
    kernel = np.ones((3, 3), np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    areas = [cv2.contourArea(c) for c in contours]
    if not contours or max(areas) < s.min_area_px:
        biggest = max(areas) if areas else 0.0
        raise PerceptionError(f"no paper in the frame: the largest paper-coloured region (HSV {s.hsv_lower}.."
                              f"{s.hsv_upper}) has {biggest:.0f} px, at least {s.min_area_px} needed")
    return mask, contours[int(np.argmax(areas))]


def _table_view(image: np.ndarray, mask: np.ndarray, contour: np.ndarray, model: CameraModel,
                s: PerceptionSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray, CameraModel]:
    """The far end of the paper seen from any pose, resampled onto a grid of the table: the image and the mask
    of the paper (found in the camera's image) at the table points of a virtual straight-down camera (columns
    along ``+x``, rows along ``-y``) whose rows are the camera's own footprint at the far end apart and whose
    columns :data:`VIEW_OVERSAMPLING` times closer (so the sum of the paper's shares across the edge, step 3,
    integrates the resampled profile instead of sampling it at a phase that changes with the sliding). Each grid
    point is looked up in the camera's image through the model (``table_to_pixel``: the plane's homography and
    the lens distortion; ``cv2.remap``), so the far edge's rows, corners and lines of step 2-5 are table
    coordinates. Returns that view's image, mask, the mask's largest contour and the virtual camera."""
    k = model.intrinsics
    H, W = k.height, k.width
    pts = contour.reshape(-1, 2).astype(float)
    xy = model.pixel_to_table(pts[:, 0], pts[:, 1])
    ok = np.all(np.isfinite(xy), axis=1)
    if not ok.any():
        raise PerceptionError("the paper-coloured region lies above the table's horizon in this camera's view")
    x_far = float(xy[ok, 0].max())
    y_at = float(xy[ok, 1][np.argmax(xy[ok, 0])])
    step = model.footprint_m(x_far, y_at)
    depth = (s.roi_px + 30) * step
    on_border = (pts[:, 0] <= 0) | (pts[:, 0] >= W - 1) | (pts[:, 1] <= 0) | (pts[:, 1] >= H - 1)
    if np.any(on_border & ok & (xy[:, 0] > x_far - depth)) or np.any(on_border & ~ok):
        raise PerceptionError(f"the paper is cut off by the image border near its far end (x = {x_far:.3f} m on "
                              "the table); move the camera or widen its view so the far edge is inside the image")
    near = ok & (xy[:, 0] >= x_far - depth)
    y_lo, y_hi = float(xy[near, 1].min()) - 12 * step, float(xy[near, 1].max()) + 12 * step
    x0 = x_far - depth
    q = VIEW_OVERSAMPLING
    cols = q * (int(np.ceil(depth / step)) + s.window_px + s.level_px + 20)
    rows = int(np.ceil((y_hi - y_lo) / step)) + 1
    f = 1000.0  # the virtual camera: pixel (j, i) sees the table point (x0 + j step / q, y_hi - i step)
    view = CameraModel(Intrinsics(max(cols, 16), max(rows, 16), q * f, f, 0.0, 0.0), step * f, (x0, y_hi))
    jj, ii = np.meshgrid(np.arange(view.intrinsics.width, dtype=float), np.arange(view.intrinsics.height, dtype=float))
    uv = model.table_to_pixel(x0 + jj.ravel() * (step / q), y_hi - ii.ravel() * step)
    mx = uv[:, 0].reshape(jj.shape).astype(np.float32)
    my = uv[:, 1].reshape(jj.shape).astype(np.float32)
    view_image = cv2.remap(image, mx, my, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    view_mask = cv2.remap(mask, mx, my, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                          borderValue=0)
    view_mask = np.where(view_mask >= 128, 255, 0).astype(np.uint8)
    contours, _ = cv2.findContours(view_mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise PerceptionError("no paper at the far end in the table's view of the frame")
    areas = [cv2.contourArea(c) for c in contours]
    return view_image, view_mask, contours[int(np.argmax(areas))], view


def _on_far_edge(region: np.ndarray, corners: np.ndarray, jump: float) -> np.ndarray:
    """The corners on the rows of the far edge: from the row that reaches furthest, the rows on either side whose
    last paper column moves by at most ``jump`` from row to row (a straight or gently skewed edge, the step where
    the two halves slid apart), up to where the paper ends or its last column jumps back. From a tilted camera a
    lifted part of the sheet, nearer the camera, maps onto the table wider than the sheet and close behind the far
    edge; its outline's corners are then off these rows."""
    has = region.any(axis=1)
    last = np.where(has, region.shape[1] - 1 - np.argmax(region[:, ::-1] > 0, axis=1), -(10 ** 6))
    lo = hi = int(np.argmax(last))
    while lo > 0 and has[lo - 1] and abs(int(last[lo - 1]) - int(last[lo])) <= jump:
        lo -= 1
    while hi < len(last) - 1 and has[hi + 1] and abs(int(last[hi + 1]) - int(last[hi])) <= jump:
        hi += 1
    return corners[(corners[:, 1] >= lo - 3) & (corners[:, 1] <= hi + 3)]


def _far_edge(image: np.ndarray, mask: np.ndarray, contour: np.ndarray, camera_model: CameraModel,
              s: PerceptionSettings, timestamp: float | None) -> Measurement:
    """Steps 2-5 on an image whose columns run along the table's ``+x`` (a straight-down camera's own, or the
    table's view of any other pose, :func:`_table_view`, whose columns are ``fx / fy`` times finer than its rows:
    the settings across the edge, in pixels, scale by that)."""
    k = camera_model.intrinsics
    q = int(round(k.fx / k.fy))
    if q > 1:
        s = replace(s, roi_px=s.roi_px * q, far_corner_px=s.far_corner_px * q, window_px=s.window_px * q,
                    level_px=s.level_px * q)
    H, W = k.height, k.width
    pts = contour.reshape(-1, 2)
    u_far = int(pts[:, 0].max())
    on_border = (pts[:, 0] <= 0) | (pts[:, 0] >= W - 1) | (pts[:, 1] <= 0) | (pts[:, 1] >= H - 1)
    near_far = pts[:, 0] > u_far - s.roi_px
    if u_far >= W - 1 - (s.window_px + s.level_px) or np.any(on_border & near_far):
        raise PerceptionError(f"the paper is cut off by the image border at its far edge (its far end reaches "
                              f"column {u_far} of {W}); move the camera or widen its view so the far edge is "
                              "inside the image")

    # the far-end region, as a crop
    u0 = max(u_far - s.roi_px, 0)
    u1 = min(u_far + s.window_px + s.level_px + 2, W)
    v_near = pts[pts[:, 0] >= u0, 1]
    v0, v1 = max(int(v_near.min()) - 8, 0), min(int(v_near.max()) + 9, H)
    region = np.zeros((v1 - v0, u1 - u0), np.uint8)  # crop coordinates from here on: (u - u0, v - v0)
    cv2.drawContours(region, [contour], -1, 255, thickness=cv2.FILLED, offset=(-u0, -v0))
    gray = cv2.cvtColor(np.ascontiguousarray(image[v0:v1, u0:u1]), cv2.COLOR_BGR2GRAY)
    corners = cv2.goodFeaturesToTrack(region, maxCorners=20, qualityLevel=0.05, minDistance=8, blockSize=5)
    if corners is None:
        raise PerceptionError("no corners of the paper found at its far end (Shi-Tomasi); is the far edge in view?")
    corners = cv2.cornerSubPix(gray, corners.astype(np.float32), (4, 4), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)).reshape(-1, 2)
    far = corners[corners[:, 0] >= (u_far - u0) - s.far_corner_px]
    if q > 1 and len(far):  # a tilted camera's view: drop corners off the far edge's own run of rows
        far = _on_far_edge(region, far, 4 * q)
    if s.far_end == "edge":
        if len(far) < 2 or far[:, 1].max() - far[:, 1].min() < 4 * s.margin_px + 2 * s.min_rows:
            raise PerceptionError(f"expected the two corners of the far edge, found {len(far)} corner(s) within "
                                  f"{s.far_corner_px:g} px of the far end; is the sheet rectangular "
                                  "(else far_end='tip')?")
        c_top, c_bot = far[np.argmin(far[:, 1])], far[np.argmax(far[:, 1])]
        v_mid = 0.5 * (c_top[1] + c_bot[1])
        v_a = np.arange(int(np.ceil(c_top[1])) + s.margin_px, int(np.floor(v_mid)) - s.margin_px + 1)
        v_b = np.arange(int(np.ceil(v_mid)) + s.margin_px, int(np.floor(c_bot[1])) - s.margin_px + 1)
        groups = [v_a, v_b]
    else:
        if len(far) < 1:
            raise PerceptionError("no tip found at the far end (Shi-Tomasi); is the sheet folded along its diagonal?")
        c_tip = far[np.argmax(far[:, 0])]
        vt = c_tip[1]
        groups = [np.arange(int(np.ceil(vt - s.tip_rows_px)), int(np.floor(vt)) - s.margin_px + 1),
                  np.arange(int(np.ceil(vt)) + s.margin_px, int(np.floor(vt + s.tip_rows_px)) + 1)]
    groups = [g[(g >= 0) & (g < region.shape[0])] for g in groups]

    # sub-pixel far-edge crossing on each row
    wk, lv = s.window_px, s.level_px
    g32 = gray.astype(np.float32)
    cols = region.shape[1]
    lines, n_pts, res2, n_rows = [], 0, 0.0, 0
    scale = camera_model.height_m / camera_model.intrinsics.fy  # a row's pitch: the camera's pixel on the table
    for rows in groups:
        sub = region[rows] > 0
        has = sub.any(axis=1)
        last = cols - 1 - np.argmax(sub[:, ::-1], axis=1)
        ok = has & (last - wk - lv >= 0) & (last + wk + lv < cols)
        rows, last = rows[ok], last[ok]
        if len(rows) < s.min_rows:
            raise PerceptionError(f"too few rows of the far edge to fit ({len(rows)}, at least {s.min_rows} needed "
                                  "per half); the far edge is too short, cut off or ragged in this frame")
        j = last[:, None] + np.arange(-wk, wk + 1)[None, :]
        paper = g32[rows[:, None], last[:, None] - wk - np.arange(1, lv + 1)[None, :]].mean(axis=1)
        table = g32[rows[:, None], last[:, None] + wk + np.arange(1, lv + 1)[None, :]].mean(axis=1)
        contrast = paper - table
        good = contrast > 20.0
        c = np.clip((g32[rows[:, None], j] - table[:, None]) / np.where(good, contrast, 1.0)[:, None], 0.0, 1.0)
        u_edge = (last - wk - 0.5) + c.sum(axis=1)
        rows, u_edge = rows[good], u_edge[good]
        if len(rows) < s.min_rows:
            raise PerceptionError(f"the far edge has too little contrast ({int(good.sum())} rows with paper - table "
                                  f"> 20 grey levels, at least {s.min_rows} needed)")
        xy = camera_model.pixel_to_table(u_edge + u0, rows + float(v0))
        a, b, keep = _robust_line(xy[:, 1], xy[:, 0], scale)
        r = xy[keep, 0] - (a + b * xy[keep, 1])
        lines.append((a, b))
        n_pts += int(keep.sum())
        n_rows += len(rows)
        res2 += float(np.sum((r / scale) ** 2))
    rms = float(np.sqrt(res2 / max(n_pts, 1)))
    confidence = (n_pts / max(n_rows, 1)) / (1.0 + (rms / 0.25) ** 2)

    if s.far_end == "edge":
        cxy = camera_model.pixel_to_table(np.array([c_top[0], c_bot[0]]) + u0, np.array([c_top[1], c_bot[1]]) + v0)
        xs = [a + b * y for (a, b), y in zip(lines, cxy[:, 1], strict=True)]
        corners_m = np.column_stack([xs, cxy[:, 1]])
        half_x = (float(xs[0]), float(xs[1]))
    else:
        (a1, b1), (a2, b2) = lines
        if abs(b1 - b2) < 0.2:
            raise PerceptionError(f"the tip's two edges are nearly parallel (slopes {b1:.3f}, {b2:.3f}); "
                                  "is the sheet folded along its diagonal (else far_end='edge')?")
        y = (a2 - a1) / (b1 - b2)
        x = a1 + b1 * y
        corners_m = np.array([[x, y]])
        half_x = (float(x), float(x))
    if len(corners_m) == 2 and corners_m[1, 1] > corners_m[0, 1]:
        corners_m, half_x = corners_m[::-1], half_x[::-1]
    return Measurement(float(np.mean(corners_m[:, 0])), corners_m, half_x, 0.0, float(confidence), rms, n_pts,
                       s.far_end, timestamp)


def _vertical_line(camera_model: CameraModel, x_m: float, n: int = 48) -> np.ndarray:
    """Pixels of the table line ``x = x_m`` across the whole view (a polyline: distortion bends it)."""
    k = camera_model.intrinsics
    ys = camera_model.pixel_to_table(np.full(2, k.cx), np.array([-0.5, k.height - 0.5]))[:, 1]
    y = np.linspace(ys.min(), ys.max(), n)
    return camera_model.table_to_pixel(np.full(n, x_m), y)


def draw_measurement(image: np.ndarray, measurement: Measurement | None, camera_model: CameraModel,
                     desired_x_m: float | None = None, crease_x_m: float | None = None) -> np.ndarray:
    """A copy of ``image`` with the paper's Fig. 7 overlay: the detected far edge and corners (red), the
    desired end-effector line ``x = desired_x_m`` (solid green) and the crease ``x = crease_x_m`` (dashed blue)."""
    out = np.ascontiguousarray(image).copy()
    sh = 4  # fixed-point bits of the drawn coordinates

    def fx(p: np.ndarray) -> np.ndarray:
        return np.round(np.asarray(p) * (1 << sh)).astype(np.int32)

    if desired_x_m is not None:
        cv2.polylines(out, [fx(_vertical_line(camera_model, desired_x_m))], False, (0, 200, 0), 2, cv2.LINE_AA, sh)
    if crease_x_m is not None:
        pts = _vertical_line(camera_model, crease_x_m, 96)
        for a in range(0, len(pts) - 1, 4):  # dashes
            cv2.polylines(out, [fx(pts[a:a + 3])], False, (255, 80, 0), 2, cv2.LINE_AA, sh)
    if measurement is not None:
        c = measurement.corners_m
        if len(c) == 2:
            y = np.linspace(c[0, 1], c[1, 1], 24)
            x = np.interp(y, [c[1, 1], c[0, 1]], [c[1, 0], c[0, 0]])
            cv2.polylines(out, [fx(camera_model.table_to_pixel(x, y))], False, (0, 0, 255), 1, cv2.LINE_AA, sh)
        for u, v in camera_model.table_to_pixel(c[:, 0], c[:, 1]):
            cv2.circle(out, (int(round(u * (1 << sh))), int(round(v * (1 << sh)))), 5 << sh, (0, 0, 255), 1,
                       cv2.LINE_AA, sh)
        cv2.putText(out, f"dx = {1e3 * measurement.dx_m:+.2f} mm  conf {measurement.confidence:.2f}", (10, 22),
                    cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 255), 1, cv2.LINE_AA)
    return out
