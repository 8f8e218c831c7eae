"""Steps per second of a small fluid-coupled system, run as a user runs it.

What it measures
    ``examples/sediment_transport.toml`` (400 grains, 2D, a 80 x 16 fluid grid with two-way
    coupling every 34 DEM steps, 0.025 Pa s, dt = 25 us), run through ``runner.run_config``
    with its outputs (series, frames, clumps), for ``--duration`` simulated seconds from the
    release, after an untimed run of the same length that fills the kernel cache. Cases:
    ``lubricated`` (the example's ``lubrication_rough``) and ``kelvin_voigt`` (the same grains
    with the dry contact, friction 0.4). Prints, per case: DEM steps per second of wall time,
    the fluid exchanges and their mean cost [ms], and their share of the run.

    To compare two versions side by side, alternate them in one session, e.g. with a second
    checkout in ../old:

        for i in 1 2 3; do for tree in ../old .; do
          PYTHONPATH=$tree/src python benchmarks/small_system.py
        done; done

How long it takes
    About a minute with a warm kernel cache (``--duration 0.5``); the first run compiles.

``--json`` prints one JSON object per case (keys: tree, case, steps, wall_s,
steps_per_s, exchanges, exchange_ms, exchange_share).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from lubdem.config import load_config
from lubdem.coupling import GridFluid
from lubdem.runner import run_config

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sediment_transport.toml"
CASES = {
    "lubricated": {},
    "kelvin_voigt": {"model": "kelvin_voigt", "restitution": 0.5, "collision_time": 1e-3,
                     "friction": 0.4},
}


def config(case: str, duration: float):
    """The example's config, run for ``duration`` [s] with the case's [contact] table."""
    cfg = load_config(EXAMPLE)[0]
    data = cfg.model_dump()
    data["run"]["duration"] = duration
    if CASES[case]:
        data["contact"] = dict(CASES[case])
    return type(cfg).model_validate(data)


class ExchangeTimer:
    """Wraps ``GridFluid.exchange`` while in use: the calls and their wall time."""

    def __enter__(self):
        self.calls, self.seconds = 0, 0.0
        self._orig = GridFluid.exchange
        timer = self

        def timed(fluid, *args, **kwargs):
            t = time.perf_counter()
            try:
                return timer._orig(fluid, *args, **kwargs)
            finally:
                timer.calls += 1
                timer.seconds += time.perf_counter() - t

        GridFluid.exchange = timed
        return self

    def __exit__(self, *exc):
        GridFluid.exchange = self._orig


def time_case(case: str, duration: float) -> dict:
    cfg = config(case, duration)
    with tempfile.TemporaryDirectory() as tmp:
        run_config(cfg, Path(tmp) / "warm")  # compiles on the first run, then cached
        with ExchangeTimer() as ex:
            t = time.perf_counter()
            summary = run_config(cfg, Path(tmp) / "timed")
            wall = time.perf_counter() - t
    steps = int(round(duration / summary["dt"]))
    return {"case": case, "steps": steps, "wall_s": wall, "steps_per_s": steps / wall,
            "exchanges": ex.calls, "exchange_ms": 1e3 * ex.seconds / max(ex.calls, 1),
            "exchange_share": ex.seconds / wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated time [s]")
    ap.add_argument("--case", choices=sorted(CASES), nargs="+", default=list(CASES))
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import lubdem

    tree = Path(lubdem.__file__).parents[2].name
    for case in args.case:
        row = {"tree": tree, **time_case(case, args.duration)}
        if args.json:
            print(json.dumps(row))
        else:
            print(f"{tree} {case}: {row['steps']} steps in {row['wall_s']:.2f} s = "
                  f"{row['steps_per_s']:.0f} steps/s; {row['exchanges']} exchanges of "
                  f"{row['exchange_ms']:.2f} ms ({100 * row['exchange_share']:.0f} % of the run)")


if __name__ == "__main__":
    main()
