"""Blow-up detection and input checks: one clear line, the right exit code, nothing lost."""

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lubdem import health
from lubdem.builder import build, build_simulation
from lubdem.cli import main
from lubdem.config import ConfigError, parse_config
from lubdem.io.checkpoint import read_checkpoint

ROOT = Path(__file__).resolve().parents[1]

BOX = {
    "run": {"duration": 0.02, "vtk": False},
    "domain": {"lo": [0.0, 0.0, 0.0], "hi": [0.01, 0.01, 0.01], "walls": True,
               "wall_material": "steel"},
    "materials": [{"name": "sand", "density": 2650.0}, {"name": "steel"}],
    "contact": {"model": "kelvin_voigt", "restitution": 0.5, "stiffness": 1e3,
                "friction": 0.5},
    "particles": [{"material": "sand", "layout": "list", "radius": 1e-3,
                   "positions": [[0.005, 0.005, 0.002], [0.005, 0.005, 0.006]],
                   "velocities": [[0.0, 0.0, 0.0], [0.0, 0.0, -1.0]]}],
}


def write(tmp_path, data):
    import tomli_w

    path = tmp_path / "run.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def test_too_long_a_time_step_stops_with_particle_step_and_cause(tmp_path, capsys):
    data = copy.deepcopy(BOX)
    data["run"]["dt"] = 2e-3  # the contact lasts about 4e-3 s: it cannot be resolved
    data["run"]["max_overlap"] = 0.25
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, data)), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "particle" in err and "at step" in err and "likely cause" in err
    assert "overlap" in err or "is [" in err  # the quantity
    state, meta, _ = read_checkpoint(out / "blowup_checkpoint.h5")
    assert int(state["step"]) > 0 and not (out / "summary.json").exists()


def test_nan_is_caught_and_named():
    sim = build_simulation(parse_config(BOX))
    sim.state.particles.v[1, 2] = math.nan
    with pytest.raises(health.BlowUp, match=r"particle 1: velocity .* at step 0 .*time step"):
        health.check(sim, 0.25)


def test_a_particle_outside_the_walls_is_caught():
    sim = build_simulation(parse_config(BOX))
    sim.state.particles.x[0, 0] = 0.0105
    with pytest.raises(health.BlowUp, match=r"particle 0: .* outside the domain's walls \(x high"):
        health.check(sim, 10.0, np.array([True, True, True]))


def test_a_deep_overlap_is_caught():
    sim = build_simulation(parse_config(BOX))
    sim.state.particles.x[1, 2] = 0.0025  # 1.5 radii into particle 0
    sim.rebuild_neighbors()
    with pytest.raises(health.BlowUp, match=r"particle 0: overlap with particle 1 is 1.5 x"):
        health.check(sim, 0.25)


@pytest.mark.parametrize("edit,expect", [
    (lambda d: d["particles"][0]["positions"].__setitem__(1, [0.005, 0.005, 0.0025]),
     "particle 0 starts overlapping particle 1 by 1.5 x its radius"),
    (lambda d: d["particles"][0]["positions"].__setitem__(0, [0.005, 0.005, 0.0005]),
     "particle 0 starts overlapping wall 'domain_loz'"),
    (lambda d: d["particles"][0]["positions"].__setitem__(0, [0.005, 0.02, 0.005]),
     "particle 0 starts at .* outside the domain along y"),
    (lambda d: d["run"].update(duration=math.inf), "run.duration"),
    (lambda d: d["materials"][0].update(lubrication_shell=-1.0), "lubrication_shell"),
])
def test_bad_starts_are_one_line_and_write_nothing(tmp_path, capsys, edit, expect):
    data = copy.deepcopy(BOX)
    edit(data)
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, data)), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    import re

    assert re.search(expect, err), err
    assert not out.exists()


def test_missing_and_malformed_files(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\nduration = 1")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "no such config file" in err[0] and "invalid TOML" in err[1]
    assert not (tmp_path / "o").exists()


# -- property-based: random and mutated configs never give a traceback ---------------------
BASES = [tomllib.loads(p.read_text()) for p in sorted((ROOT / "examples").glob("*.toml"))
         if "[sweep]" not in p.read_text()]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10, 10**6),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                   st.lists(st.floats(-1.0, 1.0), max_size=4),
                   st.dictionaries(st.text(max_size=5), st.integers(), max_size=2))


def _paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated(draw):
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(data))
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["set", "delete", "add"]))
        if action == "set":
            parent[path[-1]] = draw(VALUES)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=6))] = draw(VALUES)
    return data


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_configs_fail_cleanly(data):
    try:
        cfg = parse_config(data)
        cfg.run.duration = min(cfg.run.duration, 1e-9)
        build(cfg)
    except (ConfigError, ValueError) as exc:
        message = str(exc)
        assert message and "\n" not in message and "Traceback" not in message
