"""The compiled kernels' Numba cache is named by the sources of every kernel module
(:func:`paperfold.rod.kernel_cache_dir`): a kernel never loads machine code compiled against another version of a
kernel it calls in another module."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba

import paperfold.rod as rod
from paperfold.rod import _continuation_kernels, _kernels, contact, selfcontact


def _copy(tmp_path: Path, name: str) -> Path:
    d = tmp_path / name
    d.mkdir()
    for m in rod.KERNEL_MODULES:
        shutil.copy2(Path(rod.__file__).parent / f"{m}.py", d / f"{m}.py")
    return d


def test_the_cache_folder_follows_every_kernel_source_and_nothing_else(tmp_path, monkeypatch):
    a, b = _copy(tmp_path, "a"), _copy(tmp_path, "b")
    base = tmp_path / "cache"
    assert rod.kernel_cache_dir(a, base) == rod.kernel_cache_dir(b, base)  # the content, not the path
    assert rod.kernel_cache_dir(a, base) == rod.kernel_cache_dir(None, base)  # the installed sources' own
    for m in rod.KERNEL_MODULES:  # a callee's edit moves every caller's cache
        c = _copy(tmp_path, f"edit_{m}")
        (c / f"{m}.py").write_text((c / f"{m}.py").read_text() + "\n# edited\n")
        assert rod.kernel_cache_dir(c, base) != rod.kernel_cache_dir(a, base), m
    assert rod.kernel_cache_dir(a, base).parent == base
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert rod.kernel_cache_dir(a).parent == a / "__pycache__"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(base))
    assert rod.kernel_cache_dir(a) == rod.kernel_cache_dir(a, base)


def test_every_cached_kernel_reads_and_writes_that_folder():
    folder = Path(numba.config.CACHE_DIR)
    assert folder == rod.kernel_cache_dir()
    kernels = [_kernels.newton_loop, _kernels.rod_evaluate, contact._exact_passes,
               _continuation_kernels.grip_line_solve, selfcontact._detect]
    for k in kernels:
        assert Path(k._cache._cache_path).is_relative_to(folder), k
