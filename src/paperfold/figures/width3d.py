"""The width study on both engines (docs/referee3d.md, "The width study in 3D"): per paper and width the fold
length and spin error of every trial on the planar rod and on the 3D sheet, beside the paper's Table II."""

from __future__ import annotations

import math

import numpy as np

from paperfold.experiments.reference import TABLE_II, TABLE_II_METHODS
from paperfold.experiments.tables import METHOD_ORDER, strip_scenario
from paperfold.figures import pyplot
from paperfold.provenance import atomic_path
from paperfold.referee.core import FAILED

__all__ = ["plot_width_study_3d"]


def plot_width_study_3d(planar, mujoco, out_path, reference: dict | None = None) -> None:
    """Columns: each (paper, width) of the paper's Table II that ``mujoco``'s trials ran (its grid scenario: a
    narrow strip, or the paper's own sheet); rows: fold length [cm] (target ``C/2`` dashed) and
    spin error [deg]. Per method the planar trials (circles, left), the 3D trials (triangles, right) and the
    paper's mean ± σ (black bar); a method whose trials all failed is written N/A."""
    reference = TABLE_II if reference is None else reference
    plt = pyplot()
    # the paper's (paper, width) rows and the grid's scenario of each (a narrow strip, or the paper's own sheet)
    cells = [(paper, w_cm, sc) for paper, w_cm in reference if (sc := strip_scenario(mujoco, paper, w_cm))]
    present = set(mujoco["method"])
    meth = [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))
    fig, axes = plt.subplots(2, max(1, len(cells)), figsize=(1.2 + 2.6 * max(1, len(cells)), 6.4), squeeze=False)
    for j, (paper, w_cm, sc) in enumerate(cells):
        ref = reference[(paper, w_cm)]
        for row, (col, scale, label) in enumerate((("fold_length_m", 100.0, "fold length [cm]"),
                                                    ("spin_error_deg", 1.0, "spin error [deg]"))):
            ax = axes[row, j]
            target = math.nan
            for k, m in enumerate(meth):
                for dx, df, marker, colour in ((-0.18, planar, "o", "tab:blue"), (0.18, mujoco, "^", "tab:orange")):
                    g = df[(df["scenario"] == sc) & (df["method"] == m)]
                    if len(g):
                        target = 100 * float(g["target_fold_length_m"].iloc[0])
                    v = scale * g.loc[~g["status"].isin(FAILED), col].dropna().to_numpy(float)
                    if v.size:
                        ax.plot(np.full(v.size, k + dx), v, marker, ms=4, color=colour, alpha=0.7, ls="none")
                    elif len(g):
                        ax.text(k + dx, 0.5, "N/A", transform=ax.get_xaxis_transform(), ha="center",
                                fontsize=6, color=colour, rotation=90)
                r = ref.get(m, {}).get("fold_cm" if row == 0 else "spin_deg")
                if r:
                    ax.errorbar([k], [r[0]], yerr=[r[1]], fmt="s", color="k", ms=4, capsize=3)
            if row == 0 and math.isfinite(target):
                ax.axhline(target, ls="--", color="k", lw=1)
            ax.set_xticks(range(len(meth)), [TABLE_II_METHODS.get(m, m) for m in meth], fontsize=7, rotation=20)
            ax.set_xlim(-0.6, len(meth) - 0.4)
            if row == 0:
                width = 100 * float(mujoco.loc[mujoco["scenario"] == sc, "width_m"].iloc[0])
                ax.set_title(f"{sc}: {paper}, w = {width:.3g} cm", fontsize=10)
            if j == 0:
                ax.set_ylabel(label)
    handles = [plt.Line2D([], [], marker="o", color="tab:blue", ls="none", label="planar rod"),
               plt.Line2D([], [], marker="^", color="tab:orange", ls="none", label="3D sheet (MuJoCo)"),
               plt.Line2D([], [], marker="s", color="k", ls="none", label="paper (Table II), mean ± σ"),
               plt.Line2D([], [], ls="--", color="k", label="C/2")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
