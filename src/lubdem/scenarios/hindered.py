"""Hindered settling: a uniform suspension settles in a closed column, against
Richardson & Zaki's law.

The scenario builds the column itself (``expand``): periodic across (x and y, of side
``width``), closed by a floor and a lid (walls for the grains, no-slip faces for the fluid),
the grains on a simple lattice of the solid fraction phi asked for, filling the lower
``height`` of the column (each grain moved at random within its lattice cell, from
``run.seed``, so that no two touch). Released at rest, the suspension settles: its upper
front falls, a sediment grows from the floor, and in between the suspension keeps its solid
fraction and settles at one speed.

Measured every ``sample_interval`` from ``measure_from`` on, while the band of heights
``band`` (fractions of the initial height H0) lies inside the suspension (below the front and
above the sediment, each by ``BAND_MARGIN`` diameters):

- ``settling_velocity`` [m/s]: the mean downward velocity of the grains in the band, averaged
  over the samples (the closed column has no net volume flux, so this is the settling speed
  Richardson and Zaki's law gives);
- ``front_velocity`` [m/s]: the slope of the front's height over the same samples; the front
  is the mean height of the top layer (the highest N / n_z grains, n_z the lattice's layers).
  The sediment's top is where the grains, counted in slabs from the floor up, start to
  move (``sediment_top``).

Richardson & Zaki (1954): U = U_t (1 - phi)^n, with U_t the single grain's terminal speed in
unbounded fluid (``coupling.terminal_velocity``, Schiller-Naumann drag) and n from its
Reynolds number Re_t = rho_f U_t d / mu by Rowe's fit to their data (Rowe 1987, Chem. Eng.
Sci. 42, 2795): n = (4.7 + 0.41 Re_t^0.75) / (1 + 0.175 Re_t^0.75).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from lubdem.coupling import rowe_exponent, terminal_velocity
from lubdem.coupling.drag import closure_settling_velocity
from lubdem.scenarios.base import (Checkpointed, Closure, Kernel, Sampling, Scheme,
                                   accumulate, grid_coupling, periodic_column)
from lubdem.scenarios.registry import Scenario, own_grains, own_walls
from lubdem.schema import PosFloat, Strict

#: The band counts only while it lies this many grain diameters inside the suspension.
BAND_MARGIN = 3.0
#: A slab of grains settling slower than this fraction of the median slab belongs to the
#: sediment; slabs are ``SLAB`` grain diameters thick.
SEDIMENT_SPEED = 0.5
SLAB = 2.0


class HinderedSettlingConfig(Strict):
    """A uniform suspension settling in a closed column, periodic across. The scenario builds
    the column, its walls, the fluid grid and the grains itself: give [fluid] and [contact]
    only."""

    kind: Literal["hindered_settling"]
    material: str
    """The grains' material (its density)."""
    wall_material: str
    """The floor's and lid's material."""
    solid_fraction: Annotated[float, Field(gt=0, le=0.4)]
    """Initial solid fraction phi of the suspension."""
    radius: PosFloat = 1e-3
    """Grain radius [m]."""
    width: PosFloat = 0.016
    """Side of the periodic cross-section [m]."""
    height: PosFloat = 0.064
    """Initial height H0 of the suspension [m]."""
    headroom: Annotated[float, Field(ge=0)] = 0.008
    """Clear fluid above the suspension, below the lid [m]."""
    cell_size: PosFloat = 0.004
    """Fluid cell edge, rounded to fit the column [m]."""
    fluid_interval: Annotated[int, Field(ge=1)] = 5
    """DEM steps per fluid step."""
    closure: Closure = "ergun_wen_yu"
    """The drag closure."""
    scheme: Scheme = "cell_mean"
    """The coupling scheme (as ``[fluid.grid] scheme``)."""
    kernel: Kernel = "overlap"
    """How a grain's volume is spread on the cells (as ``[fluid.grid] kernel``)."""
    band: Annotated[list[Annotated[float, Field(ge=0, le=1)]],
                    Field(min_length=2, max_length=2)] = [0.35, 0.6]
    """The heights, as fractions of H0, between which the settling speed is measured."""
    measure_from: Annotated[float, Field(ge=0)] = 0.05
    """When the samples start [s], once the grains have reached their settling speed."""
    sample_interval: PosFloat = 0.002
    """Time between samples [s]."""

    @model_validator(mode="after")
    def _check(self):
        if not self.band[0] < self.band[1]:
            raise ValueError(f"band {self.band} must be [low, high]")
        if self.width < 4 * self.radius or self.height < 8 * self.radius:
            raise ValueError(f"the column ({self.width} m wide, {self.height} m high) must be "
                             "at least 2 diameters wide and 4 high")
        return self


def layout(sc) -> tuple[int, float, float, int]:
    """The lattice: n_a columns across, their spacing [m], the layers' spacing [m] (so that
    the suspension's solid fraction is phi) and the number of layers n_z."""
    vol = math.pi / 6.0 * (2.0 * sc.radius) ** 3
    pitch = (vol / sc.solid_fraction) ** (1.0 / 3.0)

    def spacing(n_a):  # (across, up) for n_a columns across
        return sc.width / n_a, vol * n_a * n_a / (sc.solid_fraction * sc.width**2)

    # the count across whose cells are the least flat
    n_a = max({max(1, int(sc.width // pitch)), max(1, int(sc.width // pitch) + 1)},
              key=lambda n: min(spacing(n)))
    across, up = spacing(n_a)
    return n_a, across, up, max(1, int(round(sc.height / up)))


def lattice(sc, rng: np.random.Generator) -> np.ndarray:
    """Grain centres [m] (n, 3) on the ``layout``, each moved uniformly within its cell by up
    to half the clearance between neighbours."""
    d = 2.0 * sc.radius
    n_a, across, up, n_z = layout(sc)
    if min(across, up) <= d:
        raise ValueError(f"scenario: solid_fraction = {sc.solid_fraction} does not fit "
                         f"{n_a} grains across the {sc.width} m column; widen it")
    i, j, k = np.meshgrid(np.arange(n_a), np.arange(n_a), np.arange(n_z), indexing="ij")
    x = np.stack([(i.ravel() + 0.5) * across, (j.ravel() + 0.5) * across,
                  (k.ravel() + 0.5) * up], axis=1)
    room = 0.5 * (np.array([across, across, up]) - d) * 0.999
    return x + rng.uniform(-1.0, 1.0, x.shape) * room


def column_height(sc) -> float:
    return sc.height + sc.headroom


def expand(cfg):
    """The config with the column's domain, floor and lid, grains and fluid grid."""
    from lubdem.config import (BoundariesConfig, FaceConfig, FluidGridConfig,
                               ParticleGroupConfig, PlaneWallConfig)

    sc = cfg.scenario
    x = lattice(sc, np.random.default_rng(cfg.run.seed))
    top = column_height(sc)
    lo, hi = [0.0, 0.0, 0.0], [sc.width, sc.width, top]
    grains = ParticleGroupConfig(material=sc.material, layout="list", radius=sc.radius,
                                 positions=x.tolist())
    walls = [PlaneWallConfig(kind="plane", point=[0.0, 0.0, 0.0], normal=[0.0, 0.0, 1.0],
                             material=sc.wall_material, name="floor"),
             PlaneWallConfig(kind="plane", point=[0.0, 0.0, top], normal=[0.0, 0.0, -1.0],
                             material=sc.wall_material, name="lid")]
    cells = [max(1, round((h - l) / sc.cell_size)) for l, h in zip(lo, hi)]
    periodic = FaceConfig(kind="periodic")
    faces = BoundariesConfig(x_lo=periodic, x_hi=periodic, y_lo=periodic, y_hi=periodic,
                             z_lo=FaceConfig(kind="no_slip"), z_hi=FaceConfig(kind="no_slip"))
    grid = FluidGridConfig(lo=lo, hi=hi, cells=cells, boundaries=faces, **grid_coupling(sc))
    return periodic_column(cfg, lo, hi, walls=walls, particles=[grains], grid=grid)


def check(cfg) -> None:
    if cfg.run.dim != 3:
        raise ValueError("scenario 'hindered_settling' is 3D: set run.dim = 3")


class HinderedSettlingScenario(Sampling, Checkpointed):
    CHECKPOINT = ("next_sample", "speed_sums", "front_sums", "front_start", "last_front",
                  "last_sediment", "done_measuring")

    def __init__(self, sim, cfg):
        sc = cfg.scenario
        self.sim = sim
        p = sim.state.particles
        self.d = 2.0 * sc.radius
        self.phi = sc.solid_fraction
        self.layer = max(1, p.n // layout(sc)[3])  # grains in a layer
        self.h0 = sc.height
        self.band = (sc.band[0] * sc.height, sc.band[1] * sc.height)
        self.sample_interval = sc.sample_interval
        f = cfg.fluid
        self.rho_f, self.mu = f.density, f.viscosity
        self.rho_p = next(m.density for m in cfg.materials if m.name == sc.material)
        self.closure = sc.closure
        self.g = float(np.linalg.norm(sim.system.gravity))
        self.next_sample = sim.state.time + sc.measure_from
        self.speed_sums = (0, 0.0, 0.0)  # n, sum U, sum U^2
        self.front_sums = (0, 0.0, 0.0, 0.0, 0.0)  # n, St, Sz, Stt, Stz
        self.front_start = None
        self.last_front = self.last_sediment = None
        self.done_measuring = False

    def front(self) -> float:
        """Mean height [m] of the top layer of grains."""
        z = self.sim.state.particles.x[:, 2]
        return float(np.partition(z, z.size - self.layer)[-self.layer:].mean())

    def sediment_top(self) -> float:
        """Height [m] of the sediment's top: the upper edge of the run of slabs (``SLAB``
        diameters thick, from the floor up) whose grains move down at less than
        ``SEDIMENT_SPEED`` x the median slab's speed; 0 while the lowest slab moves."""
        p = self.sim.state.particles
        slab = SLAB * self.d
        k = np.minimum((p.x[:, 2] // slab).astype(np.int64), int(self.h0 // slab) + 1)
        k = np.maximum(k, 0)
        count = np.bincount(k)
        down = np.bincount(k, weights=-p.v[:, 2]) / np.maximum(count, 1)
        moving = down[count > 0]
        slow = down < SEDIMENT_SPEED * float(np.median(moving))
        top = int(np.argmin(slow)) if not slow.all() else slow.size
        return top * slab

    def observe(self, sim) -> None:
        t = sim.state.time
        if self.done_measuring or not self.sample_due(t):
            return
        front, sediment = self.front(), self.sediment_top()
        self.last_front, self.last_sediment = front, sediment
        margin = BAND_MARGIN * self.d
        if front - margin < self.band[1] or sediment + margin > self.band[0]:
            self.done_measuring = self.speed_sums[0] > 0
            return
        z = sim.state.particles.x[:, 2]
        inside = (z >= self.band[0]) & (z <= self.band[1])
        u = float(-sim.state.particles.v[inside, 2].mean())
        self.speed_sums = accumulate(self.speed_sums, (1, u, u * u))
        self.front_sums = accumulate(self.front_sums, (1, t, front, t * t, t * front))

    def series_row(self, sim) -> dict:
        return {"front_height": self.front(), "sediment_height": self.sediment_top()}

    def summary(self) -> dict:
        n, s, ss = self.speed_sums
        speed = s / n if n else None
        spread = math.sqrt(max(ss / n - speed * speed, 0.0)) if n else None
        k, st, sz, stt, stz = self.front_sums
        den = k * stt - st * st
        front_speed = -(k * stz - st * sz) / den if k >= 3 and den > 0.0 else None
        u_t = terminal_velocity(self.d, self.rho_p, self.rho_f, self.mu, self.g)
        re_t = self.rho_f * u_t * self.d / self.mu
        exponent = rowe_exponent(re_t)
        rz = u_t * (1.0 - self.phi) ** exponent
        return {
            "settling_velocity": speed,
            "settling_velocity_std": spread,
            "front_velocity": front_speed,
            "richardson_zaki_velocity": rz,
            "richardson_zaki_exponent": exponent,
            "settling_ratio": speed / rz if speed is not None else None,
            "front_ratio": front_speed / rz if front_speed is not None else None,
            "closure_velocity": closure_settling_velocity(
                self.closure, self.phi, self.d, self.rho_p, self.rho_f, self.mu, self.g),
            "terminal_velocity": u_t,
            "terminal_reynolds": re_t,
            "solid_fraction": self.phi,
            "closure": self.closure,
            "particle_diameter": self.d,
            "particle_density": self.rho_p,
            "fluid_density": self.rho_f,
            "fluid_viscosity": self.mu,
            "gravity": self.g,
            "samples": int(n),
            "front_height": self.last_front,
            "sediment_height": self.last_sediment,
            "n_particles": int(self.sim.state.particles.n),
        }


SCENARIO = Scenario(
    kind="hindered_settling", config=HinderedSettlingConfig, measure=HinderedSettlingScenario,
    builds=("domain", "walls", "particles", "fluid.grid"), needs_fluid=True, check=check,
    expand=expand, example="hindered_settling.toml",
    grains=own_grains, wall_materials=own_walls,
    doc="Gravity defaults to -9.81 m/s^2 along z. Reports `settling_velocity` [m/s] (the "
        "band's mean downward grain velocity, averaged over the samples taken while the band "
        "lies inside the suspension) and `settling_velocity_std` (over the samples), "
        "`front_velocity` [m/s] (the top layer's descent), `richardson_zaki_velocity` "
        "(U_t (1 - phi)^n) with `richardson_zaki_exponent` n (Rowe 1987), `settling_ratio` "
        "and `front_ratio` (measured over Richardson-Zaki), `closure_velocity` [m/s] (the "
        "speed the drag closure alone gives a uniform suspension), `terminal_velocity` (U_t, "
        "Schiller-Naumann) and `terminal_reynolds`, `solid_fraction`, the set-up "
        "(`closure`, `particle_diameter` [m], `particle_density`, `fluid_density` [kg/m^3], "
        "`fluid_viscosity` [Pa s], `gravity` [m/s^2]), `samples`, "
        "`front_height` and `sediment_height` [m] at the last sample, and `n_particles`; "
        "`run.h5 /series` gains `front_height` and `sediment_height` [m] "
        "([validation](validation.md)).")
