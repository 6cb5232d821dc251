"""Benchmark: perception's time per frame and its sliding error, on rendered 640 x 480 frames.

For each paper (A4, US Letter, cardboard = US size, origami square folded along its diagonal), with and
without lens distortion: 11 slidings 0-50 mm x 4 lifted shapes (flat, a quarter turn, a semicircle,
folded over), the two halves 0 or +-3 mm apart, noise 2 grey levels, uneven light (config.yaml's
``online.render``). Prints per paper the median and worst ``|dx error|`` against the renderer's truth and
the median / 90th-percentile time of :func:`paperfold.online.perception.measure` per frame (rendering not
included), then the same figures over all frames.

Then the same frames from a camera tilted 30 deg from straight down, its axis through x = 0.2 m
(:func:`paperfold.online.camera.tilted_camera`), beyond the far edge looking back and on the grip's side looking
towards +x, at 0.6, 0.7 and 0.8 m, rendered through the true camera and measured through the camera
:func:`paperfold.online.charuco.calibrate` recovered from rendered views of a 7 x 5 ChArUco board (40 mm
squares, 30 mm markers; 10 views at 20-40 deg, then the board on the table), so the calibration's own error is
in the figures: per camera its height and tilt error, then per paper the worst absolute error of the far edge's
``x`` and the median and worst ``|dx error|`` against the first frame. These frames are rendered at
``--tilted-supersample`` (8) sub-pixels a side: at 4 the renderer's own edge quantisation (1/8 px, about
0.25 mm of this camera's 2 mm pixel along x) is as large as what is measured.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_perception.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from paperfold.online.camera import RenderSettings, board_views, lifted_halves, render, tilted_camera
from paperfold.online.camera_model import CameraModel
from paperfold.online.charuco import Board, calibrate
from paperfold.online.perception import PerceptionSettings, measure

ROOT = Path(__file__).resolve().parents[1]
PAPERS = {"A4": (0.297, 0.210, "edge"), "US": (0.2794, 0.2159, "edge"), "CB": (0.2794, 0.2159, "edge"),
          "OR": (0.3677, 0.3677, "tip")}
SHAPES = [(0.0, np.pi), (0.06, 0.5 * np.pi), (0.12, np.pi), (0.18, 1.4 * np.pi)]


def sheet(paper: str, slide: float, lifted: float, turn: float, spread: float):
    length, width, far_end = PAPERS[paper][:3]
    return lifted_halves(length, width, far_end, slide, lifted, turn, spread)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=ROOT / "config.yaml")
    ap.add_argument("--repeat", type=int, default=3, help="timed calls of measure() per frame")
    ap.add_argument("--tilted-supersample", type=int, default=8, help="renderer sub-pixels of the tilted frames")
    args = ap.parse_args()
    online = yaml.safe_load(args.config.read_text())["online"]
    settings = RenderSettings.from_config(online)
    all_err, all_t = [], []
    print(f"{'paper':5s} {'distortion':10s} {'frames':>6s} {'median |err| mm':>16s} {'worst mm':>9s} "
          f"{'min conf':>8s} {'median ms':>9s} {'p90 ms':>7s}")
    for distort in (False, True):
        cam = {**online["camera"], "distort": distort}
        model = CameraModel.from_config({"camera": cam})
        for i, paper in enumerate(PAPERS):
            rng = np.random.default_rng([i, int(distort)])
            st = PerceptionSettings.from_config(online, far_end=PAPERS[paper][2])
            ref = measure(render(sheet(paper, 0.0, 0.0, np.pi, 0.0), model, rng, settings), model, st)
            err, times, conf = [], [], []
            for k, slide in enumerate(np.linspace(0.0, 0.05, 11)):
                for j, (lifted, turn) in enumerate(SHAPES):
                    halves = sheet(paper, slide, lifted, turn, 0.003 * ((k + j) % 3 - 1))
                    img = render(halves, model, rng, settings)
                    for _ in range(args.repeat):
                        t = time.perf_counter()
                        got = measure(img, model, st, reference=ref)
                        times.append(time.perf_counter() - t)
                    truth = np.mean([h.far_end_x_m for h in halves]) - PAPERS[paper][0]
                    err.append(abs(got.dx_m - truth))
                    conf.append(got.confidence)
            e, t = 1e3 * np.array(err), 1e3 * np.array(times)
            all_err += list(e)
            all_t += list(t)
            print(f"{paper:5s} {'on' if distort else 'off':10s} {len(e):6d} {np.median(e):16.3f} {e.max():9.3f} "
                  f"{min(conf):8.3f} {np.median(t):9.2f} {np.percentile(t, 90):7.2f}")
    e, t = np.array(all_err), np.array(all_t)
    print(f"all: {len(e)} frames, median |dx error| {np.median(e):.3f} mm, worst {e.max():.3f} mm; "
          f"measure() {np.median(t):.2f} ms median, {np.percentile(t, 90):.2f} ms 90th percentile per frame")
    tilted(online, settings, args.tilted_supersample)


def tilted(online: dict, settings: RenderSettings, supersample: int) -> None:
    """The figures of a camera tilted 30 deg, through its calibrated model (see the module docstring)."""
    cam = {**online["camera"], "distort": True}
    intr = CameraModel.from_config({"camera": cam}).intrinsics
    board, origin = Board((7, 5), 0.040, 0.030), (0.25, 0.08)
    rs = replace(settings, supersample=supersample)
    print(f"\ntilted 30 deg, lens distortion on, calibrated (board 7x5, 40 mm), frames at supersample {supersample}")
    print(f"{'side':5s} {'height':6s} {'paper':5s} {'frames':>6s} {'worst |x err| mm':>16s} "
          f"{'median |dx err| mm':>18s} {'worst mm':>9s} {'median ms':>9s}")
    all_x, all_dx = [], []
    for side, h in [(side, h) for side in (1, -1) for h in (0.6, 0.7, 0.8)]:
        name = "far" if side == 1 else "grip"
        true = tilted_camera(intr, 30.0, h, side=side)
        cal = calibrate(board_views(board, true, origin, 10, np.random.default_rng(int(100 * h))), board, origin)
        print(f"  camera {name} side, {h:.1f} m: calibrated height error {1e3 * (cal.height_m - h):+.2f} mm, "
              f"tilt error "
              f"{cal.tilt_deg - true.tilt_deg:+.3f} deg, reprojection {cal.reprojection_error_px:.3f} px")
        model = cal.model
        for i, paper in enumerate(PAPERS):
            rng = np.random.default_rng([i, int(100 * h)])
            st = PerceptionSettings.from_config(online, far_end=PAPERS[paper][2])
            ref = measure(render(sheet(paper, 0.0, 0.0, np.pi, 0.0), true, rng, rs), model, st)
            ex, edx, times = [], [], []
            for k, slide in enumerate(np.linspace(0.0, 0.05, 11)):
                for j, (lifted, turn) in enumerate(SHAPES):
                    halves = sheet(paper, slide, lifted, turn, 0.003 * ((k + j) % 3 - 1))
                    img = render(halves, true, rng, rs)
                    t = time.perf_counter()
                    got = measure(img, model, st, reference=ref)
                    times.append(time.perf_counter() - t)
                    x_true = np.mean([hh.far_end_x_m for hh in halves])
                    ex.append(abs(got.far_edge_x_m - x_true))
                    edx.append(abs(got.dx_m - (x_true - PAPERS[paper][0])))
            e_x, e_dx = 1e3 * np.array(ex), 1e3 * np.array(edx)
            all_x += list(e_x)
            all_dx += list(e_dx)
            print(f"{name:5s} {h:6.1f} {paper:5s} {len(e_x):6d} {e_x.max():16.3f} {np.median(e_dx):18.3f} "
                  f"{e_dx.max():9.3f} "
                  f"{1e3 * np.median(times):9.2f}")
    e_x, e_dx = np.array(all_x), np.array(all_dx)
    print(f"tilted all: {len(e_x)} frames, worst |x error| {e_x.max():.3f} mm, median |dx error| {np.median(e_dx):.3f} "
          f"mm, worst {e_dx.max():.3f} mm")


if __name__ == "__main__":
    main()
