"""Small builders for tests and examples: one or two spheres, optionally with one plane wall.

Public so that users writing their own contact models can reuse them in their tests.
"""

from __future__ import annotations

import numpy as np

from lubdem.materials import ContactSpec, Fluid, Material, build_tables
from lubdem.simulation import Gravity, RunState, Simulation, System
from lubdem.state import ParticleState
from lubdem.walls import Domain, Walls


def kv_spec(restitution=0.5, friction=0.5, collision_time=1e-4, **extra) -> ContactSpec:
    return ContactSpec("kelvin_voigt", dict(restitution=restitution, friction=friction,
                                            collision_time=collision_time, **extra))


def make_sim(x, v=None, *, radius=1e-3, density=2650.0, spec: ContactSpec | None = None,
             dt=1e-6, gravity=None, walls: Walls | None = None, omega=None,
             domain: Domain | None = None, skin=None, threads=1, fluid: Fluid | None = None,
             shell: float = 0.0) -> Simulation:
    """A simulation of spheres at ``x`` (n, dim) with one contact model for every pair;
    ``shell`` [m] is the particles' lubrication shell (walls have none)."""
    x = np.asarray(x, float)
    dim = x.shape[1]
    p = ParticleState.create(x, radius, density, v=v, omega=omega)
    walls = walls if walls is not None else Walls()
    types = [Material("grain", density, shell)] + ([Material("wall", 0.0)] if walls.count else [])
    walls.type[:] = len(types) - 1
    tables = build_tables(types, spec or kv_spec(), fluid=fluid)
    skin = skin if skin is not None else 0.3 * float(np.max(p.radius))
    providers = [Gravity(np.asarray(gravity, float))] if gravity is not None else []
    system = System(dim, domain or Domain(dim), walls, tables, dt, skin, threads, providers)
    return Simulation(system, RunState.initial(p, skin))


def floor(dim: int, height: float = 0.0, velocity=None) -> Walls:
    """A single horizontal wall (normal +y in 2D, +z in 3D) at ``height`` [m]."""
    w = Walls()
    n = np.zeros(dim)
    n[dim - 1] = 1.0
    w.add_plane(n * height, n, velocity=velocity if velocity is not None else np.zeros(dim),
                name="floor")
    return w


def run_until(sim: Simulation, condition, max_steps: int) -> int:
    for k in range(max_steps):
        if condition(sim):
            return k
        sim.step()
    raise RuntimeError(f"condition not met within {max_steps} steps")
