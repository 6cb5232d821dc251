"""Provenance: code version, content hashes and the record every artifact carries (docs/design.md section 6)."""

from __future__ import annotations

import ast
import contextlib
import datetime as _dt
import fcntl
import functools
import glob
import hashlib
import json
import math
import os
import re
import socket
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

import paperfold

__all__ = ["ArtifactError", "atomic_path", "atomic_write_text", "code_version", "config_digest", "file_sha256",
           "json_safe", "module_closure", "PINNED_NUMERIC_ENV", "provenance_record", "read_pair", "read_sidecar",
           "recorded_hash", "script_code_version", "settle_pair", "sidecar_path", "utc_now", "verify_artifact",
           "write_npz", "write_pair", "write_sidecar"]

_PACKAGE_DIR = Path(paperfold.__file__).resolve().parent


def _module_file(name: str) -> Path | None:
    """The source file of module ``paperfold.x.y`` (a package's ``__init__.py``), or None outside the package."""
    parts = name.split(".")
    if parts[0] != "paperfold":
        return None
    base = _PACKAGE_DIR.joinpath(*parts[1:])
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


#: not part of any stage's code version: the config model only fills in defaults and validates; the values it
#: yields reach every rule as ``params:`` (all defaults filled in), so a changed default reruns what it shapes
#: through those, and a new config section (a new stage's) reruns nothing
_NOT_STAGE_CODE = {"paperfold.config"}


@functools.cache
def _imported_modules(source: str) -> frozenset[str]:
    """``paperfold`` modules a source text imports, at module level or inside functions (lazy imports count).
    Cached by the text itself: a workflow's parse asks for every stage's closure, each module's text is parsed once."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            # ``from paperfold.planning import manifold`` imports a submodule
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return frozenset(m for m in out if _module_file(m) is not None and m not in _NOT_STAGE_CODE)


@functools.cache
def module_closure(*roots: str) -> tuple[Path, ...]:
    """Source files of the ``paperfold`` modules that ``roots`` import, transitively (parents' ``__init__`` too).

    ``roots`` are module names (``paperfold.manifold.dataset``) or paths of Python files outside the package (a workflow
    script). This is the code a stage runs: an edit outside it cannot change the stage's output.
    """
    todo: list[str] = []
    seen: set[Path] = set()
    for r in roots:
        if r.endswith(".py"):
            todo.extend(_imported_modules(Path(r).read_text()))
        else:
            todo.append(r)
    todo.append("paperfold")
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for i in range(1, len(parts) + 1):  # importing a.b.c runs a/__init__ and a/b/__init__ first
            f = _module_file(".".join(parts[:i]))
            if f is None or f in seen:
                continue
            seen.add(f)
            todo.extend(_imported_modules(f.read_text()))
    return tuple(sorted(seen))


def _hash_files(files) -> str:
    h = hashlib.sha256()
    for path in files:
        h.update(path.relative_to(_PACKAGE_DIR).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def code_version(*roots: str) -> str:
    """``<package version>+<sha256 prefix of the source files that shape an artifact>``.

    Without ``roots``: every source file of the package. With module names or a workflow script's path: only
    the modules those import (:func:`module_closure`), so that an edit of, say, a figure module does not change
    the version of the shards. Snakemake does not see edits inside ``src/paperfold``; rules take this string as
    a ``params:`` entry so that a change of a stage's code reruns that stage and what depends on it, only.
    """
    if roots:
        return f"{paperfold.__version__}+{_hash_files(module_closure(*roots))}"
    files = [p for p in sorted(_PACKAGE_DIR.rglob("*"))
             if p.is_file() and p.suffix in {".py", ".json", ".yaml", ".parquet"} and "__pycache__" not in p.parts]
    return f"{paperfold.__version__}+{_hash_files(files)}"


def script_code_version(script: str | os.PathLike) -> str:
    """:func:`code_version` of the modules a workflow script imports (the stage's code version)."""
    return code_version(str(Path(script).resolve()))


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


def config_digest(values: Any) -> str:
    """SHA-256 prefix of the canonical JSON of the config values that shaped an artifact."""
    text = json.dumps(values, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: the numeric paths the pipeline pins for every job (the Snakefile sets each one it finds unset; values a user sets
#: are kept), so that one config gives the same bytes on any x86-64 machine with AVX2 (docs/provenance.md, "Pinned
#: numeric paths"): NumPy's SIMD dispatch up to X86_V3 (AVX2, FMA3), Numba's kernels compiled for Haswell, PyTorch's
#: ATen kernels, oneDNN and MKL on their AVX2 paths, OpenBLAS's Haswell kernels
PINNED_NUMERIC_ENV = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "NUMBA_CPU_NAME": "haswell",
    "NUMBA_CPU_FEATURES": "+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+cx8,+f16c,+fma,+fsgsbase,+fxsr,+lzcnt,+mmx,"
                          "+movbe,+pclmul,+popcnt,+rdrnd,+sahf,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave,"
                          "+xsaveopt,-avx512f",
    "ATEN_CPU_CAPABILITY": "avx2",
    "ONEDNN_MAX_CPU_ISA": "AVX2",
    "MKL_CBWR": "AVX2",
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",
    "OPENBLAS_CORETYPE": "Haswell",
}


def provenance_record(config: dict[str, Any] | None = None, inputs: list[str | os.PathLike] = (),
                      code: tuple[str, ...] = (), kind: str = "artifact") -> dict:
    """What an artifact records about its origin, inside its own bytes: config values and their digest, the
    stage's code version (:func:`code_version` of the modules ``code``; the whole package without), the input
    files' hashes, and a version id derived from those three (``<kind>-<hash>``); also the numeric paths the
    process ran on (``numeric_env``: each variable of :data:`PINNED_NUMERIC_ENV` as set, ``None`` where unset).

    Nothing here depends on when or how fast it ran, so the same config and inputs give the same bytes; the
    creation time and timings go into the sidecar (:func:`write_sidecar`).
    """
    config = config or {}
    cv = code_version(*code)
    ins = {str(p): file_sha256(p) for p in inputs}
    digest = config_digest(config)
    version = hashlib.sha256(json.dumps([digest, cv, sorted(ins.values())]).encode()).hexdigest()[:16]
    return {
        "paperfold_version": paperfold.__version__,
        "code_version": cv,
        "code_modules": list(code) or ["paperfold"],
        "config": config,
        "config_digest": digest,
        "inputs": ins,
        "version": f"{kind}-{version}",
        "numeric_env": {name: os.environ.get(name) for name in PINNED_NUMERIC_ENV},
    }


#: the sidecar conventions, in the order a file's sidecar is looked for: its suffix and the key of the file's
#: content hash. An artifact's ``.prov.json`` (:func:`write_sidecar`) records ``sha256``; a trajectory's ``.json``
#: (:func:`paperfold.trajectory.write_trajectory`) records ``csv_sha256`` beside the plan's figures.
SIDECAR_CONVENTIONS = ((".prov.json", "sha256"), (".json", "csv_sha256"))


def sidecar_path(target: str | os.PathLike) -> Path:
    """``results/model/nfm.pt`` -> ``results/model/nfm.prov.json``: an artifact's provenance sidecar."""
    return Path(target).with_suffix(".prov.json")


def read_sidecar(target: str | os.PathLike, suffix: str = ".prov.json") -> dict:
    """The JSON sidecar of ``target`` (``target`` with ``suffix``: an artifact's provenance, :func:`sidecar_path`;
    a trajectory's ``.json``, :mod:`paperfold.trajectory`); ``{}`` where there is none or it is not JSON."""
    side = Path(target).with_suffix(suffix)
    try:
        return json.loads(side.read_text())
    except (OSError, ValueError):
        return {}


def write_sidecar(target: str | os.PathLike, record: dict, **volatile: Any) -> Path:
    """Write the sidecar of a finished artifact: its content hash, its provenance record, the creation time and
    whatever depends on the run (``volatile``: timings). Kept out of the artifact's bytes on purpose."""
    side = sidecar_path(target)
    body = {"file": Path(target).name, "sha256": file_sha256(target), **record, "created_utc": utc_now(), **volatile}
    atomic_write_text(side, dumps(body))
    return side


# -- a file and its sidecar written as one (docs/provenance.md, "A trajectory and its sidecar as one") ----------------
#: where a pair's write stands, beside ``target``: the folder it is written into (``.<name>.pair-XXXX.tmp``) and, once
#: the write has committed, that same folder renamed to the commit marker (``.<name>.pair-commit``)
_PAIR_TMP, _PAIR_COMMIT = ".pair-", ".pair-commit"


def _pair_marker(target: Path) -> Path:
    return target.with_name(f".{target.name}{_PAIR_COMMIT}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


#: a test's hook, called with the name of each step of :func:`write_pair` (``None``: no hook); it may end the
#: process there (a kill between two steps)
_PAIR_STEP_HOOK = None


def _pair_step(name: str) -> None:
    if _PAIR_STEP_HOOK is not None:
        _PAIR_STEP_HOOK(name)


@contextlib.contextmanager
def _folder_lock(folder: Path, exclusive: bool):
    """``flock`` on the folder itself (no lock file to leave behind): writers of a pair exclusive, readers shared.
    The kernel releases it when the process ends, killed or not."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield
    finally:
        os.close(fd)


def _roll_forward(target: Path, sidecar: Path) -> None:
    """Complete a committed write of the pair (its marker folder holds what is still to be moved into place) and
    remove the folders of writes that never committed. Called with the folder's exclusive lock held."""
    marker = _pair_marker(target)
    if marker.is_dir():
        for final in (target, sidecar):
            staged = marker / final.name
            if staged.exists():
                os.replace(staged, final)
        _fsync(target.parent)
        marker.rmdir()
    for stale in target.parent.glob(f".{glob.escape(target.name)}{_PAIR_TMP}*.tmp"):
        if stale.is_dir() and not stale.is_symlink():
            for f in stale.iterdir():
                f.unlink()
            stale.rmdir()


def settle_pair(target: str | os.PathLike, sidecar: str | os.PathLike | None = None) -> None:
    """Finish a write of ``target`` and its sidecar (default ``target`` with ``.json``) that a kill cut short after
    its commit point, and remove the temporary folder of one cut short before it (:func:`write_pair`). Nothing to do
    (and nothing written) where no write was cut short."""
    target = Path(target)
    sidecar = target.with_suffix(".json") if sidecar is None else Path(sidecar)
    folder = target.parent
    if not folder.is_dir():
        return
    if not (_pair_marker(target).exists() or any(folder.glob(f".{glob.escape(target.name)}{_PAIR_TMP}*.tmp"))):
        return
    with _folder_lock(folder, exclusive=True):
        _roll_forward(target, sidecar)


def write_pair(target: str | os.PathLike, sidecar: str | os.PathLike, write_target, sidecar_text) -> None:
    """Write ``target`` and its ``sidecar`` so that a kill at any point leaves, as every reader
    (:func:`read_pair`) sees it, either the old pair or the new one.

    A roll-forward journal: both files are written (``write_target(path)``, then ``sidecar_text(path)`` for the
    sidecar's text, given the new target's path) into a temporary folder beside ``target`` and flushed to disk;
    renaming that folder to the commit marker is the commit point; then both files are moved into place and the
    marker removed. A reader or the next writer that finds a marker completes the moves first; a temporary folder
    that never committed is removed by the next write. Writers of one folder take turns (an exclusive ``flock`` of
    the folder), readers share it, so no reader sees a write half done.
    """
    target, sidecar = Path(target), Path(sidecar)
    if target == sidecar or target.parent != sidecar.parent:
        raise ValueError(f"{target} and its sidecar {sidecar}: two names in one folder are needed")
    folder = target.parent
    folder.mkdir(parents=True, exist_ok=True)
    umask = os.umask(0)
    os.umask(umask)
    with _folder_lock(folder, exclusive=True):
        _roll_forward(target, sidecar)
        for f in (target, sidecar):  # a rename onto a folder would fail half way: refused before anything is written
            if f.is_dir():
                raise IsADirectoryError(f"{f} is a folder: {target} and its sidecar {sidecar} are not written")
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}{_PAIR_TMP}", suffix=".tmp", dir=folder))
        _pair_step("folder")
        staged = tmp / target.name
        write_target(staged)
        _pair_step("target")
        (tmp / sidecar.name).write_text(sidecar_text(staged))
        _pair_step("sidecar")
        for f in (staged, tmp / sidecar.name):
            os.chmod(f, 0o666 & ~umask)  # the permissions a plain open() would give
            _fsync(f)
        _fsync(tmp)
        _pair_step("flushed")
        os.rename(tmp, _pair_marker(target))  # the commit point
        _fsync(folder)
        _pair_step("committed")
        marker = _pair_marker(target)
        os.replace(marker / target.name, target)
        _pair_step("target moved")
        os.replace(marker / sidecar.name, sidecar)
        _pair_step("sidecar moved")
        _fsync(folder)
        marker.rmdir()
        _pair_step("done")


def read_pair(target: str | os.PathLike, sidecar: str | os.PathLike) -> tuple[bytes, bytes | None]:
    """The bytes of ``target`` and of its ``sidecar`` (``None`` where there is none), read as one: a write cut short
    after its commit point is completed first (:func:`settle_pair`), and no write runs while they are read.
    Raises :class:`FileNotFoundError` where ``target`` does not exist."""
    target, sidecar = Path(target), Path(sidecar)
    settle_pair(target, sidecar)
    folder = target.parent
    with _folder_lock(folder, exclusive=False) if folder.is_dir() else contextlib.nullcontext():
        data = target.read_bytes()
        try:
            side = sidecar.read_bytes()
        except FileNotFoundError:
            side = None
    return data, side


def recorded_hash(path: str | os.PathLike) -> tuple[Path, str | None] | None:
    """The sidecar of ``path`` (:data:`SIDECAR_CONVENTIONS`) and the content hash it records (``None`` where it
    records none or cannot be read), or ``None`` where there is no sidecar: no ``.prov.json``, and no ``.json``
    that records a ``csv_sha256`` (a ``.json`` without one is a sidecar of figures, not of the file's bytes)."""
    for suffix, key in SIDECAR_CONVENTIONS:
        side = Path(path).with_suffix(suffix)
        if not (side.exists() or side.is_symlink()):
            continue
        body = read_sidecar(path, suffix)
        recorded = body.get(key) if isinstance(body, dict) else None
        if suffix == ".json" and recorded is None:
            continue
        return side, recorded if isinstance(recorded, str) and recorded else None
    return None


class ArtifactError(RuntimeError):
    """An artifact's bytes are not the ones its sidecar recorded when it was written (or its sidecar is damaged)."""


def verify_artifact(path: str | os.PathLike) -> str | None:
    """Check a file against the SHA-256 its sidecar (:func:`recorded_hash`: an artifact's ``.prov.json``, a
    trajectory's ``.json``) recorded when it was written.

    Returns the file's hash when there was a record to check it against, ``None`` when there was none: no
    sidecar beside it (a file made outside the pipeline) or no file (the caller says it is missing). Raises
    :class:`ArtifactError`, naming the file, the recorded and the actual hash, when they differ, and when a
    sidecar is there but records no hash. Costs one read of the file. ``path`` is taken as given, not resolved:
    ``results/model/nfm.pt`` is checked against ``results/model/nfm.prov.json``, both links into the store.
    """
    path = Path(path)
    settle_pair(path)  # a trajectory's write a kill cut short after its commit point
    found = recorded_hash(path) if path.is_file() else None
    if found is None:
        return None
    side, recorded = found
    where, fix = str(path), f"rebuild it (snakemake -j2 {path})"
    if path.is_symlink():  # a version in the output store: say which, and how to drop it
        real = Path(os.path.realpath(path))
        key = real.name.split("_")[0].split(".")[0]
        where, fix = f"{path} (-> {real})", f"delete that version (rm -f {real.parent}/{key}*) and rebuild it " \
                                             f"(snakemake -j2 {path})"
    if recorded is None:
        raise ArtifactError(f"{where}: its sidecar {side} is unreadable or records no content hash, so the file "
                            f"cannot be checked; {fix}")
    actual = file_sha256(path)
    if actual != recorded:
        raise ArtifactError(f"{where}: content hash {actual[:16]} is not the {recorded[:16]} its sidecar {side} "
                            "recorded when it was written: it was changed after it was stored and is not used; "
                            f"{fix}")
    return actual


def write_npz(fh, arrays: dict) -> None:
    """``numpy.savez`` with fixed member timestamps, so the same arrays give the same bytes."""
    with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(arr), allow_pickle=False)


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:40] or "host"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's
        return True
    return True


def _sweep_temporaries(target: Path) -> None:
    """Remove the temporaries of ``target`` that a killed writer on this machine left: ``.NAME.HOST-PID.*SUFFIX``
    whose process is gone (a live writer's, or another machine's, stay)."""
    stem = f".{target.name}.{_host()}-"
    for f in target.parent.glob(f"{glob.escape(stem)}*{glob.escape(target.suffix)}"):
        pid = f.name[len(stem):].split(".", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            f.unlink(missing_ok=True)


class atomic_path:
    """Context manager yielding a temporary path beside ``target``; renamed onto it only on success.

    Nothing half-written is left behind when the body raises. The temporary is ``.NAME.HOST-PID.XXXX.SUFFIX``:
    a writer that was killed leaves it, and the next write of the same target removes it once that process is
    gone.
    """

    def __init__(self, target: str | os.PathLike):
        self.target = Path(target)

    def __enter__(self) -> Path:
        self.target.parent.mkdir(parents=True, exist_ok=True)
        _sweep_temporaries(self.target)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.target.name}.{_host()}-{os.getpid()}.", suffix=self.target.suffix,
                                   dir=self.target.parent)
        os.close(fd)
        self.tmp = Path(tmp)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            # mkstemp makes the file private (0600); give the artifact the permissions a plain open() would
            umask = os.umask(0)
            os.umask(umask)
            try:
                os.chmod(self.tmp, 0o666 & ~umask)
                os.replace(self.tmp, self.target)
            except BaseException:  # the target is a folder, say: the temporary goes, the error stays
                self.tmp.unlink(missing_ok=True)
                raise
        else:
            self.tmp.unlink(missing_ok=True)


def atomic_write_text(target: str | os.PathLike, text: str) -> None:
    with atomic_path(target) as tmp:
        tmp.write_text(text)


def _json_default(o: Any):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def json_safe(obj: Any) -> Any:
    """``obj`` as strict JSON's types: numpy scalars and arrays as plain numbers and lists, a NaN or an infinity
    as ``None`` (JSON's ``null``; strict JSON has no such numbers), tuples as lists, other objects as text."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, (np.generic, np.ndarray)):
        return json_safe(_json_default(obj))
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if obj is None or isinstance(obj, (str, int, bool)):
        return obj
    return _json_default(obj)


def dumps(obj: Any) -> str:
    """Strict JSON text of ``obj`` (:func:`json_safe`: numpy scalars and arrays as plain numbers and lists, a NaN
    or an infinity as ``null``)."""
    return json.dumps(json_safe(obj), indent=2, sort_keys=True, allow_nan=False)
