"""Figures of the dataset: its coverage coloured by ``lambda`` (paper Fig. 4(b)) and the workspace outline ``W``."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import PowerNorm

from paperfold.figures import pyplot
from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.workspace import Workspace
from paperfold.provenance import atomic_path

__all__ = ["plot_coverage", "plot_workspace"]


def plot_coverage(dataset_path, out_path) -> None:
    """Grip positions of the dataset coloured by lambda (power-law colour norm), like the paper's Fig. 4(b)."""
    plt = pyplot()

    cols, prov = read_dataset(dataset_path)
    fig, ax = plt.subplots(figsize=(9, 4.8), constrained_layout=True)
    lam = np.clip(cols["lambda"], 0, 25)
    sc = ax.scatter(cols["x_bar"], cols["z_bar"], c=lam, s=1.5, cmap="jet", norm=PowerNorm(0.35, 0, 25),
                    linewidths=0)
    fig.colorbar(sc, ax=ax, label=r"$\lambda = F_t / F_n$ (clipped at 25)")
    ax.set_xlabel(r"$\bar x$")
    ax.set_ylabel(r"$\bar z$")
    ax.set_aspect("equal")
    ax.set_title(f"force-manifold dataset: {len(lam)} samples, "
                 f"$\\bar l_s \\leq$ {cols['ls_bar'].max():.2f} ({prov.get('dataset_version', '')})")
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=150, format="png")
    plt.close(fig)


def plot_workspace(ws: Workspace, dataset_path, out_png) -> None:
    """The dataset's grip positions and the workspace outline (holes and notches shown)."""
    plt = pyplot()


    cols, prov = read_dataset(dataset_path)
    fig, ax = plt.subplots(figsize=(9, 4.6), constrained_layout=True)
    ax.plot(cols["x_bar"], cols["z_bar"], ".", ms=0.8, color="0.55", rasterized=True,
            label=f"grip positions of the dataset ({len(cols['x_bar'])})")
    for k, r in enumerate(ws.rings):
        rr = np.vstack([r, r[:1]])
        ax.plot(rr[:, 0], rr[:, 1], "-", color="C3", lw=1.1, label=r"outline of $\mathcal{W}$" if k == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\bar x = x / L_{gb}$")
    ax.set_ylabel(r"$\bar z = z / L_{gb}$")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"workspace W: union of the Delaunay triangles with edges <= {ws.scale:.3f} L_gb "
                 f"(area {ws.area:.2f} L_gb^2; {prov.get('dataset_version', '?')})", fontsize=9)
    with atomic_path(out_png) as tmp:
        fig.savefig(tmp, dpi=140, format="png")
    plt.close(fig)
