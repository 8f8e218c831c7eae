"""Fluid on a fixed grid: volume-averaged incompressible Navier-Stokes (Tomac & Gutierrez 2013,
Eqs. 9-11; physics.md sec. 6), staggered grid, projection method, SciPy sparse pressure solve.

    grid = Grid(lo=(0, 0), hi=(0.2, 0.05), shape=(40, 10), depth=0.002)
    bc = Boundaries(x_lo=Inflow((0.15, 0)), x_hi=Outflow(), y_lo=NoSlip(), y_hi=FreeSlip())
    fluid = FluidSolver(grid, bc, viscosity=1e-3, density=1000.0, gravity=(0, -9.81))
    state = fluid.initial_state()
    state, info = fluid.step(state, dt, porosity_new=e, beta=beta, particle_velocity=u_p)
"""

from lubdem.fluid.boundary import Boundaries, FreeSlip, Inflow, NoSlip, Outflow, Periodic
from lubdem.fluid.grid import Grid
from lubdem.fluid.solver import FluidSolver, FluidState, StepInfo

__all__ = [
    "Boundaries",
    "FluidSolver",
    "FluidState",
    "FreeSlip",
    "Grid",
    "Inflow",
    "NoSlip",
    "Outflow",
    "Periodic",
    "StepInfo",
]
