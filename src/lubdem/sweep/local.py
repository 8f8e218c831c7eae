"""A sweep on this machine only: ``run_sweep`` on a LocalCluster (kept for callers of the
process-pool version, whose names live on here)."""

from __future__ import annotations

from pathlib import Path

from lubdem.sweep.point import POINTS, finished, point_dir, run_point  # noqa: F401
from lubdem.sweep.run import run_sweep
from lubdem.sweep.spec import Point, Sweep


def run_sweep_local(sweep: Sweep, points: list[Point], out: str | Path, *,
                    workers: int | None = None, progress: bool = True) -> list[dict]:
    """Run every point not already done on ``workers`` local processes (default: one per
    core); returns one row per point (see ``results.py``)."""
    return run_sweep(sweep, points, out, workers=workers, progress=progress)
