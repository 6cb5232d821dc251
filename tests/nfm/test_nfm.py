"""The neural force manifold: outputs, training determinism, checkpoint format, `paperfold query`.

These tests train small networks on a synthetic smooth manifold (seconds). The accuracy of the real model
against held-out DER families is a pipeline artifact (results/model/accuracy.json) and a slow test here.
"""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from _cli import run_cli

from paperfold.figures.nfm import plot_loss_curve
from paperfold.manifold.workspace import Workspace
from paperfold.nfm.model import CHECKPOINT_FORMAT, NFM, CheckpointError, checkpoint_workspace, targets_from_columns
from paperfold.nfm.train import TrainConfig, largest_batch, split_by_family, train, write_metrics

SMALL = TrainConfig(hidden=(48, 48), epochs=40, final_epochs=10, patience=5, threads=1, batch_start=64)


def synthetic_columns(n=1500, seed=1):
    """A smooth made-up manifold on a half-annulus (a concave region), with a sign change of F_x."""
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(1.0, 9.0, n))
    t = rng.uniform(0, np.pi, n)
    x, z = 3.0 + r * np.cos(t), r * np.sin(t)
    fn = 1.0 + 0.3 * z
    fx = 0.4 * (x - 3.0) * fn / 3.0  # changes sign along x = 3: a lambda canyon
    return {"x_bar": x, "z_bar": z, "fx_bar": fx, "fn_bar": fn, "ft_bar": np.abs(fx), "lambda": np.abs(fx) / fn,
            "alpha": 0.5 * t + 0.1 * r, "ls_bar": 0.5 * r + 0.2 * z}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    cols = synthetic_columns()
    ws = Workspace.from_points(cols["x_bar"], cols["z_bar"], scale=0.6)  # a random cloud: gaps of ~0.3
    model, history = train(cols, SMALL, workspace=ws.to_dict(), meta={"dataset_version": "nfm-synthetic"})
    path = tmp_path_factory.mktemp("nfm") / "nfm.pt"
    model.save(path)
    return cols, model, history, path


def test_targets_give_back_lambda():
    cols = synthetic_columns(200)
    psi = targets_from_columns(cols)[:, 0]
    assert np.allclose(np.abs(np.tan(psi)), cols["lambda"], rtol=1e-12, atol=1e-14)
    assert np.all(np.abs(psi) < np.pi / 2)


def test_training_learns_and_is_deterministic(trained):
    cols, model, history, _ = trained
    assert history[-1].train_loss < 0.2 * history[0].train_loss
    # the schedule: Adam on the split with batches that grow from batch_start, then Adam on all rows at batch_max
    split = [r for r in history if r.phase == "split"]
    full = [r for r in history if r.phase == "full"]
    assert {r.optimizer for r in split} == {"adam"} and {r.optimizer for r in full} == {"adam"}
    assert split[0].batch_size == SMALL.batch_start and split[-1].batch_size > SMALL.batch_start
    top = largest_batch(SMALL, len(cols["x_bar"]))  # a quarter of the 1,500 rows: below batch_max
    assert top == 375 < SMALL.batch_max
    assert all(a.batch_size <= b.batch_size <= top for a, b in zip(split, split[1:]))
    assert len(full) == SMALL.final_epochs and all(r.batch_size == top for r in full)
    assert full[-1].lr < 0.2 * full[0].lr  # annealed
    p = model.predict(cols["x_bar"], cols["z_bar"])
    assert np.median(np.abs(p["alpha"] - cols["alpha"])) < 0.05
    assert np.median(np.abs(p["lambda"] - cols["lambda"])) < 0.05
    again, _ = train(cols, SMALL, workspace=model.workspace)
    for a, b in zip(model.net.state_dict().values(), again.net.state_dict().values()):
        assert torch.equal(a, b)


def test_the_network_gives_both_force_components(trained):
    """The output ``log(1 + F_n)`` with ``psi`` gives ``F_n`` and the signed ``F_x``: on the synthetic manifold both
    components are learned, and ``F_x = F_n tan(psi)`` holds exactly."""
    cols, model, _, _ = trained
    p = model.predict(cols["x_bar"], cols["z_bar"])
    assert np.all(p["fn_bar"] >= 0)
    assert np.allclose(p["fx_bar"], p["fn_bar"] * np.tan(p["psi"]), rtol=1e-12, atol=1e-15)
    assert np.median(np.abs(p["fn_bar"] - cols["fn_bar"]) / (1 + cols["fn_bar"])) < 0.02
    assert np.median(np.abs(p["fx_bar"] - cols["fx_bar"])) < 0.05
    # the sign of F_x follows the data's across its sign change (the lambda canyon at x = 3)
    far = np.abs(cols["x_bar"] - 3.0) > 0.5
    assert np.mean(np.sign(p["fx_bar"][far]) == np.sign(cols["fx_bar"][far])) > 0.98


def test_sheet_demand_accuracy_measures_the_demand(trained):
    """``sheet_demand_accuracy`` compares the network's D with the DER's D = |F_x| / (F_n + l - l_s) on the rows
    the planner may use: a perfect prediction scores 0, a 10 % error of F_x scores 10 % of D."""
    from paperfold.manifold.quantities import sheet_demand
    from paperfold.nfm.evaluate import sheet_demand_accuracy

    cols, model, _, _ = trained
    sub = {k: v[:300] for k, v in cols.items()}

    class Exact:  # predicts the data itself, F_x scaled
        def __init__(self, scale):
            self.scale = scale

        def predict(self, x, z):
            i = np.array([np.flatnonzero((sub["x_bar"] == a) & (sub["z_bar"] == b))[0] for a, b in zip(x, z)])
            return {"fx_bar": self.scale * sub["fx_bar"][i], "fn_bar": sub["fn_bar"][i], "ls_bar": sub["ls_bar"][i]}

    length, ls_max = 6.0, 5.5
    d = sheet_demand(sub["fx_bar"], sub["fn_bar"], sub["ls_bar"], length)
    sel = (d < 1) & (sub["ls_bar"] <= ls_max)
    assert sheet_demand_accuracy(Exact(1.0), sub, length, ls_max)["D"]["median"] == 0
    off = sheet_demand_accuracy(Exact(1.1), sub, length, ls_max)
    assert off["points"] == sel.sum() > 50
    assert np.isclose(off["D"]["median"], np.median(0.1 * d[sel]), rtol=1e-12)
    assert sheet_demand_accuracy(model, sub, length, ls_max)["D"]["median"] < 0.05


def test_checkpoint_round_trip(trained):
    cols, model, _, path = trained
    back = NFM.load(path)
    x, z = cols["x_bar"][:50], cols["z_bar"][:50]
    for k in ("lambda", "alpha", "ls_bar", "psi", "fx_bar", "fn_bar"):
        assert np.array_equal(model.predict(x, z)[k], back.predict(x, z)[k])
    assert back.meta["dataset_version"] == "nfm-synthetic"
    assert back.meta["train_config"]["hidden"] == [48, 48]
    assert np.array_equal(back.in_workspace(x, z), model.in_workspace(x, z))
    assert np.mean(back.in_workspace(cols["x_bar"], cols["z_bar"])) > 0.9  # the data's own points (a few on the rim)
    assert not back.in_workspace(3.0, 0.5)  # the hole of the half-annulus
    assert not back.in_workspace(20.0, 1.0)


def test_bad_checkpoints_give_clear_errors(trained, tmp_path):
    _, _, _, path = trained
    with pytest.raises(CheckpointError, match="no such model file"):
        NFM.load(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    with pytest.raises(CheckpointError, match="not a paperfold model"):
        NFM.load(junk)
    blob = torch.load(path, weights_only=True)
    other = dict(blob, format="paperfold-nfm/0")
    torch.save(other, tmp_path / "old.pt")
    with pytest.raises(CheckpointError, match="format"):
        NFM.load(tmp_path / "old.pt")
    wrong = dict(blob, architecture=dict(blob["architecture"], hidden=[392, 392, 392, 392]))
    torch.save(wrong, tmp_path / "wrong.pt")
    with pytest.raises(CheckpointError, match="do not fit the stated architecture"):
        NFM.load(tmp_path / "wrong.pt")
    outputs = dict(blob, architecture=dict(blob["architecture"], outputs=["lambda", "alpha", "ls_bar"]))
    torch.save(outputs, tmp_path / "outputs.pt")
    with pytest.raises(CheckpointError, match="architecture"):
        NFM.load(tmp_path / "outputs.pt")
    for arch in (dict(blob["architecture"], kind="mlp-softplus"), dict(blob["architecture"], inputs=["r_bar"])):
        torch.save(dict(blob, architecture=arch), tmp_path / "arch.pt")
        with pytest.raises(CheckpointError, match="does not match this code's"):
            NFM.load(tmp_path / "arch.pt")
    # a checkpoint of the earlier format (ReLU only, no activation or feature fields) is refused by its format
    torch.save(dict(blob, format="paperfold-nfm/1"), tmp_path / "v1.pt")
    with pytest.raises(CheckpointError, match=rf"format 'paperfold-nfm/1', this code reads '{CHECKPOINT_FORMAT}'"):
        NFM.load(tmp_path / "v1.pt")


def test_lbfgs_full_phase_lowers_its_loss_in_float64():
    cols = synthetic_columns(600)
    cfg = TrainConfig(**{**SMALL.model_dump(), "epochs": 10, "final_epochs": 8, "final_optimizer": "lbfgs"})
    model, history = train(cols, cfg)
    full = [r for r in history if r.phase == "full"]
    assert len(full) == 8 and {r.optimizer for r in full} == {"lbfgs"}
    assert all(r.batch_size == len(cols["x_bar"]) for r in full)  # full batch
    # the Wolfe line search takes a step that lowers the (pseudo-Huber) loss at every iteration
    assert all(b.train_loss < a.train_loss for a, b in zip(full, full[1:]))
    assert {p.dtype for p in model.net.parameters()} == {torch.float32}  # stored in float32


@pytest.mark.parametrize("activation, features", [("relu", "cartesian"), ("tanh", "polar")])
def test_architecture_choices_round_trip(tmp_path, activation, features):
    cols = synthetic_columns(400)
    cfg = TrainConfig(**{**SMALL.model_dump(), "hidden": (16, 16), "epochs": 4, "final_epochs": 2,
                         "activation": activation, "features": features})
    model, _ = train(cols, cfg)
    model.save(tmp_path / "m.pt")
    back = NFM.load(tmp_path / "m.pt")
    assert (back.activation, back.features) == (activation, features)
    x, z = cols["x_bar"][:20], cols["z_bar"][:20]
    assert np.array_equal(model.raw(x, z), back.raw(x, z))


def test_metrics_and_loss_curve(trained, tmp_path):
    _, _, history, _ = trained
    write_metrics(history, tmp_path / "m.csv")
    lines = (tmp_path / "m.csv").read_text().splitlines()
    assert len(lines) == len(history) + 1 and lines[0].startswith("epoch,phase,optimizer,batch_size")
    plot_loss_curve(tmp_path / "m.csv", tmp_path / "loss.png")
    assert (tmp_path / "loss.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_query_one_point(trained):
    cols, model, _, path = trained
    r = run_cli("query", "--model", str(path), "--x-bar", "5.0", "--z-bar", "1.5", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    p = model.predict(np.array([5.0]), np.array([1.5]))
    assert out["lambda"] == pytest.approx(float(p["lambda"][0]), rel=1e-12)
    assert out["alpha"] == pytest.approx(float(p["alpha"][0]), rel=1e-12)
    assert out["fn_bar"] == pytest.approx(float(p["fn_bar"][0]), rel=1e-12)
    assert out["fx_bar"] == pytest.approx(float(p["fx_bar"][0]), rel=1e-12)
    assert set(out["raw"]) == {"psi", "alpha", "ls_bar", "fn_log"} and out["in_workspace"] is True
    far = json.loads(run_cli("query", "--model", str(path), "--x-bar", "30", "--z-bar", "1", "--json").stdout)
    assert far["in_workspace"] is False
    human = run_cli("query", "--model", str(path), "--x-bar", "30", "--z-bar", "1")
    assert "OUTSIDE" in human.stdout


def test_query_file(trained, tmp_path):
    _, model, _, path = trained
    inp = tmp_path / "pts.csv"
    inp.write_text("name,x_bar,z_bar\na,5.0,1.5\nb,3.0,0.5\nc,1.0,1.0\n")
    out = tmp_path / "preds.csv"
    r = run_cli("query", "--model", str(path), "--input", str(inp), "--output", str(out), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["outside_workspace"] == 1
    import pandas as pd

    df = pd.read_csv(out)
    assert list(df.columns) == ["name", "x_bar", "z_bar", "lambda", "alpha", "ls_bar", "psi", "fx_bar", "fn_bar",
                                  "in_workspace"]
    p = model.predict(df["x_bar"].to_numpy(), df["z_bar"].to_numpy())
    assert np.allclose(df["lambda"], p["lambda"], rtol=1e-12)
    assert df["in_workspace"].tolist() == [True, False, True]


@pytest.mark.parametrize("args, msg", [
    (["--model", "nowhere.pt", "--x-bar", "1", "--z-bar", "1"], "no such model file"),
    (["--x-bar", "1"], "give --x-bar and --z-bar"),
    (["--input", "IN"], "--input needs --output"),
])
def test_query_errors(trained, tmp_path, args, msg):
    _, _, _, path = trained
    args = [a.replace("IN", str(tmp_path / "x.csv")) for a in args]
    if "--model" not in args:
        args = ["--model", str(path), *args]
    r = run_cli("query", *args)
    assert r.returncode == 2 and msg in r.stderr and "Traceback" not in r.stderr


def test_query_file_bad_columns_writes_nothing(trained, tmp_path):
    _, _, _, path = trained
    inp = tmp_path / "pts.csv"
    inp.write_text("x,z\n1,2\n")
    out = tmp_path / "preds.csv"
    r = run_cli("query", "--model", str(path), "--input", str(inp), "--output", str(out))
    assert r.returncode == 2 and "x_bar,z_bar" in r.stderr
    assert not out.exists() and not list(Path(tmp_path).glob(".preds*"))


@pytest.mark.slow
def test_default_model_accuracy_on_held_out_families(tmp_path):
    """The issue's figures for the model the default config trains, on DER families it never saw."""
    import yaml

    from paperfold.manifold.dataset import read_dataset, write_holdout
    from paperfold.nfm.evaluate import accuracy
    from paperfold.nfm.train import train_from_dataset

    root = Path(__file__).resolve().parents[2]
    cfg = yaml.safe_load((root / "config.yaml").read_text())
    dataset = root / "results/dataset/nfm_dataset.parquet"
    if not dataset.exists():
        pytest.skip("needs the default dataset: snakemake -j2 results/dataset/nfm_dataset.parquet")
    write_holdout(tmp_path / "h.parquet", cfg["sampling"], cfg["simulation"], cfg["evaluation"]["holdout_every"])
    model = train_from_dataset(dataset, tmp_path / "m.pt", tmp_path / "m.csv", cfg["training"], progress=False)
    cols, _ = read_dataset(tmp_path / "h.parquet")
    acc = accuracy(model, cols)
    # the 4 x 392 ReLU network's held-out medians (well inside evaluate.QUANTITIES' targets 0.003 / 0.001 / 0.006)
    assert acc["lambda"]["median"] <= 0.00068
    assert acc["alpha"]["median"] <= 0.00084
    assert acc["ls_bar"]["median"] <= 0.0019
    # the whole sheet's friction demand from the network's forces, for A4 and cardboard, where the DER's D < 1 and
    # l_s <= l - the planner's 10 mm margin
    from paperfold.nfm.evaluate import sheet_demand_accuracy

    for name in ("A4", "CB"):
        p = cfg["papers"][name]
        margin = cfg["planning"].get("length_margin_m", 0.01)
        sheet = sheet_demand_accuracy(model, cols, p["length"] / p["lgb"], (p["length"] - margin) / p["lgb"])
        assert sheet["points"] > 100, name
        assert sheet["D"]["median"] <= 0.001, (name, sheet["D"])


def test_family_wise_split_has_no_family_on_both_sides():
    ls = np.repeat(np.round(np.arange(0.3, 6.84, 0.05), 6), 40)  # 131 families of 40 rows
    tr, val = split_by_family(ls, 0.2, seed=0)
    assert len(np.intersect1d(tr, val)) == 0 and len(tr) + len(val) == len(ls)
    assert not set(np.unique(ls[tr])) & set(np.unique(ls[val]))  # no family in both sets
    assert len(np.unique(ls[val])) == round(0.2 * 131)
    assert np.array_equal(split_by_family(ls, 0.2, seed=0)[1], val)  # seeded
    assert not np.array_equal(split_by_family(ls, 0.2, seed=1)[1], val)
    # the families are spread over the range, not a contiguous block
    fam_val = np.unique(ls[val])
    assert fam_val.min() < 2.0 and fam_val.max() > 5.0
    with pytest.raises(ValueError, match="2 l_s families"):
        split_by_family(np.ones(10), 0.2, 0)


def test_training_records_the_validation_families(trained):
    _, model, _, _ = trained
    vs, va = model.meta["validation_split"], model.meta["validation_accuracy"]
    assert vs["kind"] == "by l_s family" and vs["validation_rows"] == va["rows"] > 0
    assert vs["train_rows"] + vs["validation_rows"] == model.meta["rows"]
    for k in ("lambda", "alpha", "ls_bar"):
        assert 0 <= va[k]["median"] <= va[k]["p90"] <= va[k]["max"]
def test_checkpoint_from_other_training_code_is_refused(trained):
    _, model, _, path = trained
    recorded = NFM.load(path).meta.get("code_version")
    assert NFM.load(path, code_version=recorded).meta == NFM.load(path).meta
    with pytest.raises(CheckpointError, match=r"made by training code .* pipeline's training code is '0\.1\.0\+other'"):
        NFM.load(path, code_version="0.1.0+other")


def test_truncated_dataset_is_named_and_no_model_is_written(tmp_path):
    from paperfold.manifold.dataset import ShardError
    from paperfold.nfm.train import train_from_dataset

    bad = tmp_path / "nfm_dataset.parquet"
    bad.write_bytes(b"PAR1" + b"\0" * 200)
    with pytest.raises(ShardError, match="nfm_dataset.parquet: not a readable parquet dataset"):
        train_from_dataset(bad, tmp_path / "nfm.pt", tmp_path / "metrics.csv", {"epochs": 1}, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nfm_dataset.parquet"]


def test_checkpoint_workspace_reads_the_outline_without_torch(trained, tmp_path):
    """The outline read without torch is the one the loaded model carries; a file that is not a checkpoint of this
    format, or one that names a global other than a tensor's, is refused."""
    _, _, _, path = trained
    ws, ref = checkpoint_workspace(path), NFM.load(path).workspace_outline()
    assert ws.to_dict() == ref.to_dict()
    x, z = np.meshgrid(np.linspace(0, 7, 41), np.linspace(0, 4, 23))
    assert np.array_equal(ws.contains(x, z), ref.contains(x, z))
    with pytest.raises(CheckpointError, match="no such model file"):
        checkpoint_workspace(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    with pytest.raises(CheckpointError, match="not a paperfold model"):
        checkpoint_workspace(junk)
    blob = torch.load(path, weights_only=True)
    torch.save(dict(blob, format="paperfold-nfm/1"), tmp_path / "v1.pt")
    with pytest.raises(CheckpointError, match="format 'paperfold-nfm/1'"):
        checkpoint_workspace(tmp_path / "v1.pt")
    torch.save(dict(blob, workspace=None), tmp_path / "bare.pt")
    with pytest.raises(CheckpointError, match="no workspace outline"):
        checkpoint_workspace(tmp_path / "bare.pt")
    torch.save(dict(blob, meta={"path": Path("x")}), tmp_path / "foreign.pt")  # pickles a pathlib global
    with pytest.raises(CheckpointError, match="not a value of a paperfold checkpoint"):
        checkpoint_workspace(tmp_path / "foreign.pt")
