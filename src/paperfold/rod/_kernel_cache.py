"""The compiled kernels' Numba cache, kept consistent across updates of the sources.

Numba keys a cached kernel by its own file's time stamp only, not by the kernels it calls in other modules: after
an update that changes a callee, the unchanged caller would load machine code built against the old one and
silently compute something else. So the first import of :mod:`paperfold.rod._kernels` (which every kernel module
imports before any kernel runs) compares a hash of every kernel module's source (:data:`KERNEL_MODULES`) with the
one the cache folder was written for, and where they differ removes the kernel modules' cache entries, under a
lock (several jobs start at once): the kernels then compile anew, once, and a cache is only ever read by the code
that wrote it. Entries of other modules, and the folders of other source paths under ``$NUMBA_CACHE_DIR``, are left
alone.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
from pathlib import Path

__all__ = ["KERNEL_MODULES", "STAMP", "kernel_digest", "purge_stale"]

#: the modules of the compiled kernels (``cache=True``); their kernels call each other across modules
KERNEL_MODULES = ("_kernels", "_contact_kernels", "_continuation_kernels", "contact", "selfcontact")
#: the file in a cache folder that holds the digest its kernel entries were compiled from
STAMP = "paperfold-kernels.sha256"


def kernel_digest(src: str | Path | None = None) -> str:
    """SHA-256 of the sources of every kernel module in ``src`` (this package's folder by default)."""
    src = Path(src) if src is not None else Path(__file__).parent
    h = hashlib.sha256()
    for name in KERNEL_MODULES:
        h.update(name.encode() + b"\0" + (src / f"{name}.py").read_bytes() + b"\0")
    return h.hexdigest()


def purge_stale(folder: str | Path, digest: str) -> int:
    """Remove the kernel modules' cache entries (``<module>.*.nbi``/``.nbc``) from ``folder`` unless its stamp says
    they were compiled from ``digest``, then stamp it; the number of files removed. A folder that does not exist or
    cannot be written is left as it is (Numba then uses another one or none)."""
    folder = Path(folder)
    stamp = folder / STAMP
    try:
        if stamp.read_text() == digest:
            return 0
    except OSError:
        pass
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / (STAMP + ".lock"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                if stamp.read_text() == digest:  # another process did it meanwhile
                    return 0
            except OSError:
                pass
            removed = 0
            for name in KERNEL_MODULES:
                for f in list(folder.glob(f"{name}.*.nbi")) + list(folder.glob(f"{name}.*.nbc")):
                    f.unlink(missing_ok=True)
                    removed += 1
            tmp = folder / f"{STAMP}.{os.getpid()}.tmp"
            tmp.write_text(digest)
            os.replace(tmp, stamp)
            return removed
    except OSError:
        return 0


def cache_folders(py_func) -> list[Path]:
    """The folders Numba reads a kernel of this package from: beside the sources (``__pycache__``) and, with
    ``$NUMBA_CACHE_DIR``, this source folder's subfolder there."""
    import numba
    from numba.core.caching import UserProvidedCacheLocator

    src = Path(py_func.__code__.co_filename)
    out = [src.parent / "__pycache__"]
    if numba.config.CACHE_DIR:
        out.append(Path(UserProvidedCacheLocator(py_func, str(src)).get_cache_path()))
    return out


def check(py_func) -> None:
    """:func:`purge_stale` on every folder of :func:`cache_folders` with this source's digest."""
    digest = kernel_digest(Path(py_func.__code__.co_filename).parent)
    for folder in cache_folders(py_func):
        purge_stale(folder, digest)
