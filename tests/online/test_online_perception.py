"""The simulated camera and perception, tested against each other with the renderer's truth.

The renderer draws the sheet's 3D shape as the camera sees it; perception must give the far edge's sliding to
the issue's figures (median |dx error| <= 0.3 mm, worst <= 1 mm at 640 x 480) over 0-50 mm of sliding, the
four papers' sizes and lifted shapes, with noise, uneven light and (where asked) lens distortion, and must
refuse a frame it cannot read.
"""

import numpy as np
import pytest

from paperfold.online.camera import (
    RenderSettings,
    SimulatedCamera,
    coverage,
    lifted_centreline,
    lifted_halves,
    rectangle_halves,
    render,
)
from paperfold.online.camera_model import CameraModel, Intrinsics
from paperfold.online.interfaces import Camera, Frame
from paperfold.online.perception import PerceptionError, PerceptionSettings, draw_measurement, measure

DISTORTION = (0.06, -0.12, 0.0005, -0.0004, 0.04)  # config.yaml's
PAPERS = {  # length, width [m], far end, lifted shapes (lifted length [m], turn [rad])
    "A4": (0.297, 0.210, "edge"),
    "US": (0.2794, 0.2159, "edge"),
    "CB": (0.2794, 0.2159, "edge"),
    "OR": (0.3677, 0.3677, "tip"),
}
SHAPES = [(0.0, np.pi), (0.06, 0.5 * np.pi), (0.12, np.pi), (0.18, 1.4 * np.pi)]


def model(distort: bool = False) -> CameraModel:
    return CameraModel(Intrinsics(distortion=DISTORTION if distort else (0.0,) * 5))


def sheet(paper: str, slide: float, lifted: float = 0.0, turn: float = np.pi, spread: float = 0.0):
    """Both halves; the ``-1`` half slid ``spread`` further than the ``+1`` half (a spin)."""
    length, width, far_end = PAPERS[paper][:3]
    return lifted_halves(length, width, far_end, slide, lifted, turn, spread)


def true_dx(halves, paper: str) -> float:
    return float(np.mean([h.far_end_x_m for h in halves])) - PAPERS[paper][0]


# ---------------------------------------------------------------------------------------------- renderer
def _projected_area_px(halves, m: CameraModel) -> float:
    """Area [px] of the union of the sheet's quads projected by the pinhole formula (shapely's union)."""
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    polys = []
    for h in halves:
        for i in range(len(h.x_m) - 1):
            corners = [(h.x_m[i], 0.0, h.z_m[i]), (h.x_m[i + 1], 0.0, h.z_m[i + 1]),
                       (h.x_m[i + 1], h.side * h.half_width_m[i + 1], h.z_m[i + 1]),
                       (h.x_m[i], h.side * h.half_width_m[i], h.z_m[i])]
            pc = m.camera_coordinates(np.array(corners))
            k = m.intrinsics
            polys.append(Polygon(np.column_stack([k.fx * pc[:, 0] / pc[:, 2], k.fy * pc[:, 1] / pc[:, 2]])))
    return unary_union(polys).area


def test_coverage_is_the_perspective_view_of_the_sheet():
    m = model()
    mpp = m.metres_per_pixel
    length, width, _ = PAPERS["A4"]
    flat = coverage(sheet("A4", 0.0), m)
    assert flat.sum() * mpp ** 2 == pytest.approx(length * width, rel=0.005)
    # far edge: the paper's share summed along a row ends at the edge's column to a fraction of a pixel
    u_edge = m.table_to_pixel(np.array([length]), np.array([0.05]))[0]
    u_start = m.table_to_pixel(np.array([0.0]), np.array([0.05]))[0]
    row = int(round(u_edge[1]))
    assert abs(flat[row].sum() - (u_edge[0] - u_start[0])) < 0.3
    # a semicircle lifted off the table, seen from 0.6 m: larger than its vertical footprint (it is nearer the
    # camera), the area of its perspective outline
    lifted = 0.12
    x, z, _ = lifted_centreline(length, lifted, 0.0, np.pi)
    halves = rectangle_halves(x, z, width)
    cov = coverage(halves, m)
    r = lifted / np.pi
    assert cov.sum() * mpp ** 2 > (length - lifted + r) * width * 1.01
    assert cov.sum() == pytest.approx(_projected_area_px(halves, m), rel=0.005)
    # a tilted camera (30 deg about the table's y axis, behind the grip): the same sheet's outline, lifted part
    # included, through the same model
    tilted = tilted_model(30.0, 0.7)
    assert coverage(halves, tilted).sum() == pytest.approx(_projected_area_px(halves, tilted), rel=0.005)
    # a flat sheet seen tilted: its outline's area is the table area times the local pixel density
    flat_t = coverage(sheet("A4", 0.0), tilted)
    assert flat_t.sum() == pytest.approx(_projected_area_px(sheet("A4", 0.0), tilted), rel=0.005)


def tilted_model(tilt_deg: float, height_m: float, distort: bool = False) -> CameraModel:
    """A camera ``height_m`` above the table, on the ``-x`` side, tilted ``tilt_deg`` towards ``+x`` so that its
    optical axis meets the table at ``x = 0.2`` m (image columns still along ``+x``)."""
    t = np.radians(tilt_deg)
    # camera axes in the paper frame: x_c along (cos t, 0, sin t), y_c = -y, z_c (optical axis) (sin t, 0, -cos t)
    r = np.array([[np.cos(t), 0.0, np.sin(t)], [0.0, -1.0, 0.0], [np.sin(t), 0.0, -np.cos(t)]])
    xc = 0.2 - height_m * np.tan(t)
    return CameraModel(Intrinsics(distortion=DISTORTION if distort else (0.0,) * 5), height_m, (xc, 0.0),
                       tuple(map(tuple, r)))


def test_render_is_seeded_and_noisy_as_set():
    m, halves = model(), sheet("A4", 0.01, 0.1)
    a = render(halves, m, np.random.default_rng(5))
    b = render(halves, m, np.random.default_rng(5))
    c = render(halves, m, np.random.default_rng(6))
    assert a.shape == (480, 640, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    clean = render(halves, m, None, RenderSettings(noise_sigma=0.0))
    noise = a.astype(float) - clean
    assert noise.std() == pytest.approx(2.0, rel=0.1)  # config's 2 grey levels (rounding adds a little)
    lit = render(halves, m, None, RenderSettings(noise_sigma=0.0, vignette=0.0, gradient=0.0))
    assert lit[5, 5, 0] == 70 and clean[5, 5, 0] < 60  # the vignette darkens the corner
    table, paper = clean[20, 600].astype(float), clean[240, 320].astype(float)
    assert paper.min() > 150 and table.max() < 90


def test_simulated_camera_is_a_camera():
    state = {"slide": 0.0}
    times = iter([1.0, 2.5])
    cam = SimulatedCamera(lambda: sheet("A4", state["slide"]), model(), seed=1, clock=lambda: next(times))
    assert isinstance(cam, Camera) and cam.height_m == 0.6 and cam.intrinsics.width == 640
    f0 = cam.capture()
    state["slide"] = 0.02
    f1 = cam.capture()
    assert isinstance(f0, Frame) and (f0.timestamp, f1.timestamp) == (1.0, 2.5)
    m = CameraModel.of(cam)
    d = measure(f1, m, reference=measure(f0, m))
    assert d.dx_m == pytest.approx(0.02, abs=3e-4) and d.timestamp == 2.5
    assert cam.last_halves[0].far_end_x_m == pytest.approx(0.297 + 0.02)  # the truth of the last frame


def test_pixel_table_round_trip_with_distortion():
    m = model(distort=True)
    x, y = np.array([0.0, 0.3, 0.45, -0.05]), np.array([0.0, 0.1, -0.2, 0.15])
    uv = m.table_to_pixel(x, y)
    assert np.allclose(m.pixel_to_table(uv[:, 0], uv[:, 1]), np.column_stack([x, y]), atol=1e-7)
    assert np.max(np.abs(uv - model().table_to_pixel(x, y))) > 1.5  # the distortion is not negligible


# ---------------------------------------------------------------------------------------------- accuracy
@pytest.mark.parametrize("paper", list(PAPERS))
@pytest.mark.parametrize("distort", [False, True])
def test_sliding_accuracy(paper, distort):
    m = model(distort)
    rng = np.random.default_rng([list(PAPERS).index(paper), int(distort)])
    st = PerceptionSettings(far_end=PAPERS[paper][2])
    ref = measure(render(sheet(paper, 0.0), m, rng), m, st)
    errors, confidences = [], []
    for k, slide in enumerate(np.linspace(0.0, 0.05, 11)):
        for j, (lifted, turn) in enumerate(SHAPES):
            halves = sheet(paper, slide, lifted, turn, spread=0.003 * ((k + j) % 3 - 1))
            got = measure(render(halves, m, rng), m, st, reference=ref)
            errors.append(got.dx_m - true_dx(halves, paper))
            confidences.append(got.confidence)
            assert got.corners_m.shape == ((2, 2) if st.far_end == "edge" else (1, 2))
    err = np.abs(errors) * 1e3
    assert np.median(err) <= 0.3 and err.max() <= 1.0, (np.median(err), err.max())
    assert min(confidences) > 0.5


def test_halves_sliding_apart_are_told_apart():
    m = model()
    ref = measure(render(sheet("A4", 0.0), m, None), m)
    got = measure(render(sheet("A4", 0.01, 0.1, spread=0.004), m, np.random.default_rng(2)), m, reference=ref)
    assert got.corners_m[0, 1] > 0 > got.corners_m[1, 1]  # +y corner first
    assert got.half_x_m[0] == pytest.approx(0.297 + 0.01, abs=3e-4)
    assert got.half_x_m[1] == pytest.approx(0.297 + 0.014, abs=3e-4)
    assert got.dx_m == pytest.approx(0.012, abs=3e-4)


# ---------------------------------------------------------------------------------------------- refusals
def test_refuses_a_frame_without_paper():
    m = model()
    with pytest.raises(PerceptionError, match="no paper in the frame"):
        measure(render([], m, np.random.default_rng(0)), m)


def test_refuses_a_dark_frame():
    m = model()
    dark = render(sheet("A4", 0.0), m, np.random.default_rng(0), RenderSettings(table_bgr=(0, 0, 0),
                                                                                 paper_bgr=(3, 3, 3)))
    with pytest.raises(PerceptionError, match="the frame is dark"):
        measure(dark, m)
    with pytest.raises(PerceptionError, match="the frame is dark"):
        measure(np.zeros((480, 640, 3), np.uint8), m)


def test_refuses_a_paper_cut_off_at_its_far_edge():
    # camera over the grip: the far edge (x = 0.297 + 0.04 m) lies beyond the image's right border
    m = CameraModel(position_m=(0.0, 0.0))
    with pytest.raises(PerceptionError, match="cut off by the image border at its far edge"):
        measure(render(sheet("A4", 0.04), m, np.random.default_rng(0)), m)
    # camera shifted sideways: a far corner leaves the image at the top
    m = CameraModel(position_m=(0.2, -0.15))
    with pytest.raises(PerceptionError, match="cut off by the image border at its far edge"):
        measure(render(sheet("US", 0.0), m, np.random.default_rng(0)), m)


def test_refuses_a_wrong_image():
    m = model()
    with pytest.raises(PerceptionError, match="uint8 480 x 640 x 3"):
        measure(np.zeros((240, 320, 3), np.uint8), m)
    with pytest.raises(ValueError, match="uint8 H x W x 3"):
        Frame(np.zeros((480, 640), np.uint8), 0.0)


def test_config_online_section_matches_the_package_defaults():
    from pathlib import Path

    import yaml

    from paperfold.online.mpc import MPCSettings

    cfg = yaml.safe_load((Path(__file__).resolve().parents[2] / "config.yaml").read_text())
    online = cfg["online"]
    assert CameraModel.from_config(online) == CameraModel()  # distort: false
    distorted = CameraModel.from_config({"camera": {**online["camera"], "distort": True}})
    assert distorted.intrinsics.distortion == DISTORTION
    assert RenderSettings.from_config(online) == RenderSettings()
    assert PerceptionSettings.from_config(online) == PerceptionSettings()
    assert MPCSettings.from_config(cfg) == MPCSettings()


def test_draw_measurement_marks_the_edge_and_the_lines():
    m = model()
    img = render(sheet("A4", 0.01), m, np.random.default_rng(0))
    got = measure(img, m)
    out = draw_measurement(img, got, m, desired_x_m=0.287, crease_x_m=0.15)
    assert out.shape == img.shape and not np.array_equal(out, img) and np.array_equal(img, render(
        sheet("A4", 0.01), m, np.random.default_rng(0)))  # a copy: the frame is untouched
    u_green = int(round(m.table_to_pixel(np.array([0.287]), np.array([0.0]))[0, 0]))
    assert out[5, u_green - 1:u_green + 2, 1].max() > 150 and out[5, u_green - 1:u_green + 2, 0].max() < 120


def test_a_sheet_cut_off_at_its_gripped_end_is_still_measured():
    m = CameraModel(position_m=(0.34, 0.0))  # the image's left border lies at x = 0.03 m: the grip side is cut
    assert m.pixel_to_table(np.array([-0.5]), np.array([0.0]))[0, 0] > 0.02
    rng = np.random.default_rng(9)
    ref = measure(render(sheet("A4", 0.0), m, rng), m)
    got = measure(render(sheet("A4", 0.03, 0.12), m, rng), m, reference=ref)
    assert got.dx_m == pytest.approx(0.03, abs=3e-4)


def test_a_tilted_camera_on_the_grip_side_sees_the_lifted_part_over_the_far_end():
    """From the grip's side a standing semicircle (18 cm of US Letter lifted, 11 cm tall) maps onto the table
    wider than the sheet, close behind its far edge, with corners of its own within reach of the far end:
    perception keeps to the far edge's own rows and measures it as from any other pose."""
    from paperfold.online.camera import tilted_camera

    cam = tilted_camera(Intrinsics(distortion=DISTORTION), 30.0, 0.6, side=-1)
    rs = RenderSettings(supersample=8)
    rng = np.random.default_rng(2)
    ref = measure(render(sheet("US", 0.0), cam, rng, rs), cam)
    for slide in (0.03, 0.05):
        halves = sheet("US", slide, 0.18, np.pi, 0.002)
        img = render(halves, cam, rng, rs)
        cov = coverage(halves, cam, 4)
        (u_c, v_c), = cam.table_to_pixel([0.2794 + slide], [0.2159 / 2])
        assert cov[int(v_c) - 12:int(v_c) - 3, int(u_c) - 30:int(u_c) - 8].max() > 0.5  # the lifted part is there
        m = measure(img, cam, reference=ref)
        assert abs(m.dx_m - true_dx(halves, "US")) < 3e-4
        assert abs(m.far_edge_x_m - np.mean([h.far_end_x_m for h in halves])) < 5e-4
