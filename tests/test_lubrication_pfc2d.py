"""``lubrication_pfc2d``: the paper's film evaluated explicitly, as PFC2D did, and the study
of its critical Stokes number (``lubdem.reproduce.pfc2d``)."""

import math

import numpy as np
import pytest

from lubdem.config import ConfigError, parse_config
from lubdem.contact import lubrication_pfc2d as pfc
from lubdem.contact.model import PairContext
from lubdem.reproduce import pfc2d

MU, R, SHELL = 0.005, 0.4e-3, 0.04e-3


def row(context=None, **values):
    values = {"restitution": 0.97, "collision_time": 1e-5, "wet_friction": 0.1, **values}
    context = context or PairContext(viscosity=MU, shell_gap=SHELL, wall=True)
    return tuple(float(a) for a in pfc.MODEL.make_row(context, values))


def law(h, vn, p, s=(0.0, 0.0, 0.0, 0.0), r_eff=R, m_eff=1e-6, dt=1e-6):
    return pfc.pfc2d_law(h, 0.0, 1.0, 0.0, vn, 0.0, 0.0, 0.0, r_eff, m_eff, dt, p, s)


def test_the_film_is_eq20_from_the_gap_and_the_half_step_speed():
    p = row()
    c = 6 * math.pi * MU * R**2
    # On entering the shell the loop's speed stands in; the gap is kept for the next step.
    r = law(2e-5, 0.1, p)
    assert r.fn == pytest.approx(c * 0.1 / 2e-5, rel=1e-14) and r.history == (2e-5, 0, 0, 0)
    # Then u = (h(t - dt) - h(t)) / dt, whatever the loop's (predicted) speed.
    r = law(1.9e-5, 123.0, p, s=(2e-5, 0.0, 0.0, 0.0), dt=1e-6)
    assert r.fn == pytest.approx(c * 1e-6 / 1e-6 / 1.9e-5, rel=1e-9)
    # No cut-off: the force keeps growing as the gap closes; none beyond the shell.
    assert law(1e-12, 0.1, p).fn == pytest.approx(c * 0.1 / 1e-12, rel=1e-12)
    assert law(SHELL, 0.1, p).fn == 0.0
    # In overlap the Kelvin-Voigt contact alone, from a fresh dashpot state.
    kv = law(-1e-7, 0.1, p, s=(2e-5, 0.0, 0.0, 0.0))
    from lubdem.contact import kelvin_voigt
    ref = kelvin_voigt.kelvin_voigt_pair(-1e-7, 0.0, 1.0, 0.0, 0.1, 0.0, 0.0, 0.0, R, 1e-6,
                                         1e-6, p, (0.0, 0.0, 0.0, 0.0))
    assert tuple(kv) == tuple(ref)


def test_options_approach_only_guard_and_the_papers_pair_radius():
    c = 6 * math.pi * MU * R**2
    assert law(2e-5, -0.1, row(film="approach")).fn == 0.0  # opening: no film
    assert law(2e-5, -0.1, row()).fn == pytest.approx(-c * 0.1 / 2e-5)  # both: it pulls back
    # The guard: the impulse per step stops the motion, never reverses it.
    g = law(1e-9, 0.1, row(guard=True), m_eff=1e-6, dt=1e-6)
    assert g.fn == pytest.approx(1e-6 * 0.1 / 1e-6, rel=1e-14)
    # "sphere": a = 2 R* for a pair (the radius of equal spheres), R* = r at a wall.
    pair = PairContext(viscosity=MU, shell_gap=SHELL, wall=False)
    assert law(2e-5, 0.1, row(pair, pair_radius="sphere"), r_eff=R / 2).fn == pytest.approx(
        4 * law(2e-5, 0.1, row(pair), r_eff=R / 2).fn, rel=1e-14)
    assert law(2e-5, 0.1, row(pair_radius="sphere")).fn == law(2e-5, 0.1, row()).fn
    with pytest.raises(ValueError, match="give the walls a material of their own"):
        row(PairContext(viscosity=MU, shell_gap=SHELL, wall=None), pair_radius="sphere")


BASE = {"run": {"duration": 1e-3, "dt": 1e-6},
        "materials": [{"name": "sand", "density": 2650.0}, {"name": "wall"}],
        "fluid": {"viscosity": MU, "density": 1000.0},
        "particles": [{"material": "sand", "layout": "list", "radius": R, "positions": [[0, 0, 1e-3]]}]}


def test_config_keys_and_one_line_errors():
    contact = {"model": "lubrication_pfc2d", "restitution": 0.97, "collision_time": 1e-5,
               "wet_friction": 0.1}
    cfg = parse_config({**BASE, "contact": {**contact, "film": "approach", "guard": True}})
    assert cfg.contact.film == "approach" and cfg.contact.guard is True
    with pytest.raises(ConfigError, match=r"contact.film = 'rebound'"):
        parse_config({**BASE, "contact": {**contact, "film": "rebound"}})
    with pytest.raises(ConfigError, match=r"contact.guard"):
        parse_config({**BASE, "contact": {**contact, "guard": "yes"}})
    with pytest.raises(ConfigError, match=r"contact.solid"):  # it takes no film on it
        parse_config({**BASE, "contact": {**contact, "model": "lubrication_rough",
                                          "solid": "lubrication_pfc2d"}})
    from lubdem.builder import build

    with pytest.raises(ValueError, match=r"needs a \[fluid\] section"):
        build(parse_config({**{k: v for k, v in BASE.items() if k != "fluid"},
                            "contact": contact}))


def test_the_weak_film_slows_the_approach_as_the_continuous_film_does():
    """At Lambda = 1e-4 the explicit film follows dv/dh = (c/m) / h: a sphere entering the
    shell at St = 50 crosses h_0 / 10 at v_0 - (c/m) ln 10, within 1e-3 of v_0."""
    point = pfc2d.Point(1e-4, 0.1, "both", False, MU)
    from lubdem.builder import build_simulation

    st = np.array([50.0])
    cfg = parse_config(pfc2d.config(point, st, np.zeros(1)))
    sim = build_simulation(cfg)
    p = sim.state.particles
    level = point.shell / 10
    prev = None
    for _ in range(200_000):
        sim.step()
        h, v = float(p.x[0, 1] - R), float(-p.v[0, 1])
        if prev is not None and prev[0] >= level > h:
            f = (prev[0] - level) / (prev[0] - h)
            crossing = prev[1] + f * (v - prev[1])
            break
        prev = (h, v)
    v0 = float(point.speed(st)[0])
    expected = v0 - point.coefficient / point.mass * math.log(10.0)
    assert abs(crossing - expected) < 1e-3 * v0


def test_critical_stokes_depends_on_lambda_alone_and_the_guard_never_gains_energy():
    """One Lambda at 1 and 25 cP (25 times the dt apart): the same St_c within the refined
    grid's step (about 1 %); the guard stops every gain of energy that the plain explicit
    film shows at a Lambda where one step crosses a tenth of the shell."""
    a = pfc2d.measure(pfc2d.Point(0.02, 0.1, "both", False, 0.001))
    b = pfc2d.measure(pfc2d.Point(0.02, 0.1, "both", False, 0.025))
    assert a["dt"] == pytest.approx(25 * b["dt"])
    assert abs(math.log(a["critical_stokes"] / b["critical_stokes"])) < 0.02
    assert a["energy_gain_fraction"] > 0.01
    g = pfc2d.measure(pfc2d.Point(0.02, 0.1, "both", True, 0.001))
    assert g["energy_gain_fraction"] == 0.0 and g["rebound_without_contact_fraction"] == 0.0
    assert 2.0 < g["critical_stokes"] < 50.0


def test_critical_stokes_of_drops():
    st = np.repeat([1.0, 2.0, 3.0, 4.0], 4)
    rebounded = np.array([0, 0, 1, 0,  1, 1, 0, 0,  0, 1, 0, 0,  1, 1, 1, 0], bool)
    d = pfc2d.Drops(st, np.tile(np.arange(4) / 4, 4), rebounded, rebounded, rebounded * 0.5,
                    np.ones(16, bool), 0)
    assert pfc2d.critical_stokes(d) == (4.0, 3.0)  # 2 has half, but 3 does not: from 4 on
    d = pfc2d.Drops(st, d.phase, np.zeros(16, bool), rebounded, rebounded * 0.0, d.resolved, 0)
    assert math.isnan(pfc2d.critical_stokes(d)[0])


def test_the_papers_pair_radius_tells_wall_pairs_from_grain_pairs_by_material():
    from lubdem.builder import build

    contact = {"model": "lubrication_pfc2d", "restitution": 0.97, "collision_time": 1e-5,
               "wet_friction": 0.1, "pair_radius": "sphere"}
    floor = {"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "name": "floor"}
    system, _ = build(parse_config({**BASE, "contact": contact,
                                    "walls": [{**floor, "material": "wall"}]}))
    rows = system.tables.params[..., pfc.RADIUS_FACTOR]
    assert rows[0, 0] == 2.0 and rows[0, 1] == rows[1, 0] == 1.0  # grains: 2 R*; wall: R* = r
    with pytest.raises(ValueError, match="give the walls a material of their own"):
        build(parse_config({**BASE, "contact": contact, "walls": [{**floor, "material": "sand"}]}))


def test_a_point_the_grid_cannot_bracket_is_a_null_row_and_resumes(tmp_path, capsys):
    """At Lambda = 3.125 (s = 0.1 r) a resolved contact leaves no Stokes grid below the
    overlap limit: the row says so with nulls, the progress line too, and a rerun reuses it."""
    point = pfc2d.Point(3.125, 0.1, "both", False, 0.025)
    assert point.top_stokes() < pfc2d.FIRST_GRID[1]
    (row,) = pfc2d.run_study(tmp_path, [point], progress=True)
    assert row["critical_stokes"] is None and row["bracketed"] is False
    assert row["energy_gain_fraction"] is None and row["drops"] == 0
    assert "St_c not bracketed" in capsys.readouterr().out
    assert pfc2d.run_study(tmp_path, [point], progress=True) == [row]
    assert capsys.readouterr().out == ""  # nothing left to measure
    assert pfc2d.key(point) == pfc2d.row_key(row)
