"""The HDF5 run file (``run.h5``): config, time series, particle frames, summary.

Layout::

    /            attrs: lubdem_version, seed, created (ISO 8601, UTC), extra attrs
    /config      UTF-8 string dataset holding the full config text
    /series/<name>   resizable 1-D float64, one row per append_series call
    /frames/NNNNNN   group per frame (attr ``time`` [s]), one dataset per field
    /frame_times     resizable 1-D float64, time [s] of each frame
    /summary     group whose attributes hold scalar results

The file is flushed after every append, so it stays readable up to the last
flush if the run crashes.
"""

from __future__ import annotations

import os
from datetime import datetime, timezone
from typing import Any, Mapping

import h5py
import numpy as np

__all__ = ["RunFile", "read_series", "read_frame", "frame_count", "read_config_text"]

_SCALAR_TYPES = (bool, int, float, str, np.bool_, np.integer, np.floating)


def _append(group: h5py.Group, name: str, value: float) -> None:
    """Append ``value`` to the resizable float64 dataset ``group[name]`` (created if absent)."""
    if name not in group:
        group.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(1024,), dtype="f8")
    ds = group[name]
    ds.resize((ds.shape[0] + 1,))
    ds[-1] = value


class RunFile:
    """Writer for ``run.h5``; use :meth:`create` for a new file. Context manager."""

    def __init__(self, path: str | os.PathLike, mode: str = "r+") -> None:
        """Open an existing run file (``mode`` as in :class:`h5py.File`)."""
        self.path = os.fspath(path)
        self._f = h5py.File(self.path, mode)
        series = self._f.get("series")
        self._series_names = frozenset(series.keys()) if series is not None and len(series) else None

    @classmethod
    def create(
        cls,
        path: str | os.PathLike,
        *,
        config_text: str,
        version: str,
        seed: int,
        attrs: Mapping[str, Any] | None = None,
    ) -> "RunFile":
        """Create (truncate) ``path`` with root attributes and the ``/config`` text."""
        rf = cls(path, mode="w")
        f = rf._f
        f.attrs["lubdem_version"] = str(version)
        f.attrs["seed"] = int(seed)
        f.attrs["created"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        for key, val in (attrs or {}).items():
            f.attrs[key] = val
        f.create_dataset("config", data=config_text, dtype=h5py.string_dtype("utf-8"))
        rf.flush()
        return rf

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
        group = self._f.require_group("series")
        for name, value in scalars.items():
            _append(group, name, float(value))
        self.flush()

    def write_frame(self, time: float, fields: Mapping[str, np.ndarray]) -> int:
        """Write ``/frames/NNNNNN`` with attr ``time`` [s] and one dataset per field.

        Returns the frame number (0-based). Empty (n = 0) fields are allowed.
        """
        k = len(self._f["frame_times"]) if "frame_times" in self._f else 0
        frames = self._f.require_group("frames")
        if f"{k:06d}" in frames:  # left over from an interrupted write
            del frames[f"{k:06d}"]
        group = frames.create_group(f"{k:06d}")
        group.attrs["time"] = float(time)
        for name, arr in fields.items():
            group.create_dataset(name, data=np.ascontiguousarray(arr))
        _append(self._f, "frame_times", float(time))
        self.flush()
        return k

    def write_summary(self, summary: Mapping[str, Any]) -> None:
        """Store scalar values (float, int, bool, str) as attributes of ``/summary``; None
        (a quantity undefined for this run) is stored as NaN."""
        group = self._f.require_group("summary")
        for key, val in summary.items():
            if val is None:
                val = float("nan")
            if not isinstance(val, _SCALAR_TYPES):
                raise TypeError(f"summary value {key!r} is not a scalar: {type(val).__name__}")
            group.attrs[key] = val
        self.flush()

    def flush(self) -> None:
        """Flush buffers to disk."""
        self._f.flush()

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._f.id.valid:
            self._f.close()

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


def read_config_text(path: str | os.PathLike) -> str:
    """Return the config text stored in ``/config``."""
    with h5py.File(path, "r") as f:
        return f["config"].asstr()[()]
