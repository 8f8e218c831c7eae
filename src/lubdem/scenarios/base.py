"""What every scenario shares: its measurements survive a checkpoint; grains leave through
an outlet with their energy booked."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lubdem.analysis.energy import potential_energy
from lubdem.coupling.drag import DRAG_CLOSURES
from lubdem.coupling.grid_fluid import SCHEMES
from lubdem.coupling.interpolation import KERNELS

#: Types of the [scenario] keys ``closure``, ``scheme`` and ``kernel`` of a scenario that
#: builds its own fluid grid: the grid coupling's names for them (``grid_coupling``).
Closure = Literal[tuple(DRAG_CLOSURES)]
Scheme = Literal[SCHEMES]
Kernel = Literal[KERNELS]


class Checkpointed:
    """Keeps the measurements named in ``CHECKPOINT`` (plain attributes holding numbers,
    booleans, None or tuples of them) in checkpoints, as JSON, so a restarted run reports
    exactly what the uninterrupted one would."""

    CHECKPOINT: tuple[str, ...] = ()

    def state_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.CHECKPOINT}

    def load_state_dict(self, state: dict) -> None:
        for name in self.CHECKPOINT:
            value = state[name]
            setattr(self, name, tuple(value) if isinstance(value, list) else value)


class Sampling:
    """A sampling schedule: ``next_sample`` and ``sample_interval`` [s] (keep ``next_sample``
    in ``CHECKPOINT``)."""

    next_sample: float
    sample_interval: float

    def sample_due(self, t: float) -> bool:
        """Whether to sample at time ``t`` [s]; if so, the next sample is one interval on.
        (A step's time carries round-off, hence the relative slack.)"""
        if t < self.next_sample * (1.0 - 1e-12):
            return False
        self.next_sample = t + self.sample_interval
        return True


@dataclass(frozen=True)
class Removed:
    """What left the run through an outlet: how many grains, their kinetic energy and their
    kinetic plus potential energy [J] (the budget's ``outlet_energy``)."""

    count: int
    kinetic_energy: float
    energy: float


def remove_through_outlet(sim, out: np.ndarray) -> Removed:
    """Remove the particles where ``out`` is True, booking what they carry out."""
    p = sim.state.particles
    if not out.any():
        return Removed(0, 0.0, 0.0)
    leaving = p.take(out)
    ke = sum(leaving.kinetic_energy())
    pe = potential_energy(leaving, np.asarray(sim.system.gravity, float))
    return Removed(sim.remove_particles(out), ke, ke + pe)


def accumulate(sums: tuple, sample: tuple) -> tuple:
    """Running sums (tuples survive a checkpoint as ``Checkpointed`` attributes) plus one
    sample's terms."""
    return tuple(a + b for a, b in zip(sums, sample))


def column_gravity(cfg) -> list[float]:
    """A column periodic across x and y takes gravity along z: run.gravity, checked, or
    -9.81 m/s^2 [m/s^2]."""
    g = list(cfg.run.gravity) if cfg.run.gravity is not None else [0.0, 0.0, -9.81]
    if g[0] != 0.0 or g[1] != 0.0:
        raise ValueError(f"run.gravity = {g}: the column is periodic across; gravity must "
                         "point along z (default: -9.81 m/s^2)")
    return g


def periodic_column(cfg, lo, hi, *, walls, particles, grid):
    """``cfg`` with a column periodic across x and y over [lo, hi] [m]: its domain, walls,
    particle groups and fluid grid, and gravity along z (``column_gravity``)."""
    from lubdem.config import DomainConfig

    return cfg.model_copy(update={
        "run": cfg.run.model_copy(update={"gravity": column_gravity(cfg)}),
        "domain": DomainConfig(lo=lo, hi=hi, periodic=[True, True, False]),
        "walls": walls, "particles": particles,
        "fluid": cfg.fluid.model_copy(update={"grid": grid})})


def grid_coupling(sc) -> dict:
    """The [fluid.grid] coupling keys of a scenario's own grid, from its [scenario] keys
    ``fluid_interval``, ``closure``, ``scheme`` and ``kernel``."""
    return {"interval": sc.fluid_interval, "closure": sc.closure, "scheme": sc.scheme,
            "kernel": sc.kernel}
