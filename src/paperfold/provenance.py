"""Provenance: code version, content hashes and the record every artifact carries (DESIGN.md section 6)."""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import paperfold

__all__ = ["atomic_path", "atomic_write_text", "code_version", "file_sha256", "provenance_record", "utc_now"]

_PACKAGE_DIR = Path(paperfold.__file__).resolve().parent


def code_version() -> str:
    """``<package version>+<sha256 prefix of the package's source files>``.

    Snakemake does not see edits inside ``src/paperfold``; rules take this string as a ``params:`` entry
    so that any change of the code reruns the artifacts it shapes.
    """
    h = hashlib.sha256()
    for path in sorted(_PACKAGE_DIR.rglob("*")):
        if path.is_file() and path.suffix in {".py", ".json", ".yaml", ".parquet"} and "__pycache__" not in path.parts:
            h.update(path.relative_to(_PACKAGE_DIR).as_posix().encode())
            h.update(b"\0")
            h.update(path.read_bytes())
    return f"{paperfold.__version__}+{h.hexdigest()[:12]}"


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def utc_now() -> str:
    """The current UTC time, to the second, as every artifact records it."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def provenance_record(config: dict[str, Any] | None = None, inputs: list[str | os.PathLike] = ()) -> dict:
    """What an artifact records about its origin: config, code version, input hashes, creation time."""
    return {
        "paperfold_version": paperfold.__version__,
        "code_version": code_version(),
        "config": config or {},
        "inputs": {str(p): file_sha256(p) for p in inputs},
        "created_utc": utc_now(),
    }


class atomic_path:
    """Context manager yielding a temporary path beside ``target``; renamed onto it only on success.

    Nothing half-written is left behind when the body raises.
    """

    def __init__(self, target: str | os.PathLike):
        self.target = Path(target)

    def __enter__(self) -> Path:
        self.target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.target.name}.", suffix=self.target.suffix, dir=self.target.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            # mkstemp makes the file private (0600); give the artifact the permissions a plain open() would
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.tmp, 0o666 & ~umask)
            os.replace(self.tmp, self.target)
        else:
            self.tmp.unlink(missing_ok=True)


def atomic_write_text(target: str | os.PathLike, text: str) -> None:
    with atomic_path(target) as tmp:
        tmp.write_text(text)


def _json_default(o: Any):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def dumps(obj: Any) -> str:
    """JSON text of ``obj`` (numpy scalars and arrays as plain numbers and lists)."""
    return json.dumps(obj, indent=2, sort_keys=True, default=_json_default)
