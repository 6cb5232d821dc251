"""Training the neural force manifold (the network of paper Sec. IV-B; the schedule chosen for this problem).

Two phases, both seeded and deterministic on CPU for a given thread count:

1. **split**: Adam with a one-cycle learning rate (torch's ``OneCycleLR``: up to ``lr_adam``, then a cosine
   down to nearly zero) on an 80/20 train/validation split *by family* (:func:`split_by_family`: whole
   ``l_s`` families are held out, so the validation error measures interpolation between families, as the
   held-out test does). The mini-batch starts at ``batch_start`` and doubles at evenly spaced epochs up to
   ``batch_max``. The loss is the mean absolute error; the state with the best validation error is kept
   (and the phase ends early after ``patience`` epochs without a 1 % better one).
2. **full**: the whole dataset, ``final_epochs`` epochs of Adam at ``batch_max`` with the rate annealed from
   ``final_lr`` to zero (``final_optimizer: adam``), or ``final_epochs`` iterations of full-batch L-BFGS
   (strong Wolfe line search), in float64 with ``final_float64``, on a pseudo-Huber loss: MAE-like for
   errors above ``huber_delta`` (so the few large errors at the workspace's rim do not steer the fit, as
   they do with a squared error) and smooth below it, as the quasi-Newton model needs. L-BFGS lowers the
   training loss further but fits the families between the training ones worse (docs/benchmarks.md).

Every loss measures each output in units of its accuracy target (``TrainConfig.tolerance``): an error of
``tol_k`` in output ``k`` costs 1, so no output's accuracy is bought with another's.
"""

from __future__ import annotations

import csv
import ctypes
import hashlib
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from paperfold.config import TrainingConfig
from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.quantities import friction_demand
from paperfold.manifold.workspace import Workspace, read_workspace
from paperfold.nfm.model import NFM, OUTPUTS, build_network, input_features, targets_from_columns
from paperfold.provenance import atomic_path, dumps, file_sha256, provenance_record, write_sidecar

__all__ = ["TrainConfig", "EpochRecord", "train", "write_metrics", "split_by_family",
           "validation_errors", "pin_threads"]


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
    val_mae_fn_log: float
    seconds: float


def pin_threads(threads: int) -> None:
    """Run every CPU kernel torch calls on exactly ``threads`` threads.

    torch's own parallel loops split their work by the OpenMP team size, which stays what it was set to
    while OpenMP's dynamic adjustment is off (its default). MKL, which runs the matrix products, may by
    itself use fewer threads than it was given (its dynamic adjustment, on by default); a product split
    over another count of threads sums in another order. So MKL's adjustment is switched off here too.
    """
    import torch

    torch.set_num_threads(int(threads))
    lib = Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"
    try:  # MKL ships inside libtorch_cpu; a build without it has no adjustment to switch off
        ctypes.CDLL(str(lib)).MKL_Set_Dynamic(ctypes.c_int(0))  # by value (mkl_set_dynamic is the Fortran one)
    except (OSError, AttributeError):
        pass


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


#: a mini-batch is at most this share of the rows, so that a small dataset still takes several steps an epoch
MAX_BATCH_SHARE = 0.25


def largest_batch(cfg: TrainConfig, rows: int) -> int:
    """``batch_max``, or ``MAX_BATCH_SHARE`` of ``rows`` where that is smaller (never below ``batch_start``)."""
    return max(cfg.batch_start, min(cfg.batch_max, int(MAX_BATCH_SHARE * rows)))


def batch_schedule(cfg: TrainConfig, rows: int) -> list[int]:
    """The split phase's mini-batch per epoch on ``rows`` training rows: ``batch_start``, doubled at evenly
    spaced epochs up to :func:`largest_batch` (each size runs for the same number of epochs)."""
    top = largest_batch(cfg, rows)
    sizes = [cfg.batch_start]
    while sizes[-1] * 2 <= top:
        sizes.append(sizes[-1] * 2)
    return [sizes[e * len(sizes) // cfg.epochs] for e in range(cfg.epochs)]


def pseudo_huber(u, delta: float):
    """``delta * (sqrt(1 + (u / delta)^2) - 1)``: about ``|u| - delta`` above ``delta``, ``u^2 / (2 delta)``
    below; smooth everywhere."""
    return delta * (((u / delta) ** 2 + 1).sqrt() - 1)


def _adam_on_all_rows(torch, cfg, net, adam_epoch, evaluate, val_idx, rows, history, bar, t0) -> None:
    """The full phase with Adam: ``final_epochs`` epochs over all rows at :func:`largest_batch`
    (``batch_max`` on a large dataset), the rate falling from ``final_lr`` to zero on a cosine."""
    all_idx = torch.arange(rows)
    batch = largest_batch(cfg, rows)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.final_lr)
    steps = cfg.final_epochs * math.ceil(rows / batch)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 0.5 * (1.0 + math.cos(math.pi * step / steps)))
    last = len(history)
    for k in range(cfg.final_epochs):
        lr = opt.param_groups[0]["lr"]
        tr = adam_epoch(opt, sched, all_idx, batch)
        val, mae = evaluate(val_idx)  # no longer held out: recorded to show the phase's progress
        history.append(EpochRecord(last + k + 1, "full", "adam", batch, lr, tr, val, *mae,
                                   time.perf_counter() - t0))
        bar.update(1)
        bar.set_postfix(loss=f"{tr:.3f}", phase="full")


def _lbfgs_on_all_rows(torch, cfg, net, Xt, Yt, scale, evaluate, val_idx, history, bar, t0) -> None:
    """The full phase with L-BFGS: ``final_epochs`` full-batch iterations (strong Wolfe line search) on the
    pseudo-Huber loss, in float64 with ``final_float64``; the weights go back to float32 after it."""
    dtype = torch.float64 if cfg.final_float64 else torch.float32
    net.to(dtype)
    Xa, Ya, sa = Xt.to(dtype), Yt.to(dtype), scale.to(dtype)
    # one iteration per call (a record each), with up to 25 evaluations for its line search
    lbfgs = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=1, max_eval=25, history_size=cfg.lbfgs_history,
                              tolerance_grad=0.0, tolerance_change=0.0, line_search_fn="strong_wolfe")

    def closure():
        lbfgs.zero_grad(set_to_none=True)
        loss = pseudo_huber((net(Xa) - Ya) * sa, cfg.huber_delta).mean()
        loss.backward()
        return loss

    last = len(history)
    for k in range(cfg.final_epochs):
        loss = float(lbfgs.step(closure).detach())
        if not math.isfinite(loss):
            raise FloatingPointError(f"L-BFGS iteration {k + 1}: loss {loss}; lower final_epochs or check the data")
        val, mae = evaluate(val_idx)  # no longer held out: recorded to show the phase's progress
        history.append(EpochRecord(last + k + 1, "full", "lbfgs", len(Xt), 1.0, loss, val, *mae,
                                   time.perf_counter() - t0))
        bar.update(1)
        bar.set_postfix(loss=f"{loss:.4f}", phase="full")
    net.to(torch.float32)  # stored and evaluated in float32: its rounding is far below the accuracy asked for


class _LogLines:
    """The progress of a run whose stderr is a log file, not a terminal: a plain line every ``every`` epochs
    (tqdm's redraws are carriage returns, one long line in a file)."""

    def __init__(self, total: int, every: int):
        self.total, self.every, self.n, self.post = total, every, 0, ""

    def update(self, k: int) -> None:
        self.n += k
        if self.n % self.every == 0 or self.n == self.total:
            print(f"train NFM: epoch {self.n}/{self.total} {self.post}".rstrip(), file=sys.stderr, flush=True)

    def set_postfix(self, **kw) -> None:
        self.post = ", ".join(f"{k}={v}" for k, v in kw.items())

    def close(self) -> None:
        pass


def _progress_bar(total: int, progress: bool):
    """tqdm's bar on a terminal; a line every 10 % of the epochs where stderr is a file; nothing without
    ``progress``."""
    if progress and not sys.stderr.isatty():
        return _LogLines(total, max(1, math.ceil(total / 10)))
    return tqdm(total=total, desc="train NFM", unit="epoch", disable=not progress, mininterval=2.0)


def train(cols: dict[str, np.ndarray], cfg: TrainConfig = TrainConfig(), *, progress: bool = False,
          meta: dict | None = None, workspace: dict | None = None) -> tuple[NFM, list[EpochRecord]]:
    """Train on dataset columns (``x_bar, z_bar, fx_bar, fn_bar, alpha, ls_bar``); returns the model and
    the per-epoch records (one per Adam epoch, one per L-BFGS iteration). Same data, config and thread
    count -> the same weights, bit for bit."""
    import torch

    pin_threads(cfg.threads)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(cfg.seed)
    gen = torch.Generator().manual_seed(cfg.seed)

    X = input_features(cols["x_bar"], cols["z_bar"], cfg.features)
    Y = targets_from_columns(cols)
    if len(X) < 10 or not np.all(np.isfinite(X)) or not np.all(np.isfinite(Y)):
        raise ValueError(f"training needs >= 10 finite rows, got {len(X)} (finite: {np.isfinite(Y).all()})")
    x_mean, x_std = X.mean(0), X.std(0)
    y_mean, y_std = Y.mean(0), Y.std(0)
    y_std = np.where(y_std > 0, y_std, 1.0)  # a constant output (a toy dataset's force) is its mean
    Xt = torch.as_tensor((X - x_mean) / x_std, dtype=torch.float32)
    Yt = torch.as_tensor((Y - y_mean) / y_std, dtype=torch.float32)
    # standardised error * scale = error in tolerance units
    scale = torch.as_tensor(y_std / np.asarray(cfg.tolerance), dtype=torch.float32)

    tr_np, val_np = split_by_family(cols["ls_bar"], cfg.val_fraction, cfg.seed)
    tr_idx, val_idx = torch.as_tensor(tr_np), torch.as_tensor(val_np)
    net = build_network(cfg.hidden, cfg.activation, n_in=X.shape[1])

    def model_of(net) -> NFM:
        return NFM(net=net, hidden=tuple(cfg.hidden), x_mean=x_mean, x_std=x_std, y_mean=y_mean, y_std=y_std,
                   activation=cfg.activation, features=cfg.features)

    def evaluate(idx):
        dtype = next(net.parameters()).dtype
        net.eval()
        with torch.inference_mode():
            err = (net(Xt[idx].to(dtype)) - Yt[idx].to(dtype)).abs().float()
        net.train()
        return float((err * scale).mean()), err.mean(0).double().numpy() * y_std

    t0 = time.perf_counter()
    history: list[EpochRecord] = []
    bar = _progress_bar(cfg.epochs + cfg.final_epochs, progress)

    # -- split phase: Adam, one-cycle rate, growing batches, on the training families ----------------------
    batches = batch_schedule(cfg, len(tr_idx))
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr_adam)
    steps = sum(math.ceil(len(tr_idx) / b) for b in batches)
    if steps >= 20:  # torch's one-cycle: rate lr_adam / 25 rising to lr_adam over 10 % of the steps, then cosine
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr_adam, total_steps=steps, pct_start=0.1)
    else:  # too few steps for a cycle (a test's toy schedule): a constant rate
        sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 1.0)
    best, since_best, best_state = float("inf"), 0, None
    def adam_epoch(opt, sched, idx, batch) -> float:
        """One epoch of MAE steps in a seeded order; the mean training loss (tolerance units)."""
        order = idx[torch.randperm(len(idx), generator=gen)]
        total = 0.0
        for i in range(0, len(order), batch):
            b = order[i:i + batch]
            opt.zero_grad(set_to_none=True)
            loss = ((net(Xt[b]) - Yt[b]).abs() * scale).mean()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss.detach()) * len(b)
        return total / len(order)

    for epoch, batch in enumerate(batches, start=1):
        lr = opt.param_groups[0]["lr"]
        tr = adam_epoch(opt, sched, tr_idx, batch)
        val, mae = evaluate(val_idx)
        history.append(EpochRecord(epoch, "split", "adam", batch, lr, tr, val, *mae, time.perf_counter() - t0))
        bar.update(1)
        bar.set_postfix(val=f"{val:.3f}", bs=batch)
        if val < 0.99 * best:
            best, since_best = val, 0
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
        else:
            since_best += 1
            if since_best >= cfg.patience:
                break
    net.load_state_dict(best_state)
    # the split phase's model on its validation families (before the whole-dataset phase sees them)
    val_acc = validation_errors(model_of(net), cols, val_np)
    val_fams = sorted({round(float(v), 9) for v in np.asarray(cols["ls_bar"])[val_np]})
    val_acc.update(families=len(val_fams), rows=int(len(val_np)))

    # -- full phase: the whole dataset, Adam (batch_max, rate cosine-annealed) or full-batch L-BFGS --------
    if cfg.final_optimizer == "adam":
        _adam_on_all_rows(torch, cfg, net, adam_epoch, evaluate, val_idx, len(X), history, bar, t0)
    else:
        _lbfgs_on_all_rows(torch, cfg, net, Xt, Yt, scale, evaluate, val_idx, history, bar, t0)
    bar.close()

    split_records = [r for r in history if r.phase == "split"]
    best_split = min(split_records, key=lambda r: r.val_loss)
    info = dict(meta or {})
    info.update(
        train_config=cfg.model_dump(mode="json"),
        rows=int(len(X)),
        epochs=len(history),
        best_validation={"epoch": best_split.epoch, "loss": best_split.val_loss,
                         **{f"mae_{k}": getattr(best_split, f"val_mae_{k}") for k in OUTPUTS}},
        final_train_loss=history[-1].train_loss,
        validation_split={"kind": "by l_s family", "train_rows": int(len(tr_np)), "validation_rows": int(len(val_np)),
                          "validation_families": val_acc["families"],
                          "validation_ls_bar": val_fams if len(val_fams) <= 200 else None},
        validation_accuracy=val_acc,
    )
    model = model_of(net)
    model.workspace, model.meta = workspace, info
    return model, history


def write_metrics(history: list[EpochRecord], path) -> None:
    """The per-epoch metrics as CSV (atomic)."""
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
    ``workspace_path`` (``results/dataset/workspace.json``, :func:`paperfold.manifold.workspace_file.write_workspace`),
    or, without one, the same outline built from the dataset here. What is recorded of the outline is its
    geometry and the hash of that geometry, not the file's hash: the file also carries its own provenance
    (the code version of the whole package), and the checkpoint's bytes must depend on the config, the
    dataset and the training code only.
    """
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
                workspace_outline_sha256=hashlib.sha256(dumps(ws.to_dict()).encode()).hexdigest())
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
