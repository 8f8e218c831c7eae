"""Pair history: survives rebuilds and removals, rotates with the contact, vanishes on separation."""

import math

import numpy as np

from lubdem.testing import floor, kv_spec, make_sim
from lubdem.walls import Walls


def pile(seed=3, n=40):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(1e-3, 9e-3, n), rng.uniform(1e-3, 9e-3, n),
                         1.2e-3 + 2.5e-3 * np.arange(n) / 4])
    walls = Walls()
    walls.add_box([0, 0, 0], [0.01, 0.01, 0.1], dim=3)
    v = rng.normal(0, 0.05, (n, 3))
    return make_sim(x, v, spec=kv_spec(0.5, friction=0.5, collision_time=5e-5), dt=5e-7,
                    gravity=[0, 0, -9.81], walls=walls)


def step_with_forced_rebuilds(a, b, steps=3000, every=7):
    """Step a and b alike, b also rebuilding its lists every ``every`` steps."""
    for k in range(steps):
        a.step()
        b.step()
        if k % every == 0:
            b.rebuild_neighbors()
    assert b.state.pairs.builds > a.state.pairs.builds + 100


def test_forced_rebuilds_leave_trajectory_bitwise_unchanged():
    a, b = pile(), pile()
    step_with_forced_rebuilds(a, b)
    assert np.count_nonzero(a.state.pairs.hist[:, :3]) > 0  # tangential springs were active
    pa, pb = a.state.particles, b.state.particles
    assert np.array_equal(pa.x, pb.x) and np.array_equal(pa.v, pb.v)
    assert np.array_equal(pa.omega, pb.omega)


def test_removal_of_a_particle_keeps_contact_history_by_id():
    def build():
        x = np.array([[0.05, 0.0, 0.0], [0.0, 0.0, 0.0], [1.99e-3, 0.0, 0.0]])
        v = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.01, 0.02, 0.0]])
        return make_sim(x, v, spec=kv_spec(0.5, friction=0.5), dt=1e-6)

    a, b = build(), build()
    for k in range(300):
        a.step()
        b.step()
        if k == 40:
            assert np.any(b.state.pairs.hist != 0)
            b.remove_particles(np.array([True, False, False]))
    assert b.state.particles.n == 2
    assert np.array_equal(b.state.particles.id, [1, 2])
    assert np.array_equal(a.state.particles.x[1:], b.state.particles.x)
    assert np.array_equal(a.state.particles.v[1:], b.state.particles.v)


def test_rigidly_rotating_contact_keeps_tangential_spring():
    sim = make_sim([[0.0, 0.0, 0.0], [1.999e-3, 0.0, 0.0]], spec=kv_spec(0.5, friction=10.0),
                   dt=1e-6)
    s = sim.state
    s.pairs.hist[0, :3] = [0.0, 3e-7, 4e-7]  # a tangential spring, |xi| = 5e-7 m
    axis = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
    rate = 2000.0  # [rad/s]
    x0 = s.particles.x.copy()
    for k in range(1, 600):
        ang = rate * k * sim.system.dt
        kx = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rot = np.eye(3) + math.sin(ang) * kx + (1 - math.cos(ang)) * kx @ kx
        x = x0 @ rot.T
        s.particles.x[:] = x
        s.time = k * sim.system.dt
        w = np.tile(rate * axis, (2, 1))
        v = np.cross(w, x)
        sim.compute_forces(v, w)
        xi = s.pairs.hist[0, :3]
        n = (x[1] - x[0]) / np.linalg.norm(x[1] - x[0])
        assert abs(np.linalg.norm(xi) / 5e-7 - 1) < 1e-12
        assert abs(xi @ n) < 1e-12 * 5e-7
    assert ang > 1.0  # rotated by more than a radian


def test_history_is_zero_after_separation():
    x = np.array([[0.0, 0.0, 1.05e-3], [2.02e-3, 0.1e-3, 1.3e-3]])
    v = np.array([[0.05, 0.0, -0.1], [-0.1, 0.02, 0.05]])
    sim = make_sim(x, v, spec=kv_spec(0.5, friction=0.5), dt=1e-6, walls=floor(3),
                   omega=[[0, 0, 50.0], [10.0, 0, 0]])
    seen_pair = seen_wall = False
    for _ in range(3000):
        sim.step()
        seen_pair |= bool(np.any(sim.state.pairs.hist != 0))
        seen_wall |= bool(np.any(sim.state.pairs.wall_hist != 0))
    assert seen_pair and seen_wall
    p = sim.state.particles
    assert np.all(p.x[:, 2] > 1.01e-3) and np.linalg.norm(p.x[1] - p.x[0]) > 2.01e-3
    assert not np.any(sim.state.pairs.hist)
    assert not np.any(sim.state.pairs.wall_hist)
