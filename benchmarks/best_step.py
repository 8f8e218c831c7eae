"""Best step time of the settled bed of ``dem_throughput.py``, for before/after comparisons.

What it measures
    The bed of ``dem_throughput.py`` (N grains, its contact model, built and relaxed the same
    way), then ``--blocks`` blocks of ``--steps`` steps; prints the best block's time per step
    [ms]. On a noisy machine the best block is steadier than the mean. To compare two versions
    side by side, alternate them in one session, e.g. with a second checkout in ../old:

        for i in 1 2 3 4; do for tree in ../old .; do
          PYTHONPATH=$tree/src python benchmarks/best_step.py --model kelvin_voigt --threads 1
        done; done

    and compare the medians over the rounds (docs/performance.md).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dem_throughput as bench  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", choices=sorted(bench.CONTACT_MODELS), default="kelvin_voigt")
    ap.add_argument("--blocks", type=int, default=25)
    ap.add_argument("--steps", type=int, default=40, help="steps per block")
    args = ap.parse_args()
    sim, _ = bench.make_simulation(args.n, args.threads, args.model, "sc")
    bench.relax_bed(sim, 300)
    sim.run_steps(20)
    best = float("inf")
    for _ in range(args.blocks):
        t = time.perf_counter()
        sim.run_steps(args.steps)
        best = min(best, (time.perf_counter() - t) / args.steps)
    import lubdem

    print(f"{Path(lubdem.__file__).parents[2].name} {args.model} n={args.n} "
          f"threads={args.threads} best_ms_per_step {best * 1e3:.4f}")


if __name__ == "__main__":
    main()
