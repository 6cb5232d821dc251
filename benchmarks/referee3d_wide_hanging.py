"""Is the full-width mesh's bending trustworthy? The hanging strip of tests/referee3d (clamped horizontally, the
drop ratio against the exact heavy elastica) on the full-width strip mesh (docs/referee3d.md, "The width study in
3D"), at the widths of the width study, with the clamp at the element's hinge (the width study's) or at the
column on the clamp line.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/referee3d_wide_hanging.py \
        ["[(width_m, edge_m, across, hinge_clamp), ...]"]

The default cases are the width study's two meshes (paperfold.experiments.width3d.width_settings) and each with the
column clamp.
"""

import ast
import dataclasses
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from elastica import hanging_cantilever  # noqa: E402

from paperfold.experiments.width3d import width_settings  # noqa: E402
from paperfold.referee.mujoco.engine import MujocoSheet  # noqa: E402

LGB = 0.048  # A4


def main() -> None:
    if len(sys.argv) > 1:
        cases = ast.literal_eval(sys.argv[1])
    else:
        cases = [(w, width_settings(w).edge_m, width_settings(w).across, h)
                 for w in (0.025, 0.21) for h in (True, False)]
    for width, edge, across, hinge in cases:
        for lbar in (1.04, 2.08, 3.125):
            st = dataclasses.replace(width_settings(width), edge_m=edge, across=int(across), hinge_clamp=bool(hinge))
            t0 = time.process_time()
            s = MujocoSheet(lbar * LGB, width, LGB, table=False, settings=st)
            s.step(3.0)
            r = float(-s.vertices()[s.far, 2].mean() / (lbar * LGB))
            exact = -hanging_cantilever(lbar)[1] / lbar
            print(json.dumps({"width_m": width, "edge_m": edge, "across": across, "hinge_clamp": bool(hinge),
                              "l_over_lgb": lbar, "drop_ratio": round(r, 5), "exact": round(exact, 5),
                              "error_percent": round(100 * (r / exact - 1), 2), "vertices": len(s.mesh.vertices),
                              "cpu_s": round(time.process_time() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
