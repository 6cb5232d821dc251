"""Figures of every stage: one matplotlib setup (the non-interactive ``Agg`` backend, so a figure is written
the same way on a laptop, a cluster node or CI), and one module per stage that draws.

- :mod:`~paperfold.figures.lgb`: the hanging-test curve ``eps(l̄)`` (paper Fig. 8(b)).
- :mod:`~paperfold.figures.dataset`: the dataset's coverage and the workspace outline ``W``.
- :mod:`~paperfold.figures.nfm`: the force and ``alpha`` manifolds (paper Fig. 5(a, b)), the loss curve.
- :mod:`~paperfold.figures.trajectories`: trajectories on the manifolds, the ``L_gb`` sweep, the methods.
- :mod:`~paperfold.figures.experiments`: fold boxplots, execution side views and animations.
- :mod:`~paperfold.figures.closed_loop`: the closed loop's sliding per feedback step.

Modules here draw; they compute nothing that a table or a test needs.
"""

from __future__ import annotations

__all__ = ["pyplot"]


def pyplot():
    """``matplotlib.pyplot`` on the ``Agg`` backend (imported on first use: the offline stages that draw
    nothing never load matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
