"""Terminal settling of one 2 mm sand grain through a fluid grid (issue 4, physics.md sec. 7):
one-way coupling within 2 % of the single-grain terminal velocity in 3D cells of 10 d, and the
excess of two-way coupling against dx/d = 4, 8, 16. Tolerances state what was measured."""

import numpy as np
import pytest

from lubdem.coupling import GridFluid, terminal_velocity
from lubdem.fluid import Boundaries, FluidSolver, Grid, NoSlip
from lubdem.testing import make_sim

D = 2e-3
RHO_P, RHO_F = 2650.0, 1000.0
G = (0.0, 0.0, -9.81)


def settle(mu, ratio, *, two_way, nlat, nz, dt, interval):
    """Drop a grain from 1.5 cells below the lid of a closed no-slip 3D column of
    nlat x nlat x nz cells of ratio d; returns heights [m] and vertical velocities [m/s] of
    every step until it is 1.5 cells above the floor, and the cell size [m]."""
    h = ratio * D
    grid = Grid(lo=(0.0, 0.0, 0.0), hi=(nlat * h, nlat * h, nz * h), shape=(nlat, nlat, nz))
    wall = NoSlip()
    bc = Boundaries(x_lo=wall, x_hi=wall, y_lo=wall, y_hi=wall, z_lo=wall, z_hi=wall)
    fluid = FluidSolver(grid, bc, viscosity=mu, density=RHO_F, gravity=G)
    # off the cell centre, so that the grain is not on a symmetry line of the grid
    x0 = [[(nlat / 2 + 0.1) * h, (nlat / 2 + 0.13) * h, (nz - 1.5) * h]]
    sim = make_sim(x0, dt=dt, gravity=G, radius=D / 2, density=RHO_P)
    sim.system.providers.append(GridFluid(fluid, dt=dt, interval=interval, two_way=two_way))
    p = sim.state.particles
    sim.compute_forces(p.v, p.omega)  # the step-0 forces, with the fluid
    z, w = [], []
    while p.x[0, 2] > 1.5 * h:
        sim.step()
        z.append(p.x[0, 2])
        w.append(p.v[0, 2])
    return np.array(z), np.array(w), h


@pytest.mark.parametrize("mu, target", [(1e-3, 0.2835), (1e-2, 0.1435), (2.5e-2, 0.0907)])
def test_one_way_terminal_velocity_in_cells_of_10_d(mu, target):
    """One-way coupling, cells of 10 d (porosity 0.99948 in the grain's cell), a fall of
    4.5 cells: the final speed is within 2 % (the issue's tolerance) of physics.md's value
    and of ``terminal_velocity``. Measured -0.089 % (mu 0.001), -0.084 % (0.01), -0.102 %
    (0.025) against ``terminal_velocity`` (-0.098 %, -0.050 %, -0.051 % against the rounded
    targets): the e^-1.7 and Re_p = rho e |U| d / mu of Eqs. 16-18 at that porosity, and the
    approach to terminal speed within the fall."""
    _, w, _ = settle(mu, 10, two_way=False, nlat=3, nz=6, dt=5e-4, interval=2)
    speed = -w[-1]
    assert abs(speed / target - 1.0) < 0.02
    assert abs(speed / terminal_velocity(D, RHO_P, RHO_F, mu) - 1.0) < 0.02


def test_two_way_excess_decreases_with_cell_size():
    """Two-way coupling, mu = 0.01 Pa s (Re 28.7): the grain drags its cells' fluid along and
    settles faster than in undisturbed fluid. Mean speed over the fall from 4.5 to 2.5 cells
    above the floor, against ``terminal_velocity`` (0.1435 m/s); closed no-slip column of
    5 x 5 cells across. Measured excess: +1.05 % (dx/d = 4), +0.43 % (8), +0.13 % (16);
    against one-way coupling on the same grid (which lowers the speed by 1.24 %, 0.16 % and
    0.02 % through the porosity in the closure) +2.3 %, +0.59 %, +0.15 %: ~ (d/dx)^2, the
    regime where the grain crosses a cell (dx/U = 0.06-0.22 s) much faster than viscosity
    spreads its momentum over one (dx^2/nu = 6-100 s). Asserted: the excess decreases with
    dx/d by a factor > 2 per doubling, and lies within [0.7, 1.4] of the measured values."""
    measured = {4: 0.0105, 8: 0.0043, 16: 0.0013}
    vt = terminal_velocity(D, RHO_P, RHO_F, 1e-2)
    excess = {}
    for ratio, nz in ((4, 10), (8, 9), (16, 8)):
        z, w, h = settle(1e-2, ratio, two_way=True, nlat=5, nz=nz, dt=5e-4, interval=4)
        window = (z < 4.5 * h) & (z > 2.5 * h)
        excess[ratio] = -w[window].mean() / vt - 1.0
    assert excess[4] > 2 * excess[8] > 4 * excess[16] > 0.0
    for ratio, value in measured.items():
        assert 0.7 * value < excess[ratio] < 1.4 * value
