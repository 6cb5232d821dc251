"""Benchmark: SOTA-baseline (Petrik et al.) path computation time for the paper's seven scenarios.

One process, CPU seconds per scenario (the paper reports 43-80 s per scenario for its implementation on an
i9-9900KF, Table III), with l*, where the end lands, and the largest friction demand |F_x| / F_n that the
plan ignores (the table's mu_s is 0.12). A scenario the method cannot fold prints FAIL and the reason.
Run: `OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_sota.py`.
"""

from __future__ import annotations

import time

from paperfold.baselines.sota import scenario_path
from paperfold.config import default_config, paper
from paperfold.planning.scenarios import split_scenario_name
from paperfold.rod.elastica import BaselineError


def main() -> None:
    total = 0.0
    for label in default_config().planning.scenarios:
        name, crease = split_scenario_name(label)
        lgb = paper(name).lgb
        c0 = time.process_time()
        try:
            p = scenario_path(name, crease)
        except BaselineError as e:
            dt = time.process_time() - c0
            print(f"{label:9s} {dt:6.2f} s  FAIL: {e}")
            total += dt
            continue
        dt = time.process_time() - c0
        total += dt
        print(f"{label:9s} {dt:6.2f} s  l*={p.l_star:.4f} L_gb ({p.l_star * lgb * 100:.2f} cm)  "
              f"end {1e3 * (p.x_bar[-1] - p.c_bar) * lgb:+.1e} mm from C  "
              f"max |F_x|/F_n={p.friction_demand.max():.3f}  F_n,end/l*={p.fn_bar[-1] / p.l_star:.2f}")
    print(f"total     {total:6.2f} s")


if __name__ == "__main__":
    main()
