"""Energies of the particle system [J]."""

from __future__ import annotations

import numpy as np

from lubdem.state import ParticleState


def potential_energy(p: ParticleState, g: np.ndarray) -> float:
    """Gravitational potential energy -sum m g.x [J] (zero at the origin)."""
    return float(-np.sum(p.mass * (p.x @ g)))


def energy_row(sim) -> dict[str, float]:
    """One time-series row: time and the energy terms of the run."""
    p = sim.state.particles
    et, er = p.kinetic_energy()
    g = sim.system.gravity
    row = {
        "time": sim.state.time,
        "n_particles": float(p.n),
        "kinetic_energy": et,
        "rotational_energy": er,
        "potential_energy": potential_energy(p, g),
        "elastic_energy": sim.diagnostics["elastic_energy"],
    }
    row.update({k: float(v) for k, v in sim.state.energy.items()})
    return row
