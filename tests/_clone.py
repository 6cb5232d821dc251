"""A copy of the working tree for tests that run the pipeline in a folder of their own."""

import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def clone(dest: Path, kernels_from: Path = ROOT) -> Path:
    """A copy of this working tree's tracked and new files (what a clone of this branch would hold), with the
    compiled kernels of ``kernels_from`` (this tree, or a copy whose pipeline has run: the pipeline's jobs compile
    them for its pinned CPU, docs/provenance.md#pinned-numeric-paths, which this tree's tests do not)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.split(b"\0")
    for f in filter(None, files):
        src = ROOT / f.decode()
        if src.is_file() or src.is_symlink():
            (dest / f.decode()).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f.decode(), follow_symlinks=False)
    # Numba's compiled kernels (cache=True) beside their sources: numba reuses an entry only while its source's
    # modification time and size match, which copy2 keeps, so a copy does not compile the kernels again in every
    # process it starts (tens of CPU-seconds each); a stale entry is recompiled as in any checkout
    # (and the digest of the kernel sources they were compiled from, paperfold.rod._kernel_cache)
    for cached in [*(kernels_from / "src").rglob("__pycache__/*.nb[ic]"),
                   *(kernels_from / "src").rglob("__pycache__/paperfold-kernels.sha256")]:
        target = dest / cached.relative_to(kernels_from)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(cached, target)
    return dest
