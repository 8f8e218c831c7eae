"""Energies of the particle system [J]."""

from __future__ import annotations

import numpy as np

from lubdem.simulation import LUBRICATION_AHEAD, WALL_WORK, WALL_WORK_AHEAD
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
    # Losses and works are booked for a force's whole kick interval when it is evaluated;
    # the part that the next step's opening half kick realises is taken off, so that the
    # row balances the energies at t exactly.
    row["lubrication_dissipation"] -= sim.diagnostics.get(LUBRICATION_AHEAD, 0.0)
    row[WALL_WORK] -= sim.diagnostics.get(WALL_WORK_AHEAD, 0.0)
    for prov in sim.system.providers:  # work of non-contact forces that book it [J]
        ahead = getattr(prov, "work_ahead", {})
        row.update({k: float(v) - ahead.get(k, 0.0) for k, v in getattr(prov, "work",
                                                                       {}).items()})
    return row


#: Terms of the energy budget (physics.md sec. 8), as keys of ``energy_budget``'s result.
BUDGET_TERMS = ("kinetic", "potential", "elastic", "drag_work", "pressure_work", "wall_work",
                "lubrication_dissipation", "dashpot_dissipation", "friction_dissipation",
                "outlet_energy")
#: What ``energy_budget`` adds about how well the budget closes.
BUDGET_RESIDUALS = ("residual", "relative_residual", "smallest_dissipation_term",
                    "residual_over_smallest_dissipation")


def energy_budget(start: dict, end: dict, outlet_energy: float = 0.0) -> dict[str, float]:
    """The energy budget between two ``energy_row`` rows [J]:

        dKE + dPE + dE_elastic = W_drag + W_pressure + W_wall - D_lub - D_dashpot - D_friction
                                 - E_out

    KE is translational plus rotational; ``outlet_energy`` E_out the kinetic plus potential
    energy of the particles removed in between. Returns the changes and works (keys
    ``BUDGET_TERMS``), ``residual`` (left minus right side), ``relative_residual``
    (residual over the sum of the absolute terms) and ``residual_over_smallest_dissipation``
    (over the smallest positive loss among ``DISSIPATION_TERMS``, named in
    ``smallest_dissipation_term``; both None where nothing dissipated)."""
    def delta(key):
        return float(end.get(key, 0.0)) - float(start.get(key, 0.0))

    terms = {
        "kinetic": delta("kinetic_energy") + delta("rotational_energy"),
        "potential": delta("potential_energy"),
        "elastic": delta("elastic_energy"),
        "drag_work": delta("drag_work"),
        "pressure_work": delta("pressure_work"),
        "wall_work": delta("wall_work"),
        "lubrication_dissipation": delta("lubrication_dissipation"),
        "dashpot_dissipation": delta("dashpot_dissipation"),
        "friction_dissipation": delta("friction_dissipation"),
        "outlet_energy": float(outlet_energy),
    }
    left = terms["kinetic"] + terms["potential"] + terms["elastic"]
    right = (terms["drag_work"] + terms["pressure_work"] + terms["wall_work"]
             - terms["lubrication_dissipation"]
             - terms["dashpot_dissipation"] - terms["friction_dissipation"]
             - terms["outlet_energy"])
    scale = sum(abs(v) for v in terms.values())
    losses = {k: v for k, v in ((name, _loss(terms, name)) for name in DISSIPATION_TERMS)
              if v > 0.0}
    smallest = min(losses, key=losses.get) if losses else None
    return {**terms, "residual": left - right,
            "relative_residual": (left - right) / scale if scale > 0 else 0.0,
            "smallest_dissipation_term": smallest,
            "residual_over_smallest_dissipation": ((left - right) / losses[smallest]
                                                   if smallest else None)}


#: The budget's dissipative terms: a residual must be small against each to resolve it.
DISSIPATION_TERMS = ("lubrication_dissipation", "dashpot_dissipation", "friction_dissipation",
                     "drag_work")


def _loss(terms: dict, name: str) -> float:
    """Energy [J] a dissipative term took out: the booked loss, or minus the drag's work."""
    return -terms[name] if name == "drag_work" else terms[name]
