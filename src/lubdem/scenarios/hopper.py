"""Discharge of a silo or hopper through its orifice, against Beverloo's law.

The config builds the silo from walls and fills it; the wall named ``plug`` closes the orifice
until its ``remove_at``. As it opens, the bed's bulk density rho_b is measured in the box
``packing_lo``..``packing_hi`` (the mass of the grains whose centres lie in it over its
volume) and the mass in the run M0 is taken. Every ``sample_interval`` the grains whose centre
has fallen ``sink_depth`` below the outlet plane are counted as discharged and removed, their
energy booked as the budget's ``outlet_energy``. The discharged mass m(t) is fit by least
squares with a line while it lies within ``fit_range`` (fractions of M0): its slope is
``discharge_rate`` [kg/s], and the slopes over the lower and upper half of that range show
whether the flow was steady. The run ends once m(t) leaves the range.

Beverloo's law for a flat-bottomed silo (Beverloo, Leniger & van de Velde 1961; Nedderman,
"Statics and kinematics of granular materials", 1992, ch. 10):

    W = C rho_b sqrt(g) (D - k d)^(5/2),   C = 0.58, k = 1.4 in 3D,

with D the orifice's diameter and d the grains' mean diameter, is ``beverloo_rate``;
``beverloo_ratio`` is the measured rate over it.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from lubdem.analysis.energy import BUDGET_RESIDUALS, BUDGET_TERMS, energy_budget, energy_row
from lubdem.coupling.still_fluid import added_mass
from lubdem.scenarios.base import Checkpointed, Sampling, accumulate, remove_through_outlet
from lubdem.scenarios.registry import Scenario
from lubdem.schema import PosFloat, Strict, Vec

#: Beverloo's discharge coefficient and empty-annulus factor (3D, flat-bottomed silo).
BEVERLOO_C = 0.58
BEVERLOO_K = 1.4


class HopperDischargeConfig(Strict):
    """Build the silo from [[walls]] and fill it from [[particles]]; the wall named ``plug``
    closes the orifice until its ``remove_at``. Heights are measured against gravity."""

    kind: Literal["hopper_discharge"]
    plug: str
    """The wall that closes the orifice; its remove_at [s] opens it."""
    orifice_diameter: PosFloat
    """[m], for Beverloo's law."""
    outlet_height: float
    """Height of the orifice's plane [m]."""
    sink_depth: PosFloat | None = None
    """Grains whose centre falls this far below the outlet are counted and removed [m];
    default the orifice's diameter."""
    fit_range: Annotated[list[Annotated[float, Field(gt=0, lt=1)]],
                         Field(min_length=2, max_length=2)] = [0.05, 0.25]
    """The discharged mass is fit by a line between these fractions of the mass at opening."""
    packing_lo: Vec
    """Lower corner of the box [m] in which the bed's bulk density is measured as the
    orifice opens (inside the bed, clear of its walls and free surface)."""
    packing_hi: Vec
    """Its upper corner [m]."""
    sample_interval: PosFloat = 2e-3
    """Time between counts (and removals) [s]."""

    @model_validator(mode="after")
    def _check(self):
        if not self.fit_range[0] < self.fit_range[1]:
            raise ValueError(f"fit_range {self.fit_range} must be [low, high]")
        if len(self.packing_lo) != len(self.packing_hi) or any(
                a >= b for a, b in zip(self.packing_lo, self.packing_hi)):
            raise ValueError(f"packing box {self.packing_lo} .. {self.packing_hi} must have "
                             "lo < hi on every axis")
        return self


def check(cfg) -> None:
    """The plug is a wall that is removed; the packing box has the run's dimension."""
    sc = cfg.scenario
    plug = next((w for w in cfg.walls if w.name == sc.plug), None)
    if plug is None or getattr(plug, "remove_at", None) is None:
        raise ValueError(f"scenario.plug: no wall named '{sc.plug}' with a remove_at "
                         "[s] (the time the orifice opens)")
    if len(sc.packing_lo) != cfg.run.dim:
        raise ValueError(f"scenario.packing_lo/hi need {cfg.run.dim} components")


def beverloo_rate(bulk_density: float, g: float, orifice: float, grain: float) -> float:
    """Beverloo's mass flow rate [kg/s] through a round orifice of diameter ``orifice`` [m]
    for grains of diameter ``grain`` [m] at ``bulk_density`` [kg/m^3] under gravity ``g``
    [m/s^2]; 0 where the orifice is narrower than k d."""
    return BEVERLOO_C * bulk_density * math.sqrt(g) * max(orifice - BEVERLOO_K * grain, 0.0) ** 2.5


def _slope(sums) -> float | None:
    """Least-squares slope of m against t from the sums (n, St, Sm, Stt, Stm)."""
    n, st, sm, stt, stm = sums
    den = n * stt - st * st
    return (n * stm - st * sm) / den if n >= 3 and den > 0.0 else None


class HopperDischargeScenario(Sampling, Checkpointed):
    CHECKPOINT = ("open_time", "opened", "mass_open", "bulk_density", "grain_diameter",
                  "kinetic_energy_open", "discharged_mass", "grains_discharged",
                  "outlet_energy", "next_sample", "fit_sums", "lower_sums", "upper_sums",
                  "done", "start_row")

    def __init__(self, sim, cfg):
        sc = cfg.scenario
        self.sim = sim
        g = np.asarray(sim.system.gravity, float)
        self.g = float(np.linalg.norm(g))
        if self.g == 0.0:
            raise ValueError("scenario 'hopper_discharge' needs gravity")
        self.up = -g / self.g
        self.orifice = sc.orifice_diameter
        self.sink = sc.outlet_height - (sc.sink_depth if sc.sink_depth is not None
                                        else sc.orifice_diameter)
        self.fit_range = tuple(sc.fit_range)
        self.packing_lo, self.packing_hi = np.asarray(sc.packing_lo), np.asarray(sc.packing_hi)
        self.sample_interval = sc.sample_interval
        self.open_time = next(w.remove_at for w in cfg.walls if w.name == sc.plug)
        f = cfg.fluid
        self.added = (f.added_mass, f.density) if f is not None else (0.0, 0.0)
        self.opened = False
        self.mass_open = self.bulk_density = self.grain_diameter = None
        self.kinetic_energy_open = None
        self.discharged_mass = 0.0
        self.grains_discharged = 0
        self.outlet_energy = 0.0
        self.next_sample = self.open_time
        self.fit_sums = self.lower_sums = self.upper_sums = (0, 0.0, 0.0, 0.0, 0.0)
        self.done = False
        self.start_row = energy_row(sim)

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.start_row = dict(self.start_row)

    # -- per step -------------------------------------------------------------------------
    def observe(self, sim) -> None:
        t = sim.state.time
        if not self.sample_due(t):
            return
        p = sim.state.particles
        if not self.opened:
            self._open(p)
        out = (p.x @ self.up) < self.sink
        self.discharged_mass += float(self.own_mass(p)[out].sum())
        gone = remove_through_outlet(sim, out)
        self.grains_discharged += gone.count
        self.outlet_energy += gone.energy
        fraction = self.discharged_mass / self.mass_open
        lo, hi = self.fit_range
        if fraction > hi:
            self.done = True
        elif fraction >= lo:
            sample = (1, t, self.discharged_mass, t * t, t * self.discharged_mass)
            self.fit_sums = accumulate(self.fit_sums, sample)
            if fraction < 0.5 * (lo + hi):
                self.lower_sums = accumulate(self.lower_sums, sample)
            else:
                self.upper_sums = accumulate(self.upper_sums, sample)

    def own_mass(self, p) -> np.ndarray:
        """The grains' own mass [kg] (the mass column also carries any added mass)."""
        return p.mass - added_mass(p.radius, *self.added)

    def _open(self, p) -> None:
        """The bed as the orifice opens: its mass, bulk density, mean grain diameter and kinetic
        energy (how still it was)."""
        self.opened = True
        mass = self.own_mass(p)
        self.mass_open = float(mass.sum())
        inside = np.all((p.x >= self.packing_lo) & (p.x <= self.packing_hi), axis=1)
        self.bulk_density = float(mass[inside].sum() / np.prod(self.packing_hi -
                                                                self.packing_lo))
        self.grain_diameter = float(2.0 * p.radius.mean())
        self.kinetic_energy_open = float(sum(p.kinetic_energy()))

    # -- outputs --------------------------------------------------------------------------
    def series_row(self, sim) -> dict:
        return {"discharged_mass": self.discharged_mass,
                "grains_discharged": float(self.grains_discharged)}

    def summary(self) -> dict:
        rate = _slope(self.fit_sums)
        theory = (beverloo_rate(self.bulk_density, self.g, self.orifice, self.grain_diameter)
                  if self.opened else None)
        budget = energy_budget(self.start_row, energy_row(self.sim), self.outlet_energy)
        return {
            "discharge_rate": rate,
            "discharge_rate_lower_half": _slope(self.lower_sums),
            "discharge_rate_upper_half": _slope(self.upper_sums),
            "fit_samples": int(self.fit_sums[0]),
            "reached_fit_end": bool(self.done),
            "beverloo_rate": theory,
            "beverloo_ratio": rate / theory if rate is not None and theory else None,
            "bulk_density": self.bulk_density,
            "grain_diameter": self.grain_diameter,
            "orifice_diameter": self.orifice,
            "open_time": self.open_time,
            "mass_at_opening": self.mass_open,
            "kinetic_energy_at_opening": self.kinetic_energy_open,
            "discharged_mass": self.discharged_mass,
            "grains_discharged": self.grains_discharged,
            "grains_left": int(self.sim.state.particles.n),
            **{f"budget_{k}": budget[k] for k in (*BUDGET_TERMS, *BUDGET_RESIDUALS)},
        }


SCENARIO = Scenario(
    kind="hopper_discharge", config=HopperDischargeConfig, measure=HopperDischargeScenario,
    check=check, example="hopper_discharge.toml",
    doc="Grains drain from a silo or hopper that `[[walls]]` build and `[[particles]]` fill. "
        "The run ends once the discharged mass passes the fit range. Reports "
        "`discharge_rate` [kg/s] (the fit's slope), `discharge_rate_lower_half` and "
        "`discharge_rate_upper_half` (over each half of the range: a steady flow gives the "
        "same), `fit_samples`, `reached_fit_end`, `beverloo_rate` [kg/s] (Beverloo's law "
        "W = C rho_b sqrt(g) (D - k d)^(5/2), C = 0.58, k = 1.4, d the mean grain diameter), "
        "`beverloo_ratio` (measured over Beverloo), `bulk_density` [kg/m^3], "
        "`grain_diameter`, `orifice_diameter` [m], `open_time` [s], `mass_at_opening`, "
        "`discharged_mass` [kg], `kinetic_energy_at_opening` [J] (how still the bed was), "
        "`grains_discharged`, `grains_left` and the energy budget (`budget_*`, as for "
        "`sediment_transport`, with the removed grains' energy as `budget_outlet_energy`). "
        "`run.h5 /series` gains `discharged_mass` [kg] and `grains_discharged`.")
