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
