"""Small builders for tests and examples, and the generic checks every contact model passes.

Public so that users writing their own contact models can reuse them in their tests:
``check_model(model)`` runs every check below on a ``lubdem.contact.ContactModel`` (lubdem's
own test suite runs it on every registered model).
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
             shell: float = 0.0, material: dict | None = None) -> Simulation:
    """A simulation of spheres at ``x`` (n, dim) with one contact model for every pair;
    ``shell`` [m] is the particles' lubrication shell (walls have none); ``material`` the
    models' material parameters of grains and walls alike (e.g. ``youngs_modulus``)."""
    x = np.asarray(x, float)
    dim = x.shape[1]
    p = ParticleState.create(x, radius, density, v=v, omega=omega)
    walls = walls if walls is not None else Walls()
    props = dict(material or {})
    types = [Material("grain", density, shell, props)] + (
        [Material("wall", 0.0, 0.0, props)] if walls.count else [])
    walls.type[:] = len(types) - 1
    tables = build_tables(types, spec or kv_spec(), fluid=fluid,
                          used_by={"grain": "particles", "wall": "walls"})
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


def placement_reference(radii, lo, hi, rng: np.random.Generator,
                        max_tries: int = 2000) -> np.ndarray:
    """Random sequential addition checking each trial centre against every sphere placed so
    far: what ``placement.random_positions`` must give, to the bit, from the same draws."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    out = np.zeros((radii.size, lo.size))
    for k, r in enumerate(radii):
        for _ in range(max_tries):
            p = rng.uniform(lo + r, hi - r)
            if np.all(np.sum((out[:k] - p) ** 2, axis=1) >= (radii[:k] + r) ** 2):
                out[k] = p
                break
        else:
            raise ValueError(f"no room for sphere {k + 1} of {radii.size}")
    return out


def run_until(sim: Simulation, condition, max_steps: int) -> int:
    for k in range(max_steps):
        if condition(sim):
            return k
        sim.step()
    raise RuntimeError(f"condition not met within {max_steps} steps")


# -- generic checks of a contact model ---------------------------------------------------------
#: Stated tolerances of the checks (the same for every model).
#: |energy budget residual| / initial kinetic energy over a collision at dt = t_c / 100 (the
#: velocity-Verlet budget errs at O(dt^2) per contact)
ENERGY_TOLERANCE = 1e-3
#: ... and over the term the collision tests (the dashpot dry, the film wet)
ENERGY_TERM_TOLERANCE = 1e-2
#: |net force| / largest contact force, and the same for the torque about the origin
NEWTON_TOLERANCE = 1e-12
#: compiled against NUMBA_DISABLE_JIT: relative difference of positions, velocities, forces
NOJIT_RTOL = 1e-12
#: drop test: restitution against the closed forms (dry, and wet at St = 5 St_c); gravity acts
#: during the contact and the film, which the closed forms leave out
DROP_TOLERANCE = 0.02

_FLUID = Fluid(1e-3, 1000.0)  # water [Pa s], [kg/m^3]
_R = 1e-3  # sphere radius of the checks [m]


def example_spec(model, film: str | None = None) -> ContactSpec:
    """The model's ``example`` values as a spec; with ``film``, that film on it."""
    values = dict(model.example)
    if film is None:
        return ContactSpec(model.name, values)
    if model.friction_key:  # a film's friction is the wet one
        values["wet_friction"] = values.pop(model.friction_key, 0.3)
    return ContactSpec(film, {**values, "solid": model.name})


def collision(model, *, film: str | None = None, dim: int = 3, oblique: bool = True,
              steps_per_collision: float = 100.0) -> Simulation:
    """Two spheres (r = 1 mm, 2650 kg/m^3) approaching at 0.1 m/s each, spinning and
    off-centre when ``oblique``, with the model's example values (in water with ``film`` on
    the model); dt = the model's own collision time / ``steps_per_collision``."""
    from lubdem.materials import collision_time

    spec = example_spec(model, film)
    wet = bool(film) or model.wet
    shell = 0.1 * _R if wet else 0.0
    fluid = _FLUID if wet else None
    tables = build_tables([Material("grain", 2650.0, shell, dict(model.example_material))],
                          spec, fluid=fluid)
    mass = 4.0 / 3.0 * np.pi * _R**3 * 2650.0
    dt = collision_time(tables, 0, 0, mass / 2, _R / 2) / steps_per_collision
    x = np.zeros((2, dim))
    x[1, 0] = 2 * _R + (0.3 * _R if wet else 0.01 * _R)
    v = np.zeros((2, dim))
    v[0, 0], v[1, 0] = 0.1, -0.1
    omega = np.zeros((2, 3))
    if oblique:
        x[1, 1] = 0.4 * _R
        v[0, 1] = 0.02
        omega[0] = (0.0, 0.0, 30.0) if dim == 2 else (10.0, -20.0, 30.0)
    return make_sim(x, v, omega=omega, radius=_R, spec=spec, dt=dt, fluid=fluid, shell=shell,
                    material=model.example_material)


def _run_collision(sim, max_steps=200_000):
    """Step until the spheres have separated beyond every range; returns the steps."""
    reach = float(sim.system.tables.gap_range.max())
    p = sim.state.particles
    touched = False
    for k in range(max_steps):
        sim.step()
        d = np.linalg.norm(p.x[1] - p.x[0]) - p.radius[0] - p.radius[1]
        touched = touched or d < 0
        if touched and d > reach + 0.05 * _R:
            return k
    raise AssertionError(f"collision not over within {max_steps} steps")


def example_context(model):
    """The ``PairContext`` of two grains of the checks (in water with a wet model)."""
    from lubdem.contact.model import PairContext

    wet = dict(viscosity=_FLUID.viscosity, fluid_density=_FLUID.density,
               shell_gap=0.2 * _R) if model.wet else {}
    return PairContext(materials=(model.example_material,) * 2, wall=False, **wet)


def check_no_force_beyond_range(model, n: int = 2000, seed: int = 0) -> None:
    """The law gives no force, energy or history at gaps from its range to 1 mm beyond."""
    rng = np.random.default_rng(seed)
    row = model.make_row(example_context(model), model.example)
    h0 = model.interaction_range(row)
    p = tuple(float(a) for a in row)
    for _ in range(n):
        nrm = rng.normal(size=3)
        nrm /= np.linalg.norm(nrm)
        vt = rng.normal(size=3) * 0.1
        vt -= vt.dot(nrm) * nrm
        s = tuple(float(a) for a in rng.normal(size=len(model.history)) * 1e-6)
        r = model.law(h0 + rng.uniform(0, 1e-3), *nrm, rng.normal() * 0.1, *vt, 0.5 * _R,
                      1e-6, 1e-6, p, s)
        assert r.fn == r.ftx == r.fty == r.ftz == 0.0, f"{model.name}: force beyond its range"
        assert r.elastic_energy == r.dashpot_loss == r.friction_loss == 0.0
        assert not any(r.history), f"{model.name}: history kept beyond its range"


def check_fast_path(model, n: int = 20000, seed: int = 7) -> int:
    """Where the model's common path says ok, it equals the full law bit for bit (over
    random states from deep overlap to apart, creeping to fast, with random history).
    Returns the number of states it held for (0 without a common path)."""
    if model.common is None:
        return 0
    row = model.make_row(example_context(model), model.example)
    rng = np.random.default_rng(seed)
    nrm = rng.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    vt = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-6, 0, (n, 1))
    vt -= np.sum(vt * nrm, axis=1)[:, None] * nrm
    h = np.concatenate([-10.0 ** rng.uniform(-9, -5, n // 2), rng.uniform(-2e-6, 2e-4, n - n // 2)])
    vn = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 0, n)
    m_eff = 0.5 * 4.0 / 3.0 * np.pi * _R**3 * 2650.0
    hist = rng.normal(size=(n, len(model.history))) * 10.0 ** rng.uniform(-12, -6, (n, 1))
    # Slots that hold small states (a dashpot's phase: 0, 1, 1 + f) get such values too.
    for q in range(len(model.history)):
        pick = rng.random(n) < 0.5
        hist[pick, q] = rng.choice([0.0, 1.0, 1.3], size=pick.sum())
    p = tuple(float(a) for a in row)
    ok = np.zeros(n, bool)
    for k in range(n):
        s = tuple(float(a) for a in hist[k])
        args = (h[k], *nrm[k], vn[k], *vt[k], 0.5 * _R, m_eff, 1e-6, p, s)
        fast, good = model.common(*args)
        full = model.law(*args)
        ok[k] = good
        if good:
            assert tuple(fast) == tuple(full), f"{model.name}: fast path != full law at {args}"
    assert ok.sum() > n // 20, f"{model.name}: the common path almost never holds"
    return int(ok.sum())


def check_newton_third_law(model, dim: int = 3) -> None:
    """Momentum and angular momentum are conserved through an oblique collision with spin."""
    sim = collision(model, dim=dim)
    p = sim.state.particles

    def momenta():
        xz = np.zeros((p.n, 3))
        xz[:, :dim] = p.x
        vz = np.zeros((p.n, 3))
        vz[:, :dim] = p.v
        lin = (p.mass[:, None] * vz).sum(axis=0)
        ang = (p.mass[:, None] * np.cross(xz, vz)).sum(axis=0) + (p.inertia[:, None]
                                                                 * p.omega).sum(axis=0)
        return lin, ang

    lin0, ang0 = momenta()
    fmax = 0.0
    steps = 0
    while steps < 200_000:
        sim.step()
        steps += 1
        fmax = max(fmax, float(np.abs(p.force).max()))
        assert np.abs(p.force.sum(axis=0)).max() <= NEWTON_TOLERANCE * fmax + 1e-300
        if np.linalg.norm(p.x[1] - p.x[0]) > 2 * _R + 0.05 * _R and fmax > 0:
            break
    lin, ang = momenta()
    scale_l = p.mass[0] * 0.1
    assert np.abs(lin - lin0).max() <= 1e-12 * scale_l
    assert np.abs(ang - ang0).max() <= 1e-10 * (scale_l * _R + p.inertia[0] * 40.0)


def check_energy_closes(model, film: str | None = None, dim: int = 3) -> dict:
    """Through an oblique collision (dry, or wet with ``film`` on the model) the energy
    budget closes: residual / initial kinetic energy < ENERGY_TOLERANCE, and residual / the
    tested term (dashpot dry, film wet) < ENERGY_TERM_TOLERANCE. Returns the budget."""
    from lubdem.analysis.energy import energy_budget, energy_row

    sim = collision(model, film=film, dim=dim)
    start = energy_row(sim)
    ke0 = start["kinetic_energy"] + start["rotational_energy"]
    _run_collision(sim)
    budget = energy_budget(start, energy_row(sim))
    res = abs(budget["residual"])
    assert res < ENERGY_TOLERANCE * ke0, f"{model.name}: residual {res:.3g} J of {ke0:.3g} J"
    term = budget["lubrication_dissipation" if film else "dashpot_dissipation"]
    if term > 0:
        assert res < ENERGY_TERM_TOLERANCE * term, f"{model.name}: residual {res:.3g} J of {term:.3g} J"
    return budget


_NOJIT = """
import numpy as np, sys
from lubdem.contact import registry
from lubdem import testing
registry.load_plugins({plugins!r})
sim = testing.collision(registry.get({name!r}), film={film!r}, steps_per_collision=20)
p = sim.state.particles
for _ in range(100_000):  # to the first step in contact, then {steps} more
    sim.step()
    if np.linalg.norm(p.x[1] - p.x[0]) < p.radius[0] + p.radius[1]:
        break
for _ in range({steps}):
    sim.step()
np.savez({out!r}, x=p.x, v=p.v, omega=p.omega, force=p.force, torque=p.torque,
         hist=sim.state.pairs.hist[: sim.state.pairs.npairs])
"""


def check_nojit(model, directory, plugins=(), film: str | None = None, steps: int = 5) -> None:
    """The compiled loop equals the same code run as plain Python (NUMBA_DISABLE_JIT=1), over
    ``collision`` up to ``steps`` steps into the contact (two fresh processes; ``plugins`` as
    a config's ``plugins`` names them, for a model that is not lubdem's own)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    results = []
    for disable in ("0", "1"):
        out = str(Path(directory) / f"nojit_{model.name}_{film}_{disable}.npz")
        code = _NOJIT.format(plugins=list(plugins), name=model.name, film=film, steps=steps,
                             out=out)
        subprocess.run([sys.executable, "-c", code], check=True, timeout=900,
                       env=dict(os.environ, NUMBA_DISABLE_JIT=disable))
        results.append(np.load(out))
    jit, ref = results
    for key in ref.files:
        np.testing.assert_allclose(jit[key], ref[key], rtol=NOJIT_RTOL, atol=1e-300,
                                   err_msg=f"{model.name}: {key}")
    assert np.any(ref["force"] != 0), f"{model.name}: the check never reached contact"


def drop_test_config(model, film: str | None = "lubrication_rough", stokes: float = 50.0) -> dict:
    """A drop-test config (launch mode, no drag or buoyancy) for the model, with ``film`` on
    it, launched at the Stokes number ``stokes``."""
    import math

    radius, density, mu, shell = 4e-4, 2500.0, 0.002, 4e-5
    mass = 4 / 3 * math.pi * radius**3 * density
    speed = stokes * 6 * math.pi * mu * radius**2 / mass
    contact = dict(model.example)
    if film:
        if model.friction_key:
            contact["wet_friction"] = contact.pop(model.friction_key, 0.3)
        contact.update(model=film, solid=model.name)
    else:
        contact["model"] = model.name
    materials = [{"name": "glass", "density": density, "lubrication_shell": shell,
                  **model.example_material}, {"name": "wall", **model.example_material}]
    return {"run": {"duration": 0.05, "vtk": False, "steps_per_collision": 100.0},
            "materials": materials,
            "fluid": {"viscosity": mu, "density": 1000.0, "drag": False, "buoyancy": False},
            "contact": contact,
            "scenario": {"kind": "drop_test", "material": "glass", "wall_material": "wall",
                         "radius": radius, "launch_speed": speed}}


def check_drop_test(model, directory, film: str | None = "lubrication_rough",
                    stokes: float | None = None) -> dict:
    """The drop test runs with the model (and ``film`` on it) and its restitution agrees with
    the model's closed forms within DROP_TOLERANCE; dry (film None) against the model's
    own restitution. Skips the comparison for a model that declares no restitution."""
    from lubdem.analysis.restitution import closed_form_restitution
    from lubdem.config import parse_config
    from lubdem.runner import run_config

    data = drop_test_config(model, film, 50.0)
    s = run_config(parse_config(data), directory)
    if s["dry_restitution"] is None or s["film_log_width"] is None:
        return s  # no closed form to compare with
    if film and stokes is None:  # well above the critical St, where the closed form holds
        data = drop_test_config(model, film, 5.0 * s["critical_stokes_theory"])
        s = run_config(parse_config(data), directory)
    expected = closed_form_restitution(s["stokes_number"], s["dry_restitution"],
                                       s["film_log_width"]) if film else s["dry_restitution"]
    assert abs(s["restitution_velocity"] - expected) < DROP_TOLERANCE, (
        f"{model.name}: e = {s['restitution_velocity']:.4f}, closed form {float(expected):.4f}")
    return s


def check_model(model, directory, plugins=()) -> None:
    """Every generic check: range, fast path, Newton's third law (2D and 3D), the energy
    budget dry and wet, compiled against plain Python, the drop test dry and wet."""
    from pathlib import Path

    check_no_force_beyond_range(model)
    check_fast_path(model)
    for dim in (2, 3):
        check_newton_third_law(model, dim)
    check_energy_closes(model)
    check_nojit(model, directory, plugins)
    check_drop_test(model, Path(directory) / "dry", film=None)
    if not model.wet:  # (a wet model takes no film on it)
        check_energy_closes(model, film="lubrication_rough")
        check_drop_test(model, Path(directory) / "wet")
