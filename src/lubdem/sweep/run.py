"""Run a sweep's points on Dask distributed and gather them into ``results.csv``.

Layout of the sweep directory ``DIR`` (see ``point.py`` for one point's directory):
    sweep.toml              the sweep file as given
    points/pNNNN/           one run directory per point
    results.csv             one row per point (``results.py``), rewritten as points finish

Each point not already done is one Dask task running ``run_point``. The scheduler reruns the
task of a worker that dies (up to ``distributed.scheduler.allowed-failures`` times, then the
point is recorded as failed with ``KilledWorker``); ``run_point`` never raises, so any error
that reaches this process came from the cluster, not from the run. Workers write into ``DIR``
directly: with workers on other machines it must be on a shared file system.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from lubdem.io.files import writing
from lubdem.sweep.cluster import check_target, connect
from lubdem.sweep.point import (POINTS, committed, finished, point_dir, record_failure,
                                run_point)
from lubdem.sweep.progress import Progress
from lubdem.sweep.results import write_results
from lubdem.sweep.spec import Point, Sweep


#: Offset between the progress labels of the points of successive sweeps in one run.
POINT_STRIDE = 1_000_000


def _attempt(topic: str, directory: str, index: int, params: dict, config: dict,
             fingerprint: str, label_offset: int = 0) -> dict:
    """The task: run the point, telling the client when it starts and stops (for the
    progress bar's running count)."""
    from distributed import get_worker

    done = committed(directory, fingerprint)
    if done is not None:  # an earlier attempt committed it, then its worker died
        return done
    worker = get_worker()
    label = label_offset + index
    worker.log_event(topic, {"point": label, "running": True})
    try:
        return run_point(directory, index, params, config, fingerprint)
    finally:
        worker.log_event(topic, {"point": label, "running": False})


def _watch(client, topic: str, keys: dict[str, int], bar: Progress) -> None:
    """Feed ``bar`` with this sweep's attempts: their own events, and the scheduler's notice
    of a worker removed (killed, lost) with attempts still on it."""

    def on_attempt(event):
        msg = event[1]
        (bar.started if msg["running"] else bar.stopped)(msg["point"])

    def on_cluster(event):
        msg = event[1]
        if isinstance(msg, dict) and msg.get("action") == "remove-worker":
            for key in msg.get("processing-tasks", ()):
                if key in keys:
                    bar.stopped(keys[key])

    client.subscribe_topic(topic, on_attempt)
    client.subscribe_topic("all", on_cluster)


def run_sweep(sweep: Sweep, points: list[Point], out: str | Path, *, scheduler=None,
              workers: int | None = None, progress: bool = True) -> list[dict]:
    """Run every point not already done, on ``scheduler`` (an address or a cluster object)
    or on a LocalCluster of ``workers`` processes (default: one per core, at most one per
    point to run); returns one row per point (see ``results.py``). Raises
    ``cluster.ClusterError`` if the cluster cannot be set up or reached, and
    ``io.files.WriteError`` if ``results.csv`` cannot be written (the points' own records,
    ``point.json``, are kept: a rerun gathers them)."""
    return run_sweeps([(sweep, points, out)], scheduler=scheduler, workers=workers,
                      progress=progress)[0]


def run_sweeps(jobs: list[tuple[Sweep, list[Point], str | Path]], *, scheduler=None,
               workers: int | None = None, progress: bool = True) -> list[list[dict]]:
    """``run_sweep`` for several sweeps at once, their points sharing one cluster (submitted
    in the order given: put the longest points first); one list of rows per sweep."""
    check_target(scheduler, workers)
    tables: list[dict[int, dict]] = []
    todo: list[tuple[int, Point]] = []
    savers = []
    for j, (sweep, points, out) in enumerate(jobs):
        out = Path(out)
        (out / POINTS).mkdir(parents=True, exist_ok=True)
        if sweep.source:
            (out / "sweep.toml").write_text(sweep.source)
        rows: dict[int, dict] = {}
        for pt in points:
            row = {"point": pt.index, "run_dir": f"{POINTS}/{pt.name}", "params": pt.params}
            done = finished(out, pt)
            if done is not None:
                rows[pt.index] = {**row, "status": "ok", "error": "", "summary": done}
            else:
                rows[pt.index] = {**row, "status": "pending", "error": "", "summary": {}}
                todo.append((j, pt))
        tables.append(rows)

        def save(rows=rows, out=out, columns=sweep.columns):
            write_results(out / "results.csv", columns, [rows[k] for k in sorted(rows)])

        with writing(out / "results.csv"):
            save()
        savers.append(save)

    def result():
        return [[rows[k] for k in sorted(rows)] for rows in tables]

    if not todo:
        return result()
    if scheduler is None and workers is None:
        workers = min(os.cpu_count() or 1, len(todo))
    from distributed import as_completed

    total = sum(len(points) for _, points, _ in jobs)
    with connect(scheduler, workers) as client:
        bar = Progress(total, total - len(todo), enabled=progress)
        topic = f"lubdem-sweep-{uuid.uuid4().hex}"  # this run's events only
        tag = {f"{topic}-{j}-{pt.name}": j * POINT_STRIDE + pt.index for j, pt in todo}
        _watch(client, topic, tag, bar)
        futures = {}
        unsaved: dict[int, OSError] = {}  # sweeps whose results.csv last failed to write
        for j, pt in todo:
            directory = point_dir(Path(jobs[j][2]), pt)
            futures[client.submit(_attempt, topic, str(directory), pt.index, pt.params,
                                  pt.config, pt.fingerprint, j * POINT_STRIDE,
                                  key=f"{topic}-{j}-{pt.name}")] = (j, pt)
        try:
            for fut in as_completed(futures):
                j, pt = futures.pop(fut)
                directory = point_dir(Path(jobs[j][2]), pt)
                try:
                    res = fut.result()
                except Exception as exc:  # the cluster's error: a worker kept dying, ...
                    res = committed(directory, pt.fingerprint) or record_failure(
                        directory, pt.index, pt.params, pt.fingerprint, _one_line(exc))
                # Released, or the scheduler would run the point again if the worker holding
                # its (already committed) result died.
                fut.release()
                tables[j][pt.index].update(status=res["status"], error=res["error"],
                                           summary=res["summary"])
                try:
                    savers[j]()
                except OSError as exc:  # (a full disk): written again with the next point
                    unsaved[j] = exc
                else:
                    unsaved.pop(j, None)
                bar.finished(res["status"] == "ok")
        except BaseException:  # Ctrl-C: stop the remaining points before leaving
            client.cancel(list(futures))
            raise
        finally:
            client.unsubscribe_topic(topic)
            client.unsubscribe_topic("all")
            bar.close()
    for j in unsaved:  # one last try, now that the points' runs have stopped writing
        with writing(Path(jobs[j][2]) / "results.csv"):
            savers[j]()
    return result()


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
