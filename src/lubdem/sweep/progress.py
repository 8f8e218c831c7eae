"""The sweep's progress bar: points done, with how many are running and how many failed.

Fed from two threads: the Dask client's event loop reports attempts starting and stopping on
the workers (in order, since each worker sends its events down one stream), the sweep's own
loop reports results committed; a lock keeps the counts and the bar consistent.
"""

from __future__ import annotations

import threading


class Progress:
    def __init__(self, total: int, done: int, enabled: bool = True):
        self._lock = threading.Lock()
        self._running: set[int] = set()
        self.failed = 0
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=done, unit="point")
            self._show()

    def started(self, index: int) -> None:
        """An attempt at point ``index`` began on a worker."""
        with self._lock:
            self._running.add(index)
            self._show()

    def stopped(self, index: int) -> None:
        """The attempt ended: the run returned, or its worker died."""
        with self._lock:
            self._running.discard(index)
            self._show()

    def finished(self, ok: bool) -> None:
        """A point's result was committed."""
        with self._lock:
            self.failed += not ok
            if self._bar is not None:
                self._bar.update(1)
            self._show()

    def close(self) -> None:
        with self._lock:
            if self._bar is not None:
                self._bar.close()

    def _show(self) -> None:
        if self._bar is not None:
            self._bar.set_postfix(running=len(self._running), failed=self.failed)
