"""lubdem against LIGGGHTS, side by side: throughput and memory on a settled bed and in flows.

What it measures
    For N = 1e4 and 1e5 (``--n``) grains, each case in its own fresh process, one after the
    other in one run of this script:

    * particle-steps per second, N * steps / seconds, of lubdem on one thread and of LIGGGHTS
      serial (the plain executable: one MPI rank, no threads), and their ratio lubdem /
      LIGGGHTS. LIGGGHTS runs twice, with ``model hooke/stiffness`` (the reference of the
      ratio and the JSON keys: k_n and damping given directly, the same arithmetic per
      contact as lubdem) and with ``model hooke`` (k_n derived from Young's moduli, which
      LIGGGHTS recomputes with a pow() for every contact every step: 1.8 times slower);
      ``--liggghts-model`` picks them, the first being the reference;
    * memory per particle of both, measured the same way: (peak RSS at N - peak RSS at
      N = 1000) / (N - 1000), the peak RSS being the process's VmHWM read from /proc by this
      script at the moment the timed steps end (the process then waits for this script before
      it writes its final state, so the output buffers are not counted for either code);
    * lubdem on two threads, against a compute-bound two-thread test of the machine itself (a
      Numba parallel loop of pure arithmetic, two equal halves on one and on two threads,
      alternately, best of 7), run just before each two-thread case: how much of the
      machine's own two-thread speed-up lubdem gets, as (lubdem's - 1) / (the machine's - 1).
      lubdem's speed-up is measured the way the machine's is: a one-thread and a two-thread
      simulation of the same bed in one process, timed in alternating blocks (the one-thread
      case's block length), best of 7 each, so that a burst of noise from the other guests
      of the host hits both. The speed-up between the separate one- and two-thread cases
      (each in its own process, minutes apart) is printed too. A memory-bound two-thread
      test (a triad over 3 x 32 MB arrays) is printed for context. Both with each Numba
      threading layer of ``--threading-layer`` (omp, tbb: Numba takes TBB by default once libtbb is installed,
      which the liggghts package does; everything else runs with the first, omp);
    * lubdem with ``lubrication_rough`` (the same solid contact with a 0.1 mm lubrication
      shell per grain, so every listed pair also evaluates the squeeze film) against
      Kelvin-Voigt, one thread: with only the contact model changed (film only), and in
      water (the fluid's drag and buoyancy on every grain as well);
    * a check that both codes run the same physics: after the timed steps each code's final
      positions and velocities are compared (the same function, on both): mean grain-grain
      contacts per grain (Z), wall contacts per grain, largest speed, and the largest
      position difference between the codes, grain by grain (by id); and, before the beds,
      three free collisions (grain-grain head-on at 0.1 m/s, grain-floor at 45 deg, 0.14 m/s)
      whose outgoing velocities and spins are printed for both codes.

    ``--flowing`` instead runs the flowing cases of ``flowing.py`` (``collapse``: a column
    thrown onto the floor; ``chute``: a periodic inclined layer; ``--cases`` picks them):
    the same grains, law and time step, list rebuilds every hundred steps or so, throughput
    and memory per particle of both codes, the rebuilds each counted over the timed steps,
    and a statistical check of the final states (kinetic energy, centre of mass, mean
    velocity). ``--hertz`` adds the same settled bed under Hertz-Mindlin (lubdem
    ``hertz_mindlin`` against LIGGGHTS ``model hertz tangential history``, see the parameter
    mapping) after the Kelvin-Voigt beds. ``--scaling`` instead measures lubdem's one-thread throughput for N = 1e3,
    1e4, 1e5, 1e6 (``--scaling-n``), prints a table and plots it to ``scaling.png`` next to
    this script. ``--profile`` instead times the parts of one lubdem step at N = 1e5
    (``--profile-n``).

The problem (both codes)
    A 3D box of six plane walls, gravity 9.81 m/s^2 along -z; monodisperse spheres d = 2 mm,
    density 2650 kg/m^3 (m = 1.11e-5 kg); linear spring-dashpot normal contact, k_n = 1e4 N/m
    for grain-grain and grain-wall contacts, restitution e = 0.5 (the dashpot is not clamped,
    so the total normal force may turn slightly attractive near separation, in both codes);
    tangential history (incremental linear spring k_t = 2/7 k_n, no tangential dashpot, Coulomb
    limit mu = 0.5); no rolling resistance; velocity-Verlet; time step 1.52 us (lubdem's
    automatic dt: shortest collision time / 50), the same in both. Neighbour skin 0.3 mm
    (0.3 r), list rebuilt when a grain has moved half of it; spatial sorting at the codes'
    defaults, in both only on list rebuilds (lubdem at the first rebuild 1000 steps or more
    after the last sort, ``run.sort_interval``; LIGGGHTS' ``atom_modify sort``), of which the
    still bed has none while timing. The bed is the simple cubic
    stack of ``benchmarks/dem_throughput.py`` (its ``lattice`` and ``make_simulation`` are
    imported, not copied): built in static equilibrium
    for k_n (each layer lowered by the overlap that carries the weight above it, lateral
    pre-compression 0.2 um held by the side walls), 5.9 contacts per grain at N = 1e5. Both
    codes start from the same positions (written as a LIGGGHTS data file, atom ids = lubdem
    ids + 1) and are relaxed untimed for 300 steps with a drag that takes 5 % of the velocity
    per step (lubdem: velocities scaled by 0.95 after each step; LIGGGHTS: ``fix viscous``
    with gamma = 0.05 m / dt, translation only), then 20 warm-up steps, then the timed steps:
    3 blocks (``--blocks``) of 2e7 / N / 3 steps each (``--budget``: 2000 steps at N = 1e4,
    200 at 1e5), whose median throughput is reported with the spread of the blocks.

Parameter mapping
    lubdem: ``contact = {model = "kelvin_voigt", restitution = 0.5, friction = 0.5,
    stiffness = 1e4}``: F_n = k_n delta + c_n v_n with c_n = 2 zeta sqrt(m* k_n), zeta =
    -ln e / sqrt(pi^2 + ln^2 e); k_t = 2/7 k_n, no tangential damping (``kelvin_voigt``
    defaults); m* = m/2 for a pair, m for a wall contact.

    LIGGGHTS ``hooke/stiffness`` (the reference): ``pair_style gran model hooke/stiffness
    tangential history tangential_damping off`` and the same for the six ``fix wall/gran``
    primitive planes (type 2); property/global kn = 1e4, kt = 2/7 kn = 2857 N/m for every type
    pair, and gamman = 2 zeta sqrt(k_n / m*) per type pair (18291 /s grain-grain, 12934 /s
    grain-wall; LIGGGHTS multiplies it by m*, ``absolute_damping off``), so gamma_n = c_n;
    gammat = 0; coefficientFriction = 0.5.

    LIGGGHTS ``hooke``: ``pair_style gran model hooke tangential history ktToKnUser on
    tangential_damping off`` and the same for every ``fix wall/gran``.
    LIGGGHTS derives, per contact, k_n = 16/15 sqrt(R*) Y* (15 m* V^2 / (16 sqrt(R*) Y*))^(1/5)
    (R* = r/2, m* = m/2 for a pair; R* = r, m* = m for a wall; V = characteristicVelocity) and
    gamma_n = sqrt(4 m* k_n / (1 + (pi / ln e)^2)), which equals lubdem's c_n exactly. So
    k_n is matched by the Young's moduli: inverting, Y* = k_n^(5/4) / (16/15 sqrt(R*)
    (m* V^2)^(1/4)); with V = 1 m/s and nu = 0.3 the grains (type 1) get Y = 2 (1 - nu^2) Y*_pair
    = 1.57e8 Pa, and the walls (type 2) the Y that makes 1 / Y*_wall = (1 - nu^2) / Y_grain +
    (1 - nu^2) / Y_wall (6.6e7 Pa): both contacts then have k_n = 1e4 N/m (printed, recomputed
    from LIGGGHTS' formula). coefficientRestitution = 0.5, coefficientFriction = 0.5 for all
    type pairs; ``ktToKnUser on`` gives k_t = 2/7 k_n; ``tangential_damping off`` drops
    LIGGGHTS' default gamma_t = gamma_n.

    Hertz-Mindlin (``--hertz``): lubdem ``contact = {model = "hertz_mindlin", restitution =
    0.5, friction = 0.5}`` with ``youngs_modulus = 5e8`` Pa and ``poisson_ratio = 0.3`` for the
    grains and the walls (``dem_throughput.MATERIAL_BY_MODEL``); LIGGGHTS ``pair_style gran
    model hertz tangential history`` with the same youngsModulus, poissonsRatio,
    coefficientRestitution and coefficientFriction and its default tangential damping (the
    normal one, while sticking), which is lubdem's ``hertz_mindlin`` law. The lattice is built
    in equilibrium for Hertz's law (k = 4/3 E* sqrt(R*), overlap to the power 1.5); dt is
    lubdem's automatic step for that law (8.7e-7 s), used by both.

    Remaining differences: LIGGGHTS rotates the tangential spring by projection only (lubdem
    also restores its length), and lubdem weights the dashpot by the in-contact fraction of
    the step at the first and last step of a contact, which makes its restitution second
    order in dt: in the free collisions lubdem gives e = 0.4993 (pair) and 0.4996 (wall),
    LIGGGHTS 0.4927 and 0.4920, and the 45 deg wall impact leaves vx and omega_y within 4 %.
    On the bed the two codes agree to the last digits: the same Z (5.72 at N = 1e4, 5.87 at
    1e5) and wall contacts, largest speed 1e-12 m/s in both, positions equal within 2e-18 m.

How long it takes
    About 2 minutes for the defaults on the development machine (2 vCPUs, about 2 GHz), add
    about 20 s of Numba compilation after any change to lubdem's sources. ``--scaling``:
    about 75 s (the N = 1e6 process peaks at 600 MiB). ``--profile``: about 10 s. The
    machine is shared: the script prints the load average and the CPU share that other
    processes and the hypervisor took during the run; compare figures within one run.

Command
    python benchmarks/vs_liggghts/run.py                  # tables, about 2 minutes
    python benchmarks/vs_liggghts/run.py --json           # one JSON object per size
    python benchmarks/vs_liggghts/run.py --flowing        # flowing cases, about 15 minutes
    python benchmarks/vs_liggghts/run.py --n 10000 --no-threads --no-lubrication --hertz
                                                          # Hertz bed beside the KV bed
    python benchmarks/vs_liggghts/run.py --scaling        # lubdem 1e3..1e6, scaling.png
    python benchmarks/vs_liggghts/run.py --profile        # where one lubdem step goes

    LIGGGHTS comes from the Debian package (``apt-get install liggghts``; executable
    ``liggghts``, or give ``--liggghts PATH``); this script installs nothing. JSON keys: case
    (``settled_bed``, or the flowing case), n, lubdem_particle_steps_per_s,
    liggghts_particle_steps_per_s, ratio, lubdem_bytes_per_particle,
    liggghts_bytes_per_particle; everything else (two-thread and lubrication figures,
    rebuilds, checks, spreads) goes to stderr as ``# {...}`` lines with --json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # benchmarks/, for dem_throughput
import dem_throughput as bench  # noqa: E402  (also puts src/ on the path if needed)
import flowing  # noqa: E402  (the flowing cases)

import numpy as np  # noqa: E402

KV = bench.CONTACT_MODELS["kelvin_voigt"]
K_N = KV["stiffness"]  # [N/m]
RESTITUTION = KV["restitution"]
FRICTION = KV["friction"]
KT_RATIO = 2.0 / 7.0  # lubdem kelvin_voigt default k_t / k_n
RADIUS = 0.5 * bench.DIAMETER  # [m]
MASS = 4.0 / 3.0 * math.pi * RADIUS**3 * bench.DENSITY  # [kg]
LATTICE = "sc"
POISSON = 0.3  # LIGGGHTS poissonsRatio (any value: the Young's moduli absorb it)
CHAR_VELOCITY = 1.0  # LIGGGHTS characteristicVelocity [m/s] (likewise)
BASELINE_N = bench.BASELINE_N
#: lubdem's benchmark model (dem_throughput) that each LIGGGHTS model is compared with.
LUBDEM_MODEL = {"hooke/stiffness": "kelvin_voigt", "hooke": "kelvin_voigt",
                "hertz": "hertz_mindlin"}
HERTZ = bench.CONTACT_MODELS["hertz_mindlin"]
HERTZ_MATERIAL = bench.MATERIAL_BY_MODEL["hertz_mindlin"]
#: The lubricated lubdem cases (dem_throughput model -> key prefix in the JSON extras): the
#: film alone (only the contact model differs from the Kelvin-Voigt bed), and the same in water
#: (with the fluid's drag and buoyancy on the grains, as the earlier versions measured).
LUBRICATED = {"lubrication_rough_film_only": "lubrication_film_only",
              "lubrication_rough": "lubrication"}
SCALING_PNG = HERE / "scaling.png"
MARKER, ACK = "timed_done", "ack"
#: Alternating one-/two-thread rounds of lubdem's speed-up test, as in the machine test.
SPEEDUP_ROUNDS = 7
#: Numba threading layers for the two-thread cases; the first is used for everything else.
THREADING_LAYERS = ["omp", "tbb"]


# -- parameter mapping -----------------------------------------------------------------------
def damping_ratio(e: float) -> float:
    ln_e = math.log(e)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


def hooke_kn(y_eff: float, r_eff: float, m_eff: float, v_char: float = CHAR_VELOCITY) -> float:
    """k_n [N/m] of LIGGGHTS' ``model hooke`` (normal_model_hooke.h)."""
    s = math.sqrt(r_eff)
    return 16.0 / 15.0 * s * y_eff * (15.0 * m_eff * v_char**2 / (16.0 * s * y_eff)) ** 0.2


def hooke_y_eff(k_n: float, r_eff: float, m_eff: float, v_char: float = CHAR_VELOCITY) -> float:
    """Y* [Pa] for which ``hooke_kn`` gives k_n: the inverse of the formula above."""
    return k_n**1.25 / (16.0 / 15.0 * math.sqrt(r_eff) * (m_eff * v_char**2) ** 0.25)


def liggghts_materials(model: str) -> tuple[str, str, dict]:
    """(property/global fixes, model keywords, summary) that give LIGGGHTS lubdem's contact."""
    e, mu = RESTITUTION, FRICTION
    pair_m, wall_m = 0.5 * MASS, MASS  # reduced masses
    if model == "hooke":
        y_pair = hooke_y_eff(K_N, 0.5 * RADIUS, pair_m)
        y_wall_eff = hooke_y_eff(K_N, RADIUS, wall_m)
        c = 1.0 - POISSON**2
        y_grain = 2.0 * c * y_pair
        y_wall = c / (1.0 / y_wall_eff - c / y_grain)
        y12 = 1.0 / (c / y_grain + c / y_wall)
        summary = {"youngs_grain": y_grain, "youngs_wall": y_wall, "poisson": POISSON,
                   "characteristic_velocity": CHAR_VELOCITY,
                   "k_n_pair": hooke_kn(y_grain / (2 * c), 0.5 * RADIUS, pair_m),
                   "k_n_wall": hooke_kn(y12, RADIUS, wall_m)}
        fixes = "\n".join([
            f"fix m1 all property/global youngsModulus peratomtype {y_grain!r} {y_wall!r}",
            f"fix m2 all property/global poissonsRatio peratomtype {POISSON} {POISSON}",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 2 "
            f"{e} {e} {e} {e}",
            f"fix m4 all property/global coefficientFriction peratomtypepair 2 "
            f"{mu} {mu} {mu} {mu}",
            f"fix m5 all property/global characteristicVelocity scalar {CHAR_VELOCITY}"])
        return fixes, "ktToKnUser on tangential_damping off", summary
    if model == "hooke/stiffness":
        zeta = damping_ratio(e)
        g_pair = 2.0 * zeta * math.sqrt(K_N / pair_m)  # LIGGGHTS multiplies by m*
        g_wall = 2.0 * zeta * math.sqrt(K_N / wall_m)
        kt = KT_RATIO * K_N
        fixes = "\n".join([
            f"fix m1 all property/global kn peratomtypepair 2 {K_N} {K_N} {K_N} {K_N}",
            f"fix m2 all property/global kt peratomtypepair 2 {kt!r} {kt!r} {kt!r} {kt!r}",
            f"fix m3 all property/global gamman peratomtypepair 2 "
            f"{g_pair!r} {g_wall!r} {g_wall!r} {g_pair!r}",
            "fix m4 all property/global gammat peratomtypepair 2 0 0 0 0",
            f"fix m5 all property/global coefficientFriction peratomtypepair 2 "
            f"{mu} {mu} {mu} {mu}"])
        summary = {"kn": K_N, "kt": kt, "gamman_pair": g_pair, "gamman_wall": g_wall}
        return fixes, "tangential_damping off", summary
    if model == "hertz":
        # LIGGGHTS' defaults (tangential damping on while sticking) are lubdem's hertz_mindlin.
        y, nu = HERTZ_MATERIAL["youngs_modulus"], HERTZ_MATERIAL["poisson_ratio"]
        e, mu = HERTZ["restitution"], HERTZ["friction"]
        fixes = "\n".join([
            f"fix m1 all property/global youngsModulus peratomtype {y!r} {y!r}",
            f"fix m2 all property/global poissonsRatio peratomtype {nu} {nu}",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 2 "
            f"{e} {e} {e} {e}",
            f"fix m4 all property/global coefficientFriction peratomtypepair 2 "
            f"{mu} {mu} {mu} {mu}"])
        return fixes, "", {"youngs_modulus": y, "poisson": nu, "restitution": e, "friction": mu}
    raise ValueError(f"unknown LIGGGHTS model '{model}'")


# -- LIGGGHTS input ------------------------------------------------------------------------
LIGGGHTS_HEAD = """\
# written by benchmarks/vs_liggghts/run.py
atom_style granular
atom_modify map array
boundary {boundary}
newton off
communicate single vel yes
units si
processors 1 1 1
read_data {data}
neighbor {skin!r} bin
neigh_modify delay 0 every 1 check yes
{materials}
pair_style gran model {model} tangential history {opts}
pair_coeff * *
timestep {dt!r}
fix integr all nve/sphere
{walls}
thermo_style custom step atoms ke
thermo 100000000
thermo_modify lost error norm no
"""

#: The end of every case's script: warm-up, timed blocks, the marker for the peak RSS, the
#: wait for this script, the final state.
LIGGGHTS_TIMED = """\
run {warmup}
{blocks}
shell touch {marker}
shell sh {wait}
write_dump all custom {dump} id x y z vx vy vz omegax omegay omegaz modify sort id \
format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
"""
LIGGGHTS_BED = """\
fix gravi all gravity {g!r} vector 0.0 0.0 -1.0
fix relax all viscous {gamma!r}
run {relax}
unfix relax
""" + LIGGGHTS_TIMED

LIGGGHTS_COLLISIONS = """\
run {steps}
write_dump all custom {dump} id x y z vx vy vz omegax omegay omegaz modify sort id \
format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
"""


def write_liggghts_data(path: Path, x: np.ndarray, lo, hi, v: np.ndarray | None = None,
                        periodic=(False, False, False)) -> None:
    """LIGGGHTS data file (atom_style granular: id type diameter density x y z), ids 1..n.
    The simulation box extends one diameter past the walls (which are fixes, at lo and hi);
    along a periodic axis it is [lo, hi], the period."""
    n = x.shape[0]
    lo, hi = [float(c) for c in lo], [float(c) for c in hi]
    lines = ["LIGGGHTS data file written by benchmarks/vs_liggghts/run.py", "",
             f"{n} atoms", "2 atom types", ""]
    for a, name in enumerate("xyz"):
        pad = 0.0 if periodic[a] else bench.DIAMETER
        lines.append(f"{lo[a] - pad!r} {hi[a] + pad!r} {name}lo {name}hi")
    lines += ["", "Atoms", ""]
    ids = np.arange(1, n + 1)
    body = np.column_stack([ids, np.ones(n), np.full(n, bench.DIAMETER),
                            np.full(n, bench.DENSITY), x])
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
        np.savetxt(f, body, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
        if v is not None:
            f.write("\nVelocities\n\n")
            np.savetxt(f, np.column_stack([ids, v, np.zeros((n, 3))]),
                       fmt=["%d"] + ["%.17g"] * 6)


def liggghts_input(model: str, data: Path, dt: float, lo, hi,
                   periodic=(False, False, False)) -> str:
    """The script's head: plane walls at lo and hi on every axis not periodic."""
    materials, opts, _ = liggghts_materials(model)
    lo, hi = [float(c) for c in lo], [float(c) for c in hi]
    walls = []
    for a, name in enumerate("xyz"):
        if periodic[a]:
            continue
        for side, pos in (("lo", lo[a]), ("hi", hi[a])):
            walls.append(f"fix w{name}{side} all wall/gran model {model} tangential history "
                         f"primitive type 2 {name}plane {pos!r} {opts}")
    skin = 0.3 * RADIUS  # lubdem's default run.skin
    return LIGGGHTS_HEAD.format(data=data, skin=skin, materials=materials, model=model,
                                opts=opts, dt=dt, walls="\n".join(walls),
                                boundary=" ".join("p" if q else "f" for q in periodic))


def read_dump(path: Path) -> dict:
    """Final state from a LIGGGHTS dump: ids from 0 (lubdem's), x, v, omega."""
    with open(path) as f:
        lines = f.readlines()
    start = next(k for k, s in enumerate(lines) if s.startswith("ITEM: ATOMS")) + 1
    a = np.loadtxt(lines[start:], ndmin=2)
    return {"id": a[:, 0].astype(np.int64) - 1, "x": a[:, 1:4], "v": a[:, 4:7],
            "omega": a[:, 7:10]}


LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms")
PART_RE = re.compile(r"^(Pair|Neigh|Comm|Outpt|Modify|Other)\s+time \(%\) = ([0-9.eE+-]+)", re.M)
BUILDS_RE = re.compile(r"Neighbor list builds = (\d+)")


def parse_liggghts_log(text: str) -> list[dict]:
    """One dict per ``run``: loop seconds, steps, atoms, time by section, list builds."""
    runs = []
    chunks = text.split("Loop time of ")[1:]
    for c in chunks:
        m = LOOP_RE.match("Loop time of " + c)
        parts = {k: float(v) for k, v in PART_RE.findall(c.split("Loop time of ")[0])}
        b = BUILDS_RE.search(c)
        runs.append({"seconds": float(m.group(1)), "steps": int(m.group(2)),
                     "atoms": int(m.group(3)), "parts": parts,
                     "builds": int(b.group(1)) if b else None})
    return runs


def timed_builds(runs: list[dict], blocks: int) -> int:
    """List builds over the last ``blocks`` runs. LIGGGHTS' count is cumulative over runs
    with ``pre no`` (it restarts only at a run's setup), so it is the last count less the
    count of the run before the timed ones."""
    last, before = runs[-1]["builds"], runs[-blocks - 1]["builds"]
    return (last or 0) - (before or 0)


# -- processes, peak RSS -----------------------------------------------------------------------
def vm_hwm(pid: int) -> int:
    """Peak resident set size [bytes] of a live process (VmHWM, what ru_maxrss reports)."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmHWM for pid {pid}")


#: 1-minute load average at the start of every measured case (other work on the machine).
LOADS: list[float] = []


def cpu_seconds() -> tuple[float, float, float, float]:
    """(wall clock, CPU seconds busy in this machine, CPU seconds stolen by the hypervisor,
    CPU seconds of this script and its finished children) [s]: the difference of two
    readings gives other work's share."""
    import resource

    with open("/proc/stat") as f:  # user nice system idle iowait irq softirq steal ...
        t = [int(v) for v in f.readline().split()[1:9]]
    tick = os.sysconf("SC_CLK_TCK")
    busy = (t[0] + t[1] + t[2] + t[5] + t[6]) / tick
    ours = sum(getattr(resource.getrusage(w), k) for w in (resource.RUSAGE_SELF,
               resource.RUSAGE_CHILDREN) for k in ("ru_utime", "ru_stime"))
    return time.time(), busy, t[7] / tick, ours


def other_load(start: tuple[float, float, float, float]) -> str:
    wall, busy, steal, ours = (b - a for a, b in zip(start, cpu_seconds()))
    return (f"other processes used {max(0.0, busy - ours) / wall:.2f} and the hypervisor "
            f"stole {steal / wall:.2f} of the {os.cpu_count()} CPUs on average over the "
            f"{wall:.0f} s of this run")


def run_measured(cmd: list[str], cwd: Path, env: dict, log: Path) -> dict:
    """Run ``cmd``; when it touches MARKER in cwd (its timed steps are done), read its peak
    RSS and let it go on (ACK). Returns rc, peak_rss_bytes (then), lifetime ru_maxrss."""
    LOADS.append(os.getloadavg()[0])
    for name in (MARKER, ACK):
        (cwd / name).unlink(missing_ok=True)
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT)
        hwm = None
        while True:
            pid, status, ru = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if hwm is None and (cwd / MARKER).exists():
                hwm = vm_hwm(proc.pid)
                (cwd / ACK).touch()
            time.sleep(0.01)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return {"rc": proc.returncode, "peak_rss_bytes": hwm, "lifetime_maxrss_bytes":
            ru.ru_maxrss * 1024}


def child_env(threads: int | None = None, layer: str | None = None) -> dict:
    import lubdem

    env = dict(os.environ)
    src = str(Path(lubdem.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["OMP_NUM_THREADS"] = "1"  # no BLAS / OpenMP threads besides Numba's own
    env.setdefault("NUMBA_NUM_THREADS", str(max(2, threads or 1)))
    # Numba prefers TBB when libtbb is present (the liggghts package brings it in): say which.
    env["NUMBA_THREADING_LAYER"] = layer or THREADING_LAYERS[0]
    return env


def fail(what: str, log: Path) -> None:
    sys.stderr.write(log.read_text()[-4000:])
    raise SystemExit(f"{what} failed (log above, {log})")


# -- lubdem side -------------------------------------------------------------------------------
def hand_over(out: Path) -> None:
    """In a timed child, after its timed steps: let the parent read the peak RSS now."""
    (out / MARKER).touch()
    while not (out / ACK).exists():
        time.sleep(0.005)


def lubdem_case(n: int, threads: int, model: str, steps: int, blocks: int, warmup: int,
                relax: int, out: Path | None) -> dict:
    """One timed lubdem case (run in its own process by ``spawn_lubdem``)."""
    t0 = time.perf_counter()
    sim, shape = bench.make_simulation(n, threads, model, LATTICE)
    t_build = time.perf_counter() - t0
    p = sim.state.particles
    t0 = time.perf_counter()
    bench.relax_bed(sim, relax)
    t_relax = time.perf_counter() - t0
    sim.run_steps(warmup)
    result = {"code": "lubdem", "model": model, "n": n, "threads": threads,
              **bench.timed_blocks(sim, steps, blocks), "dt": sim.system.dt,
              "build_s": t_build, "relax_s": t_relax, "shape": list(shape)}
    if out is not None:
        hand_over(out)
        np.savez(out / "lubdem_state.npz", id=p.id, x=p.x, v=p.v, omega=p.omega)
    return result


def spawn_lubdem(n: int, threads: int, model: str, args, work: Path,
                 steps: int | None = None, layer: str | None = None) -> dict:
    steps = steps if steps is not None else steps_for(n, args)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--lubdem-case", str(n),
           str(threads), model, "--steps", str(steps), "--blocks", str(args.blocks),
           "--warmup", str(args.warmup), "--relax", str(args.relax), "--out", str(work)]
    log = work / f"lubdem_{n}_{threads}_{model}.log"
    r = run_measured(cmd, work, child_env(threads, layer), log)
    if r["rc"] != 0:
        fail(f"lubdem case n={n} threads={threads} model={model}", log)
    res = json.loads(log.read_text().strip().splitlines()[-1])
    res.update(r)
    res.update(throughput(n, res["block_steps"], res["block_seconds"]))
    if (work / "lubdem_state.npz").exists():
        res["state"] = dict(np.load(work / "lubdem_state.npz"))
        (work / "lubdem_state.npz").unlink()
    return res


def throughput(n: int, block_steps: int, block_seconds: list[float]) -> dict:
    rates = [n * block_steps / s for s in block_seconds]
    med = statistics.median(rates)
    return {"particle_steps_per_s": med, "block_rates": rates,
            "spread": (max(rates) - min(rates)) / med}


def steps_for(n: int, args, budget: float | None = None) -> int:
    """Timed steps: a particle-step budget (default ``--budget``), at least 10 per block."""
    budget = args.budget if budget is None else budget
    return max(10 * args.blocks, int(round(budget / n / args.blocks)) * args.blocks)


# -- LIGGGHTS side -----------------------------------------------------------------------------
def run_liggghts(args, work: Path, tag: str, script: str, what: str) -> tuple[dict, list[dict]]:
    """Run a LIGGGHTS script (``in.TAG``) serially in ``work``, measured (``run_measured``):
    that result and the log's runs (``parse_liggghts_log``); ``fail`` with ``what`` if it
    did not finish."""
    inp = work / f"in.{tag}"
    inp.write_text(script)
    log, out = work / f"liggghts_{tag}.log", work / f"liggghts_{tag}.out"
    r = run_measured([args.liggghts, "-in", inp.name, "-log", log.name, "-screen", "none",
                      "-nocite"], work, child_env(1), out)
    if r["rc"] != 0 or not log.exists():
        fail(what, log if log.exists() else out)
    return r, parse_liggghts_log(log.read_text())


def spawn_liggghts(n: int, dt: float, model: str, args, work: Path) -> dict:
    steps = steps_for(n, args)
    x, lo, hi, shape = bed_lattice(n, LUBDEM_MODEL[model])
    data = work / f"bed_{n}.data"
    write_liggghts_data(data, x, lo, hi)
    del x
    (work / "wait.sh").write_text(f"while [ ! -e {ACK} ]; do sleep 0.005; done\n")
    per_block = max(1, steps // args.blocks)
    tag = f"{n}_{model.replace('/', '_')}"
    dump = work / f"liggghts_{tag}.dump"
    script = liggghts_input(model, data, dt, lo, hi) + LIGGGHTS_BED.format(
        g=bench.GRAVITY, gamma=bench.RELAX_DAMPING * MASS / dt, relax=args.relax,
        warmup=args.warmup, blocks="\n".join([f"run {per_block} pre no"] * args.blocks),
        marker=MARKER, wait="wait.sh", dump=dump)
    r, runs = run_liggghts(args, work, f"bed_{tag}", script, f"LIGGGHTS n={n} model {model}")
    timed = runs[-args.blocks:]
    parts: dict[str, float] = {}
    for t in timed:
        for k, v in t["parts"].items():
            parts[k] = parts.get(k, 0.0) + v
    res = {"code": "liggghts", "model": model, "n": n, "threads": 1,
           "block_steps": per_block, "block_seconds": [t["seconds"] for t in timed],
           "rebuilds_timed": timed_builds(runs, args.blocks),
           "parts_s": parts, "relax_s": runs[0]["seconds"], "dt": dt, "shape": list(shape)}
    res.update(r)
    res.update(throughput(n, per_block, res["block_seconds"]))
    res["state"] = read_dump(dump)
    for f in (data, dump):
        f.unlink(missing_ok=True)
    return res


def bed_lattice(n: int, model: str):
    """The settled bed's lattice for lubdem benchmark model ``model`` (positions, lo, hi,
    shape), the same for both codes."""
    return bench.lattice(n, LATTICE, RADIUS, MASS, bench.springs_for(model, RADIUS))


# -- same physics? -------------------------------------------------------------------------------
def bed_checks(state: dict, lo, hi) -> dict:
    """Contacts per grain, wall contacts per grain and largest speed of a final state; the same
    function for both codes."""
    from scipy.spatial import cKDTree

    x = state["x"]
    n = x.shape[0]
    pairs = cKDTree(x).query_pairs(bench.DIAMETER, output_type="ndarray")
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    in_contact = int((d < bench.DIAMETER).sum())
    walls = sum(int((x[:, a] - lo[a] < RADIUS).sum() + (hi[a] - x[:, a] < RADIUS).sum())
                for a in range(3))
    return {"z": 2.0 * in_contact / n, "z_wall": walls / n,
            "max_speed": float(np.linalg.norm(state["v"], axis=1).max())}


def position_difference(a: dict, b: dict, key: str = "x") -> float:
    """Largest |x_a - x_b| [m] over grains matched by id (of ``key``: "v" for velocities)."""
    xa = a[key][np.argsort(a["id"])]
    xb = b[key][np.argsort(b["id"])]
    return float(np.linalg.norm(xa - xb, axis=1).max())


#: Free collisions: a head-on pair along x at +-0.05 m/s, and a grain hitting the floor at
#: 45 deg (vx = 0.1, vz = -0.1 m/s); no gravity, 0.1 um gaps, 300 steps.
COLLISION_GAP = 1e-7  # [m]
COLLISION_STEPS = 300
COLLISION_BOX = (0.02, 0.02, 0.02)  # [m]


def collision_setup():
    r, g = RADIUS, COLLISION_GAP
    x = np.array([[0.01 - r - 0.5 * g, 0.015, 0.01], [0.01 + r + 0.5 * g, 0.015, 0.01],
                  [0.005, 0.005, r + g]])
    v = np.array([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0], [0.1, 0.0, -0.1]])
    return x, v


def collision_summary(state: dict) -> dict:
    order = np.argsort(state["id"])
    v, w = state["v"][order], state["omega"][order]
    return {"e_pair": float((v[1, 0] - v[0, 0]) / 0.1), "e_wall": float(v[2, 2] / 0.1),
            "vx_wall_out": float(v[2, 0]), "omega_y_wall_out": float(w[2, 1])}


def lubdem_collisions() -> dict:
    from lubdem.builder import build
    from lubdem.config import parse_config
    from lubdem.simulation import Simulation

    x, v = collision_setup()
    cfg = parse_config({
        "run": {"dim": 3, "duration": 1.0, "threads": 1, "gravity": [0.0, 0.0, 0.0],
                "vtk": False, "energy_budget": False},
        "domain": {"lo": [0.0, 0.0, 0.0], "hi": list(COLLISION_BOX), "walls": True,
                   "wall_material": "wall"},
        "materials": [{"name": "grain", "density": bench.DENSITY}, {"name": "wall"}],
        "contact": KV,
        "particles": [{"material": "grain", "layout": "list", "radius": RADIUS,
                       "positions": x.tolist(), "velocities": v.tolist()}],
    })
    system, state = build(cfg)
    sim = Simulation(system, state)
    sim.run_steps(COLLISION_STEPS)
    p = sim.state.particles
    return {"dt": system.dt, **collision_summary({"id": p.id, "v": p.v, "omega": p.omega})}


def liggghts_collisions(dt: float, model: str, args, work: Path) -> dict:
    x, v = collision_setup()
    data = work / "collisions.data"
    write_liggghts_data(data, x, (0.0, 0.0, 0.0), COLLISION_BOX, v=v)
    dump = work / "collisions.dump"
    script = liggghts_input(model, data, dt, (0.0, 0.0, 0.0), COLLISION_BOX)
    script += LIGGGHTS_COLLISIONS.format(steps=COLLISION_STEPS, dump=dump)
    (work / "in.collisions").write_text(script)
    log = work / "collisions.log"
    out = subprocess.run([args.liggghts, "-in", "in.collisions", "-log", log.name,
                          "-screen", "none", "-nocite"], cwd=work, env=child_env(1))
    if out.returncode != 0:
        fail("LIGGGHTS collisions", log)
    return collision_summary(read_dump(dump))


# -- the machine's own two-thread speed-up -------------------------------------------------------
def machine_test() -> dict:
    """Two-thread speed-up of pure arithmetic and of a memory-bound triad, in this process."""
    import numba
    from numba import njit, prange

    @njit(parallel=True, cache=False)
    def arithmetic(iters):
        out = np.empty(2)
        for c in prange(2):  # two equal halves: one thread does both, two do one each
            a0, a1, a2, a3 = 1.0 + c, 1.1 + c, 1.2 + c, 1.3 + c
            for _ in range(iters):  # four independent multiply-add chains and a square root
                a0 = a0 * 0.9999999 + 1e-7
                a1 = a1 * 0.9999998 + 2e-7
                a2 = a2 * 0.9999997 + math.sqrt(a3) * 1e-7
                a3 = a3 * 0.9999996 + 4e-7
            out[c] = a0 + a1 + a2 + a3
        return out

    @njit(parallel=True, cache=False)
    def triad(a, b, c, s):
        n = a.shape[0]
        for h in prange(2):
            for i in range(h * n // 2, (h + 1) * n // 2):
                a[i] = b[i] + s * c[i]

    def once(f, *a):
        t0 = time.perf_counter()
        f(*a)
        return time.perf_counter() - t0

    iters = 50_000_000  # about 0.2 s on one thread
    m = 4_000_000  # 3 x 32 MB, well past the L3 cache
    a, b, c = np.zeros(m), np.ones(m), np.ones(m)
    arithmetic(1000)
    triad(a, b, c, 0.5)
    times = {k: [] for k in ("arith_1", "arith_2", "triad_1", "triad_2")}
    for _ in range(7):  # one and two threads alternately, so a burst of noise hits both
        for t in (1, 2):
            numba.set_num_threads(t)
            times[f"arith_{t}"].append(once(arithmetic, iters))
            times[f"triad_{t}"].append(min(once(triad, a, b, c, 0.5) for _ in range(3)))
    res = {k: (min(v), statistics.median(v)) for k, v in times.items()}
    return {"arithmetic_speedup": res["arith_1"][0] / res["arith_2"][0],
            "arithmetic_speedup_median": res["arith_1"][1] / res["arith_2"][1],
            "triad_speedup": res["triad_1"][0] / res["triad_2"][0],
            "arithmetic_1_thread_s": res["arith_1"][0],
            "triad_1_thread_GBps": 3 * 8 * m / res["triad_1"][0] / 1e9,
            "threads_available": numba.config.NUMBA_NUM_THREADS,
            "threading_layer": numba.threading_layer()}


def speedup_case(n: int, steps: int, blocks: int, warmup: int, relax: int,
                 rounds: int = SPEEDUP_ROUNDS) -> dict:
    """lubdem's two-thread speed-up measured as the machine's is: a one-thread and a
    two-thread simulation of the same bed in this process, timed in alternating blocks of
    the one-thread case's block length, ``rounds`` of each; best and median block times."""
    import numba

    sims = {}
    for t in (1, 2):
        numba.set_num_threads(t)
        sims[t], _ = bench.make_simulation(n, t, "kelvin_voigt", LATTICE)
        bench.relax_bed(sims[t], relax)
        sims[t].run_steps(warmup)
    per_block = max(1, steps // blocks)
    times = {1: [], 2: []}
    for _ in range(rounds):  # alternately, so a burst of noise hits both
        for t, sim in sims.items():
            numba.set_num_threads(t)
            t0 = time.perf_counter()
            sim.run_steps(per_block)
            times[t].append(time.perf_counter() - t0)
    best = {t: min(v) for t, v in times.items()}
    med = {t: statistics.median(v) for t, v in times.items()}
    return {"n": n, "block_steps": per_block, "rounds": rounds,
            "speedup": best[1] / best[2], "speedup_median": med[1] / med[2],
            "particle_steps_per_s": {str(t): n * per_block / best[t] for t in best},
            "threading_layer": numba.threading_layer()}


def spawn_self(flag: list[str], work: Path, threads: int = 2, layer: str | None = None) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), *flag]
    out = subprocess.run(cmd, env=child_env(threads, layer), capture_output=True, text=True,
                         cwd=work)
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"{' '.join(flag)} failed")
    return json.loads(out.stdout.strip().splitlines()[-1])


# -- profile of one lubdem step ------------------------------------------------------------------
def profile_case(n: int, steps: int, relax: int, threads: int = 1) -> dict:
    """Wall time by part of ``Simulation.step`` (the module-level kernels it calls, wrapped
    with timers in this process only)."""
    import lubdem.simulation as simmod

    sim, _ = bench.make_simulation(n, threads, "kelvin_voigt", LATTICE)
    bench.relax_bed(sim, relax)
    sim.run_steps(20)
    acc: dict[str, float] = {}

    def timed(name, f):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            r = f(*a, **k)
            acc[name] = acc.get(name, 0.0) + time.perf_counter() - t0
            return r
        return wrapper

    names = {"contact_forces": "contact loop (pairs + walls)",
             "add_chunks_and_kick": "sum force buffers + closing half kick (+ next m g)",
             "advance": "half kick, drift, predictor, displacement",
             "add_acceleration": "gravity (first step only: then left by the sum)",
             "add_chunks_and_kick_parallel": "sum force buffers + closing half kick, threads",
             "advance_parallel": "half kick, drift, predictor, displacement, threads"}
    for k in names:
        if k != "contact_forces":
            setattr(simmod, k, timed(k, getattr(simmod, k)))
    # The contact loop is the generated module's (lubdem.contact.generate): time it there.
    sim._kernels = types.SimpleNamespace(
        HIST_SIZE=sim._kernels.HIST_SIZE,
        contact_forces=timed("contact_forces", sim._kernels.contact_forces))
    pl_cls = type(sim.state.pairs)
    pl_cls.needs_rebuild = timed("needs_rebuild", pl_cls.needs_rebuild)
    names["needs_rebuild"] = "rebuild check"
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    total = time.perf_counter() - t0
    ms = {names[k]: 1e3 * v / steps for k, v in acc.items()}
    ms["rest (Python per step)"] = 1e3 * total / steps - sum(ms.values())
    pl = sim.state.pairs
    return {"n": n, "threads": threads, "steps": steps, "ms_per_step": 1e3 * total / steps,
            "parts_ms": ms,
            "pairs_listed": int(pl.npairs), "wall_candidates": int(pl.nwall)}


# -- drivers -----------------------------------------------------------------------------------
def compare(args) -> None:
    log = sys.stderr if args.json else sys.stdout
    work = Path(tempfile.mkdtemp(prefix="lubdem_vs_liggghts_"))
    say = (lambda s: print(s, file=log, flush=True))
    cpu0 = cpu_seconds()
    models = list(dict.fromkeys(args.liggghts_model))
    ref = models[0]  # the LIGGGHTS model the JSON keys and the ratio refer to
    load0 = os.getloadavg()
    say(f"# lubdem vs LIGGGHTS ({args.liggghts}; models {', '.join(models)}, reference "
        f"{ref}); load average at start {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}; "
        f"{os.cpu_count()} CPUs; work dir {work}")
    for m in models:
        say(f"# mapping, {m}: " + json.dumps(
            {k: float(f"{v:.6g}") for k, v in liggghts_materials(m)[2].items()}))
    # Fill Numba's on-disk cache (discarded cases), and learn lubdem's dt.
    warm = spawn_lubdem(BASELINE_N, 1, "kelvin_voigt", args, work, steps=2 * args.blocks)
    if not args.no_lubrication:
        for model in LUBRICATED:
            spawn_lubdem(BASELINE_N, 1, model, args, work, steps=2 * args.blocks)
    dt = warm["dt"]
    say(f"# dt = {dt:.6g} s (lubdem's automatic step, used by both)")

    # Free collisions: restitution and tangential response in both codes.
    say("# free collisions: e_pair, e_wall; vx [m/s] and omega_y [rad/s] after the 45 deg "
        "wall impact (in: vx = 0.1, vz = -0.1)")
    cols = [("lubdem", spawn_self(["--lubdem-collisions"], work, threads=1))]
    cols += [(f"LIGGGHTS {m}", liggghts_collisions(dt, m, args, work)) for m in models]
    for name, c in cols:
        say(f"#   {name:>26}: e_pair {c['e_pair']:.4f}  e_wall {c['e_wall']:.4f}  "
            f"vx {c['vx_wall_out']:.5f}  omega_y {c['omega_y_wall_out']:.2f}")

    base = {"lubdem": spawn_lubdem(BASELINE_N, 1, "kelvin_voigt", args, work)}
    for m in models:
        base[m] = spawn_liggghts(BASELINE_N, dt, m, args, work)
    layers = [] if args.no_threads else list(dict.fromkeys(args.threading_layer))
    machine_runs = []
    rows, extras = [], []
    for n in args.n:
        kv1 = spawn_lubdem(n, 1, "kelvin_voigt", args, work)
        lig = {m: spawn_liggghts(n, dt, m, args, work) for m in models}
        # The machine's own two-thread speed-up, measured next to each two-thread case.
        machines, kv2, alternating = {}, {}, {}
        for lay in layers:
            machines[lay] = spawn_self(["--machine-test"], work, layer=lay)
            kv2[lay] = spawn_lubdem(n, 2, "kelvin_voigt", args, work, layer=lay)
            alternating[lay] = spawn_self(
                ["--speedup-case", str(n), "--steps", str(steps_for(n, args)), "--blocks",
                 str(args.blocks), "--warmup", str(args.warmup), "--relax", str(args.relax)],
                work, layer=lay)
            machine_runs.append((n, lay, machines[lay]))
        lub = ({} if args.no_lubrication else
               {model: spawn_lubdem(n, 1, model, args, work) for model in LUBRICATED})
        _, lo, hi, _ = bed_lattice(n, "kelvin_voigt")

        def bpp(r, b):
            return (r["peak_rss_bytes"] - b["peak_rss_bytes"]) / (n - BASELINE_N)

        row = {"case": "settled_bed", "n": n,
               "lubdem_particle_steps_per_s": kv1["particle_steps_per_s"],
               "liggghts_particle_steps_per_s": lig[ref]["particle_steps_per_s"],
               "ratio": kv1["particle_steps_per_s"] / lig[ref]["particle_steps_per_s"],
               "lubdem_bytes_per_particle": bpp(kv1, base["lubdem"]),
               "liggghts_bytes_per_particle": bpp(lig[ref], base[ref])}
        codes = {"lubdem": kv1, **{f"LIGGGHTS {m}": lig[m] for m in models}}
        bases = {"lubdem": base["lubdem"], **{f"LIGGGHTS {m}": base[m] for m in models}}
        extra = {"n": n, "liggghts_reference_model": ref, "steps": kv1["block_steps"] * args.blocks,
                 "codes": {name: {
                     "particle_steps_per_s": r["particle_steps_per_s"],
                     "ratio_lubdem_over_this": (kv1["particle_steps_per_s"]
                                                / r["particle_steps_per_s"]),
                     "spread": r["spread"], "ms_per_step": 1e3 * n / r["particle_steps_per_s"],
                     "bytes_per_particle": bpp(r, bases[name]),
                     "peak_rss_mib": r["peak_rss_bytes"] / 2**20,
                     "rebuilds_timed": r["rebuilds_timed"],
                     "check": bed_checks(r["state"], lo, hi),
                     "max_position_difference_to_lubdem_m": position_difference(kv1["state"],
                                                                                r["state"]),
                     **({"parts_s": r["parts_s"]} if "parts_s" in r else {})}
                     for name, r in codes.items()}}
        def of_machine(speedup, machine):
            # undefined where the machine gave no speed-up (the other core busy)
            return (speedup - 1) / (machine - 1) if machine > 1.05 else None

        def separate(r):  # the two-thread case's speed-up over the one-thread case
            return r["particle_steps_per_s"] / kv1["particle_steps_per_s"]

        extra["two_threads"] = {lay: {
            "lubdem_particle_steps_per_s": r["particle_steps_per_s"],
            "lubdem_speedup": alternating[lay]["speedup"],
            "lubdem_speedup_median": alternating[lay]["speedup_median"],
            # the alternating blocks' best throughputs, one and two threads
            "alternating_particle_steps_per_s": alternating[lay]["particle_steps_per_s"],
            "machine_arithmetic_speedup": machines[lay]["arithmetic_speedup"],
            "fraction_of_machine": of_machine(alternating[lay]["speedup"],
                                              machines[lay]["arithmetic_speedup"]),
            "lubdem_speedup_separate_runs": separate(r),
            "fraction_of_machine_separate_runs": of_machine(
                separate(r), machines[lay]["arithmetic_speedup"]),
            "spread": r["spread"],
            "bytes_per_particle": bpp(r, base["lubdem"])} for lay, r in kv2.items()}
        for model, r in lub.items():
            key = LUBRICATED[model]
            extra[f"{key}_particle_steps_per_s"] = r["particle_steps_per_s"]
            extra[f"{key}_over_kv"] = r["particle_steps_per_s"] / kv1["particle_steps_per_s"]
            extra[f"{key}_spread"] = r["spread"]
        rows.append(row)
        extras.append(extra)
        if args.json:
            print(json.dumps(row), flush=True)
            print("# " + json.dumps(extra), file=sys.stderr, flush=True)
        else:
            say(f"# n = {n} done ({kv1['block_steps'] * args.blocks} timed steps)")
    hertz = hertz_beds(args, work, say) if args.hertz else []
    if args.json:
        for h in hertz:
            print(json.dumps(h["row"]), flush=True)
            print("# " + json.dumps(h["extra"]), file=sys.stderr, flush=True)
    load1 = os.getloadavg()
    for n, lay, m in machine_runs:
        say(f"# machine, next to n = {n}, two threads / one thread ({lay}): pure arithmetic "
            f"{m['arithmetic_speedup']:.2f} (median of runs {m['arithmetic_speedup_median']:.2f}),"
            f" memory-bound triad {m['triad_speedup']:.2f} ({m['triad_1_thread_GBps']:.1f} GB/s "
            f"on one thread)")
    if args.json:
        for n, lay, m in machine_runs:
            print("# " + json.dumps({"machine": m, "next_to_n": n, "layer": lay}),
                  file=sys.stderr)
        print(f"# load average at end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}; at case "
              f"starts min {min(LOADS):.2f} median {statistics.median(LOADS):.2f} max "
              f"{max(LOADS):.2f}; {other_load(cpu0)}", file=sys.stderr)
    else:
        print(f"\n# reference: LIGGGHTS {ref}")
        print(f"{'n':>8} {'lubdem p-st/s':>14} {'LIGGGHTS p-st/s':>16} {'ratio':>6} "
              f"{'lubdem B/p':>10} {'LIGGGHTS B/p':>12}")
        for r in rows:
            print(f"{r['n']:>8} {r['lubdem_particle_steps_per_s']:>14.3e} "
                  f"{r['liggghts_particle_steps_per_s']:>16.3e} {r['ratio']:>6.2f} "
                  f"{r['lubdem_bytes_per_particle']:>10.0f} "
                  f"{r['liggghts_bytes_per_particle']:>12.0f}")
        print(f"\n{'n':>8} {'code':>26} {'p-steps/s':>10} {'lubdem/it':>9} {'spread':>6} "
              f"{'ms/step':>8} {'B/part':>6} {'peak MiB':>8} {'Z':>6} {'Z_wall':>6} "
              f"{'max|v|':>8} {'rebuilds':>8} {'max|dx|':>8}")
        for e in extras:
            for name, c in e["codes"].items():
                k = c["check"]
                print(f"{e['n']:>8} {name:>26} {c['particle_steps_per_s']:>10.3e} "
                      f"{c['ratio_lubdem_over_this']:>9.2f} {100 * c['spread']:>5.0f}% "
                      f"{c['ms_per_step']:>8.2f} {c['bytes_per_particle']:>6.0f} "
                      f"{c['peak_rss_mib']:>8.1f} {k['z']:>6.3f} {k['z_wall']:>6.3f} "
                      f"{k['max_speed']:>8.1e} {c['rebuilds_timed']:>8} "
                      f"{c['max_position_difference_to_lubdem_m']:>8.1e}")
            for name, c in e["codes"].items():
                if "parts_s" in c:
                    tot = sum(c["parts_s"].values())
                    print(f"{'':>8} {name} time by section: " + ", ".join(
                        f"{k} {100 * v / tot:.0f}%" for k, v in c["parts_s"].items() if v))

        def pct(f):
            return "         -" if f is None else f"{100 * f:>9.0f}%"

        print(f"\n{'n':>8} {'layer':>5} {'1 thr':>10} {'2 thr':>10} {'spread':>6} "
              f"{'separate':>8} {'of machine':>10} {'speed-up':>8} {'median':>6} "
              f"{'machine':>7} {'of machine':>10}")
        for e, r in zip(extras, rows):
            for lay, t in e["two_threads"].items():
                print(f"{e['n']:>8} {lay:>5} {r['lubdem_particle_steps_per_s']:>10.3e} "
                      f"{t['lubdem_particle_steps_per_s']:>10.3e} {100 * t['spread']:>5.0f}% "
                      f"{t['lubdem_speedup_separate_runs']:>8.2f} "
                      f"{pct(t['fraction_of_machine_separate_runs'])} "
                      f"{t['lubdem_speedup']:>8.2f} {t['lubdem_speedup_median']:>6.2f} "
                      f"{t['machine_arithmetic_speedup']:>7.2f} "
                      f"{pct(t['fraction_of_machine'])}")
        for e in extras:
            for lay, t in e["two_threads"].items():
                alt = t["alternating_particle_steps_per_s"]
                print(f"# n = {e['n']}, {lay}: the alternating blocks' best, one thread "
                      f"{alt['1']:.3e}, two threads {alt['2']:.3e} p-steps/s")
        print(f"# two threads, Kelvin-Voigt, per Numba threading layer. 1 thr, 2 thr, spread, "
              f"separate: the one- and two-thread cases, each in its own process, and the "
              f"speed-up between them; speed-up: best of {SPEEDUP_ROUNDS} alternating one- and "
              f"two-thread blocks in one process (median: of the medians), measured as the "
              f"machine's is; machine: the pure arithmetic test's speed-up; of machine: "
              f"(lubdem speed-up - 1) / (machine speed-up - 1), of the column left of it")
        if not args.no_lubrication:
            print(f"\n{'n':>8} {'Kelvin-Voigt':>12} {'film only':>12} {'spread':>6} "
                  f"{'lub/KV':>6} {'in water':>12} {'spread':>6} {'lub/KV':>6}")
            for e, r in zip(extras, rows):
                print(f"{e['n']:>8} {r['lubdem_particle_steps_per_s']:>12.3e}" + "".join(
                    f" {e[f'{k}_particle_steps_per_s']:>12.3e} {100 * e[f'{k}_spread']:>5.0f}%"
                    f" {e[f'{k}_over_kv']:>6.2f}" for k in LUBRICATED.values()))
            print("# lubdem one thread: lubrication_rough (0.1 mm shells, mu = 1e-3 Pa s) "
                  "against Kelvin-Voigt; film only: the contact model alone changed; in water: "
                  "also the water's drag and buoyancy on every grain (a Re**0.687 per grain)")
        if hertz:
            print_hertz(hertz)
        print(f"# p-steps/s: particle-steps per second, median of {args.blocks} timed blocks; "
              f"spread: (max - min) / median of the blocks; B/part: (peak RSS at N - at N = "
              f"{BASELINE_N}) / (N - {BASELINE_N}), peak RSS (VmHWM) read when the timed "
              f"steps end; Z, Z_wall: grain and wall contacts per grain, max|v| [m/s]: largest "
              f"speed, max|dx| [m]: largest position difference to lubdem, all after the "
              f"timed steps; lubdem on 1 thread unless stated, LIGGGHTS serial")
        print(f"# load average at end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}; 1-minute "
              f"load at the start of each case: min {min(LOADS):.2f}, median "
              f"{statistics.median(LOADS):.2f}, max {max(LOADS):.2f} (this script's own "
              f"case adds up to 1, 2 for two threads); {other_load(cpu0)}")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


def hertz_beds(args, work: Path, say) -> list[dict]:
    """The settled bed under Hertz-Mindlin: lubdem ``hertz_mindlin`` (one thread) against
    LIGGGHTS ``model hertz tangential history`` (serial) at each ``--n``, from the same
    lattice (in static equilibrium for Hertz's law) and time step: one row per size with the
    JSON keys of the Kelvin-Voigt bed (``case`` = ``settled_bed_hertz``) plus the checks."""
    say("# Hertz mapping: " + json.dumps(liggghts_materials("hertz")[2]))
    warm = spawn_lubdem(BASELINE_N, 1, "hertz_mindlin", args, work, steps=2 * args.blocks)
    dt = warm["dt"]
    say(f"# Hertz dt = {dt:.6g} s (lubdem's automatic step at impact_speed 1 m/s, used by both)")
    base = (spawn_lubdem(BASELINE_N, 1, "hertz_mindlin", args, work),
            spawn_liggghts(BASELINE_N, dt, "hertz", args, work))
    rows = []
    for n in args.n:
        lub = spawn_lubdem(n, 1, "hertz_mindlin", args, work)
        lig = spawn_liggghts(n, dt, "hertz", args, work)
        _, lo, hi, _ = bed_lattice(n, "hertz_mindlin")
        row = {"case": "settled_bed_hertz", "n": n,
               "lubdem_particle_steps_per_s": lub["particle_steps_per_s"],
               "liggghts_particle_steps_per_s": lig["particle_steps_per_s"],
               "ratio": lub["particle_steps_per_s"] / lig["particle_steps_per_s"]}
        for code, r, b in (("lubdem", lub, base[0]), ("liggghts", lig, base[1])):
            row[f"{code}_bytes_per_particle"] = ((r["peak_rss_bytes"] - b["peak_rss_bytes"])
                                                 / (n - BASELINE_N))
        extra = {"n": n, "dt": dt, "steps": lub["block_steps"] * args.blocks,
                 "lubdem_spread": lub["spread"], "liggghts_spread": lig["spread"],
                 "lubdem_check": bed_checks(lub["state"], lo, hi),
                 "liggghts_check": bed_checks(lig["state"], lo, hi),
                 "rebuilds_timed": [lub["rebuilds_timed"], lig["rebuilds_timed"]],
                 "max_position_difference_m": position_difference(lub["state"], lig["state"]),
                 "max_velocity_difference_m_per_s": position_difference(
                     lub["state"], lig["state"], "v")}
        rows.append({"row": row, "extra": extra})
    return rows


def print_hertz(rows: list[dict]) -> None:
    print(f"\n{'n':>8} {'Hertz: lubdem':>14} {'LIGGGHTS hertz':>15} {'ratio':>6} "
          f"{'lubdem B/p':>10} {'LIGGGHTS B/p':>12} {'Z lubdem':>8} {'Z LIG':>6} "
          f"{'max|dx|':>8} {'max|dv|':>8}")
    for h in rows:
        r, e = h["row"], h["extra"]
        print(f"{r['n']:>8} {r['lubdem_particle_steps_per_s']:>14.3e} "
              f"{r['liggghts_particle_steps_per_s']:>15.3e} {r['ratio']:>6.2f} "
              f"{r['lubdem_bytes_per_particle']:>10.0f} {r['liggghts_bytes_per_particle']:>12.0f} "
              f"{e['lubdem_check']['z']:>8.3f} {e['liggghts_check']['z']:>6.3f} "
              f"{e['max_position_difference_m']:>8.1e} "
              f"{e['max_velocity_difference_m_per_s']:>8.1e}")
    print("# Hertz-Mindlin settled bed (--hertz): lubdem hertz_mindlin, one thread, against "
          "LIGGGHTS model hertz tangential history, serial; same lattice (in equilibrium for "
          "Hertz's law), relaxation and dt; max|dx| [m], max|dv| [m/s]: largest differences "
          "between the codes' final states, grain by grain")


def scaling(args) -> None:
    work = Path(tempfile.mkdtemp(prefix="lubdem_scaling_"))
    cpu0 = cpu_seconds()
    load0 = os.getloadavg()
    print(f"# lubdem one-thread scaling, lattice {LATTICE}, Kelvin-Voigt; load average at "
          f"start {load0[0]:.2f}", flush=True)
    spawn_lubdem(BASELINE_N, 1, "kelvin_voigt", args, work, steps=2 * args.blocks)
    rows = []
    for n in args.scaling_n:
        r = spawn_lubdem(n, 1, "kelvin_voigt", args, work)
        r.pop("state", None)
        rows.append(r)
        print(f"# n = {n} done", flush=True)
    peak = max(r["particle_steps_per_s"] for r in rows)
    print(f"{'n':>9} {'steps':>6} {'p-steps/s':>11} {'ms/step':>9} {'spread':>7} "
          f"{'of peak':>7} {'peak MiB':>9}")
    for r in rows:
        n = r["n"]
        print(f"{n:>9} {r['block_steps'] * args.blocks:>6} {r['particle_steps_per_s']:>11.3e} "
              f"{1e3 * n / r['particle_steps_per_s']:>9.3f} {100 * r['spread']:>6.0f}% "
              f"{100 * r['particle_steps_per_s'] / peak:>6.0f}% "
              f"{r['peak_rss_bytes'] / 2**20:>9.1f}")
    print(f"# p-steps/s: median of {args.blocks} timed blocks; spread: (max - min) / median of "
          "the blocks; of peak: against the fastest size; peak MiB: peak RSS when the timed "
          "steps end")
    load1 = os.getloadavg()
    print(f"# load average at end {load1[0]:.2f}; at case starts min {min(LOADS):.2f}, max "
          f"{max(LOADS):.2f}; {other_load(cpu0)}")
    if args.json:
        for r in rows:
            print(json.dumps({"n": r["n"], "particle_steps_per_s": r["particle_steps_per_s"],
                              "fraction_of_peak": r["particle_steps_per_s"] / peak}))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns = np.array([r["n"] for r in rows], float)
    rate = np.array([r["particle_steps_per_s"] for r in rows])
    lo_err = rate - np.array([min(r["block_rates"]) for r in rows])
    hi_err = np.array([max(r["block_rates"]) for r in rows]) - rate
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.errorbar(ns, rate, yerr=[lo_err, hi_err], marker="o", capsize=3,
                label="lubdem, 1 thread (median; bars: block min-max)")
    ax.axhline(0.7 * peak, color="grey", ls="--", lw=1, label="70 % of peak")
    ax.set_xscale("log")
    ax.set_ylim(0, 1.15 * rate.max())
    ax.set_xlabel("particles N")
    ax.set_ylabel("particle-steps per second")
    ax.set_title("3D settled bed, Kelvin-Voigt, one thread")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"# plot: {args.plot}")
    shutil.rmtree(work, ignore_errors=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--budget", type=float, default=2e7,
                    help="timed particle-steps per case (steps = budget / N)")
    ap.add_argument("--blocks", type=int, default=3, help="timed blocks per case")
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--relax", type=int, default=300, help="damped relaxation steps")
    ap.add_argument("--liggghts", default=shutil.which("liggghts") or "liggghts",
                    help="LIGGGHTS executable")
    ap.add_argument("--liggghts-model", nargs="+", choices=["hooke/stiffness", "hooke"],
                    default=["hooke/stiffness", "hooke"],
                    help="LIGGGHTS normal models to run; the first is the reference")
    ap.add_argument("--no-threads", action="store_true", help="skip the two-thread tests")
    ap.add_argument("--threading-layer", nargs="+", choices=["omp", "tbb", "workqueue"],
                    default=THREADING_LAYERS,
                    help="Numba threading layers for the two-thread tests")
    ap.add_argument("--no-lubrication", action="store_true", help="skip lubrication_rough")
    ap.add_argument("--hertz", action="store_true",
                    help="also the Hertz-Mindlin bed against LIGGGHTS model hertz")
    ap.add_argument("--json", action="store_true", help="one JSON object per size on stdout")
    ap.add_argument("--keep", action="store_true", help="keep the work directory")
    ap.add_argument("--scaling", action="store_true", help="lubdem scaling study instead")
    ap.add_argument("--scaling-n", type=int, nargs="+",
                    default=[1_000, 10_000, 100_000, 1_000_000])
    ap.add_argument("--plot", type=Path, default=SCALING_PNG)
    ap.add_argument("--profile", action="store_true", help="profile one lubdem step instead")
    ap.add_argument("--profile-n", type=int, default=100_000)
    ap.add_argument("--profile-threads", type=int, default=1)
    ap.add_argument("--flowing", action="store_true",
                    help="the flowing cases (flowing.py) instead of the settled bed")
    ap.add_argument("--cases", nargs="+", choices=flowing.CASES, default=list(flowing.CASES))
    ap.add_argument("--flow-budget", type=float, default=6e7,
                    help="timed particle-steps per flowing case")
    ap.add_argument("--flow-warmup", type=int, default=10_000,
                    help="untimed steps before a flowing case's timed ones")
    ap.add_argument("--lubdem-flow", nargs=3, metavar=("N", "CASE", "THREADS"),
                    help=argparse.SUPPRESS)
    # internal: one case in this process
    ap.add_argument("--lubdem-case", nargs=3, metavar=("N", "THREADS", "MODEL"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--steps", type=int, default=200, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--lubdem-collisions", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--machine-test", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--speedup-case", type=int, metavar="N", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.lubdem_case:
        n, t, model = args.lubdem_case
        print(json.dumps(lubdem_case(int(n), int(t), model, args.steps, args.blocks,
                                     args.warmup, args.relax, args.out)), flush=True)
    elif args.lubdem_flow:
        n, case, threads = args.lubdem_flow
        print(json.dumps(flowing.lubdem_flow_case(int(n), case, int(threads), args.steps,
                                                  args.blocks, args.flow_warmup, args.out,
                                                  hand_over)), flush=True)
    elif args.lubdem_collisions:
        print(json.dumps(lubdem_collisions()))
    elif args.machine_test:
        print(json.dumps(machine_test()))
    elif args.speedup_case:
        print(json.dumps(speedup_case(args.speedup_case, args.steps, args.blocks, args.warmup,
                                      args.relax)))
    elif args.profile:
        r = profile_case(args.profile_n, 50, args.relax, args.profile_threads)
        print(f"# lubdem step at N = {r['n']}, {r['threads']} thread(s), Kelvin-Voigt, "
              f"{r['steps']} steps: "
              f"{r['ms_per_step']:.2f} ms/step; {r['pairs_listed']} pairs and "
              f"{r['wall_candidates']} wall candidates listed")
        for k, v in r["parts_ms"].items():
            print(f"{v:>8.2f} ms  {100 * v / r['ms_per_step']:>4.0f}%  {k}")
        if args.json:
            print(json.dumps(r))
    elif args.scaling:
        scaling(args)
    else:
        if shutil.which(args.liggghts) is None and not Path(args.liggghts).exists():
            raise SystemExit(f"LIGGGHTS executable '{args.liggghts}' not found: install the "
                             "Debian package 'liggghts' or give --liggghts PATH")
        if args.flowing:
            compare_flowing(args)
        else:
            compare(args)


def compare_flowing(args) -> None:
    log = sys.stderr if args.json else sys.stdout
    work = Path(tempfile.mkdtemp(prefix="lubdem_vs_liggghts_flow_"))
    cpu0 = cpu_seconds()
    say = (lambda s: print(s, file=log, flush=True))
    say(f"# lubdem vs LIGGGHTS, flowing cases {', '.join(args.cases)}; load average at "
        f"start {os.getloadavg()[0]:.2f}; work dir {work}")
    # Fill Numba's on-disk cache (a discarded case), and learn lubdem's dt.
    dt = flowing.spawn_lubdem_flow(sys.modules[__name__], BASELINE_N, args.cases[0], 1, args,
                                   work, steps=2 * args.blocks)["dt"]
    say(f"# dt = {dt:.6g} s (lubdem's automatic step, used by both)")
    flowing.compare_flowing(sys.modules[__name__], args, work, dt, say)
    say(f"# {other_load(cpu0)}")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
