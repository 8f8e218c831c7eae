"""`lubdem run` with a [fluid.grid]: the fluid goes into run.h5, ParaView files and the
checkpoint, and the settling scenario reports its terminal speed."""

import copy
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from lubdem.config import ConfigError, parse_config
from lubdem.builder import build
from lubdem.io import read_fluid_frame
from lubdem.runner import run_config

from test_restart import assert_same_run, finish, kill_and_restart, lubdem

ROOT = Path(__file__).resolve().parents[1]
SETTLING = tomllib.loads((ROOT / "examples" / "settling_grain.toml").read_text())


def settling(duration=0.05, **run):
    data = copy.deepcopy(SETTLING)
    data["run"].update(duration=duration, output_interval=0.01, **run)
    return data


def test_settling_run_writes_fluid_frames_and_paraview_files(tmp_path):
    s = run_config(parse_config(settling()), tmp_path)
    for key in ("terminal_velocity", "particle_diameter", "particle_density", "fluid_density",
                "fluid_viscosity"):
        assert key in s
    assert s["particle_diameter"] == 2e-3 and s["fluid_viscosity"] == 0.01
    # After 0.05 s from rest the grain is still accelerating towards its terminal speed.
    assert 0.5 * s["terminal_velocity_theory"] < s["terminal_velocity"] < s[
        "terminal_velocity_theory"] * 1.05
    assert s["fluid_continuity_residual"] < 1e-9 and s["fluid_exchanges"] == 101
    with h5py.File(tmp_path / "run.h5") as f:
        assert len(f["fluid/frames"]) == len(f["frames"]) == 6
        assert tuple(f["fluid"].attrs["shape"]) == (5, 5, 10)
    t, cells, grid = read_fluid_frame(tmp_path / "run.h5", -1)
    assert cells["velocity"].shape == (5, 5, 10, 3) and cells["porosity"].shape == (5, 5, 10)
    # The grain's volume is in the porosity field: sum (1 - e) V_cell = V_grain.
    v_cell = 0.008**3
    assert np.sum(1 - cells["porosity"]) * v_cell == pytest.approx(np.pi / 6 * 0.002**3,
                                                                   rel=1e-9)
    assert np.abs(cells["velocity"]).max() > 1e-3  # the grain drags fluid along
    pvd = (tmp_path / "fluid.pvd").read_text()
    assert pvd.count("fluid_0000") == 6 and (tmp_path / "vtk" / "fluid_000005.vtr").is_file()


def test_kill_and_restart_with_a_fluid_grid_is_bitwise(tmp_path):
    import tomli_w

    data = settling(duration=0.1, checkpoint_interval=0.01)
    cfg = tmp_path / "run.toml"
    cfg.write_text(tomli_w.dumps(data))
    rc, err = finish(lubdem("run", cfg, "--out", tmp_path / "ref"))
    assert rc == 0, err
    out = tmp_path / "killed"
    kill_and_restart(cfg, out, min_step=1000)
    assert_same_run(tmp_path / "ref", out)
    with h5py.File(tmp_path / "ref" / "run.h5") as fa, h5py.File(out / "run.h5") as fb:
        for name in fa["fluid/frames"]:
            for field in fa["fluid/frames"][name]:
                np.testing.assert_array_equal(fa["fluid/frames"][name][field][()],
                                              fb["fluid/frames"][name][field][()])


@pytest.mark.parametrize("edit,expect", [
    (lambda d: d["run"].update(flight_dt=1e-3), "flight_dt"),
    (lambda d: d["fluid"].update(added_mass=0.5), "added_mass"),
    (lambda d: d["fluid"].update(drag=False), "leave fluid.buoyancy and fluid.drag out"),
    (lambda d: d["fluid"]["grid"].update(cells=[5, 5]), "one entry per axis"),
    (lambda d: d["fluid"]["grid"]["boundaries"].update(x_lo={"kind": "periodic"},
                                                       x_hi={"kind": "periodic"}),
     "periodic for the fluid but not so in"),
    (lambda d: d["fluid"]["grid"]["boundaries"].update(z_hi={"kind": "inflow"}),
     "needs its velocity"),
])
def test_fluid_grid_config_errors(edit, expect):
    data = settling()
    edit(data)
    with pytest.raises((ConfigError, ValueError), match=expect):
        build(parse_config(data))
