"""Sediment transport (paper Sec. 4, physics.md sec. 8): grains released at random in a square
above a smooth bed settle through a channel flow and are carried along the bed.

The channel (``channel``): x in [0, L] downstream, y in [0, H] up (gravity along -y, also
in 3D); in 3D z in [0, W] across, periodic for grains and fluid. Fluid faces: uniform
inflow U at x = 0, outflow at x = L, no-slip bed at y = 0, free-slip (or no-slip) top at
y = H. Grain walls: the bed, the top and the inlet face; the outlet is open. A grain whose
centre passes ``L - OUTLET_MARGIN r`` is counted and removed at the end of that step, before
the next step's fluid exchange (its volume never reaches past the grid's end).

Measured, in ``summary.json`` and as time-series columns of run.h5:
- kinetic energy per particle: translational KE of the grains in the channel over the initial
  count N0 (``ke_per_particle`` [J]; rotational apart, ``rotational_ke_per_particle``) and its
  time integral ``cumulative_ke`` [J s] (the paper's Figs. 14-16), sampled every step;
- the energy budget (``analysis.sediment.energy_budget``): work of drag and pressure (from
  ``GridFluid.work``), contact dissipation by mechanism, gravity, elastic energy and the energy
  carried out at the outlet (``outlet_energy``: kinetic + potential of removed grains);
- clumps (``analysis.clumps``): every ``sample_interval`` the pairs with surface gap below
  g_ref = ``clump_gap``; a pair that has stayed so for ``clump_time`` is bonded; clumps are
  connected groups of bonded grains (>= 2). A clump is on the bed when a member's gap to the
  bed is below g_ref, else suspended. Reported: counts, members, and a size histogram per
  sample (``clumps_size_*`` columns);
- ``grains_outlet``, ``grains_in_channel``, ``grains_on_bed``.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from lubdem.analysis.clumps import ClumpTracker
from lubdem.analysis.energy import BUDGET_RESIDUALS, BUDGET_TERMS, energy_budget, energy_row
from lubdem.coupling import terminal_velocity
from lubdem.coupling.drag import drag_closure, particle_coefficient
from lubdem.coupling.porosity import MIN_POROSITY
from lubdem.scenarios.base import Checkpointed, Sampling, remove_through_outlet
from lubdem.scenarios.registry import Scenario, own_grains, own_walls
from lubdem.schema import PosFloat, Strict
from lubdem.state import kinetic_energies

#: Grains are removed when their centre passes this many radii before the outlet face.
OUTLET_MARGIN = 2.0
#: Default clump gap g_ref as a fraction of the grain radius (the default lubrication shell).
CLUMP_GAP_RATIO = 0.1
#: Fluid step as a fraction of the shortest drag relaxation time and of the explicit limit.
FLUID_STEP_SAFETY = 0.8
#: Speed scale of the explicit limit over (inflow + terminal settling speed): measured flows
#: reached 3.8 x the inflow in water at 0.15 m/s, with grains settling at 0.27 m/s.
FLOW_SPEED_FACTOR = 2.0


class SedimentTransportConfig(Strict):
    """Grains released in a channel of flowing fluid settle onto a smooth bed and are carried
    along it. The scenario builds the channel, its walls, the fluid grid and the grains
    itself: give [fluid] (viscosity, density) and [contact] only. x runs downstream, y up; in
    3D z spans the channel's width, periodic."""

    kind: Literal["sediment_transport"]
    material: str
    """The grains' material (its density)."""
    wall_material: str
    """The bed's (and the other walls') material."""
    count: Annotated[int, Field(ge=1, le=100_000)] = 200
    """Number of grains."""
    radius: PosFloat = 1e-3
    """Grain radius [m]."""
    inflow_velocity: PosFloat = 0.15
    """Uniform inflow at the left face [m/s]."""
    channel_length: PosFloat = 0.4
    """[m]"""
    channel_height: PosFloat = 0.08
    """[m]"""
    channel_width: PosFloat = 0.02
    """3D only: the periodic span across the flow [m]."""
    release_lo: Annotated[list[float], Field(min_length=2, max_length=2)] = [0.02, 0.005]
    """Lower corner (x, y) of the square the grains start in [m]."""
    release_size: PosFloat = 0.06
    """Side of that square [m]."""
    cell_size: PosFloat = 0.005
    """Fluid cell edge, rounded to fit the channel [m]."""
    top: Literal["free_slip", "no_slip"] = "free_slip"
    """The fluid's top face."""
    fluid_interval: Annotated[int, Field(ge=1)] | None = None
    """DEM steps per fluid step; default: the largest that keeps the fluid step below half
    the drag relaxation time of a grain at the porosity clamp and below half the fluid's
    explicit limit at the inflow speed."""
    clump_gap: PosFloat | None = None
    """Clump gap g_ref [m]; default 0.1 x radius (the default lubrication shell)."""
    clump_time: PosFloat = 0.05
    """T_ref: how long a gap must stay below g_ref to bond [s]."""
    sample_interval: PosFloat = 0.005
    """Time between clump samples [s]."""

    @model_validator(mode="after")
    def _release(self):
        x0, y0 = self.release_lo
        if x0 < 2 * self.radius or y0 < 0 or (x0 + self.release_size > self.channel_length
                                              or y0 + self.release_size > self.channel_height):
            raise ValueError(f"release square at {self.release_lo} of side {self.release_size} "
                             f"m must lie inside the channel ({self.channel_length} x "
                             f"{self.channel_height} m) and off the inlet wall")
        return self


def channel(cfg):
    """(lo, hi, periodic) of the channel [m] for ``cfg.run.dim``."""
    sc = cfg.scenario
    if cfg.run.dim == 2:
        return [0.0, 0.0], [sc.channel_length, sc.channel_height], [False, False]
    return ([0.0, 0.0, 0.0], [sc.channel_length, sc.channel_height, sc.channel_width],
            [False, False, True])


def fluid_interval(cfg, dt: float) -> int:
    """DEM steps per fluid step: ``scenario.fluid_interval``, or the largest keeping the fluid
    step below ``FLUID_STEP_SAFETY`` x the drag relaxation time m / K of a grain at the
    porosity clamp with the inflow speed as slip, and x the fluid's explicit limit at the
    speed scale ``FLOW_SPEED_FACTOR`` x (inflow + a grain's terminal settling speed): the
    grains drag the fluid down with them and the flow speeds up around them."""
    sc = cfg.scenario
    if sc.fluid_interval is not None:
        return sc.fluid_interval
    f = cfg.fluid
    rho_p = next(m.density for m in cfg.materials if m.name == sc.material)
    d = 2.0 * sc.radius
    vol = math.pi / 6.0 * d**3
    e = MIN_POROSITY
    slip = np.array([sc.inflow_velocity])
    beta = float(drag_closure("ergun_wen_yu")(np.array([e]), slip, d, f.density,
                                              f.viscosity)[0])
    relax = rho_p * vol / float(particle_coefficient(beta, e, vol))
    h = min(sc.cell_size, sc.channel_height / round(sc.channel_height / sc.cell_size))
    nu = f.viscosity / f.density
    g = 9.81 if cfg.run.gravity is None else math.hypot(*cfg.run.gravity)
    speed = FLOW_SPEED_FACTOR * (sc.inflow_velocity +
                                 terminal_velocity(d, rho_p, f.density, f.viscosity, g))
    explicit = 1.0 / (speed / h + 2.0 * nu * cfg.run.dim / h**2)
    return max(1, int(FLUID_STEP_SAFETY * min(relax, explicit) / dt))


def with_fluid_interval(cfg, dt: float):
    """An expanded config with its grid's interval set for the DEM step dt [s]
    (``fluid_interval``)."""
    grid = cfg.fluid.grid.model_copy(update={"interval": fluid_interval(cfg, dt)})
    return cfg.model_copy(update={"fluid": cfg.fluid.model_copy(update={"grid": grid})})


def expand(cfg):
    """The config with the channel's domain, walls, grains and fluid grid filled in (grains at
    random in the release square, from ``run.seed``: the same for every contact model). The
    grid's interval is set once the DEM step is known (``with_fluid_interval``)."""
    from lubdem.config import (MAX_GRID_CELLS, BoundariesConfig, DomainConfig, FaceConfig,
                               FluidGridConfig, ParticleGroupConfig, PlaneWallConfig)
    from lubdem.placement import random_positions

    sc, dim = cfg.scenario, cfg.run.dim
    lo, hi, periodic = channel(cfg)
    x0, y0 = sc.release_lo
    rlo = [x0, y0] + ([0.0] if dim == 3 else [])
    rhi = [x0 + sc.release_size, y0 + sc.release_size] + ([hi[2]] if dim == 3 else [])
    rng = np.random.default_rng(cfg.run.seed)
    x = random_positions(np.full(sc.count, sc.radius), rlo, rhi, rng)
    grains = ParticleGroupConfig(material=sc.material, layout="list", radius=sc.radius,
                                 positions=x.tolist())
    zero = [0.0] * dim
    e_x, e_y = [1.0] + [0.0] * (dim - 1), [0.0, 1.0] + [0.0] * (dim - 2)
    walls = [PlaneWallConfig(kind="plane", point=zero, normal=e_y, material=sc.wall_material,
                             name="bed"),
             PlaneWallConfig(kind="plane", point=[0.0, hi[1]] + zero[2:], normal=[-c for c in e_y],
                             material=sc.wall_material, name="top"),
             PlaneWallConfig(kind="plane", point=zero, normal=e_x, material=sc.wall_material,
                             name="inlet")]
    cells = [max(1, round((h - l) / sc.cell_size)) for l, h in zip(lo, hi)]
    if max(cells) > MAX_GRID_CELLS:
        raise ValueError(f"scenario.cell_size = {sc.cell_size} m gives {max(cells)} fluid cells "
                         f"along one side of the channel; the grid allows {MAX_GRID_CELLS} "
                         "(raise cell_size or shorten the channel)")
    faces = {"x_lo": FaceConfig(kind="inflow", velocity=[sc.inflow_velocity] + zero[1:]),
             "x_hi": FaceConfig(kind="outflow"), "y_lo": FaceConfig(kind="no_slip"),
             "y_hi": FaceConfig(kind=sc.top)}
    if dim == 3:
        faces.update(z_lo=FaceConfig(kind="periodic"), z_hi=FaceConfig(kind="periodic"))
    grid = FluidGridConfig(lo=lo, hi=hi, cells=cells, boundaries=BoundariesConfig(**faces))
    # Gravity acts down the channel's height (y) in 2D and 3D; along the periodic width it
    # would make the potential energy jump as grains wrap around.
    g = cfg.run.gravity if cfg.run.gravity is not None else [0.0, -9.81] + zero[2:]
    if dim == 3 and g[2] != 0.0:
        raise ValueError(f"run.gravity = {g}: the sediment channel's z axis is periodic (its "
                         "width); gravity must lie in the x-y plane (default: -9.81 m/s^2 "
                         "along y)")
    run = cfg.run.model_copy(update={"gravity": list(g)})
    return cfg.model_copy(update={
        "run": run,
        "domain": DomainConfig(lo=lo, hi=hi, periodic=periodic),
        "walls": walls, "particles": [grains],
        "fluid": cfg.fluid.model_copy(update={"grid": grid})})


class SedimentScenario(Sampling, Checkpointed):
    CHECKPOINT = ("n0", "cumulative_ke", "cumulative_rotational_ke", "outlet_count",
                  "outlet_energy", "outlet_kinetic_energy", "next_sample", "tracker_state",
                  "clump_summary", "peak_suspended_clumps", "suspended_clump_time",
                  "last_time", "start_row")

    def __init__(self, sim, cfg):
        sc = cfg.scenario
        self.x_out = sc.channel_length - OUTLET_MARGIN * sc.radius
        self.gap = sc.clump_gap if sc.clump_gap is not None else CLUMP_GAP_RATIO * sc.radius
        self.sample_interval = sc.sample_interval
        self.sim = sim
        p = sim.state.particles
        self.n0 = int(p.n)
        self.start_row = energy_row(sim)
        self.cumulative_ke = 0.0
        self.cumulative_rotational_ke = 0.0
        self.outlet_count = 0
        self.outlet_energy = 0.0
        self.outlet_kinetic_energy = 0.0
        self.next_sample = sim.state.time
        self.last_time = sim.state.time
        self.tracker = ClumpTracker(self.gap, sc.clump_time, dim=cfg.run.dim,
                                    period_z=sc.channel_width if cfg.run.dim == 3 else 0.0)
        self.tracker_state = self.tracker.state()
        self.clump_summary = self.tracker.classify(np.zeros((0, 2), np.int64),
                                                   np.zeros(0, np.int64), np.zeros(0, bool))
        self.peak_suspended_clumps = 0
        self.suspended_clump_time = 0.0  # time integral of the suspended-clump count [s]
        self.sample(sim)

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.tracker.load_state(self.tracker_state)
        self.clump_summary = dict(self.clump_summary)
        self.start_row = dict(self.start_row)

    # -- per step -------------------------------------------------------------------------
    def observe(self, sim) -> None:
        p = sim.state.particles
        t = sim.state.time
        dt = t - self.last_time
        self.last_time = t
        # KE of the grains in the channel over this step (rectangle rule on the step's end).
        et, er = kinetic_energies(p.mass, p.inertia, p.v, p.omega)
        self.cumulative_ke += dt * et / self.n0
        self.cumulative_rotational_ke += dt * er / self.n0
        out = p.x[:, 0] > self.x_out
        if out.any():
            gone = remove_through_outlet(sim, out)
            self.outlet_kinetic_energy += gone.kinetic_energy
            self.outlet_energy += gone.energy
            self.outlet_count += gone.count
        if self.sample_due(t):
            self.suspended_clump_time += self.sample_interval * \
                self.clump_summary["clumps_suspended"]
            self.sample(sim)

    def sample(self, sim) -> None:
        p = sim.state.particles
        bonded = self.tracker.update(p.id, p.x, p.radius, sim.state.time)
        on_bed = p.x[:, 1] - p.radius < self.gap
        self.clump_summary = self.tracker.classify(bonded, p.id, on_bed)
        self.peak_suspended_clumps = max(self.peak_suspended_clumps,
                                         self.clump_summary["clumps_suspended"])
        self.tracker_state = self.tracker.state()

    # -- outputs --------------------------------------------------------------------------
    def series_row(self, sim) -> dict:
        """Extra time-series columns of run.h5 (see the module docstring)."""
        p = sim.state.particles
        et, er = p.kinetic_energy()
        row = {"ke_per_particle": et / self.n0, "rotational_ke_per_particle": er / self.n0,
               "cumulative_ke": self.cumulative_ke, "grains_outlet": float(self.outlet_count),
               "grains_in_channel": float(p.n), "outlet_energy": self.outlet_energy}
        row.update({k: float(v) for k, v in self.clump_summary.items()})
        return row

    def budget(self) -> dict:
        """The energy budget from the start to now (``analysis.energy.energy_budget``)."""
        return energy_budget(self.start_row, energy_row(self.sim), self.outlet_energy)

    def summary(self) -> dict:
        p = self.sim.state.particles
        et, er = p.kinetic_energy()
        budget = self.budget()
        return {
            "initial_grains": self.n0,
            "grains_in_channel": int(p.n),
            "ke_per_particle": et / self.n0,
            "rotational_ke_per_particle": er / self.n0,
            **{f"budget_{k}": budget[k] for k in (*BUDGET_TERMS, *BUDGET_RESIDUALS)},
            "grains_outlet": self.outlet_count,
            "cumulative_ke": self.cumulative_ke,
            "cumulative_rotational_ke": self.cumulative_rotational_ke,
            "outlet_energy": self.outlet_energy,
            "outlet_kinetic_energy": self.outlet_kinetic_energy,
            "clump_gap": self.gap,
            "peak_suspended_clumps": self.peak_suspended_clumps,
            "suspended_clump_time": self.suspended_clump_time,
            **{k: int(v) for k, v in self.clump_summary.items()},
        }




SCENARIO = Scenario(
    kind="sediment_transport", config=SedimentTransportConfig, measure=SedimentScenario,
    builds=("domain", "walls", "particles", "fluid.grid"), needs_fluid=True,
    expand=expand, with_time_step=with_fluid_interval, example="sediment_transport.toml",
    grains=own_grains, wall_materials=own_walls,
    doc="The paper's Sec. 4. Gravity defaults to -9.81 m/s^2 along y, also in 3D. "
        "Reports `initial_grains`, `grains_in_channel`, `grains_outlet`, `ke_per_particle` "
        "and `cumulative_ke` (translational KE over N0 and its time integral), their "
        "rotational twins, the energy budget `budget_kinetic`, `budget_potential`, "
        "`budget_elastic`, `budget_drag_work`, `budget_pressure_work`, "
        "`budget_lubrication_dissipation`, `budget_dashpot_dissipation`, "
        "`budget_friction_dissipation`, `budget_outlet_energy`, `budget_residual`, "
        "`budget_relative_residual`, `budget_residual_over_smallest_dissipation`, "
        "`budget_smallest_dissipation_term` (the outlet's energy included), and the clumps: "
        "`clumps_suspended`, `clumps_on_bed`, `clumped_grains_suspended`, "
        "`clumped_grains_on_bed`, `grains_on_bed`, `largest_clump`, `peak_suspended_clumps`, "
        "`suspended_clump_time`, `suspended_size_*`, `bed_size_*` (definitions in "
        "[Theory](theory.md#sediment-transport)). `run.h5 /series` holds the same over time.")
