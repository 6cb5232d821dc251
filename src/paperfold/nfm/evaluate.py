"""Accuracy of a trained network against DER solves it never saw, and the manifold figures (paper Fig. 5)."""

from __future__ import annotations

import json

import numpy as np

from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.quantities import sheet_demand
from paperfold.nfm.model import NFM
from paperfold.provenance import atomic_write_text, dumps, file_sha256, provenance_record, sidecar_path

__all__ = ["accuracy", "sheet_demand_accuracy", "QUANTITIES", "SHEET_DEMAND_TARGET", "evaluate_files"]

#: the predicted quantities that are checked, and their accuracy targets (the median where lambda < 1)
QUANTITIES = {"lambda": 0.003, "alpha": 1e-3, "ls_bar": 0.006}
#: the accuracy target of the whole sheet's friction demand D (the median where D < 1, docs/planning.md)
SHEET_DEMAND_TARGET = 1e-3


def accuracy(model: NFM, cols: dict[str, np.ndarray], lam_max: float = 1.0) -> dict:
    """Errors of the network on held-out DER samples where the DER's ``lambda < lam_max``.

    Returns, per quantity, the median, 90th percentile and maximum absolute error, the count of points, and
    how many of them the model's workspace outline contains (all are inside the data's range; a few sit on
    the outline's rim).
    """
    sel = np.asarray(cols["lambda"]) < lam_max
    if not np.any(sel):
        raise ValueError(f"no held-out samples with lambda < {lam_max}")
    pred = model.predict(cols["x_bar"][sel], cols["z_bar"][sel])
    out: dict = {"points": int(sel.sum()), "lambda_below": lam_max,
                 "in_workspace": int(np.count_nonzero(pred["in_workspace"]))}
    for k, target in QUANTITIES.items():
        err = np.abs(pred[k] - np.asarray(cols[k])[sel])
        out[k] = {"median": float(np.median(err)), "p90": float(np.percentile(err, 90)),
                  "max": float(err.max()), "target_median": target, "meets_target": bool(np.median(err) <= target)}
    return out


def sheet_demand_accuracy(model: NFM, cols: dict[str, np.ndarray], length_bar: float, ls_max_bar: float,
                          d_max: float = 1.0) -> dict:
    """Errors of the network's whole-sheet friction demand ``D = |F_x| / (F_n + l - l_s)`` for a sheet of
    ``length_bar`` on held-out DER samples where the DER's ``D < d_max`` and ``l_s <= ls_max_bar`` (the part of the
    manifold the sheet planner may use): median, 90th percentile and maximum ``|D_net - D_DER|``, and the same of
    ``F_n`` relative to ``1 + F_n``."""
    ls = np.asarray(cols["ls_bar"], dtype=float)
    d_true = sheet_demand(cols["fx_bar"], cols["fn_bar"], ls, length_bar)
    sel = (d_true < d_max) & (ls <= ls_max_bar)
    out: dict = {"length_bar": float(length_bar), "ls_max_bar": float(ls_max_bar), "demand_below": d_max,
                 "points": int(sel.sum())}
    if not np.any(sel):
        return out
    pred = model.predict(cols["x_bar"][sel], cols["z_bar"][sel])
    d_pred = sheet_demand(pred["fx_bar"], pred["fn_bar"], pred["ls_bar"], length_bar)
    fn = np.asarray(cols["fn_bar"], dtype=float)[sel]
    for k, err in (("D", np.abs(d_pred - d_true[sel])), ("fn_rel", np.abs(pred["fn_bar"] - fn) / (1.0 + fn))):
        out[k] = {"median": float(np.median(err)), "p90": float(np.percentile(err, 90)), "max": float(err.max())}
    out["D"].update(target_median=SHEET_DEMAND_TARGET, meets_target=bool(out["D"]["median"] <= SHEET_DEMAND_TARGET))
    return out


def _train_seconds(model_path):
    """The training time from the model's sidecar (kept out of the checkpoint's bytes), or None."""
    side = sidecar_path(model_path)
    return json.loads(side.read_text()).get("train_seconds") if side.is_file() else None


def evaluate_files(model_path, holdout_path, out_json, sheets: dict | None = None) -> dict:
    """:func:`accuracy` of a checkpoint on a held-out file, written as JSON with provenance; with ``sheets``
    (``{paper: (length_bar, ls_max_bar)}``) also :func:`sheet_demand_accuracy` per paper, under ``sheet_demand``."""
    model = NFM.load(model_path)
    cols, hprov = read_dataset(holdout_path)
    acc = accuracy(model, cols)
    if sheets:
        acc["sheet_demand"] = {p: sheet_demand_accuracy(model, cols, float(lb), float(lm))
                               for p, (lb, lm) in sheets.items()}
    # beside the held-out families: the same errors on the training's validation families (whole l_s families
    # left out of the split phase; the last phase trains on them too), as recorded at the end of that phase
    acc["validation"] = model.meta.get("validation_accuracy")
    acc["validation_split"] = model.meta.get("validation_split")
    acc["provenance"] = provenance_record(inputs=[model_path, holdout_path])
    acc["provenance"].update(model_sha256=file_sha256(model_path), dataset_version=model.meta.get("dataset_version"),
                             train_seconds=_train_seconds(model_path),
                             holdout_ls_values=hprov.get("ls_values"))
    atomic_write_text(out_json, dumps(acc))
    return acc
