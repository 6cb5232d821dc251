"""Figures of the neural force manifold: the ``lambda`` and ``alpha`` manifolds (paper Fig. 5(a, b)) and the
training loss curve."""

from __future__ import annotations

import pandas as pd

from paperfold.figures import pyplot
from paperfold.figures.trajectories import manifold_panel
from paperfold.nfm.model import NFM
from paperfold.provenance import atomic_path

__all__ = ["plot_loss_curve", "plot_manifolds"]


def plot_manifolds(model: NFM, force_png, alpha_png, penalties: dict[str, float], spacing: float = 0.02,
                   pad: float = 0.3) -> None:
    """``force_png``: the lambda manifold (power-law colours so both canyons show); ``alpha_png``: alpha.

    Both cover the workspace's bounding box (plus ``pad``), show the workspace outline, grey out what lies
    outside it, and draw the ``l_s`` penalty boundaries (``penalties`` maps a label to its ``l_s_bar`` threshold).
    """
    plt = pyplot()


    ws = model.workspace_outline()
    x0, x1, z0, z1 = ws.bounds
    xlim, zlim = (max(0.0, x0 - pad), x1 + pad), (max(0.0, z0 - pad), z1 + pad)
    dv = model.meta.get("dataset_version", "?")
    titles = {"lambda": "neural force manifold", "alpha": r"$\alpha$ manifold (no-moment grip angle)"}
    for path, key in ((force_png, "lambda"), (alpha_png, "alpha")):
        fig, ax = plt.subplots(figsize=(9, 4.6), constrained_layout=True)
        im, label = manifold_panel(ax, model.predict, ws, key, penalties, xlim, zlim, spacing, labels=True)
        fig.colorbar(im, ax=ax, label=label, shrink=0.9)
        leg = ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
        leg.get_frame().set_facecolor("0.6")
        ax.set_title(f"{titles[key]} (outside $\\mathcal{{W}}$ greyed; trained on {dv})", fontsize=10)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=150, format="png")
        plt.close(fig)


def plot_loss_curve(metrics_csv, out_path) -> None:
    """Training and validation loss per epoch, with the optimiser/batch phases marked."""
    plt = pyplot()


    m = pd.read_csv(metrics_csv)
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    ax.semilogy(m["epoch"], m["train_loss"], lw=1, label="training loss")
    split = m[m["phase"] == "split"]
    ax.semilogy(split["epoch"], split["val_loss"], lw=1, label="validation loss (20 % of the families held out)")
    changes = m.index[(m["optimizer"] != m["optimizer"].shift()) | (m["batch_size"] != m["batch_size"].shift())]
    for i in changes[1:]:
        ax.axvline(m.loc[i, "epoch"], color="0.7", lw=0.7, ls="--")
        ax.text(m.loc[i, "epoch"], ax.get_ylim()[1], f" {m.loc[i, 'optimizer']} {m.loc[i, 'batch_size']}",
                rotation=90, va="top", fontsize=7, color="0.4")
    ax.axhline(1.0, color="k", lw=0.6, ls=":", label="accuracy targets")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MAE in units of the accuracy targets")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("neural force manifold training (last phase: whole dataset)")
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    plt.close(fig)
