"""Versioned artifacts: the output store, the versions it holds, and the lineage of a trajectory.

The store is Snakemake's between-workflow output cache (``SNAKEMAKE_OUTPUT_CACHE``, ``./store`` by default):
every job of a rule marked ``cache: True`` is kept there under its provenance hash (the rule's script, its
params -- config values and the stage's code version -- and, recursively, its inputs' provenance), and
``results/`` links to the version the current config asks for. Two configs' outputs coexist in the store; going
back to a config finds its outputs there instead of recomputing them; a second clone pointed at the same folder
gets them too. This module reads what the store and the artifacts record; it never writes into the store, and
only changes its files' permissions:

- :func:`seal_store`: every stored file read-only (Snakemake's cache files them with mode 666), so that a write
  through a link in ``results/`` cannot change a version that every clone sharing the store is served.

- :func:`lineage`: trajectory -> manifold tabulation -> network -> dataset -> shards, each with its version,
  content hash, config digest, code version and creation time, every hash checked against the file on disk.
- :func:`list_versions`: the versions in the store, grouped by kind, with the config values in which they differ.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from paperfold.provenance import file_sha256, read_sidecar, recorded_hash, settle_pair

__all__ = ["StoreError", "check_store", "default_store", "lineage", "list_versions", "format_lineage",
           "format_versions", "seal_store"]

STORE_ENVVAR = "SNAKEMAKE_OUTPUT_CACHE"


class StoreError(RuntimeError):
    """The store cannot be used as asked; the message says what to do."""


def default_store(root: str | os.PathLike = ".") -> Path:
    """The store in use: ``$SNAKEMAKE_OUTPUT_CACHE``, else ``<root>/store``."""
    return Path(os.environ.get(STORE_ENVVAR) or Path(root) / "store")


def check_store(path: str | os.PathLike) -> Path:
    """Make sure the store folder exists and can take new versions, before any job runs.

    A read-only store would let a job run to the end and then fail to file its output, leaving the
    workflow half done; refuse at the start instead, saying how to go on.
    """
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise StoreError(f"output store {p} ({STORE_ENVVAR}) cannot be created: {e.strerror}; set {STORE_ENVVAR} "
                         "to a folder you can write") from None
    # no write bit at all means read-only, for an administrator too (who could write it anyway)
    if not os.access(p, os.W_OK | os.X_OK) or not p.stat().st_mode & 0o222:
        raise StoreError(f"output store {p} ({STORE_ENVVAR}) is read-only: new versions could not be filed there "
                         f"and nothing was run. Point {STORE_ENVVAR} at a writable folder (a shared lab store needs "
                         "group write permission), or run without the store: snakemake --workflow-profile none ...")
    return p


def seal_store(path: str | os.PathLike) -> list[Path]:
    """Remove the write bits of every regular file under the store; returns the files it changed.

    Snakemake's cache files each output with mode 666, and ``results/`` links to it: one ``>>`` into
    ``results/model/nfm.pt`` would change the version every clone sharing the store is served. The folders keep
    their permissions, so new versions can still be filed (:func:`check_store` accepts a sealed store) and a
    version can still be deleted (``rm -f store/<key>*``). Files of other users, which only they may chmod, are
    left as they are. Read-only stops other users, not root: the readers of the expensive artifacts check their
    bytes against the hash in their sidecar as well (:func:`paperfold.provenance.verify_artifact`).
    """
    sealed = []
    for folder, _, files in os.walk(path):
        for name in files:
            f = Path(folder) / name
            try:
                st = f.lstat()
                if stat.S_ISREG(st.st_mode) and st.st_mode & 0o222:
                    os.chmod(f, stat.S_IMODE(st.st_mode) & ~0o222)
                    sealed.append(f)
            except OSError:  # not ours to chmod, or gone (another run moved it meanwhile)
                continue
    return sealed


# -- reading what an artifact records ---------------------------------------------------------------------------
def _object(record: Any, path: Path) -> dict:
    """``record`` where it is a JSON object; else a ``ValueError`` (the chain reports the file as unreadable)."""
    if not isinstance(record, dict):
        raise ValueError(f"{path}: its provenance record is not a JSON object")
    return record


def _parquet_record(path: Path) -> dict:
    md = pq.read_schema(path).metadata or {}
    return _object(json.loads(md.get(b"paperfold.provenance", b"{}")), path)


def _npz_record(path: Path) -> dict:
    """The record inside an ``.npz`` (a truncated or foreign archive raises ``zipfile.BadZipFile``, a missing
    record ``KeyError``: :func:`_link` reports the file as unreadable)."""
    with np.load(path, allow_pickle=False) as d:
        return _object(json.loads(str(d["_metadata"])), path)


def _checkpoint_record(path: Path) -> dict:
    import torch

    blob = torch.load(path, map_location="cpu", weights_only=True)
    return dict(blob.get("meta", {}))


def _store_key(path: Path) -> str | None:
    """The provenance hash under which the store keeps this file (when ``results/`` links into the store)."""
    if path.is_symlink():
        return Path(os.readlink(path)).name.split("_")[0].split(".")[0]
    return None


def _resolve(p: str, root: Path) -> Path:
    q = Path(p)
    return q if q.is_absolute() else root / q


def _link(kind: str, path: Path, expected_sha: str | None, read) -> tuple[dict, dict]:
    """One link of the chain: what the file records, and whether its bytes are the ones its child recorded."""
    link: dict[str, Any] = {"kind": kind, "file": str(path), "ok": True, "problems": []}
    if not path.exists():
        link.update(ok=False, exists=False)
        link["problems"].append("missing" + (" (dangling link into the store)" if path.is_symlink() else ""))
        return link, {}
    link["exists"] = True
    sha = file_sha256(path)
    link["sha256"] = sha
    if expected_sha is not None and sha != expected_sha:
        link["ok"] = False
        link["problems"].append(f"content hash {sha[:12]} is not the {expected_sha[:12]} its child was made from")
    found = recorded_hash(path)  # either sidecar convention: an artifact's .prov.json, a trajectory's .json
    if found and found[1] and found[1] != sha:
        trajectory = not found[0].name.endswith(".prov.json")
        link["ok"] = False
        link["problems"].append(("CSV changed after it was written (sidecar records " if trajectory
                                 else "changed after it was written (its sidecar records ") + f"{found[1][:12]})")
    side = read_sidecar(path)
    try:
        rec = read(path)
    except Exception as e:  # a damaged or foreign file: the chain ends here
        link.update(ok=False)
        link["problems"].append(f"unreadable ({type(e).__name__}: {e})")
        return link, {}
    link.update(version=rec.get("version"), config_digest=rec.get("config_digest"),
                code_version=rec.get("code_version"), created_utc=side.get("created_utc") or rec.get("created_utc"),
                store_key=_store_key(path))
    return link, rec


def _input_of(rec: dict, suffix: str) -> tuple[str, str] | None:
    for p, sha in (rec.get("inputs") or {}).items():
        if p.endswith(suffix):
            return p, sha
    return None


def lineage(trajectory: str | os.PathLike, root: str | os.PathLike | None = None) -> dict:
    """The chain behind a trajectory, checked on disk: ``{"ok": bool, "links": [...]}``.

    Relative paths recorded in the artifacts are resolved against ``root`` (default: the folder that holds
    the trajectory's ``results/``, else the working directory).
    """
    traj = Path(trajectory)
    settle_pair(traj)  # a write of the trajectory and its sidecar that a kill cut short: finished first
    if root is None:
        parts = traj.resolve().parts
        root = Path(*parts[:parts.index("results")]) if "results" in parts else Path.cwd()
    root = Path(root)
    links: list[dict] = []

    def read_traj(p: Path) -> dict:
        side = json.loads(p.with_suffix(".json").read_text())
        return dict(side.get("provenance") or {})

    link, rec = _link("trajectory", traj, None, read_traj)
    links.append(link)
    chain = (("manifold tabulation", ".npz", _npz_record), ("network", ".pt", _checkpoint_record),
             ("dataset", ".parquet", _parquet_record))
    for kind, suffix, read in chain:
        if not rec:
            break
        ref = _input_of(rec, suffix)
        if ref is None:
            links.append({"kind": kind, "file": None, "ok": False, "problems": ["not recorded by its child"]})
            rec = {}
            break
        link, rec = _link(kind, _resolve(ref[0], root), ref[1], read)
        links.append(link)
    if rec:
        shards = [(p, sha) for p, sha in (rec.get("inputs") or {}).items() if p.endswith(".parquet")]
        if not shards:
            links.append({"kind": "shard", "file": None, "ok": False, "problems": ["no shards recorded"]})
        for p, sha in shards:
            link, _ = _link("shard", _resolve(p, root), sha, _parquet_record)
            links.append(link)
    return {"trajectory": str(traj), "ok": all(lk["ok"] for lk in links), "links": links}


def format_lineage(res: dict) -> str:
    lines = [f"lineage of {res['trajectory']}: {'OK' if res['ok'] else 'BROKEN'}"]
    for lk in res["links"]:
        mark = "ok " if lk["ok"] else "BAD"
        lines.append(f"  [{mark}] {lk['kind']:<19} {lk.get('file')}")
        if lk.get("exists"):
            lines.append(f"        version {lk.get('version')}  sha256 {str(lk.get('sha256'))[:16]}  config "
                         f"{lk.get('config_digest')}  code {lk.get('code_version')}  created {lk.get('created_utc')}"
                         + (f"  store {lk['store_key'][:16]}" if lk.get("store_key") else ""))
        for prob in lk["problems"]:
            lines.append(f"        problem: {prob}")
    return "\n".join(lines)


# -- the store's versions ---------------------------------------------------------------------------------------
#: the store entry names (Snakemake: ``<hash>_<output name><suffix>``) that carry a provenance record
_RECORDS = {"_prov.json": None, "_sidecar.json": "provenance"}
_KINDS = {"shard": "shard", "dataset": "dataset", "model": "network", "grid": "manifold tabulation",
          "trajectory": "trajectory", "holdout": "held-out families", "curve": "calibration curve"}


def _flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(d, dict):
        out: dict[str, Any] = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}." if prefix or k else k))
        return out
    return {prefix.rstrip("."): d}


def list_versions(store: str | os.PathLike | None = None, results: str | os.PathLike = "results") -> dict:
    """The versions in the store, by kind: version id, store key, config digest, code version, creation time,
    whether ``results/`` uses it now, and the config values in which the versions of a kind differ."""
    store = Path(store) if store is not None else default_store()
    if not store.is_dir():
        raise StoreError(f"no output store at {store} (set {STORE_ENVVAR}, or run the pipeline once)")
    in_use = set()
    rp = Path(results)
    if rp.is_dir():
        for f in rp.rglob("*"):
            if f.is_symlink():
                in_use.add(Path(os.readlink(f)).name.split("_")[0])
    groups: dict[str, list[dict]] = {}
    for entry in sorted(store.iterdir()):
        key, _, rest = entry.name.partition("_")
        field = "_" + rest
        if field not in _RECORDS:
            continue
        try:
            body = json.loads(entry.read_text())
        except (OSError, ValueError):
            continue
        rec = body.get(_RECORDS[field]) if _RECORDS[field] else body
        if not isinstance(rec, dict) or "version" not in rec:
            continue
        kind = _KINDS.get(str(rec["version"]).split("-")[0], str(rec["version"]).split("-")[0])
        groups.setdefault(kind, []).append({
            "version": rec["version"], "store_key": key, "config_digest": rec.get("config_digest"),
            "code_version": rec.get("code_version"), "created_utc": body.get("created_utc") or rec.get("created_utc"),
            "in_use": key in in_use, "config": rec.get("config", {})})
    out = {}
    for kind, vs in groups.items():
        flat = [_flatten(v.pop("config")) for v in vs]
        keys = sorted(set().union(*flat)) if flat else []
        differ = [k for k in keys if len({json.dumps(f.get(k), sort_keys=True) for f in flat}) > 1]
        for v, f in zip(vs, flat):
            v["config_differences"] = {k: f.get(k) for k in differ}
        out[kind] = vs
    return {"store": str(store), "kinds": out}


def format_versions(res: dict) -> str:
    lines = [f"versions in {res['store']}"]
    for kind, vs in res["kinds"].items():
        lines.append(f"{kind}: {len(vs)}")
        for v in vs:
            diff = ", ".join(f"{k}={json.dumps(x)}" for k, x in v["config_differences"].items())
            lines.append(f"  {'*' if v['in_use'] else ' '} {v['version']}  config {v['config_digest']}  code "
                         f"{v['code_version']}  created {v['created_utc']}" + (f"  [{diff}]" if diff else ""))
    lines.append("(* = what results/ links to now)")
    return "\n".join(lines)
