"""The grid coupling (lubdem.coupling.grid_fluid; issue 4, physics.md secs. 5-7), each case in
2D (a slab one grain diameter deep) and in 3D: Ergun's pressure drop through a frozen bed, the
return flow of a moving block, the zero-sum momentum exchange, a bed at rest, buoyancy, the
exchange schedule and restarts. Tolerances state what was measured; none was loosened."""

import math

import numpy as np
import pytest

from lubdem.coupling import KERNELS, SCHEMES, GridFluid, StillFluid
from lubdem.coupling.interpolation import interpolate
from lubdem.coupling.porosity import cell_porosity, sphere_volume
from lubdem.fluid import Boundaries, FluidSolver, Grid, Inflow, NoSlip, Outflow, Periodic
from lubdem.fluid.operators import cell_to_face
from lubdem.simulation import Gravity
from lubdem.state import ParticleState
from lubdem.testing import make_sim
from lubdem.walls import Walls

DIMS = [2, 3]
D = 2e-3  # grain diameter [m]
R = D / 2
RHO_P, RHO_F = 2650.0, 1000.0
G = 9.81


def lattice_spacing(dim, solid=0.6):
    """Spacing of a square / cubic lattice of grains whose solid fraction is ``solid`` (2D: in
    a slab of depth D)."""
    vp = math.pi * D**3 / 6
    return math.sqrt(vp / (solid * D)) if dim == 2 else (vp / solid) ** (1 / 3)


def lattice(dim, counts, a, origin):
    """Grain centres at origin + (i + 1/2) a."""
    axes = [origin[k] + a * (np.arange(n) + 0.5) for k, n in enumerate(counts)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)


def column(dim, h, nlat, nvert, *, bottom, top, side=None, pressure="dynamic", gravity=False,
           mu=1e-3):
    """A vertical column (axis dim-1) of nlat^(dim-1) x nvert cells of size h."""
    side = side or (Periodic(), Periodic())
    shape = (nlat,) * (dim - 1) + (nvert,)
    hi = tuple(n * h for n in shape)
    if dim == 2:
        grid = Grid(lo=(0.0, 0.0), hi=hi, shape=shape, depth=D)
        bc = Boundaries(x_lo=side[0], x_hi=side[1], y_lo=bottom, y_hi=top)
    else:
        grid = Grid(lo=(0.0,) * 3, hi=hi, shape=shape)
        bc = Boundaries(x_lo=side[0], x_hi=side[1], y_lo=side[0], y_hi=side[1], z_lo=bottom,
                        z_hi=top)
    g = tuple(0.0 if k < dim - 1 else -G for k in range(dim)) if gravity else None
    return FluidSolver(grid, bc, viscosity=mu, density=RHO_F, gravity=g, pressure=pressure)


def up(dim, value):
    out = np.zeros(dim)
    out[-1] = value
    return tuple(out)


def call(coupling, particles, t, v=None):
    """One DEM step's call of the provider; returns the force it adds."""
    v = np.zeros_like(particles.x) if v is None else v
    force = np.zeros_like(particles.x)
    coupling.add(particles, v, particles.omega, t, force, np.zeros((particles.n, 3)))
    return force


# ---- Ergun: frozen bed ----------------------------------------------------------------------


@pytest.mark.parametrize("mu, u_s, dp_dl", [(1e-3, 1.161e-2, 3555.0), (1e-2, 0.194e-2, 4123.0)])
@pytest.mark.parametrize("dim", DIMS)
def test_frozen_bed_reproduces_ergun_pressure_drop(dim, mu, u_s, dp_dl):
    """A lattice bed of solid fraction 0.6 (cells of 4 lattice spacings, e = 0.4 to rounding
    in the interior cells) across a periodic column, inflow at superficial U_s below (clear
    fluid there: the inflow velocity is U_s), outflow above; ergun_wen_yu, cell-mean scheme.
    After 40 fluid steps the pressure gradient between interior bed cells (two cells from the
    bed's edges, where the acceleration into the bed adds up to 7e-5 through the advective
    stencil) is Ergun's dP/L = 150 mu (1-e)^2 U_s/(e^3 d^2) + 1.75 rho (1-e) U_s^2/(e^3 d):
    measured equal to 3.8e-15 (2D) and 2.4e-14 (3D) relative, tolerance 1e-12; so also to
    physics.md's rounded 3555 and 4123 Pa/m within 8.4e-5 and 1.5e-5 (the issue's 2 %).
    Interior porosity 0.4 to 3.1e-15 (tolerance 1e-14)."""
    a = lattice_spacing(dim)
    h = 4 * a
    e = 0.4
    fluid = column(dim, h, 2, 12, bottom=Inflow(up(dim, u_s)), top=Outflow(), mu=mu)
    x = lattice(dim, (8,) * (dim - 1) + (24,), a, (0.0,) * (dim - 1) + (3 * h,))
    grains = ParticleState.create(x, R, RHO_P)
    dt = 0.2 * e * RHO_P * (1 - e) / (150 * mu * (1 - e) ** 2 / (e * D * D))  # 0.2 m / K
    coupling = GridFluid(fluid, dt=dt)
    for k in range(40):
        call(coupling, grains, k * dt)
    p = coupling.state.pressure
    inner = (slice(None),) * (dim - 1)
    assert np.allclose(coupling.state.porosity[inner + (slice(4, 8),)], e, rtol=0, atol=1e-14)
    grad = -(p[inner + (6,)] - p[inner + (5,)]) / h
    ergun = (150 * mu * (1 - e) ** 2 * u_s / (e**3 * D**2)
             + 1.75 * RHO_F * (1 - e) * u_s**2 / (e**3 * D))
    assert np.max(np.abs(grad / ergun - 1.0)) < 1e-12
    assert np.max(np.abs(grad / dp_dl - 1.0)) < 0.02


# ---- the return flow of a moving block -------------------------------------------------------


def plane_flux(fluid, state, j):
    """Fluid volume flux [m^3/s] through the horizontal face plane j."""
    dim = fluid.grid.dim
    ef = cell_to_face(state.porosity, dim - 1, False)
    q = ef * state.velocity[dim - 1] * fluid.grid.face_area(dim - 1)
    return float(np.take(q, j, axis=dim - 1).sum())


@pytest.mark.parametrize("dim", DIMS)
def test_moving_block_drives_the_return_flow_continuity_demands(dim):
    """A block of grains (solid fraction 0.6, across the whole width of a closed no-slip
    column) moves up at u_p = 1 cm/s; the fluid advances every 2 DEM steps. Averaged over the
    block's motion by one lattice spacing (each of two such periods), the superficial flux
    through a plane inside the block is -(1 - e) u_p: measured equal to 2.0e-14 relative
    (2D and 3D), tolerance 1e-12; through a plane below the block, 0 to 3.9e-14 of
    (1 - e) u_p (tolerance 1e-12). Single steps see the grains' cross-section on the plane:
    0.44 to 1.41 times the mean."""
    a = lattice_spacing(dim)
    h = 4 * a
    side = (NoSlip(), NoSlip())
    fluid = column(dim, h, 3, 14, bottom=NoSlip(), top=NoSlip(), side=side)
    x = lattice(dim, (12,) * (dim - 1) + (12,), a, (0.0,) * (dim - 1) + (3 * h,))
    grains = ParticleState.create(x, R, RHO_P)
    u_p = 0.01
    per_period = 8  # fluid steps per lattice spacing
    dt = a / u_p / per_period / 2
    coupling = GridFluid(fluid, dt=dt, interval=2)
    v = np.zeros_like(x)
    v[:, -1] = u_p
    area = fluid.grid.cell_volume / h * 3 ** (dim - 1)
    inside, below = [], []
    for k in range(6 * per_period):
        call(coupling, grains, k * dt, v)
        grains.x[:, -1] += u_p * dt
        if k % 2 == 1 and k >= 2 * per_period:  # after an exchange, past the first periods
            inside.append(plane_flux(fluid, coupling.state, 5))
            below.append(plane_flux(fluid, coupling.state, 2))
    assert coupling.exchanges == 3 * per_period
    for j in range(2):  # exchanges of exactly one lattice period each
        mean = np.mean(inside[j * per_period:(j + 1) * per_period]) / area
        assert abs(mean / (-0.6 * u_p) - 1.0) < 1e-12
    assert max(abs(f) for f in below) < 1e-12 * 0.6 * u_p * area


# ---- momentum exchange ------------------------------------------------------------------------


def random_cloud(dim, rng, n, h, shape, cluster=0):
    """n polydisperse grains at random in the box of ``shape`` cells of size h, the first
    ``cluster`` of them (radius R) piled at one cell's centre; random velocities [m/s]."""
    lo = np.full(dim, 0.0)
    hi = np.array(shape) * h
    x = rng.uniform(lo + R, hi - R, (n, dim))
    x[:cluster] = 1.5 * h + rng.uniform(-0.05, 0.05, (cluster, dim)) * D
    r = rng.uniform(0.6, 1.0, n) * R
    r[:cluster] = R
    return ParticleState.create(x, r, RHO_P), rng.normal(0, 0.05, (n, dim))


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("walls", [True, False])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("dim", DIMS)
def test_exchanged_momentum_sums_to_zero(dim, scheme, walls, kernel, rng):
    """Both schemes, both kernels. 120 (2D) or 300 (3D) polydisperse grains with random
    velocities, 16 of them piled in one cell (its porosity clamped); after each of 5
    exchanges: sum_j F_j + sum_c (D_c + W_c) = 0 (D: what the fluid received, W: the boundary
    faces' share, here 7-23 % of sum |F_j|). Measured <= 3.7e-16 relative to sum |F_j|;
    tolerance 1e-12. In a periodic box W = 0 exactly and the particles and the fluid alone
    balance (measured 2.9e-16). The interpolated scheme's force equals K_j (v(x_j) - u_j)
    with K_j = V_j beta_j / (1 - e_j) from the closure at the interpolated porosity and slip
    (measured 2.7e-16, tolerance 1e-12); the cell-mean one, for a lone grain inside a cell,
    Eq. 12: V_p beta (v - u)/(1 - e) (measured 6.7e-16, tolerance 1e-12)."""
    h = 2.2 * D
    shape = (5, 4) if dim == 2 else (5, 4, 3)
    bcs = (NoSlip(), Outflow()) if walls else (Periodic(), Periodic())
    side = (NoSlip(), NoSlip()) if walls else (Periodic(), Periodic())
    fluid = column(dim, h, shape[0], shape[-1], bottom=bcs[0], top=bcs[1], side=side)
    if dim == 3:  # non-cubic box
        grid = Grid(lo=(0.0,) * 3, hi=tuple(n * h for n in shape), shape=shape)
        fluid = FluidSolver(grid, fluid.boundaries, viscosity=1e-3, density=RHO_F)
    elif shape != fluid.grid.shape:
        grid = Grid(lo=(0.0, 0.0), hi=tuple(n * h for n in shape), shape=shape, depth=D)
        fluid = FluidSolver(grid, fluid.boundaries, viscosity=1e-3, density=RHO_F)
    grains, v = random_cloud(dim, rng, 300 if dim == 3 else 120, h, shape, cluster=16)
    coupling = GridFluid(fluid, dt=1e-4, scheme=scheme, kernel=kernel)
    clamped = 0
    for k in range(5):
        before = coupling.state.copy() if coupling.state is not None else None
        call(coupling, grains, k * 1e-4, v)
        info = coupling.info
        clamped = max(clamped, info.clamped_cells)
        drag = info.particle_drag
        scale = np.abs(drag).sum()
        total = drag.sum(axis=0) + (info.fluid_force + info.boundary_force).reshape(-1, dim).sum(0)
        assert np.max(np.abs(total)) < 1e-12 * scale
        if not walls:
            assert np.all(info.boundary_force == 0.0)
            assert np.max(np.abs(drag.sum(0) + info.fluid_force.reshape(-1, dim).sum(0))) < (
                1e-12 * scale)
        if scheme == "interpolated" and before is not None:
            w = coupling.weights(grains.x, grains.radius)
            e = cell_porosity(fluid.grid, w, grains.radius).porosity
            e_j = interpolate(w, e)
            slip = np.linalg.norm(v - interpolate(w, fluid.cell_velocity(before)), axis=1)
            k_j = sphere_volume(grains.radius) * coupling.closure(
                e_j, slip, 2 * grains.radius, RHO_F, 1e-3) / (1 - e_j)
            want = k_j[:, None] * (interpolate(w, fluid.cell_velocity(coupling.state)) - v)
            assert np.max(np.abs(drag - want)) < 1e-12 * np.abs(want).max()
        grains.x += v * 1e-4
    assert clamped >= 1  # the cluster's cell

    # cell-mean, one grain alone well inside a cell: Eq. 12
    one = ParticleState.create(np.full((1, dim), 2.5 * h), R, RHO_P)
    coupling = GridFluid(FluidSolver(fluid.grid, fluid.boundaries, viscosity=1e-3,
                                     density=RHO_F), dt=1e-4, scheme=scheme, kernel=kernel)
    u = np.full((1, dim), 0.03)
    call(coupling, one, 0.0, u)
    e = 1 - sphere_volume(R) / fluid.grid.cell_volume
    cell = (2,) * dim
    v_f = fluid.cell_velocity(coupling.state)[cell]
    beta = coupling.closure(e, np.linalg.norm(u), D, RHO_F, 1e-3)
    want = sphere_volume(R) * beta * (v_f - u[0]) / (1 - e)
    assert np.allclose(coupling.info.particle_drag[0], want, rtol=1e-12, atol=0)


# ---- rest, buoyancy -------------------------------------------------------------------------


@pytest.mark.parametrize("pressure", ["dynamic", "total"])
@pytest.mark.parametrize("dim", DIMS)
def test_grain_in_fluid_at_rest_feels_its_buoyancy_once(dim, pressure):
    """A grain at rest in fluid at rest: the fluid force is -rho_f V g, explicitly with the
    dynamic pressure and through -V grad p with the total pressure (never both, never
    neither); measured equal to 1.7e-16 relative (tolerance 1e-12)."""
    h = 3 * D
    fluid = column(dim, h, 3, 4, bottom=NoSlip(), top=Outflow(), side=(NoSlip(), NoSlip()),
                   pressure=pressure, gravity=True)
    grain = ParticleState.create(np.array([[1.4 * h] * (dim - 1) + [1.7 * h]]), R, RHO_P)
    coupling = GridFluid(fluid, dt=1e-3)
    force = call(coupling, grain, 0.0)
    want = np.array(up(dim, RHO_F * sphere_volume(R) * G))
    assert np.allclose(force[0], want, rtol=0, atol=1e-12 * want[-1])


def square_bed(dim, layers=3, width=6):
    """Grains on a square lattice of spacing d resting on the floor, side walls at 0 and
    width d (the lattice is an equilibrium)."""
    x = lattice(dim, (width,) * (dim - 1) + (layers,), D, (0.0,) * dim)
    walls = Walls()
    for k in range(dim):
        n = np.zeros(dim)
        n[k] = 1.0
        walls.add_plane(np.zeros(dim), n, name=f"lo{k}")
        if k < dim - 1:
            walls.add_plane(n * width * D, -n, name=f"hi{k}")
    return x, walls


@pytest.mark.parametrize("pressure", ["dynamic", "total"])
@pytest.mark.parametrize("dim", DIMS)
def test_bed_at_rest_stays_at_rest(dim, pressure):
    """Three layers of grains on the floor, settled first under gravity and explicit buoyancy
    (Kelvin-Voigt contacts, t_c = 1e-4 s, dt = 5e-6 s), then coupled to fluid at rest
    (two-way, fluid every 50 steps) for 2000 steps. If buoyancy went missing or doubled the
    bed would move by ~ (rho_f/rho_p) g t_c = 4e-4 m/s. Measured: grain speeds <= 3.9e-12
    m/s when settled and <= 1.8e-13 m/s after the coupled run (tolerance 1e-10 m/s); fluid
    speed <= 1.2e-13 m/s (tolerance 1e-11 m/s); the fluid force on each grain is
    -rho_f V g to 1.1e-10 relative vertically and 5.5e-12 sideways (tolerance 1e-9; the rest
    is the drag of the residual motion); no clamped cell (bed porosity 0.476)."""
    x, walls = square_bed(dim)
    g = up(dim, -G)
    dt = 5e-6
    sim = make_sim(x, radius=R, density=RHO_P, dt=dt, gravity=g, walls=walls)
    sim.system.providers.append(StillFluid(RHO_F, 1e-3, np.array(g), drag=False))
    p = sim.state.particles
    sim.compute_forces(p.v, p.omega)
    sim.run_steps(4000)
    assert np.abs(p.v).max() < 1e-10
    h = 1.5 * D
    fluid = column(dim, h, 4, 6, bottom=NoSlip(), side=(NoSlip(), NoSlip()), gravity=True,
                   top=Outflow() if pressure == "total" else NoSlip(), pressure=pressure)
    coupling = GridFluid(fluid, dt=dt, interval=50)
    sim.system.providers[:] = [Gravity(np.array(g)), coupling]
    sim.run_steps(2000)
    assert np.abs(p.v).max() < 1e-10
    assert max(np.abs(u).max() for u in coupling.state.velocity) < 1e-11
    held = call(coupling, p, sim.state.time + 1e-9 * dt)  # the held force, no new exchange
    want = RHO_F * sphere_volume(R) * G
    assert np.max(np.abs(held[:, -1] / want - 1.0)) < 1e-9
    assert np.max(np.abs(held[:, :-1])) < 1e-9 * want
    assert coupling.info.clamped_cells == 0


# ---- schedule, errors, restart -----------------------------------------------------------------


@pytest.mark.parametrize("dim", DIMS)
def test_schedule_restart_and_errors(dim, rng):
    """Fluid every 3 calls; the held force in between is the exchange's; held forces follow
    particle ids when rows are re-sorted; a restart from to_dict continues bit for bit; a DEM
    time off the fluid's schedule, a fluid step past the fluid's stability limit or the
    particles' drag relaxation time raise; one-way coupling leaves the fluid at rest."""
    h = 2.5 * D
    shape = (3, 4)
    fluid = column(dim, h, 3, 4, bottom=NoSlip(), top=NoSlip(), side=(NoSlip(), NoSlip()),
                   gravity=True)
    grains, v = random_cloud(dim, rng, 20, h, (3,) * (dim - 1) + (shape[1],))
    dt = 1e-4
    coupling = GridFluid(fluid, dt=dt, interval=3)
    forces = [call(coupling, grains, k * dt, v) for k in range(7)]
    assert coupling.exchanges == 3
    assert np.array_equal(forces[3], forces[4]) and np.array_equal(forces[4], forces[5])
    assert not np.array_equal(forces[5], forces[6])
    saved = coupling.to_dict()
    twin = GridFluid(FluidSolver(fluid.grid, fluid.boundaries, viscosity=1e-3, density=RHO_F,
                                 gravity=fluid.gravity), dt=dt, interval=3)
    twin.from_dict(saved)
    order = rng.permutation(grains.n)  # rows re-sorted between exchanges: forces follow ids
    shuffled = grains.take(order)
    assert np.array_equal(call(twin, shuffled, 7 * dt, v[order]), forces[6][order])
    for k in range(7, 11):
        assert np.array_equal(call(coupling, grains, k * dt, v), call(twin, grains, k * dt, v))
    for d in range(dim):
        assert np.array_equal(coupling.state.velocity[d], twin.state.velocity[d])

    for off_schedule in (11.5 * dt, 13 * dt):  # between DEM steps; past a due fluid step
        with pytest.raises(ValueError, match="constant DEM step"):
            call(coupling, grains, off_schedule, v)
    fast = GridFluid(FluidSolver(fluid.grid, fluid.boundaries, viscosity=1.0, density=RHO_F),
                     dt=0.1)
    with pytest.raises(ValueError, match="stability limit"):
        call(fast, grains, 0.0, v)
    stiff = GridFluid(FluidSolver(fluid.grid, fluid.boundaries, viscosity=0.1, density=RHO_F),
                      dt=5e-3)
    with pytest.raises(ValueError, match="relaxation time"):
        call(stiff, grains, 0.0, v)
    one_way = GridFluid(FluidSolver(fluid.grid, fluid.boundaries, viscosity=1e-3,
                                    density=RHO_F), dt=dt, two_way=False,
                        scheme="interpolated")
    force = call(one_way, grains, 0.0, v)
    assert np.all(one_way.state.porosity == 1.0)
    assert max(np.abs(u).max() for u in one_way.state.velocity) == 0.0
    assert np.all(np.sum(force * v, axis=1) < 0.0)  # each grain's drag opposes its motion
    with pytest.raises(ValueError, match="scheme"):
        GridFluid(fluid, dt=dt, scheme="paper")
    with pytest.raises(ValueError, match="drag closure"):
        GridFluid(fluid, dt=dt, drag="stokes")
