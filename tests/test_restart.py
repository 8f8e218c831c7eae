"""Checkpoints and restarts: a run killed with SIGKILL (or stopped by Ctrl-C) and continued
with `lubdem run --restart` ends bitwise identical to an uninterrupted run."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from lubdem.io import read_series
from lubdem.io.checkpoint import read_checkpoint

CONFIG = """
[run]
dim = 3
duration = 0.1
output_interval = 0.01
series_interval = 0.002
checkpoint_interval = 0.005
seed = 3
vtk = true

[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.02, 0.02, 0.04]
walls = true
wall_material = "steel"

[[materials]]
name = "sand"
density = 2650.0

[[materials]]
name = "steel"

[contact]
model = "kelvin_voigt"
restitution = 0.5
stiffness = 5e3
friction = 0.5

[[particles]]
material = "sand"
layout = "random"
count = 400
radius_range = [0.8e-3, 1.2e-3]
region_lo = [0.0, 0.0, 0.005]
region_hi = [0.02, 0.02, 0.04]
"""


def lubdem(*args, cwd=None):
    return subprocess.Popen([sys.executable, "-m", "lubdem.cli", *map(str, args), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)


def finish(proc, timeout=600):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def wait_for_checkpoint(run_dir: Path, proc, min_step=1):
    """Poll until the running process has written a checkpoint past ``min_step``."""
    path = run_dir / "checkpoint.h5"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the run ended before it could be interrupted"
        if path.is_file():
            try:
                step = int(read_checkpoint(path)[0]["step"])
            except (OSError, ValueError):
                step = 0  # being replaced right now
            if step >= min_step:
                return step
        time.sleep(0.02)
    raise AssertionError("no checkpoint appeared")


def kill_and_restart(config: Path, out: Path, min_step: int, cwd=None) -> None:
    """Run ``config`` into ``out``, SIGKILL it once a checkpoint past ``min_step`` is
    written, then continue it with ``lubdem run --restart`` (from ``cwd``) to its end."""
    proc = lubdem("run", config, "--out", out)
    wait_for_checkpoint(out, proc, min_step=min_step)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    rc, err = finish(lubdem("run", "--restart", out, cwd=cwd))
    assert rc == 0, err


def assert_same_run(a: Path, b: Path):
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    sa.pop("wall_time"), sb.pop("wall_time")
    assert sa == sb
    series_a, series_b = read_series(a / "run.h5"), read_series(b / "run.h5")
    assert series_a.keys() == series_b.keys()
    for key in series_a:
        np.testing.assert_array_equal(series_a[key], series_b[key], err_msg=key)
    with h5py.File(a / "run.h5") as fa, h5py.File(b / "run.h5") as fb:
        assert list(fa["frames"]) == list(fb["frames"])
        for name in fa["frames"]:
            for field in fa["frames"][name]:
                np.testing.assert_array_equal(fa["frames"][name][field][()],
                                              fb["frames"][name][field][()])
    assert (a / "particles.pvd").read_text() == (b / "particles.pvd").read_text()
    assert 'file="vtk/particles_000000.vtp"' in (b / "particles.pvd").read_text()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = tmp_path_factory.mktemp("restart")
    (root / "run.toml").write_text(CONFIG)
    rc, err = finish(lubdem("run", root / "run.toml", "--out", root / "ref"))
    assert rc == 0, err
    return root


@pytest.mark.slow  # (16 s; test_faults kills runs inside their writes in the default suite)
def test_sigkill_then_restart_is_bitwise_identical(reference):
    out = reference / "killed"
    proc = lubdem("run", reference / "run.toml", "--out", out)
    step = wait_for_checkpoint(out, proc, min_step=2000)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()
    # The run file is readable up to its last write, and holds at least the checkpoint's rows.
    assert len(read_series(out / "run.h5")["time"]) >= 1
    rc, err = finish(lubdem("run", "--restart", out))
    assert rc == 0, err
    assert_same_run(reference / "ref", out)
    assert json.loads((out / "summary.json").read_text())["steps"] > step


def test_ctrl_c_writes_a_checkpoint_and_the_restart_is_bitwise_identical(reference):
    out = reference / "interrupted"
    proc = lubdem("run", reference / "run.toml", "--out", out)
    wait_for_checkpoint(out, proc, min_step=1000)
    proc.send_signal(signal.SIGINT)
    rc, err = finish(proc)
    assert rc == 130 and "--restart" in err
    step = int(read_checkpoint(out / "checkpoint.h5")[0]["step"])
    assert step >= 1000  # taken where the signal arrived, after the checkpoint we waited for
    rc, err = finish(lubdem("run", "--restart", out))
    assert rc == 0, err
    assert_same_run(reference / "ref", out)


def test_restart_without_a_checkpoint_is_one_line(tmp_path):
    rc, err = finish(lubdem("run", "--restart", tmp_path))
    assert rc == 2 and "no checkpoint" in err and len(err.strip().splitlines()) == 1


def test_state_dict_holds_the_fluid_grid_and_restores_bitwise(tmp_path):
    """The Python API's save and continue (docs/getting-started.md) on a [fluid.grid] run: the
    fluid's fields and the drag it feeds back continue bit for bit."""
    from lubdem.builder import build
    from lubdem.config import load_config
    from lubdem.simulation import Simulation

    cfg, _ = load_config(Path(__file__).resolve().parents[1] / "examples" / "packed_bed.toml")
    sim = Simulation(*build(cfg))
    sim.run_steps(25)
    np.savez(tmp_path / "state.npz", **sim.state_dict())
    assert any(k.startswith("providers/") for k in sim.state_dict())
    sim.run_steps(40)
    with np.load(tmp_path / "state.npz") as f:
        again = Simulation.restore(build(cfg)[0], dict(f))
    again.run_steps(40)
    for name in ("x", "v", "omega", "force"):
        assert np.array_equal(getattr(again.state.particles, name),
                              getattr(sim.state.particles, name)), name
    assert again.diagnostics == sim.diagnostics
