"""`paperfold verify` and paperfold.experiments.verification on a small network trained on a few real DER families
(CI-sized).

The path runs along a DER family the network never saw (l_s = 2.05, between its training families), so the
DER re-solved at the path's points must give back that family's own equilibria, and the network's errors
there are what it learned by interpolation.
"""

import json

import numpy as np
import pytest
from _cli import run_cli

from paperfold.experiments.verification import render_verification_markdown, verification_table, verify_trajectory
from paperfold.manifold.sampling import SampleConfig, simulate_along, trace_family
from paperfold.manifold.workspace import Workspace
from paperfold.nfm.train import TrainConfig, train
from paperfold.trajectory import COLUMNS, Trajectory, write_trajectory, write_trajectory_record

CFG = SampleConfig(step=0.06)
TRAIN_LS = (1.8, 1.9, 2.0, 2.1, 2.2, 2.3)
PATH_LS = 2.05
LGB = 0.048


def _rows(ls):
    fam = trace_family(ls, CFG)
    return [st for st in fam.states if st.reject_reason() is None]


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    sts = [st for ls in TRAIN_LS for st in _rows(ls)]
    cols = {"x_bar": np.array([s.grip[0] for s in sts]), "z_bar": np.array([s.grip[1] for s in sts]),
            "fx_bar": np.array([s.fc[0] for s in sts]), "fn_bar": np.array([s.fc[1] for s in sts]),
            "alpha": np.array([s.alpha for s in sts]), "ls_bar": np.array([s.ls for s in sts])}
    ws = Workspace.from_points(cols["x_bar"], cols["z_bar"], scale=0.5)
    cfg = TrainConfig(hidden=(64, 64), epochs=60, final_epochs=15, patience=6, threads=1, batch_start=32)
    model, _ = train(cols, cfg, workspace=ws.to_dict(), meta={"dataset_version": "der-small"})
    d = tmp_path_factory.mktemp("verify")
    model_path = d / "nfm.pt"
    model.save(model_path)
    # the path: the held-out family's states with lambda < 1 that lie in W, in order along the family
    path = [st for st in _rows(PATH_LS) if st.lam < 1 and model.in_workspace(*st.grip)]
    assert len(path) >= 8
    x = np.array([s.grip[0] for s in path])
    z = np.array([s.grip[1] for s in path])
    traj = Trajectory(x, z, np.array([s.alpha for s in path]), LGB, lam=np.array([s.lam for s in path]),
                      ls_bar=np.array([s.ls for s in path]),
                      meta={"scenario": {"paper": "T", "crease": "half", "length_m": 5 * LGB, "lgb_m": LGB},
                            "method": "test", "mu_s": 0.12, "valid_until": len(path) - 1})
    csv = d / "T_half.csv"
    write_trajectory(csv, traj)
    return model, model_path, csv, path


def test_verify_gives_back_the_physics_and_the_network_errors(setup):
    model, _, csv, path = setup
    rep = verify_trajectory(csv, model, points=4, sample_config=CFG)
    assert rep["status"] == "ok" and rep["points"] == 4 and rep["solved"] == 4 and rep["judged"] == 4
    idx = [r["index"] for r in rep["rows"]]
    assert idx[0] == 0 and idx[-1] == len(path) - 1  # spread from the first to the last row
    for r in rep["rows"]:
        st = path[r["index"]]
        # the DER re-solved at the grip gives back the family's own equilibrium (l_s, alpha, lambda)
        assert r["der"]["ls_bar"] == pytest.approx(PATH_LS, abs=2e-3)
        assert r["der"]["alpha"] == pytest.approx(st.alpha, abs=2e-3)
        assert r["der"]["lambda"] == pytest.approx(st.lam, rel=2e-2, abs=2e-3)
        assert r["path_alpha"] == pytest.approx(st.alpha, abs=1e-8)  # the CSV keeps 9 digits
    # the reported errors are |network - DER| over the judged points
    for q in ("lambda", "alpha", "ls_bar"):
        err = [abs(r["network"][q] - r["der"][q]) for r in rep["rows"]]
        assert rep["network_error"][q]["median"] == pytest.approx(float(np.median(err)), rel=1e-12)
        assert rep["network_error"][q]["worst"] == pytest.approx(max(err), rel=1e-12)
    # a small network interpolating between families 0.05 apart
    assert rep["network_error"]["ls_bar"]["worst"] < 0.1
    assert rep["network_error"]["alpha"]["worst"] < 0.1
    assert rep["path_alpha_error"]["worst"] < 2e-3  # the path's own alpha column is the DER's
    prof = rep["der_lambda"]["profile"]
    assert [p[0] for p in prof] == idx and rep["der_lambda"]["max"] == pytest.approx(max(p[1] for p in prof))
    assert rep["der_ls_bar_max"] <= rep["sheet_length_bar"] and rep["beyond_sheet"] == 0
    table = verification_table([rep, {"scenario": "T_half", "method": "sota", "status": "no path"}])
    assert list(table["status"]) == ["ok", "no path"] and table["solved"].iloc[0] == 4
    md = render_verification_markdown(table)
    assert "| T_half | test | 4/4 | 4 |" in md and "| T_half | sota | no path |" in md


def test_simulate_along_matches_simulate_point():
    from paperfold.manifold.sampling import simulate_point

    x, z = np.array([2.0, 2.2, 2.4]), np.array([1.0, 1.1, 1.2])
    along = simulate_along(x, z, CFG)
    one = simulate_point(x[-1], z[-1], CFG)
    assert along[-1].ls == pytest.approx(one.ls, rel=1e-4) and along[-1].alpha == pytest.approx(one.alpha, abs=1e-4)
    assert along[-1].lam == pytest.approx(one.lam, rel=1e-3)
    bad = simulate_along(np.array([2.0, -1.0]), np.array([1.0, 1.0]), CFG)
    assert not isinstance(bad[0], Exception) and "x_bar = -1.0" in str(bad[1])


def test_verify_cli(setup, tmp_path):
    _, model_path, csv, _ = setup
    out = tmp_path / "rep.json"
    r = run_cli("verify", "--trajectory", str(csv), "--model", str(model_path), "--points", "3", "--json",
                "--out", str(out))
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["solved"] == 3 and json.loads(out.read_text())["points"] == 3
    r = run_cli("verify", "--trajectory", str(csv), "--model", str(model_path), "--points", "2")
    assert r.returncode == 0 and "network ls_bar error: median" in r.stdout and "DER lambda profile" in r.stdout
    empty = tmp_path / "X_half_sota.csv"
    write_trajectory_record(empty, ",".join(COLUMNS) + "\n", {"status": "failed", "reason": "cannot fold"})
    r = run_cli("verify", "--trajectory", str(empty), "--model", str(model_path), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["status"] == "no path"
    r = run_cli("verify", "--trajectory", str(tmp_path / "missing.csv"), "--model", str(model_path))
    assert r.returncode == 2 and "no such trajectory" in r.stderr
