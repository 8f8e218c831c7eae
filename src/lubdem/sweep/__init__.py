"""Parameter sweeps: a base config, the values to vary, one run directory per point."""

from lubdem.sweep.local import run_sweep_local
from lubdem.sweep.results import read_results, write_results
from lubdem.sweep.spec import Point, Sweep, load_sweep, parse_sweep

__all__ = ["Point", "Sweep", "load_sweep", "parse_sweep", "read_results", "run_sweep_local",
           "write_results"]
