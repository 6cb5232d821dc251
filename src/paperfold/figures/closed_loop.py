"""The closed-loop figure (``results/figures/closed_loop/{scenario}.png``): open against closed loop per step.

Two panels against the feedback step (frame ``k`` = the camera frame after part ``k``; frame 0 is taken
before any motion):

- the sliding ``Δx``: measured by perception (markers) and the simulator's truth (lines);
- the fold error *if the crease were made now, where the controller aims*: the edge put down at
  ``x = C + s_k``, ``s_k`` the shift the controller has applied to the rest of the path after frame ``k``
  (closed loop: the ``Δx`` measured then, the last replan's for the final frame; open loop: 0), so the
  error is ``(s_k - d_k) / 2`` with ``d_k`` the true sliding (docs/design.md section 7: every millimetre of
  sliding costs half a millimetre of fold). Its value at the last frame is the trial's fold error (for a
  sheet with jitter, up to the last waypoint's jitter); the trial's own figure is marked beside it.

A trial is the dict of :func:`paperfold.online.trial.fold_trial`. A grey band marks the paper's +-1-2 mm.
"""

from __future__ import annotations

import numpy as np

from paperfold.figures import pyplot
from paperfold.provenance import atomic_path

__all__ = ["aimed_fold_error", "plot_closed_loop"]


def aimed_fold_error(trial: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(frames, fold error [m] per frame)`` of a trial (module docstring); frames without the truth or after
    a stop are left out."""
    shift, ks, err = 0.0, [], []
    closed = bool(trial.get("closed_loop", True))
    for st in trial["steps"]:
        if st["dx_true_m"] is None:
            continue
        if closed and st["status"] in ("ok", "start_moved", "perception_failed") and st["dx_measured_m"] is not None:
            shift = float(st["dx_measured_m"])  # the replan after this frame shifted the rest of the path
        ks.append(int(st["step"]))
        err.append(0.5 * (shift - float(st["dx_true_m"])))
    return np.array(ks), np.array(err)


def plot_closed_loop(trials: list[tuple[str, dict]], scenario: str, out_path, note: str = "") -> None:
    """The figure for ``scenario`` from ``(label, trial)`` pairs (open and closed loop, maybe seeded too).

    A label containing ``seed`` is drawn dashed; closed-loop trials in blue, open-loop ones in orange.
    """
    plt = pyplot()


    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.0), constrained_layout=True)
    for label, tr in trials:
        colour = "tab:blue" if tr.get("closed_loop") else "tab:orange"
        ls = "--" if "seed" in label else "-"
        steps = [s for s in tr["steps"] if s["dx_true_m"] is not None]
        k = np.array([s["step"] for s in steps])
        true = 1e3 * np.array([s["dx_true_m"] for s in steps])
        a1.plot(k, true, ls=ls, color=colour, lw=1.5, label=f"{label}: true")
        meas = [(s["step"], s["dx_measured_m"]) for s in steps if s["dx_measured_m"] is not None]
        if meas:
            km, dm = np.array(meas, dtype=float).T
            a1.plot(km, 1e3 * dm, ls="none", marker="o" if ls == "-" else "s", mfc="none", color=colour,
                    label=f"{label}: measured")
        ke, err = aimed_fold_error(tr)
        a2.plot(ke, 1e3 * err, ls=ls, marker=".", color=colour, lw=1.5, label=label)
        fe = tr.get("fold_error_m")
        if fe is not None and np.isfinite(fe) and len(ke):
            a2.plot([ke[-1] + 0.15], [1e3 * fe], ls="none", marker="*", ms=10, color=colour)
        if not tr.get("completed", True) and len(ke):
            a2.annotate("stopped", (ke[-1], 1e3 * err[-1]), textcoords="offset points", xytext=(4, 6),
                        color=colour, fontsize=8)
    a1.set_xlabel("feedback step (frame after part k)")
    a1.set_ylabel(r"sliding $\Delta x$ of the far edge [mm]")
    a1.set_title(f"{scenario}: sliding, perception vs simulator")
    a1.legend(fontsize=7)
    a2.axhspan(-2, 2, color="0.92", zorder=0)
    a2.axhspan(-1, 1, color="0.85", zorder=0)
    a2.axhline(0, color="k", lw=0.8)
    a2.set_xlabel("feedback step (frame after part k)")
    a2.set_ylabel("fold error if creased at the current aim [mm]")
    a2.set_title(f"{scenario}: fold error (star: the trial's)")
    a2.legend(fontsize=7)
    for a in (a1, a2):
        a.xaxis.get_major_locator().set_params(integer=True)
        a.grid(alpha=0.3)
    if note:
        fig.supxlabel(note, fontsize=7, color="0.3")
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
