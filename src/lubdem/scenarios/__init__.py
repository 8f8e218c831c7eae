"""Scenarios: what a run measures and reports in ``summary.json``.

A scenario is built from the simulation and is called after every step (``observe``); at the
end ``summary`` returns its scalar results; an optional ``series_row(sim)`` adds
columns to each run.h5 time-series row. A scenario with a true ``done`` attribute ends
the run early (the drop test stops at its rebound apex). ``get(kind)`` looks a scenario up by the config's
``scenario.kind``.
"""

from __future__ import annotations

from lubdem.scenarios.collision import CollisionScenario
from lubdem.scenarios.drop_test import DropTestScenario
from lubdem.scenarios.drum import RotatingDrumScenario
from lubdem.scenarios.granular import GranularScenario
from lubdem.scenarios.hopper import HopperDischargeScenario
from lubdem.scenarios.sediment import SedimentScenario
from lubdem.scenarios.settling import SettlingScenario

SCENARIOS = {"granular": GranularScenario, "collision": CollisionScenario,
             "drop_test": DropTestScenario, "settling": SettlingScenario,
             "sediment_transport": SedimentScenario,
             "hopper_discharge": HopperDischargeScenario,
             "rotating_drum": RotatingDrumScenario}


def get(kind: str):
    return SCENARIOS[kind]
