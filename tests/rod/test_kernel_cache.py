"""The compiled kernels' Numba cache holds only entries compiled from the kernel sources as they are
(:mod:`paperfold.rod._kernel_cache`): a kernel never loads machine code built against another version of a kernel
it calls in another module."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba

from paperfold.rod import _kernel_cache as kc
from paperfold.rod import _kernels

SRC = Path(_kernels.__file__).parent


def _copy(tmp_path: Path, name: str) -> Path:
    d = tmp_path / name
    d.mkdir()
    for m in kc.KERNEL_MODULES:
        shutil.copy2(SRC / f"{m}.py", d / f"{m}.py")
    return d


def test_the_digest_follows_every_kernel_source_and_nothing_else(tmp_path):
    a, b = _copy(tmp_path, "a"), _copy(tmp_path, "b")
    assert kc.kernel_digest(a) == kc.kernel_digest(b) == kc.kernel_digest()  # the content, not the path
    for m in kc.KERNEL_MODULES:  # a callee's edit changes every caller's digest
        c = _copy(tmp_path, f"edit_{m}")
        (c / f"{m}.py").write_text((c / f"{m}.py").read_text() + "\n# edited\n")
        assert kc.kernel_digest(c) != kc.kernel_digest(a), m


def test_stale_kernel_entries_are_removed_and_the_rest_kept(tmp_path):
    folder = tmp_path / "__pycache__"
    folder.mkdir()
    kernel = ["contact._exact_passes-573.py311.nbi", "contact._exact_passes-573.py311.1.nbc",
              "_kernels.newton_loop-463.py311.nbi", "_continuation_kernels.grip_line_solve-185.py311.2.nbc"]
    other = ["energy.cpython-311.pyc", "contact.cpython-311.pyc", "sheet.helper-3.py311.nbi"]
    for f in kernel + other:
        (folder / f).write_bytes(b"x")
    assert kc.purge_stale(folder, "one") == len(kernel)  # no stamp: written by unknown sources
    assert sorted(p.name for p in folder.iterdir() if "paperfold-kernels" not in p.name) == sorted(other)
    assert (folder / kc.STAMP).read_text() == "one"
    (folder / kernel[0]).write_bytes(b"y")  # compiled from "one"
    assert kc.purge_stale(folder, "one") == 0 and (folder / kernel[0]).exists()
    assert kc.purge_stale(folder, "two") == 1 and not (folder / kernel[0]).exists()  # the sources changed
    assert (folder / kc.STAMP).read_text() == "two"
    assert kc.purge_stale(tmp_path / "absent" / "__pycache__", "one") == 0


def test_the_live_cache_is_stamped_with_the_sources_and_a_cache_dir_is_checked_too(tmp_path, monkeypatch):
    folders = kc.cache_folders(_kernels._source_anchor)
    assert folders[0] == SRC / "__pycache__"
    assert (folders[0] / kc.STAMP).read_text() == kc.kernel_digest()
    assert Path(_kernels.newton_loop._cache._cache_path) in folders  # where Numba reads the kernels from
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    extra = kc.cache_folders(_kernels._source_anchor)
    assert len(extra) == 2 and extra[1].is_relative_to(tmp_path)
