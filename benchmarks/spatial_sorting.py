"""What spatial sorting buys: the settled bed of ``dem_throughput.py`` (N = 1e5, one thread)
timed in lattice order, with its rows scrambled (as after pouring or random placement), and
after ``Simulation.sort_particles()``; also prints the cost of one sort.

    PYTHONPATH=src python benchmarks/spatial_sorting.py      # about a minute
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import dem_throughput as b  # noqa: E402

N = 100_000
STEPS = 50


def bench(sim, label):
    t0 = time.perf_counter()
    for _ in range(STEPS):
        sim.step()
    dt = (time.perf_counter() - t0) / STEPS
    print(f"{label:>22}: {dt * 1e3:6.1f} ms/step, {N / dt:.3e} particle-steps/s")


def main():
    sim, _ = b.make_simulation(N, 1, "kelvin_voigt", "sc")
    sim.system.sort_interval = 0  # sort by hand below
    for _ in range(20):
        sim.step()
    bench(sim, "lattice order")
    sim.state.particles.permute(np.random.default_rng(0).permutation(N))
    sim.rebuild_neighbors()
    for _ in range(5):
        sim.step()
    bench(sim, "scrambled rows")
    t0 = time.perf_counter()
    sim.sort_particles()
    print(f"{'one sort_particles()':>22}: {(time.perf_counter() - t0) * 1e3:6.0f} ms")
    for _ in range(5):
        sim.step()
    bench(sim, "after sort_particles")


if __name__ == "__main__":
    main()
