"""Flowing cases of the side-by-side harness: lubdem and LIGGGHTS on grains that move.

Run through ``run.py --flowing`` (this module holds the cases; ``run.py`` the parameter
mapping, the process and RSS machinery, and the settled bed).

The cases (3D, the grains, contact law, time step and skin of the settled bed: d = 2 mm,
2650 kg/m^3, Kelvin-Voigt k_n = 1e4 N/m, e = 0.5, mu = 0.5, k_t = 2/7 k_n, dt 1.52 us, skin
0.3 r; LIGGGHTS ``hooke/stiffness``)
    * ``collapse``: a column of grains, twice as tall as wide, on a simple cubic lattice of
      pitch 1.02 d, thrown at 1 m/s onto the floor of a closed box three times its width
      along x, each velocity component with a random part (normal, 0.02 m/s rms, seed 1);
      gravity -z. The column is crushed against the floor and splashes along it: contacts
      open and close, and the list is rebuilt every hundred steps or so.
    * ``chute``: an inclined chute flow, periodic along the flow (x) and across it (y), a
      layer ten grains deep on a flat frictional base wall (z = 0; a lid far above), gravity
      tilted by 25 degrees (g = 9.81 (sin 25, 0, -cos 25) m/s^2); the same lattice and
      random velocities plus 0.5 m/s down the slope.

    Both codes start from one state: positions and velocities written to a LIGGGHTS data
    file, and the same arrays given to lubdem. No relaxation: ``--flow-warmup`` steps
    (default 10000, 15 ms) untimed, then ``--blocks`` blocks of ``--flow-budget`` / N steps
    (default 6e7 particle-steps: 6000 steps at N = 1e4, 600 at 1e5). Both stay loose: at
    N = 4000 the grains touch 0.1-0.2 others on average at the end, 0.6-0.8 in the chute
    after a 40000-step warm-up, so most listed pairs are apart, as in any flow.

What is compared, per case and size
    particle-steps/s of both (median of the blocks) and their ratio, neighbour-list rebuilds
    over the timed steps of both, grain-grain and wall contacts per grain at the end (one
    function for both codes' final states), and the physics check: each code's final
    translational kinetic energy and centre of mass. The two trajectories part after some
    hundred steps (a collision sequence amplifies round-off), so the check is statistical:
    kinetic energies within ``KE_TOLERANCE`` relative, centres of mass along the walled axes
    within ``COM_TOLERANCE`` of a grain diameter, and mean velocities within
    ``VELOCITY_TOLERANCE`` of the rms speed (along a periodic axis the layer fills the period
    and has no centre of mass). Memory per particle as for the bed, against an
    N = 1000 run of the same case.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # benchmarks/, for dem_throughput
import dem_throughput as bench  # noqa: E402  (also puts src/ on the path if needed)

CASES = ("collapse", "chute")
PITCH = 1.02  # lattice pitch / d
SIGMA_V = 0.02  # rms of each random velocity component [m/s]
FALL_SPEED = 1.0  # the column's speed towards the floor [m/s]
SEED = 1
CHUTE_ANGLE = 25.0  # [deg]
CHUTE_SPEED = 0.5  # mean initial speed down the slope [m/s]
#: The physics check: relative difference of the final kinetic energies, and distance of the
#: centres of mass in grain diameters.
KE_TOLERANCE = 0.05
COM_TOLERANCE = 0.05
#: ... and of the mean velocities, relative to the rms speed of the grains.
VELOCITY_TOLERANCE = 0.05


def shape_for(n: int, case: str) -> tuple[int, int, int]:
    """(nx, ny, nz) grains of the lattice: the column twice as tall as wide (collapse), a
    layer 10 grains deep on a square base (chute)."""
    if case == "collapse":
        side = max(2, round((n / 2.0) ** (1.0 / 3.0)))
        return side, side, math.ceil(n / side**2)
    side = max(2, round(math.sqrt(n / 10.0)))
    return side, side, math.ceil(n / side**2)


def initial_state(n: int, case: str) -> dict:
    """The state both codes start from: x, v (n, 3) [m, m/s]; the box lo, hi [m]; the
    periodic axes; gravity (3,) [m/s^2]."""
    d = bench.DIAMETER
    nx, ny, nz = shape_for(n, case)
    a = PITCH * d
    k = np.arange(n)
    sites = np.column_stack([k % nx, (k // nx) % ny, k // (nx * ny)])
    x = 0.5 * a + a * sites.astype(float)
    rng = np.random.default_rng(SEED)
    v = rng.normal(0.0, SIGMA_V, (n, 3))
    if case == "collapse":
        lo = np.zeros(3)
        hi = np.array([3.0 * nx * a, ny * a, (nz + 2) * a])
        periodic = [False, False, False]
        g = np.array([0.0, 0.0, -bench.GRAVITY])
        v[:, 2] -= FALL_SPEED
    elif case == "chute":
        lo = np.zeros(3)
        hi = np.array([nx * a, ny * a, (nz + 10) * a])
        periodic = [True, True, False]
        th = math.radians(CHUTE_ANGLE)
        g = bench.GRAVITY * np.array([math.sin(th), 0.0, -math.cos(th)])
        v[:, 0] += CHUTE_SPEED
    else:
        raise ValueError(f"unknown flowing case '{case}' (cases: {', '.join(CASES)})")
    return {"x": x, "v": v, "lo": lo, "hi": hi, "periodic": periodic, "g": g,
            "shape": (nx, ny, nz)}


def make_simulation(n: int, case: str, threads: int):
    """A lubdem Simulation of the case, from ``initial_state``."""
    from lubdem.builder import build
    from lubdem.config import parse_config
    from lubdem.simulation import RunState, Simulation
    from lubdem.state import ParticleState

    s = initial_state(n, case)
    radius = 0.5 * bench.DIAMETER
    cfg = parse_config({
        "run": {"dim": 3, "duration": 1.0, "threads": threads, "gravity": s["g"].tolist(),
                "vtk": False},
        "domain": {"lo": s["lo"].tolist(), "hi": s["hi"].tolist(), "walls": True,
                   "periodic": s["periodic"], "wall_material": "wall"},
        "materials": [{"name": "grain", "density": bench.DENSITY}, {"name": "wall"}],
        "contact": bench.CONTACT_MODELS["kelvin_voigt"],
        # one placeholder grain: the builder derives dt, skin and walls from it
        "particles": [{"material": "grain", "layout": "list", "radius": radius,
                       "positions": [(0.5 * (s["lo"] + s["hi"])).tolist()]}],
    })
    system, _ = build(cfg)
    particles = ParticleState.create(s["x"], radius, bench.DENSITY)
    particles.v[:] = s["v"]
    state = RunState.initial(particles, system.skin, cfg.run.seed)
    return Simulation(system, state), s


def lubdem_flow_case(n: int, case: str, threads: int, steps: int, blocks: int, warmup: int,
                     out: Path | None, handshake) -> dict:
    """One timed lubdem flowing case (in its own process: ``run.py --lubdem-flow``);
    ``handshake(out)`` lets the parent read the peak RSS after the timed steps."""
    sim, s = make_simulation(n, case, threads)
    sim.run_steps(warmup)
    result = {"code": "lubdem", "case": case, "n": n, "threads": threads,
              **bench.timed_blocks(sim, steps, blocks), "dt": sim.system.dt,
              "time": sim.state.time}
    p = sim.state.particles
    if out is not None:
        handshake(out)
        np.savez(out / "lubdem_state.npz", id=p.id, x=p.x, v=p.v, omega=p.omega)
    return result


LIGGGHTS_GRAVITY = "fix gravi all gravity {g!r} vector {gx!r} {gy!r} {gz!r}\n"


def liggghts_flow_input(h, model: str, data: Path, dt: float, s: dict, per_block: int,
                        blocks: int, warmup: int, dump: Path) -> str:
    """The LIGGGHTS script of a case; h: the ``run`` module (its head and mapping)."""
    text = h.liggghts_input(model, data, dt, s["lo"], s["hi"], s["periodic"])
    g = float(np.linalg.norm(s["g"]))
    return text + (LIGGGHTS_GRAVITY + h.LIGGGHTS_TIMED).format(
        g=g, gx=float(s["g"][0]) / g, gy=float(s["g"][1]) / g, gz=float(s["g"][2]) / g,
        warmup=warmup,
        blocks="\n".join([f"run {per_block} pre no"] * blocks), marker=h.MARKER,
        wait="wait.sh", dump=dump)


def flow_checks(state: dict, s: dict) -> dict:
    """Contacts per grain (grain-grain, minimum image on periodic axes; wall), translational
    kinetic energy [J], centre of mass along the walled axes [m], mean velocity and rms
    speed [m/s] of a final state: one function for both codes. Positions are wrapped into
    the box first, so nothing depends on where either code wraps a grain."""
    from scipy.spatial import cKDTree

    x, v = state["x"], state["v"]
    d = bench.DIAMETER
    span = s["hi"] - s["lo"]
    per = np.array(s["periodic"])
    xw = x.copy()
    xw[:, per] = s["lo"][per] + np.mod(x[:, per] - s["lo"][per], span[per])
    if per.any():  # cKDTree's periodic box needs every axis: a huge one where not periodic
        box = np.where(per, span, 1e9)
        tree = cKDTree(xw - np.where(per, 0.0, s["lo"] - 1.0), boxsize=box)
    else:
        tree = cKDTree(xw)
    pairs = tree.query_pairs(d)
    r = 0.5 * d
    walls = 0
    for a in range(3):
        if not per[a]:
            walls += int((xw[:, a] - s["lo"][a] < r).sum() + (s["hi"][a] - xw[:, a] < r).sum())
    mass = 4.0 / 3.0 * math.pi * r**3 * bench.DENSITY
    # Along a periodic axis the layer fills the period, so its centre of mass is undefined
    # (a circular mean of a uniform layer is noise): the check takes the mean velocity there.
    com = np.where(per, np.nan, xw.mean(axis=0))
    return {"z": 2.0 * len(pairs) / x.shape[0], "z_wall": walls / x.shape[0],
            "kinetic_energy": float(0.5 * mass * (v * v).sum()), "com": com.tolist(),
            "mean_velocity": v.mean(axis=0).tolist(),
            "rms_speed": float(np.sqrt((v * v).sum(axis=1).mean()))}


def physics_check(a: dict, b: dict, s: dict) -> dict:
    """Both codes' final states against each other, with the tolerances: kinetic energy,
    the centre of mass along the walled axes, and the mean velocity (relative to the rms
    speed: the flow along a periodic axis, the splash of the collapse)."""
    per = np.array(s["periodic"])
    dcom = (np.array(a["com"]) - np.array(b["com"]))[~per]
    ke = abs(a["kinetic_energy"] - b["kinetic_energy"]) / b["kinetic_energy"]
    com = float(np.linalg.norm(dcom)) / bench.DIAMETER
    dv = float(np.linalg.norm(np.array(a["mean_velocity"]) - np.array(b["mean_velocity"])))
    dv /= b["rms_speed"]
    return {"kinetic_energy_difference": ke, "com_difference_diameters": com,
            "mean_velocity_difference": dv,
            "passed": bool(ke <= KE_TOLERANCE and com <= COM_TOLERANCE
                           and dv <= VELOCITY_TOLERANCE)}


def as_json(obj) -> str:
    return json.dumps(obj, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))


# -- driver (h: the run module, whose process and LIGGGHTS helpers these use) ----------------
def spawn_lubdem_flow(h, n: int, case: str, threads: int, args, work: Path,
                      steps: int | None = None) -> dict:
    steps = steps if steps is not None else h.steps_for(n, args, args.flow_budget)
    cmd = [sys.executable, str(HERE / "run.py"), "--lubdem-flow", str(n), case, str(threads),
           "--steps", str(steps), "--blocks", str(args.blocks), "--flow-warmup",
           str(args.flow_warmup), "--out", str(work)]
    log = work / f"lubdem_{case}_{n}_{threads}.log"
    r = h.run_measured(cmd, work, h.child_env(threads), log)
    if r["rc"] != 0:
        h.fail(f"lubdem {case} n={n} threads={threads}", log)
    res = json.loads(log.read_text().strip().splitlines()[-1])
    res.update(r)
    res.update(h.throughput(n, res["block_steps"], res["block_seconds"]))
    res["state"] = dict(np.load(work / "lubdem_state.npz"))
    (work / "lubdem_state.npz").unlink()
    return res


def spawn_liggghts_flow(h, n: int, case: str, dt: float, model: str, args, work: Path) -> dict:
    s = initial_state(n, case)
    steps = h.steps_for(n, args, args.flow_budget)
    per_block = max(1, steps // args.blocks)
    tag = f"{case}_{n}_{model.replace('/', '_')}"
    data, dump = work / f"{tag}.data", work / f"liggghts_{tag}.dump"
    h.write_liggghts_data(data, s["x"], s["lo"], s["hi"], v=s["v"], periodic=s["periodic"])
    (work / "wait.sh").write_text(f"while [ ! -e {h.ACK} ]; do sleep 0.005; done\n")
    script = liggghts_flow_input(h, model, data, dt, s, per_block, args.blocks,
                                 args.flow_warmup, dump)
    r, runs = h.run_liggghts(args, work, tag, script, f"LIGGGHTS {case} n={n}")
    timed = runs[-args.blocks:]
    res = {"code": "liggghts", "case": case, "n": n, "threads": 1, "block_steps": per_block,
           "block_seconds": [t["seconds"] for t in timed],
           "rebuilds_timed": h.timed_builds(runs, args.blocks)}
    res.update(r)
    res.update(h.throughput(n, per_block, res["block_seconds"]))
    res["state"] = h.read_dump(dump)
    for f in (data, dump):
        f.unlink(missing_ok=True)
    return res


def compare_flowing(h, args, work: Path, dt: float, say) -> list[dict]:
    """Every case at every size: rows (the bed's JSON keys plus ``case``) and their extras,
    printed; returns the rows."""
    ref = args.liggghts_model[0]
    rows = []
    for case in args.cases:
        base = {"lubdem": spawn_lubdem_flow(h, h.BASELINE_N, case, 1, args, work),
                "liggghts": spawn_liggghts_flow(h, h.BASELINE_N, case, dt, ref, args, work)}
        for n in args.n:
            s = initial_state(n, case)
            lub = spawn_lubdem_flow(h, n, case, 1, args, work)
            lig = spawn_liggghts_flow(h, n, case, dt, ref, args, work)
            two = None if args.no_threads else spawn_lubdem_flow(h, n, case, 2, args, work)

            def bpp(r, b):
                return (r["peak_rss_bytes"] - b["peak_rss_bytes"]) / (n - h.BASELINE_N)

            checks = {"lubdem": flow_checks(lub["state"], s),
                      "liggghts": flow_checks(lig["state"], s)}
            row = {"case": case, "n": n,
                   "lubdem_particle_steps_per_s": lub["particle_steps_per_s"],
                   "liggghts_particle_steps_per_s": lig["particle_steps_per_s"],
                   "ratio": lub["particle_steps_per_s"] / lig["particle_steps_per_s"],
                   "lubdem_bytes_per_particle": bpp(lub, base["lubdem"]),
                   "liggghts_bytes_per_particle": bpp(lig, base["liggghts"])}
            extra = {"case": case, "n": n, "liggghts_model": ref,
                     "steps": lub["block_steps"] * args.blocks, "warmup": args.flow_warmup,
                     "spread": {"lubdem": lub["spread"], "liggghts": lig["spread"]},
                     "rebuilds_timed": {"lubdem": lub["rebuilds_timed"],
                                        "liggghts": lig["rebuilds_timed"]},
                     "checks": checks,
                     "physics_check": physics_check(checks["lubdem"], checks["liggghts"], s),
                     "lubdem_two_threads_speedup_separate_runs": (
                         None if two is None else
                         two["particle_steps_per_s"] / lub["particle_steps_per_s"])}
            rows.append((row, extra))
            if args.json:
                print(json.dumps(row), flush=True)
                print("# " + as_json(extra), file=sys.stderr, flush=True)
            else:
                say(f"# {case} n = {n} done ({extra['steps']} timed steps after "
                    f"{args.flow_warmup})")
    if not args.json:
        print(f"\n# flowing cases, reference LIGGGHTS {ref}; lubdem one thread")
        print(f"{'case':>8} {'n':>7} {'lubdem':>10} {'LIGGGHTS':>10} {'ratio':>5} "
              f"{'B/p lub':>7} {'B/p LIG':>7} {'rebuilds':>9} {'Z lub':>5} {'Z LIG':>5} "
              f"{'KE diff':>7} {'COM/d':>6} {'dv/v':>5} {'check':>5} {'2 thr':>5}")
        for row, e in rows:
            c, pc, rb = e["checks"], e["physics_check"], e["rebuilds_timed"]
            sp = e["lubdem_two_threads_speedup_separate_runs"]
            print(f"{row['case']:>8} {row['n']:>7} {row['lubdem_particle_steps_per_s']:>10.3e} "
                  f"{row['liggghts_particle_steps_per_s']:>10.3e} {row['ratio']:>5.2f} "
                  f"{row['lubdem_bytes_per_particle']:>7.0f} "
                  f"{row['liggghts_bytes_per_particle']:>7.0f} "
                  f"{rb['lubdem']:>4}/{rb['liggghts']:<4} {c['lubdem']['z']:>5.2f} "
                  f"{c['liggghts']['z']:>5.2f} {100 * pc['kinetic_energy_difference']:>6.1f}% "
                  f"{pc['com_difference_diameters']:>6.3f} "
                  f"{pc['mean_velocity_difference']:>5.3f} "
                  f"{'pass' if pc['passed'] else 'FAIL':>5} "
                  f"{'-' if sp is None else f'{sp:.2f}':>5}")
        print(f"# lubdem, LIGGGHTS: particle-steps/s, median of {args.blocks} timed blocks; "
              f"rebuilds: neighbour-list rebuilds over the timed steps, lubdem/LIGGGHTS; Z: "
              f"grain contacts per grain at the end; KE diff: |KE_lubdem - KE_LIGGGHTS| / "
              f"KE_LIGGGHTS (tolerance {100 * KE_TOLERANCE:.0f} %); COM/d: distance of the "
              f"centres of mass along the walled axes in diameters (tolerance {COM_TOLERANCE}); "
              f"dv/v: distance of the mean velocities / rms speed (tolerance "
              f"{VELOCITY_TOLERANCE}); 2 thr: lubdem's "
              f"two-thread speed-up between separate runs")
    return [r for r, _ in rows]
