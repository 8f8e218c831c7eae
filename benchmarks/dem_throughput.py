"""DEM throughput benchmark: particle-steps per second and memory per particle of a settled bed.

What it measures
    The cost of a time step of ``lubdem.Simulation`` on a 3D bed of N monodisperse spheres at
    rest, with every contact loaded: throughput = N * steps / seconds [particle-steps/s], and
    memory per particle = (peak RSS at N - peak RSS at N = 1000) / (N - 1000) [bytes], for
    N = 1e4 and 1e5 (``--n``), each on 1 and 2 threads (``--threads``).

The problem
    Spheres d = 2 mm, density 2650 kg/m^3; contact model from ``CONTACT_MODELS`` (the only
    place a model's contact section is written; ``--model`` picks one): Kelvin-Voigt with
    restitution 0.5, friction 0.5, k_n = 1e4 N/m (k_t = 2/7 k_n), or ``lubrication_rough``
    with the same solid contact in water (mu = 1e-3 Pa s) and a 0.1 mm lubrication shell per
    grain, so every listed pair also carries a squeeze film (``lubrication_rough_film_only``:
    the same without the water's drag and buoyancy on the grains; ``lubrication_rough_exact``:
    the film with the exact resistance over the same shell); dt automatic, shortest
    collision time / 50 (about 1.5 us); gravity -9.81 m/s^2 along z; plane walls on the six
    faces of the box (``domain.walls = true``; the walls carry no lubrication shell). The run
    is set up through ``lubdem.config.parse_config`` + ``lubdem.builder.build`` (walls, tables, dt, skin
    0.3 r, gravity); only the particles are made here, as a lattice. The contact energy
    bookkeeping (``run.energy_budget``, elastic energy and losses by mechanism, a diagnostic
    that other DEM codes do not compute by default) is off unless ``--energy-budget``.

How the bed is made "settled"
    Settling 1e5 poured grains would take far longer than the benchmark, so the bed is built
    in (near) static equilibrium directly:

    * ``--lattice sc`` (default): a simple cubic stack nx * ny * nz, nx = ny. Horizontal pitch
      d (1 - 1e-4), so every lateral contact has a 0.2 um overlap (2 mN, about 18 grain
      weights; a confining pre-stress held by the side walls, which sit at the same overlap).
      Vertically each layer is lowered by the overlap its contact below needs to carry the
      weight of its own column above it (l m g / k_n for l grains resting on it), and the
      floor is placed likewise, so gravity, contacts and walls balance exactly (in water,
      the buoyant weight). Interior
      grains touch 6 neighbours (the pair list, cut-off 2r + skin = 2.3 mm, holds exactly
      these 6: next neighbours are at 2.83 mm), about what a settled random bed has.
    * ``--lattice fcc``: face-centred cubic with (100) faces on the walls, 12 contacts per
      interior grain (a heavier, upper-bound case); in-layer pitch compressed by 1e-4 d,
      layers lowered for gravity as above (exact in the interior, approximately so at the
      walls: the relaxation takes up the rest).

    If N is not a full block, the top layer is partly filled (at most half of it), on every
    other site, so its grains rest on the layer below without lateral contacts.
    The bed is then relaxed for ``--relax`` steps (default 300), damped by scaling all
    velocities by 0.95 after each step (a drag of rate 0.05 / dt, in place so it adds no
    memory; none while timing), and checked after timing: the mean number of contacts per
    grain, wall contacts per grain, the largest speed and the pair-list builds while timed are
    printed, so a reader sees the timed bed is at rest with active contacts. The SC bed starts
    within 1e-9 grain weights of force balance and stays still (speeds ~1e-12 m/s). FCC edge
    grains start about 13 weights off balance; after 300 steps the bed still creeps (max speed
    ~1e-4 to 1e-3 m/s, < 1e-7 m during timing, no rebuilds); ``--relax 3000`` brings that to
    ~1e-5 m/s with the same throughput.

Timing
    Each (n, threads) case runs in a fresh subprocess of this script (``--case N THREADS``,
    which prints one JSON line), so its peak RSS (``ru_maxrss``) is its own. A first,
    discarded N = 1000 case compiles the Numba kernels into the on-disk cache, so the timed
    cases only load them. In each case: build, relax, ``--warmup`` steps (default 20), then
    ``--steps`` steps (default 200) timed with ``time.perf_counter`` around ``sim.step()``.
    An N = 1000 baseline per thread count is always run, for the memory figure.

How long it takes
    About 1 minute for the defaults on a 2 GHz x86 core (sc; fcc about twice that): each
    N = 1e5 case takes about 20 s, mostly the 300 relaxation steps, plus about 20 s of Numba
    compilation when the cache is cold (after any change to lubdem's sources).

Command
    PYTHONPATH=src python benchmarks/dem_throughput.py                 # table
    PYTHONPATH=src python benchmarks/dem_throughput.py --json          # one JSON line per case
    PYTHONPATH=src python benchmarks/dem_throughput.py --n 1000 10000 --threads 1 --steps 100

JSON keys: model, n, threads, particle_steps_per_s, bytes_per_particle (null for the N = 1000
baseline). Extra details of each case (contacts, rebuilds, speeds) go to the table, or to
stderr with --json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

try:
    import lubdem  # noqa: F401
except ImportError:  # run from a checkout without PYTHONPATH=src
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import lubdem  # noqa: F401

import numpy as np

DIAMETER = 2e-3  # [m]
DENSITY = 2650.0  # [kg/m^3]
GRAVITY = 9.81  # [m/s^2], along -z
BASELINE_N = 1000
LATERAL_OVERLAP = 1e-4  # lateral pre-compression, fraction of d
RELAX_DAMPING = 0.05  # velocity reduction per relaxation step (a drag of rate 0.05 / dt)

#: The contact section of the config, per benchmark model (add the lubrication model here).
CONTACT_MODELS: dict[str, dict] = {
    "kelvin_voigt": {"model": "kelvin_voigt", "restitution": 0.5, "friction": 0.5,
                     "stiffness": 1e4},
    # The same solid contact in water, with a squeeze film inside a 0.1 mm shell per grain.
    "lubrication_rough": {"model": "lubrication_rough", "restitution": 0.5,
                          "wet_friction": 0.5, "stiffness": 1e4},
    # The same again, without the fluid's drag and buoyancy on the grains: only the contact
    # model differs from the Kelvin-Voigt bed (the film still sees the water's viscosity).
    "lubrication_rough_film_only": {"model": "lubrication_rough", "restitution": 0.5,
                                    "wet_friction": 0.5, "stiffness": 1e4},
    # The rough film with the exact resistance over the same shell (its G read from a table).
    "lubrication_rough_exact": {"model": "lubrication_rough", "restitution": 0.5,
                                "wet_friction": 0.5, "stiffness": 1e4, "resistance": "exact"},
    # Hertz-Mindlin, the grains and walls of one glass-like material (below).
    "hertz_mindlin": {"model": "hertz_mindlin", "restitution": 0.5, "friction": 0.5},
}
#: Material keys of the grains and the walls, per benchmark model that needs them.
MATERIAL_BY_MODEL = {"hertz_mindlin": {"youngs_modulus": 5e8, "poisson_ratio": 0.3}}
#: Fluid and lubrication shell [m] of the grains, for the lubricated models.
FLUID = {"viscosity": 1e-3, "density": 1000.0}
FLUID_BY_MODEL = {"lubrication_rough": FLUID, "lubrication_rough_exact": FLUID,
                  "lubrication_rough_film_only": {**FLUID, "drag": False, "buoyancy": False}}
SHELL = 1e-4


# -- set-up ----------------------------------------------------------------------------------
def block_shape(n: int, per_layer) -> tuple[int, int, int]:
    """(side, full layers, grains in a partial top layer) for a bed of n grains, side * side
    sites per layer (per_layer(side) of them usable), as close to a cube as possible. A partial
    top layer may hold at most half a layer (it is laid out without lateral contacts)."""
    best = None
    c = max(2, round(n ** (1.0 / 3.0)))
    for side in range(max(2, int(0.6 * c)), int(1.6 * c) + 2):
        m = per_layer(side)
        full, rem = divmod(n, m)
        if full < 1 or rem > m // 2:
            continue
        score = (rem > 0, abs(math.log(full * (1 + (rem > 0)) / side)))
        if best is None or score < best[0]:
            best = (score, (side, full, rem))
    if best is None:
        raise SystemExit(f"n = {n}: no near-cubic lattice block fits; try a nearby n")
    return best[1]


class Springs(NamedTuple):
    """The elastic normal force of the bed's contacts, F = k delta^power [N] for an overlap
    delta [m]: a linear spring (power 1) or Hertz's law (power 3/2), with its own k for a
    grain-grain and a grain-wall contact."""

    k_pair: float
    k_wall: float
    power: float = 1.0

    def pair_overlap(self, force):
        return (force / self.k_pair) ** (1.0 / self.power)

    def wall_overlap(self, force):
        return (force / self.k_wall) ** (1.0 / self.power)

    def wall_balancing(self, delta: float, factor: float = 1.0) -> float:
        """The wall overlap [m] that carries ``factor`` times the force of a pair overlap
        ``delta`` [m] (exactly factor * delta for a linear spring of one k)."""
        q = 1.0 / self.power
        return factor**q * (self.k_pair / self.k_wall) ** q * delta


def springs_for(model: str, radius: float) -> Springs:
    """The bed's springs under benchmark model ``model`` (grains and walls of one material)."""
    contact = CONTACT_MODELS[model]
    if contact["model"] == "hertz_mindlin":
        from lubdem.contact.hertz_mindlin import effective_moduli

        m = MATERIAL_BY_MODEL[model]
        e_star, _ = effective_moduli(m["youngs_modulus"], m["poisson_ratio"],
                                     m["youngs_modulus"], m["poisson_ratio"])
        # F = (4/3) E* sqrt(R*) delta^(3/2); R* = r/2 for a pair, r for a wall
        k = 4.0 / 3.0 * e_star
        return Springs(k * math.sqrt(0.5 * radius), k * math.sqrt(radius), 1.5)
    k_n = contact.get("stiffness")
    if k_n is None:
        raise ValueError(f"the lattice set-up needs model '{model}''s 'stiffness' [N/m]")
    return Springs(k_n, k_n)


def lattice(n: int, kind: str, radius: float, mass: float, springs: Springs):
    """Positions (n, 3) of a bed in static equilibrium and the box (lo, hi) of walls fitting it.

    Lateral contacts are pre-compressed by LATERAL_OVERLAP * d, the walls by what balances
    them, and the contacts below each layer by the weight resting on them (``springs``).
    """
    d = 2.0 * radius
    w = mass * GRAVITY  # grain weight [N]
    delta = LATERAL_OVERLAP * d  # lateral overlap [m]
    if kind == "sc":
        side, full, rem = block_shape(n, lambda s: s * s)
        layers = full + (rem > 0)
        a = d - delta  # horizontal pitch
        per_layer = side * side
        idx = np.arange(n)
        ix, iy, iz = idx % side, (idx // side) % side, idx // per_layer
        if rem:  # top layer: a checkerboard on the columns, no lateral contacts
            top = np.arange(full * per_layer, n)
            k = 2 * (top - full * per_layer)
            row = k // side
            ix[top] = k % side + (row % 2 if side % 2 == 0 else 0)
            iy[top] = row
        # The contact below layer m of a column of c grains carries (c - m) grain weights.
        col = iy * side + ix
        c = np.bincount(col, minlength=per_layer)[col]  # grains in each grain's column
        z = np.empty(n)
        for m in range(layers):
            at = iz == m
            load = (c[at] - m) * w
            z[at] = (radius - springs.wall_overlap(load) if m == 0 else
                     z[(m - 1) * per_layer + col[at]] + d - springs.pair_overlap(load))
        dw = springs.wall_balancing(delta)  # the side walls balance the lateral contacts
        x = np.empty((n, 3))
        x[:, 0] = radius - dw + a * ix
        x[:, 1] = radius - dw + a * iy
        x[:, 2] = z
        hi_xy = radius - dw + a * (side - 1) + radius - dw
        if rem:  # top-layer grains at a wall just touch it (no neighbour balances a push)
            x[full * per_layer:, :2] = np.clip(x[full * per_layer:, :2], radius, hi_xy - radius)
        return x, np.zeros(3), np.array([hi_xy, hi_xy, z.max() + radius + d]), (side, side, layers)
    if kind == "fcc":
        # Cubic sites (i, j, k), i + j + k even, pitch s: nearest neighbours at (+-1, +-1, 0)
        # (in-layer, pre-compressed) and (+-1, 0, +-1), (0, +-1, +-1) (between layers).
        side, full, rem = block_shape(n, lambda s: (s * s + 1) // 2)
        layers = full + (rem > 0)
        ii, jj, kk = np.meshgrid(np.arange(side), np.arange(side), np.arange(layers),
                                 indexing="ij")
        keep = (ii + jj + kk) % 2 == 0
        if rem:  # top layer: every other diagonal (i even), no in-layer contacts
            keep &= (kk < full) | (ii % 2 == 0)
        sites = np.stack([ii[keep], jj[keep], kk[keep]], axis=1)
        sites = sites[np.lexsort((sites[:, 0], sites[:, 1], sites[:, 2]))][:n]
        if sites.shape[0] < n:
            raise SystemExit(f"n = {n}: the fcc block holds only {sites.shape[0]}; try another n")
        counts = np.bincount(sites[:, 2], minlength=layers)
        s_xy = (d - delta) / math.sqrt(2.0)
        # Each grain of layer m rests on 4 contacts at about 45 deg carrying the weight above
        # it: force W / (2 sqrt 2), overlap that / k_n (walls take what edge grains lack).
        load = np.array([counts[m:].sum() / counts[m] for m in range(layers)]) * w
        z = np.empty(layers)
        z[0] = radius - springs.wall_overlap(load[0])  # floor contact
        for m in range(1, layers):
            dist = d - springs.pair_overlap(load[m] / (2.0 * math.sqrt(2.0)))
            z[m] = z[m - 1] + math.sqrt(dist * dist - s_xy * s_xy)
        # An edge grain has two compressed in-layer contacts pushing it into the wall, each
        # with a normal component 1 / sqrt 2 of its force: the wall carries sqrt 2 of it.
        dw = springs.wall_balancing(delta, math.sqrt(2.0))
        x = np.empty((n, 3))
        x[:, 0] = radius - dw + s_xy * sites[:, 0]
        x[:, 1] = radius - dw + s_xy * sites[:, 1]
        x[:, 2] = z[sites[:, 2]]
        hi_xy = 2.0 * (radius - dw) + s_xy * (side - 1)
        return x, np.zeros(3), np.array([hi_xy, hi_xy, z[-1] + radius + d]), (side, side, layers)
    raise ValueError(f"unknown lattice '{kind}'")


def make_simulation(n: int, threads: int, model: str, kind: str, energy_budget: bool = False):
    from lubdem.builder import build
    from lubdem.config import parse_config
    from lubdem.simulation import RunState, Simulation
    from lubdem.state import ParticleState

    contact = CONTACT_MODELS[model]
    lubricated = model.startswith("lubrication")
    radius = 0.5 * DIAMETER
    mass = 4.0 / 3.0 * math.pi * radius**3 * DENSITY
    # The lattice balances the grains' weight: in water, their buoyant weight.
    buoyant = lubricated and FLUID_BY_MODEL[model].get("buoyancy", True)
    weighed = mass * (1.0 - FLUID["density"] / DENSITY) if buoyant else mass
    x, lo, hi, shape = lattice(n, kind, radius, weighed, springs_for(model, radius))
    material = MATERIAL_BY_MODEL.get(model, {})
    centre = (0.5 * (lo + hi)).tolist()
    cfg = parse_config({
        "run": {"dim": 3, "duration": 1.0, "threads": threads, "gravity": [0.0, 0.0, -GRAVITY],
                "vtk": False, "energy_budget": energy_budget},
        "domain": {"lo": lo.tolist(), "hi": hi.tolist(), "walls": True, "wall_material": "wall"},
        "materials": [{"name": "grain", "density": DENSITY, **material,
                       **({"lubrication_shell": SHELL} if lubricated else {})},
                      {"name": "wall", **material}],
        **({"fluid": FLUID_BY_MODEL[model]} if lubricated else {}),
        "contact": contact,
        # One placeholder grain: the builder derives dt, skin, walls and gravity from it;
        # the bed itself (monodisperse, same material) replaces it below.
        "particles": [{"material": "grain", "layout": "list", "radius": radius,
                       "positions": [centre]}],
    })
    system, _ = build(cfg)
    particles = ParticleState.create(x, radius, DENSITY)
    del x  # (create copies it) keep the set-up's own arrays out of the peak RSS
    state = RunState.initial(particles, system.skin, cfg.run.seed)
    return Simulation(system, state), shape


def contact_counts(sim) -> tuple[float, float, int, int]:
    """(pair contacts per grain (each counted for both), wall contacts per grain, pairs in
    contact, pairs listed)."""
    p, pl, w = sim.state.particles, sim.state.pairs, sim.system.walls
    pr = pl.pairs[: pl.npairs]
    dx = p.x[pr[:, 1]] - p.x[pr[:, 0]]
    gap = np.sqrt((dx * dx).sum(axis=1)) - p.radius[pr[:, 0]] - p.radius[pr[:, 1]]
    in_contact = int((gap < 0).sum())
    dist, _ = w.contacts(sim.state.time, p.x)
    walls = int((dist - p.radius[:, None] < 0).sum())
    return 2.0 * in_contact / p.n, walls / p.n, in_contact, pl.npairs


def relax_bed(sim, steps: int) -> None:
    """The damped relaxation: velocities scaled by 1 - RELAX_DAMPING after each step (in
    place, so no extra memory)."""
    p = sim.state.particles
    for _ in range(steps):
        sim.step()
        p.v *= 1.0 - RELAX_DAMPING
        p.omega *= 1.0 - RELAX_DAMPING


def timed_blocks(sim, steps: int, blocks: int) -> dict:
    """Step ``sim`` through ``blocks`` timed blocks of steps // blocks steps: block_steps,
    block_seconds [s] (perf_counter around ``sim.step()``) and the list rebuilds meanwhile."""
    builds0 = sim.state.pairs.builds
    per_block = max(1, steps // blocks)
    seconds = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(per_block):
            sim.step()
        seconds.append(time.perf_counter() - t0)
    return {"block_steps": per_block, "block_seconds": seconds,
            "rebuilds_timed": sim.state.pairs.builds - builds0}


def run_case(n: int, threads: int, model: str, kind: str, steps: int, warmup: int,
             relax: int, energy_budget: bool = False) -> dict:
    import numba

    t0 = time.perf_counter()
    sim, shape = make_simulation(n, threads, model, kind, energy_budget)
    t_build = time.perf_counter() - t0
    p = sim.state.particles
    t0 = time.perf_counter()
    relax_bed(sim, relax)
    t_relax = time.perf_counter() - t0
    sim.run_steps(warmup)
    builds0 = sim.state.pairs.builds
    x0 = p.x.copy()
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    seconds = time.perf_counter() - t0
    rss_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # before the checks below
    builds = sim.state.pairs.builds - builds0
    z_pair, z_wall, in_contact, listed = contact_counts(sim)
    speed = np.sqrt((p.v**2).sum(axis=1))
    ekin, erot = p.kinetic_energy()
    return {
        "model": model, "n": n, "threads": threads,
        "particle_steps_per_s": n * steps / seconds,
        "peak_rss_bytes": rss_kib * 1024,
        "numba_threads": numba.get_num_threads(), "threading_layer": numba.threading_layer(),
        "lattice": kind, "shape": list(shape), "energy_budget": energy_budget,
        "dt": sim.system.dt, "steps": steps, "seconds": seconds, "build_s": t_build,
        "relax_s": t_relax, "relax_steps": relax,
        "contacts_per_particle": z_pair, "wall_contacts_per_particle": z_wall,
        "pairs_in_contact": in_contact, "pairs_listed": listed,
        "rebuilds_timed": builds, "rebuilds_total": sim.state.pairs.builds,
        "max_speed": float(speed.max()), "kinetic_energy": ekin + erot,
        "max_displacement_timed": float(np.sqrt(((p.x - x0) ** 2).sum(axis=1)).max()),
    }


# -- driver ----------------------------------------------------------------------------------
def spawn(n: int, threads: int, args) -> dict:
    src = str(Path(lubdem.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--case", str(n), str(threads),
           "--model", args.model, "--lattice", args.lattice, "--steps", str(args.steps),
           "--warmup", str(args.warmup), "--relax", str(args.relax)]
    if args.energy_budget:
        cmd.append("--energy-budget")
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"case n={n} threads={threads} failed (exit {out.returncode})")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000],
                    help="bed sizes (an N = 1000 baseline is always added)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--model", choices=sorted(CONTACT_MODELS), default="kelvin_voigt")
    ap.add_argument("--lattice", choices=["sc", "fcc"], default="sc")
    ap.add_argument("--steps", type=int, default=200, help="timed steps per case")
    ap.add_argument("--warmup", type=int, default=20, help="untimed steps before timing")
    ap.add_argument("--relax", type=int, default=300, help="damped relaxation steps")
    ap.add_argument("--json", action="store_true", help="one JSON object per case")
    ap.add_argument("--energy-budget", action="store_true",
                    help="also book contact energies and losses (run.energy_budget = true)")
    ap.add_argument("--case", type=int, nargs=2, metavar=("N", "THREADS"),
                    help=argparse.SUPPRESS)  # internal: run one case, print a JSON line
    args = ap.parse_args(argv)

    if args.case:
        n, t = args.case
        print(json.dumps(run_case(n, t, args.model, args.lattice, args.steps, args.warmup,
                                  args.relax, args.energy_budget)))
        return

    log = sys.stderr if args.json else sys.stdout
    print(f"# lubdem DEM throughput: model={args.model}, lattice={args.lattice}, "
          f"steps={args.steps}, warmup={args.warmup}, relax={args.relax}, "
          f"energy_budget={args.energy_budget}, "
          f"contact={CONTACT_MODELS[args.model]}", file=log, flush=True)
    spawn(BASELINE_N, 1, argparse.Namespace(**{**vars(args), "steps": 2, "warmup": 1,
                                                "relax": 1}))  # compile / fill the cache
    sizes = sorted(set(args.n) | {BASELINE_N})
    results = []
    if not args.json:
        print(f"{'model':>13} {'n':>8} {'thr':>6} {'p-steps/s':>12} {'B/part':>8} "
              f"{'RSS MiB':>8} {'Z':>6} {'Z_wall':>6} {'pairs':>8} {'rb':>4} {'max|v|':>9} "
              f"{'ms/step':>8}")
    for t in args.threads:
        base = None
        for n in sizes:
            r = spawn(n, t, args)
            if n == BASELINE_N:
                base = r["peak_rss_bytes"]
            r["bytes_per_particle"] = (None if n == BASELINE_N else
                                       (r["peak_rss_bytes"] - base) / (n - BASELINE_N))
            results.append(r)
            if args.json:
                keys = ("model", "n", "threads", "particle_steps_per_s", "bytes_per_particle")
                print(json.dumps({k: r[k] for k in keys}), flush=True)
                print("# " + json.dumps({k: v for k, v in r.items() if k not in keys}),
                      file=sys.stderr, flush=True)
            else:
                bpp = "-" if r["bytes_per_particle"] is None else f"{r['bytes_per_particle']:.0f}"
                print(f"{r['model']:>13} {n:>8} {t:>3}({r['numba_threads']}) "
                      f"{r['particle_steps_per_s']:>12.3e} {bpp:>8} "
                      f"{r['peak_rss_bytes'] / 2**20:>8.1f} {r['contacts_per_particle']:>6.2f} "
                      f"{r['wall_contacts_per_particle']:>6.3f} {r['pairs_listed']:>8} "
                      f"{r['rebuilds_timed']:>4} {r['max_speed']:>9.2e} "
                      f"{r['seconds'] / r['steps'] * 1e3:>8.2f}", flush=True)
    if not args.json:
        print("# thr: threads asked (numba threads got); p-steps/s: particle-steps per second; "
              "B/part: bytes per particle, (peak RSS - peak RSS at N=1000) / (N - 1000); "
              "RSS: peak RSS; Z: grain-grain contacts per grain; Z_wall: wall contacts per "
              "grain; pairs: pairs listed; rb: pair-list rebuilds while timed; max|v|: largest "
              "grain speed after timing [m/s]")
        print(f"# numba threading layer: {results[-1]['threading_layer']}; dt = "
              f"{results[-1]['dt']:.4g} s; lattice {args.lattice}")


if __name__ == "__main__":
    main()
