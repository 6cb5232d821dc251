"""Benchmark: perception's time per frame and its sliding error, on rendered 640 x 480 frames.

For each paper (A4, US Letter, cardboard = US size, origami square folded along its diagonal), with and
without lens distortion: 11 slidings 0-50 mm x 4 lifted shapes (flat, a quarter turn, a semicircle,
folded over), the two halves 0 or +-3 mm apart, noise 2 grey levels, uneven light (config.yaml's
``online.render``). Prints per paper the median and worst ``|dx error|`` against the renderer's truth and
the median / 90th-percentile time of :func:`paperfold.online.perception.measure` per frame (rendering not
included), then the same figures over all frames.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_perception.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from paperfold.online.camera import RenderSettings, lifted_halves, render
from paperfold.online.interfaces import CameraModel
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


if __name__ == "__main__":
    main()
