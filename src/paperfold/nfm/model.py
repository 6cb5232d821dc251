"""The neural force manifold: a network from the grip position to the friction demand, grip angle and
suspended length (paper Sec. IV-B, eq. 14), with its checkpoint format.

Outputs. The network does not predict ``lambda = F_t / F_n`` itself. Where ``F_n`` is small (the barely
lifted strip) ``lambda`` runs off to infinity, and along the two low-force canyons ``lambda = |F_x| / F_n``
has a V-shaped kink where the horizontal force changes sign; a regression on ``lambda`` spends its capacity
on the former and rounds off the latter (the canyons are exactly where the planner goes). The paper's
released network predicts force components instead. Here the force output is the *direction* of the table's
force on the suspended region, ``psi = atan2(F_x, F_n)`` (signed; ``F_n >= 0`` on the whole manifold, so
``psi`` lies in ``(-pi/2, pi/2)``), and ``lambda = |tan psi|``:

- ``psi`` is bounded and smooth everywhere on the workspace, including where ``F_n -> 0`` (it goes to
  ``+-pi/2``) and through the canyons (it crosses zero linearly, so the V of ``lambda`` comes out sharp);
- where ``lambda < 1`` (``|psi| < pi/4``), ``d lambda / d psi = 1 + lambda^2 <= 2``: an error in ``psi``
  never turns into more than twice that error in ``lambda`` where the planner's costs matter;
- unlike the force components, it needs no output scale that changes by orders of magnitude over the
  workspace (``F_n`` runs from 0 to hundreds of ``rho g A L_gb`` at the taut rim).

``alpha`` and ``l_s_bar`` are smooth and bounded and are predicted directly. The force's size comes as
``fn_log = log(1 + F_n)`` (``F_n`` in ``rho g A L_gb``, from about 0.3 to 300 over the workspace): with ``psi`` it
gives both components, ``F_n = exp(fn_log) - 1`` and ``F_x = F_n tan psi``, and so the whole sheet's friction
demand ``D = |F_x| / (F_n + l - l_s)`` for a sheet of any length ``l`` (the sheet planner,
:mod:`paperfold.planning.sheet`). An error ``e`` in ``fn_log`` is a relative error ``e`` of ``1 + F_n``; it moves
``D`` by at most ``lambda e (l - l_s) (1 + F_n) / (F_n + l - l_s)^2``, below ``lambda e / 4`` where
``l - l_s >= 1``. The inputs are the grip position
``(x_bar, z_bar)``, with its polar coordinates ``(r_bar, theta)`` about the table edge (``features:
polar``) where the config asks for them (:func:`input_features`); inputs and outputs are standardised with
the dataset's mean and standard deviation (eq. 15), and both travel in the checkpoint.
"""

from __future__ import annotations

import collections
import io
import json
import pickle
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from paperfold.config import PAPER_HIDDEN  # the paper's network (Sec. IV-B), declared with the config
from paperfold.manifold.quantities import force_direction, lambda_from_direction
from paperfold.manifold.workspace import Workspace
from paperfold.provenance import atomic_path, dumps, verify_artifact

__all__ = ["OUTPUTS", "FEATURES", "ACTIVATIONS", "CHECKPOINT_FORMAT", "CheckpointError", "NFM", "build_network",
           "checkpoint_workspace", "input_features", "targets_from_columns"]

#: the network's raw outputs, in order
OUTPUTS = ("psi", "alpha", "ls_bar", "fn_log")
#: the checkpoint format this code reads and writes
CHECKPOINT_FORMAT = "paperfold-nfm/3"
#: the network's inputs for each ``features`` choice of the training config, in order
FEATURES = {"cartesian": ("x_bar", "z_bar"), "polar": ("x_bar", "z_bar", "r_bar", "theta")}
#: the hidden layers' activation for each ``activation`` choice of the training config
ACTIVATIONS = ("relu", "silu", "tanh", "gelu")


def _plain(obj):
    """``obj`` as plain JSON types (numpy scalars and arrays converted), so ``weights_only`` loading works."""
    return json.loads(dumps(obj))


class CheckpointError(ValueError):
    """A checkpoint that cannot be loaded: missing, foreign, another format or another architecture."""


def _load_failure(e: Exception) -> str:
    """What ``torch.load`` said of a file it could not load: the unpickler's own reason, without torch's advice
    to load it with ``weights_only=False`` (which would run the file's code: a checkpoint is read as weights
    only) or to allow its classes."""
    text = str(e)
    m = re.search(r"WeightsUnpickler error:\s*(.+?)(?:\.\s|\n|$)", text, re.S)
    if m:  # a pickle that is not plain tensors and values: name what it holds, not how to load it anyway
        reason = m.group(1).strip()
        reason = re.sub(r"\s*Please use .*", "", reason, flags=re.S)
        return f"not a weights-only checkpoint ({reason[:200]})"
    first = text.strip().splitlines()[0] if text.strip() else type(e).__name__
    return f"{type(e).__name__}: " + first.split(". If you ")[0].split(" This is an internal ")[0][:200]


class _OutlineUnpickler(pickle.Unpickler):
    """Unpickles a checkpoint's ``data.pkl`` without torch: plain values as they are, every tensor as ``None``.

    It resolves the three globals a checkpoint of :meth:`NFM.save` names (tensor rebuild, float storage,
    ``OrderedDict``) and refuses any other, so a foreign pickle runs no code here either."""

    _GLOBALS = {("torch._utils", "_rebuild_tensor_v2"): lambda *args: None,
                ("torch", "FloatStorage"): None,
                ("collections", "OrderedDict"): collections.OrderedDict}

    def find_class(self, module, name):
        if (module, name) not in self._GLOBALS:
            raise pickle.UnpicklingError(f"global {module}.{name} is not a value of a paperfold checkpoint")
        return self._GLOBALS[module, name]

    def persistent_load(self, pid):
        return None  # a tensor's storage: not read


def _check_format(path, blob) -> None:
    """A checkpoint's loaded dict is one of this code's format (:class:`CheckpointError` otherwise)."""
    if not isinstance(blob, dict) or "format" not in blob:
        raise CheckpointError(f"{path}: not a paperfold model checkpoint (no 'format' field)")
    if blob["format"] != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {blob['format']!r}, this code reads "
                              f"{CHECKPOINT_FORMAT!r}; retrain with this version")


def checkpoint_workspace(path):
    """The :class:`paperfold.manifold.workspace.Workspace` a checkpoint of :meth:`NFM.save` carries, read
    without torch and without building the network (for a figure that draws the outline only).

    The same checks of the file as :meth:`NFM.load` up to its format (present, its sidecar's bytes, a paperfold
    checkpoint of :data:`CHECKPOINT_FORMAT`, with an outline); :class:`CheckpointError` says what is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such model file (train one: snakemake -j2 results/model/nfm.pt)")
    verify_artifact(path)
    try:
        with zipfile.ZipFile(path) as z:
            names = [n for n in z.namelist() if n.endswith("/data.pkl")]
            blob = _OutlineUnpickler(io.BytesIO(z.read(names[0]))).load() if len(names) == 1 else None
    except (zipfile.BadZipFile, pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError) as e:
        raise CheckpointError(f"{path}: not a paperfold model: {type(e).__name__}: {str(e)[:200]}") from None
    _check_format(path, blob)
    if blob.get("workspace") is None:
        raise CheckpointError(f"{path}: this model carries no workspace outline")
    return Workspace.from_dict(blob["workspace"])


def targets_from_columns(cols: dict[str, np.ndarray]) -> np.ndarray:
    """The training targets :data:`OUTPUTS` of dataset columns, shape ``(n, 4)``."""
    psi = force_direction(cols["fx_bar"], cols["fn_bar"])
    return np.column_stack([psi, cols["alpha"], cols["ls_bar"], np.log1p(cols["fn_bar"])]).astype(np.float64)


def input_features(x_bar, z_bar, features: str = "cartesian") -> np.ndarray:
    """The network's inputs at grip positions, shape ``(n, len(FEATURES[features]))``, float64: ``x_bar,
    z_bar`` and, for ``polar``, ``r_bar = hypot(x_bar, z_bar)`` and ``theta = atan2(z_bar, x_bar)`` [rad]."""
    if features not in FEATURES:
        raise ValueError(f"features {features!r}: allowed are {', '.join(FEATURES)}")
    x = np.asarray(x_bar, dtype=np.float64).ravel()
    z = np.asarray(z_bar, dtype=np.float64).ravel()
    cols = [x, z] if features == "cartesian" else [x, z, np.hypot(x, z), np.arctan2(z, x)]
    return np.column_stack(cols)


def build_network(hidden=PAPER_HIDDEN, activation: str = "relu", n_in: int = 2, n_out: int = len(OUTPUTS)):
    """Fully connected network with ``activation`` after each hidden layer (none after the last layer)."""
    import torch

    act = {"relu": torch.nn.ReLU, "silu": torch.nn.SiLU, "tanh": torch.nn.Tanh, "gelu": torch.nn.GELU}
    if activation not in act:
        raise ValueError(f"activation {activation!r}: allowed are {', '.join(ACTIVATIONS)}")
    layers: list = []
    d = n_in
    for h in hidden:
        layers += [torch.nn.Linear(d, int(h)), act[activation]()]
        d = int(h)
    layers.append(torch.nn.Linear(d, n_out))
    return torch.nn.Sequential(*layers)


@dataclass
class NFM:
    """A trained neural force manifold: network, standardisation, workspace outline and provenance.

    Call :meth:`predict` with arrays of ``x_bar, z_bar``; it returns ``lambda, alpha, ls_bar``, the force
    components ``fx_bar, fn_bar``, the raw ``psi`` and ``in_workspace`` (a point outside the dataset's workspace is
    answered but flagged: the network extrapolates there and a planner must not trust it).
    """

    net: object  # torch.nn.Sequential
    hidden: tuple[int, ...]
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray
    workspace: dict | None = None
    meta: dict = field(default_factory=dict)
    activation: str = "relu"
    features: str = "cartesian"

    # -- evaluation -------------------------------------------------------------------------------------
    def raw(self, x_bar, z_bar, batch: int = 65536) -> np.ndarray:
        """The network's outputs :data:`OUTPUTS` in physical units, shape ``(..., 4)``."""
        import torch

        x_bar, z_bar = np.broadcast_arrays(np.asarray(x_bar, float), np.asarray(z_bar, float))
        shape = x_bar.shape
        X = (input_features(x_bar, z_bar, self.features) - self.x_mean) / self.x_std
        out = np.empty((X.shape[0], len(OUTPUTS)))
        self.net.eval()
        with torch.inference_mode():
            for i in range(0, X.shape[0], batch):
                out[i:i + batch] = self.net(torch.as_tensor(X[i:i + batch], dtype=torch.float32)).double().numpy()
        out = out * self.y_std + self.y_mean
        return out.reshape(*shape, len(OUTPUTS))

    def predict(self, x_bar, z_bar) -> dict[str, np.ndarray]:
        """``lambda, alpha, ls_bar, fx_bar, fn_bar, psi, in_workspace`` at the grip positions (nondimensional;
        ``fn_bar >= 0``, ``fx_bar`` signed as the dataset's)."""
        y = self.raw(x_bar, z_bar)
        psi = y[..., 0]
        fn = np.maximum(np.expm1(y[..., 3]), 0.0)
        out = {
            "lambda": lambda_from_direction(psi),
            "alpha": y[..., 1],
            "ls_bar": y[..., 2],
            "fx_bar": fn * np.tan(psi),
            "fn_bar": fn,
            "psi": psi,
        }
        out["in_workspace"] = self.in_workspace(x_bar, z_bar)
        return out

    __call__ = predict

    def in_workspace(self, x_bar, z_bar) -> np.ndarray:
        """Whether each point lies inside the workspace outline of the training data."""
        x_bar, z_bar = np.broadcast_arrays(np.asarray(x_bar, float), np.asarray(z_bar, float))
        if self.workspace is None:
            return np.zeros(x_bar.shape, dtype=bool)
        return np.asarray(self.workspace_outline().contains(x_bar, z_bar), dtype=bool)

    def workspace_outline(self):
        """The :class:`paperfold.manifold.workspace.Workspace` of the training data."""
        if self.workspace is None:
            raise CheckpointError("this model carries no workspace outline")
        if not hasattr(self, "_ws"):
            self._ws = Workspace.from_dict(self.workspace)
        return self._ws

    # -- checkpoint -------------------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the checkpoint atomically (weights, standardisation, architecture, workspace, meta)."""
        import torch

        blob = {
            "format": CHECKPOINT_FORMAT,
            "architecture": {"kind": f"mlp-{self.activation}", "hidden": list(self.hidden),
                             "inputs": list(FEATURES[self.features]), "outputs": list(OUTPUTS)},
            "state_dict": self.net.state_dict(),
            "standardisation": {"x_mean": self.x_mean.tolist(), "x_std": self.x_std.tolist(),
                                "y_mean": self.y_mean.tolist(), "y_std": self.y_std.tolist()},
            "workspace": _plain(self.workspace),
            "meta": _plain(self.meta),
        }
        # through memory: torch names the archive's folder after the file, and the temporary name is random
        buf = io.BytesIO()
        torch.save(blob, buf)
        with atomic_path(path) as tmp:
            tmp.write_bytes(buf.getvalue())

    @classmethod
    def load(cls, path, code_version: str | None = None) -> NFM:
        """Read a checkpoint written by :meth:`save`; :class:`CheckpointError` says what is wrong.

        With ``code_version`` (the training stage's, as the pipeline knows it), a checkpoint made by other
        training code is refused: what is planned must come from the network this code would train.
        """
        import torch

        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"{path}: no such model file (train one: snakemake -j2 results/model/nfm.pt)")
        verify_artifact(path)  # its bytes are the ones its sidecar recorded (ArtifactError), where it has one
        try:
            blob = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as e:  # torch raises several types for a foreign or damaged file
            raise CheckpointError(f"{path}: not a paperfold model: {_load_failure(e)}") from None
        _check_format(path, blob)
        arch = blob.get("architecture", {})
        activation = str(arch.get("kind", "")).removeprefix("mlp-")
        features = next((f for f, names in FEATURES.items() if list(names) == arch.get("inputs")), None)
        if activation not in ACTIVATIONS or features is None or arch.get("outputs") != list(OUTPUTS):
            inputs = " or ".join(",".join(v) for v in FEATURES.values())
            raise CheckpointError(f"{path}: architecture {arch} does not match this code's (kind mlp-"
                                  f"{'|'.join(ACTIVATIONS)}, inputs {inputs}, outputs {','.join(OUTPUTS)})")
        hidden = tuple(int(h) for h in arch.get("hidden", ()))
        net = build_network(hidden, activation, n_in=len(FEATURES[features]))
        state = blob["state_dict"]
        expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
        got = {k: tuple(v.shape) for k, v in state.items()}
        if expected != got:
            raise CheckpointError(f"{path}: weights do not fit the stated architecture (hidden {list(hidden)}): "
                                  f"expected tensors {expected}, found {got}")
        meta = blob.get("meta", {})
        if code_version is not None and meta.get("code_version") != code_version:
            raise CheckpointError(f"{path}: made by training code {meta.get('code_version')!r}, this pipeline's "
                                  f"training code is {code_version!r}; retrain it (snakemake -j2 {path})")
        net.load_state_dict(state)
        s = blob["standardisation"]
        return cls(net=net, hidden=hidden, x_mean=np.array(s["x_mean"]), x_std=np.array(s["x_std"]),
                   y_mean=np.array(s["y_mean"]), y_std=np.array(s["y_std"]), workspace=blob.get("workspace"),
                   meta=meta, activation=activation, features=features)
