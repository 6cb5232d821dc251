"""CPU time of the path verification (rule verify_trajectory), compiled free-length solves against the NumPy loop.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_verify.py [--numpy] [--compare DIR] [NAME ...]

For each trajectory ``results/trajectories/NAME.csv`` (default: A4_half), runs
:func:`paperfold.experiments.verification.verify_trajectory` with the pipeline's settings (config.yaml's
``verification.points``, ``sampling``, ``simulation``, ``robot.jaw``) and prints its CPU seconds and the number
of free-length solves. ``--numpy`` runs those solves by the NumPy loop
(:func:`paperfold.rod.continuation.solve_augmented_numpy`) instead of the compiled kernel; ``--compare DIR``
compares each report with ``DIR/NAME.json`` (a pipeline's ``results/verification``) field by field, leaving out
``seconds``, ``trajectory`` and ``provenance``, and prints the fields that differ.
"""

import argparse
import json
import time
from pathlib import Path

import yaml

from paperfold.experiments.verification import verify_trajectory
from paperfold.manifold.dataset import sample_config
from paperfold.nfm.model import NFM
from paperfold.rod import continuation

SKIP = ("seconds", "trajectory", "provenance")


def _diff(a, b, path=""):
    """The paths at which two JSON values differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if path == "" and k in SKIP:
                continue
            out += _diff(a.get(k), b.get(k), f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _diff(x, y, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=["A4_half"])
    ap.add_argument("--numpy", action="store_true", help="free-length solves by the NumPy loop")
    ap.add_argument("--compare", type=Path, help="a folder of verification reports to compare with")
    ap.add_argument("--config", type=Path, default=Path("config.yaml"))
    args = ap.parse_args()
    cfg = yaml.safe_load(args.config.read_text())
    jaw = cfg["robot"]["jaw"]
    sc = sample_config(dict(cfg["sampling"]), dict(cfg["simulation"]))
    model = NFM.load("results/model/nfm.pt")
    calls = {"free_length": 0}
    solve = continuation.solve_augmented

    def counted(problem, *a, **kw):
        if isinstance(problem, continuation.ScaledRod):
            calls["free_length"] += 1
            if args.numpy:
                return continuation.solve_augmented_numpy(problem, *a, **kw)
        return solve(problem, *a, **kw)

    continuation.solve_augmented = counted
    for name in args.names:
        calls["free_length"] = 0
        t0 = time.process_time()
        rep = verify_trajectory(f"results/trajectories/{name}.csv", model, points=cfg["verification"]["points"],
                                sample_config=sc, jaw=(float(jaw["depth_m"]), float(jaw["clearance_m"])))
        cpu = time.process_time() - t0
        line = f"{name}: {cpu:.2f} CPU-s, {rep.get('solved')}/{rep.get('points')} solved, " \
               f"{calls['free_length']} free-length solves ({'NumPy' if args.numpy else 'compiled'})"
        if args.compare is not None:
            diffs = _diff(rep, json.loads((args.compare / f"{name}.json").read_text()))
            line += f"; {len(diffs)} fields differ from {args.compare / name}.json"
            for d in diffs[:20]:
                line += f"\n    {d}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
