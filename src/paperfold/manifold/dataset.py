"""The force-manifold dataset: parquet shards of DER samples, merged and given dimensional columns.

A shard holds the valid samples of a set of suspended lengths (one family each), nondimensional, with the
config that shaped it, the code version and its per-family summary in the file metadata. The merge checks
every shard (readable, the expected schema, the same code version and sampling config), adds the
dimensional columns at the simulation's ``L_gb``, and writes one file with units in the field metadata,
provenance and a dataset version id (a content hash of the samples).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from paperfold.config import load_config
from paperfold.manifold.sampling import SAMPLE_COLUMNS, SampleConfig, sample_shard
from paperfold.provenance import (
    atomic_path,
    code_version,
    dumps,
    file_sha256,
    provenance_record,
    verify_artifact,
    write_sidecar,
)
from paperfold.units import Material

__all__ = [
    "ShardError",
    "shard_ls_values",
    "sample_config",
    "simulation_material",
    "SHARD_SCHEMA",
    "DATASET_SCHEMA",
    "write_shard",
    "merge_shards",
    "read_dataset",
]

_META_KEY = b"paperfold.provenance"
#: the code that makes shards and merges them (its code version is recorded in both and checked at the merge)
DATASET_CODE = ("paperfold.manifold.dataset",)
_SUMMARY_KEY = b"paperfold.summary"

_NONDIM_UNITS = {
    "x_bar": "x / L_gb [-]",
    "z_bar": "z / L_gb [-]",
    "lambda": "F_t / F_n [-]",
    "alpha": "pi - tangent angle at the grip [rad]",
    "ls_bar": "l_s / L_gb [-]",
    "ft_bar": "F_t / (rho g A L_gb) [-]",
    "fn_bar": "F_n / (rho g A L_gb) [-]",
    "fx_bar": "signed horizontal component of F_C / (rho g A L_gb), +x positive [-]",
    "min_node_z_bar": "lowest suspended node height / L_gb [-]",
    "theta_min": "smallest tangent angle of the suspended region [rad]",
    "theta_max": "largest tangent angle of the suspended region [rad]",
    "kappa_bar_max": "largest curvature of the suspended region x L_gb [-]",
}
_DIM_UNITS = {"x": "m", "z": "m", "ls": "m", "ft": "N", "fn": "N", "fx": "N"}

SHARD_SCHEMA = pa.schema([pa.field(k, pa.float64(), metadata={"unit": _NONDIM_UNITS[k]}) for k in SAMPLE_COLUMNS])
DATASET_SCHEMA = pa.schema(
    list(SHARD_SCHEMA) + [pa.field(k, pa.float64(), metadata={"unit": u}) for k, u in _DIM_UNITS.items()]
)


class ShardError(ValueError):
    """A shard that cannot be merged; the message names the file."""


def shard_ls_values(sampling: dict, shard: int) -> np.ndarray:
    """The suspended lengths of shard ``shard``: a contiguous block of the ``l_s`` grid.

    Contiguous blocks let each family be seeded from its neighbour (continuation in ``l_s``).
    """
    grid = np.arange(sampling["ls_min"], sampling["ls_max"] + 1e-9, sampling["ls_step"])
    n = int(sampling["n_shards"])
    if not 0 <= shard < n:
        raise ValueError(f"shard {shard} out of range 0..{n - 1}")
    return np.array_split(grid, n)[shard]


def simulation_material(sim: dict) -> Material:
    """The paper the simulation stands for (its L_gb, thickness, density, width)."""
    return Material.from_lgb(sim["lgb"], h=sim["thickness"], rho=sim["density"], w=sim["width"])


def sample_config(sampling: dict, sim: dict) -> SampleConfig:
    """The :class:`SampleConfig` of the config's ``sampling`` and ``simulation`` sections."""
    mat = simulation_material(sim)
    return SampleConfig(
        dl=sampling["dl"], min_edges=sampling["min_edges"], step=sampling["step"],
        ks=mat.ks / mat.force_scale,
    )


def load_sample_config(config_path=None) -> SampleConfig:
    """The sampling resolution of a config file (validated, :mod:`paperfold.config`), or of the defaults."""
    cfg = load_config(config_path).as_dict()
    return sample_config(cfg["sampling"], cfg["simulation"])


def write_shard(path, shard: int, sampling: dict, sim: dict, progress: bool = True) -> dict:
    """Simulate one shard and write it; returns its summary. Same config -> same bytes."""
    ls_values = shard_ls_values(sampling, shard)
    cols, summary = sample_shard(ls_values, sample_config(sampling, sim), progress=progress)
    summary = {"shard": shard, "ls_values": [float(v) for v in ls_values], **summary}
    table = pa.table({k: cols[k] for k in SAMPLE_COLUMNS}, schema=SHARD_SCHEMA)
    prov = provenance_record({"sampling": sampling, "simulation": sim, "shard": shard}, code=DATASET_CODE,
                             kind="shard")
    meta = {"code_version": prov["code_version"], "sampling": sampling, "simulation": sim, "shard": shard,
            "config_digest": prov["config_digest"], "version": prov["version"]}
    timings = {"seconds": summary.pop("seconds")} if "seconds" in summary else {}
    table = table.replace_schema_metadata({_META_KEY: dumps(meta), _SUMMARY_KEY: dumps(summary)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    write_sidecar(path, prov, **timings)
    return summary


def _read_shard(path: Path) -> tuple[pa.Table, dict, dict]:
    try:
        table = pq.read_table(path)
    except Exception as e:  # pyarrow raises several types for a damaged file
        raise ShardError(f"{path}: not a readable parquet shard ({e})") from None
    if not table.schema.equals(SHARD_SCHEMA, check_metadata=False):
        raise ShardError(f"{path}: foreign schema {table.schema.names} (expected {SHARD_SCHEMA.names} as float64)")
    md = table.schema.metadata or {}
    if _META_KEY not in md or _SUMMARY_KEY not in md:
        raise ShardError(f"{path}: no paperfold provenance metadata")
    return table, json.loads(md[_META_KEY]), json.loads(md[_SUMMARY_KEY])


def merge_shards(shards, out_path, summary_path=None, config: dict | None = None) -> str:
    """Check and merge shards into the dataset; returns the dataset version id.

    Every shard must be readable, have the shard schema, and come from the current code version and the
    same sampling/simulation config; otherwise :class:`ShardError` names the file and nothing is written.
    """
    shards = [Path(s) for s in shards]
    if not shards:
        raise ShardError("no shards to merge")
    current = code_version(*DATASET_CODE)
    tables, metas, summaries = [], [], []
    for p in shards:
        t, meta, summ = _read_shard(p)
        if meta.get("code_version") != current:
            raise ShardError(f"{p}: made by code version {meta.get('code_version')}, this is {current}; "
                             "rerun its simulation")
        if metas and (meta["sampling"], meta["simulation"]) != (metas[0]["sampling"], metas[0]["simulation"]):
            raise ShardError(f"{p}: sampling/simulation config differs from {shards[0]}")
        tables.append(t)
        metas.append(meta)
        summaries.append(summ)
    sim = metas[0]["simulation"]
    mat = simulation_material(sim)
    merged = pa.concat_tables([t.replace_schema_metadata(None) for t in tables])
    cols = {k: merged.column(k).to_numpy() for k in SAMPLE_COLUMNS}
    cols["x"] = cols["x_bar"] * mat.lgb
    cols["z"] = cols["z_bar"] * mat.lgb
    cols["ls"] = cols["ls_bar"] * mat.lgb
    cols["ft"] = cols["ft_bar"] * mat.force_scale
    cols["fn"] = cols["fn_bar"] * mat.force_scale
    cols["fx"] = cols["fx_bar"] * mat.force_scale
    table = pa.table({k: cols[k] for k in DATASET_SCHEMA.names}, schema=DATASET_SCHEMA)
    digest = hashlib.sha256()
    for k in SAMPLE_COLUMNS:
        digest.update(np.ascontiguousarray(cols[k]).tobytes())
    version = "nfm-" + digest.hexdigest()[:16]
    prov = provenance_record(config or {"sampling": metas[0]["sampling"], "simulation": sim}, inputs=shards,
                             code=DATASET_CODE, kind="dataset")
    prov.update(dataset_version=version, rows=table.num_rows, simulation_lgb_m=mat.lgb,
                force_unit_N=mat.force_scale)
    table = table.replace_schema_metadata({_META_KEY: dumps(prov), b"paperfold.dataset_version": version})
    total = {
        "dataset_version": version,
        "rows": table.num_rows,
        "shards": [{"file": str(p), "sha256": file_sha256(p), **s} for p, s in zip(shards, summaries)],
    }
    with atomic_path(out_path) as tmp:
        pq.write_table(table, tmp)
    write_sidecar(out_path, prov)
    if summary_path is not None:
        with atomic_path(summary_path) as tmp:
            Path(tmp).write_text(dumps(total))
    return version


def read_dataset(path) -> tuple[dict[str, np.ndarray], dict]:
    """Columns and provenance of a merged dataset; a damaged file is a :class:`ShardError` naming it, one changed
    since its sidecar recorded its hash an :class:`~paperfold.provenance.ArtifactError` (no sidecar: not checked)."""
    verify_artifact(path)
    try:
        table = pq.read_table(path)
    except Exception as e:  # pyarrow raises several types for a damaged file
        raise ShardError(f"{path}: not a readable parquet dataset ({e}); rebuild it (snakemake -j2 {path})") from None
    md = table.schema.metadata or {}
    return {k: table.column(k).to_numpy() for k in table.schema.names}, json.loads(md.get(_META_KEY, b"{}"))


def holdout_ls_values(sampling: dict, every: int) -> np.ndarray:
    """Suspended lengths of the held-out families: half-way between the training grid's, every ``every``-th.

    They are not in the training data (and their grip positions lie between its families), so the network's
    error on them is an honest test of its interpolation.
    """
    if int(every) < 1:
        raise ValueError(f"holdout 'every' must be >= 1, got {every}")
    grid = np.arange(sampling["ls_min"], sampling["ls_max"] + 1e-9, sampling["ls_step"])
    mid = grid[:-1] + 0.5 * sampling["ls_step"]
    return mid[:: int(every)]


def write_holdout(path, sampling: dict, sim: dict, every: int, progress: bool = True) -> dict:
    """Simulate the held-out families (:func:`holdout_ls_values`) into one file with the dataset's schema."""
    ls_values = holdout_ls_values(sampling, every)
    cols, summary = sample_shard(ls_values, sample_config(sampling, sim), progress=progress)
    mat = simulation_material(sim)
    cols["x"], cols["z"], cols["ls"] = cols["x_bar"] * mat.lgb, cols["z_bar"] * mat.lgb, cols["ls_bar"] * mat.lgb
    for k in ("ft", "fn", "fx"):
        cols[k] = cols[f"{k}_bar"] * mat.force_scale
    table = pa.table({k: cols[k] for k in DATASET_SCHEMA.names}, schema=DATASET_SCHEMA)
    prov = provenance_record({"sampling": sampling, "simulation": sim, "holdout_every": int(every)}, code=DATASET_CODE,
                             kind="holdout")
    prov.update(rows=table.num_rows, ls_values=[float(v) for v in ls_values], summary=summary)
    table = table.replace_schema_metadata({_META_KEY: dumps(prov)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return {"rows": table.num_rows, **summary}
