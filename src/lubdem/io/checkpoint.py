"""Checkpoint files: the whole state of a run, written atomically.

Layout of a checkpoint (HDF5)::

    /state/<key>    one dataset per entry of ``RunState.to_dict()`` (particles, pair and wall
                    lists with history and rebuild reference, time, step, energies, rng state)
    attrs: meta     JSON: what else the run needs to continue bit for bit (output schedule,
                    frames and series rows written, the scenario's measurements, diagnostics)
           config   the run's config text
           lubdem_version

The file is built in memory, written beside its final name, flushed to disk and then renamed
over it (``files.write_h5_atomic``), so a crash or a full disk leaves either the previous
checkpoint or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from lubdem.io.files import write_h5_atomic

STATE = "state"


def write_checkpoint(path: str | os.PathLike, state: dict[str, np.ndarray], meta: dict, *,
                     config_text: str, version: str) -> Path:
    def fill(f: h5py.File) -> None:
        group = f.create_group(STATE)
        for key, value in state.items():
            arr = np.asarray(value)
            if arr.dtype.kind == "U":  # JSON text (the rng state)
                group.create_dataset(key, data=str(arr), dtype=h5py.string_dtype("utf-8"))
            else:
                group.create_dataset(key, data=arr)
        f.attrs["meta"] = json.dumps(meta)
        f.attrs["config"] = config_text
        f.attrs["lubdem_version"] = version

    return write_h5_atomic(path, fill)


def read_checkpoint(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict, str]:
    """``(state arrays, meta, config text)`` of a checkpoint; raises FileNotFoundError or
    ValueError (not a checkpoint)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no checkpoint here")
    try:
        with h5py.File(path, "r") as f:
            state = {}

            def take(key, node):  # keys like "particles/x" are nested groups in HDF5
                if isinstance(node, h5py.Dataset):
                    state[key] = node.asstr()[()] if node.dtype.kind == "O" else node[()]

            f[STATE].visititems(take)
            meta = json.loads(f.attrs["meta"])
            config_text = str(f.attrs["config"])
    except (OSError, KeyError) as exc:
        raise ValueError(f"{path}: not a readable lubdem checkpoint ({exc})") from None
    return state, meta, config_text
