"""Grid-free fluid forces: buoyancy and Schiller-Naumann drag (physics.md sec. 5 and 7)."""

import copy
import math

import numpy as np
import pytest

from lubdem.builder import build
from lubdem.config import parse_config
from lubdem.coupling import StillFluid, terminal_velocity
from lubdem.coupling.still_fluid import add_still_fluid_forces, schiller_naumann_cd
from lubdem.simulation import Simulation

G = np.array([0.0, 0.0, -9.81])
D, RHO_P, RHO_F = 2e-3, 2650.0, 1000.0

GRAIN = {
    "run": {"duration": 1.0, "dt": 1e-4},
    "materials": [{"name": "sand", "density": RHO_P, "lubrication_shell": 2e-5},
                  {"name": "wall"}],
    "fluid": {"viscosity": 1e-3, "density": RHO_F},
    "contact": {"model": "lubrication_rough", "restitution": 0.5, "collision_time": 1e-4,
                "wet_friction": 0.1},
    "particles": [{"material": "sand", "layout": "list", "radius": D / 2,
                   "positions": [[0.0, 0.0, 0.0]]}],
}


@pytest.mark.parametrize("mu,expect", [(0.001, 0.2835), (0.01, 0.1435), (0.025, 0.0907)])
def test_terminal_settling_velocity_without_a_grid(mu, expect):
    cfg = copy.deepcopy(GRAIN)
    cfg["fluid"]["viscosity"] = mu
    system, state = build(parse_config(cfg))
    sim = Simulation(system, state)
    sim.run_steps(int(1.0 / sim.system.dt))
    u = -state.particles.v[0, 2]
    assert u == pytest.approx(expect, rel=0.01)  # physics.md sec. 7, 4 digits
    assert u == pytest.approx(terminal_velocity(D, RHO_P, RHO_F, mu), rel=1e-4)


def test_single_particle_drag_equals_cd_area_dynamic_pressure():
    for v in (np.array([[0.03, -0.04, 0.12]]), np.array([[3.0, -4.0, 12.0]])):
        force = np.zeros((1, 3))
        add_still_fluid_forces(force, v, np.array([D / 2]), G, RHO_F, 1e-3, False, True, 0.0)
        speed = np.linalg.norm(v)
        cd = schiller_naumann_cd(RHO_F * speed * D / 1e-3)
        expect = -cd * (math.pi * D**2 / 4) * 0.5 * RHO_F * speed * v[0]
        np.testing.assert_allclose(force[0], expect, rtol=1e-14)
    assert RHO_F * speed * D / 1e-3 > 1000  # the second speed is in the Newton regime
    force = np.zeros((1, 3))
    add_still_fluid_forces(force, np.zeros((1, 3)), np.array([D / 2]), G, RHO_F, 1e-3, False,
                           True, 0.0)
    assert np.array_equal(force, np.zeros((1, 3)))  # at rest: no drag (and no 0/0)
    assert schiller_naumann_cd(2000.0) == 0.44
    assert schiller_naumann_cd(1.0) == pytest.approx(24 * 1.15)


def test_buoyancy_is_the_displaced_weight():
    class P:
        radius = np.array([D / 2])

    force = np.zeros((1, 3))
    StillFluid(RHO_F, 1e-3, G, drag=True).add(P, np.zeros((1, 3)), None, 0.0, force, None)
    np.testing.assert_allclose(force[0], -RHO_F * math.pi * D**3 / 6 * G, rtol=1e-15)


def test_sphere_released_at_rest_on_a_wall_in_fluid_stays_at_rest():
    cfg = copy.deepcopy(GRAIN)
    cfg["run"].pop("dt")
    cfg["walls"] = [{"kind": "plane", "point": [0, 0, 0], "normal": [0, 0, 1],
                     "material": "wall"}]
    cfg["particles"][0]["positions"] = [[0.0, 0.0, D / 2]]
    system, state = build(parse_config(cfg))
    sim = Simulation(system, state)
    p = state.particles
    top = 0.0
    for _ in range(20000):
        sim.step()
        top = max(top, abs(p.v[0, 2]))
    m_b = (RHO_P - RHO_F) * math.pi * D**3 / 6  # buoyant mass
    k = (math.pi**2 + math.log(0.5) ** 2) / 1e-4**2 * p.mass[0]
    delta = m_b * 9.81 / k  # static overlap under the buoyant weight
    # It only sinks into that overlap: no faster than a spring released from it, no drift.
    assert top < delta * math.sqrt(k / p.mass[0])
    assert abs(p.v[0, 2]) < 1e-9
    assert D / 2 - p.x[0, 2] == pytest.approx(delta, rel=1e-6)


def test_added_mass_slows_the_acceleration_but_not_the_buoyant_weight():
    """Released from rest without drag: (m + C_a rho_f V) dv/dt = (rho_p - rho_f) V g."""
    from lubdem.config import parse_config
    from lubdem.builder import build_simulation

    rho_p, rho_f, ca = 2650.0, 1000.0, 0.5
    cfg = parse_config({
        "run": {"duration": 1e-3, "dt": 1e-5},
        "materials": [{"name": "sand", "density": rho_p}],
        "fluid": {"viscosity": 1e-3, "density": rho_f, "drag": False, "added_mass": ca},
        "contact": {"model": "kelvin_voigt", "restitution": 0.5, "stiffness": 1e3,
                    "friction": 0.5},
        "particles": [{"material": "sand", "layout": "list", "radius": 1e-3,
                       "positions": [[0.0, 0.0, 0.0]]}],
    })
    sim = build_simulation(cfg)
    sim.run_steps(100)
    expect = -9.81 * (rho_p - rho_f) / (rho_p + ca * rho_f) * sim.state.time
    assert sim.state.particles.v[0, 2] == pytest.approx(expect, rel=1e-12)


@pytest.mark.parametrize("added_mass", [0.0, 0.5])
def test_the_fluid_at_rest_books_its_work(added_mass):
    """A grain released from rest settles to its terminal speed (0.5 s in water, dt = 1e-4
    s): kinetic plus potential energy change by exactly the drag's and buoyancy's booked
    work, to rounding against the drag's (booked at the velocities after each kick)."""
    from lubdem.analysis.energy import energy_budget, energy_row

    cfg = copy.deepcopy(GRAIN)
    cfg["fluid"]["added_mass"] = added_mass
    system, state = build(parse_config(cfg))
    sim = Simulation(system, state)
    start = energy_row(sim)
    sim.run_steps(5000)
    budget = energy_budget(start, energy_row(sim))
    assert budget["drag_work"] < -1e-6  # the drag took most of the potential energy
    assert budget["pressure_work"] == pytest.approx(
        (1 + added_mass) * RHO_F * math.pi * D**3 / 6 * 9.81 * state.particles.x[0, 2],
        rel=1e-6)  # buoyancy's work: the displaced (and added) weight times the drop
    assert budget["smallest_dissipation_term"] == "drag_work"
    assert abs(budget["residual_over_smallest_dissipation"]) < 1e-4
