"""The figure modules (paperfold.figures): what they draw keeps its size and its content."""

from __future__ import annotations

import math

import pandas as pd

from paperfold.experiments.grid import COLUMNS


def _rows(scenario, method, folds, status=None):
    """Trial rows of the grid's schema with these fold lengths [m] (an A4 half fold, C / 2 = 14.85 cm)."""
    out = []
    for k, f in enumerate(folds):
        st = (status or ["completed"] * len(folds))[k]
        out.append({c: None for c in COLUMNS} | {
            "scenario": scenario, "paper": "A4", "crease": "half", "C_m": 0.297, "width_m": 0.21, "method": method,
            "trial": k, "status": st, "target_fold_length_m": 0.1485, "fold_length_m": f,
            "fold_error_m": f - 0.1485, "sliding_m": 0.297 - 2 * f, "spin_error_deg": 0.0,
            "snap_events": 0, "cpu_seconds": 1.0, "failure": "" if st == "completed" else f"{st} reason"})
    return out


def test_boxplots_with_a_broken_axis_and_a_failed_method_keep_their_size(tmp_path):
    """A broken axis (the semicircle's 27.9 cm far above the rest) and a method with no fold (N/A): the N/A
    label stays inside its panel, so the figure keeps its size (a label written at the target's data height
    outside the axis part would make the saved figure grow to follow it)."""
    from PIL import Image

    from paperfold.figures.experiments import plot_fold_boxplots

    df = pd.DataFrame(_rows("CB_half", "intuitive", [0.2794, 0.2795, 0.2793])
                      + _rows("CB_half", "sota", [math.nan] * 3, status=["no_fold"] * 3)
                      + _rows("CB_half", "closed_loop", [0.1246, 0.1248, 0.1245]))
    out = tmp_path / "box.png"
    plot_fold_boxplots(df, out)
    width, height = Image.open(out).size
    assert height < 1000 and width < 1000, (width, height)


def _overlaps(boxes) -> list:
    """The pairs of neighbouring bounding boxes (display units) that overlap."""
    boxes = sorted(boxes, key=lambda b: b.x0)
    return [(a, b) for a, b in zip(boxes, boxes[1:]) if a.overlaps(b)]


def test_boxplot_method_labels_do_not_overlap():
    """Six methods under each of nine panels, at the size the figure is written: no two tick labels of a panel
    overlap."""
    from paperfold.experiments.tables import METHOD_ORDER
    from paperfold.figures import pyplot
    from paperfold.figures.experiments import fold_boxplots_figure

    scen = ["A4_0.25", "A4_half", "US_0.20", "US_half", "CB_0.20", "CB_half", "OR_0.30", "A4n_half", "CBn_half"]
    df = pd.DataFrame([r for s in scen for m in METHOD_ORDER for r in _rows(s, m, [0.148, 0.1485, 0.149])])
    fig = fold_boxplots_figure(df, scen, list(METHOD_ORDER))
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        labelled = [ax for ax in fig.axes if any(t.get_text() for t in ax.get_xticklabels())]
        assert len(labelled) == 2 * len(scen)
        for ax in labelled:
            boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_text()]
            assert len(boxes) == len(METHOD_ORDER)
            assert not _overlaps(boxes), [t.get_text() for t in ax.get_xticklabels()]
    finally:
        pyplot().close(fig)


def test_friction_panel_of_equal_folds_has_no_offset_and_a_flat_line():
    """A line of folds equal to within micrometres (CB_0.20's sheet plan: 9.99998 cm at every friction) is drawn
    with plain tick labels (no ``1e-5+9.9999`` offset) on an axis of at least MIN_FOLD_SPAN_CM."""
    from paperfold.figures import pyplot
    from paperfold.figures.experiments import MIN_FOLD_SPAN_CM, friction_sensitivity_figure

    mus = [0.08, 0.12, 0.18, 0.25, 0.35]
    folds = [0.0999999785, 0.0999999762, 0.099999973, 0.0999999703, 0.099999969]
    df = pd.DataFrame([{"scenario": "CB_0.20", "method": "sheet_open", "mu": mu, "status": "completed",
                        "fold_length_m": f, "target_fold_length_m": 0.1} for mu, f in zip(mus, folds)]
                      + [{"scenario": "CB_0.20", "method": "intuitive", "mu": mu, "status": "no_fold",
                          "fold_length_m": math.nan, "target_fold_length_m": 0.1} for mu in mus])
    fig = friction_sensitivity_figure(df, ["CB_0.20"])
    try:
        fig.canvas.draw()
        ax = fig.axes[0]
        assert ax.yaxis.get_offset_text().get_text() == ""
        lo, hi = ax.get_ylim()
        assert hi - lo >= MIN_FOLD_SPAN_CM - 1e-9 and lo < 10.0 < hi
        labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
        assert labels and all("e" not in s and len(s) <= 5 for s in labels), labels
    finally:
        pyplot().close(fig)
