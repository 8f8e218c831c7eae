"""Run a sweep's points on a local process pool; each point is an ordinary run directory.

Layout of the sweep directory ``DIR``:
    sweep.toml              the sweep file as given
    points/pNNNN/           one run directory per point (run.h5, summary.json, ...), plus
        config.toml         the point's full config (``lubdem run config.toml`` reruns it)
        point.json          its index, parameters, config fingerprint, status and error,
                            written atomically after the run: a point is done when this says
                            ``ok`` for the same fingerprint
    results.csv             one row per point (``results.py``), rewritten as points finish

Running the same sweep again into the same directory skips the points already done.
"""

from __future__ import annotations

import json
import os
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

import tomli_w

from lubdem.runner import write_json_atomic
from lubdem.sweep.results import write_results
from lubdem.sweep.spec import Point, Sweep

POINTS = "points"


def point_dir(out: Path, pt: Point) -> Path:
    return out / POINTS / pt.name


def finished(out: Path, pt: Point) -> dict | None:
    """The point's summary if it finished with this config before, else None."""
    d = point_dir(out, pt)
    try:
        info = json.loads((d / "point.json").read_text())
        if info.get("status") == "ok" and info.get("fingerprint") == pt.fingerprint:
            return json.loads((d / "summary.json").read_text())
    except (OSError, json.JSONDecodeError):
        pass
    return None


def run_point(directory: str, index: int, params: dict, config: dict, fingerprint: str) -> dict:
    """Run one point into ``directory`` (in a worker process); never raises: a failure is
    returned, and recorded in point.json, with its message."""
    from lubdem.config import parse_config
    from lubdem.runner import run_config

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    text = tomli_w.dumps(config)
    (d / "config.toml").write_text(text)
    info = {"point": index, "params": params, "fingerprint": fingerprint}
    try:
        summary = run_config(parse_config(config), d, config_text=text)
    except Exception as exc:  # a failing point is recorded while the others go on
        info.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                    traceback=traceback.format_exc())
        write_json_atomic(d / "point.json", info)
        return {**info, "summary": {}}
    info.update(status="ok", error="")
    write_json_atomic(d / "point.json", info)
    return {**info, "summary": summary}


def run_sweep_local(sweep: Sweep, points: list[Point], out: str | Path, *,
                    workers: int | None = None, progress: bool = True) -> list[dict]:
    """Run every point not already done; returns one row per point (see ``results.py``)."""
    out = Path(out)
    (out / POINTS).mkdir(parents=True, exist_ok=True)
    if sweep.source:
        (out / "sweep.toml").write_text(sweep.source)
    rows: dict[int, dict] = {}
    todo = []
    for pt in points:
        base = {"point": pt.index, "run_dir": f"{POINTS}/{pt.name}", "params": pt.params}
        done = finished(out, pt)
        if done is not None:
            rows[pt.index] = {**base, "status": "ok", "error": "", "summary": done}
        else:
            rows[pt.index] = {**base, "status": "pending", "error": "", "summary": {}}
            todo.append(pt)

    def save():
        write_results(out / "results.csv", sweep.columns, [rows[k] for k in sorted(rows)])

    save()
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(points), initial=len(points) - len(todo), unit="point")
    failed = 0
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_point, str(point_dir(out, pt)), pt.index, pt.params,
                               pt.config, pt.fingerprint): pt for pt in todo}
        try:
            for fut in as_completed(futures):
                res = fut.result()
                row = rows[res["point"]]
                row.update(status=res["status"], error=res["error"], summary=res["summary"])
                failed += res["status"] != "ok"
                save()
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(failed=failed, refresh=False)
        except KeyboardInterrupt:
            pool.shutdown(cancel_futures=True)
            raise
        finally:
            if bar is not None:
                bar.close()
    return [rows[k] for k in sorted(rows)]
