"""The simulated camera at any pose: a pure renderer ``sheet state -> image`` and a :class:`Camera` around it.

The sheet is two halves (:class:`HalfSheet`), each a planar centreline with a lateral half width per
node, as the simulated robot models it (two rods, one per half, for the spin error). The camera sees the
sheet's 3D shape through its :class:`~paperfold.online.camera_model.CameraModel`: the union over both halves of
the quadrilaterals between consecutive nodes at ``(x_i, 0..±half_width_i, z_i)``, flat part and lifted part
alike (all of one colour, so what hides what does not matter), projected to the ideal pinhole image, in the
paper's colour on a table of another colour. The outline is drawn at ``supersample x supersample`` sub-pixels per pixel
with fixed-point sub-pixel vertices (``cv2.fillConvexPoly`` with ``shift``) and averaged, so an edge's
position is resolved to a small fraction of a pixel (``1 / (2 supersample)`` at worst); then a smooth
illumination (linear gradient times a vignette), optional lens distortion (``cv2.remap`` through the
camera's own distortion model) and Gaussian sensor noise. Seeded through the ``rng`` argument.

For calibration: :func:`render_plane` draws a flat picture (a ChArUco board) through the same model,
:func:`board_views` a set of calibration images, :func:`tilted_camera` and :func:`look_at` place a camera.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from paperfold.config import OnlineRenderConfig, validate_section
from paperfold.online.camera_model import CameraModel
from paperfold.online.charuco import BOARD_TO_TABLE
from paperfold.online.interfaces import Frame

__all__ = ["HalfSheet", "RenderSettings", "render", "render_plane", "board_views", "look_at", "tilted_camera",
           "coverage", "SimulatedCamera", "rectangle_halves", "diagonal_halves", "lifted_centreline"]

_SHIFT = 8  # fixed-point fraction bits of the polygon vertices (1/256 sub-pixel)


@dataclass(frozen=True)
class HalfSheet:
    """One lateral half of the sheet: its centreline nodes and half width, in the paper frame [m].

    Attributes
    ----------
    x_m, z_m : (n_nodes,) arrays
        Node positions; node 0 is the free far end ``q_0``, the last node the gripped end ``q_N``.
    half_width_m : (n_nodes,) array
        Lateral extent of this half at each node (``w/2`` for a rectangle; ``min(s, D - s)`` along the
        arc ``s`` from the far corner for a square folded along its diagonal ``D``).
    side : +1 or -1
        ``+1``: the half at ``y in [0, +half_width]``; ``-1``: ``y in [-half_width, 0]``.
    """

    x_m: np.ndarray
    z_m: np.ndarray
    half_width_m: np.ndarray
    side: int

    def __post_init__(self) -> None:
        n = len(np.ravel(self.x_m))
        for name in ("x_m", "z_m", "half_width_m"):
            v = np.asarray(getattr(self, name), dtype=float).ravel()
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ValueError(f"HalfSheet.{name} must be {n} finite values, got shape {v.shape}")
            object.__setattr__(self, name, v)
        if n < 2:
            raise ValueError("a half sheet needs at least two nodes")
        if np.any(self.half_width_m < 0):
            raise ValueError("HalfSheet.half_width_m must be >= 0")
        if self.side not in (1, -1):
            raise ValueError(f"HalfSheet.side must be +1 or -1, got {self.side!r}")

    @property
    def far_end_x_m(self) -> float:
        """``x`` of the free far end ``q_0`` [m]."""
        return float(self.x_m[0])


#: config.yaml's ``online.render`` defaults (:class:`RenderSettings`')
_RENDER = OnlineRenderConfig()


@dataclass(frozen=True)
class RenderSettings:
    """Scene and sensor of the rendered image (config.yaml ``online.render``, whose defaults are these)."""

    supersample: int = _RENDER.supersample
    noise_sigma: float = _RENDER.noise_sigma  # grey levels
    gradient: float = _RENDER.gradient  # share by which the illumination falls across the image
    gradient_deg: float = _RENDER.gradient_deg  # direction of that fall in the image (0: along +u)
    vignette: float = _RENDER.vignette  # share by which it falls at the image corners
    table_bgr: tuple[int, int, int] = _RENDER.table_bgr
    paper_bgr: tuple[int, int, int] = _RENDER.paper_bgr

    @classmethod
    def from_config(cls, online: dict | None) -> RenderSettings:
        """From config.yaml's ``online`` section's ``render`` entry (:class:`paperfold.config.OnlineRenderConfig`)."""
        r = validate_section(OnlineRenderConfig, dict((online or {}).get("render") or {}), "online.render")
        return cls(r.supersample, r.noise_sigma, r.gradient, r.gradient_deg, r.vignette,
                   tuple(int(c) for c in r.table_bgr), tuple(int(c) for c in r.paper_bgr))


# ------------------------------------------------------------------------------------------ sheet shapes
def lifted_centreline(length_m: float, lifted_m: float, slide_m: float = 0.0, turn: float = np.pi,
                      n_nodes: int = 121) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A plausible centreline for tests and figures: flat from the far end, then a circular arc.

    The sheet of length ``length_m`` has slid by ``slide_m``; its last ``lifted_m`` leave the table
    tangentially at ``q_C`` and bend on a circle through the angle ``turn`` (``pi``: a semicircle standing
    over ``q_C``; ``3 pi / 2``: folded over, the end pointing down beyond ``q_C``). Returns ``(x, z, s)``
    with node 0 the far end and ``s`` the arc length from it [m].
    """
    s = np.linspace(0.0, length_m, n_nodes)
    x = length_m + slide_m - s
    z = np.zeros_like(s)
    if lifted_m > 0:
        xc = length_m + slide_m - (length_m - lifted_m)  # lift-off point q_C
        r = lifted_m / turn
        on = s > length_m - lifted_m
        th = (s[on] - (length_m - lifted_m)) / r
        x[on] = xc - r * np.sin(th)
        z[on] = r * (1.0 - np.cos(th))
    return x, z, s


def rectangle_halves(x_m: np.ndarray, z_m: np.ndarray, width_m: float,
                     x_other_m: np.ndarray | None = None, z_other_m: np.ndarray | None = None) -> list[HalfSheet]:
    """Two halves of a rectangular sheet of width ``width_m`` (the second may have its own centreline)."""
    xo = x_m if x_other_m is None else x_other_m
    zo = z_m if z_other_m is None else z_other_m
    hw = np.full(len(np.ravel(x_m)), width_m / 2)
    return [HalfSheet(x_m, z_m, hw, +1), HalfSheet(xo, zo, np.full(len(np.ravel(xo)), width_m / 2), -1)]


def diagonal_halves(x_m: np.ndarray, z_m: np.ndarray, s_m: np.ndarray, diagonal_m: float,
                    x_other_m: np.ndarray | None = None, z_other_m: np.ndarray | None = None) -> list[HalfSheet]:
    """Two halves of a square folded along its diagonal ``D``: half width ``min(s, D - s)`` (tip at ``s = 0``)."""
    hw = np.minimum(s_m, diagonal_m - np.asarray(s_m))
    xo = x_m if x_other_m is None else x_other_m
    zo = z_m if z_other_m is None else z_other_m
    return [HalfSheet(x_m, z_m, hw, +1), HalfSheet(xo, zo, hw, -1)]


def lifted_halves(length_m: float, width_m: float, far_end: str, slide_m: float, lifted_m: float = 0.0,
                  turn: float = np.pi, spread_m: float = 0.0) -> list[HalfSheet]:
    """Both halves of a sheet slid by ``slide_m`` with a lifted part of ``lifted_m`` (:func:`lifted_centreline`);
    the ``-1`` half slid ``spread_m`` further (a spin). ``far_end``: ``edge`` (rectangle) or ``tip`` (a square
    folded along its diagonal, ``length_m`` its diagonal). For tests and benchmarks of perception."""
    x, z, s = lifted_centreline(length_m, lifted_m, slide_m, turn)
    x2, z2, _ = lifted_centreline(length_m, lifted_m, slide_m + spread_m, turn)
    if far_end == "edge":
        return rectangle_halves(x, z, width_m, x2, z2)
    return diagonal_halves(x, z, s, length_m, x2, z2)


# ------------------------------------------------------------------------------------------ rendering
@lru_cache(maxsize=8)
def _illumination(width: int, height: int, gradient: float, gradient_deg: float, vignette: float) -> np.ndarray:
    """Smooth illumination factor (H, W): a linear fall ``gradient`` across the image times a vignette."""
    u = (np.arange(width) - (width - 1) / 2) / ((width - 1) / 2)
    v = (np.arange(height) - (height - 1) / 2) / ((height - 1) / 2)
    U, V = np.meshgrid(u, v)
    a = np.deg2rad(gradient_deg)
    lin = 1.0 - gradient * 0.5 * (1.0 + (U * np.cos(a) + V * np.sin(a)) / np.hypot(1.0, 1.0))
    r2 = (U ** 2 + V ** 2) / 2.0  # 1 at the corners
    return (lin * (1.0 - vignette * r2)).astype(np.float32)


@lru_cache(maxsize=8)
def _distortion_maps(model: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """For each pixel of the distorted image, where it lies in the ideal (undistorted) pinhole image."""
    k = model.intrinsics
    U, V = np.meshgrid(np.arange(k.width, dtype=np.float64), np.arange(k.height, dtype=np.float64))
    pts = np.column_stack([U.ravel(), V.ravel()]).reshape(-1, 1, 2)
    n = cv2.undistortPoints(pts, k.matrix, k.dist_coeffs,
                            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)).reshape(-1, 2)
    mx = (k.fx * n[:, 0] + k.cx).reshape(k.height, k.width).astype(np.float32)
    my = (k.fy * n[:, 1] + k.cy).reshape(k.height, k.width).astype(np.float32)
    return mx, my


def coverage(halves: Sequence[HalfSheet], model: CameraModel, supersample: int = 4) -> np.ndarray:
    """Share of each pixel of the ideal pinhole image covered by the sheet (H, W): its 3D shape, flat and lifted
    parts alike, seen through ``model`` (:meth:`~paperfold.online.camera_model.CameraModel.project`)."""
    k = model.intrinsics
    s = int(supersample)
    hi = np.zeros((k.height * s, k.width * s), dtype=np.uint8)
    scale = float(1 << _SHIFT)
    for half in halves:
        y_out = half.side * half.half_width_m
        y_in = np.full_like(y_out, -half.side * 0.25 * model.metres_per_pixel / s)  # overlap the seam
        n = len(half.x_m)
        pts = np.concatenate([np.column_stack([half.x_m, y_in, half.z_m]),
                              np.column_stack([half.x_m, y_out, half.z_m])])
        uv = model.project(pts, distort=False)
        # sub-pixel canvas: pixel centre u -> (u + 1/2) s - 1/2
        U = ((uv[:, 0] + 0.5) * s - 0.5) * scale
        V = ((uv[:, 1] + 0.5) * s - 0.5) * scale
        Ui, Vi, Uo, Vo = U[:n], V[:n], U[n:], V[n:]
        quads = np.stack([np.column_stack([Ui[:-1], Vi[:-1]]), np.column_stack([Ui[1:], Vi[1:]]),
                          np.column_stack([Uo[1:], Vo[1:]]), np.column_stack([Uo[:-1], Vo[:-1]])], axis=1)
        quads = np.round(quads).astype(np.int32)
        for q in quads:
            cv2.fillConvexPoly(hi, q, 255, lineType=cv2.LINE_8, shift=_SHIFT)
    cov = cv2.resize(hi, (k.width, k.height), interpolation=cv2.INTER_AREA)
    return cov.astype(np.float32) / 255.0


def render(halves: Sequence[HalfSheet], camera_model: CameraModel, rng: np.random.Generator | None,
           settings: RenderSettings = RenderSettings()) -> np.ndarray:
    """The camera's image (uint8 H x W x 3, BGR) of the sheet ``halves`` on the table.

    Parameters
    ----------
    halves : sequence of HalfSheet
        The sheet (usually two halves; none: an empty table).
    camera_model : CameraModel
        Intrinsics (distortion applied when it has any) and pose above the table.
    rng : numpy Generator or None
        Source of the sensor noise (``None``: no noise).
    settings : RenderSettings
        Colours, illumination, noise, supersampling.
    """
    k = camera_model.intrinsics
    cov = coverage(halves, camera_model, settings.supersample)
    light = _illumination(k.width, k.height, float(settings.gradient), float(settings.gradient_deg),
                          float(settings.vignette))
    img = np.empty((k.height, k.width, 3), dtype=np.float32)
    for c, (t, p) in enumerate(zip(settings.table_bgr, settings.paper_bgr, strict=True)):
        img[:, :, c] = (float(t) + float(p - t) * cov) * light
    if k.distorted:
        mx, my = _distortion_maps(camera_model)
        img = cv2.remap(img, mx, my, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if rng is not None and settings.noise_sigma > 0:
        # OpenCV's generator (several times faster than numpy's normal here), seeded from ``rng``
        cv2.setRNGSeed(int(rng.integers(0, 2**31 - 1)))
        noise = np.empty_like(img)
        cv2.randn(noise, (0.0, 0.0, 0.0), (float(settings.noise_sigma),) * 3)
        img += noise
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


class SimulatedCamera:
    """A :class:`~paperfold.online.interfaces.Camera` that renders the state a simulator hands it.

    Parameters
    ----------
    state_source : callable
        ``state_source() -> Sequence[HalfSheet]``: the sheet now (the simulated robot supplies it).
    model : CameraModel
        Intrinsics and pose above the table.
    settings : RenderSettings
    seed : int
        Seed of the sensor noise (frame ``k`` of two cameras with the same seed has the same noise).
    clock : callable, optional
        ``clock() -> seconds`` for the frames' timestamps (default: ``time.monotonic``).

    ``last_halves`` keeps the state the last frame was rendered from, for logging the truth beside what
    perception made of it; a controller never reads it.
    """

    def __init__(self, state_source: Callable[[], Sequence[HalfSheet]], model: CameraModel = CameraModel(),
                 settings: RenderSettings = RenderSettings(), seed: int = 0,
                 clock: Callable[[], float] | None = None):
        self.state_source = state_source
        self.model = model
        self.settings = settings
        self.rng = np.random.default_rng(seed)
        self.clock = clock or time.monotonic
        self.last_halves: list[HalfSheet] | None = None  # what the last frame showed (the simulator's truth)

    @property
    def intrinsics(self):
        return self.model.intrinsics

    @property
    def height_m(self) -> float:
        return self.model.height_m

    @property
    def position_m(self) -> tuple[float, float]:
        return self.model.position_m

    @property
    def rotation(self):
        return self.model.rotation

    def capture(self) -> Frame:
        halves = list(self.state_source())
        self.last_halves = halves
        return Frame(render(halves, self.model, self.rng, self.settings), float(self.clock()))


def render_plane(texture: np.ndarray, texture_px_m: float, rotation: np.ndarray, origin_m: np.ndarray,
                 camera_model: CameraModel, rng: np.random.Generator | None = None, supersample: int = 4,
                 background: int = 90, noise_sigma: float = 0.0) -> np.ndarray:
    """The camera's image (uint8 H x W x 3, BGR) of a flat picture, e.g. a calibration board from
    ``cv2.aruco.CharucoBoard.generateImage``, lying anywhere in front of it.

    ``texture`` (grey, uint8) has square pixels of ``texture_px_m`` [m]; its pixel ``(row i, column j)`` is the
    picture's point ``((j + 1/2) texture_px_m, (i + 1/2) texture_px_m, 0)`` (OpenCV's board frame: ``x`` along
    the columns, ``y`` along the rows, ``z`` into the picture), which lies at ``rotation @ p + origin_m`` in the
    paper frame. Drawn by the plane's homography (``cv2.warpPerspective``) onto a canvas ``supersample`` times
    finer and averaged down (``cv2.INTER_AREA``), then the camera's distortion (``cv2.remap``) and noise.
    """
    k = camera_model.intrinsics
    s = int(supersample)
    r_cp = camera_model.matrix_r.T
    r_cb = r_cp @ np.asarray(rotation, float)
    t_cb = r_cp @ (np.asarray(origin_m, float) - camera_model.centre_m)
    a = np.array([[texture_px_m, 0.0, 0.5 * texture_px_m], [0.0, texture_px_m, 0.5 * texture_px_m], [0, 0, 1.0]])
    sup = np.array([[s, 0.0, 0.5 * s - 0.5], [0.0, s, 0.5 * s - 0.5], [0, 0, 1.0]])
    hom = sup @ k.matrix @ np.column_stack([r_cb[:, 0], r_cb[:, 1], t_cb]) @ a
    hi = cv2.warpPerspective(texture, hom, (k.width * s, k.height * s), flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=int(background))
    img = cv2.resize(hi, (k.width, k.height), interpolation=cv2.INTER_AREA).astype(np.float32)
    if k.distorted:
        mx, my = _distortion_maps(camera_model)
        img = cv2.remap(img, mx, my, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if rng is not None and noise_sigma > 0:
        img = img + rng.normal(0.0, noise_sigma, img.shape).astype(np.float32)
    grey = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    return cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)


def look_at(intrinsics, centre_m, target_m) -> CameraModel:
    """A camera at ``centre_m`` [m] whose optical axis points at ``target_m`` (paper frame), its image columns
    as near the table's ``+x`` as the axis allows."""
    c = np.asarray(centre_m, float)
    z = np.asarray(target_m, float) - c
    z /= np.linalg.norm(z)
    x = np.array([1.0, 0.0, 0.0]) - z * z[0]
    x /= np.linalg.norm(x)
    rotation = tuple(map(tuple, np.column_stack([x, np.cross(z, x), z])))
    return CameraModel(intrinsics, float(c[2]), (float(c[0]), float(c[1])), rotation)


def tilted_camera(intrinsics, tilt_deg: float, height_m: float, target_m=(0.2, 0.0), side: int = 1) -> CameraModel:
    """A camera ``height_m`` above the table, tilted ``tilt_deg`` from straight down, its optical axis through the
    table point ``target_m``: beyond the far edge (``side=+1``, on the ``+x`` side, looking back towards the
    grip) or on the grip's side (``side=-1``, looking towards ``+x``)."""
    if side not in (1, -1):
        raise ValueError(f"side must be +1 (beyond the far edge) or -1 (the grip's side), got {side!r}")
    t = np.radians(tilt_deg)
    return look_at(intrinsics, (target_m[0] + side * height_m * np.tan(t), target_m[1], height_m),
                   (target_m[0], target_m[1], 0.0))


def board_views(board, camera_model: CameraModel, origin_m: tuple[float, float], n_views: int = 10,
                rng: np.random.Generator | None = None, distance_m: float = 0.4, noise_sigma: float = 2.0,
                px_per_square: int = 40, supersample: int = 4) -> list[np.ndarray]:
    """Rendered calibration images (:func:`render_plane`) of a ChArUco ``board``
    (:class:`paperfold.online.charuco.Board`) lying on the table with its origin at ``origin_m``: ``n_views``
    views from ``distance_m`` at 20-40 deg from straight down, all round it and with the board off the image
    centre, seen with ``camera_model``'s intrinsics, then the last one from ``camera_model`` itself (the pose view)."""
    tex = board.image(px_per_square)
    origin = np.array([origin_m[0], origin_m[1], 0.0])
    mid = origin + np.array([0.5 * board.squares[0], -0.5 * board.squares[1], 0.0]) * board.square_m
    views = []
    for i in range(n_views):
        t, a = np.radians(20.0 + 20.0 * ((7 * i) % 9) / 8.0), np.radians(45.0 * i)
        c = mid + distance_m * np.array([-np.sin(t) * np.cos(a), -np.sin(t) * np.sin(a), np.cos(t)])
        off = 0.12 * distance_m * np.array([np.cos(2.3 * i), np.sin(2.3 * i), 0.0])
        views.append(look_at(camera_model.intrinsics, c, mid + off))
    views.append(camera_model)
    return [render_plane(tex, board.square_m / px_per_square, BOARD_TO_TABLE, origin, v, rng,
                         supersample=supersample, noise_sigma=noise_sigma) for v in views]
