"""What the paper's St_c needs: the critical Stokes number of ``lubrication_pfc2d``.

The paper reports St_c ~ 4 for 1-25 cP from PFC2D. This study measures the St_c that the
explicit film (``contact/lubrication_pfc2d.py``) gives against
    Lambda = (c / m) dt / h_0,   c = 6 pi mu r^2 (the film coefficient at the wall),
the shell ratio s / r and the film's options (on approach and rebound or approach only, the
guard on or off), each at three viscosities: at one dt the three viscosities are three
Lambdas, so a combination reproduces the paper only where St_c ~ 4 holds over a 25-fold range
of Lambda.

One point (``Point``) is one simulation of many spheres side by side, each launched straight
at the wall (no gravity, drag or buoyancy: the contact alone) at its own Stokes number and
start phase (the fraction of a step by which its arrival at the shell is offset), far enough
apart that they never meet. A sphere *rebounds* when it leaves the shell moving away; it is
*stuck* once inside the shell, out of contact, slower than ``STUCK_SPEED`` of its launch
speed (the film can then only slow it further, so it could leave with e < STUCK_SPEED at
most). A drop *gains energy* when it rebounds faster than e_d, and faster than the contact
alone does at this resolution (``contact_restitution``). ``critical_stokes`` is the smallest St of the grid from which, for it and every larger
St, at least half the phases rebound; a first grid brackets it and a second, finer one
refines it (``REFINE``).
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from lubdem.scenarios.drop_test import GAIN_MARGIN  # e > e_d (1 + GAIN_MARGIN): a gain

#: The sphere and fluid of the paper's drop test (as ``drop_sweep.toml``).
RADIUS = 0.4e-3  # [m]
DENSITY = 2650.0  # [kg/m^3]
DRY_RESTITUTION = 0.97  # e_d [-]
FLUID_DENSITY = 1000.0  # [kg/m^3]; it enters only through the viscosity here
#: The contact lasts this many steps: resolved at every Lambda. At large Lambda the spring is
#: then soft, so the Stokes grid stops where the overlap would pass ``MAX_OVERLAP`` radii
#: (``top_stokes``); a St_c above that is not measured (NaN).
STEPS_PER_CONTACT = 10
MAX_OVERLAP = 0.5
#: Start phases per Stokes number, and the Stokes grids: the first over the whole range,
#: then ``REFINE`` values across the bracket it finds.
PHASES = 8
FIRST_GRID = np.geomspace(0.5, 200.0, 64)
REFINE = 16
#: Below this fraction of its launch speed a sphere inside the shell counts as stuck.
STUCK_SPEED = 0.01
SPACING = 3.0  # centre spacing of the spheres in radii


@dataclass(frozen=True)
class Point:
    """One combination of the sweep; ``lambda_`` is Lambda, set through dt."""

    lambda_: float
    shell_ratio: float  # s / r [-]
    film: str  # "both" or "approach"
    guard: bool
    viscosity: float  # [Pa s]
    pair_radius: str = "reduced"

    @property
    def mass(self) -> float:
        return 4.0 / 3.0 * math.pi * RADIUS**3 * DENSITY

    @property
    def coefficient(self) -> float:
        """c = 6 pi mu r^2 [N s/m] at the wall."""
        return 6.0 * math.pi * self.viscosity * RADIUS**2

    @property
    def shell(self) -> float:
        return self.shell_ratio * RADIUS

    @property
    def dt(self) -> float:
        return self.lambda_ * self.shell * self.mass / self.coefficient

    def lambda_at(self, dt: float) -> float:
        """Lambda of this point's sphere, shell and fluid at the time step dt [s]."""
        return dt * self.coefficient / (self.shell * self.mass)

    def top_stokes(self) -> float:
        """The largest St whose undamped overlap v t_c / pi stays below MAX_OVERLAP r."""
        t_c = STEPS_PER_CONTACT * self.dt
        return MAX_OVERLAP * math.pi * RADIUS / (t_c * self.coefficient / self.mass)

    def speed(self, stokes):
        """Launch speed [m/s] of Stokes number St = m v / c."""
        return np.asarray(stokes, float) * self.coefficient / self.mass


@dataclass(frozen=True)
class Drops:
    """The outcome of one simulation: per sphere its St, phase, and what happened."""

    stokes: np.ndarray
    phase: np.ndarray
    rebounded: np.ndarray  # bool
    touched: np.ndarray  # bool: reached real contact (h <= 0)
    restitution: np.ndarray  # rebound / launch speed (0 if none)
    resolved: np.ndarray  # bool: rebounded or stuck (the others no longer mattered)
    steps: int

    @staticmethod
    def merged(runs: list["Drops"]) -> "Drops":
        """The drops of several simulations as one (steps summed)."""
        arrays = {f.name: np.concatenate([getattr(r, f.name) for r in runs]) if runs
                  else np.zeros(0, float if f.name in ("stokes", "phase", "restitution")
                                else bool)
                  for f in fields(Drops) if f.name != "steps"}
        return Drops(**arrays, steps=sum(r.steps for r in runs))


def config(point: Point, stokes: np.ndarray, phase: np.ndarray) -> dict:
    """The lubdem config of a row of spheres (2D, as PFC2D) launched at the floor."""
    v = point.speed(stokes)
    gap = point.shell + (2.0 + phase) * v * point.dt  # arrival at the shell offset by phase
    x = np.arange(stokes.size) * SPACING * RADIUS
    y = RADIUS + gap
    t_c = STEPS_PER_CONTACT * point.dt
    longest = (point.shell / (STUCK_SPEED * v.min()) + 4.0 * t_c) * 2.0
    return {
        "run": {"dim": 2, "dt": point.dt, "duration": longest, "gravity": [0.0, 0.0],
                "vtk": False, "max_overlap": min(1.0, 2 * MAX_OVERLAP)},
        "materials": [{"name": "sand", "density": DENSITY, "lubrication_shell": point.shell},
                      {"name": "wall"}],
        "fluid": {"viscosity": point.viscosity, "density": FLUID_DENSITY, "drag": False,
                  "buoyancy": False},
        "contact": {"model": "lubrication_pfc2d", "restitution": DRY_RESTITUTION,
                    "collision_time": t_c, "wet_friction": 0.1, "film": point.film,
                    "guard": point.guard, "pair_radius": point.pair_radius},
        "particles": [{"material": "sand", "layout": "list", "radius": RADIUS,
                       "positions": np.column_stack([x, y]).tolist(),
                       "velocities": np.column_stack([np.zeros_like(v), -v]).tolist()}],
        "walls": [{"kind": "plane", "point": [0.0, 0.0], "normal": [0.0, 1.0],
                   "material": "wall", "name": "floor"}],
    }


def drop(point: Point, stokes: np.ndarray, phases: int = PHASES) -> Drops:
    """Launch every St of ``stokes`` (ascending) at ``phases`` start phases, in one
    simulation. It ends when every sphere has rebounded or is stuck, or earlier once some St
    is known to fail (all its phases resolved, fewer than half rebounded) and every larger St
    is resolved: the spheres below it cannot change ``critical_stokes``, and are the slowest
    to come to rest."""
    st = np.repeat(np.asarray(stokes, float), phases)
    ph = np.tile(np.arange(phases) / phases, len(stokes))
    return _launch(config(point, st, ph), point.shell, point.speed(st), st, ph, phases)


def _launch(data: dict, shell: float, v0: np.ndarray, st: np.ndarray, ph: np.ndarray,
            phases: int) -> Drops:
    """Run ``drop``'s simulation (config ``data``, shell gap [m], launch speeds [m/s])."""
    from lubdem.builder import build_simulation
    from lubdem.config import parse_config

    cfg = parse_config(data)
    sim = build_simulation(cfg)
    p = sim.state.particles
    entered = np.zeros(st.size, bool)
    touched = np.zeros(st.size, bool)
    done = np.zeros(st.size, bool)
    rebounded = np.zeros(st.size, bool)
    e = np.zeros(st.size)
    for _ in range(sim.steps_for(cfg.run.duration)):
        sim.step()
        rows = np.argsort(p.id)  # (the engine may reorder its rows)
        h = p.x[rows, 1] - p.radius[rows]
        vy = p.v[rows, 1]
        entered |= h < shell
        touched |= h <= 0.0
        out = entered & ~done & (h >= shell) & (vy > 0.0)
        rebounded |= out
        e[out] = vy[out] / v0[out]
        stuck = entered & ~done & (h > 0.0) & (h < shell) & (np.abs(vy) < STUCK_SPEED * v0)
        done |= out | stuck
        if done.all() or _decided(done.reshape(-1, phases), rebounded.reshape(-1, phases)):
            break
    return Drops(st, ph, rebounded, touched, e, done, sim.state.step)


@functools.lru_cache(maxsize=None)
def contact_restitution(phases: int = 64) -> tuple[float, float]:
    """(min, max) of the restitution that the Kelvin-Voigt contact alone gives at
    STEPS_PER_CONTACT steps per contact, over ``phases`` arrival phases. The linear contact
    is scale-free, so this holds at every Lambda and St: a drop with the film that rebounds
    faster than the max has gained energy from the film's integration, not the contact's."""
    point = Point(1e-2, 0.1, "both", False, VISCOSITIES[0])  # (only dt and v set the scale)
    st = np.full(phases, 10.0)
    ph = np.arange(phases) / phases
    data = config(point, st, ph)
    data["contact"] = {"model": "kelvin_voigt", "restitution": DRY_RESTITUTION,
                       "collision_time": data["contact"]["collision_time"], "friction": 0.1}
    del data["fluid"]
    data["materials"][0]["lubrication_shell"] = 0.0
    v0 = point.speed(st)
    data["particles"][0]["positions"] = [[x, RADIUS + (2.0 + f) * v * point.dt] for (x, _), f, v
                                         in zip(data["particles"][0]["positions"], ph, v0)]
    d = _launch(data, 0.0, v0, st, ph, phases)
    return float(d.restitution.min()), float(d.restitution.max())


def _decided(done: np.ndarray, rebounded: np.ndarray) -> bool:
    """Whether some St (row) has failed with every larger St resolved."""
    resolved = done.all(axis=1)
    failed = resolved & (rebounded.mean(axis=1) < 0.5)
    if not failed.any():
        return False
    return bool(resolved[np.nonzero(failed)[0][-1]:].all())


def critical_stokes(d: Drops) -> tuple[float, float]:
    """(St_c, the next smaller St of the grid): St_c the smallest St from which at least half
    the phases rebound at it and at every larger St; NaN if the largest does not."""
    values = np.unique(d.stokes)
    share = np.array([d.rebounded[d.stokes == s].mean() for s in values])
    ok = share >= 0.5
    if not ok[-1]:
        return math.nan, math.nan
    first = len(ok) - np.argmin(ok[::-1]) if not ok.all() else 0
    return float(values[first]), float(values[first - 1]) if first > 0 else math.nan


def measure(point: Point) -> dict:
    """The result row of one point (``results.json`` ``pfc2d_critical_stokes``); St_c null
    (``bracketed`` false) where the grid from FIRST_GRID[0] to ``top_stokes`` does not
    bracket it."""
    grid = FIRST_GRID[FIRST_GRID <= point.top_stokes()]
    if grid.size < 2:
        return _row(point, math.nan, Drops.merged([]))
    first = drop(point, grid)
    st_c, below = critical_stokes(first)
    if not (math.isfinite(st_c) and math.isfinite(below)):
        return _row(point, math.nan, first)  # the largest St fails, or the smallest rebounds
    both = Drops.merged([first, drop(point, np.geomspace(below, st_c, REFINE + 2)[1:-1])])
    return _row(point, critical_stokes(both)[0], both)


def _row(point: Point, st_c: float, d: Drops) -> dict:
    known = d.resolved  # (the drops left unresolved below a failed St: left out)
    reb, touch, e = d.rebounded[known], d.touched[known], d.restitution[known]
    floor = max(DRY_RESTITUTION, contact_restitution()[1])
    gain = reb & (e > floor * (1 + GAIN_MARGIN))
    return {**identity(point), "dt": point.dt, "critical_stokes": st_c if math.isfinite(st_c) else None,
            "top_stokes": min(point.top_stokes(), float(FIRST_GRID[-1])),
            "bracketed": bool(math.isfinite(st_c)),
            "energy_gain_fraction": float(gain.mean()) if reb.size else None,
            "contact_restitution": list(contact_restitution()),
            "rebound_without_contact_fraction": (float((reb & ~touch).mean()) if reb.size
                                                 else None),
            "drops": int(reb.size), "steps": d.steps}


#: The sweep: Lambda at 1 cP steps by 5, so that 5 and 25 cP at the same dt land on the
#: next two Lambdas of the grid (``lambdas``).
VISCOSITIES = (0.001, 0.005, 0.025)  # [Pa s]
LAMBDA_STEP = 5.0


#: Lambda at 1 cP: from a time step a contact-resolving PFC2D run would take (about 1e-5)
#: to one that crosses the shell in a few steps. The smallest is the slowest to run (the
#: spheres creep for 1 / Lambda steps), so the default leaves it out.
LAMBDAS_1CP = 1e-3 * LAMBDA_STEP ** np.arange(-3, 4)


def points(*, full: bool = False) -> list[Point]:
    """The sweep: every viscosity at every dt of the grid (``LAMBDAS_1CP``; default without
    its smallest), for each combination of shell ratio (0.1 and 0.01), film and guard."""
    out = []
    for shell in (0.1, 0.01):
        for film in ("both", "approach"):
            for guard in (False, True):
                for lam1 in (LAMBDAS_1CP if full else LAMBDAS_1CP[1:]):
                    for mu in VISCOSITIES:
                        out.append(Point(float(lam1 * mu / VISCOSITIES[0]), shell, film, guard,
                                         mu))
    return out


#: The study's file in its directory: one JSON row per finished point (a rerun resumes).
ROWS_FILE = "critical_stokes.jsonl"


def identity(point: Point) -> dict:
    """The keys of a row that name its point (the row's first keys)."""
    return {"lambda": point.lambda_, "shell_ratio": point.shell_ratio, "film": point.film,
            "guard": point.guard, "viscosity": point.viscosity, "pair_radius": point.pair_radius}


def row_key(row: dict) -> tuple:
    """What a rerun matches a finished row by (Lambda rounded: it is computed)."""
    return (round(row["lambda"], 12), row["shell_ratio"], row["film"], row["guard"],
            row["viscosity"], row["pair_radius"])


def key(point: Point) -> tuple:
    return row_key(identity(point))


def read_rows(directory: str | Path) -> list[dict]:
    path = Path(directory) / ROWS_FILE
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def run_study(directory: str | Path, points_: list[Point] | None = None,
              progress: bool = False) -> list[dict]:
    """Measure every point not yet in ``directory/ROWS_FILE``, appending each row as it
    finishes; returns the rows of ``points_`` (default ``points()``) in their order."""
    from lubdem.io.files import writing

    points_ = points() if points_ is None else points_
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    have = {row_key(r): r for r in read_rows(directory)}
    todo = [pt for pt in points_ if key(pt) not in have]
    t0 = time.perf_counter()
    for k, pt in enumerate(todo):
        row = measure(pt)
        have[key(pt)] = row
        with writing(directory / ROWS_FILE), (directory / ROWS_FILE).open("a") as f:
            f.write(json.dumps(row) + "\n")
        if progress:
            print(f"pfc2d St_c: {k + 1}/{len(todo)} points, Lambda {pt.lambda_:.3g}, "
                  f"s/r {pt.shell_ratio:g}, film {pt.film}, guard {pt.guard}: St_c "
                  f"{_text(row['critical_stokes'])} ({time.perf_counter() - t0:.0f} s)",
                  flush=True)
    return [have[key(pt)] for pt in points_]


def measured(value) -> bool:
    """Whether a row's value was measured: rows hold None (JSON null) where not."""
    return value is not None and math.isfinite(value)


def _text(value) -> str:
    return f"{value:.3g}" if measured(value) else "not bracketed"


#: A combination reproduces the paper's St_c when every viscosity's St_c lies within this
#: factor of it (the paper's "about 4", read off its Fig. 5).
MATCH_FACTOR = 1.25


def summarise(rows: list[dict], target: float = 4.0) -> list[dict]:
    """Per combination (shell ratio, film, guard) and dt: St_c at each viscosity, how far
    the worst of them is from ``target`` (``worst_ratio`` = max |ln(St_c / target)| as a
    factor; None where a viscosity's St_c is not measured) and the largest measured
    ``energy_gain_fraction`` of its points (None if none is); sorted best first."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["shell_ratio"], r["film"], r["guard"], r["pair_radius"],
               round(math.log(r["dt"]), 6))
        groups.setdefault(key, []).append(r)
    out = []
    for (shell, film, guard, pair_radius, _), members in groups.items():
        sts = [m["critical_stokes"] for m in sorted(members, key=lambda m: m["viscosity"])]
        worst = max((abs(math.log(s / target)) if measured(s) and s > 0 else math.inf)
                    for s in sts)
        gains = [m["energy_gain_fraction"] for m in members
                 if measured(m["energy_gain_fraction"])]
        out.append({"shell_ratio": shell, "film": film, "guard": guard,
                    "pair_radius": pair_radius, "dt": members[0]["dt"],
                    "viscosities": sorted(m["viscosity"] for m in members),
                    "critical_stokes": sts,
                    "worst_ratio": math.exp(worst) if math.isfinite(worst) else None,
                    "energy_gain_fraction": max(gains) if gains else None})
    return sorted(out, key=lambda r: math.inf if r["worst_ratio"] is None else r["worst_ratio"])


def best_by_option(rows: list[dict], target: float = 4.0) -> list[dict]:
    """For each combination of shell ratio, film and guard, its dt whose three viscosities
    come closest to ``target`` (``summarise``), with ``matches``: all within MATCH_FACTOR."""
    best: dict[tuple, dict] = {}
    for r in summarise(rows, target):  # best first
        best.setdefault((r["shell_ratio"], r["film"], r["guard"], r["pair_radius"]), r)
    return [{**r, "lambda_1cp": Point(0.0, r["shell_ratio"], r["film"], r["guard"],
                                      VISCOSITIES[0]).lambda_at(r["dt"]),
             "matches": measured(r["worst_ratio"]) and r["worst_ratio"] <= MATCH_FACTOR}
            for r in best.values()]


def viscosity_spread(rows: list[dict]) -> dict | None:
    """How far St_c at one Lambda moves with the viscosity (dt the other way): over the
    groups of rows with the same Lambda, shell ratio, film and guard at several viscosities,
    the median and the largest max/min - 1 of their St_c; None without such a group."""
    groups: dict[tuple, list[float]] = {}
    for r in rows:
        if measured(r["critical_stokes"]):
            k = (f"{r['lambda']:.6g}", r["shell_ratio"], r["film"], r["guard"],
                 r["pair_radius"])
            groups.setdefault(k, []).append(r["critical_stokes"])
    spreads = [max(v) / min(v) - 1.0 for v in groups.values() if len(v) > 1]
    if not spreads:
        return None
    return {"median": float(np.median(spreads)), "max": float(max(spreads)),
            "groups": len(spreads)}
