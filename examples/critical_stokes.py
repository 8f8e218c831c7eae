"""Measure the critical Stokes number of each lubricated contact model by bisection.

Shows: driving many short drop-test runs from Python, and how St_c moves with the roughness
(or cut-off) length against the closed form St_c = L (1 + e_d) / e_d of physics.md sec. 3.
- Without gravity (a sphere launched at 0.1 m/s at the wall) for h_0 / h_min = 5, 10, 20 and
  100 at the default shell (s = 0.1 r), where the closed form should hold exactly;
- with gravity, in the paper's drop test (sand, r = 0.4 mm, dropped from rest) at the default
  roughness (h_0 / h_min = 100) for mu = 0.001 and 0.01 Pa s, where the work of gravity over
  the shell shifts it.
Each bisection runs 14 drop tests; St_c is resolved to about 0.03 %. Takes about 3 minutes on
2 cores.

    python examples/critical_stokes.py [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from concurrent.futures import ProcessPoolExecutor

from lubdem import parse_config, run_config
from lubdem.analysis.restitution import critical_stokes, film_log_width

RADIUS = 4e-4  # [m]
DENSITY = 2650.0  # sand [kg/m^3]
RHO_F = 1000.0  # [kg/m^3]
E_D = 0.97  # dry restitution [-]
SHELL = 0.1 * RADIUS  # the default shell thickness [m]
LAUNCH_SPEED = 0.1  # [m/s]
ITERATIONS = 14
MODELS = ("lubrication_paper", "lubrication_rough")
RATIOS = (5.0, 10.0, 20.0, 100.0)  # h_0 / h_min
MASS = 4.0 / 3.0 * math.pi * RADIUS**3 * DENSITY


def drop(model: str, ratio: float, mu: float, *, gravity: bool, drop_height=None) -> dict:
    floor_key = "cutoff_ratio" if model == "lubrication_paper" else "roughness_ratio"
    start = ({"drop_height": drop_height} if drop_height is not None
             else {"launch_speed": LAUNCH_SPEED})
    cfg = parse_config({
        "run": {"duration": 2.0, "vtk": False, "output_interval": 1.0, "flight_dt": 1e-4,
                **({} if gravity else {"gravity": [0.0, 0.0, 0.0]})},
        "materials": [{"name": "sand", "density": DENSITY, "lubrication_shell": SHELL},
                      {"name": "wall"}],
        "fluid": {"viscosity": mu, "density": RHO_F, "drag": False},
        "contact": {"model": model, "restitution": E_D, "collision_time": 1e-5,
                    "wet_friction": 0.1, floor_key: (SHELL / ratio) / RADIUS},
        "scenario": {"kind": "drop_test", "material": "sand", "wall_material": "wall",
                     "radius": RADIUS, **start},
    })
    with tempfile.TemporaryDirectory() as tmp:
        return run_config(cfg, tmp)


def bisect_without_gravity(model: str, ratio: float) -> dict:
    """St_c over the launch at LAUNCH_SPEED, varying the viscosity."""
    lo, hi = 1.0, 100.0  # St brackets: stuck at lo, rebounds at hi
    for _ in range(ITERATIONS):
        st = math.sqrt(lo * hi)
        mu = MASS * LAUNCH_SPEED / (6.0 * math.pi * RADIUS**2 * st)
        if drop(model, ratio, mu, gravity=False)["stuck"]:
            lo = st
        else:
            hi = st
    width = film_log_width(model, SHELL, SHELL / ratio)
    return {"model": model, "ratio": ratio, "gravity": False, "measured": math.sqrt(lo * hi),
            "closed_form": critical_stokes(E_D, width)}


def bisect_with_gravity(model: str, mu: float) -> dict:
    """St_c over drops from rest at viscosity mu, varying the height; St from the measured
    impact speed."""
    lo, hi = 1e-7, 1.0  # drop heights [m]: stuck at lo, rebounds at hi
    st_lo = st_hi = math.nan
    for _ in range(ITERATIONS + 6):  # heights span more decades than the Stokes numbers
        h = math.sqrt(lo * hi)
        s = drop(model, 100.0, mu, gravity=True, drop_height=h)
        if s["stuck"]:
            lo, st_lo = h, s["stokes_number"]
        else:
            hi, st_hi = h, s["stokes_number"]
    width = film_log_width(model, SHELL, SHELL / 100.0)
    return {"model": model, "ratio": 100.0, "gravity": True, "viscosity": mu,
            "measured": math.sqrt(st_lo * st_hi), "closed_form": critical_stokes(E_D, width)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the table as JSON")
    args = parser.parse_args()
    with ProcessPoolExecutor() as pool:
        jobs = [pool.submit(bisect_without_gravity, m, r) for m in MODELS for r in RATIOS]
        jobs += [pool.submit(bisect_with_gravity, m, mu) for m in MODELS for mu in (1e-3, 1e-2)]
        rows = [j.result() for j in jobs]
    print(f"{'model':<18} {'h0/h_min':>8} {'gravity':>16} {'St_c measured':>14} "
          f"{'closed form':>12} {'difference':>10}")
    for r in rows:
        where = f"mu = {r['viscosity']:g} Pa s" if r["gravity"] else "none (g = 0)"
        print(f"{r['model']:<18} {r['ratio']:>8g} {where:>16} {r['measured']:>14.3f} "
              f"{r['closed_form']:>12.3f} {r['measured'] / r['closed_form'] - 1:>+10.2%}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
