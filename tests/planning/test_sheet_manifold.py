"""The sheet planner's tabulation (paperfold.planning.sheet.build_sheet_manifold): the forces, l_s and alpha are the
network's where it is inside its workspace, NaN elsewhere; the curvature limit's field is the dataset's."""

import numpy as np
from _cli import toy_model
from scipy.interpolate import LinearNDInterpolator

from paperfold.planning.sheet import SHEET_FIELDS, SheetManifold, build_sheet_manifold


def _columns():
    rng = np.random.default_rng(5)
    x, z = rng.uniform(0.0, 4.0, 400), rng.uniform(0.05, 2.0, 400)
    return {"x_bar": x, "z_bar": z, "fx_bar": 0.1 + z, "fn_bar": np.ones_like(x), "alpha": 0.3 * x + z,
            "ls_bar": 1.5 + 0.5 * x, "kappa_bar_max": 1.0 + x * z}


def test_network_fields_and_dataset_curvature(tmp_path):
    model = toy_model()
    cols = _columns()
    ws = model.workspace_outline()
    lift = {k: np.array([0.0, 0.1]) for k in ("ls_bar", "x_bar", "z_bar", "alpha", "fx_bar", "fn_bar",
                                               "kappa_bar_max")}
    sm = build_sheet_manifold(cols, ws, 0.1, lift=lift, model=model)
    assert sm.metadata["source"].startswith("network")
    t = sm.table
    xs = t.x0 + t.hx * np.arange(t.fields["fx_bar"].shape[0])
    zs = t.z0 + t.hz * np.arange(t.fields["fx_bar"].shape[1])
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    pred = model.predict(X, Z)
    kappa = LinearNDInterpolator(np.column_stack([cols["x_bar"], cols["z_bar"]]), cols["kappa_bar_max"])(X, Z)
    inside = pred["in_workspace"] & ~np.isnan(kappa)
    assert inside.sum() > 100 and (~inside).sum() > 10
    for k in ("fx_bar", "fn_bar", "ls_bar", "alpha"):
        assert np.array_equal(t.fields[k][inside], pred[k][inside]), k
        assert np.all(np.isnan(t.fields[k][~inside])), k
    assert np.allclose(t.fields["kappa_bar_max"][inside], kappa[inside], rtol=1e-12)
    # the file keeps every field and the lift curve
    sm.save(tmp_path / "s.npz")
    back = SheetManifold.load(tmp_path / "s.npz")
    for k in SHEET_FIELDS:
        assert np.array_equal(back.table.fields[k], t.fields[k], equal_nan=True)
    # without a model every field is the dataset's
    data = build_sheet_manifold(cols, ws, 0.1, lift=lift)
    assert data.metadata["source"] == "dataset"
    fx = LinearNDInterpolator(np.column_stack([cols["x_bar"], cols["z_bar"]]), cols["fx_bar"])(X, Z)
    assert np.allclose(data.table.fields["fx_bar"], fx, equal_nan=True)
