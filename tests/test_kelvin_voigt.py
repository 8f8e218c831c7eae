"""Kelvin-Voigt collisions against their closed forms (integrator: velocity Verlet with a
velocity predictor, see lubdem.integrate)."""

import math

import numpy as np
import pytest

from lubdem.analysis.collision import CollisionMonitor
from lubdem.contact import kelvin_voigt
from lubdem.testing import floor, kv_spec, make_sim

T_C = 1e-4  # collision time [s]


def collide(dim, e_d, steps_per_contact, gap=1.37e-5, wall=False, v0=0.2):
    dt = T_C / steps_per_contact
    if wall:
        x = np.zeros((1, dim))
        x[0, -1] = 1e-3 + gap
        v = np.zeros((1, dim))
        v[0, -1] = -v0
        sim = make_sim(x, v, spec=kv_spec(e_d), dt=dt, walls=floor(dim))
        mon = CollisionMonitor(sim, pair=None, wall=0)
    else:
        x = np.zeros((2, dim))
        x[1, 0] = 2e-3 + gap
        v = np.zeros((2, dim))
        v[0, 0], v[1, 0] = v0 / 2, -v0 / 2
        sim = make_sim(x, v, spec=kv_spec(e_d), dt=dt)
        mon = CollisionMonitor(sim)
    sim.observers.append(mon)
    while not mon.done:
        sim.step()
    sim.step()
    return sim, mon


@pytest.mark.parametrize("e_d", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("wall", [False, True])
def test_restitution_and_contact_time_at_200_steps(e_d, wall):
    sim, mon = collide(3, e_d, 200, wall=wall)
    p = sim.state.particles
    # Restitution from the velocities long after contact (the real outcome of the trajectory).
    if wall:
        e = p.v[0, -1] / 0.2
    else:
        e = -(p.v[0, 0] - p.v[1, 0]) / 0.2
    assert abs(e / e_d - 1) < 5e-3
    assert abs(mon.summary()["restitution"] / e_d - 1) < 5e-3
    assert abs(mon.summary()["contact_time"] / T_C - 1) < 1e-2


def test_restitution_converges_second_order():
    errs = [abs(-collide(3, 0.5, s)[1].summary()["restitution"] / -0.5 - 1) for s in (50, 100)]
    assert errs[1] < errs[0] / 3  # second order would give a factor 4


def test_damping_ratio_closed_form():
    for e in (0.05, 0.5, 0.97):
        z = kelvin_voigt.damping_ratio(e)
        assert math.exp(-z * math.pi / math.sqrt(1 - z * z)) == pytest.approx(e, rel=1e-12)


def test_undamped_collision_conserves_energy_and_momentum():
    sim, mon = collide(3, 1.0, 2000, v0=0.3)
    p = sim.state.particles
    m = p.mass
    e0 = 0.5 * m[0] * 0.15**2 * 2
    e1 = 0.5 * np.sum(m * np.sum(p.v**2, axis=1))
    assert abs(e1 / e0 - 1) < 1e-6
    mom = np.sum(m[:, None] * p.v, axis=0)
    assert np.all(np.abs(mom) <= 1e-12 * m[0] * 0.15)


def test_oblique_frictionless_elastic_collision_conserves_energy():
    x = np.array([[0.0, 0.0, 0.0], [2.01e-3, 1.0e-3, 0.2e-3]])
    v = np.array([[0.2, 0.0, 0.0], [-0.1, 0.0, 0.05]])
    sim = make_sim(x, v, spec=kv_spec(1.0, friction=0.0), dt=T_C / 2000)
    p = sim.state.particles
    e0 = 0.5 * np.sum(p.mass * np.sum(p.v**2, axis=1))
    p0 = p.momentum().copy()
    sim.run_steps(40000)
    assert sim.state.pairs.hist[: sim.state.pairs.npairs].any() == False  # noqa: E712 separated
    e1 = 0.5 * np.sum(p.mass * np.sum(p.v**2, axis=1))
    assert abs(e1 / e0 - 1) < 1e-6
    assert np.allclose(p.momentum(), p0, rtol=0, atol=1e-12 * np.abs(p0).max())


def test_head_on_collision_same_in_2d_and_3d():
    s2, m2 = collide(2, 0.5, 200)
    s3, m3 = collide(3, 0.5, 200)
    a, b = m2.summary(), m3.summary()
    for key in ("restitution", "contact_time", "max_overlap"):
        assert a[key] == pytest.approx(b[key], rel=1e-12)
    assert np.allclose(s2.state.particles.v, s3.state.particles.v[:, :2], rtol=1e-12, atol=0)
