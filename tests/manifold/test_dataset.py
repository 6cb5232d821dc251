"""Shards, merge, provenance, and a validity scan of the whole default dataset."""

import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from paperfold.config import default_config
from paperfold.manifold.dataset import (
    SHARD_SCHEMA,
    ShardError,
    merge_shards,
    read_dataset,
    simulation_material,
    write_shard,
)
from paperfold.provenance import file_sha256

DEFAULT_SAMPLING = default_config().sampling.model_dump()
DEFAULT_SIMULATION = default_config().simulation.model_dump()

TINY = {"ls_min": 2.0, "ls_max": 3.0, "ls_step": 0.5, "step": 0.25, "dl": 0.03, "min_edges": 40, "n_shards": 2}


@pytest.fixture(scope="module")
def tiny_shards(tmp_path_factory):
    d = tmp_path_factory.mktemp("shards")
    paths = [d / f"shard_{i:03d}.parquet" for i in range(TINY["n_shards"])]
    for i, p in enumerate(paths):
        write_shard(p, i, TINY, DEFAULT_SIMULATION, progress=False)
    return paths


def test_same_config_same_bytes(tiny_shards, tmp_path):
    again = tmp_path / "again.parquet"
    write_shard(again, 0, TINY, DEFAULT_SIMULATION, progress=False)
    assert file_sha256(again) == file_sha256(tiny_shards[0])


def test_merge_has_units_provenance_and_dimensional_columns(tiny_shards, tmp_path):
    out, summ = tmp_path / "ds.parquet", tmp_path / "summary.json"
    version = merge_shards(tiny_shards, out, summ)
    cols, prov = read_dataset(out)
    schema = pq.read_schema(out)
    assert schema.field("x").metadata[b"unit"] == b"m" and schema.field("ft").metadata[b"unit"] == b"N"
    assert b"L_gb" in schema.field("x_bar").metadata[b"unit"]
    mat = simulation_material(DEFAULT_SIMULATION)
    assert np.allclose(cols["x"], cols["x_bar"] * 0.0365) and np.allclose(cols["fn"], cols["fn_bar"] * mat.force_scale)
    assert prov["dataset_version"] == version and prov["code_version"]
    assert set(prov["inputs"]) == {str(p) for p in tiny_shards}
    s = json.loads(summ.read_text())
    assert s["rows"] == len(cols["x"]) == sum(x["rows_kept"] for x in s["shards"])
    assert all("rows_rejected" in x and "families_failed" in x for x in s["shards"])
    # the version id is a content hash: the same shards give the same id
    assert merge_shards(tiny_shards, tmp_path / "ds2.parquet") == version


def _assert_no_output(fn, out, match):
    with pytest.raises(ShardError, match=match):
        fn()
    assert not out.exists()
    assert not list(out.parent.glob(f".{out.name}*"))  # no temporary left behind


def test_truncated_shard_is_refused(tiny_shards, tmp_path):
    bad = tmp_path / "truncated.parquet"
    data = tiny_shards[1].read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    out = tmp_path / "merged.parquet"
    _assert_no_output(lambda: merge_shards([tiny_shards[0], bad], out), out, "truncated.parquet")


def test_foreign_schema_is_refused(tiny_shards, tmp_path):
    bad = tmp_path / "foreign.parquet"
    pq.write_table(pa.table({"x_bar": [1.0], "zz": [2.0]}), bad)
    out = tmp_path / "merged.parquet"
    _assert_no_output(lambda: merge_shards([tiny_shards[0], bad], out), out, "foreign.parquet.*schema")


def test_other_code_version_is_refused(tiny_shards, tmp_path):
    t = pq.read_table(tiny_shards[1])
    md = dict(t.schema.metadata)
    meta = json.loads(md[b"paperfold.provenance"])
    meta["code_version"] = "0.0.1+deadbeef"
    md[b"paperfold.provenance"] = json.dumps(meta)
    bad = tmp_path / "old.parquet"
    pq.write_table(t.replace_schema_metadata(md), bad)
    out = tmp_path / "merged.parquet"
    _assert_no_output(lambda: merge_shards([tiny_shards[0], bad], out), out, "old.parquet.*code version")


def _shard(args):
    i, path = args
    write_shard(path, i, DEFAULT_SAMPLING, DEFAULT_SIMULATION, progress=False)
    return path


@pytest.fixture(scope="module")
def default_dataset(tmp_path_factory):
    """The default config's whole dataset (the main job's), built with two processes."""
    d = tmp_path_factory.mktemp("default")
    jobs = [(i, d / f"shard_{i:03d}.parquet") for i in range(DEFAULT_SAMPLING["n_shards"])]
    with ProcessPoolExecutor(2) as ex:
        paths = list(ex.map(_shard, jobs))
    out = d / "nfm_dataset.parquet"
    merge_shards(paths, out, d / "summary.json")
    return read_dataset(out)[0], json.loads((d / "summary.json").read_text())


def test_every_row_of_the_default_dataset_is_valid(default_dataset):
    c, summary = default_dataset
    n = len(c["x_bar"])
    assert n > 10000
    for k in SHARD_SCHEMA.names:
        assert np.all(np.isfinite(c[k])), k
    assert np.all(c["fn_bar"] >= 0)
    assert np.all(c["min_node_z_bar"] >= -1e-9 * c["ls_bar"])  # no node below the table
    assert np.all(c["theta_min"] >= -np.pi / 2 - 1e-9) and np.all(c["theta_max"] <= np.pi + 1e-9)  # primary
    assert np.all(c["z_bar"] > 0) and np.all(c["ls_bar"] <= 6.84 + 1e-12)
    assert np.allclose(c["lambda"], c["ft_bar"] / c["fn_bar"])
    assert np.array_equal(c["ft_bar"], np.abs(c["fx_bar"]))
    chord = np.hypot(c["x_bar"] - c["ls_bar"], c["z_bar"])
    assert np.all(chord <= c["ls_bar"])  # an inextensible strip cannot span more than its length
    assert np.all((c["alpha"] >= -1e-9) & (c["alpha"] <= 1.5 * np.pi + 1e-9))
    assert all(not s["families_failed"] for s in summary["shards"])


def test_default_dataset_covers_the_workspace_without_holes(default_dataset):
    c, _ = default_dataset
    pts = np.column_stack([c["x_bar"], c["z_bar"]])
    from scipy.spatial import Delaunay, cKDTree

    # probe points inside the sampled region (away from its outline): each has a sample within 0.15
    hull = Delaunay(pts)
    rng = np.random.default_rng(0)
    probes = rng.uniform([0.3, 0.3], [10.0, 5.0], size=(4000, 2))
    inside = hull.find_simplex(probes) >= 0
    tree = cKDTree(pts)
    d_edge, _ = cKDTree(pts[np.unique(hull.convex_hull)]).query(probes[inside])
    far = d_edge > 0.5
    dist, _ = tree.query(probes[inside][far])
    assert np.max(dist) < 0.15
    # and the extent of the paper's workspace (x_bar to ~10.5, z_bar to ~5.5)
    assert c["x_bar"].max() > 10.2 and c["z_bar"].max() > 5.3
