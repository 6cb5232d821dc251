"""The workspace of a merged dataset as a JSON artifact (``results/dataset/workspace.json``).

Apart from :mod:`paperfold.manifold.workspace` so that the outline's geometry (which the network's checkpoint, the
planner and the figures load) does not import the dataset's reader and, through it, the sampler and its solvers.
The file is read back by :func:`paperfold.manifold.workspace.read_workspace`.
"""

from __future__ import annotations

from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.workspace import Workspace
from paperfold.provenance import atomic_write_text, dumps, file_sha256, provenance_record

__all__ = ["write_workspace"]


def write_workspace(dataset_path, out_json, scale: float | None = None) -> Workspace:
    """Build W from a merged dataset's grip positions and write it as JSON with provenance (atomic)."""
    cols, prov = read_dataset(dataset_path)
    ws = Workspace.from_points(cols["x_bar"], cols["z_bar"], scale=scale)
    d = ws.to_dict()
    d["provenance"] = provenance_record(inputs=[dataset_path], code=("paperfold.manifold.workspace",))
    d["provenance"].update(dataset_version=prov.get("dataset_version"), dataset_sha256=file_sha256(dataset_path),
                           samples=int(len(cols["x_bar"])))
    d["area_bar"] = ws.area
    d["bounds_bar"] = list(ws.bounds)
    atomic_write_text(out_json, dumps(d))
    return ws
