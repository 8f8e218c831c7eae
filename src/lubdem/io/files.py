"""Writing run files so that a failed write names its file and leaves the good file in place.

Three rules, used by every writer of a run directory:

- ``writing(path)`` turns any OSError raised while ``path`` is written (no space, quota,
  permission, a vanished directory) into a :class:`WriteError` naming that file and the reason.
- Whole files (checkpoints, summaries, indexes, CSV) are written with :func:`replace_atomic`:
  beside their final name, flushed to disk, then renamed over it; a failure removes the partial
  file and leaves the previous version untouched.
- Files appended in place by HDF5 (``run.h5``) first get the room for the append reserved
  with :func:`reserve`. HDF5 must never meet a full disk itself: on ENOSPC it fails inside
  its own clean-up (h5py 3.16 with HDF5 2.0 crashes the process with a segmentation fault).
  A reservation that fails is an ordinary OSError before the file is touched; HDF5 trims the
  unused reserved tail when it closes the file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator

if TYPE_CHECKING:
    import h5py

__all__ = ["WriteError", "writing", "replace_atomic", "reserve", "reason", "write_h5_atomic"]


class WriteError(OSError):
    """A file of the run could not be written: ``path`` and a one-line ``reason``."""

    def __init__(self, path: str | os.PathLike, why: str, code: int | None = None):
        super().__init__(code, why)
        self.path = Path(path)
        self.reason = why

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


_H5_ERRNO = re.compile(r"errno = (\d+)")


def reason(exc: BaseException) -> str:
    """One line saying why ``exc`` failed: the system's words for its errno where it has one
    (h5py buries it in the HDF5 message), else the message's first line."""
    code = getattr(exc, "errno", None)
    if not code:
        found = _H5_ERRNO.search(str(exc))
        code = int(found.group(1)) if found else None
    if code:
        return os.strerror(code)
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


@contextlib.contextmanager
def writing(path: str | os.PathLike) -> Iterator[None]:
    """Raise any OSError of the block as a WriteError naming ``path``."""
    try:
        yield
    except WriteError:
        raise
    except OSError as exc:
        raise WriteError(path, reason(exc), exc.errno) from exc


def replace_atomic(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Write a whole file: ``write(tmp)`` fills a temporary file beside ``path``, which is then
    synced and renamed over ``path``. On any failure the temporary file is removed and the
    old ``path`` stays as it was; OSErrors come out as WriteError naming ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with writing(path):
            write(tmp)
            with open(tmp, "rb+") as fh:  # the data must be on disk before the rename
                os.fsync(fh.fileno())
            os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise
    return path


#: Room reserved before an HDF5 append beyond its payload: new object headers, B-tree and
#: heap nodes, and a fresh chunk for every series column [bytes].
RESERVE_OVERHEAD = 256 * 1024


def reserve(path: str | os.PathLike, nbytes: int) -> None:
    """Allocate ``nbytes`` on disk past the end of ``path`` (an existing file), so that the
    write that follows cannot run out of space. Raises WriteError (nothing is changed) if the
    file system cannot give them; file systems (and systems: macOS) without allocation
    support are left to the write itself."""
    if not hasattr(os, "posix_fallocate"):
        return
    with writing(path):
        fd = os.open(path, os.O_RDWR)
        try:
            size = os.fstat(fd).st_size
            try:
                os.posix_fallocate(fd, size, max(int(nbytes), 1))
            except OSError as exc:
                if exc.errno in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                    return
                os.ftruncate(fd, size)  # give back what a partial allocation took
                raise
        finally:
            os.close(fd)


def write_h5_atomic(path: str | os.PathLike, fill: Callable[["h5py.File"], None]) -> Path:
    """Write a whole HDF5 file with :func:`replace_atomic`: ``fill(f)`` builds it in memory and
    the finished image is written with ordinary file I/O, so a full disk is a WriteError here
    and never a failure inside HDF5."""
    import io

    import h5py

    image = io.BytesIO()
    with h5py.File(image, "w") as f:
        fill(f)
    return replace_atomic(path, lambda tmp: tmp.write_bytes(image.getbuffer()))
