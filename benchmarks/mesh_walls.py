"""Mesh walls benchmark: what a triangulated floor costs against a plane, by triangle count.

What it measures
    Grains poured onto a floor that is a plane, or a plane cut into 2 n^2 triangles, in one
    run each, side by side (in alternating order, ``--rounds`` rounds): the time per step
    [us] over a flowing stretch (grains falling, bouncing, colliding, with list rebuilds and
    contacts opening and closing), its ratio to the plane's, the time of one wall-list build,
    and the wall candidates listed per grain. Two series:

    * ``refined``: the grains' floor itself cut finer, 1e4 and 1e5 triangles
      (``--triangles``): each grain lists more, smaller triangles;
    * ``extended``: triangles of the 1e4 mesh's size, the mesh extended beyond the grains'
      floor to 1e5 triangles: the grains list the same triangles, so a step and a list build
      should cost what the 1e4 mesh's do (the elements are binned once, in a grid of their
      own: the mesh's size costs nothing per step).

The problem
    N grains (``--n``, default 4000) of r = 1 mm, density 2650 kg/m^3, on a simple cubic
    lattice of pitch 2.5 mm whose lowest layer lies 0.02 r above a square floor of side 0.2 m
    at z = 0 (6,400 sites a layer), periodic along x and y over the floor's extent, with
    random velocities of 0.2 m/s rms: they hit the floor, bounce and collide at once;
    Kelvin-Voigt contacts (e = 0.5, t_c = 1e-4 s, friction 0.5); dt = 2 us; gravity
    -9.81 m/s^2 along z. ``--steps`` steps (default 3000) after ``--warmup`` (default 500).

Run: python benchmarks/mesh_walls.py [--n N] [--triangles T ...] [--steps S]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from lubdem.placement import lattice_positions
from lubdem.testing import kv_spec, make_sim
from lubdem.walls import Domain, Walls
from lubdem.walls.mesh import Mesh

R, SIDE, PITCH, DT = 1e-3, 0.2, 2.5e-3, 2e-6


def square(n: int, cell: float) -> Mesh:
    """A floor from (0, 0) at z = 0, n x n cells of side ``cell`` [m], 2 n^2 triangles."""
    s = cell * np.arange(n + 1)
    xx, yy = np.meshgrid(s, s, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return Mesh(v, faces)


def cells_for(triangles: int) -> int:
    return max(1, round(math.sqrt(triangles / 2)))


def simulation(n_grains: int, triangles: int, cell: float | None = None):
    """Grains over a plane floor (triangles = 0), or a mesh of about ``triangles``: the
    grains' floor cut finer (cell None) or cells of side ``cell`` extended beyond it."""
    walls = Walls()
    if triangles:
        n = cells_for(triangles)
        walls.add_mesh(square(n, cell if cell is not None else SIDE / n), name="floor")
    else:
        walls.add_plane([0, 0, 0], [0, 0, 1], name="floor")
    x = lattice_positions(n_grains, [0.0, 0.0, 1.02 * R - PITCH / 2], [SIDE, SIDE, 1.0], PITCH)
    v = np.random.default_rng(0).normal(0.0, 0.2 / math.sqrt(3), x.shape)
    domain = Domain(3, (0.0, 0.0, 0.0), (SIDE, SIDE, 1.0), (True, True, False))
    return make_sim(x, v, radius=R, spec=kv_spec(0.5, friction=0.5, collision_time=1e-4),
                    dt=DT, gravity=[0, 0, -9.81], walls=walls, domain=domain)


def measure(n_grains: int, case: tuple, warmup: int, steps: int) -> dict:
    sim = simulation(n_grains, *case)
    sim.run_steps(warmup)
    builds = sim.state.pairs.builds
    t0 = time.perf_counter()
    sim.run_steps(steps)
    step = (time.perf_counter() - t0) / steps
    t0 = time.perf_counter()
    sim.rebuild_neighbors()
    build = time.perf_counter() - t0
    p = sim.state.particles
    touching = int((sim.system.walls.contacts(sim.state.time, p.x)[0] - p.radius[:, None]
                    < 0).sum())
    return {"step_us": 1e6 * step, "build_ms": 1e3 * build,
            "rebuilds": sim.state.pairs.builds - builds,
            "candidates_per_grain": sim.state.pairs.nwall / p.n, "touching": touching}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=4000)
    ap.add_argument("--triangles", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    small = min(args.triangles)
    cases = {"plane": (0, None)}
    cases.update({f"refined {2 * cells_for(t) ** 2}": (t, None) for t in args.triangles})
    cases.update({f"extended {2 * cells_for(t) ** 2}": (t, SIDE / cells_for(small))
                  for t in args.triangles if t > small})
    measure(200, (max(args.triangles), None), 10, 10)  # compile (the kernels cache on disk)
    rows: dict[str, list[dict]] = {name: [] for name in cases}
    names = list(cases)
    for r in range(args.rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            rows[name].append(measure(args.n, cases[name], args.warmup, args.steps))
    plane = min(m["step_us"] for m in rows["plane"])
    print(f"{args.n} grains, {args.steps} steps after {args.warmup}, best of {args.rounds}")
    print(f"{'floor (triangles)':>18} {'us/step':>9} {'x plane':>8} {'build ms':>9} "
          f"{'rebuilds':>9} {'listed/grain':>13} {'touching':>9}")
    for name in names:
        best = min(rows[name], key=lambda m: m["step_us"])
        print(f"{name:>18} {best['step_us']:9.1f} {best['step_us'] / plane:8.3f} "
              f"{best['build_ms']:9.2f} {best['rebuilds']:9d} "
              f"{best['candidates_per_grain']:13.2f} {best['touching']:9d}")


if __name__ == "__main__":
    main()
