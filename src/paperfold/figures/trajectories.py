"""Trajectory figures (paper Fig. 5): paths on the lambda and alpha manifolds, and in real space."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import PowerNorm

from paperfold.defaults import MU_S, PENALTY_LS_BAR
from paperfold.figures import pyplot
from paperfold.manifold.quantities import share_above
from paperfold.provenance import atomic_path

__all__ = ["manifold_panel", "plot_trajectory", "plot_half_folds", "plot_lgb_sweep", "plot_methods",
           "network_lambda_along"]



def manifold_panel(ax, f, ws, key, penalties: dict[str, float], xlim, zlim, h: float = 0.02, labels: bool = False):
    """``key`` (``lambda`` or ``alpha``) of the manifold function ``f`` over a window, the area outside the
    workspace ``ws`` greyed, its outline, and the ``l_s`` penalty contours (``penalties``: label -> threshold).

    ``f`` is the network's ``predict`` or its tabulation; ``labels`` adds legend entries for the outline and the
    contours. Returns the colour mesh and its colour-bar label.
    """
    xs = np.arange(xlim[0], xlim[1] + h, h)
    zs = np.arange(max(zlim[0], 0.0) + 0.5 * h, zlim[1] + h, h)
    X, Z = np.meshgrid(xs, zs)
    vals = f(X, Z)
    inside = ws.contains(X, Z)
    if key == "lambda":
        im = ax.pcolormesh(xs, zs, np.clip(vals["lambda"], 0, 10), cmap="jet", norm=PowerNorm(0.3, 0, 10),
                           shading="nearest", rasterized=True)
        label = r"$\lambda = F_t / F_n$ (clipped at 10)"
    else:
        im = ax.pcolormesh(xs, zs, vals["alpha"], cmap="viridis", shading="nearest", rasterized=True)
        label = r"$\alpha$ [rad]"
    ax.pcolormesh(xs, zs, np.where(inside, np.nan, 1.0), cmap="Greys", vmin=0, vmax=1.6, alpha=0.6,
                  shading="nearest", rasterized=True)
    o = ws.outline
    ax.plot(o[:, 0], o[:, 1], "k-", lw=1.2, label=r"workspace $\mathcal{W}$" if labels else None)
    styles = ["--", ":", "-."]
    for k, (name, thr) in enumerate(sorted(penalties.items(), key=lambda kv: kv[1])):
        if not thr > 0:  # 0: no penalty region
            continue
        ls = styles[k % len(styles)]
        ax.contour(xs, zs, np.where(inside, vals["ls_bar"], np.nan), levels=[thr], colors="w", linewidths=1.2,
                   linestyles=ls)
        if labels:
            ax.plot([], [], color="w", ls=ls, lw=1.2, label=rf"penalty $\bar l_s < {thr}$ ({name})")
    ax.set_xlim(xs[0], xlim[1])
    ax.set_ylim(0, zlim[1])
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\bar x = x / L_{gb}$")
    ax.set_ylabel(r"$\bar z = z / L_{gb}$")
    return im, label


def plot_trajectory(traj_df, meta: dict, grid, ws, out_path) -> None:
    """One scenario: the path on the lambda and alpha manifolds, in real space, and lambda along it."""
    plt = pyplot()
    sc = meta["scenario"]
    xb, zb = traj_df["x_bar"].to_numpy(), traj_df["z_bar"].to_numpy()
    pad = 0.5
    xlim = (0.0, max(xb.max(), sc["goal_bar"][0]) + pad)
    zlim = (0.0, max(zb.max() + pad, 1.5))
    fig = plt.figure(figsize=(13, 7), constrained_layout=True)
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 1.0])
    axs = {"lambda": fig.add_subplot(gs[0, :2]), "alpha": fig.add_subplot(gs[1, :2]),
           "real": fig.add_subplot(gs[0, 2]), "along": fig.add_subplot(gs[1, 2])}
    for key in ("lambda", "alpha"):
        ax = axs[key]
        im, label = manifold_panel(ax, grid, ws, key, {sc["paper"]: sc["penalty_ls_bar"]}, xlim, zlim)
        vu = int(meta.get("valid_until", len(xb) - 1))
        ax.plot(xb[:vu + 1], zb[:vu + 1], "w-", lw=2.4)
        ax.plot(xb[:vu + 1], zb[:vu + 1], "m-", lw=1.2, label="planned path")
        if vu < len(xb) - 1:
            ax.plot(xb[vu:], zb[vu:], "r--", lw=1.4, label="final segment outside the model (sheet too short)")
        lim = sc.get("ls_max_bar")
        if lim is not None:
            Xl, Zl = np.meshgrid(np.linspace(*xlim, 300), np.linspace(*zlim, 200))
            ax.contour(Xl, Zl, np.where(ws.contains(Xl, Zl), grid(Xl, Zl)["ls_bar"], np.nan), levels=[lim],
                       colors="r", linewidths=0.9, linestyles=":")
        ax.plot(*sc["start_bar"], "o", mfc="none", mec="w", ms=8, label="requested start / goal")
        ax.plot(*sc["goal_bar"], "o", mfc="none", mec="w", ms=8)
        fig.colorbar(im, ax=ax, label=label, shrink=0.8)
        ax.set_title(f"on the {key} manifold (dashed: $\\bar l_s$ = {sc['penalty_ls_bar']}; red dotted: the sheet's "
                     f"limit $\\bar l_s$ = {sc.get('ls_max_bar', float('nan')):.2f})", fontsize=10)
    ax = axs["real"]
    x, z, a = traj_df["x"].to_numpy(), traj_df["z"].to_numpy(), traj_df["alpha"].to_numpy()
    ax.plot(100 * x, 100 * z, "m-", lw=1.5)
    step = max(1, len(x) // 16)
    # the sheet's direction at the grip, (-cos alpha, sin alpha): short ticks show the grip angle
    L = 0.6
    for i in range(0, len(x), step):
        ax.plot([100 * x[i], 100 * x[i] - L * np.cos(a[i])], [100 * z[i], 100 * z[i] + L * np.sin(a[i])], "k-", lw=1)
    ax.plot([0, 100 * sc["length_m"]], [0, 0], color="0.6", lw=3, solid_capstyle="butt", label="flat sheet")
    ax.axvline(100 * sc["C_m"], color="0.4", ls=":", lw=1, label=f"crease target C = {100 * sc['C_m']:.1f} cm")
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("z [cm]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"real space, $L_{{gb}}$ = {100 * sc['lgb_m']:.1f} cm\n(ticks: the sheet's direction at the grip)",
                 fontsize=10)
    ax = axs["along"]
    lam = traj_df["lambda"].to_numpy()
    ax.semilogy(np.arange(len(lam)), np.maximum(lam, 1e-4), "m-")
    mu = meta.get("mu_s", MU_S)
    ax.axhline(mu, color="k", ls="--", lw=1, label=f"$\\mu_s$ = {mu}")
    ax.set_xlabel("path point")
    ax.set_ylabel(r"$\lambda$ along the path (network)")
    ax.legend(fontsize=8)
    share = meta.get("share_above_mu_s")
    ax.set_title(f"max $\\lambda$ {meta.get('max_lambda', np.nan):.3f}; {100 * (share or 0):.0f} % of points above "
                 f"$\\mu_s$\nplanned in {1e3 * meta.get('plan_seconds', np.nan):.1f} ms", fontsize=10)
    fig.suptitle(f"{sc['paper']} C = {sc['C_m']} m ({meta.get('method', 'nfm')})")
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def plot_half_folds(trajs: list, grid, ws, out_path, penalty: float = PENALTY_LS_BAR) -> None:
    """Paper Fig. 5(a)-(c): the half-fold paths of several papers on both manifolds and in real space.

    ``trajs`` is a list of ``(DataFrame, sidecar dict)``; the penalty contours are those of their papers.
    """
    plt = pyplot()
    fig = plt.figure(figsize=(13, 9), constrained_layout=True)
    gs = fig.add_gridspec(2, 2)
    axl, axa, axr = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])
    xmax = max(df["x_bar"].max() for df, _ in trajs) + 0.5
    zmax = max(df["z_bar"].max() for df, _ in trajs) + 0.5
    colors = plt.cm.autumn(np.linspace(0, 0.8, len(trajs)))
    for ax, key in ((axl, "lambda"), (axa, "alpha")):
        levels: dict[float, list[str]] = {}
        for _, meta in trajs:
            levels.setdefault(float(meta["scenario"]["penalty_ls_bar"]), []).append(meta["scenario"]["paper"])
        penalties = {", ".join(v): k for k, v in levels.items()}
        im, label = manifold_panel(ax, grid, ws, key, penalties, (0, xmax), (0, zmax))
        fig.colorbar(im, ax=ax, label=label, shrink=0.8)
        for (df, meta), c in zip(trajs, colors):
            ax.plot(df["x_bar"], df["z_bar"], "-", color="w", lw=2.6)
            ax.plot(df["x_bar"], df["z_bar"], "-", color=c, lw=1.4,
                    label=f"$L_{{gb}}$ = {meta['scenario']['lgb_m']} m")
        ax.legend(fontsize=8, loc="upper right")
        ax.set_title(f"half folds on the {key} manifold", fontsize=10)
    for (df, meta), c in zip(trajs, colors):
        sc = meta["scenario"]
        axr.plot(100 * df["x"], 100 * df["z"], "-", color=c, lw=1.6,
                 label=f"{sc['paper']}: $L_{{gb}}$ = {sc['lgb_m']} m, C = {100 * sc['C_m']:.1f} cm")
    axr.set_aspect("equal")
    axr.set_xlabel("x [cm]")
    axr.set_ylabel("z [cm]")
    axr.legend(fontsize=8)
    axr.set_title("the same paths in real space (what the robot follows)", fontsize=10)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def plot_lgb_sweep(results: list, out_path, start_m, goal_m) -> None:
    """Paper Fig. 5(d): paths for several ``L_gb`` between the same real start and goal.

    ``results``: list of ``(lgb, Trajectory or None, error message or None)``.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 5), constrained_layout=True)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(results)))
    for (lgb, traj, err), c in zip(results, colors):
        if traj is None:
            ax.plot([], [], " ", label=f"$L_{{gb}}$ = {lgb} m: no plan ({err[:60]}...)")
            continue
        ax.plot(100 * traj.x_bar * lgb, 100 * traj.z_bar * lgb, "-", color=c, lw=1.6,
                label=f"$L_{{gb}}$ = {lgb} m (max $\\lambda$ {np.nanmax(traj.lam):.2f})")
    ax.plot(100 * start_m[0], 100 * start_m[1], "ko", mfc="none", label="start / goal")
    ax.plot(100 * goal_m[0], 100 * goal_m[1], "ko", mfc="none")
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("z [cm]")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("the material changes the policy: same real start and goal, several $L_{gb}$", fontsize=10)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def network_lambda_along(model, x_bar, z_bar, mu_s: float) -> tuple[np.ndarray, float | None, float]:
    """``lambda`` along a path by the network (NaN outside its workspace), the share of the points *inside W*
    above ``mu_s`` (points outside are unknown, neither above nor below; ``None`` if none is inside) and the
    share of points outside W."""
    p = model.predict(np.asarray(x_bar, float), np.asarray(z_bar, float))
    inside = np.asarray(p["in_workspace"], bool)
    lam = np.where(inside, p["lambda"], np.nan)
    return lam, share_above(p["lambda"], mu_s, known=inside), float(np.mean(~inside))


def plot_methods(paths: dict, model, out_path, mu_s: float = MU_S) -> None:
    """One scenario's planner and baseline paths in real space, and ``lambda`` along each as the network
    sees it (one model judging all three; NaN outside the network's workspace, drawn as gaps).

    ``paths`` maps a method name to ``(DataFrame, sidecar dict)``; a failed method has an empty frame.
    """
    plt = pyplot()
    fig, (ax, axl) = plt.subplots(1, 2, figsize=(13, 4.6), constrained_layout=True,
                                  gridspec_kw={"width_ratios": [1.4, 1]})
    styles = {"nfm": ("m", "NFM planner"), "sota": ("tab:blue", "SOTA (Petrik et al.)"),
              "intuitive": ("tab:green", "intuitive semicircle")}
    sc = None
    for method, (df, meta) in paths.items():
        color, label = styles.get(method, ("k", method))
        sc = meta.get("scenario", sc)
        if df.empty:
            ax.plot([], [], " ", label=f"{label}: failed ({meta.get('reason', '')[:50]})")
            continue
        ax.plot(100 * df["x"], 100 * df["z"], "-", color=color, lw=1.6, label=label)
        lam, share, outside = network_lambda_along(model, df["x_bar"].to_numpy(), df["z_bar"].to_numpy(), mu_s)
        s = np.linspace(0, 1, len(lam))
        share_txt = ("no point in $\\mathcal{W}$" if share is None
                     else f"{100 * share:.0f} % of its points in W above $\\mu_s$")
        axl.semilogy(s, np.maximum(lam, 1e-4), "-", color=color,
                     label=f"{label}: {share_txt}, {100 * outside:.0f} % outside $\\mathcal{{W}}$ (unknown)")
    if sc is not None:
        ax.plot([0, 100 * sc["length_m"]], [0, 0], color="0.6", lw=3, solid_capstyle="butt")
        ax.axvline(100 * sc["C_m"], color="0.4", ls=":", lw=1)
        fig.suptitle(f"{sc['paper']} C = {sc['C_m']} m ($L_{{gb}}$ = {sc['lgb_m']} m): the planner and the baselines")
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("z [cm]")
    ax.legend(fontsize=8, loc="upper left")
    axl.axhline(mu_s, color="k", ls="--", lw=1)
    axl.set_xlabel("fraction of the path")
    axl.set_ylabel(r"$\lambda$ by the network")
    axl.legend(fontsize=7, loc="lower left")
    axl.set_title(r"friction demand along each path, by the same network (dashed: $\mu_s$)", fontsize=10)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
