"""What every scenario shares: its measurements survive a checkpoint; grains leave through
an outlet with their energy booked."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lubdem.analysis.energy import potential_energy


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
