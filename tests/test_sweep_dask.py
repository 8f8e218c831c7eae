"""Sweeps on Dask distributed: a scheduler with two workers, a worker killed in the middle of
a point, resuming, and cluster errors. Tiny launched drop tests without gravity, each checked
against the closed form of its restitution (as in test_sweep.py)."""

import json
import os
import signal
import threading
import time

import dask
import pytest
from distributed import Client, LocalCluster
from test_sweep import BASE_TOML

from lubdem.cli import main
from lubdem.sweep import read_results


def _sweep_file(tmp_path, vary: str):
    path = tmp_path / "sweep.toml"
    path.write_text("[vary]\n" + vary + BASE_TOML)
    return path


def _info(out, k: int) -> dict:
    return json.loads((out / "points" / f"p{k:04d}" / "point.json").read_text())


def _assert_closed_form(table):
    """g = 0: each restitution is the closed form of its own film width (within 1 %)."""
    for e, st, width in zip(table["restitution_velocity"], table["stokes_number"],
                            table["film_log_width"], strict=True):
        assert e == pytest.approx(0.97 - 1.97 * width / st, rel=0.01)


def _sweep(path, out, *extra):
    return main(["sweep", str(path), "--out", str(out), "--quiet", *extra])


def test_sweep_on_a_scheduler_with_two_workers(tmp_path):
    speeds = [0.05, 0.1, 0.15, 0.2]
    path = _sweep_file(tmp_path, f'"scenario.launch_speed" = {speeds}\n')
    out = tmp_path / "out"
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            worker_pids = set(client.run(os.getpid).values())
        assert _sweep(path, out, "--scheduler", cluster.scheduler_address) == 0
    table = read_results(out)
    assert table["point"] == [0, 1, 2, 3]
    assert table["status"] == ["ok"] * 4
    assert table["scenario.launch_speed"] == speeds
    assert table["impact_velocity"] == pytest.approx(speeds, rel=1e-4)
    _assert_closed_form(table)
    assert table["restitution_velocity"] == sorted(table["restitution_velocity"])  # faster
    ran_in = {_info(out, k)["pid"] for k in range(4)}
    assert len(worker_pids) == 2 and ran_in == worker_pids  # both workers, not this process


def test_a_worker_killed_in_the_middle_of_a_point_loses_nothing(tmp_path):
    # Point 2 resolves its collision in 80 times the steps (same physics, a few seconds): its
    # worker is killed while it runs, after its run file has been opened.
    path = _sweep_file(tmp_path, '"run.steps_per_collision" = [50, 50, 4000, 50, 50]\n')
    out = tmp_path / "out"
    slow = out / "points" / "p0002"
    seen = {}

    def kill_when_running():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and "pid" not in seen:
            try:
                info = json.loads((slow / "point.json").read_text())
            except (OSError, ValueError):
                info = {}
            if info.get("status") == "running" and (slow / "run.h5").exists():
                time.sleep(0.3)  # well into the run
                seen["status"] = json.loads((slow / "point.json").read_text())["status"]
                seen["done"] = {p.parent.name: p.stat().st_mtime_ns
                                for p in out.glob("points/*/point.json")
                                if json.loads(p.read_text())["status"] == "ok"}
                os.kill(info["pid"], signal.SIGKILL)
                seen["pid"] = info["pid"]
            time.sleep(0.02)

    killer = threading.Thread(target=kill_when_running)
    killer.start()
    try:
        assert _sweep(path, out, "--workers", "2") == 0
    finally:
        killer.join()
    assert seen["status"] == "running"  # killed in the middle of the point
    with pytest.raises(ProcessLookupError):
        os.kill(seen["pid"], 0)
    retried = _info(out, 2)
    assert retried["status"] == "ok" and retried["pid"] != seen["pid"]  # on a new worker
    table = read_results(out)
    assert table["status"] == ["ok"] * 5
    _assert_closed_form(table)
    assert table["steps"][2] > 50 * table["steps"][0]
    # Results committed before the kill were kept, not run again.
    assert len(seen["done"]) >= 1
    for name, mtime in seen["done"].items():
        assert (out / "points" / name / "point.json").stat().st_mtime_ns == mtime


def test_a_point_whose_worker_keeps_dying_is_recorded_as_failed(tmp_path):
    # With no failures allowed, the scheduler gives up on the killed point at once.
    path = _sweep_file(tmp_path, '"run.steps_per_collision" = [4000, 50]\n')
    out = tmp_path / "out"
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), LocalCluster(
            n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        slow = out / "points" / "p0000"

        def kill_when_running():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                try:
                    info = json.loads((slow / "point.json").read_text())
                except (OSError, ValueError):
                    info = {}
                if info.get("status") == "running":
                    os.kill(info["pid"], signal.SIGKILL)
                    return
                time.sleep(0.02)

        killer = threading.Thread(target=kill_when_running)
        killer.start()
        try:
            assert _sweep(path, out, "--scheduler", cluster.scheduler_address) == 1
        finally:
            killer.join()
    table = read_results(out)
    assert table["status"] == ["failed", "ok"]
    assert table["error"][0].startswith("KilledWorker:")
    assert _info(out, 0)["status"] == "failed"
    assert table["restitution_velocity"][0] is None and table["restitution_velocity"][1] > 0.5


def test_resume_skips_done_points_and_reruns_interrupted_ones(tmp_path):
    path = _sweep_file(tmp_path, '"scenario.launch_speed" = [0.05, 0.1, 0.2]\n')
    out = tmp_path / "out"
    assert _sweep(path, out, "--workers", "2") == 0
    first = read_results(out)
    mtime = {k: (out / "points" / f"p{k:04d}" / "point.json").stat().st_mtime_ns
             for k in range(3)}
    # Point 1 as a killed attempt leaves it: marked running, a truncated run file, debris.
    p1 = out / "points" / "p0001"
    (p1 / "point.json").write_text(json.dumps({**_info(out, 1), "status": "running"}))
    (p1 / "run.h5").write_bytes(b"\0" * 64)
    (p1 / "debris").write_text("from the killed attempt")
    # ... and one more speed: a new point 3.
    path = _sweep_file(tmp_path, '"scenario.launch_speed" = [0.05, 0.1, 0.2, 0.3]\n')
    assert _sweep(path, out, "--workers", "2") == 0
    second = read_results(out)
    assert second["status"] == ["ok"] * 4
    assert second["restitution_velocity"][:3] == first["restitution_velocity"]  # same runs
    _assert_closed_form(second)
    for k in (0, 2):  # skipped
        assert (out / "points" / f"p{k:04d}" / "point.json").stat().st_mtime_ns == mtime[k]
    assert _info(out, 1)["status"] == "ok" and not (p1 / "debris").exists()
    assert (p1 / "run.h5").stat().st_size > 1000
    # A finished sweep runs nothing: not one point.json is rewritten.
    before = {p: p.stat().st_mtime_ns for p in out.glob("points/*/point.json")}
    assert _sweep(path, out) == 0
    assert {p: p.stat().st_mtime_ns for p in out.glob("points/*/point.json")} == before


@pytest.mark.parametrize("extra,expect", [
    (["--scheduler", "nowhere"], "cannot reach the Dask scheduler at nowhere"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "2"], "--workers sizes the local"),
])
def test_cluster_errors_are_one_line_and_exit_2(tmp_path, capsys, extra, expect):
    path = _sweep_file(tmp_path, '"scenario.launch_speed" = [0.05]\n')
    assert _sweep(path, tmp_path / "out", *extra) == 2
    err = capsys.readouterr().err
    assert expect in err and len(err.strip().splitlines()) == 1
