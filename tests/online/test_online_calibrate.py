"""The camera at any pose: its model against OpenCV's own projection, its calibration from rendered ChArUco board
views against the camera that rendered them, perception through the calibrated model of a tilted camera, and the
`calibrate-camera` / `measure` commands, their camera file and their refusals."""

import json

import cv2
import numpy as np
import pytest
import yaml

from paperfold.cli import main
from paperfold.online.camera import RenderSettings, board_views, lifted_halves, render, tilted_camera
from paperfold.online.camera_model import (
    STRAIGHT_DOWN,
    CalibrationError,
    CameraModel,
    Intrinsics,
    read_camera,
    write_camera,
)
from paperfold.online.charuco import Board, calibrate
from paperfold.online.perception import PerceptionError, measure

DISTORTION = (0.06, -0.12, 0.0005, -0.0004, 0.04)  # config.yaml's
INTR = Intrinsics(distortion=DISTORTION)
BOARD = Board((7, 5), 0.040, 0.030)  # printed on A4: 28 x 20 cm
ORIGIN = (0.25, 0.08)


# ------------------------------------------------------------------------------------------------- model
def test_the_model_projects_as_opencv_and_back():
    cam = tilted_camera(INTR, 30.0, 0.7)
    assert cam.tilt_deg == pytest.approx(30.0, abs=1e-9) and cam.height_m == pytest.approx(0.7)
    assert cam.principal_point_m() == pytest.approx((0.2, 0.0), abs=1e-9)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0.0, 0.45, 50), rng.uniform(-0.2, 0.2, 50), rng.uniform(0.0, 0.1, 50)])
    rvec, tvec = cam.extrinsics()
    uv_cv, _ = cv2.projectPoints(pts, rvec, tvec, INTR.matrix, INTR.dist_coeffs)
    assert np.abs(cam.project(pts) - uv_cv.reshape(-1, 2)).max() < 1e-6
    xy = cam.pixel_to_table(*cam.table_to_pixel(pts[:, 0], pts[:, 1]).T)
    assert np.abs(xy - pts[:, :2]).max() < 1e-8
    # the table plane's homography maps table points to the undistorted pixels
    ideal = cam.project(np.column_stack([pts[:, :2], np.zeros(50)]), distort=False)
    hom = cv2.perspectiveTransform(pts[None, :, :2], cam.table_homography())[0]
    assert np.abs(hom - ideal).max() < 1e-6
    # straight down is one case of it, to the last bit
    down = CameraModel(INTR, 0.6, (0.2, 0.0))
    same = CameraModel(INTR, 0.6, (0.2, 0.0), STRAIGHT_DOWN)
    assert same.straight_down and np.array_equal(down.table_to_pixel(pts[:, 0], pts[:, 1]),
                                                 same.table_to_pixel(pts[:, 0], pts[:, 1]))
    u = (pts[:, 0] - 0.2) / 0.6 * 615.0 + 319.5  # the straight-down formula, no distortion
    assert np.abs(CameraModel(height_m=0.6).table_to_pixel(pts[:, 0], pts[:, 1])[:, 0] - u).max() < 1e-9
    with pytest.raises(ValueError, match="rotation matrix"):
        CameraModel(INTR, 0.6, (0.2, 0.0), ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 2.0)))
    with pytest.raises(ValueError, match="point down"):
        CameraModel(INTR, 0.6, (0.2, 0.0), ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))[::-1][::-1]
                    and ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))


# ------------------------------------------------------------------------------------------- calibration
@pytest.fixture(scope="module")
def calibrated():
    """A camera tilted 30 deg, 0.7 m above the table, and its calibration from 10 rendered views + the pose view."""
    true = tilted_camera(INTR, 30.0, 0.7)
    views = board_views(BOARD, true, ORIGIN, 10, np.random.default_rng(1))
    return true, views, calibrate(views, BOARD, ORIGIN)


def test_calibration_recovers_the_camera_that_rendered_the_board(calibrated):
    true, views, cal = calibrated
    assert cal.reprojection_error_px < 0.3 and cal.pose_reprojection_error_px < 0.3
    assert abs(cal.height_m - true.height_m) < 0.002  # within 2 mm
    assert abs(cal.tilt_deg - true.tilt_deg) < 0.2  # within 0.2 deg
    assert np.abs(cal.model.centre_m - true.centre_m).max() < 0.004
    k = cal.model.intrinsics
    assert (k.width, k.height) == (640, 480) and k.fx == pytest.approx(615.0, rel=0.005)
    # with the intrinsics known, one view of the board on the table gives the pose of another camera
    other = tilted_camera(INTR, 40.0, 0.6, target_m=(0.3, 0.05))
    pose_only = calibrate(board_views(BOARD, other, ORIGIN, 0, np.random.default_rng(2)), BOARD, ORIGIN,
                          intrinsics=k)
    assert abs(pose_only.height_m - 0.6) < 0.002 and abs(pose_only.tilt_deg - 40.0) < 0.2


def test_calibration_refuses_what_it_cannot_use(calibrated):
    _, views, _ = calibrated
    blank = np.full_like(views[0], 120)
    with pytest.raises(CalibrationError, match="no ChArUco board"):
        calibrate([*views[:3], blank], BOARD, ORIGIN)
    with pytest.raises(CalibrationError, match="no ChArUco board"):  # another dictionary's board is not this one
        calibrate(views[-1:], Board((7, 5), 0.04, 0.03, "DICT_4X4_50"), ORIGIN, intrinsics=INTR)
    with pytest.raises(CalibrationError, match="at least 3 views"):
        calibrate(views[-2:], BOARD, ORIGIN)
    with pytest.raises(CalibrationError, match="above the limit"):  # wrong square size: corners do not fit
        calibrate(views[-1:], BOARD, ORIGIN, intrinsics=Intrinsics(fx=400.0, fy=800.0, distortion=DISTORTION),
                  max_error_px=0.05)
    from paperfold.online.charuco import detect_corners

    crop = views[-1].copy()  # all but the board's first column of squares covered
    crop[:, int(detect_corners(BOARD, crop)[1][:, 0].min()) + 28:] = 90
    with pytest.raises(CalibrationError, match="only 4 board corner"):
        calibrate([crop], BOARD, ORIGIN, intrinsics=INTR)


def test_perception_through_the_calibrated_model_of_a_tilted_camera(calibrated):
    true, _, cal = calibrated
    rs = RenderSettings(supersample=8)
    rng = np.random.default_rng(3)
    ref = measure(render(lifted_halves(0.297, 0.21, "edge", 0.0), true, rng, rs), cal.model)
    for slide, lifted in ((0.012, 0.06), (0.031, 0.12), (0.05, 0.18)):
        halves = lifted_halves(0.297, 0.21, "edge", slide, lifted, np.pi, 0.002)
        m = measure(render(halves, true, rng, rs), cal.model, reference=ref)
        x_true = np.mean([h.far_end_x_m for h in halves])
        assert abs(m.far_edge_x_m - x_true) < 5e-4
        assert abs(m.dx_m - (x_true - 0.297)) < 3e-4
    # the same frame through the straight-down model is not this camera's: a different far edge
    down = CameraModel(INTR, 0.7, (0.2, 0.0))
    try:
        wrong = measure(render(halves, true, rng, rs), down).far_edge_x_m
    except PerceptionError:
        wrong = np.nan
    assert not abs(wrong - x_true) < 0.005


# ------------------------------------------------------------------------------------------ the commands
def test_calibrate_camera_and_measure_commands(calibrated, tmp_path, capsys):
    true, views, _ = calibrated
    names = []
    for i, v in enumerate(views):
        names.append(str(tmp_path / f"board_{i:02d}.png"))
        cv2.imwrite(names[-1], v)
    out = tmp_path / "camera.yaml"
    board = ["--board", "7x5", "--square-m", "0.04", "--marker-m", "0.03", "--dictionary", "DICT_5X5_100",
             "--board-origin-m", "0.25", "0.08"]
    assert main(["calibrate-camera", "--images", *names, *board, "--out", str(out), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert abs(got["height_m"] - 0.7) < 0.002 and abs(got["tilt_deg"] - 30.0) < 0.2
    assert got["reprojection_error_px"] < 0.3
    text = out.read_text()
    assert text.startswith("# paperfold camera file") and "rotation from camera axes" in text
    body = yaml.safe_load(text)
    assert set(body["provenance"]["inputs"]) == set(names) and body["calibration"]["board"] == [7, 5]
    model = read_camera(out)
    assert model.height_m == pytest.approx(got["height_m"]) and model.tilt_deg == pytest.approx(got["tilt_deg"])
    # a pose only, from the intrinsics of that file
    again = tmp_path / "again.yaml"
    assert main(["calibrate-camera", "--images", names[-1], *board, "--intrinsics", str(out), "--out", str(again)]) == 0
    assert "tilt" in capsys.readouterr().out and again.is_file()

    # measure: two frames of the tilted camera
    rng = np.random.default_rng(4)
    rs = RenderSettings(supersample=8)
    first, frame = tmp_path / "first.png", tmp_path / "frame.png"
    cv2.imwrite(str(first), render(lifted_halves(0.297, 0.21, "edge", 0.0), true, rng, rs))
    cv2.imwrite(str(frame), render(lifted_halves(0.297, 0.21, "edge", 0.02, 0.1), true, rng, rs))
    assert main(["measure", "--image", str(frame), "--camera", str(out), "--reference", str(first), "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert abs(m["far_edge_x_m"] - 0.317) < 5e-4 and abs(m["dx_m"] - 0.02) < 3e-4 and m["confidence"] > 0.5
    assert main(["measure", "--image", str(frame), "--camera", str(out)]) == 0
    assert "far edge at x = 0.31" in capsys.readouterr().out

    # refusals: a message, exit status 2, nothing written
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(frame)), (320, 240)))
    assert main(["measure", "--image", str(small), "--camera", str(out)]) == 2
    assert "not a frame of this camera" in capsys.readouterr().err
    no_pose = tmp_path / "no_pose.yaml"
    no_pose.write_text(yaml.safe_dump({k: v for k, v in body.items() if k != "pose"}))
    assert main(["measure", "--image", str(frame), "--camera", str(no_pose)]) == 2
    assert "has no pose" in capsys.readouterr().err
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.full((480, 640, 3), (70, 45, 20), np.uint8))
    assert main(["measure", "--image", str(empty), "--camera", str(out)]) == 2
    assert "no far edge measured" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    assert main(["calibrate-camera", "--images", str(empty), *board, "--intrinsics", str(out), "--out", str(bad)]) == 2
    assert "no ChArUco board" in capsys.readouterr().err
    assert main(["calibrate-camera", "--images", *names, *board[:-3], "--board-origin-m", "0.25", "0.08",
                 "--marker-m", "0.05", "--out", str(bad)]) == 2
    assert "smaller than its square" in capsys.readouterr().err
    assert main(["calibrate-camera", "--images", *names, *board, "--max-error-px", "0.01", "--out", str(bad)]) == 2
    assert "above the limit of 0.01 px" in capsys.readouterr().err
    assert not bad.exists() and sorted(p.name for p in tmp_path.glob("*.yaml")) == ["again.yaml", "camera.yaml",
                                                                                   "no_pose.yaml"]


def test_the_config_names_a_calibrated_camera(calibrated, tmp_path):
    true, _, cal = calibrated
    path = tmp_path / "camera.yaml"
    write_camera(path, cal, {"board": [7, 5]}, [])
    online = {"camera": {"height_m": 0.45, "position_m": [0.0, 0.0], "calibration": str(path)}}
    model = CameraModel.from_config(online)  # the file replaces the inline keys
    assert model == read_camera(path) and model.height_m == pytest.approx(0.7, abs=0.002)
    assert CameraModel.from_config({"camera": {"height_m": 0.45}}).height_m == 0.45
    from paperfold.experiments.closed_loop import _camera_config

    cfg = {"online": online}
    assert _camera_config(cfg, 0.45) is cfg  # a strip's camera height is the inline camera's only
