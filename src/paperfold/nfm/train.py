"""Training the neural force manifold as in the paper (Sec. IV-B).

MAE loss, an 80/20 train/validation split *by family* (:func:`split_by_family`: whole ``l_s`` families are
held out for validation, so early stopping never sees near-copies of training rows), batch size 128 growing
to 4,096, switching between Adam and SGD whenever the validation error stalls, and a final phase on the whole
dataset once the error is low.
Seeded and deterministic on CPU (fixed thread count, deterministic algorithms).

The loss is the mean absolute error of the three outputs, each measured in units of its accuracy target
(``TrainConfig.tolerance``): an error of ``tol_k`` in output ``k`` costs 1, so no output's accuracy is
bought with another's.
"""

from __future__ import annotations

import csv
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from paperfold.config import TrainingConfig
from paperfold.nfm.model import NFM, OUTPUTS, build_network, targets_from_columns

__all__ = ["TrainConfig", "EpochRecord", "train", "write_metrics", "split_by_family",
           "validation_errors"]


#: the training schedule: config.yaml ``training`` (paperfold.config.TrainingConfig; its defaults live there)
TrainConfig = TrainingConfig
#: the code that trains (its code version is recorded in the checkpoint and checked by NFM.load(code_version=...))
TRAIN_CODE = ("paperfold.nfm.train",)


@dataclass
class EpochRecord:
    epoch: int
    phase: str
    optimizer: str
    batch_size: int
    lr: float
    train_loss: float
    val_loss: float
    val_mae_psi: float
    val_mae_alpha: float
    val_mae_ls_bar: float
    seconds: float


@dataclass
class _State:
    opt_kind: str = "adam"
    batch: int = 128
    lr: float = 1e-3
    decay: float = 1.0  # halved at every switch back to Adam
    best: float = float("inf")
    since_best: int = 0
    history: list = field(default_factory=list)


def split_by_family(ls_bar: np.ndarray, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Row indices ``(train, validation)``: whole families (rows of one ``l_s_bar`` value) go to one side.

    ``round(val_fraction * families)`` families (at least one, at most all but one) are drawn at random
    (seeded) for validation; each family's rows stay together, so no family is in both sets.
    """
    ls = np.asarray(ls_bar, dtype=float)
    fam, inverse = np.unique(np.round(ls, 9), return_inverse=True)
    if len(fam) < 2:
        raise ValueError(f"a family-wise split needs at least 2 l_s families, got {len(fam)}")
    n_val = int(np.clip(round(val_fraction * len(fam)), 1, len(fam) - 1))
    val_fam = np.random.default_rng(seed).permutation(len(fam))[:n_val]
    is_val = np.isin(inverse, val_fam)
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def validation_errors(model: NFM, cols: dict[str, np.ndarray], idx: np.ndarray, lam_max: float = 1.0) -> dict:
    """Median, 90th percentile and worst error of ``lambda, alpha, ls_bar`` on the rows ``idx`` where the
    DER's ``lambda < lam_max`` (the same measure as :func:`paperfold.nfm.evaluate.accuracy`)."""
    from paperfold.manifold.quantities import friction_demand

    idx = np.asarray(idx)
    lam = friction_demand(cols["fx_bar"][idx], cols["fn_bar"][idx])
    sel = idx[lam < lam_max]
    out: dict = {"points": int(len(sel)), "lambda_below": lam_max}
    if len(sel) == 0:
        return out
    pred = model.predict(cols["x_bar"][sel], cols["z_bar"][sel])
    truth = {"lambda": friction_demand(cols["fx_bar"][sel], cols["fn_bar"][sel]), "alpha": cols["alpha"][sel],
             "ls_bar": cols["ls_bar"][sel]}
    for k, v in truth.items():
        err = np.abs(pred[k] - v)
        out[k] = {"median": float(np.median(err)), "p90": float(np.percentile(err, 90)), "max": float(err.max())}
    return out


def _make_optimizer(torch, net, kind: str, lr: float, cfg: TrainConfig):
    if kind == "adam":
        return torch.optim.Adam(net.parameters(), lr=lr)
    return torch.optim.SGD(net.parameters(), lr=lr, momentum=cfg.momentum, nesterov=True)


def train(cols: dict[str, np.ndarray], cfg: TrainConfig = TrainConfig(), *, progress: bool = False,
          meta: dict | None = None, workspace: dict | None = None) -> tuple[NFM, list[EpochRecord]]:
    """Train on dataset columns (``x_bar, z_bar, fx_bar, fn_bar, alpha, ls_bar``); returns the model and
    the per-epoch records. Same data and config -> the same weights."""
    import torch
    from tqdm import tqdm

    torch.set_num_threads(cfg.threads)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)

    X = np.column_stack([cols["x_bar"], cols["z_bar"]]).astype(np.float64)
    Y = targets_from_columns(cols)
    if len(X) < 10 or not np.all(np.isfinite(X)) or not np.all(np.isfinite(Y)):
        raise ValueError(f"training needs >= 10 finite rows, got {len(X)} (finite: {np.isfinite(Y).all()})")
    x_mean, x_std = X.mean(0), X.std(0)
    y_mean, y_std = Y.mean(0), Y.std(0)
    weight = y_std / np.asarray(cfg.tolerance)  # standardised error * weight = error in tolerance units
    Xt = torch.as_tensor((X - x_mean) / x_std, dtype=torch.float32)
    Yt = torch.as_tensor((Y - y_mean) / y_std, dtype=torch.float32)
    w = torch.as_tensor(weight / weight.mean(), dtype=torch.float32)
    tol_scale = float(weight.mean())  # loss in tolerance units = weighted standardised MAE * tol_scale

    tr_np, val_np = split_by_family(cols["ls_bar"], cfg.val_fraction, cfg.seed)
    tr_idx, val_idx = torch.as_tensor(tr_np), torch.as_tensor(val_np)
    net = build_network(cfg.hidden)

    def evaluate(idx):
        net.eval()
        with torch.inference_mode():
            err = (net(Xt[idx]) - Yt[idx]).abs()
        net.train()
        loss = float((err * w).mean()) * tol_scale
        mae = err.mean(0).double().numpy() * y_std
        return loss, mae

    def run_epoch(opt, idx, batch):
        net.train()
        order = idx[torch.randperm(len(idx), generator=gen)]
        total = 0.0
        for i in range(0, len(order), batch):
            b = order[i:i + batch]
            opt.zero_grad(set_to_none=True)
            loss = ((net(Xt[b]) - Yt[b]).abs() * w).mean()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        return total / len(order) * tol_scale

    st = _State(batch=cfg.batch_start, lr=cfg.lr_adam)
    opt = _make_optimizer(torch, net, st.opt_kind, st.lr, cfg)
    best_state = None
    t0 = time.perf_counter()
    bar = tqdm(total=cfg.epochs + cfg.final_epochs, desc="train NFM", unit="epoch", disable=not progress,
               mininterval=2.0)
    epoch = 0
    for epoch in range(1, cfg.epochs + 1):
        tr = run_epoch(opt, tr_idx, st.batch)
        val, mae = evaluate(val_idx)
        st.history.append(EpochRecord(epoch, "split", st.opt_kind, st.batch, st.lr, tr, val, *mae,
                                      time.perf_counter() - t0))
        bar.update(1)
        bar.set_postfix(val=f"{val:.3f}", opt=st.opt_kind, bs=st.batch)
        if val < 0.99 * st.best:
            st.best, st.since_best = val, 0
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        else:
            st.since_best += 1
        if st.best < cfg.final_loss:
            break
        if st.since_best >= cfg.patience:  # stalled: switch optimiser; back on Adam, a larger batch
            net.load_state_dict(best_state)
            if st.opt_kind == "adam":
                st.opt_kind, st.lr = "sgd", cfg.lr_sgd * st.decay
            else:
                st.decay *= 0.5
                st.opt_kind, st.lr = "adam", cfg.lr_adam * st.decay
                st.batch = min(cfg.batch_max, st.batch * 2)
            opt = _make_optimizer(torch, net, st.opt_kind, st.lr, cfg)
            st.since_best = 0
    if best_state is not None:
        net.load_state_dict(best_state)
    # the split phase's model on its validation families (before the whole-dataset phase sees them)
    val_acc = validation_errors(NFM(net=net, hidden=tuple(cfg.hidden), x_mean=x_mean, x_std=x_std, y_mean=y_mean,
                                    y_std=y_std), cols, val_np)
    val_fams = sorted({round(float(v), 9) for v in np.asarray(cols["ls_bar"])[val_np]})
    val_acc.update(families=len(val_fams), rows=int(len(val_np)))

    # final phase: the whole dataset, Adam at the largest batch, learning rate annealed to zero
    all_idx = torch.arange(len(X))
    lr0 = 0.5 * cfg.lr_adam * st.decay  # a fresh Adam takes lr-sized first steps: start below the last rate
    opt = _make_optimizer(torch, net, "adam", lr0, cfg)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, cfg.final_epochs))
    batch = cfg.batch_max
    for k in range(cfg.final_epochs):
        lr = opt.param_groups[0]["lr"]
        tr = run_epoch(opt, all_idx, batch)
        sched.step()
        val, mae = evaluate(val_idx)  # no longer held out: recorded to show the phase's progress
        st.history.append(EpochRecord(epoch + k + 1, "full", "adam", batch, lr, tr, val, *mae,
                                      time.perf_counter() - t0))
        bar.update(1)
        bar.set_postfix(loss=f"{tr:.3f}", phase="full")
    bar.close()

    split_records = [r for r in st.history if r.phase == "split"]
    best_split = min(split_records, key=lambda r: r.val_loss)
    info = dict(meta or {})
    info.update(
        train_config=cfg.model_dump(mode="json"),
        rows=int(len(X)),
        epochs=len(st.history),
        best_validation={"epoch": best_split.epoch, "loss": best_split.val_loss,
                         **{f"mae_{k}": getattr(best_split, f"val_mae_{k}") for k in OUTPUTS}},
        final_train_loss=st.history[-1].train_loss,
        validation_split={"kind": "by l_s family", "train_rows": int(len(tr_np)), "validation_rows": int(len(val_np)),
                          "validation_families": val_acc["families"],
                          "validation_ls_bar": val_fams if len(val_fams) <= 200 else None},
        validation_accuracy=val_acc,
    )
    model = NFM(net=net, hidden=tuple(cfg.hidden), x_mean=x_mean, x_std=x_std, y_mean=y_mean, y_std=y_std,
                workspace=workspace, meta=info)
    return model, st.history


def write_metrics(history: list[EpochRecord], path) -> None:
    """The per-epoch metrics as CSV (atomic)."""
    from paperfold.provenance import atomic_path

    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        # wall seconds are left out: the same schedule gives the same bytes (the total is in the model's sidecar)
        fields = [k for k in EpochRecord.__dataclass_fields__ if k != "seconds"]
        wr = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        wr.writeheader()
        for r in history:
            wr.writerow(asdict(r))


def train_from_dataset(dataset_path, model_path, metrics_path, training: dict | None = None, threads: int | None = None,
                       progress: bool = True, workspace_path=None) -> NFM:
    """Train on a merged dataset file and write the checkpoint and the per-epoch metrics.

    The checkpoint records the dataset version id and file hash, the training config, the code version and
    a copy of the dataset's workspace outline (for ``in_workspace`` and the planner): the dataset artifact
    ``workspace_path`` (``results/dataset/workspace.json``, :func:`paperfold.planning.workspace.write_workspace`;
    its hash is recorded), or, without one, the same outline built from the dataset here.
    """
    from paperfold.manifold.dataset import read_dataset
    from paperfold.planning.workspace import Workspace, read_workspace
    from paperfold.provenance import file_sha256, provenance_record, write_sidecar

    training = dict(training or {})
    if threads is not None:
        training["threads"] = int(threads)
    cfg = TrainConfig.from_dict(training)
    cols, prov = read_dataset(dataset_path)
    if workspace_path is not None:
        ws, wsd = read_workspace(workspace_path)
        wdv = wsd.get("provenance", {}).get("dataset_version")
        if wdv is not None and wdv != prov.get("dataset_version"):
            raise ValueError(f"{workspace_path} was built from dataset {wdv}, not {prov.get('dataset_version')} "
                             f"({dataset_path}); rebuild it")
    else:
        ws = Workspace.from_points(cols["x_bar"], cols["z_bar"])
    meta = provenance_record({"training": cfg.model_dump(mode="json")}, inputs=[dataset_path], code=TRAIN_CODE,
                             kind="model")
    meta.update(dataset_version=prov.get("dataset_version"), dataset_sha256=file_sha256(dataset_path),
                simulation=prov.get("config", {}).get("simulation"),
                workspace_sha256=None if workspace_path is None else file_sha256(workspace_path))
    model, history = train(cols, cfg, progress=progress, meta=meta, workspace=ws.to_dict())
    write_metrics(history, metrics_path)
    model.save(model_path)
    seconds = round(history[-1].seconds, 2) if history else 0.0
    write_sidecar(model_path, {k: meta[k] for k in ("version", "code_version", "config_digest", "config", "inputs")},
                  train_seconds=seconds)
    print(f"trained on {len(cols['x_bar'])} rows in {seconds} s; "
          f"best validation {model.meta['best_validation']}; validation families "
          f"{model.meta['validation_split']['validation_families']}")
    return model
