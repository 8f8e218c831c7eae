"""Cost of fluid-coupled simulated time against DEM-only simulated time.

What it measures
    For the same grains, contacts and time step, the wall time per simulated second of a run
    with the two-way fluid grid (``[fluid.grid]``) and of the same run without fluid, their
    ratio, the coupling interval n (DEM steps per fluid step) and the share of the coupled
    run's time spent in the fluid exchanges (porosity, drag, fluid solve).

The problems
    * ``paper2d``: the paper's scale, 400 sand grains (d = 2 mm, 2650 kg/m^3) resting as a
      bed on the floor of a 2D channel 0.2 m x 0.05 m (slab depth d), grid 40 x 10 cells
      (5 mm = 2.5 d), inflow 0.15 m/s at the left, outflow right, no-slip floor, free-slip top.
    * ``box3d``: 1e5 grains (``--n3d``) as a lattice bed in a 3D box with an upward inflow of
      1 cm/s, grid cells of 2.5 d, CG pressure solver.
    Both: Kelvin-Voigt contact (restitution 0.5, friction 0.5, collision time 1e-4 s), DEM
    dt automatic (collision time / 50 = 2 us), fluid dt from a CFL number of 0.5 at the
    inflow speed (dt_f = 0.5 dx / U), n = round(dt_f / dt), but no longer than half the
    particles' drag relaxation time at the start (which bounds it in the dense 3D bed).

How it times
    A fluid step spans n DEM steps (8333 at the paper's scale), so whole fluid steps are not
    timed: ``--steps`` DEM steps between exchanges (which include the coupling's per-step cost
    of applying its held forces) and ``--exchanges`` exchanges on their own; the coupled cost
    per simulated second is the first per dt plus the second per fluid step.

How long it takes
    ``python benchmarks/coupled_step.py`` (paper2d only): about 20 s.
    ``--box3d`` adds the 1e5-grain case: a few minutes.

Prints one line per case, or JSON objects with ``--json`` (keys: case, n_particles,
interval, dem_s_per_sim_s, coupled_s_per_sim_s, ratio, exchange_s, fluid_share).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from lubdem.builder import build
from lubdem.config import parse_config
from lubdem.coupling import GridFluid
from lubdem.simulation import Simulation

D = 2e-3  # grain diameter [m]
CONTACT = {"model": "kelvin_voigt", "restitution": 0.5, "collision_time": 1e-4,
           "friction": 0.5}
CFL = 0.5


def paper2d(fluid: bool) -> dict:
    u_in, cells = 0.15, [40, 10]
    dx = 0.2 / cells[0]
    cfg = {
        "run": {"dim": 2, "duration": 1.0, "vtk": False, "energy_budget": False},
        "domain": {"lo": [0.0, 0.0], "hi": [0.2, 0.05]},
        "materials": [{"name": "sand", "density": 2650.0}, {"name": "wall"}],
        "contact": CONTACT,
        "walls": [{"kind": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0],
                   "material": "wall"}],
        "particles": [{"material": "sand", "layout": "lattice", "count": 400,
                       "radius": D / 2, "region_lo": [0.0, 0.0],
                       "region_hi": [0.16, 0.013]}],
    }
    if fluid:
        cfg["fluid"] = {"viscosity": 1e-3, "density": 1000.0, "grid": {
            "lo": [0.0, 0.0], "hi": [0.2, 0.05], "cells": cells, "depth": D,
            "interval": 1,  # replaced below by the CFL interval
            "boundaries": {"x_lo": {"kind": "inflow", "velocity": [u_in, 0.0]},
                           "x_hi": {"kind": "outflow"}, "y_lo": {"kind": "no_slip"},
                           "y_hi": {"kind": "free_slip"}}}}
    return cfg, dx, u_in


def box3d(fluid: bool, n: int) -> dict:
    side = (n / 0.55 * (np.pi / 6 * D**3) / 0.5) ** (1 / 3)  # a bed about half the height
    cells = max(2, int(side / (2.5 * D)))
    dx = side / cells
    u_in = 0.01
    cfg = {
        "run": {"dim": 3, "duration": 1.0, "vtk": False, "energy_budget": False},
        "domain": {"lo": [0.0, 0.0, 0.0], "hi": [side, side, 2 * side], "walls": True,
                   "wall_material": "wall"},
        "materials": [{"name": "sand", "density": 2650.0}, {"name": "wall"}],
        "contact": CONTACT,
        "particles": [{"material": "sand", "layout": "lattice", "count": n, "radius": D / 2,
                       "region_lo": [0.0, 0.0, 0.0], "region_hi": [side, side, 2 * side]}],
    }
    if fluid:
        cfg["fluid"] = {"viscosity": 1e-3, "density": 1000.0, "grid": {
            "lo": [0.0, 0.0, 0.0], "hi": [side, side, 2 * side],
            "cells": [cells, cells, 2 * cells], "interval": 1, "pressure_solver": "cg",
            "boundaries": {"x_lo": {"kind": "free_slip"}, "x_hi": {"kind": "free_slip"},
                           "y_lo": {"kind": "free_slip"}, "y_hi": {"kind": "free_slip"},
                           "z_lo": {"kind": "inflow", "velocity": [0.0, 0.0, u_in]},
                           "z_hi": {"kind": "outflow"}}}}
    return cfg, dx, u_in


def time_case(make, dem_steps: int, exchanges: int, **kw) -> dict:
    """Cost per simulated second: DEM steps (timed between exchanges, so with the coupling's
    per-step cost of applying its held forces) plus the exchanges (timed on their own) at one
    per fluid step."""
    dry, dx, u_in = make(False, **kw)
    wet, _, _ = make(True, **kw)
    system, _ = build(parse_config(dry))
    interval = max(1, round(CFL * dx / u_in / system.dt))
    # The particles' drag relaxation time m / K also bounds the fluid step (GridFluid checks
    # Dt K / m <= 1, and K grows with the slip): measure it with a one-step exchange and keep
    # Dt below half of it.
    wet["fluid"]["grid"]["interval"] = 1
    probe, _ = build(parse_config(wet))
    Simulation(probe, _)
    relax = next(p for p in probe.providers if isinstance(p, GridFluid)).info.max_relaxation
    if relax > 0:
        interval = max(1, min(interval, int(0.5 / relax)))
    wet["fluid"]["grid"]["interval"] = interval
    dem_steps = min(dem_steps, interval - 1) if interval > 1 else dem_steps
    out = {"case": make.__name__, "interval": interval}
    for label, cfg in (("dem", dry), ("coupled", wet)):
        system, state = build(parse_config(cfg))
        sim = Simulation(system, state)  # the first exchange happens here (step 0)
        t0 = time.perf_counter()
        sim.run_steps(dem_steps)
        per_step = (time.perf_counter() - t0) / dem_steps
        out["n_particles"] = state.particles.n
        cost = per_step / system.dt  # [s wall per s simulated]
        fluid = next((p for p in system.providers if isinstance(p, GridFluid)), None)
        if fluid is not None:
            p = state.particles
            t0 = time.perf_counter()
            for _ in range(exchanges):
                fluid.exchange(p, p.v, state.time)
            per_exchange = (time.perf_counter() - t0) / exchanges
            fluid_cost = per_exchange / (interval * system.dt)
            out["exchange_s"] = per_exchange
            out["fluid_share"] = fluid_cost / (cost + fluid_cost)
            cost += fluid_cost
        out[f"{label}_s_per_sim_s"] = cost
    out["ratio"] = out["coupled_s_per_sim_s"] / out["dem_s_per_sim_s"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="DEM steps timed (paper2d)")
    parser.add_argument("--exchanges", type=int, default=10, help="exchanges timed")
    parser.add_argument("--box3d", action="store_true", help="also the 1e5-grain 3D case")
    parser.add_argument("--n3d", type=int, default=100_000)
    parser.add_argument("--steps3d", type=int, default=50, help="DEM steps timed (box3d)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = [time_case(paper2d, args.steps, args.exchanges)]
    if args.box3d:
        rows.append(time_case(box3d, args.steps3d, max(1, args.exchanges // 5), n=args.n3d))
    for r in rows:
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{r['case']}: {r['n_particles']} grains, n = {r['interval']} DEM steps per "
                  f"fluid step; DEM only {r['dem_s_per_sim_s']:.3g} s per simulated s, coupled "
                  f"{r['coupled_s_per_sim_s']:.3g} (x{r['ratio']:.2f}); one exchange "
                  f"{r['exchange_s'] * 1e3:.3g} ms, {100 * r['fluid_share']:.1f} % of the coupled "
                  "time")


if __name__ == "__main__":
    main()
