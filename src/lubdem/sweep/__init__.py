"""Parameter sweeps: a base config, the values to vary, one run directory per point, run on
Dask distributed (a LocalCluster by default, or an existing scheduler)."""

from lubdem.sweep.cluster import ClusterError
from lubdem.sweep.point import run_point
from lubdem.sweep.results import read_results, write_results
from lubdem.sweep.run import run_sweep, run_sweeps
from lubdem.sweep.spec import Point, Sweep, load_sweep, parse_sweep

__all__ = ["ClusterError", "Point", "Sweep", "load_sweep", "parse_sweep", "read_results",
           "run_point", "run_sweep", "run_sweeps", "write_results"]
