"""Figures of the simulated experiments: the fold boxplots (paper Fig. 9), side views of executions (Fig. 6) and the
animation of one execution (``paperfold execute --animation``).

The side views and the animation draw an *unperturbed* execution with every accepted shape kept, in metres
(:func:`paperfold.referee.planar.execute.execution_frames` runs it; this module only draws): ``x`` along the table and
``z`` up, with equal aspect. The far edge's start (``x = l``) and end (``x = l + d``) are marked so the
sliding ``d`` shows.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.gridspec import GridSpec

from paperfold.defaults import MU_S
from paperfold.experiments.tables import METHOD_ORDER
from paperfold.figures import pyplot
from paperfold.provenance import atomic_path
from paperfold.referee.core import FAILED, ExecutionFrames

__all__ = ["METHOD_COLORS", "METHOD_LABELS", "MIN_FOLD_SPAN_CM", "fold_boxplots_figure", "friction_sensitivity_figure",
           "plot_executions", "plot_fold_boxplots", "plot_friction_sensitivity", "write_animation"]

METHOD_LABELS = {"intuitive": "intuitive", "sota": "SOTA", "nfm_open": "NFM open loop",
                 "closed_loop": "NFM closed loop", "sheet_open": "sheet plan open loop",
                 "sheet_closed": "sheet plan closed loop"}
#: tick labels of the boxplots (the paper's Table II abbreviations), written upright: six side by side in a panel
#: of under 2 inches leave each about a fifth of an inch, less than one word's width at any readable size
METHOD_SHORT = {"intuitive": "INT", "sota": "SOTA", "nfm_open": "NFM open", "closed_loop": "NFM closed",
                "sheet_open": "sheet open", "sheet_closed": "sheet closed"}
#: the smallest fold-length span [cm] of a panel's y axis: a line of folds equal to a few micrometres is drawn flat
#: at its value, not stretched over the panel's height
MIN_FOLD_SPAN_CM = 1.0
METHOD_COLORS = {"intuitive": "tab:red", "sota": "tab:orange", "nfm_open": "tab:blue", "closed_loop": "tab:green",
                 "sheet_open": "tab:purple", "sheet_closed": "tab:brown"}


def _instants(n_shapes: int, k: int) -> np.ndarray:
    return np.unique(np.round(np.linspace(0, n_shapes - 1, k)).astype(int)) if n_shapes else np.array([], int)


def _edge_marks(ax, fr: ExecutionFrames, z0: float = 0.0) -> None:
    x_end = fr.length_m + fr.sliding_m
    ax.plot([fr.length_m], [z0], "o", ms=6, mfc="none", mec="k", zorder=5, label="far edge: start")
    ax.plot([x_end], [z0], "x", ms=7, color="crimson", mew=2, zorder=5, label="far edge: end")
    if abs(fr.sliding_m) > 1e-4:
        ax.annotate("", xy=(x_end, z0 + 0.004), xytext=(fr.length_m, z0 + 0.004),
                    arrowprops=dict(arrowstyle="->", color="crimson", lw=1.2))


def plot_executions(frames: dict, scenario: str, out_path, instants: int = 5) -> None:
    """Side views of each method's unperturbed execution at ``instants`` evenly spaced steps (paper Fig. 6).

    ``frames``: method -> :class:`ExecutionFrames`, or a string (why that method has no execution, e.g. a
    failed plan), drawn as a note in its panel.
    """
    plt = pyplot()
    methods = list(frames)
    fig, axes = plt.subplots(len(methods), 1, figsize=(10.5, 2.4 * len(methods) + 0.6), squeeze=False)
    xs, zs = [0.0], [0.0]
    for fr in frames.values():
        if isinstance(fr, ExecutionFrames):
            for q in fr.shapes_m:
                xs += [float(q[:, 0].min()), float(q[:, 0].max())]
                zs.append(float(q[:, 1].max()))
            xs.append(fr.length_m + fr.sliding_m)
    xlim = (min(xs) - 0.01, max(xs) + 0.02)
    zlim = (-0.01, max(zs) + 0.015)
    cmap = plt.get_cmap("viridis")
    for ax, m in zip(axes[:, 0], methods):
        fr = frames[m]
        ax.axhline(0.0, color="0.5", lw=2, zorder=0)
        ax.set_title(METHOD_LABELS.get(m, m), loc="left", fontsize=10)
        if not isinstance(fr, ExecutionFrames):
            ax.text(0.5, 0.5, str(fr), transform=ax.transAxes, ha="center", va="center", fontsize=9, wrap=True)
        else:
            idx = _instants(len(fr.shapes_m), instants)
            for j, i in enumerate(idx):
                q = fr.shapes_m[i]
                ax.plot(q[:, 0], q[:, 1], color=cmap(j / max(len(idx) - 1, 1)), lw=1.6,
                        label=f"step {i}/{len(fr.shapes_m) - 1}")
                ax.plot(q[-1, 0], q[-1, 1], "s", ms=4, color=cmap(j / max(len(idx) - 1, 1)))
            _edge_marks(ax, fr)
            txt = (f"sliding d = {1e3 * fr.sliding_m:.1f} mm, fold {1e2 * fr.fold_length_m:.2f} cm "
                   f"(C/2 = {1e2 * fr.target_m:.2f} cm)")
            if fr.failure:
                txt += f"\nstopped after waypoint {fr.completed_waypoints} of {fr.waypoints}"
            ax.set_title(txt, loc="right", fontsize=8)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
        ax.set_xlim(*xlim)
        ax.set_ylim(*zlim)
        ax.set_aspect("equal")
        ax.set_ylabel("z [m]")
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(f"{scenario}: side views of the unperturbed executions (the gripper's end as a square)",
                 fontsize=10)
    fig.tight_layout()
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def write_animation(fr: ExecutionFrames, out_path, title: str = "", max_frames: int = 60, fps: int = 12) -> int:
    """A GIF of the side view of one execution (matplotlib ``FuncAnimation`` + ``PillowWriter``), written
    atomically. Returns the number of frames."""
    plt = pyplot()
    if not fr.shapes_m:
        raise ValueError("the execution kept no shapes")
    idx = _instants(len(fr.shapes_m), min(max_frames, len(fr.shapes_m)))
    allq = np.concatenate([fr.shapes_m[i] for i in idx])
    xlim = (min(0.0, allq[:, 0].min()) - 0.01, max(allq[:, 0].max(), fr.length_m + fr.sliding_m) + 0.02)
    zlim = (-0.01, allq[:, 1].max() + 0.015)
    fig, ax = plt.subplots(figsize=(8, 8 * (zlim[1] - zlim[0]) / (xlim[1] - xlim[0]) + 1.0), dpi=80)
    ax.axhline(0.0, color="0.5", lw=2, zorder=0)
    ax.plot([fr.length_m], [0.0], "o", ms=6, mfc="none", mec="k", label="far edge: start")
    (line,) = ax.plot([], [], color=METHOD_COLORS.get(fr.method, "tab:blue"), lw=2)
    (grip,) = ax.plot([], [], "s", ms=5, color="k")
    (edge,) = ax.plot([], [], "x", ms=7, color="crimson", mew=2, label="far edge: now")
    text = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    ax.set_xlim(*xlim)
    ax.set_ylim(*zlim)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.legend(loc="upper right", fontsize=8, frameon=False)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()

    def update(j):
        q = fr.shapes_m[idx[j]]
        line.set_data(q[:, 0], q[:, 1])
        grip.set_data([q[-1, 0]], [q[-1, 1]])
        edge.set_data([q[0, 0]], [q[0, 1]])
        text.set_text(f"step {idx[j]}/{len(fr.shapes_m) - 1}   sliding {1e3 * (q[0, 0] - fr.length_m):.1f} mm")
        return line, grip, edge, text

    anim = FuncAnimation(fig, update, frames=len(idx), blit=False)
    with atomic_path(out_path) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return len(idx)


def _split(values: np.ndarray) -> tuple[float, float] | None:
    """Where a broken axis goes: the largest gap in ``values`` when it is over half their range (and the range
    over 1 cm); ``None`` for one cluster."""
    v = np.sort(values[np.isfinite(values)])
    if v.size < 2 or v[-1] - v[0] < 1.0:
        return None
    gaps = np.diff(v)
    i = int(np.argmax(gaps))
    return (float(v[i]), float(v[i + 1])) if gaps[i] > 0.5 * (v[-1] - v[0]) else None


def _boxes(ax, data: list, methods: list) -> None:
    for k, (m, d) in enumerate(zip(methods, data)):
        if len(d):
            bp = ax.boxplot([d], positions=[k], widths=0.6, patch_artist=True, showfliers=True,
                            medianprops=dict(color="k"), flierprops=dict(ms=3))
            for b in bp["boxes"]:
                b.set_facecolor(METHOD_COLORS.get(m, "0.7"))
                b.set_alpha(0.75)
            ax.plot(np.full(len(d), k) + np.linspace(-0.15, 0.15, len(d)), d, ".", ms=2.5, color="k", alpha=0.6)
    ax.set_xlim(-0.6, len(methods) - 0.4)


def _na(ax, data: list, methods: list) -> None:
    """"N/A" in the middle of the panel where a method has no figure (placed in axes height: a data height
    outside a broken axis's part would put it far outside the figure, which ``bbox_inches="tight"`` follows)."""
    for k, d in enumerate(data):
        if not len(d):
            ax.text(k, 0.5, "N/A", ha="center", va="center", fontsize=8, rotation=90, color="0.3",
                    transform=ax.get_xaxis_transform())


def _method_ticks(ax, methods: list) -> None:
    """The methods' short names under a panel, upright (:data:`METHOD_SHORT`), and its values without an offset."""
    ax.set_xticks(range(len(methods)), [METHOD_SHORT.get(m, m) for m in methods], fontsize=7, rotation=90)
    _plain_axis(ax)


def _plain_axis(ax) -> None:
    """The y axis's tick labels as plain numbers: no offset (``1e-5+9.9999``) and no scientific notation."""
    try:
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    except AttributeError:  # a formatter of another kind (not ScalarFormatter): nothing to turn off
        pass


def _min_span(ax, span: float) -> None:
    """Widen the y axis about its middle to at least ``span`` (data units)."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def plot_fold_boxplots(df, out_path, scenarios=None, methods=None) -> None:
    """Fold length [cm] (target ``C/2`` dashed) and spin error [deg] per scenario, the methods side by side, like
    the paper's Fig. 9; a scenario whose fold lengths fall in two clusters far apart (the intuitive baseline far
    below the rest) gets a broken axis. Trials without a figure (failed plans) are written as N/A."""
    fig = fold_boxplots_figure(df, scenarios, methods)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    pyplot().close(fig)


def fold_boxplots_figure(df, scenarios=None, methods=None):
    """The figure of :func:`plot_fold_boxplots` (open: the caller saves and closes it)."""
    plt = pyplot()
    scen = list(dict.fromkeys(df["scenario"])) if scenarios is None else list(scenarios)
    present = set(df["method"])
    meth = list(methods) if methods is not None else (
        [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER)))
    fig = plt.figure(figsize=(1.0 + 1.9 * len(scen), 7.0))
    outer = GridSpec(2, len(scen), figure=fig, height_ratios=[1.5, 1.0], hspace=0.35, wspace=0.55)
    for j, s in enumerate(scen):
        g = df[df["scenario"] == s]
        target = 100 * float(g["target_fold_length_m"].iloc[0]) if len(g) else math.nan
        ok = g[~g["status"].isin(FAILED)]
        fold = [100 * ok.loc[ok["method"] == m, "fold_length_m"].dropna().to_numpy(float) for m in meth]
        spin = [ok.loc[ok["method"] == m, "spin_error_deg"].dropna().to_numpy(float) for m in meth]
        allv = np.concatenate(fold + [np.array([target])])
        cut = _split(allv)
        if cut is None:
            axs = [fig.add_subplot(outer[0, j])]
            lims = [None]
        else:
            sub = outer[0, j].subgridspec(2, 1, hspace=0.08)
            axs = [fig.add_subplot(sub[0]), fig.add_subplot(sub[1])]
            hi, lo = allv[allv >= cut[1]], allv[allv <= cut[0]]
            pad = lambda a: max(0.15, 0.12 * (a.max() - a.min()))  # noqa: E731
            lims = [(hi.min() - pad(hi), hi.max() + pad(hi)), (lo.min() - pad(lo), lo.max() + pad(lo))]
        for ax, lim in zip(axs, lims):
            _boxes(ax, fold, meth)
            ax.axhline(target, ls="--", color="k", lw=1, label="C/2")
            if lim is not None:
                ax.set_ylim(*lim)
        if cut is not None:  # the break marks of a broken axis
            axs[0].spines["bottom"].set_visible(False)
            axs[1].spines["top"].set_visible(False)
            axs[0].tick_params(bottom=False, labelbottom=False)
            kw = dict(marker=[(-1, -0.5), (1, 0.5)], ms=10, ls="none", color="k", mec="k", mew=1, clip_on=False)
            axs[0].plot([0, 1], [0, 0], transform=axs[0].transAxes, **kw)
            axs[1].plot([0, 1], [1, 1], transform=axs[1].transAxes, **kw)
        _na(axs[0], fold, meth)
        axs[0].set_title(s, fontsize=10)
        _method_ticks(axs[-1], meth)
        if j == 0:
            axs[0].set_ylabel("fold length [cm]")
            axs[0].legend(loc="best", fontsize=7, frameon=False)
        ax = fig.add_subplot(outer[1, j])
        _boxes(ax, spin, meth)
        ax.axhline(0.0, color="k", lw=0.8)
        _na(ax, spin, meth)
        _method_ticks(ax, meth)
        if j == 0:
            ax.set_ylabel("spin error [deg]")
    fig.suptitle("Simulated fold length (target C/2 dashed) and spin error per scenario and method", fontsize=11)
    return fig


def plot_friction_sensitivity(df, out_path, scenarios=None) -> None:
    """Fold length [cm] against the table's friction ``mu`` (:mod:`paperfold.experiments.friction`'s long table),
    one panel per scenario, the methods as lines (a cell without a fold is left out of its line and marked with
    its status at the panel's foot), the paper's Table II values as markers with their sigma at the measured
    ``mu_s``, ``C/2`` dashed and ``mu_s`` (the paper's measured friction) as a vertical line. The fold-length axis
    shows plain values and spans at least :data:`MIN_FOLD_SPAN_CM`, so a line of equal folds is drawn flat."""
    fig = friction_sensitivity_figure(df, scenarios)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    pyplot().close(fig)


def friction_sensitivity_figure(df, scenarios=None):
    """The figure of :func:`plot_friction_sensitivity` (open: the caller saves and closes it)."""
    plt = pyplot()
    scen = list(dict.fromkeys(df["scenario"])) if scenarios is None else [s for s in scenarios
                                                                          if s in set(df["scenario"])]
    present = set(df["method"])
    meth = [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))
    ncol = min(4, max(1, len(scen)))
    nrow = int(math.ceil(len(scen) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 3.1 * nrow), squeeze=False)
    marks = {"no_fold": "x", "infeasible": "v", "no_trajectory": "_", "error": "1"}
    for ax, s in zip(axes.flat, scen):
        g = df[df["scenario"] == s]
        ax.axhline(100 * float(g["target_fold_length_m"].iloc[0]), ls="--", color="k", lw=1, label="C/2")
        ax.axvline(MU_S, color="0.5", lw=1, ls=":", label=f"mu_s = {MU_S} (paper)")
        for k, m in enumerate(meth):
            h = g[g["method"] == m].sort_values("mu")
            if h.empty:
                continue
            c = METHOD_COLORS.get(m)
            fold = 100 * h["fold_length_m"].where(h["status"].isin(("completed", "incomplete")))
            ax.plot(h["mu"], fold, "o-", color=c, ms=4, lw=1.4, label=METHOD_LABELS.get(m, m))
            for st, mk in marks.items():
                bad = h[h["status"] == st]
                if len(bad):
                    ax.plot(bad["mu"], np.zeros(len(bad)) + 0.02 + 0.05 * k, mk, color=c, ms=7,
                            transform=ax.get_xaxis_transform(), clip_on=False,
                            label=f"{METHOD_LABELS.get(m, m)}: {st.replace('_', ' ')}")
            ref = h["paper_fold_cm"].iloc[0] if "paper_fold_cm" in h else math.nan
            if math.isfinite(ref):
                ax.errorbar([MU_S], [ref], yerr=[h["paper_sigma_cm"].iloc[0]], fmt="*", color=c, ms=11, mec="k",
                            mew=0.6, capsize=3, label=f"{METHOD_LABELS.get(m, m)}: paper (Table II)")
        ax.set_title(s, fontsize=10)
        ax.set_xlabel("table friction mu (mu_k = mu_s)", fontsize=8)
        ax.set_ylabel("fold length [cm]", fontsize=8)
        ax.tick_params(labelsize=7)
        _plain_axis(ax)
        _min_span(ax, MIN_FOLD_SPAN_CM)
    for ax in list(axes.flat)[len(scen):]:
        ax.set_visible(False)
    handles, labels = {}, []
    for ax in axes.flat:
        for hd, lb in zip(*ax.get_legend_handles_labels()):
            if lb not in handles:
                handles[lb] = hd
                labels.append(lb)
    fig.legend([handles[lb] for lb in labels], labels, loc="lower center", ncol=4, fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, -0.02 - 0.025 * (len(labels) // 4)))
    fig.suptitle("Open-loop fold length against the table's friction (one unperturbed execution per point; "
                 "markers at the foot: no fold x, infeasible v)", fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 0.96))
    return fig
