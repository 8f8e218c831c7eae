"""The HDF5 run file (``run.h5``): config, time series, particle frames, summary.

Layout::

    /            attrs: lubdem_version, seed, created (ISO 8601, UTC), extra attrs
    /config      UTF-8 string dataset holding the full config text
    /series/<name>   resizable 1-D float64, one row per append_series call
    /frames/NNNNNN   group per frame (attr ``time`` [s]), one dataset per field
    /frame_times     resizable 1-D float64, time [s] of each frame
    /fluid           with a fluid grid: attrs lo, hi, shape, depth; /fluid/frames/NNNNNN
                     cell fields (velocity, pressure, porosity, drag_force) of frame NNNNNN
    /summary     group whose attributes hold scalar results

The file is open only while it is written (``RunFile``), so it stays readable up to its last
write if the run crashes or is killed (``tests/test_faults.py`` kills runs inside its writes).
Each write first reserves its room on disk (``files.reserve``): a full disk fails the write
with a WriteError before HDF5 touches the file.
"""

from __future__ import annotations

import contextlib
import os
import time
from datetime import datetime, timezone
from typing import Any, Mapping

import h5py
import numpy as np

from lubdem.io.files import RESERVE_OVERHEAD, reserve, write_h5_atomic, writing

__all__ = ["RunFile", "read_series", "read_walls", "read_frame", "read_fluid_frame", "frame_count",
           "read_config_text"]

_SCALAR_TYPES = (bool, int, float, str, np.bool_, np.integer, np.floating)

#: Rows per chunk of the resizable 1-D datasets (series columns, frame times).
CHUNK_ROWS = 1024


def _extend(group: h5py.Group, name: str, values: list[float]) -> None:
    """Append ``values`` to the resizable float64 dataset ``group[name]`` (created if absent)."""
    if name not in group:
        group.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(CHUNK_ROWS,),
                             dtype="f8")
    ds = group[name]
    n = ds.shape[0]
    ds.resize((n + len(values),))
    ds[n:] = values


def _frame_group(frames: h5py.Group, k: int, time: float, fields) -> None:
    if f"{k:06d}" in frames:  # left over from an interrupted write
        del frames[f"{k:06d}"]
    group = frames.create_group(f"{k:06d}")
    group.attrs["time"] = float(time)
    for name, arr in fields.items():
        group.create_dataset(name, data=np.ascontiguousarray(arr))


class RunFile:
    """Writer for ``run.h5``; use :meth:`create` for a new file. Context manager.

    The file is open only while it is being written: every write opens it, writes and closes
    it, so after a crash it is complete and readable up to its last write. Series rows are
    buffered and written with the next frame or summary, after ``FLUSH_SECONDS`` of wall
    time, on :meth:`flush` and on :meth:`close`.
    """

    #: Longest wall time [s] a series row waits in memory before it is written.
    FLUSH_SECONDS = 5.0

    def __init__(self, path: str | os.PathLike) -> None:
        """Open an existing run file for appending."""
        self.path = os.fspath(path)
        with h5py.File(self.path, "r") as f:
            series = f.get("series")
            names = frozenset(series.keys()) if series is not None and len(series) else None
            self._rows_written = len(next(iter(series.values()))) if names else 0
            self._frames = len(f["frame_times"]) if "frame_times" in f else 0
        self._series_names = names
        self._rows: list[dict[str, float]] = []
        self._last_flush = time.monotonic()

    @contextlib.contextmanager
    def _append(self, payload: int = 0):
        """The file open for appending ``payload`` bytes of data (plus the buffered rows),
        its room reserved first; OSErrors come out as WriteError naming the file."""
        columns = len(self._rows[0]) if self._rows else 0
        need = payload + RESERVE_OVERHEAD + 8 * (len(self._rows) + CHUNK_ROWS) * (columns + 1)
        with writing(self.path):
            reserve(self.path, need)
            with h5py.File(self.path, "a") as f:
                yield f

    @classmethod
    def create(
        cls,
        path: str | os.PathLike,
        *,
        config_text: str,
        version: str,
        seed: int,
        attrs: Mapping[str, Any] | None = None,
        walls: Mapping[str, np.ndarray] | None = None,
    ) -> "RunFile":
        """Create (truncate) ``path`` with root attributes, the ``/config`` text and the
        walls' arrays in ``/walls`` (``Walls.to_arrays``: what draws them at any time)."""
        def fill(f: h5py.File) -> None:
            f.attrs["lubdem_version"] = str(version)
            f.attrs["seed"] = int(seed)
            f.attrs["created"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
            for key, val in (attrs or {}).items():
                f.attrs[key] = val
            f.create_dataset("config", data=config_text, dtype=h5py.string_dtype("utf-8"))
            group = f.create_group("walls")
            for key, val in (walls or {}).items():
                dtype = h5py.string_dtype("utf-8") if val.dtype == object else None
                group.create_dataset(key, data=val, dtype=dtype)

        write_h5_atomic(path, fill)
        return cls(path)

    @property
    def series_rows(self) -> int:
        """Rows of ``/series`` so far, buffered ones included."""
        return self._rows_written + len(self._rows)

    @property
    def frames(self) -> int:
        return self._frames

    def truncate(self, series_rows: int, frames: int) -> None:
        """Drop series rows and frames beyond the given counts (a restart rewrites them)."""
        self.flush()
        with self._append() as f:
            for ds in f.get("series", {}).values():
                ds.resize((min(series_rows, ds.shape[0]),))
            if "frame_times" in f:
                for k in range(frames, f["frame_times"].shape[0] + 1):
                    for where in ("frames", "fluid/frames"):
                        if where in f and f"{k:06d}" in f[where]:
                            del f[where][f"{k:06d}"]
                f["frame_times"].resize((min(frames, f["frame_times"].shape[0]),))
        self._rows_written = min(series_rows, self._rows_written)
        self._frames = min(frames, self._frames)

    def append_series(self, **scalars: float) -> None:
        """Append one row (e.g. ``time=..., kinetic_energy=...``) to ``/series``.

        Every call must pass the same names as the first one, else ValueError.
        """
        names = frozenset(scalars)
        if self._series_names is None:
            if not names:
                raise ValueError("append_series needs at least one value")
            self._series_names = names
        elif names != self._series_names:
            missing = sorted(self._series_names - names)
            extra = sorted(names - self._series_names)
            raise ValueError(f"series keys mismatch: missing {missing}, extra {extra}")
        self._rows.append({k: float(v) for k, v in scalars.items()})
        if time.monotonic() - self._last_flush > self.FLUSH_SECONDS:
            self.flush()

    def _write_rows(self, f: h5py.File) -> None:
        if self._rows:
            group = f.require_group("series")
            for name in self._rows[0]:
                _extend(group, name, [r[name] for r in self._rows])
            self._rows_written += len(self._rows)
            self._rows = []
        self._last_flush = time.monotonic()

    def write_frame(self, time: float, fields: Mapping[str, np.ndarray],
                    fluid: Mapping[str, np.ndarray] | None = None,
                    fluid_grid: Mapping[str, Any] | None = None) -> int:
        """Write ``/frames/NNNNNN`` with attr ``time`` [s] and one dataset per field, and the
        fluid's cell fields, if given, as ``/fluid/frames/NNNNNN`` (``fluid_grid``: attributes
        of ``/fluid`` describing the grid, written with the first fluid frame).

        Returns the frame number (0-based). Empty (n = 0) fields are allowed.
        """
        k = self._frames
        payload = sum(np.asarray(a).nbytes for a in fields.values())
        payload += sum(np.asarray(a).nbytes for a in (fluid or {}).values())
        with self._append(payload) as f:
            self._write_rows(f)
            _frame_group(f.require_group("frames"), k, time, fields)
            if fluid is not None:
                group = f.require_group("fluid")
                for key, val in (fluid_grid or {}).items():
                    group.attrs[key] = val
                _frame_group(group.require_group("frames"), k, time, fluid)
            _extend(f, "frame_times", [float(time)])
        self._frames = k + 1
        return k

    def write_summary(self, summary: Mapping[str, Any]) -> None:
        """Store scalar values (float, int, bool, str) as attributes of ``/summary``; None
        (a quantity undefined for this run) is stored as NaN."""
        for key, val in summary.items():
            if val is not None and not isinstance(val, _SCALAR_TYPES):
                raise TypeError(f"summary value {key!r} is not a scalar: {type(val).__name__}")
        with self._append(64 * len(summary)) as f:
            self._write_rows(f)
            group = f.require_group("summary")
            for key, val in summary.items():
                group.attrs[key] = float("nan") if val is None else val

    def flush(self) -> None:
        """Write the buffered series rows."""
        if self._rows:
            with self._append() as f:
                self._write_rows(f)

    def close(self) -> None:
        """Write what is buffered (idempotent)."""
        self.flush()

    def __enter__(self) -> "RunFile":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_series(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Return all ``/series`` datasets as name -> 1-D float64 array (empty dict if none)."""
    with h5py.File(path, "r") as f:
        return {k: ds[()] for k, ds in f.get("series", {}).items()}


def frame_count(path: str | os.PathLike) -> int:
    """Number of frames written to ``path``."""
    with h5py.File(path, "r") as f:
        return len(f["frame_times"]) if "frame_times" in f else 0


def read_frame(path: str | os.PathLike, k: int) -> tuple[float, dict[str, np.ndarray]]:
    """Return ``(time [s], fields)`` of frame ``k`` (negative ``k`` counts from the end)."""
    with h5py.File(path, "r") as f:
        n = len(f["frame_times"]) if "frame_times" in f else 0
        if not -n <= k < n:
            raise IndexError(f"frame {k} out of range ({n} frames)")
        group = f["frames"][f"{k % n:06d}"]
        return float(group.attrs["time"]), {name: ds[()] for name, ds in group.items()}


def read_walls(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The ``/walls`` arrays (``Walls.from_arrays``); empty for a run without walls or from
    before walls were kept."""
    with h5py.File(path, "r") as f:
        group = f.get("walls")
        return {k: group[k][()] for k in group} if group is not None else {}


def read_config_text(path: str | os.PathLike) -> str:
    """Return the config text stored in ``/config``."""
    with h5py.File(path, "r") as f:
        return f["config"].asstr()[()]


def read_fluid_frame(path: str | os.PathLike, k: int) -> tuple[float, dict[str, np.ndarray],
                                                               dict[str, Any]]:
    """``(time [s], cell fields, grid attributes)`` of the fluid at frame ``k``."""
    with h5py.File(path, "r") as f:
        if "fluid" not in f:
            raise KeyError(f"{path}: this run has no fluid grid")
        frames = f["fluid/frames"]
        n = len(frames)
        if not -n <= k < n:
            raise IndexError(f"fluid frame {k} out of range ({n} frames)")
        group = frames[sorted(frames)[k % n]]
        return (float(group.attrs["time"]), {name: ds[()] for name, ds in group.items()},
                dict(f["fluid"].attrs))
