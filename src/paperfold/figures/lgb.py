"""The hanging-test calibration figure (``results/figures/lgb_calibration.png``, paper Fig. 8(b))."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq

from paperfold.figures import pyplot
from paperfold.provenance import atomic_path

__all__ = ["plot_curve"]


def plot_curve(curve_path, out_path, papers: dict | None = None) -> None:
    """Figure of ``eps(lbar)`` with the small-deflection line (paper Fig. 8(b))."""
    plt = pyplot()


    t = pq.read_table(curve_path).to_pydict()
    lb, eps = np.asarray(t["lbar"]), np.asarray(t["eps"])
    fig, ax = plt.subplots(figsize=(5.5, 4.0), constrained_layout=True)
    ax.plot(lb, eps, "k-", lw=2, label="DER hanging strip")
    small = lb[lb**3 / 16 <= 1.0]
    ax.plot(small, small**3 / 16, "C1--", label=r"small deflection $\epsilon = \bar l^3/16$")
    for name, p in (papers or {}).items():
        x = 0.2 / p.lgb if hasattr(p, "lgb") else None
        if x is not None and lb.min() <= x <= lb.max():
            ax.plot([x], [np.interp(x, lb, eps)], "o", label=f"{name}: 0.20 m strip, $L_{{gb}}$ = {p.lgb} m")
    ax.set_xlabel(r"$\bar l = l / L_{gb}$")
    ax.set_ylabel(r"$\epsilon = l_h / l$")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, lb.max())
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("Hanging-test calibration of the gravito-bending length")
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=150, format="png")
    plt.close(fig)
