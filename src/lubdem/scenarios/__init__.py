"""Scenarios: what a run builds itself and what it measures and reports in summary.json.

Each module declares one ``registry.Scenario``; the built-in ones are registered here, in
the order the reference lists them. ``get(kind)`` is the class that measures the config's
``scenario.kind``.
"""

from __future__ import annotations

from lubdem.scenarios import (collision, drop_test, drum, fluidised, granular, hindered,
                              hopper, registry, sediment, settling)

for _module in (granular, collision, settling, drop_test, sediment, hopper, drum, hindered,
                fluidised):
    registry.register(_module.SCENARIO)


def get(kind: str):
    """The measuring class of ``scenario.kind``."""
    return registry.get(kind).measure
