"""Planar discrete elastic rod: energies (paper eqs. 4-6, :mod:`.energy`), the rod and its boundary conditions
(:mod:`.model`), static solves (:mod:`.statics`, :mod:`.continuation`), the table's contact (:mod:`.contact`,
:mod:`.selfcontact`), the heavy elastica's BVP (:mod:`.elastica`) and the whole sheet on the table (:mod:`.sheet`,
:mod:`.sheet_simulator`)."""

import hashlib
import os
from pathlib import Path

__all__ = ["KERNEL_MODULES", "kernel_cache_dir"]

#: the modules of the compiled kernels (Numba, ``cache=True``); their kernels call each other across modules
KERNEL_MODULES = ("_kernels", "_contact_kernels", "_continuation_kernels", "contact", "selfcontact")


def kernel_cache_dir(src: str | Path | None = None, base: str | Path | None = None) -> Path:
    """The folder of the compiled kernels' Numba cache: ``base`` (``$NUMBA_CACHE_DIR``, else this package's
    ``__pycache__``) / ``numba-<hash of every kernel module's source>``.

    Numba keys a cached kernel by its own file's time stamp only, so a kernel whose callee in another module
    changed (an update of the checkout) would load the machine code compiled against the old callee and
    silently compute something else. Named by the sources of all of them (``src``: the folder holding
    :data:`KERNEL_MODULES`, this package's by default), a cache is only ever read by the code that wrote it; a
    changed kernel compiles them all anew (a minute or two, once)."""
    src = Path(src) if src is not None else Path(__file__).parent
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        digest.update(name.encode() + b"\0" + (src / f"{name}.py").read_bytes() + b"\0")
    if base is None:
        base = os.environ.get("NUMBA_CACHE_DIR") or src / "__pycache__"
    return Path(base) / f"numba-{digest.hexdigest()[:16]}"


def _use_kernel_cache() -> None:
    import numba

    numba.config.CACHE_DIR = str(kernel_cache_dir())


_use_kernel_cache()
