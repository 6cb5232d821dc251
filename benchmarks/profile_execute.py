"""Where an execution's solver effort goes: Newton iterations of the table-contact steps, split into plain and
viscous steps, steps that succeed and steps that fail (and are then bisected or settled by the simulator).

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/profile_execute.py [results/trajectories/A4_half_intuitive.csv ...]

Prints, per trajectory: CPU seconds, solves, Newton iterations (and the energy evaluations they made), and the
iterations per kind of step. The
counts are deterministic (unlike CPU time on a shared machine), so they compare solver changes run to run.
"""

import sys
from collections import Counter
from pathlib import Path

import yaml

from paperfold.rod import contact

sys.path.insert(0, str(Path(__file__).parent))
from bench_execute import run  # noqa: E402  (the same execution as the speed benchmark)


def profile(path, config):
    """Execute ``path`` unperturbed, counting per step (``TableContact``'s counters): (summary, CPU seconds,
    Counter of solves, Newton iterations and energy evaluations)."""
    counts = Counter()
    step = contact.TableContact._step

    def counted_step(self, state, grip):
        before = (self.solves, self.iterations, self.evaluations)
        res = step(self, state, grip)
        solves, its, evals = (a - b for a, b in zip((self.solves, self.iterations, self.evaluations), before))
        kind = ("viscous" if self._viscous is not None else "plain") + (" ok" if res.success else " failed")
        counts[kind] += its
        counts[kind + " steps"] += 1
        counts["newton"] += its
        counts["solves"] += solves
        counts["evaluations"] += evals
        return res

    contact.TableContact._step = counted_step
    try:
        return (*run(path, config), counts)
    finally:
        contact.TableContact._step = step


def main(paths):
    config = yaml.safe_load(open("config.yaml"))
    for path in paths:
        s, cpu, c = profile(path, config)
        kinds = ", ".join(f"{k} {c[k]} ({c[k + ' steps']} steps)" for k in
                          ("plain ok", "plain failed", "viscous ok", "viscous failed"))
        print(f"{path}: {cpu:.2f} CPU-s, {c['solves']} solves, {c['newton']} Newton iterations "
              f"({c['evaluations']} evaluations): {kinds}; "
              f"sliding {1e3 * s['sliding_m']:.3f} mm, fold {1e3 * s['fold_length_m']:.3f} mm")


if __name__ == "__main__":
    main(sys.argv[1:] or ["results/trajectories/A4_half_intuitive.csv"])
