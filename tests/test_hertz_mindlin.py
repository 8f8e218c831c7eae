"""Hertz-Mindlin against the Hertz closed forms: contact time, peak force, restitution."""

import math

import numpy as np
import pytest

from lubdem.analysis.collision import CollisionMonitor
from lubdem.contact import hertz_mindlin as hm
from lubdem.materials import ContactSpec
from lubdem.testing import floor, make_sim

R, RHO = 1e-3, 2500.0  # [m], [kg/m^3]
E, NU = 1e8, 0.3  # [Pa], [-]
MATERIAL = {"youngs_modulus": E, "poisson_ratio": NU}
#: Hertz's contact time constant (x'' = -x^(3/2), integrated at rtol 1e-12: 2.86827)
T_CONST = 2.86827


def hertz(m_eff, r_eff, e_star, v):
    """(contact time [s], peak force [N]) of an elastic Hertz collision at speed v."""
    k = 4.0 / 3.0 * e_star * math.sqrt(r_eff)
    delta_max = (15 * m_eff * v**2 / (16 * e_star * math.sqrt(r_eff))) ** 0.4
    return T_CONST * (m_eff**2 / (r_eff * e_star**2 * v)) ** 0.2, k * delta_max**1.5


def collide(restitution, v, *, wall=False, dim=3, steps=1000, friction=0.3):
    mass = 4 / 3 * math.pi * R**3 * RHO
    m_eff, r_eff = (mass, R) if wall else (mass / 2, R / 2)
    e_star = 1 / ((1 - NU**2) / E * 2)
    t_c, f_max = hertz(m_eff, r_eff, e_star, v)
    spec = ContactSpec("hertz_mindlin", {"restitution": restitution, "friction": friction})
    if wall:
        x = np.zeros((1, dim))
        x[0, -1] = R + 1e-6
        vel = np.zeros((1, dim))
        vel[0, -1] = -v
        sim = make_sim(x, vel, radius=R, density=RHO, spec=spec, dt=t_c / steps,
                       walls=floor(dim), material=MATERIAL)
        mon = CollisionMonitor(sim, None, wall=0)
    else:
        x = np.zeros((2, dim))
        x[1, 0] = 2 * R + 1e-6
        vel = np.zeros((2, dim))
        vel[0, 0], vel[1, 0] = v / 2, -v / 2
        sim = make_sim(x, vel, radius=R, density=RHO, spec=spec, dt=t_c / steps,
                       material=MATERIAL)
        mon = CollisionMonitor(sim)
    sim.observers.append(mon)
    peak = 0.0
    while not mon.done:
        sim.step()
        peak = max(peak, float(np.abs(sim.state.particles.force).max()))
    return mon.summary(), t_c, f_max, peak


@pytest.mark.parametrize("wall,dim", [(False, 3), (True, 3), (False, 2)])
def test_elastic_collision_matches_hertz(wall, dim):
    s, t_c, f_max, peak = collide(1.0, 0.2, wall=wall, dim=dim)
    assert s["restitution"] == pytest.approx(1.0, abs=1e-4)
    assert s["contact_time"] == pytest.approx(t_c, rel=2e-3)
    assert peak == pytest.approx(f_max, rel=1e-4)


@pytest.mark.parametrize("e", [0.2, 0.5, 0.9])
def test_restitution_is_the_given_one_at_every_speed(e):
    """The damping of LIGGGHTS' hertz gives a speed-independent restitution; the model's
    closed form (hertz_mindlin.restitution, the dimensionless equation of motion) is e."""
    row = np.zeros(5)
    row[hm.DAMPING] = -2 * math.sqrt(5 / 6) * hm.beta(e)
    assert hm.restitution(row) == pytest.approx(e, abs=1e-6)
    for v in (0.01, 0.3):
        s, *_ = collide(e, v, steps=400)
        assert s["restitution"] == pytest.approx(e, abs=2e-3)


def test_restitution_converges_with_the_time_step():
    errors = [abs(collide(0.5, 0.1, steps=n)[0]["restitution"] - 0.5) for n in (50, 100, 200)]
    assert errors[2] < errors[1] < errors[0]
    assert errors[0] / errors[2] > 3.0  # at least first order


def test_a_stack_on_a_floor_settles_and_closes_its_budget():
    """Four spheres dropped as a column onto a floor under gravity, at the automatic time
    step a user gets (Hertz contact time at impact_speed / 50): they come to rest at the
    Hertz overlaps of their weights and the energy budget closes on the dissipation."""
    from lubdem.analysis.energy import energy_budget, energy_row
    from lubdem.materials import collision_time

    spec = ContactSpec("hertz_mindlin", {"restitution": 0.5, "friction": 0.3,
                                         "impact_speed": 0.1})
    x = np.array([[0.0, 0.0, R + 2e-5 + 2.02 * R * k] for k in range(4)])
    sim = make_sim(x, radius=R, density=RHO, spec=spec, dt=1.0, gravity=[0, 0, -9.81],
                   walls=floor(3), material=MATERIAL)
    mass = sim.state.particles.mass[0]
    sim.system.dt = collision_time(sim.system.tables, 0, 0, mass / 2, R / 2) / 50
    start = energy_row(sim)
    sim.run_steps(int(0.05 / sim.system.dt))
    p = sim.state.particles
    assert np.abs(p.v).max() < 1e-4  # at rest
    budget = energy_budget(start, energy_row(sim))
    lost = budget["dashpot_dissipation"] + budget["friction_dissipation"]
    assert lost > 0 and abs(budget["residual"]) < 1e-2 * lost
    # The bottom contact carries four weights: Hertz's overlap (3 F / (4 E* sqrt(R)))^(2/3).
    e_star = 1 / ((1 - NU**2) / E * 2)
    delta = (3 * 4 * mass * 9.81 / (4 * e_star * math.sqrt(R))) ** (2 / 3)
    assert R - p.x[0, 2] == pytest.approx(delta, rel=2e-2)
