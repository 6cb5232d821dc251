"""Benchmark: force-manifold sampling throughput in valid rows per core-second (one process, one thread).

Traces the families of a few suspended lengths across the range with the default config's resolution,
seeded from each other as a shard does, and prints valid rows per CPU-second (``time.process_time``), the
share of it spent seeding the first family by elastica shooting, and, apart from it, what a fresh process pays
once to load the compiled kernels from Numba's cache. Run: `OMP_NUM_THREADS=1 .venv/bin/python
benchmarks/bench_sampling.py` (the CPU time of a multi-threaded BLAS would count every thread).
"""

from __future__ import annotations

import os
import time

import numpy as np

from paperfold.config import default_config
from paperfold.manifold.dataset import load_sample_config
from paperfold.manifold.sampling import sample_shard, seed_state, trace_family


def main() -> None:
    cfg = load_sample_config()
    step = default_config().sampling.ls_step
    ls_values = np.arange(3.0, 3.0 + 20 * step, step)
    c0 = time.process_time()
    trace_family(1.0, cfg)  # a short family: imports and the compiled kernels loaded (or compiled) once
    load_cpu = time.process_time() - c0
    c0 = time.process_time()
    seed_state(float(ls_values[0]), cfg)
    seed_cpu = time.process_time() - c0
    c0 = time.process_time()
    cols, summary = sample_shard(ls_values, cfg)
    cpu = time.process_time() - c0
    rows = summary["rows_kept"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"default resolution: dl = {cfg.dl} L_gb, step = {cfg.step} L_gb; {len(ls_values)} families, "
          f"l_s_bar {ls_values[0]:.2f}..{ls_values[-1]:.2f}; OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, "
          f"load average {load:.1f} on {os.cpu_count()} cores")
    print(f"  {rows} valid rows in {cpu:.2f} CPU-s: {rows / cpu:.0f} valid rows per core-second")
    print(f"  of which seeding the first family by elastica shooting: {seed_cpu:.2f} CPU-s")
    print(f"  rejected: {summary['rows_rejected']}")
    print(f"  once per process, not counted above: imports and kernels from Numba's cache, with a short family: "
          f"{load_cpu:.2f} CPU-s")
    print("  paper's C++ generator: 95,796 samples in 3.54 h on 8 cores = 0.94 samples per core-second")


if __name__ == "__main__":
    main()
