"""Keep Numba's on-disk cache of compiled kernels consistent with the source.

Numba keys a cached kernel on its own file only, so editing a pair law in one module leaves a
stale compiled loop in another. Unless the user chose ``NUMBA_CACHE_DIR``, lubdem points the
cache at a directory named by a hash of its own sources, so any change compiles afresh and an
unchanged installation (the CLI, every test or Dask worker process) loads kernels from disk.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def source_hash() -> str:
    h = hashlib.sha1()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "lubdem" / "numba"
    import numba

    numba.config.CACHE_DIR = str(base / source_hash())
