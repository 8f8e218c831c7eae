"""One run per directory: ``DIR/lock.json``, held with an exclusive ``flock`` while a run writes.

The file names its holder (host, process id, start time); the lock itself is the kernel's
``flock`` on it, which the kernel drops when the holder's process ends, however it ends. A lock
file left by a killed run is therefore free: the next run takes it over and says whose it was.
A lock held by a live run refuses the second run with :class:`DirectoryInUse`. On a network
file system the lock is as good as its ``flock`` (NFSv4 maps it to a byte-range lock).
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import socket
from datetime import datetime, timezone
from pathlib import Path

__all__ = ["LOCK", "DirectoryInUse", "RunLock", "holder", "in_use"]

LOCK = "lock.json"

log = logging.getLogger("lubdem")


class DirectoryInUse(RuntimeError):
    """Another live run holds the run directory."""


def _describe(info: dict) -> str:
    return (f"pid {info.get('pid', '?')} on {info.get('host', '?')}, started "
            f"{info.get('started', '?')}")


def in_use(directory: str | os.PathLike, info: dict) -> str:
    """The one line saying that the run ``info`` (a holder) holds ``directory``."""
    return (f"{directory} is in use by another run ({_describe(info)}); wait for it to end or "
            "choose another directory")


def _read(fd: int) -> dict:
    os.lseek(fd, 0, os.SEEK_SET)
    text = os.read(fd, 65536).decode("utf-8", "replace")
    try:
        info = json.loads(text)
    except json.JSONDecodeError:
        return {}
    return info if isinstance(info, dict) else {}


class RunLock:
    """``with RunLock(directory):`` holds ``directory/lock.json`` for the block; raises
    DirectoryInUse (one line naming the holder) if a live run holds it."""

    def __init__(self, directory: str | os.PathLike):
        self.path = Path(directory) / LOCK
        self._fd: int | None = None

    def acquire(self) -> None:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                info = _read(fd)
                os.close(fd)
                raise DirectoryInUse(in_use(self.path.parent, info)) from None
            except BaseException:
                os.close(fd)
                raise
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:  # the holder released (removed) it meanwhile
                same = False
            if same:
                break
            os.close(fd)
        previous = _read(fd)
        if previous:
            log.warning("%s: took over the lock left by a run that is gone (%s)",
                        self.path.parent, _describe(previous))
        info = {"host": socket.gethostname(), "pid": os.getpid(),
                "started": datetime.now(timezone.utc).isoformat(timespec="seconds")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        self._fd = fd

    def release(self) -> None:
        """Remove the lock file and drop the lock (in this order: a run waiting to take the
        file over then finds it gone and starts a fresh one)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "RunLock":
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def holder(directory: str | os.PathLike) -> dict | None:
    """Who holds ``directory``'s lock right now (host, pid, started), or None if nobody."""
    path = Path(directory) / LOCK
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _read(fd) or {}
    finally:
        os.close(fd)
    return None
