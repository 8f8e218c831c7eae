"""The energy bookkeeping closes: kinetic + potential + elastic + dissipated stays constant."""

import numpy as np
import pytest

from lubdem.analysis.energy import energy_row
from lubdem.testing import kv_spec, make_sim
from lubdem.walls import Walls


def box_of_grains(n, friction, seed=1):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(1e-3, 9e-3, n), rng.uniform(1e-3, 9e-3, n),
                         1.2e-3 + 2.5e-3 * np.arange(n) / 4])
    walls = Walls()
    walls.add_box([0, 0, 0], [0.01, 0.01, 0.2], dim=3)
    spec = kv_spec(0.5, friction=friction, collision_time=5e-5, tangential_damping_ratio=0.2)
    return make_sim(x, rng.normal(0, 0.05, (n, 3)), spec=spec, dt=1e-6,
                    gravity=[0, 0, -9.81], walls=walls)


def budget_error(sim, steps):
    def total(r):
        return (r["kinetic_energy"] + r["rotational_energy"] + r["potential_energy"]
                + r["elastic_energy"] + r["dashpot_dissipation"] + r["friction_dissipation"])

    e0 = total(energy_row(sim))
    sim.run_steps(steps)
    r = energy_row(sim)
    dissipated = r["dashpot_dissipation"] + r["friction_dissipation"]
    assert r["friction_dissipation"] > 0.05 * dissipated  # friction really matters here
    return abs(total(r) - e0) / dissipated


def test_energy_budget_closes_with_friction():
    assert budget_error(box_of_grains(40, 0.5), 20000) < 0.01


@pytest.mark.slow
def test_energy_budget_closes_while_a_bed_settles():
    assert budget_error(box_of_grains(150, 0.5), 120000) < 0.01


@pytest.mark.slow  # compiles a contact loop variant of its own (110 s on the 2-core machine)
def test_energy_bookkeeping_off_changes_nothing_but_the_energies():
    a, b = box_of_grains(30, 0.5), box_of_grains(30, 0.5)
    b.system.track_energy = False
    b._alloc()
    a.run_steps(3000)
    b.run_steps(3000)
    assert np.array_equal(a.state.particles.x, b.state.particles.x)
    assert np.array_equal(a.state.particles.v, b.state.particles.v)
    assert np.isnan(b.diagnostics["elastic_energy"])
    assert np.isnan(b.state.energy["friction_dissipation"])
    assert a.state.energy["friction_dissipation"] > 0


def test_film_loss_is_exact_when_the_film_relaxes_within_a_step():
    """A grain stopped on a wall by a 0.025 Pa s film with dt = 50 us: near h_min the film's
    relaxation time m / c is 24 us, shorter than dt. The film loss is booked after the kick
    (lubdem.film): the budget closes within 0.5 % of the impact energy (measured
    0.08 %; booking the impulse times the predictor velocity left 27 %)."""
    from lubdem.analysis.energy import energy_row
    from lubdem.builder import build_simulation
    from lubdem.config import parse_config

    cfg = parse_config({
        "run": {"dim": 2, "duration": 0.1, "dt": 5e-5},
        "materials": [{"name": "sand", "density": 2650.0}, {"name": "bed"}],
        "fluid": {"viscosity": 0.025, "density": 1000.0, "drag": False, "buoyancy": False},
        "contact": {"model": "lubrication_rough", "restitution": 0.5,
                    "collision_time": 1e-3, "wet_friction": 0.4},
        "walls": [{"kind": "plane", "point": [0, 0], "normal": [0, 1], "material": "bed"}],
        "particles": [{"material": "sand", "layout": "list", "radius": 1e-3,
                       "positions": [[0.0, 0.0013]], "velocities": [[0.0, -0.3]]}],
    })
    sim = build_simulation(cfg)

    def total(r):
        return (r["kinetic_energy"] + r["rotational_energy"] + r["potential_energy"]
                + r["elastic_energy"] + r["lubrication_dissipation"]
                + r["dashpot_dissipation"] + r["friction_dissipation"])

    r0 = energy_row(sim)
    sim.run_steps(1000)
    r = energy_row(sim)
    assert r["kinetic_energy"] < 1e-20  # stuck: the St = 7 impact does not rebound
    assert abs(total(r) - total(r0)) < 5e-3 * r0["kinetic_energy"]
