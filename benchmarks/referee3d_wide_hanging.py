"""Is the full-width mesh's bending trustworthy? The hanging strip of tests/referee3d (clamped horizontally, the
drop ratio against the exact heavy elastica) on the full-width strip mesh (docs/referee3d.md, "The full-width
sheet"), at the widths of the width study.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/referee3d_wide_hanging.py ["[(width_m, edge_m, across), ...]"]
"""

import ast
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from elastica import hanging_cantilever  # noqa: E402

from paperfold.referee3d import MujocoSettings, MujocoSheet  # noqa: E402

LGB = 0.048  # A4


def main() -> None:
    cases = ast.literal_eval(sys.argv[1]) if len(sys.argv) > 1 else [(0.025, 0.0025, 10), (0.21, 0.01, 21)]
    for width, edge, across in cases:
        for lbar in (1.04, 2.08, 3.125):
            st = MujocoSettings(mesh="strip", edge_m=edge, across=int(across))
            t0 = time.process_time()
            s = MujocoSheet(lbar * LGB, width, LGB, table=False, settings=st)
            s.step(3.0)
            r = float(-s.vertices()[s.far, 2].mean() / (lbar * LGB))
            exact = -hanging_cantilever(lbar)[1] / lbar
            print(json.dumps({"width_m": width, "edge_m": edge, "across": across, "l_over_lgb": lbar,
                              "drop_ratio": r, "exact": exact, "error_percent": 100 * (r / exact - 1),
                              "vertices": len(s.mesh.vertices), "cpu_s": time.process_time() - t0}), flush=True)


if __name__ == "__main__":
    main()
