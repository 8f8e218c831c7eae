"""Faults of the machine while a run writes: failed writes (a full disk), two runs in one
directory, SIGKILL inside the writes, not enough memory, a full disk during a sweep.

After each fault the run directory must hold an intact checkpoint and a readable run.h5, and
``lubdem run --restart`` must end bitwise equal to the uninterrupted run."""

import errno
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomli_w

from lubdem.cli import main
from lubdem.config import parse_config
from lubdem.io import read_series
from lubdem.io.checkpoint import read_checkpoint
from lubdem.io.lock import LOCK, RunLock
from lubdem.runner import WriteFailed, run_config
from test_restart import CONFIG as RESTART_CONFIG
from test_restart import assert_same_run

def _short_run() -> str:
    """test_restart's box of grains made short and busy writing: a frame every 2 ms, a series
    row every 0.5 ms, a checkpoint every 3 ms, VTK files on; about 3,400 steps."""
    data = tomllib.loads(RESTART_CONFIG)
    data["run"].update(duration=0.02, output_interval=0.002, series_interval=0.0005,
                       checkpoint_interval=0.003, seed=5)
    data["domain"]["hi"] = [0.012, 0.012, 0.024]
    data["particles"][0].update(count=150, region_hi=[0.012, 0.012, 0.024],
                                region_lo=[0.0, 0.0, 0.004])
    return tomli_w.dumps(data)


CONFIG = _short_run()

NO_SPACE = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("faults")
    (root / "run.toml").write_text(CONFIG)
    assert main(["run", str(root / "run.toml"), "--out", str(root / "ref"), "--quiet"]) == 0
    return root


def _fail_at(monkeypatch, owner, name, call, partial=None):
    """Make ``owner.name`` raise ENOSPC at its ``call``-th call (1-based); ``partial(*args)``
    runs first, to leave half a write behind."""
    original = getattr(owner, name)
    calls = [0]

    def failing(*args, **kwargs):
        calls[0] += 1
        if calls[0] == call:
            if partial is not None:
                partial(*args)
            raise NO_SPACE
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, failing)


def _half_written(path, data):  # Path.write_bytes(self, data), cut off half-way
    Path(path).write_bytes(bytes(memoryview(data)[: len(memoryview(data)) // 2]))


def _checks_after_fault(ref: Path, out: Path) -> None:
    """run.h5 opens and is a prefix of the reference run's, at least up to the checkpoint."""
    arrays, meta, _ = read_checkpoint(out / "checkpoint.h5")  # complete, or this raises
    series, full = read_series(out / "run.h5"), read_series(ref / "run.h5")
    rows = len(series["time"])
    assert rows >= meta["series_rows"]
    for key in full:
        np.testing.assert_array_equal(series[key], full[key][:rows], err_msg=key)
    with h5py.File(out / "run.h5") as f, h5py.File(ref / "run.h5") as g:
        assert len(f["frame_times"]) >= meta["frames"]
        for name in list(f["frames"])[: meta["frames"]]:
            for field in g["frames"][name]:
                np.testing.assert_array_equal(f["frames"][name][field][()],
                                              g["frames"][name][field][()])


def _owners():
    import pathlib

    import lubdem.io.h5
    import lubdem.io.vtk

    return {"run.h5": lubdem.io.h5, "checkpoint.h5": pathlib.Path,
            "vtk frame": lubdem.io.vtk.VtkFile}


WRITES = {  # (attribute, failing call, partial write): one per kind of file
    "run.h5": ("reserve", 9, None),
    # (the 1st call writes run.h5's first image: this is the 4th checkpoint)
    "checkpoint.h5": ("write_bytes", 5, _half_written),
    "vtk frame": ("save", 5, None),
}


@pytest.mark.parametrize("kind", WRITES)
def test_a_failed_write_names_the_file_keeps_the_checkpoint_and_restarts_bitwise(
        reference, monkeypatch, capsys, kind):
    name, call, partial = WRITES[kind]
    out = reference / f"failed_{kind.replace(' ', '_')}"
    _fail_at(monkeypatch, _owners()[kind], name, call, partial)
    rc = main(["run", str(reference / "run.toml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 4 and len(err.splitlines()) == 1, err
    assert "No space left on device" in err and f"--restart {out}" in err
    assert f"kept {out / 'checkpoint.h5'} at t = " in err
    failed = err.split("could not write ")[1].split(":")[0]
    assert {"run.h5": "run.h5", "checkpoint.h5": "checkpoint.h5",
            "vtk frame": ".vtp"}[kind] in failed
    assert not list(out.glob(".*.tmp")) and not list((out / "vtk").glob(".*"))  # no partials
    _checks_after_fault(reference / "ref", out)
    monkeypatch.undo()  # the space is free again
    assert main(["run", "--restart", str(out), "--quiet"]) == 0
    assert_same_run(reference / "ref", out)
    assert not (out / LOCK).exists()


@pytest.fixture
def small_disk(tmp_path):
    """A 1.4 MB tmpfs (the run writes 1.1 MB, reserving up to 420 kB ahead; each wall's load
    columns take a chunk of their own in run.h5), where the machine lets the tests mount
    one."""
    mount = tmp_path / "small"
    mount.mkdir()
    if shutil.which("mount") is None or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=1400k", "tmpfs", str(mount)],
            capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small file system here")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_file_system_then_space_freed_restarts_bitwise(reference, small_disk):
    out = small_disk / "run"
    done = subprocess.run([sys.executable, "-m", "lubdem.cli", "run", str(reference / "run.toml"),
                           "--out", str(out), "--quiet"], capture_output=True, text=True,
                          timeout=300)
    err = done.stderr.strip()
    assert done.returncode == 4 and len(err.splitlines()) == 1, err
    assert "No space left on device" in err and f"--restart {out}" in err
    _checks_after_fault(reference / "ref", out)
    subprocess.run(["mount", "-o", "remount,size=8m", str(small_disk)], check=True)
    done = subprocess.run([sys.executable, "-m", "lubdem.cli", "run", "--restart", str(out),
                           "--quiet"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert_same_run(reference / "ref", out)


def test_a_write_failing_before_any_checkpoint_says_to_start_again(tmp_path, monkeypatch):
    import lubdem.io.h5

    _fail_at(monkeypatch, lubdem.io.h5, "reserve", 1)
    cfg = parse_config({**_cfg_dict(), "run": {**_cfg_dict()["run"], "vtk": False}})
    with pytest.raises(WriteFailed, match=r"run\.h5: No space left on device; no checkpoint "
                       r"was written yet: .*`lubdem run CONFIG --out "):
        run_config(cfg, tmp_path / "out")


def test_a_run_directory_that_vanishes_is_one_line_saying_to_start_again(
        reference, monkeypatch, capsys):
    import lubdem.io.h5

    out = reference / "vanishing"
    original = lubdem.io.h5.reserve
    calls = [0]

    def reserve(path, nbytes):
        calls[0] += 1
        if calls[0] == 9:  # after the first checkpoint
            shutil.rmtree(out)
        return original(path, nbytes)

    monkeypatch.setattr(lubdem.io.h5, "reserve", reserve)
    rc = main(["run", str(reference / "run.toml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 4 and len(err.splitlines()) == 1, err
    assert "No such file or directory" in err and "is gone too" in err
    assert f"`lubdem run CONFIG --out {out}`" in err


def _cfg_dict():
    return tomllib.loads(CONFIG)


# -- one run per directory -------------------------------------------------------------------

def test_a_second_run_into_a_directory_in_use_is_refused(reference, capsys):
    out = reference / "busy"
    out.mkdir()
    with RunLock(out):  # a run holds it (flock: another open file is refused, as in another
        holder = json.loads((out / LOCK).read_text())  # process)
        assert holder["pid"] == os.getpid() and holder["host"] and holder["started"]
        rc = main(["run", str(reference / "run.toml"), "--out", str(out), "--quiet"])
        err = capsys.readouterr().err.strip()
        assert rc == 2 and len(err.splitlines()) == 1
        assert f"{out} is in use by another run (pid {os.getpid()}" in err
        assert not (out / "run.h5").exists()  # nothing was written into it
    assert not (out / LOCK).exists()


def test_a_sweep_point_whose_directory_a_live_run_holds_fails_and_is_not_cleared(tmp_path):
    from lubdem.sweep.point import run_point

    d = tmp_path / "p0000"
    d.mkdir()
    (d / "run.h5").write_text("the live run's")
    with RunLock(d):
        res = run_point(str(d), 0, {}, _cfg_dict(), "fingerprint")
    assert res["status"] == "failed" and "is in use by another run" in res["error"]
    assert (d / "run.h5").read_text() == "the live run's" and not (d / "point.json").exists()


def test_a_lock_left_by_a_killed_run_is_taken_over_with_a_notice(reference, tmp_path):
    out = tmp_path / "stale"
    proc = subprocess.Popen([sys.executable, "-m", "lubdem.cli", "run",
                             str(reference / "run.toml"), "--out", str(out), "--quiet"],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.h5").exists():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    pid = proc.pid
    proc.kill()
    proc.wait()
    assert json.loads((out / LOCK).read_text())["pid"] == pid  # left behind
    done = subprocess.run([sys.executable, "-m", "lubdem.cli", "run", "--restart", str(out),
                           "--quiet"], stderr=subprocess.PIPE, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    notice = done.stderr.strip().splitlines()
    assert len(notice) == 1 and notice[0].startswith(f"lubdem: notice: {out}: took over the "
                                                     f"lock left by a run that is gone (pid {pid}")
    assert_same_run(reference / "ref", out)


# -- SIGKILL at any moment -------------------------------------------------------------------

#: Runs lubdem's CLI, first arranging a SIGKILL of this process inside a write: in the
#: middle of the WHERE-th frame group or series extension of run.h5 (the file open, datasets
#: half made), or just before the WHERE-th checkpoint is renamed into place.
DRIVER = textwrap.dedent("""
    import os, signal, sys
    import lubdem.io.files, lubdem.io.h5
    from lubdem.cli import main

    where, call = sys.argv[1], int(sys.argv[2])
    calls = [0]

    def kill_at(owner, name, first=True):
        original = getattr(owner, name)
        def wrapped(*args, **kwargs):
            calls[0] += 1
            if calls[0] == call and not first:
                original(*args, **kwargs)
            if calls[0] == call:
                os.kill(os.getpid(), signal.SIGKILL)
            return original(*args, **kwargs)
        setattr(owner, name, wrapped)

    if where == "frame":  # after the frame's datasets, before the file is closed
        kill_at(lubdem.io.h5, "_frame_group", first=False)
    elif where == "series":  # after the rows' resize, before their values
        original = lubdem.io.h5._extend
        def extend(group, name, values):
            calls[0] += 1
            if calls[0] == call:
                ds = group.require_dataset(name, shape=(0,), maxshape=(None,), dtype="f8",
                                           chunks=(lubdem.io.h5.CHUNK_ROWS,))
                ds.resize((ds.shape[0] + len(values),))
                os.kill(os.getpid(), signal.SIGKILL)
            return original(group, name, values)
        lubdem.io.h5._extend = extend
    elif where == "checkpoint":  # the new checkpoint written beside the old, not renamed
        original = lubdem.io.files.os.replace
        class Os:
            def __getattr__(self, name):
                return getattr(os, name)
            def replace(self, src, dst):
                if str(dst).endswith("/checkpoint.h5"):
                    calls[0] += 1
                    if calls[0] == call:
                        os.kill(os.getpid(), signal.SIGKILL)
                return original(src, dst)
        lubdem.io.files.os = Os()
    sys.exit(main(sys.argv[3:]))
""")


def _kill_and_restart(reference: Path, out: Path, where: str, call: int) -> None:
    driver = reference / "driver.py"
    driver.write_text(DRIVER)
    args = [sys.executable, str(driver), where, str(call)]
    if where == "random":  # SIGKILL from outside after a random delay
        proc = subprocess.Popen([sys.executable, "-m", "lubdem.cli", "run",
                                 str(reference / "run.toml"), "--out", str(out), "--quiet"])
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.h5").exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.005)
        time.sleep(call * 1e-3)
        proc.send_signal(signal.SIGKILL)
        rc = proc.wait()
    else:
        rc = subprocess.run([*args, "run", str(reference / "run.toml"), "--out", str(out),
                             "--quiet"], timeout=300).returncode
    if rc == 0:  # (a random kill that came after the end)
        assert_same_run(reference / "ref", out)
        return
    assert rc == -signal.SIGKILL
    again = ["run", "--restart", str(out)]
    if (out / "checkpoint.h5").exists():
        _checks_after_fault(reference / "ref", out)
    else:  # killed before its first checkpoint: --restart says so, the run starts again
        done = subprocess.run([sys.executable, "-m", "lubdem.cli", *again, "--quiet"],
                              stderr=subprocess.PIPE, text=True, timeout=300)
        assert done.returncode == 2 and "no checkpoint" in done.stderr
        again = ["run", str(reference / "run.toml"), "--out", str(out)]
    done = subprocess.run([sys.executable, "-m", "lubdem.cli", *again, "--quiet"],
                          stderr=subprocess.PIPE, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert_same_run(reference / "ref", out)


@pytest.mark.parametrize("where,call", [
    ("frame", 4), pytest.param("series", 30, marks=pytest.mark.slow), ("checkpoint", 2)])
def test_sigkill_inside_a_write_then_restart_is_bitwise(reference, where, call):
    _kill_and_restart(reference, reference / f"killed_{where}", where, call)


@pytest.mark.slow
def test_sigkill_at_32_random_moments_then_restart_is_bitwise(reference):
    """Kills from outside at random moments (after the first checkpoint), and inside the
    writes at random calls: 32 in all."""
    rng = random.Random(20)
    trials = [("random", rng.randrange(0, 1500)) for _ in range(20)]
    trials += [(where, rng.randrange(2, 12)) for where in ("frame", "series", "checkpoint")
               for _ in range(4)]
    for k, (where, call) in enumerate(trials):
        out = reference / f"random_{k}"
        _kill_and_restart(reference, out, where, call)
        shutil.rmtree(out)


# -- memory ----------------------------------------------------------------------------------

def test_a_run_that_would_not_fit_in_memory_is_refused_before_it_starts(reference, monkeypatch,
                                                                        capsys):
    from lubdem import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 1000)  # bytes
    out = reference / "no_memory"
    rc = main(["run", str(reference / "run.toml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "this run needs about" in err and "but only" in err and "available" in err
    assert not out.exists()


#: Peak resident memory [bytes] of a flowing run (a column of N grains collapsing, with
#: neighbour-list rebuilds, frames and checkpoints), and the set-up estimate of it.
MEASURE = textwrap.dedent("""
    import json, sys, tomllib
    from lubdem import memory, runner
    from lubdem.config import parse_config

    n, text, out = int(sys.argv[1]), open(sys.argv[2]).read(), sys.argv[3]
    data = tomllib.loads(text)
    side = round((n / 2) ** (1 / 3)) + 1
    pitch = 1.05 * 2.4e-3
    data["domain"]["hi"] = [2 * side * pitch, side * pitch, 2 * side * pitch]
    data["particles"][0].update(layout="lattice", count=n, region_lo=[0.0, 0.0, 0.0],
                                region_hi=[side * pitch, side * pitch, 2 * side * pitch],
                                velocity=[0.5, 0.0, -0.3])
    data["run"].update(duration=float(sys.argv[4]), checkpoint_interval=float(sys.argv[4]) / 3)
    seen = []
    check = memory.check
    runner.memory.check = lambda system, state: seen.append(check(system, state)) or seen[-1]
    warm = tomllib.loads(text)  # a small run first: kernels loaded or compiled before the peak
    warm["particles"][0]["count"] = 50
    runner.run_config(parse_config(warm), out + "_warm")
    try:  # (Linux) the peak resident size counts from here
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass
    summary = runner.run_config(parse_config(data), out)
    with open("/proc/self/status") as f:
        peak = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:"))
    print(json.dumps({"peak": peak, "estimate": seen[-1].total, "builds": summary["neighbor_builds"]}))
""")


def _memory_of(reference: Path, n: int, duration: float) -> dict:
    script = reference / "measure.py"
    script.write_text(MEASURE)
    done = subprocess.run([sys.executable, str(script), str(n), str(reference / "run.toml"),
                           str(reference / f"memory_{n}"), str(duration)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


#: The estimate must cover the measured peak, and overestimate it by no more than this.
MEMORY_OVERESTIMATE = 1.5


@pytest.mark.parametrize("n,duration", [
    (20_000, 0.004), pytest.param(200_000, 0.002, marks=pytest.mark.slow)])
def test_the_memory_estimate_covers_the_measured_peak_of_a_flowing_run(reference, n, duration):
    m = _memory_of(reference, n, duration)
    assert m["builds"] >= 5  # the lists were rebuilt as the grains flowed
    assert m["peak"] <= m["estimate"] <= MEMORY_OVERESTIMATE * m["peak"], m


# -- sweeps ----------------------------------------------------------------------------------

def test_a_full_disk_fails_the_sweep_points_it_hits_and_a_rerun_completes_them(
        tmp_path, monkeypatch):
    from distributed import LocalCluster

    import lubdem.io.h5
    from lubdem.sweep import parse_sweep, read_results, run_sweep

    base = _cfg_dict()
    base["run"].update(duration=0.004, vtk=False)
    sweep = parse_sweep({"base": base, "vary": {"contact.restitution": [0.3, 0.5, 0.7]}})
    original = lubdem.io.h5.reserve

    def full_for_p0001(path, nbytes):
        if "p0001" in str(path) and read_series(path).get("time", np.zeros(0)).size > 3:
            raise NO_SPACE
        return original(path, nbytes)

    monkeypatch.setattr(lubdem.io.h5, "reserve", full_for_p0001)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:  # (threads see the patch)
        rows = run_sweep(sweep, sweep.points(), tmp_path, scheduler=cluster, progress=False)
        table = read_results(tmp_path)
        assert table["status"] == ["ok", "failed", "ok"]
        error = table["error"][1]
        assert "\n" not in error and "No space left on device" in error
        assert sorted(p.name for p in (tmp_path / "points" / "p0001").iterdir()) == [
            "config.toml", "point.json"]  # the partial run's files gave their room back
        monkeypatch.undo()
        rows = run_sweep(sweep, sweep.points(), tmp_path, scheduler=cluster, progress=False)
    assert [r["status"] for r in rows] == ["ok"] * 3
    assert read_results(tmp_path)["status"] == ["ok"] * 3
