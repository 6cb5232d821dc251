"""Run the `paperfold` command line as a user would; and the small files its commands read.

:func:`run_cli` calls the console script's own ``paperfold.cli.main.main`` in this process, with stdout and
stderr captured and an uncaught exception printed as its traceback with exit status 1, as the interpreter would: each
command's behaviour is the same, without a new interpreter loading torch and compiling kernels for every call.
:func:`run_cli_process` runs ``python -m paperfold.cli`` in a subprocess (the entry point itself;
tests/test_project.py).
"""

import contextlib
import io
import subprocess
import sys
import traceback
from pathlib import Path

from paperfold.cli import main


def run_cli_process(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paperfold.cli", *args], capture_output=True, text=True, check=False)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        except Exception:  # what the interpreter prints for an uncaught exception, and its status
            traceback.print_exc()
            code = 1
    return subprocess.CompletedProcess(["paperfold", *args], code, out.getvalue(), err.getvalue())


def tiny_checkpoint(path: Path) -> Path:
    """A small network saved at ``path`` (seeded random weights, no training: a checkpoint the commands read), its
    workspace a box that holds the A4 half fold's start and goal (0 <= x_bar <= 8, 0 <= z_bar <= 4)."""
    import numpy as np
    import torch

    from paperfold.manifold.workspace import Workspace
    from paperfold.nfm.model import NFM, build_network

    torch.manual_seed(0)
    x, z = (g.ravel() for g in np.meshgrid(np.linspace(0.0, 8.0, 33), np.linspace(0.0, 4.0, 17)))
    model = NFM(net=build_network((8, 8)), hidden=(8, 8), x_mean=np.array([4.0, 2.0]),
                x_std=np.array([2.0, 1.0]), y_mean=np.array([0.0, 1.0, 2.0, 1.0]), y_std=np.array([0.3, 0.3, 1.0, 0.5]),
                workspace=Workspace.from_points(x, z, scale=0.6).to_dict(), meta={"dataset_version": "tiny"})
    model.save(path)
    return path


def toy_model():
    """A small network trained for a few epochs on a made-up smooth manifold (``x_bar`` in [0, 4], ``z_bar`` in
    [0.05, 2]; seeded): a trained checkpoint for tests that need one quickly."""
    import numpy as np

    from paperfold.manifold.workspace import Workspace
    from paperfold.nfm.train import TrainConfig, train

    rng = np.random.default_rng(4)
    x, z = rng.uniform(0.0, 4.0, 600), rng.uniform(0.05, 2.0, 600)
    cols = {"x_bar": x, "z_bar": z, "fx_bar": 0.1 + z, "fn_bar": np.ones_like(x), "alpha": 0.3 * x + z,
            "ls_bar": 1.5 + 0.5 * x}
    model, _ = train(cols, TrainConfig(hidden=(16,), epochs=3, final_epochs=1, patience=2, threads=1),
                     workspace=Workspace.from_points(x, z, scale=0.6).to_dict(), meta={})
    return model
