"""The camera commands: ``calibrate-camera`` (the intrinsics and the pose above the table from images of a ChArUco
board, written as a camera file) and ``measure`` (the paper's far edge on the table from one frame through that
camera file). They share the camera file and the images read with OpenCV, which they import when they run."""

from __future__ import annotations

import argparse

from paperfold.cli.options import (
    COMMAND_HELP,
    CliError,
    add_config,
    add_json,
    check_outputs,
    config_sections,
    ERROR_PX_MAX,
    MAX_BOARD_SQUARES,
    TABLE_M,
    input_file,
    number_in,
    output_path,
    positive_length,
)
from paperfold.online.camera_model import CalibrationError, read_camera, read_intrinsics, write_camera
from paperfold.online.charuco import Board, calibrate


def _board(text: str) -> str:
    """``--board``: squares X x Y, each from 2 to :data:`MAX_BOARD_SQUARES`."""
    try:
        x, y = Board.parse_squares(text)
    except CalibrationError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if not (2 <= x <= MAX_BOARD_SQUARES and 2 <= y <= MAX_BOARD_SQUARES):
        raise argparse.ArgumentTypeError(f"a board has 2 to {MAX_BOARD_SQUARES} squares along each side, got {x} x {y}")
    return text


def _check_markers(board: Board) -> None:
    """A board whose markers (one on every other square) the dictionary has."""
    import cv2

    have = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board.dictionary)).bytesList.shape[0]
    need = board.squares[0] * board.squares[1] // 2
    if need > have:
        raise CliError(f"--board {board.squares[0]}x{board.squares[1]} needs {need} markers; --dictionary "
                       f"{board.dictionary} has {have}")


def _read_image(path: str, what: str):
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CliError(f"{what} {path}: not an image OpenCV can read")
    return img


def _cmd_calibrate_camera(args: argparse.Namespace) -> dict:
    check_outputs({"--out": args.out}, {"--images": list(args.images), "--intrinsics": args.intrinsics})
    try:
        board = Board(Board.parse_squares(args.board), args.square_m, args.marker_m, args.dictionary)
        _check_markers(board)
        intr = None if args.intrinsics is None else read_intrinsics(args.intrinsics)
        images = [_read_image(p, "--images") for p in args.images]
        cal = calibrate(images, board, tuple(args.board_origin_m), intr, names=list(args.images),
                        max_error_px=args.max_error_px)
    except CalibrationError as e:
        raise CliError(str(e)) from None
    settings = {"board": list(board.squares), "square_m": board.square_m, "marker_m": board.marker_m,
                "dictionary": board.dictionary, "board_origin_m": list(args.board_origin_m),
                "images": [str(p) for p in args.images], "max_error_px": args.max_error_px,
                "intrinsics": None if args.intrinsics is None else str(args.intrinsics)}
    inputs = list(args.images) + ([] if args.intrinsics is None else [args.intrinsics])
    body = write_camera(args.out, cal, settings, inputs)
    return {"out": str(args.out), "reprojection_error_px": cal.reprojection_error_px,
            "pose_reprojection_error_px": cal.pose_reprojection_error_px, "height_m": cal.height_m,
            "tilt_deg": cal.tilt_deg, "centre_m": body["pose"]["centre_m"], "corners_per_view": list(cal.corners),
            "intrinsics_estimated": args.intrinsics is None, "resolution": body["resolution"]}


def _print_calibrate_camera(out: dict) -> None:
    print(f"camera written to {out['out']}: reprojection error {out['reprojection_error_px']:.3f} px (pose view "
          f"{out['pose_reprojection_error_px']:.3f} px), height {out['height_m']:.4f} m above the table, tilt "
          f"{out['tilt_deg']:.2f} deg from straight down")


def _cmd_measure(args: argparse.Namespace) -> dict:
    from paperfold.online.perception import PerceptionError, PerceptionSettings, measure  # imports cv2

    try:
        model = read_camera(args.camera)
    except CalibrationError as e:
        raise CliError(str(e)) from None
    cfg = config_sections(args.config)
    settings = PerceptionSettings.from_config(cfg["online"], args.far_end)
    k = model.intrinsics
    out = {"image": str(args.image), "camera": str(args.camera), "reference": args.reference,
           "far_end": args.far_end}
    seen = {}
    for what, path in (("--image", args.image), ("--reference", args.reference)):
        if path is None:
            continue
        img = _read_image(path, what)
        if img.shape[:2] != (k.height, k.width):
            raise CliError(f"{what} {path}: {img.shape[1]} x {img.shape[0]} px, but the camera {args.camera} is "
                           f"{k.width} x {k.height} px: not a frame of this camera")
        try:
            seen[what] = measure(img, model, settings)
        except PerceptionError as e:
            raise CliError(f"{what} {path}: no far edge measured: {e}") from None
    m = seen["--image"]
    if "--reference" in seen:
        m = m.relative_to(seen["--reference"])
    return out | {"far_edge_x_m": m.far_edge_x_m, "dx_m": m.dx_m if "--reference" in seen else None,
                  "confidence": m.confidence, "corners_m": m.corners_m.tolist(), "residual_px": m.residual_px,
                  "reference_far_edge_x_m": seen["--reference"].far_edge_x_m if "--reference" in seen else None}


def _print_measure(out: dict) -> None:
    dx = "" if out["dx_m"] is None else f", dx {1e3 * out['dx_m']:+.2f} mm against {out['reference']}"
    print(f"far edge at x = {out['far_edge_x_m']:.5f} m{dx}, confidence {out['confidence']:.3f}")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The family's commands on the top-level parser's subcommands ``sub``."""
    cc = sub.add_parser(
        "calibrate-camera",
        help=COMMAND_HELP["calibrate-camera"],
        description="Finds a ChArUco board (cv2.aruco.CharucoDetector) in every image, estimates the intrinsics and "
        "distortion from all of them (cv2.calibrateCamera) unless --intrinsics gives them, and the camera's pose from "
        "the LAST image (cv2.solvePnP), which shows the board lying flat, face up, on the table: the origin of its "
        "OpenCV board frame (the outer corner of its first square, top-left in generateImage) at --board-origin-m "
        "in the paper frame, its x along the table's +x. Writes camera.yaml (online.camera.calibration) and prints "
        "the reprojection error, the height above the table and the tilt from straight down. Refuses (exit "
        "status 2, nothing written) a board not found, too few corners or a reprojection error above the limit.",
    )
    cc.add_argument("--images", nargs="+", required=True, type=input_file("image"), metavar="IMG",
                    help="views of the board; the last one lies flat on the table and gives the pose")
    cc.add_argument("--board", default="7x5", type=_board,
                    help="squares X x Y, as cv2.aruco.CharucoBoard counts them (default 7x5; at most "
                    f"{MAX_BOARD_SQUARES} along each side, and no more markers than --dictionary has)")
    cc.add_argument("--square-m", type=positive_length("the square"), default=0.030, help="square side [m] (0.030)")
    cc.add_argument("--marker-m", type=positive_length("the marker"), default=0.022, help="marker side [m] (0.022)")
    cc.add_argument("--dictionary", default="DICT_5X5_100", help="ArUco dictionary (default DICT_5X5_100)")
    cc.add_argument("--board-origin-m", type=number_in(-TABLE_M, TABLE_M, " m"), nargs=2, required=True, metavar=("X", "Y"),
                    help="where the board frame's origin lies on the table, in the paper frame [m]")
    cc.add_argument("--intrinsics", default=None, type=input_file("camera file"), metavar="CAMERA.yaml",
                    help="take the intrinsics from this camera file and solve only the pose (any number of images)")
    cc.add_argument("--max-error-px", type=number_in(0.0, ERROR_PX_MAX, " px", low_open=True), default=1.0,
                    help="refuse a calibration whose RMS reprojection error exceeds this [px] (default 1.0)")
    cc.add_argument("--out", required=True, type=output_path(), metavar="CAMERA.yaml", help="camera file to write")
    add_json(cc, "reprojection_error_px, height_m, tilt_deg, centre_m, out, ...")
    cc.set_defaults(func=_cmd_calibrate_camera, printer=_print_calibrate_camera)

    me = sub.add_parser(
        "measure",
        help=COMMAND_HELP["measure"],
        description="Segments the paper in the frame, maps its far edge to the table through the camera file's "
        "model (any pose) and fits lines there; prints the far edge's x [m], dx against --reference and the "
        "confidence. A frame with no measurable far edge, of another resolution than the camera's, or a camera "
        "file without a pose: exit status 2 with the reason. Writes nothing.",
    )
    me.add_argument("--image", required=True, type=input_file("image"), metavar="FRAME.png", help="the frame")
    me.add_argument("--camera", required=True, type=input_file("camera file"), metavar="CAMERA.yaml",
                    help="written by paperfold calibrate-camera")
    me.add_argument("--reference", default=None, type=input_file("image"), metavar="FIRST.png",
                    help="the frame dx is measured from (before any sliding)")
    me.add_argument("--far-end", default="edge", choices=("edge", "tip"),
                    help="edge: a rectangular sheet's two far corners; tip: a square folded along its diagonal")
    add_config(me, "config file for online.perception")
    add_json(me, "far_edge_x_m, dx_m, confidence, corners_m, ...")
    me.set_defaults(func=_cmd_measure, printer=_print_measure)
