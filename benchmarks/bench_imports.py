"""A workflow job's fixed cost: the CPU seconds of its script's imports, and the heavy packages they load.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_imports.py [--repeat N] [--src DIR] [SCRIPT ...]

For each workflow script (``workflow/scripts/SCRIPT.py``; default: the rules with several jobs in ``all``), runs
its module-level ``import`` and ``from`` lines (not ``_log``, which is the workflow's own) in a fresh interpreter
``N`` times (default 5) and prints the least and the median user + system CPU seconds of the whole process, the
number of modules it ends with and which of the packages in :data:`HEAVY` are among them. ``--src`` puts another
tree's ``src`` first on the path (for example a ``git archive`` of another commit), to compare two trees on one
machine. Run it with the pipeline's numeric paths pinned (``source`` a shell with the Snakefile's
``PINNED_NUMERIC_ENV``) for the figures of docs/benchmarks.md. The scripts' own work (loading the network, drawing,
solving) is not in these figures: time a job with ``/usr/bin/time`` for that.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: packages a job may load without using them
HEAVY = ("torch", "matplotlib", "scipy.integrate", "scipy.interpolate", "scipy.optimize", "numba", "pyarrow.parquet",
         "tqdm", "pydantic", "paperfold.manifold.sampling", "paperfold.rod.continuation",
         "paperfold.planning.planner", "paperfold.referee.planar.execute")
DEFAULT = ("experiment_trials", "verify_trajectory", "friction_shard", "execution_figure", "trajectory_figure",
           "method_figure", "plan_trajectory", "baseline_trajectory", "plan_sheet_trajectory")


def import_lines(script: Path) -> str:
    """The script's module-level imports of packages (not the workflow's ``_log``, ``sys`` or ``pathlib``)."""
    keep = [ln for ln in script.read_text().splitlines()
            if ln.startswith(("import ", "from ")) and not any(w in ln for w in ("_log", "import sys", "pathlib"))]
    return "\n".join(keep)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scripts", nargs="*", default=list(DEFAULT))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--src", type=Path, default=ROOT / "src")
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=f"{args.src.resolve()}:{ROOT / 'workflow' / 'scripts'}")
    probe = "\nimport sys, json\nprint(json.dumps([len(sys.modules), [m for m in %r if m in sys.modules]]))" % (HEAVY,)
    for name in args.scripts:
        code = import_lines(ROOT / "workflow" / "scripts" / f"{name}.py")
        cpu = []
        for _ in range(args.repeat):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run([sys.executable, "-c", code], env=env, check=True)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
        out = subprocess.run([sys.executable, "-c", code + probe], env=env, check=True, capture_output=True, text=True)
        n, heavy = json.loads(out.stdout.strip().splitlines()[-1])
        cpu.sort()
        print(f"{name:24s} {cpu[0]:5.2f} min {cpu[len(cpu) // 2]:5.2f} median CPU-s, {n} modules; {', '.join(heavy)}")


if __name__ == "__main__":
    main()
