"""Random placement (``layout = "random"``): seconds to place N beads (d = 1.8-2.2 mm) in the
hopper example's 48 x 48 mm fill region, on the cell grid and, side by side, checking every
placed bead as the placement did before (the same placements: tests/test_placement.py).

    python benchmarks/placement.py [--brute-max N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from lubdem.placement import random_positions
from lubdem.testing import placement_reference


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--brute-max", type=int, default=19000,
                    help="largest N also placed by checking every bead (slow)")
    args = ap.parse_args()
    random_positions(np.full(2, 1e-3), [0, 0, 0], [1, 1, 1], np.random.default_rng(0))  # compile
    print(f"{'N':>6} {'height [m]':>10} {'grid [s]':>9} {'every bead [s]':>15}")
    for n in (2000, 19000):
        radii = np.random.default_rng(1).uniform(0.9e-3, 1.1e-3, n)
        hi = [0.048, 0.048, 0.16 * n / 19000]
        t0 = time.perf_counter()
        random_positions(radii, [0, 0, 0], hi, np.random.default_rng(2))
        grid = time.perf_counter() - t0
        brute = float("nan")
        if n <= args.brute_max:
            t0 = time.perf_counter()
            placement_reference(radii, [0, 0, 0], hi, np.random.default_rng(2))
            brute = time.perf_counter() - t0
        print(f"{n:>6} {hi[2]:>10.4f} {grid:>9.3f} {brute:>15.2f}")


if __name__ == "__main__":
    main()
