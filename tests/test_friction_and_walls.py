"""Tangential contact, walls and body forces against analytic results."""

import math

import numpy as np
import pytest

from lubdem.testing import floor, kv_spec, make_sim

R = 1e-3
G = 9.81


def resting_sphere(dim, v=None, gravity=None, friction=0.3, walls=None, omega=None, dt=2e-6,
                   e_d=0.5, **kw):
    g = gravity if gravity is not None else [0.0] * (dim - 1) + [-G]
    x = np.zeros((1, dim))
    x[0, -1] = R
    return make_sim(x, v, spec=kv_spec(e_d, friction=friction, collision_time=1e-4, **kw),
                    dt=dt, gravity=g, walls=walls or floor(dim), omega=omega)


@pytest.mark.parametrize("dim", [2, 3])
def test_sliding_sphere_ends_rolling_at_five_sevenths(dim):
    v0 = 0.2
    v = np.zeros((1, dim))
    v[0, 0] = v0
    sim = resting_sphere(dim, v=v, friction=0.3, tangential_damping_ratio=0.5)
    p = sim.state.particles
    # Sliding phase lasts (2/7) v0 / (mu g) = 19 ms: decelerates at mu g.
    sim.run_steps(2500)  # 5 ms
    a = (p.v[0, 0] - v0) / sim.state.time
    assert a == pytest.approx(-0.3 * G, rel=0.02)
    sim.run_steps(int(0.04 / sim.system.dt))
    assert p.v[0, 0] == pytest.approx(5 / 7 * v0, rel=0.01)
    assert p.omega[0, 2 if dim == 2 else 1] * (-1 if dim == 2 else 1) * R == pytest.approx(
        p.v[0, 0], rel=0.01)


@pytest.mark.parametrize("dim", [2, 3])
def test_rolling_down_incline(dim):
    theta = math.radians(20.0)
    g = np.zeros(dim)
    g[0], g[-1] = G * math.sin(theta), -G * math.cos(theta)
    sim = resting_sphere(dim, gravity=g, friction=0.5, tangential_damping_ratio=0.5)
    p = sim.state.particles
    sim.run_steps(5000)  # let the contact settle
    t0, v0 = sim.state.time, p.v[0, 0]
    sim.run_steps(20000)
    a = (p.v[0, 0] - v0) / (sim.state.time - t0)
    assert a == pytest.approx(5 / 7 * G * math.sin(theta), rel=0.01)


def test_free_fall_is_exact():
    x0 = np.array([[0.0, 0.0, 1.0]])
    v0 = np.array([[0.1, 0.0, 0.5]])
    sim = make_sim(x0, v0, gravity=[0.0, 0.0, -G], dt=1e-4)
    sim.run_steps(1000)
    t = sim.state.time
    expect = x0[0] + v0[0] * t + 0.5 * np.array([0, 0, -G]) * t**2
    assert np.allclose(sim.state.particles.x[0], expect, rtol=1e-12, atol=1e-12)
    assert sim.state.particles.v[0, 2] == pytest.approx(0.5 - G * t, rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_sphere_resting_on_wall_has_static_overlap(dim):
    sim = resting_sphere(dim, e_d=0.3)
    sim.run_steps(20000)
    p = sim.state.particles
    k = (math.pi**2 + math.log(0.3) ** 2) / 1e-4**2 * p.mass[0]
    delta = p.mass[0] * G / k
    assert p.x[0, -1] == pytest.approx(R - delta, rel=1e-9)
    assert abs(p.v[0, -1]) < 1e-9


def test_wall_moving_along_its_normal_carries_a_resting_sphere():
    u = 0.05
    sim = resting_sphere(3, walls=floor(3, velocity=[0.0, 0.0, u]), e_d=0.3)
    sim.run_steps(20000)
    p = sim.state.particles
    assert p.v[0, 2] == pytest.approx(u, rel=1e-6)
    wall_z = u * sim.state.time
    k = (math.pi**2 + math.log(0.3) ** 2) / 1e-4**2 * p.mass[0]
    assert p.x[0, 2] - wall_z == pytest.approx(R - p.mass[0] * G / k, rel=1e-6)


def test_conveyor_wall_accelerates_sphere_to_two_sevenths():
    u = 0.1
    sim = resting_sphere(3, walls=floor(3, velocity=[u, 0.0, 0.0]), friction=0.3,
                         tangential_damping_ratio=0.5)
    sim.run_steps(int(0.03 / sim.system.dt))
    assert sim.state.particles.v[0, 0] == pytest.approx(2 / 7 * u, rel=0.01)
