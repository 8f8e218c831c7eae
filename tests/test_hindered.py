"""Hindered settling (``scenarios.hindered``): the column it builds, the law it is judged
against, and its measurement on a settling suspension."""

import math

import numpy as np
import pytest

from lubdem.config import ConfigError, parse_config
from lubdem.coupling import rowe_exponent
from lubdem.coupling.drag import closure_settling_velocity
from lubdem.scenarios.hindered import lattice, layout

BASE = {
    "run": {"dim": 3, "duration": 0.02, "dt": 2e-5, "vtk": False, "seed": 3},
    "materials": [{"name": "sand", "density": 2650.0}, {"name": "steel"}],
    "fluid": {"viscosity": 1e-3, "density": 1000.0},
    "contact": {"model": "kelvin_voigt", "restitution": 0.5, "collision_time": 5e-4,
                "friction": 0.3},
    "scenario": {"kind": "hindered_settling", "material": "sand", "wall_material": "steel",
                 "solid_fraction": 0.2},
}


@pytest.mark.parametrize("phi", [0.05, 0.2, 0.3, 0.4])
def test_the_lattice_has_the_solid_fraction_asked_for_and_no_grain_touches(phi):
    """The suspension's grains fill width^2 x (layers x spacing) at phi to rounding, stay in
    the column, and no two overlap (closest pair from scipy's KD-tree, periodic across)."""
    from scipy.spatial import cKDTree

    cfg = parse_config({**BASE, "scenario": {**BASE["scenario"], "solid_fraction": phi}})
    sc = cfg.scenario
    x = lattice(sc, np.random.default_rng(1))
    n_a, across, up, n_z = layout(sc)
    assert x.shape == (n_a * n_a * n_z, 3)
    vol = math.pi / 6.0 * (2 * sc.radius) ** 3
    assert x.shape[0] * vol / (sc.width**2 * n_z * up) == pytest.approx(phi, rel=1e-12)
    assert abs(n_z * up / sc.height - 1.0) < up / sc.height
    assert x[:, :2].min() >= 0 and x[:, :2].max() <= sc.width
    assert x[:, 2].min() >= sc.radius
    tree = cKDTree(x, boxsize=[sc.width, sc.width, 1e3])
    d, _ = tree.query(x, k=2)
    assert d[:, 1].min() > 2 * sc.radius


def test_rowe_exponent_spans_richardson_zakis_limits():
    """n -> 4.7 in creeping flow and -> 0.41 / 0.175 = 2.34 at high Reynolds number."""
    assert rowe_exponent(1e-8) == pytest.approx(4.7, rel=1e-5)
    assert rowe_exponent(1e8) == pytest.approx(0.41 / 0.175, rel=1e-3)
    assert rowe_exponent(1.0) == pytest.approx((4.7 + 0.41) / 1.175, rel=1e-12)


def test_a_dilute_suspension_settles_at_the_closures_single_grain_speed():
    """At phi -> 0 the uniform-suspension speed of either closure tends to its single-grain
    terminal speed: Schiller-Naumann's for ergun_wen_yu (Wen-Yu at e = 1)."""
    from lubdem.coupling import terminal_velocity

    args = (2e-3, 2650.0, 1000.0, 1e-3, 9.81)
    u = closure_settling_velocity("ergun_wen_yu", 1e-6, *args)
    assert u == pytest.approx(terminal_velocity(*args), rel=1e-4)
    assert closure_settling_velocity("di_felice", 0.3, *args) < closure_settling_velocity(
        "di_felice", 0.1, *args)


@pytest.mark.parametrize("edit, expect", [
    (lambda d: d["scenario"].update(band=[0.6, 0.3]), "band"),
    (lambda d: d["run"].update(dim=2), "is 3D"),
    (lambda d: d.pop("fluid"), "needs a [fluid] section"),
    (lambda d: d.update(particles=[{"material": "sand", "layout": "list", "radius": 1e-3,
                                    "positions": [[0.0, 0.0, 0.01]]}]), "builds [domain]"),
    (lambda d: d["scenario"].update(solid_fraction=0.6), "solid_fraction"),
])
def test_config_errors_are_one_line(edit, expect):
    import copy

    data = copy.deepcopy(BASE)
    edit(data)
    with pytest.raises(ConfigError) as err:
        parse_config(data)
    assert expect in str(err.value) and "\n" not in str(err.value)


def test_a_settling_suspension_killed_while_measured_restarts_bitwise(tmp_path):
    """SIGKILL after a checkpoint taken while the band is being sampled, restart: the run
    ends bitwise as the uninterrupted one, its summary (the sampled sums) included."""
    import json

    import tomli_w
    from test_restart import assert_same_run, finish, kill_and_restart, lubdem

    data = {**BASE, "run": {**BASE["run"], "duration": 0.08, "checkpoint_interval": 0.01,
                            "vtk": True, "output_interval": 0.02},
            "scenario": {**BASE["scenario"], "solid_fraction": 0.1, "height": 0.04,
                         "measure_from": 0.02, "band": [0.3, 0.6]}}
    (tmp_path / "run.toml").write_text(tomli_w.dumps(data))
    rc, err = finish(lubdem("run", tmp_path / "run.toml", "--out", tmp_path / "ref"))
    assert rc == 0, err
    ref = json.loads((tmp_path / "ref" / "summary.json").read_text())
    assert ref["samples"] >= 5 and ref["settling_velocity"] > 0
    out = tmp_path / "killed"
    kill_and_restart(tmp_path / "run.toml", out, min_step=int(0.03 / 2e-5))
    assert_same_run(tmp_path / "ref", out)
