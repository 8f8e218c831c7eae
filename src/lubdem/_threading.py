"""Prefer Numba's OpenMP threading layer over TBB.

Numba tries TBB first when it finds libtbb (the Debian ``liggghts`` package installs it, so
does ``pip install tbb``). A DEM step runs three short parallel loops, each with one range per
thread; TBB often runs both ranges of a two-thread loop on the calling thread, and a
two-thread step at N = 1e4 then ran 1.13 times as fast as one thread, against 1.84 with
OpenMP (docs/performance.md). Unless the user chose a layer (``NUMBA_THREADING_LAYER`` or
``NUMBA_THREADING_LAYER_PRIORITY``), lubdem puts OpenMP first; it takes effect if no parallel
Numba code ran before lubdem was imported.
"""

from __future__ import annotations

import os

#: Numba's layer order with OpenMP first; without OpenMP Numba falls back to the next.
PRIORITY = ["omp", "tbb", "workqueue"]


def configure() -> None:
    if os.environ.get("NUMBA_THREADING_LAYER") or os.environ.get(
            "NUMBA_THREADING_LAYER_PRIORITY"):
        return
    import numba

    numba.config.THREADING_LAYER_PRIORITY = list(PRIORITY)
