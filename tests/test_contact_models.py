"""The generic checks of ``lubdem.testing`` on every registered contact model, and the
registry-derived parts of the config."""

import pytest

from lubdem import testing
from lubdem.config import ConfigError, parse_config
from lubdem.contact import registry

MODELS = [m.name for m in registry.models()]


@pytest.mark.parametrize("name", MODELS)
def test_no_force_beyond_the_range(name):
    testing.check_no_force_beyond_range(registry.get(name))


@pytest.mark.parametrize("name", MODELS)
def test_fast_path_equals_the_full_law_bitwise(name):
    model = registry.get(name)
    held = testing.check_fast_path(model)
    assert (held > 0) == (model.common is not None)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", MODELS)
def test_newtons_third_law(name, dim):
    testing.check_newton_third_law(registry.get(name), dim)


@pytest.mark.parametrize("film", [None, "lubrication_paper", "lubrication_rough"])
@pytest.mark.parametrize("name", MODELS)
def test_energy_budget_closes_dry_and_wet(name, film):
    if film and registry.get(name).wet:
        pytest.skip("a wet model takes no film on it")
    budget = testing.check_energy_closes(registry.get(name), film=film)
    if film:
        assert budget["lubrication_dissipation"] > 0
    assert budget["dashpot_dissipation"] > 0 and budget["friction_dissipation"] > 0


@pytest.mark.parametrize("name", MODELS)
def test_compiled_equals_plain_python(name, tmp_path):
    testing.check_nojit(registry.get(name), tmp_path)


@pytest.mark.parametrize("film", [None, "lubrication_rough"])
@pytest.mark.parametrize("name", [n if n == "kelvin_voigt" else pytest.param(n, marks=pytest.mark.slow)
                                  for n in MODELS])  # (the others: 27 s, behind slow)
def test_drop_test_against_the_closed_forms(name, film, tmp_path):
    if film and registry.get(name).wet:
        pytest.skip("a wet model takes no film on it")
    s = testing.check_drop_test(registry.get(name), tmp_path, film=film)
    assert s["contact_model"] == (film or name)


BASE = {
    "run": {"duration": 1e-4},
    "materials": [{"name": "glass", "density": 2500.0}],
    "contact": {"model": "kelvin_voigt", "restitution": 0.5, "collision_time": 1e-4},
    "particles": [{"material": "glass", "layout": "list", "radius": 1e-3,
                   "positions": [[0, 0, 0]]}],
}


def parse(contact=None, materials=None, **extra):
    data = {**BASE, **extra}
    if contact is not None:
        data["contact"] = contact
    if materials is not None:
        data["materials"] = materials
    return parse_config(data)


def test_config_tables_come_from_the_declarations():
    with pytest.raises(ConfigError, match=r"contact.model = 'hooke': allowed values are "
                                          r"'kelvin_voigt', 'hertz_mindlin', 'lubrication_pfc2d', "
                                          r"'lubrication_paper'"):
        parse({"model": "hooke"})
    with pytest.raises(ConfigError, match=r"unknown key 'contact.stiffnes'.*allowed keys here: "
                                          r"collision_time, friction"):
        parse({**BASE["contact"], "stiffnes": 1.0})
    with pytest.raises(ConfigError, match=r"contact.model = .\[\].: allowed values"):  # no traceback
        parse({"model": [], "restitution": 0.5, "collision_time": 1e-4})
    with pytest.raises(ConfigError, match="give exactly one of stiffness"):
        parse({"model": "kelvin_voigt", "restitution": 0.5})
    with pytest.raises(ConfigError, match=r"contact.restitution = 1.5"):
        parse({"model": "hertz_mindlin", "restitution": 1.5})
    # A film on another solid model takes that model's keys, and wet_friction for friction.
    cfg = parse({"model": "lubrication_rough", "solid": "hertz_mindlin", "restitution": 0.5,
                 "wet_friction": 0.2},
                materials=[{"name": "glass", "density": 2500.0, "youngs_modulus": 1e9,
                            "poisson_ratio": 0.3}], fluid={"viscosity": 1e-3, "density": 1e3})
    assert cfg.contact.solid == "hertz_mindlin" and cfg.materials[0].youngs_modulus == 1e9
    with pytest.raises(ConfigError, match=r"unknown key 'contact.collision_time'"):
        parse({"model": "lubrication_rough", "solid": "hertz_mindlin", "restitution": 0.5,
               "wet_friction": 0.2, "collision_time": 1e-4}, fluid={"viscosity": 1e-3,
                                                                   "density": 1e3})
    assert parse({"model": "lubrication_paper", "restitution": 0.5, "collision_time": 1e-4,
                  "wet_friction": 0.1}, fluid={"viscosity": 1e-3, "density": 1e3}
                 ).contact.solid == "kelvin_voigt"  # the default solid model


def test_a_film_model_without_a_fluid_is_refused_by_its_declaration():
    with pytest.raises(ConfigError, match="needs a \\[fluid\\] section"):
        parse({"model": "lubrication_rough", "solid": "hertz_mindlin", "restitution": 0.5,
               "wet_friction": 0.2})


def test_hertz_needs_the_material_moduli():
    from lubdem.builder import build

    cfg = parse({"model": "hertz_mindlin", "restitution": 0.5})
    with pytest.raises(ValueError, match="materials: 'glass' needs youngs_modulus"):
        build(cfg)
    with pytest.raises(ConfigError, match=r"materials\[0\].poisson_ratio = 0.7"):
        parse(materials=[{"name": "glass", "density": 2500.0, "poisson_ratio": 0.7}])


def test_torques_in_a_block_of_several_pair_types():
    """A block of pairs of two types takes the full law for each pair; its torques must use
    each pair's own lever arms (angular momentum is conserved through the collisions)."""
    import numpy as np

    from lubdem.materials import Material, build_tables
    from lubdem.simulation import RunState, Simulation, System
    from lubdem.state import ParticleState
    from lubdem.walls import Domain, Walls

    x = np.array([[0.0, 0, 0], [2.001e-3, 0.1e-3, 0], [-2.001e-3, -0.05e-3, 0.05e-3]])
    v = np.array([[0.0, 0, 0], [-0.1, 0, 0.02], [0.1, 0.01, 0]])
    p = ParticleState.create(x, 1e-3, 2500.0, v=v, omega=np.array([[10.0, 20, 30], [0, 0, 0],
                                                                   [-5.0, 0, 5]]))
    p.type[:] = [0, 0, 1]
    tables = build_tables([Material("a", 2500.0), Material("b", 2500.0)],
                          testing.kv_spec(0.5, friction=0.3))
    sim = Simulation(System(3, Domain(3), Walls(), tables, 1e-6, 3e-4), RunState.initial(p, 3e-4))

    def angular():
        return (p.mass[:, None] * np.cross(p.x, p.v)).sum(0) + (p.inertia[:, None] * p.omega).sum(0)

    p = sim.state.particles
    before = angular()
    omega0 = p.omega.copy()
    sim.run_steps(300)  # both contacts made and over (t_c = 100 steps)
    assert np.abs(sim.state.particles.omega - omega0).max() > 1.0 and sim.state.pairs.npairs == 2
    p = sim.state.particles
    assert np.abs(angular() - before).max() < 1e-12 * (p.mass[0] * 0.1 * 1e-3)
