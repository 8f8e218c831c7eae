"""The command line, the config validation and the run directory."""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from lubdem import __version__
from lubdem.builder import build
from lubdem.config import ConfigError, load_config, parse_config
from lubdem.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def lubdem(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lubdem.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_every_example_config_runs_a_few_steps(path):
    if "[sweep]" in path.read_text():  # a sweep file: its first and last points
        from lubdem.sweep import load_sweep

        _, points = load_sweep(path)
        for pt in (points[0], points[-1]):
            sim = Simulation(*build(pt.parsed))
            sim.run_steps(5)
            assert np.all(np.isfinite(sim.state.particles.x)) and sim.state.step == 5
        return
    if "\nplugins = " in path.read_text():
        pytest.skip("a plugin's config runs in a process of its own (tests/test_plugins.py)")
    cfg, _ = load_config(path)
    system, state = build(cfg)
    sim = Simulation(system, state)
    sim.run_steps(5)
    assert np.all(np.isfinite(state.particles.x)) and state.step == 5


def test_api_example_script_runs(tmp_path):
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "api_quickstart.py"),
                          str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "restitution" in res.stdout


def test_run_writes_run_directory(tmp_path):
    out = tmp_path / "run"
    res = lubdem("run", str(ROOT / "examples" / "collision.toml"), "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["restitution"] == pytest.approx(0.5, rel=5e-3)
    assert summary["contact_time"] == pytest.approx(1e-4, rel=1e-2)
    with h5py.File(out / "run.h5") as f:
        assert f.attrs["lubdem_version"] == __version__
        assert f.attrs["seed"] == 0
        assert "collision_time = 1e-4" in f["config"][()].decode()
        assert f["series/time"].shape[0] == f["series/kinetic_energy"].shape[0] > 10
        assert f["frames/000000/position"].shape == (2, 3)
    frames = sorted((out / "vtk").glob("particles_*.vtp"))
    assert len(frames) == 21
    pvd = (out / "particles.pvd").read_text()
    assert pvd.count("<DataSet") == 21


@pytest.mark.parametrize("edit,expect", [
    (("restitution = 0.5", "restituton = 0.5"), "unknown key 'contact.restituton'"),
    (("restitution = 0.5", "restitution = 1.5"), "contact.restitution = 1.5"),
    (("duration = 0.002", "duration = \"long\""), "run.duration = 'long'"),
    (("dim = 3", "dim = 4"), "run.dim = 4"),
    (('material = "glass"', 'material = "sand"'), "unknown material 'sand'"),
    (("[run]", "[run\n"), "invalid TOML"),
])
def test_bad_config_gives_one_line_and_exit_code_2(tmp_path, edit, expect):
    text = (ROOT / "examples" / "collision.toml").read_text().replace(*edit, 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    res = lubdem("run", str(path), "--out", str(out))
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and expect in lines[0], res.stderr
    assert not out.exists()  # nothing written


def test_missing_config_file(tmp_path):
    res = lubdem("run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "no such config file" in res.stderr


def test_unknown_key_lists_allowed_keys():
    with pytest.raises(ConfigError, match="allowed keys here: .*restitution"):
        parse_config({"run": {"duration": 1.0}, "materials": [{"name": "a", "density": 1.0}],
                      "contact": {"model": "kelvin_voigt", "restitution": 0.5,
                                  "stiffness": 1.0, "dampnig": 1},
                      "particles": [{"material": "a", "layout": "list", "radius": 1.0,
                                     "positions": [[0, 0, 0]]}]})


def test_second_process_loads_kernels_from_cache(tmp_path):
    code = """
import numpy as np
from lubdem.testing import kv_spec, make_sim
sim = make_sim(np.array([[0.0, 0, 0], [2.1e-3, 0, 0]]), np.array([[0.1, 0, 0], [0, 0, 0]]))
sim.step()
loop = sim._kernels.contact_forces  # the generated loop of the models in use
print(sum(loop.stats.cache_hits.values()), sum(loop.stats.cache_misses.values()))
"""
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    for _ in range(2):
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, timeout=600, check=True)
    hits, misses = map(int, res.stdout.split())
    assert hits >= 1 and misses == 0


LUBRICATED = {
    "run": {"duration": 1e-3, "gravity": [0.0, 0.0, 0.0]},
    "materials": [{"name": "glass", "density": 2500.0, "lubrication_shell": 4e-5},
                  {"name": "wall"}],
    "fluid": {"viscosity": 0.01, "density": 1000.0},
    "contact": {"model": "lubrication_rough", "restitution": 0.97, "collision_time": 1e-5,
                "wet_friction": 0.1},
    "walls": [{"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "wall"}],
    "particles": [{"material": "glass", "layout": "list", "radius": 4e-4,
                   "positions": [[0.0, 0.0, 4.3e-4]], "velocities": [[0.0, 0.0, -0.1]]}],
}


def test_lubricated_config_builds_with_shell_range_and_fluid_viscosity():
    from lubdem.contact import lubrication

    system, state = build(parse_config(LUBRICATED))
    row = system.tables.film_params[0, 1]
    assert system.tables.film[0, 1] == lubrication.FILM_ROUGH
    assert row[lubrication.VISCOSITY] == 0.01
    assert row[lubrication.SHELL_GAP] == 4e-5  # particle shell + wall's (none)
    assert system.tables.gap_range[0, 0] == 8e-5  # s_i + s_j
    sim = Simulation(system, state)
    sim.run_steps(200)  # inside the shell from the start: the film slows the sphere
    assert 0.0 < -state.particles.v[0, 2] < 0.1


def test_default_shell_is_a_tenth_of_the_radius():
    import copy

    data = copy.deepcopy(LUBRICATED)
    data["materials"][0].pop("lubrication_shell")
    system, _ = build(parse_config(data))
    assert system.tables.gap_range[0, 1] == pytest.approx(0.1 * 4e-4, rel=1e-12)
    assert system.tables.gap_range[0, 0] == pytest.approx(0.2 * 4e-4, rel=1e-12)


@pytest.mark.parametrize("edit,expect", [
    (lambda d: d.pop("fluid"), "needs a [fluid] section"),
    (lambda d: d["materials"][0].update(lubrication_shell=0.0), "needs lubrication_shell > 0"),
    (lambda d: d["materials"][0].update(lubrication_shell=5e-4), "must be smaller than"),
    (lambda d: d["contact"].update(friction=0.3), "unknown key 'contact.friction'"),
])
def test_lubricated_config_errors(edit, expect):
    import copy

    data = copy.deepcopy(LUBRICATED)
    edit(data)
    with pytest.raises((ConfigError, ValueError), match=expect.replace("[", r"\[")):
        build(parse_config(data))
