"""Pure-fluid tests of lubdem.fluid (issue 4, physics.md secs. 6-7), each in 2D and in 3D.

3D cases of plane flows add a periodic z axis of a few cells, so the 2D profile must come out
unchanged. Every tolerance states the error measured when it was set; none was loosened.
"""

import numpy as np
import pytest

from lubdem.fluid import (
    Boundaries,
    FluidSolver,
    FluidState,
    FreeSlip,
    Grid,
    Inflow,
    NoSlip,
    Outflow,
    Periodic,
)

DIMS = [2, 3]


def make_grid(dim, length, shape, nz=2, z_length=None):
    """2D slab (depth 0.1) or the same cross-section extruded over nz cells in z."""
    if dim == 2:
        return Grid(lo=(0.0, 0.0), hi=tuple(length), shape=tuple(shape), depth=0.1)
    zl = z_length if z_length is not None else length[1] * nz / shape[1]
    return Grid(lo=(0.0, 0.0, 0.0), hi=(*length, zl), shape=(*shape, nz))


def boundaries(dim, x, y, z=None):
    """Boundaries from (lo, hi) pairs; z (3D only) defaults to periodic."""
    z = (Periodic(), Periodic()) if z is None else z
    if dim == 2:
        return Boundaries(x_lo=x[0], x_hi=x[1], y_lo=y[0], y_hi=y[1])
    return Boundaries(x_lo=x[0], x_hi=x[1], y_lo=y[0], y_hi=y[1], z_lo=z[0], z_hi=z[1])


def vec(dim, *values):
    out = np.zeros(dim)
    out[: len(values)] = values
    return tuple(out)


def run(fluid, state, dt, t_end, **forcing):
    steps = int(np.ceil(t_end / dt))
    for _ in range(steps):
        state, info = fluid.step(state, dt, **forcing)
    return state, info


# ---- steady plane flows ----------------------------------------------------------------------

H = 1.0  # channel width [m]
MU = 1.0  # [Pa s]
RHO = 1.0  # [kg/m^3]: nu = 1 m^2/s, so the viscous time H^2/nu is 1 s


@pytest.mark.parametrize("dim", DIMS)
def test_poiseuille_body_force_driven(dim):
    """Periodic in x, no-slip walls at y = 0 and H, uniform body force G (a mean pressure
    gradient -dp/dx = G): u = G y (H - y) / (2 mu). 16 cells across, from rest to
    t = 1.5 H^2/nu (slowest mode decayed to e^-15). Measured max error 0.392 % of u_max in 2D
    and 3D: the O(h^2) wall closure, (h/H)^2 = 1/256. Tolerance 1 % (issue 4)."""
    grid = make_grid(dim, (0.25, H), (4, 16))
    bc = boundaries(dim, (Periodic(), Periodic()), (NoSlip(), NoSlip()))
    fluid = FluidSolver(grid, bc, viscosity=MU, density=RHO)
    state = fluid.initial_state()
    g_force = 2.0  # [N/m^3]
    dt = 0.9 * fluid.max_stable_dt(state)
    state, _ = run(fluid, state, dt, 1.5, body_force=vec(dim, g_force))
    y = grid.cell_centers(1)
    exact = g_force * y * (H - y) / (2 * MU)
    v = fluid.cell_velocity(state)
    err = np.max(np.abs(v[..., 0] - exact.reshape((1, -1) + (1,) * (dim - 2)))) / exact.max()
    assert err < 0.01
    assert np.max(np.abs(v[..., 1:])) < 1e-12 * exact.max()  # measured 0 (exactly)


@pytest.mark.parametrize("dim", DIMS)
def test_couette_moving_wall(dim):
    """Periodic in x, wall at rest at y = 0, wall moving at U at y = H: u = U y / H.
    Measured max error 2.4e-7 U at t = 1.5 H^2/nu (the linear profile is exact on the grid; what
    is left is the decaying transient). Tolerance 1e-6 U (issue 4 asks 1 %)."""
    u_wall = 0.3
    grid = make_grid(dim, (0.25, H), (4, 16))
    bc = boundaries(dim, (Periodic(), Periodic()), (NoSlip(), NoSlip(vec(dim, u_wall))))
    fluid = FluidSolver(grid, bc, viscosity=MU, density=RHO)
    state = fluid.initial_state()
    dt = 0.9 * fluid.max_stable_dt(state)
    state, _ = run(fluid, state, dt, 1.5)
    y = grid.cell_centers(1).reshape((1, -1) + (1,) * (dim - 2))
    v = fluid.cell_velocity(state)
    err = np.max(np.abs(v[..., 0] - u_wall * y / H)) / u_wall
    assert err < 1e-6


@pytest.mark.parametrize("dim", DIMS)
def test_inflow_outflow_channel_develops_poiseuille(dim):
    """Uniform inflow U at x = 0, outflow (p = 0) at x = 6 H, no-slip walls; Re = U H/nu = 1.
    Downstream of x = 3 H the profile is the Poiseuille one of mean velocity U,
    u = 6 U y (H - y) / H^2. Measured max error 0.385 % of u_max over x >= 3 H in 2D and 3D
    (the wall closure's O(h^2), as for Poiseuille; 2.6 % at x = 0.5 H, 37 % at the inlet);
    tolerance 1 %. Flux through every cross-section = U H: measured 2e-14, tolerance 1e-12."""
    u_in = 1.0
    grid = make_grid(dim, (6 * H, H), (48, 16))
    bc = boundaries(dim, (Inflow(vec(dim, u_in)), Outflow()), (NoSlip(), NoSlip()))
    fluid = FluidSolver(grid, bc, viscosity=MU, density=RHO)
    state = fluid.initial_state(velocity=vec(dim, u_in))
    dt = 0.9 * fluid.max_stable_dt(state)
    state, _ = run(fluid, state, dt, 1.5)
    x = grid.cell_centers(0)
    y = grid.cell_centers(1).reshape((1, -1) + (1,) * (dim - 2))
    exact = 6 * u_in * y * (H - y) / H**2
    v = fluid.cell_velocity(state)
    down = x >= 3 * H
    err = np.max(np.abs(v[down, ..., 0] - exact)) / (1.5 * u_in)
    assert err < 0.01
    faces_u = state.velocity[0]
    flux = faces_u.mean(axis=tuple(range(1, dim))) * H  # per unit depth [m^2/s]
    assert np.max(np.abs(flux - u_in * H)) < 1e-12


@pytest.mark.parametrize("dim", DIMS)
def test_free_slip_walls_give_plug_flow(dim):
    """Inflow U, outflow, free-slip side walls (and z walls in 3D): from rest the first
    projection sets the plug u = U, which then stays. Measured |u - U| <= 4e-16 U,
    |v| <= 4e-17 U after 40 steps; tolerance 1e-12 U."""
    u_in = 0.15
    grid = make_grid(dim, (4 * H, H), (16, 8), nz=4)
    bc = boundaries(dim, (Inflow(vec(dim, u_in)), Outflow()), (FreeSlip(), FreeSlip()),
                    z=(FreeSlip(), FreeSlip()))
    fluid = FluidSolver(grid, bc, viscosity=1e-3, density=1000.0)
    state = fluid.initial_state()
    dt = 0.5 * fluid.max_stable_dt(fluid.initial_state(velocity=vec(dim, u_in)))
    state, _ = run(fluid, state, dt, 40 * dt)
    v = fluid.cell_velocity(state)
    assert np.max(np.abs(v[..., 0] - u_in)) < 1e-12 * u_in
    assert np.max(np.abs(v[..., 1:])) < 1e-12 * u_in


@pytest.mark.parametrize("dim", DIMS)
def test_periodic_taylor_green_vortex(dim):
    """Fully periodic box of side 2 pi, Taylor-Green vortex in the (a, b) plane ((x, y) in 2D,
    (y, z) in 3D, uniform along x): u_a = U sin a cos b, u_b = -U cos a sin b, decaying as
    exp(-2 nu t); advection is balanced by the pressure p = rho U^2/4 (cos 2a + cos 2b) e^-4nut.
    Central advection (upwind = 0), 16 cells per period, nu = 0.5, to t = 0.5. Measured max
    velocity error 0.053 % (2D) and 0.14 % (3D, smaller dt) of U, pressure error 1.2 % and
    0.92 % of rho U^2/2; tolerances 0.3 % and 2 %."""
    n, side, u0, nu = 16, 2 * np.pi, 1.0, 0.5
    if dim == 2:
        grid = Grid((0, 0), (side, side), (n, n), depth=1.0)
        a, b = 0, 1
    else:
        grid = Grid((0, 0, 0), (side / 8, side, side), (2, n, n))
        a, b = 1, 2
    bc = boundaries(dim, (Periodic(), Periodic()), (Periodic(), Periodic()))
    fluid = FluidSolver(grid, bc, viscosity=nu, density=1.0, upwind=0.0)
    state = fluid.initial_state()
    velocity = [np.zeros(grid.face_shape(d)) for d in range(dim)]
    fa, fb = grid.face_coordinates(a), grid.face_coordinates(b)
    velocity[a] = u0 * np.sin(fa[..., a]) * np.cos(fa[..., b])
    velocity[b] = -u0 * np.cos(fb[..., a]) * np.sin(fb[..., b])
    state = FluidState(tuple(velocity), state.pressure, state.porosity)
    dt = 0.4 * fluid.max_stable_dt(state)
    t_end = 0.5
    state, _ = run(fluid, state, dt, t_end)
    decay = np.exp(-2 * nu * state.time)
    exact_a = u0 * np.sin(fa[..., a]) * np.cos(fa[..., b]) * decay
    exact_b = -u0 * np.cos(fb[..., a]) * np.sin(fb[..., b]) * decay
    err_v = max(np.max(np.abs(state.velocity[a] - exact_a)),
                np.max(np.abs(state.velocity[b] - exact_b))) / u0
    c = grid.cell_coordinates()
    p_exact = 0.25 * u0**2 * (np.cos(2 * c[..., a]) + np.cos(2 * c[..., b])) * decay**2
    err_p = np.max(np.abs(state.pressure - p_exact)) / (0.5 * u0**2)
    assert err_v < 0.003
    assert err_p < 0.02


# ---- continuity with a porosity field that changes in time -----------------------------------


def independent_residual(grid, faces_periodic, velocity, e_old, e_new, dt):
    """(e_new - e_old)/dt + div(e_f v), written out here apart from the solver's operators."""
    div = (e_new - e_old) / dt
    for d, u in enumerate(velocity):
        mode = "wrap" if faces_periodic[d] else "edge"
        pad = [(1, 1) if k == d else (0, 0) for k in range(grid.dim)]
        ext = np.pad(e_new, pad, mode=mode)
        ef = 0.5 * (np.take(ext, range(grid.shape[d] + 1), axis=d)
                    + np.take(ext, range(1, grid.shape[d] + 2), axis=d))
        div = div + np.diff(ef * u, axis=d) / grid.spacing[d]
    return div


def porosity_closed(grid, t):
    """0.7 + 0.2 cos(pi x/Lx) cos(pi y/Ly) [cos(pi z/Lz)] sin(omega t): its cell sum is constant,
    as a closed box requires."""
    c = grid.cell_coordinates()
    shape = np.ones(grid.shape)
    for k in range(grid.dim):
        shape = shape * np.cos(np.pi * c[..., k] / (grid.hi[k] - grid.lo[k]))
    return 0.7 + 0.2 * shape * np.sin(20.0 * t)


def porosity_blob(grid, t):
    """A dense blob e = 0.45 drifting through an open channel (its total volume changes)."""
    c = grid.cell_coordinates()
    centre = np.array([0.2 + 0.5 * t, 0.5, 0.1][: grid.dim])
    r2 = np.sum((c - centre) ** 2, axis=-1)
    return 1.0 - 0.55 * np.exp(-r2 / 0.02)


@pytest.mark.parametrize("solver", ["direct", "cg"])
@pytest.mark.parametrize("case", ["closed", "open"])
@pytest.mark.parametrize("dim", DIMS)
def test_continuity_residual_with_changing_porosity(dim, case, solver):
    """After every step (e^{n+1} - e^n)/dt + div(e^{n+1} v^{n+1}) = 0 at solver tolerance,
    with the porosity and a drag coefficient changing in time, in a closed box and in an
    inflow-outflow channel. Measured max |residual| / max |de/dt| over 15 steps: direct
    1.0e-13, CG (rtol 1e-10) 9.9e-11; tolerances 1e-12 (direct) and 1e-9 (CG). The closed
    box's compatibility defect is round-off (measured 3e-16 of V sum|de/dt|, tolerance 1e-12)."""
    if case == "closed":
        length, shape = (1.0, 0.8), (12, 10)
        bc = boundaries(dim, (NoSlip(), NoSlip()), (NoSlip(), FreeSlip()),
                        z=(FreeSlip(), NoSlip()))
        porosity = porosity_closed
    else:
        length, shape = (1.5, 1.0), (15, 10)
        bc = boundaries(dim, (Inflow(vec(dim, 0.1)), Outflow()), (NoSlip(), NoSlip()),
                        z=(NoSlip(), NoSlip()))
        porosity = porosity_blob
    grid = make_grid(dim, length, shape, nz=6, z_length=0.3)
    fluid = FluidSolver(grid, bc, viscosity=1e-2, density=1000.0, pressure_solver=solver)
    state = fluid.initial_state(porosity=porosity(grid, 0.0))
    dt = 2e-3
    periodic = [False] * dim
    worst = 0.0
    for _ in range(15):
        e_old = state.porosity
        e_new = porosity(grid, state.time + dt)
        beta = 1e4 * (1.0 - e_new) / e_new  # a dense-cell drag that moves with the bed
        state, info = fluid.step(state, dt, porosity_new=e_new, beta=beta,
                                 particle_velocity=vec(dim, 0.05, 0.02))
        scale = np.max(np.abs(e_new - e_old)) / dt
        res = independent_residual(grid, periodic, state.velocity, e_old, e_new, dt)
        own = fluid.continuity_residual(state, e_old, e_new, dt)
        worst = max(worst, np.max(np.abs(res)) / scale)
        assert np.max(np.abs(own - res)) <= 1e-12 * scale
        assert info.continuity_residual == pytest.approx(np.max(np.abs(own)), rel=0, abs=1e-30)
        assert abs(info.compatibility_defect) < 1e-12 * scale * grid.cell_volume * grid.ncells
    assert worst < (1e-12 if solver == "direct" else 1e-9)
    assert np.max(np.abs(fluid.cell_velocity(state))) > 1e-3  # the bed did drive a flow


@pytest.mark.parametrize("dim", DIMS)
def test_closed_box_reports_incompatible_porosity_change(dim):
    """A closed box whose total porosity changes (as clamping can cause) cannot satisfy
    continuity; the step reports the volume rate V sum(de/dt) [m^3/s] it had to remove."""
    grid = make_grid(dim, (1.0, 1.0), (6, 6), nz=3, z_length=0.5)
    bc = boundaries(dim, (NoSlip(), NoSlip()), (NoSlip(), NoSlip()), z=(NoSlip(), NoSlip()))
    fluid = FluidSolver(grid, bc, viscosity=1e-3, density=1000.0)
    state = fluid.initial_state(porosity=0.8)
    dt = 1e-3
    e_new = np.full(grid.shape, 0.8)
    e_new[(0,) * dim] = 0.7
    state, info = fluid.step(state, dt, porosity_new=e_new)
    expected = grid.cell_volume * (-0.1) / dt
    assert info.compatibility_defect == pytest.approx(expected, rel=1e-12)
    assert info.continuity_residual == pytest.approx(0.1 / dt / grid.ncells, rel=1e-9)


# ---- a fluid at rest stays at rest -----------------------------------------------------------


def closed_box(dim, top=None, pressure="dynamic", gravity=True):
    grid = make_grid(dim, (1.0, 2.0), (8, 12), nz=5, z_length=0.6)
    top = NoSlip() if top is None else top
    bc = boundaries(dim, (NoSlip(), FreeSlip()), (NoSlip(), top), z=(FreeSlip(), NoSlip()))
    g = vec(dim, 0.0, -9.81) if gravity else None
    return grid, FluidSolver(grid, bc, viscosity=1e-3, density=1000.0, gravity=g,
                             pressure=pressure)


@pytest.mark.parametrize("dim", DIMS)
def test_uniform_fluid_at_rest_stays_at_rest(dim):
    """No forcing, uniform porosity: velocity and pressure stay exactly 0 (measured 0)."""
    _, fluid = closed_box(dim, gravity=False)
    state = fluid.initial_state(porosity=0.9)
    state, _ = run(fluid, state, 1e-2, 0.2)
    assert max(np.max(np.abs(u)) for u in state.velocity) == 0.0
    assert np.max(np.abs(state.pressure)) == 0.0


@pytest.mark.parametrize("top", ["wall", "outflow"])
@pytest.mark.parametrize("dim", DIMS)
def test_static_bed_with_gravity_stays_at_rest(dim, top, rng):
    """A static non-uniform porosity (0.4-1, like a bed) under gravity. Dynamic pressure (the
    default): no gravity term, so nothing moves (measured 0 exactly) and grad p + rho g is the
    hydrostatic gradient. Total pressure: e rho g balances -e grad p with p hydrostatic;
    measured |v| <= 2.7e-15 m/s (dt g = 0.098 m/s), |p - p_hydrostatic| <= 6e-16 rho g H and
    gradient errors <= 6.2e-15 rho g; tolerances 1e-13 m/s, 1e-12 and 1e-12."""
    top_bc = NoSlip() if top == "wall" else Outflow()
    rho_g = 1000.0 * 9.81
    grid, fluid = closed_box(dim, top=top_bc)
    porosity = rng.uniform(0.4, 1.0, grid.shape)
    state = fluid.initial_state(porosity=porosity)
    state, _ = run(fluid, state, 1e-2, 0.2)
    assert max(np.max(np.abs(u)) for u in state.velocity) == 0.0
    assert np.max(np.abs(state.pressure)) == 0.0
    total = fluid.pressure_gradient(state, total=True)
    assert np.allclose(total, vec(dim, 0.0, -rho_g), rtol=0, atol=1e-12 * rho_g)

    grid, fluid = closed_box(dim, top=top_bc, pressure="total")
    state = fluid.initial_state(porosity=porosity)
    state, _ = run(fluid, state, 1e-2, 0.2)
    assert max(np.max(np.abs(u)) for u in state.velocity) < 1e-13
    hydro = fluid.hydrostatic_pressure()
    if top == "wall":  # the level of p is free; the solver sets its mean to 0
        hydro = hydro - hydro.mean()
    assert np.max(np.abs(state.pressure - hydro)) < 1e-12 * rho_g * 2.0
    assert np.allclose(fluid.pressure_gradient(state, total=True), vec(dim, 0.0, -rho_g),
                       rtol=0, atol=1e-12 * rho_g)
    assert np.max(np.abs(fluid.pressure_gradient(state))) < 1e-12 * rho_g


# ---- implicit drag ---------------------------------------------------------------------------


@pytest.mark.parametrize("dim", DIMS)
def test_implicit_drag_relaxes_dense_cells_to_particle_velocity(dim):
    """Periodic box of water, a dense half (x < L/2: e = 0.4, beta = 1e8 kg/(m^3 s)) whose
    particles move at u_p = 0.01 m/s along y. dt = 0.05 s is 6250 times the explicit drag
    limit 2 rho e / beta = 8e-6 s (and below the viscous limit 0.084 s). From rest, one step
    leaves the slip 1 / (1 + beta dt / (rho e)) u_p = 7.9994e-5 u_p (measured equal to 1e-9
    relative; tolerance 1e-6); after that only the viscous pull of the clear half,
    ~ mu lap v / beta, remains: measured 2.6e-6 u_p falling to 2.0e-6 u_p by step 10,
    tolerance 5e-6 u_p. No overshoot: max |v| = (1 - 5e-12) u_p, tolerance u_p (1 + 1e-12);
    the clear half is dragged along within [0, u_p]."""
    u_p, beta_dense, e_dense = 0.01, 1e8, 0.4
    grid = make_grid(dim, (0.01, 0.01), (8, 8), nz=4, z_length=0.005)
    bc = boundaries(dim, (Periodic(), Periodic()), (Periodic(), Periodic()))
    fluid = FluidSolver(grid, bc, viscosity=1e-3, density=1000.0)
    dense = grid.cell_coordinates()[..., 0] < 0.005
    porosity = np.where(dense, e_dense, 1.0)
    beta = np.where(dense, beta_dense, 0.0)
    state = fluid.initial_state(porosity=porosity)
    dt = 0.05
    assert dt < fluid.max_stable_dt(state)
    assert dt > 6000 * 2 * 1000.0 * e_dense / beta_dense
    errors = []
    for _ in range(10):
        state, info = fluid.step(state, dt, beta=beta, particle_velocity=vec(dim, 0.0, u_p))
        v = fluid.cell_velocity(state)
        errors.append(np.max(np.abs(v[dense] - vec(dim, 0.0, u_p))) / u_p)
        assert max(np.max(np.abs(u)) for u in state.velocity) <= u_p * (1 + 1e-12)
        assert np.all(v[~dense][..., 1] >= 0.0)
    assert errors[0] == pytest.approx(1.0 / (1.0 + beta_dense * dt / (1000.0 * e_dense)),
                                      rel=1e-6)
    assert max(errors[1:]) < 5e-6
    # The force the particles exert on the fluid is beta V (u_p - v_cell) in every cell.
    expected = beta[..., None] * grid.cell_volume * (np.asarray(vec(dim, 0.0, u_p)) - v)
    assert np.allclose(info.drag_force, expected, rtol=1e-12, atol=1e-300)


# ---- checkpoints and input errors ------------------------------------------------------------


@pytest.mark.parametrize("solver", ["direct", "cg"])
@pytest.mark.parametrize("dim", DIMS)
def test_restart_from_dict_is_bitwise(dim, solver):
    """to_dict / from_dict into a fresh solver continues bit for bit (pressure = warm start)."""
    grid = make_grid(dim, (2.0, 1.0), (12, 8))
    bc = boundaries(dim, (Inflow(vec(dim, 0.5)), Outflow()), (NoSlip(), FreeSlip()))

    def make():
        return FluidSolver(grid, bc, viscosity=0.05, density=1.0, pressure_solver=solver)

    fluid = make()
    state = fluid.initial_state()
    dt = 0.5 * fluid.max_stable_dt(fluid.initial_state(velocity=vec(dim, 0.5)))
    for _ in range(5):
        state, _ = fluid.step(state, dt)
    saved = {k: np.array(v) for k, v in state.to_dict().items()}
    straight = state
    for _ in range(5):
        straight, _ = fluid.step(straight, dt)
    resumed, other = FluidState.from_dict(saved), make()
    for _ in range(5):
        resumed, _ = other.step(resumed, dt)
    a, b = straight.to_dict(), resumed.to_dict()
    assert a.keys() == b.keys()
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_input_errors_name_the_problem():
    grid2 = Grid((0, 0), (1, 1), (4, 4), depth=0.1)
    with pytest.raises(ValueError, match="depth"):
        Grid((0, 0), (1, 1), (4, 4))
    with pytest.raises(ValueError, match="Periodic must be set on both"):
        FluidSolver(grid2, Boundaries(Periodic(), Outflow(), NoSlip(), NoSlip()),
                    viscosity=1e-3, density=1e3)
    with pytest.raises(ValueError, match="add an Outflow"):
        FluidSolver(grid2, Boundaries(Inflow((0.1, 0)), NoSlip(), NoSlip(), NoSlip()),
                    viscosity=1e-3, density=1e3)
    with pytest.raises(ValueError, match="moves along itself"):
        FluidSolver(grid2, Boundaries(NoSlip((0.1, 0)), Outflow(), NoSlip(), NoSlip()),
                    viscosity=1e-3, density=1e3)
    with pytest.raises(ValueError, match="z_lo"):
        FluidSolver(Grid((0, 0, 0), (1, 1, 1), (2, 2, 2)),
                    Boundaries(NoSlip(), NoSlip(), NoSlip(), NoSlip()),
                    viscosity=1e-3, density=1e3)
    fluid = FluidSolver(grid2, Boundaries(NoSlip(), NoSlip(), NoSlip(), NoSlip()),
                        viscosity=1e-3, density=1e3)
    state = fluid.initial_state()
    with pytest.raises(ValueError, match="porosity must lie in"):
        fluid.step(state, 1e-3, porosity_new=np.zeros(grid2.shape))
    with pytest.raises(ValueError, match="beta"):
        fluid.step(state, 1e-3, beta=-1.0)
