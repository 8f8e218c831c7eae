"""One point of a sweep: its run directory, whether it is done, and running it.

    DIR/points/pNNNN/
        config.toml     the point's full config (``lubdem run config.toml`` reruns it)
        point.json      index, parameters, config fingerprint, status, error (and traceback)
        run.h5, summary.json, ...   the run's own files

``point.json`` is the commit record, always replaced atomically: ``running`` (with the host and
process id of the attempt) when an attempt starts, ``ok`` or ``failed`` once it ends, ``ok``
only after ``summary.json`` is complete. A point is done when it says ``ok`` for the same config
fingerprint. Each attempt starts from an empty directory, so the files of an attempt whose
worker died, or of an older config, never mix with the new run's. A point whose directory is
held by a live run (``io/lock.py``) fails instead. An attempt that fails because a file could
not be written (a full disk) leaves only its ``point.json``: its partial files could not be
continued anyway, and the room they free lets the sweep record the failure.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import traceback
from pathlib import Path

import tomli_w

from lubdem.io.lock import holder, in_use
from lubdem.runner import WriteFailed, write_json_atomic
from lubdem.sweep.spec import Point

POINTS = "points"


def point_dir(out: Path, pt: Point) -> Path:
    return out / POINTS / pt.name


def committed(directory: str | Path, fingerprint: str) -> dict | None:
    """The result (as ``run_point`` returns it) committed in ``directory`` for this config
    fingerprint, else None."""
    d = Path(directory)
    try:
        info = json.loads((d / "point.json").read_text())
        if info.get("status") == "ok" and info.get("fingerprint") == fingerprint:
            return {**info, "summary": json.loads((d / "summary.json").read_text())}
    except (OSError, json.JSONDecodeError):
        pass
    return None


def finished(out: Path, pt: Point) -> dict | None:
    """The point's summary if it finished with this config before, else None."""
    done = committed(point_dir(out, pt), pt.fingerprint)
    return None if done is None else done["summary"]


def _commit(d: Path, info: dict, summary: dict) -> dict:
    d.mkdir(parents=True, exist_ok=True)
    write_json_atomic(d / "point.json", info)
    return {**info, "summary": summary}


def record_failure(directory: str | Path, index: int, params: dict, fingerprint: str,
                   error: str) -> dict:
    """Record a point that failed outside ``run_point`` (its worker kept dying, say)."""
    info = {"point": index, "params": params, "fingerprint": fingerprint, "status": "failed",
            "error": error}
    return _commit(Path(directory), info, {})


def _remove_run_files(d: Path) -> None:
    for path in d.iterdir():
        if path.name in ("config.toml", "point.json"):
            continue
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)


def run_point(directory: str, index: int, params: dict, config: dict, fingerprint: str) -> dict:
    """Run one point into ``directory`` (in a worker process); never raises: a failure is
    returned, and recorded in point.json where the disk allows, with its message."""
    from lubdem.config import parse_config
    from lubdem.runner import run_config

    d = Path(directory)
    info = {"point": index, "params": params, "fingerprint": fingerprint,
            "host": socket.gethostname(), "pid": os.getpid()}
    busy = holder(d)
    if busy is not None:  # another attempt writes there: its files and record stay as they are
        return {**info, "status": "failed", "summary": {},
                "error": f"DirectoryInUse: {in_use(d, busy)}"}
    try:
        if d.exists():
            shutil.rmtree(d)  # a killed or outdated attempt's files
        d.mkdir(parents=True)
        text = tomli_w.dumps(config)
        (d / "config.toml").write_text(text)
        write_json_atomic(d / "point.json", {**info, "status": "running", "error": ""})
        summary = run_config(parse_config(config), d, config_text=text)
    except Exception as exc:  # a failing point is recorded while the others go on
        info.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                    traceback=traceback.format_exc())
        if isinstance(exc, WriteFailed):
            _remove_run_files(d)
        try:
            return _commit(d, info, {})
        except OSError:  # no room even for point.json: results.csv still gets the reason
            return {**info, "summary": {}}
    info.update(status="ok", error="")
    return _commit(d, info, summary)
