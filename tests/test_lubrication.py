"""Lubricated collisions against the closed forms of physics.md sec. 3 (no body forces)."""

import math

import numpy as np
import pytest

from lubdem.materials import ContactSpec, Fluid
from lubdem.testing import floor, make_sim

R = 4e-4  # sphere radius [m]
RHO = 7800.0  # [kg/m^3]
MASS = 4.0 / 3.0 * math.pi * R**3 * RHO
E_D = 0.97  # dry restitution
RATIO = 100.0  # h0 / h_min
EPS = 1e-3  # h_min / R*
H0 = RATIO * EPS * R  # shell gap [m]
T_C = 1e-5  # collision time [s]


def spec(model, **extra):
    return ContactSpec(model, dict(restitution=E_D, collision_time=T_C, wet_friction=0.1,
                                   **extra))


def viscosity_for(stokes, v0, m_eff=MASS, r_eff=R):
    return m_eff * v0 / (6.0 * math.pi * r_eff**2 * stokes)


def wall_collision(model, stokes, v0=0.1, steps_per_contact=50, max_time=None, **extra):
    """Sphere launched at v0 from just outside its shell towards a wall: (sim, h(t), v(t))."""
    mu = viscosity_for(stokes, v0)
    x = np.array([[0.0, 0.0, R + H0 * 1.001]])
    v = np.array([[0.0, 0.0, -v0]])
    sim = make_sim(x, v, radius=R, density=RHO, spec=spec(model, **extra),
                   dt=T_C / steps_per_contact, walls=floor(3), fluid=Fluid(mu, 1000.0),
                   shell=H0)
    p = sim.state.particles
    gaps, speeds = [], []
    t_end = max_time if max_time is not None else 20 * H0 / v0
    for _ in range(int(t_end / sim.system.dt)):
        sim.step()
        gaps.append(p.x[0, 2] - R)
        speeds.append(-p.v[0, 2])
        if gaps[-1] > H0 * 1.01 and speeds[-1] < 0:  # left the shell on the rebound
            break
    return sim, np.array(gaps), np.array(speeds)


def restitution(model, stokes, **kw):
    sim, h, v = wall_collision(model, stokes, **kw)
    if h[-1] <= H0:
        return 0.0  # stuck in the film
    return -v[-1] / kw.get("v0", 0.1)


def closed_form(model, stokes):
    L = math.log(RATIO) + (1.0 if model == "lubrication_rough" else 0.0)
    return E_D - (1.0 + E_D) * L / stokes


@pytest.mark.parametrize("model", ["lubrication_paper", "lubrication_rough"])
def test_approach_follows_the_log_law(model):
    stokes = 50.0
    sim, h, v = wall_collision(model, stokes)
    band = (h < H0) & (h > 1.5 * EPS * R) & (v > 0)
    assert band.sum() > 100
    expect = 0.1 * (1.0 - np.log(H0 / h[band]) / stokes)
    assert np.max(np.abs(v[band] / expect - 1.0)) < 5e-3


@pytest.mark.parametrize("steps", [20, pytest.param(200, marks=pytest.mark.slow)])  # (200: 20 s)
def test_unregularised_film_stops_at_h0_exp_minus_st(steps):
    stokes = 3.0
    sim, h, v = wall_collision("lubrication_paper", stokes, cutoff_ratio=0.0,
                               steps_per_contact=steps, max_time=40 * H0 / 0.1)
    assert h.min() > 0.0
    assert h[-1] == pytest.approx(H0 * math.exp(-stokes), rel=0.01)


@pytest.mark.parametrize("model", ["lubrication_paper", "lubrication_rough"])
@pytest.mark.parametrize("stokes", [20.0, 50.0, 150.0, 500.0])
def test_restitution_matches_closed_form(model, stokes):
    assert restitution(model, stokes) == pytest.approx(closed_form(model, stokes), rel=0.01)


@pytest.mark.parametrize("model", ["lubrication_paper", "lubrication_rough"])
def test_no_rebound_below_critical_stokes(model):
    L = math.log(RATIO) + (1.0 if model == "lubrication_rough" else 0.0)
    stokes_c = L * (1.0 + E_D) / E_D
    assert restitution(model, 1.05 * stokes_c) > 0.0
    sim, h, v = wall_collision(model, 0.9 * stokes_c, max_time=60 * H0 / 0.1)
    assert h[-1] < H0 and abs(v[-1]) < 1e-3 * 0.1


def test_restitution_independent_of_speed_at_fixed_stokes():
    e = [restitution("lubrication_rough", 50.0, v0=v0) for v0 in (0.03, 0.1, 0.5)]
    assert max(e) - min(e) < 2e-3


def test_halving_dt_changes_restitution_by_less_than_one_percent():
    e1 = restitution("lubrication_rough", 50.0, steps_per_contact=50)
    e2 = restitution("lubrication_rough", 50.0, steps_per_contact=100)
    assert abs(e2 / e1 - 1.0) < 0.01


def test_pair_and_wall_agree_in_reduced_quantities():
    stokes, v0 = 50.0, 0.1
    e_wall = restitution("lubrication_rough", stokes, v0=v0)
    # Two spheres of radius 2R and a quarter of the density: R* = R and m* = MASS.
    r2, rho2 = 2 * R, RHO / 4
    mu = viscosity_for(stokes, v0)
    x = np.array([[0.0, 0.0, 0.0], [2 * r2 + H0 * 1.001, 0.0, 0.0]])
    v = np.array([[v0 / 2, 0.0, 0.0], [-v0 / 2, 0.0, 0.0]])
    sim = make_sim(x, v, radius=r2, density=rho2, spec=spec("lubrication_rough"),
                   dt=T_C / 50, fluid=Fluid(mu, 1000.0), shell=H0 / 2)
    p = sim.state.particles
    for _ in range(int(20 * H0 / v0 / sim.system.dt)):
        sim.step()
        if p.x[1, 0] - p.x[0, 0] - 2 * r2 > H0 * 1.01:
            break
    e_pair = (p.v[1, 0] - p.v[0, 0]) / v0
    assert e_pair == pytest.approx(e_wall, rel=2e-3)


def film_force(gap, v0, dt):
    """Force [N] on the first of two spheres a gap [m] apart, approaching at v0 [m/s], from
    the first evaluation (no other force acts): the film pass over the drift to h - v0 dt."""
    x = np.array([[0.0, 0.0, 0.0], [2 * R + gap, 0.0, 0.0]])
    v = np.array([[0.5 * v0, 0.0, 0.0], [-0.5 * v0, 0.0, 0.0]])
    sim = make_sim(x, v, radius=R, density=RHO, spec=spec("lubrication_rough"), dt=dt,
                   fluid=Fluid(1e-3, 1000.0), shell=0.5 * H0)
    return sim.state.particles.force[0, 0]


def test_the_film_acts_over_the_part_of_the_drift_inside_the_shells():
    """A pair just beyond its shells (h = 1.0001 h_0) feels nothing while its drift over the
    step stays outside; a drift that enters them gets the exact impulse of the part inside,
    C ln(h_0 / h_end) (the film barely slows this drift, c dt / (m* h_0) < 1e-6, so
    h_end = h - v0 dt); inside, the film pushes i back."""
    r_eff, m_eff = R / 2, MASS / 2
    c = 6 * math.pi * 1e-3 * r_eff**2
    assert film_force(1.0001 * H0, 1e-3, 2e-9) == 0.0
    dt = 0.01 * H0 / 10.0  # drift 0.01 h_0 at 10 m/s
    assert c * dt / (m_eff * H0) < 1e-6
    h_end = 1.0001 * H0 - 0.01 * H0
    expect = -c * math.log(H0 / h_end) / dt
    assert film_force(1.0001 * H0, 10.0, dt) == pytest.approx(expect, rel=1e-5)
    assert film_force(0.9999 * H0, 1e-3, 2e-9) < 0.0
